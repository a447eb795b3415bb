"""What an arm offers: the :class:`Arm` contract and the capabilities some arms add to it.

:class:`Arm` is the contract every arm meets (DESIGN section 4): joints, limits, forward kinematics and the
position Jacobian. Beyond it, code asks an arm for a *capability* only where it needs one, with an
``isinstance`` check against the capability's protocol (all are ``runtime_checkable``):

- :class:`PosedArm` (``fk_pose``, ``pose_jacobian``): :func:`~mvreach.arms.ik.solve_ik` with an orientation
  (``goal_orientation`` of :func:`mvreach.reach`);
- :class:`RateLimitedArm` (``max_velocity``, ``max_acceleration``, ``max_jerk``): the limits reach keeps by
  default;
- :class:`AnatomicalArm` (``n_joints``, ``shoulder_joints``, ``elbow_joint``): ``preset="human"`` (sigma per
  joint group) and ``sigma="auto"`` (:func:`mvreach.sigma.auto_sigma_mapping`);
- :class:`JointFramedArm` (``joint_frames``): ``sigma="auto"`` on a spatial arm (the 7-DOF mapping), the
  viewer's capsules;
- :class:`BoundedReachArm` (``reach``): the early "beyond reach" refusal of :func:`~mvreach.arms.ik.solve_ik`;
- :class:`UrdfModelArm` (``urdf``, ``tip``, ``model``): the viewer's meshes and the simulator's URDF import.

The capabilities but :class:`UrdfModelArm` are protocols of their own members only (not sub-protocols of
:class:`Arm`), so an object that has them qualifies, and an annotation combines them with :class:`Arm` where
both are needed. What the
shipped arms have: :class:`~mvreach.arms.planar.PlanarArm` is an :class:`AnatomicalArm` (shoulder ``(0,)``,
elbow ``1``); :class:`~mvreach.arms.human.HumanArm` is posed, anatomical, joint-framed and bounded in reach;
:class:`~mvreach.arms.urdf.UrdfArm` is posed, rate-limited, anatomical (as declared, default none) and
joint-framed, and a URDF model arm.
"""

from __future__ import annotations

import os
from abc import ABCMeta
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from numpy.typing import ArrayLike

from mvreach._checks import FloatArray

if TYPE_CHECKING:
    _CapabilityMeta = ABCMeta
else:

    class _CapabilityMeta(type(Protocol)):
        """The protocols' metaclass, with an ``isinstance`` that lists the members once: Python 3.11 collects
        them afresh on every check (about 35 us an ``isinstance``, against about 2 us here). The test is the
        same: every member present, methods not None."""

        def __instancecheck__(cls, instance: Any) -> bool:
            members = _MEMBERS.get(cls)
            if members is None:
                if not cls.__dict__.get("_is_protocol", False):  # a class deriving from a protocol
                    return super().__instancecheck__(instance)
                members = _MEMBERS[cls] = _protocol_members(cls)
            data, methods = members
            for name in data:
                if not hasattr(instance, name):
                    return False
            for name in methods:
                if getattr(instance, name, None) is None:
                    return False
            return True


#: Protocol -> (data members, methods), filled on the first isinstance check.
_MEMBERS: dict[type, tuple[tuple[str, ...], tuple[str, ...]]] = {}


def _protocol_members(cls: type) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(data members, methods) of protocol ``cls`` and its protocol bases, as ``typing`` collects them."""
    data: set[str] = set()
    methods: set[str] = set()
    for base in cls.__mro__[:-1]:
        if not base.__dict__.get("_is_protocol", False) or base.__name__ in ("Protocol", "Generic"):
            continue
        for name, value in (*base.__dict__.items(), *((n, None) for n in base.__dict__.get("__annotations__", {}))):
            if not name.startswith("_"):
                (methods if callable(value) else data).add(name)
    return tuple(sorted(data)), tuple(sorted(methods))


@runtime_checkable
class Arm(Protocol, metaclass=_CapabilityMeta):
    """A serial arm with a hand point.

    Attributes
    ----------
    n_joints : int
        Number of actuated joints n.
    joint_names : tuple of str
        One name per joint, in the order of ``q``.
    limits : ndarray, shape (n, 2)
        Lower and upper joint limits [rad]; ``-inf``/``inf`` where a joint has none.
    hand_dim : int
        2 for planar arms (hand in the plane), 3 for spatial arms.
    """

    @property
    def n_joints(self) -> int: ...

    @property
    def joint_names(self) -> tuple[str, ...]: ...

    @property
    def limits(self) -> FloatArray: ...

    @property
    def hand_dim(self) -> int: ...

    def fk(self, q: ArrayLike) -> FloatArray:
        """Hand position, shape ``(..., hand_dim)`` [m], for joint positions ``q`` of shape ``(..., n)``."""
        ...

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Position Jacobian of the hand, shape ``(..., hand_dim, n)`` [m/rad]."""
        ...


#: The members of :class:`Arm`, which a check names when an object lacks some.
ARM_MEMBERS = ("n_joints", "joint_names", "limits", "hand_dim", "fk", "jacobian")


