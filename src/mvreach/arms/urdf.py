"""Any serial chain of a URDF robot as an :class:`~mvreach.arms.base.Arm`, with Pinocchio's kinematics.

The chain runs from a ``base`` frame (default: the URDF's root link) to a ``tip`` frame. Every joint that is
not on it (grippers, fingers, other limbs) is locked at Pinocchio's neutral configuration with
``pinocchio.buildReducedModel`` (joints off the chain cannot move the tip, so the choice does not matter);
only 1-DOF revolute and prismatic joints may remain. Positions and
Jacobians are expressed in the base frame; batches of postures are evaluated in a Python loop (a 7-DOF
posture takes a few microseconds in Pinocchio).
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ElementTree
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_vector
from mvreach.arms.base import check_joint_positions

_ONE_DOF_JOINTS = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
}
_TIP_FRAME = "mvreach_tip"


@contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Collect what C++ code (urdfdom) prints on file descriptor 2, to quote it in our own error."""
    lines: list[str] = []
    with tempfile.TemporaryFile(mode="w+b") as sink:
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode(errors="replace")
            for line in text.splitlines():
                if line.strip().startswith("Error:"):
                    lines.append(line.strip().removeprefix("Error:").strip())


def _read_urdf(urdf: object) -> tuple[str, str]:
    """The URDF text and a short description of where it came from."""
    if isinstance(urdf, bytes):
        urdf = urdf.decode()
    if isinstance(urdf, str) and urdf.lstrip().startswith("<"):
        text, origin = urdf, "the URDF string"
    elif isinstance(urdf, str | os.PathLike):
        path = Path(urdf)
        if not path.is_file():
            raise ValueError(f"urdf must be a URDF file path or an XML string; no file at {str(path)!r}")
        text, origin = path.read_text(), str(path)
    else:
        raise TypeError(f"urdf must be a file path or a URDF XML string, got {type(urdf).__name__}")
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as error:
        raise ValueError(f"urdf is not well-formed XML ({origin}): {error}") from None
    if root.tag != "robot":
        raise ValueError(f"urdf must have a <robot> root element ({origin}), got <{root.tag}>")
    return text, origin


def _build_model(text: str, origin: str) -> Any:
    with _captured_stderr() as messages:
        try:
            model = pin.buildModelFromXML(text)
        except (ValueError, RuntimeError) as error:
            model, failure = None, str(error)
    if model is None:
        detail = "; ".join(messages) or failure
        raise ValueError(f"urdf is not a valid URDF model ({origin}): {detail}")
    return model


def _frame_id(model: Any, name: object, argument: str) -> int:
    if not isinstance(name, str):
        raise TypeError(f"{argument} must be a frame name (str), got {type(name).__name__}")
    if not model.existFrame(name):
        links = [frame.name for frame in model.frames if frame.type == pin.FrameType.BODY]
        raise ValueError(f"{argument} {name!r} is not a frame of this URDF; its links are {links}")
    return int(model.getFrameId(name))


def _chain_joints(model: Any, tip_joint: int, base_joint: int, tip: str, base: str) -> list[int]:
    """Joint ids from just below ``base_joint`` down to ``tip_joint``, root first."""
    chain = []
    joint = tip_joint
    while joint != base_joint:
        if joint == 0:
            raise ValueError(f"base {base!r} is not on the path from the root of the URDF to tip {tip!r}")
        chain.append(joint)
        joint = int(model.parents[joint])
    if not chain:
        raise ValueError(f"there is no joint between base {base!r} and tip {tip!r}")
    return chain[::-1]


