"""Any serial chain of a URDF robot as an :class:`~mvreach.arms.base.Arm`, with Pinocchio's kinematics.

The chain runs from a ``base`` frame (default: the URDF's root link) to a ``tip`` frame. Every joint that is
not on it (grippers, fingers, other limbs) is locked at Pinocchio's neutral configuration with
``pinocchio.buildReducedModel`` (joints off the chain cannot move the tip, so the choice does not matter);
only 1-DOF revolute and prismatic joints may remain. Positions and
Jacobians are expressed in the base frame; batches of postures are evaluated in a Python loop (a 7-DOF
posture takes a few microseconds in Pinocchio).

``<mimic>`` joints on the chain follow their joint, ``multiplier * q + offset``, and are not coordinates of
``q`` (a mimic of a mimic composes; a chain joint that mimics a locked joint is locked with it). Before
Pinocchio reads the file, every ``<joint>`` is checked: finite numbers, a non-zero axis on movable joints,
``lower <= upper``, a ``<mimic>`` that names an existing joint; a bad one is a ``ValueError`` naming the file,
the joint and the field.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_vector, count, positive_limits
from mvreach.arms.base import check_joint_positions
from mvreach.arms.body_frame import REP103_BODY_AXES, check_body_axes
from mvreach.arms.urdf_chain import (
    ONE_DOF_JOINTS,
    build_model,
    chain_joints,
    couple_mimics,
    frame_id,
    mimic_followers,
    pinocchio_module,
)
from mvreach.arms.urdf_checks import check_joints, read_urdf

__all__ = ["UrdfArm"]

#: The pinocchio module on first use, under its name of old (:mod:`mvreach.viewer.urdf_meshes` imports it from here).
_pinocchio = pinocchio_module

_TIP_FRAME = "mvreach_tip"


@dataclass(frozen=True, eq=False)
class UrdfArm:
    """Serial chain of a URDF robot from ``base`` to ``tip``.

    Parameters
    ----------
    urdf : str, bytes or path-like
        URDF file path, or the URDF XML itself (a string starting with ``<``, or UTF-8 bytes). Meshes are not
        loaded.
    tip : str
        Name of the frame (link, joint or fixed frame) whose origin is the hand point.
    base : str, optional
        Frame in which positions and Jacobians are expressed; default the URDF root link (Pinocchio's world).
        It must lie on the path from the root to ``tip``.
    tip_offset : array_like, shape (3,), optional
        Hand point in the ``tip`` frame [m]; default its origin.
    shoulder_joints : sequence of int or str, optional
        The chain's shoulder joints (indices into ``q`` or joint names), for the 7-DOF sigma mapping of
        :func:`mvreach.sigma.spatial`; default none (``()``).
    elbow_joint : int or str, optional
        The chain's elbow joint, likewise; default ``None``.
    max_acceleration, max_jerk : float or array_like, shape (n,), optional
        Joint acceleration [rad/s^2] and jerk [rad/s^3] limits, which URDF has no field for; default none.
    body_axes : tuple of 3 str
        The base-frame axes (``"x"``, ``"-y"``, ...) that point lateral (away from the body's midline on the
        arm's side), forward and up (:mod:`mvreach.arms.body_frame`); they let the human posture model carry over
        to this arm. Default ROS REP 103 (x forward, y left, z up) for a right arm: ``("-y", "x", "z")``. For a
        left arm name the axis that points left first.

    Attributes
    ----------
    n_joints, joint_names, limits, hand_dim
        The :class:`~mvreach.arms.base.Arm` protocol; ``limits`` (n, 2) come from the URDF. The chain's mimic
        joints are not among them: a joint that mimicking joints follow has its limits narrowed to the range
        that keeps them within theirs, too.
    max_velocity : ndarray, shape (n,)
        Joint speed limits [rad/s] from the URDF's ``<limit velocity=...>`` (Pinocchio's
        ``model.velocityLimit``), narrowed likewise by mimicking joints; ``inf`` where a joint declares none
        (0 or absent). :func:`mvreach.reach` keeps motions within them (and within ``max_acceleration`` /
        ``max_jerk`` if given) by default.
    model : pinocchio.Model
        The reduced model (chain joints, mimic joints included, so ``model.nq >= n_joints``), with an extra
        frame ``"mvreach_tip"`` at the hand point.

    Raises
    ------
    ValueError
        If the file is missing, unreadable, not UTF-8 or not well-formed XML; if a ``<joint>`` has a
        non-finite number, a zero axis, ``lower > upper`` or a ``<mimic>`` naming no joint, or mimic joints
        form a cycle; if ``tip`` or ``base`` is no frame of the URDF, the chain between them has no movable
        joint or a joint that is not 1-DOF revolute or prismatic. The message names the file and the element.
    TypeError
        If ``urdf`` is not a path or XML, or ``tip`` / ``base`` is not a string.

    Notes
    -----
    Thread-safe: each thread evaluates with its own ``pinocchio.Data`` (``threading.local``, created on the
    thread's first call), so threads may call one arm at once without waiting for each other.
    """

    urdf: str | bytes | os.PathLike[str] = field(repr=False)
    tip: str
    base: str | None = None
    tip_offset: FloatArray | None = None
    shoulder_joints: tuple[int | str, ...] = ()
    elbow_joint: int | str | None = None
    max_acceleration: FloatArray | None = None
    max_jerk: FloatArray | None = None
    body_axes: tuple[str, str, str] = REP103_BODY_AXES
    n_joints: int = field(init=False)
    joint_names: tuple[str, ...] = field(init=False)
    limits: FloatArray = field(init=False)
    max_velocity: FloatArray = field(init=False)
    hand_dim: int = field(init=False, default=3)
    model: Any = field(init=False, repr=False)
    _local: threading.local = field(init=False, repr=False)
    _tip_id: int = field(init=False, repr=False)
    _base_rotation: FloatArray = field(init=False, repr=False)
    _base_position: FloatArray = field(init=False, repr=False)
    _joint_ids: list[int] = field(init=False, repr=False)  # reduced-model joint id of each entry of q
    _columns: list[int] = field(init=False, repr=False)  # and its velocity index
    _coupling: tuple[FloatArray, FloatArray] | None = field(init=False, repr=False)  # q_model = A q + b

    def __post_init__(self) -> None:
        text, root, origin = read_urdf(self.urdf)
        mimics = check_joints(root, origin)
        full = build_model(text, origin)
        tip_id = frame_id(full, self.tip, "tip", origin)
        base = self.base if self.base is not None else "the root link"
        base_id = frame_id(full, self.base, "base", origin) if self.base is not None else 0
        chain = chain_joints(
            full, full.frames[tip_id].parentJoint, full.frames[base_id].parentJoint, self.tip, base, origin
        )
        for joint in chain:
            kind = full.joints[joint].shortname()
            if kind not in ONE_DOF_JOINTS:
                raise ValueError(
                    f"joint {full.names[joint]!r} on the chain from {base!r} to {self.tip!r} is a {kind} ({origin}); "
                    "only 1-DOF revolute and prismatic joints are supported (continuous joints: give them "
                    "limits and type revolute)"
                )
        pin = pinocchio_module()
        reference = pin.neutral(full)  # off-chain joints cannot move the tip: any reference will do
        followers = mimic_followers(full, chain, mimics, origin)
        # a chain joint that follows a locked joint (at 0, its neutral position) is locked at its offset
        stuck = {joint for joint, (primary, _, _) in followers.items() if primary not in chain}
        for joint in stuck:
            reference[full.joints[joint].idx_q] = followers[joint][2]
        locked = [j for j in range(1, full.njoints) if j not in chain or j in stuck]
        if len(locked) == full.njoints - 1:
            raise ValueError(
                f"the chain from {base!r} to {self.tip!r} has no movable joint ({origin}): its joints "
                f"{[full.names[j] for j in chain]} mimic joints off the chain, which are locked"
            )
        model = pin.buildReducedModel(full, locked, reference) if locked else full
        offset = np.zeros(3) if self.tip_offset is None else as_vector("tip_offset", self.tip_offset, 3)
        tip_frame = model.frames[model.getFrameId(self.tip)]
        placement = tip_frame.placement * pin.SE3(np.eye(3), offset)
        model.addFrame(
            pin.Frame(_TIP_FRAME, tip_frame.parentJoint, model.getFrameId(self.tip), placement, pin.FrameType.OP_FRAME)
        )
        data = model.createData()
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        base_pose = data.oMf[model.getFrameId(base)] if self.base is not None else pin.SE3.Identity()
        limits = np.stack([model.lowerPositionLimit, model.upperPositionLimit], axis=-1).astype(float)
        limits[np.abs(limits) >= 1e300] = np.copysign(np.inf, limits[np.abs(limits) >= 1e300])
        speed = np.asarray(model.velocityLimit, dtype=float).copy()
        speed[~(speed > 0.0) | (speed >= 1e300)] = np.inf
        kept = {full.getJointId(model.names[j]): j for j in range(1, model.njoints)}  # full id -> reduced id
        joint_ids = [j for full_id, j in kept.items() if full_id not in followers]
        coupling = None
        if len(joint_ids) < model.nq:
            coupling, limits, speed = couple_mimics(model, kept, joint_ids, followers, limits, speed, origin)
        values: dict[str, Any] = {
            "max_velocity": speed,
            "tip_offset": offset,
            "n_joints": len(joint_ids),
            "model": model,
            "_local": threading.local(),
            "joint_names": tuple(model.names[j] for j in joint_ids),
            "limits": limits,
            "_tip_id": model.getFrameId(_TIP_FRAME),
            "_base_rotation": np.array(base_pose.rotation),
            "_base_position": np.array(base_pose.translation),
            "_joint_ids": joint_ids,
            "_columns": [int(model.joints[j].idx_v) for j in joint_ids],
            "_coupling": coupling,
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)
        shoulder = tuple(self._joint_index("shoulder_joints", j) for j in (self.shoulder_joints or ()))
        elbow = None if self.elbow_joint is None else self._joint_index("elbow_joint", self.elbow_joint)
        if len(set(shoulder) | {elbow} - {None}) != len(shoulder) + (elbow is not None):
            raise ValueError(f"shoulder_joints {shoulder} and elbow_joint {elbow} must be distinct joints")
        for name in ("max_acceleration", "max_jerk"):  # no unit in the messages: rad or m (prismatic joints)
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, positive_limits(name, value, self.n_joints))
        object.__setattr__(self, "shoulder_joints", shoulder)
        object.__setattr__(self, "body_axes", check_body_axes(self.body_axes))
        object.__setattr__(self, "elbow_joint", elbow)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["_local"]  # per-thread Data, made afresh on use
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state, _local=threading.local())

    def _joint_index(self, argument: str, joint: object) -> int:
        if isinstance(joint, str):
            if joint not in self.joint_names:
                raise ValueError(f"{argument}: {joint!r} is not a joint of the chain {self.joint_names}")
            return self.joint_names.index(joint)
        index = count(f"{argument} (a joint index)", joint)
        if index >= self.n_joints:
            raise ValueError(f"{argument} must hold joint names or indices in [0, {self.n_joints}), got {joint!r}")
        return index

    def _data(self) -> Any:
        """This thread's ``pinocchio.Data`` (Pinocchio writes every result into it)."""
        try:
            return self._local.data
        except AttributeError:
            data = self._local.data = self.model.createData()
            return data

    def _each(self, q: ArrayLike, evaluate: Any, shape: tuple[int, ...]) -> FloatArray:
        q = check_joint_positions(self, "q", q)
        flat = q.reshape(-1, self.n_joints)
        if self._coupling is not None:
            flat = flat @ self._coupling[0].T + self._coupling[1]
        data = self._data()
        out = np.empty((flat.shape[0], *shape))
        for k, posture in enumerate(flat):
            out[k] = evaluate(data, posture)
        return out.reshape(*q.shape[:-1], *shape)

    def _position(self, data: Any, posture: FloatArray) -> FloatArray:
        pin = pinocchio_module()
        pin.forwardKinematics(self.model, data, posture)
        world = pin.updateFramePlacement(self.model, data, self._tip_id).translation
        position: FloatArray = self._base_rotation.T @ (world - self._base_position)
        return position

    def _pose(self, data: Any, posture: FloatArray) -> FloatArray:
        pin = pinocchio_module()
        pin.forwardKinematics(self.model, data, posture)
        world = pin.updateFramePlacement(self.model, data, self._tip_id)
        pose = np.eye(4)
        pose[:3, :3] = self._base_rotation.T @ world.rotation
        pose[:3, 3] = self._base_rotation.T @ (world.translation - self._base_position)
        return pose

    def _world_jacobian(self, data: Any, posture: FloatArray) -> FloatArray:
        """Linear and angular Jacobian (6, n) of the hand, in world axes."""
        pin = pinocchio_module()
        jacobian: FloatArray = pin.computeFrameJacobian(
            self.model, data, posture, self._tip_id, pin.LOCAL_WORLD_ALIGNED
        )
        if jacobian.ndim == 1:  # Pinocchio returns a (6,) vector for a one-joint model
            jacobian = jacobian[:, None]
        if self._coupling is not None:
            jacobian = jacobian @ self._coupling[0]  # chain rule through q_model = A q + b
        return jacobian

    def _position_jacobian(self, data: Any, posture: FloatArray) -> FloatArray:
        return self._base_rotation.T @ self._world_jacobian(data, posture)[:3]

    def _pose_jacobian(self, data: Any, posture: FloatArray) -> FloatArray:
        jacobian = self._world_jacobian(data, posture)
        return np.concatenate([self._base_rotation.T @ jacobian[:3], self._base_rotation.T @ jacobian[3:]])

    def _frames(self, data: Any, posture: FloatArray) -> FloatArray:
        pin = pinocchio_module()
        jacobians = pin.computeJointJacobians(self.model, data, posture)  # world frame, one column each
        columns = (jacobians[:, None] if jacobians.ndim == 1 else jacobians)[:, self._columns]
        origins = np.array([data.oMi[j].translation for j in self._joint_ids])
        axes = np.where(np.linalg.norm(columns[3:], axis=0) > 0.5, columns[3:], columns[:3]).T
        return np.stack([(origins - self._base_position) @ self._base_rotation, axes @ self._base_rotation])

    def hand_and_joint_point(self, q: ArrayLike, joint: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The hand point (3,) [m] and its Jacobian (3, n), and the origin of joint ``joint``'s frame (3,) [m] and
        its Jacobian (3, n), in the base frame, for one posture ``q`` (n,) [rad]: one Pinocchio pass for
        what ``fk``, ``jacobian`` and ``joint_frames`` give apart (the posture transfer's inner loop)."""
        posture = check_joint_positions(self, "q", q)
        if posture.ndim != 1:
            raise ValueError(f"q must be one posture of shape ({self.n_joints},), got shape {posture.shape}")
        joint = self._joint_index("joint", joint)
        if self._coupling is not None:
            posture = self._coupling[0] @ posture + self._coupling[1]
        pin = pinocchio_module()
        data = self._data()
        pin.computeJointJacobians(self.model, data, posture)
        pin.updateFramePlacement(self.model, data, self._tip_id)
        frame = pin.LOCAL_WORLD_ALIGNED
        hand_jacobian = pin.getFrameJacobian(self.model, data, self._tip_id, frame)[:3]
        point_jacobian = pin.getJointJacobian(self.model, data, self._joint_ids[joint], frame)[:3]
        if self._coupling is not None:
            hand_jacobian, point_jacobian = hand_jacobian @ self._coupling[0], point_jacobian @ self._coupling[0]
        turn, origin = self._base_rotation.T, self._base_position
        hand = turn @ (data.oMf[self._tip_id].translation - origin)
        point = turn @ (data.oMi[self._joint_ids[joint]].translation - origin)
        return hand, turn @ hand_jacobian, point, turn @ point_jacobian

    def joint_frames(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """A point on each joint axis [m] and the unit axis, both ``(..., n, 3)`` in the base frame.

        The point is the joint frame's origin; the axis is the rotation axis (revolute) or the direction of
        travel (prismatic). Mimic joints, which have no entry in ``q``, have none here. This is the interface
        of :func:`mvreach.sigma.spatial`.
        """
        frames = self._each(q, self._frames, (2, self.n_joints, 3))
        return frames[..., 0, :, :], frames[..., 1, :, :]

    def fk(self, q: ArrayLike) -> FloatArray:
        """Hand point position in the base frame, shape ``(..., 3)`` [m], for ``q`` of shape ``(..., n)``."""
        return self._each(q, self._position, (3,))

    def fk_pose(self, q: ArrayLike) -> FloatArray:
        """Pose of the tip frame (moved to the hand point) in the base frame, shape ``(..., 4, 4)`` [m]."""
        return self._each(q, self._pose, (4, 4))

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Position Jacobian of the hand point in the base frame, shape ``(..., 3, n)`` [m/rad or m/m]."""
        return self._each(q, self._position_jacobian, (3, self.n_joints))

    def pose_jacobian(self, q: ArrayLike) -> FloatArray:
        """Linear (rows 0-2) and angular (rows 3-5) velocity Jacobian of the hand, ``(..., 6, n)``.

        Both in the base frame, the linear part at the hand point (``LOCAL_WORLD_ALIGNED``).
        """
        return self._each(q, self._pose_jacobian, (6, self.n_joints))