@runtime_checkable
class PosedArm(Protocol, metaclass=_CapabilityMeta):
    """An arm whose hand has an orientation as well as a position (spatial arms)."""

    def fk_pose(self, q: ArrayLike) -> FloatArray:
        """Pose of the hand frame in the base frame, shape ``(..., 4, 4)``: rotation ``[:3, :3]``, position
        ``[:3, 3]`` [m], for ``q`` of shape ``(..., n)`` [rad]."""
        ...

    def pose_jacobian(self, q: ArrayLike) -> FloatArray:
        """Jacobian of the hand's linear (rows 0-2, [m/rad]) and angular (rows 3-5, [rad/rad]) velocity,
        shape ``(..., 6, n)``, both in the base frame, the linear part at the hand point."""
        ...


@runtime_checkable
class RateLimitedArm(Protocol, metaclass=_CapabilityMeta):
    """An arm that declares joint rate limits, which :func:`mvreach.reach` keeps by default.

    Attributes
    ----------
    max_velocity : ndarray, shape (n,), or None
        Joint speed limits [rad/s] (m/s for prismatic joints); ``inf`` where a joint has none.
    max_acceleration : ndarray, shape (n,), or None
        Joint acceleration limits [rad/s^2]; None: none declared.
    max_jerk : ndarray, shape (n,), or None
        Joint jerk limits [rad/s^3]; None: none declared.
    """

    @property
    def max_velocity(self) -> FloatArray | None: ...

    @property
    def max_acceleration(self) -> FloatArray | None: ...

    @property
    def max_jerk(self) -> FloatArray | None: ...


@runtime_checkable
class AnatomicalArm(Protocol, metaclass=_CapabilityMeta):
    """An arm that says which of its joints are the shoulder and the elbow (its anatomical layout).

    The human preset gives sigma per joint group (shoulder, elbow, distal joints) and ``sigma="auto"`` picks
    the mapping from the layout: the planar table for ``shoulder_joints == (0,)``, ``elbow_joint == 1`` on two
    joints; the 7-DOF mapping for three shoulder joints and an elbow (with :class:`JointFramedArm`).

    Attributes
    ----------
    n_joints : int
        Number of joints n, which the indices below point into.
    shoulder_joints : tuple of int
        Indices into ``q`` of the shoulder joints, proximal first; ``()`` for none declared.
    elbow_joint : int or None
        Index into ``q`` of the elbow joint; None for none declared.
    """

    @property
    def n_joints(self) -> int: ...

    @property
    def shoulder_joints(self) -> tuple[int, ...]: ...

    @property
    def elbow_joint(self) -> int | None: ...


@runtime_checkable
class JointFramedArm(Protocol, metaclass=_CapabilityMeta):
    """An arm that gives the axis of each joint in space (the interface of :func:`mvreach.sigma.spatial`)."""

    def joint_frames(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """A point on each joint axis [m] and the unit axis, both of shape ``(..., n, 3)`` in the base frame,
        for ``q`` of shape ``(..., n)`` [rad]."""
        ...


@runtime_checkable
class BoundedReachArm(Protocol, metaclass=_CapabilityMeta):
    """An arm that knows how far its hand can get from the base.

    Attributes
    ----------
    reach : float
        Distance [m] from the base to the hand point with the arm straight: no hand position lies farther.
    """

    @property
    def reach(self) -> float: ...


@runtime_checkable
class UrdfModelArm(Arm, Protocol, metaclass=_CapabilityMeta):
    """An :class:`Arm` built from a URDF with Pinocchio (:class:`~mvreach.arms.urdf.UrdfArm`), whose file the
    viewer (meshes) and the simulator (MuJoCo's URDF import) read again: the one capability that includes the
    contract, since its readers need both.

    Attributes
    ----------
    urdf : str, bytes or path-like
        The URDF file path, or its XML.
    tip : str
        The frame of the hand point.
    model : pinocchio.Model
        The reduced model of the chain.
    """

    @property
    def urdf(self) -> str | bytes | os.PathLike[str]: ...

    @property
    def tip(self) -> str: ...

    @property
    def model(self) -> Any: ...


class SpatialLayoutArm(AnatomicalArm, JointFramedArm, Protocol):
    """What the 7-DOF sigma mapping (:func:`mvreach.sigma.spatial`) reads: the anatomical layout (three
    shoulder joints and an elbow) and the joint frames."""


def anatomical_layout(arm: object) -> tuple[tuple[int, ...], int | None]:
    """``(shoulder_joints, elbow_joint)`` that ``arm`` declares; ``((), None)`` for an arm that declares none.

    Raises
    ------
    TypeError
        If ``arm.shoulder_joints`` is no sequence, naming ``arm.shoulder_joints``.
    """
    if not isinstance(arm, AnatomicalArm):
        return (), None
    try:
        shoulder = tuple(arm.shoulder_joints or ())
    except TypeError as error:
        raise TypeError(f"arm.shoulder_joints must be a sequence of joint indices, got {error}") from None
    return shoulder, arm.elbow_joint