@dataclass(frozen=True, eq=False)
class UrdfArm:
    """Serial chain of a URDF robot from ``base`` to ``tip``.

    Parameters
    ----------
    urdf : str or path-like
        URDF file path, or the URDF XML itself (a string starting with ``<``). Meshes are not loaded.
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

    Attributes
    ----------
    n_joints, joint_names, limits, hand_dim
        The :class:`~mvreach.arms.base.Arm` protocol; ``limits`` (n, 2) come from the URDF.
    max_velocity : ndarray, shape (n,)
        Joint speed limits [rad/s] from the URDF's ``<limit velocity=...>`` (Pinocchio's
        ``model.velocityLimit``); ``inf`` where a joint declares none (0 or absent). :func:`mvreach.reach` keeps
        motions within them (and within ``max_acceleration`` / ``max_jerk`` if given) by default.
    model : pinocchio.Model
        The reduced model (chain joints only), with an extra frame ``"mvreach_tip"`` at the hand point.

    Notes
    -----
    One ``pinocchio.Data`` is shared by all calls, so an instance must not be used from several threads
    at once.
    """

    urdf: str | os.PathLike[str] = field(repr=False)
    tip: str
    base: str | None = None
    tip_offset: FloatArray | None = None
    shoulder_joints: tuple[int | str, ...] = ()
    elbow_joint: int | None = None
    max_acceleration: FloatArray | None = None
    max_jerk: FloatArray | None = None
    n_joints: int = field(init=False)
    joint_names: tuple[str, ...] = field(init=False)
    limits: FloatArray = field(init=False)
    max_velocity: FloatArray = field(init=False)
    hand_dim: int = field(init=False, default=3)
    model: Any = field(init=False, repr=False)
    _data: Any = field(init=False, repr=False)
    _tip_id: int = field(init=False, repr=False)
    _base_rotation: FloatArray = field(init=False, repr=False)
    _base_position: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        text, origin = _read_urdf(self.urdf)
        full = _build_model(text, origin)
        tip_id = _frame_id(full, self.tip, "tip")
        base = self.base if self.base is not None else full.frames[0].name
        base_id = _frame_id(full, base, "base") if self.base is not None else 0
        chain = _chain_joints(full, full.frames[tip_id].parentJoint, full.frames[base_id].parentJoint, self.tip, base)
        for joint in chain:
            kind = full.joints[joint].shortname()
            if kind not in _ONE_DOF_JOINTS:
                raise ValueError(
                    f"joint {full.names[joint]!r} on the chain from {base!r} to {self.tip!r} is a {kind}; "
                    "only 1-DOF revolute and prismatic joints are supported (continuous joints: give them "
                    "limits and type revolute)"
                )
        reference = pin.neutral(full)  # off-chain joints cannot move the tip: any reference will do
        locked = [j for j in range(1, full.njoints) if j not in chain]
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
        values: dict[str, Any] = {
            "max_velocity": speed,
            "tip_offset": offset,
            "n_joints": int(model.nq),
            "model": model,
            "_data": data,
            "joint_names": tuple(model.names[1:]),
            "limits": limits,
            "_tip_id": model.getFrameId(_TIP_FRAME),
            "_base_rotation": np.array(base_pose.rotation),
            "_base_position": np.array(base_pose.translation),
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)
        shoulder = tuple(self._joint_index("shoulder_joints", j) for j in (self.shoulder_joints or ()))
        elbow = None if self.elbow_joint is None else self._joint_index("elbow_joint", self.elbow_joint)
        if len(set(shoulder) | {elbow} - {None}) != len(shoulder) + (elbow is not None):
            raise ValueError(f"shoulder_joints {shoulder} and elbow_joint {elbow} must be distinct joints")
        for name in ("max_acceleration", "max_jerk"):
            value = getattr(self, name)
            if value is not None:
                limit = np.broadcast_to(np.asarray(value, dtype=float), (self.n_joints,)).copy()
                if np.any(~(limit > 0.0)):
                    raise ValueError(f"{name} must be > 0 for every joint (inf for none), got {limit}")
                object.__setattr__(self, name, limit)
        object.__setattr__(self, "shoulder_joints", shoulder)
        object.__setattr__(self, "elbow_joint", elbow)

    def _joint_index(self, argument: str, joint: object) -> int:
        if isinstance(joint, str):
            if joint not in self.joint_names:
                raise ValueError(f"{argument}: {joint!r} is not a joint of the chain {self.joint_names}")
            return self.joint_names.index(joint)
        if isinstance(joint, bool) or not isinstance(joint, int | np.integer) or not 0 <= joint < self.n_joints:
            raise ValueError(f"{argument} must hold joint names or indices in [0, {self.n_joints}), got {joint!r}")
        return int(joint)

    def _each(self, q: ArrayLike, evaluate: Any, shape: tuple[int, ...]) -> FloatArray:
        q = check_joint_positions(self, "q", q)
        flat = q.reshape(-1, self.n_joints)
        out = np.empty((flat.shape[0], *shape))
        for k, posture in enumerate(flat):
            out[k] = evaluate(posture)
        return out.reshape(*q.shape[:-1], *shape)

    def _position(self, posture: FloatArray) -> FloatArray:
        pin.forwardKinematics(self.model, self._data, posture)
        world = pin.updateFramePlacement(self.model, self._data, self._tip_id).translation
        return self._base_rotation.T @ (world - self._base_position)

    def _pose(self, posture: FloatArray) -> FloatArray:
        pin.forwardKinematics(self.model, self._data, posture)
        world = pin.updateFramePlacement(self.model, self._data, self._tip_id)
        pose = np.eye(4)
        pose[:3, :3] = self._base_rotation.T @ world.rotation
        pose[:3, 3] = self._base_rotation.T @ (world.translation - self._base_position)
        return pose

    def _pose_jacobian(self, posture: FloatArray) -> FloatArray:
        jacobian = pin.computeFrameJacobian(self.model, self._data, posture, self._tip_id, pin.LOCAL_WORLD_ALIGNED)
        return np.concatenate([self._base_rotation.T @ jacobian[:3], self._base_rotation.T @ jacobian[3:]])

    def _frames(self, posture: FloatArray) -> FloatArray:
        jacobians = pin.computeJointJacobians(self.model, self._data, posture)  # world frame, one column each
        origins = np.array([self._data.oMi[j].translation for j in range(1, self.n_joints + 1)])
        axes = np.where(np.linalg.norm(jacobians[3:], axis=0) > 0.5, jacobians[3:], jacobians[:3]).T
        return np.stack([(origins - self._base_position) @ self._base_rotation, axes @ self._base_rotation])

    def joint_frames(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """A point on each joint axis [m] and the unit axis, both ``(..., n, 3)`` in the base frame.

        The point is the joint frame's origin; the axis is the rotation axis (revolute) or the direction of
        travel (prismatic). This is the interface of :func:`mvreach.sigma.spatial`.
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
        return self._each(q, lambda posture: self._pose_jacobian(posture)[:3], (3, self.n_joints))

    def pose_jacobian(self, q: ArrayLike) -> FloatArray:
        """Linear (rows 0-2) and angular (rows 3-5) velocity Jacobian of the hand, ``(..., 6, n)``.

        Both in the base frame, the linear part at the hand point (``LOCAL_WORLD_ALIGNED``).
        """
        return self._each(q, self._pose_jacobian, (6, self.n_joints))
