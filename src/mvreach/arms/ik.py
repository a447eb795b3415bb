"""Hand-space goals and joint limits.

:func:`solve_ik` turns a hand position (and, for arms with a pose, an orientation) into a goal posture within
the joint limits, by damped least squares from the start posture. :func:`limit_violations` reports which
joints of a planned motion leave their limits on the way, and by how much.

The feedback law itself knows no joint limits: mvreach checks that the start and goal postures lie within
them (:func:`require_within_limits`) and *reports* overshoot along the path; it never clips a motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from mvreach._checks import FloatArray, as_float_array, as_vector, count, has_attributes, positive_scalar
from mvreach.arms.base import check_joint_positions, check_within_limits, float_limits
from mvreach.arms.protocols import ARM_MEMBERS, Arm, BoundedReachArm, PosedArm

#: What limit_violations uses of an arm; solve_ik uses all of :class:`Arm` (and, with an orientation, a
#: :class:`PosedArm`).
_REPORT_ATTRIBUTES = ("n_joints", "limits", "joint_names")


def require_within_limits(arm: Arm, name: str, q: ArrayLike, tolerance: float = 1e-9) -> FloatArray:
    """``q`` (..., n) as a float array, or ``ValueError`` naming ``name`` if it breaks the joint limits.

    Use it on the start and goal postures of a motion. ``tolerance`` [rad, or m for prismatic joints] >= 0:
    distances outside the limits up to it are accepted.
    """
    array = check_joint_positions(arm, name, q)
    check_within_limits(arm, name, array, positive_scalar("tolerance", tolerance, allow_zero=True))
    return array


@dataclass(frozen=True)
class LimitViolations:
    """Where a motion path leaves the joint limits (see :func:`limit_violations`).

    Attributes
    ----------
    joint_names : tuple of str
        Joints that leave their limits somewhere (in any motion of a batch), in joint order.
    below, above : ndarray, shape (n,) or (B, n)
        Largest distance [rad, or m for prismatic joints] below the lower / above the upper limit of each
        joint over the path; 0 where the joint stays within.
    first_sample : ndarray of int, shape (n,) or (B, n)
        Index of the first sample outside the limits, -1 where there is none.
    """

    joint_names: tuple[str, ...]
    below: FloatArray
    above: FloatArray
    first_sample: NDArray[np.intp]

    @property
    def overshoot(self) -> FloatArray:
        """Largest distance outside the limits per joint, ``max(below, above)``, shape (n,) or (B, n)."""
        return np.maximum(self.below, self.above)

    @property
    def any(self) -> bool:
        """True if some joint leaves its limits."""
        return bool(self.joint_names)


def limit_violations(arm: Arm, q_path: ArrayLike, tolerance: float = 0.0) -> LimitViolations:
    """Report the joints whose positions along a path leave the arm's limits, and by how much.

    Parameters
    ----------
    arm : Arm
        Supplies ``limits`` (n, 2) and ``joint_names``.
    q_path : array_like, shape (N, n) or (B, N, n)
        Joint positions along one motion (time-major) or a batch of B motions.
    tolerance : float
        Distances up to this [rad or m] do not count as violations.

    Returns
    -------
    LimitViolations
        Per-joint overshoot below and above the limits and the first sample outside.
    """
    has_attributes("arm", arm, _REPORT_ATTRIBUTES, "an Arm")
    q = check_joint_positions(arm, "q_path", q_path)
    if q.ndim not in (2, 3) or q.shape[-2] == 0:
        raise ValueError(f"q_path must have shape (N, n) or (B, N, n) with N >= 1, got shape {q.shape}")
    tolerance = positive_scalar("tolerance", tolerance, allow_zero=True)
    lower, upper = arm.limits[:, 0], arm.limits[:, 1]
    below_path = np.maximum(lower - q, 0.0)
    above_path = np.maximum(q - upper, 0.0)
    outside = np.maximum(below_path, above_path) > tolerance  # (..., N, n)
    first = np.where(outside.any(axis=-2), np.argmax(outside, axis=-2), -1)
    below = np.where(below_path > tolerance, below_path, 0.0).max(axis=-2)
    above = np.where(above_path > tolerance, above_path, 0.0).max(axis=-2)
    hit: NDArray[np.bool_] = np.any(outside.reshape(-1, arm.n_joints), axis=0)
    names = tuple(name for i, name in enumerate(arm.joint_names) if hit[i])
    return LimitViolations(names, below, above, first)


def leaves_limits(arm: Arm, q_path: FloatArray, tolerance: float = 0.0) -> bool:
    """``limit_violations(arm, q_path, tolerance).any`` in one pass, for paths a planner made (finite, checked).

    Parameters
    ----------
    arm : Arm
        Supplies ``limits`` (n, 2).
    q_path : ndarray, shape (..., n)
        Joint positions [rad, or m for prismatic joints] along one path or a batch of them.
    tolerance : float
        Distances up to this (>= 0) do not count.

    The same answer exactly: a sample leaves the lower limit by more than ``tolerance`` when ``lower - q >
    tolerance``, and, rounded subtraction being monotone, some sample does exactly when ``lower - min(q)`` does
    (the upper limit likewise). NaN positions count nowhere, as there. For 2,000 motions of 131 samples of 7
    joints: 1.8 against 39-50 ms.
    """
    return bool(_leaves(np.ascontiguousarray(q_path).reshape(-1, arm.n_joints), float_limits(arm), tolerance))


def range_leaves_limits(arm: Arm, q_range: FloatArray, tolerance: float = 0.0) -> bool:
    """:func:`leaves_limits` of a path from each joint's smallest and largest position along it, ``q_range``
    (..., n, 2) (what the sampler records as it writes a motion: :func:`mvreach.core.motion.recorded_position_range`):
    the same answer exactly, by the same comparison, in time independent of the path's length."""
    return bool(_range_leaves(np.ascontiguousarray(q_range).reshape(-1, arm.n_joints, 2), float_limits(arm), tolerance))


@nb.njit(cache=True, inline="always")
def _outside(limits, j, lowest, highest, tolerance):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Whether joint j with these extreme positions leaves ``limits`` (n, 2) by more than ``tolerance`` (NaN: no)."""
    return limits[j, 0] - lowest > tolerance or highest - limits[j, 1] > tolerance


@nb.njit(cache=True, nogil=True)
def _range_leaves(q_range, limits, tolerance):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`range_leaves_limits` of ``q_range`` (rows, n, 2)."""
    for r in range(q_range.shape[0]):
        for j in range(q_range.shape[1]):
            if _outside(limits, j, q_range[r, j, 0], q_range[r, j, 1], tolerance):
                return True
    return False


#: Rows of a block of :func:`_leaves`.
_BLOCK_ROWS = 8


@nb.njit(cache=True, nogil=True)
def _leaves(q, limits, tolerance):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`leaves_limits` of ``q`` (rows, n) against ``limits`` (n, 2): from the smallest and largest value of
    each column, NaN skipped (a comparison with NaN is False).

    The extremes are taken over blocks of :data:`_BLOCK_ROWS` rows at once, one running extreme per value of a
    block (a loop of fixed length without a carried dependence, which the compiler vectorizes: a third of the
    time of a running extreme per column), then per column over the block's rows and the rows left over. Minimum
    and maximum are exact, so the order does not change them."""
    rows, n = q.shape
    flat = q.reshape(rows * n)
    width = _BLOCK_ROWS * n
    low, high = np.full(width, np.inf), np.full(width, -np.inf)
    blocks = rows // _BLOCK_ROWS
    for b in range(blocks):
        block = flat[b * width : (b + 1) * width]
        for i in range(width):
            value = block[i]
            low[i] = value if value < low[i] else low[i]
            high[i] = value if value > high[i] else high[i]
    for i in range(blocks * width, rows * n):  # the rows after the last whole block
        value = flat[i]
        k = i - blocks * width
        low[k] = value if value < low[k] else low[k]
        high[k] = value if value > high[k] else high[k]
    for j in range(n):
        lowest, highest = math.inf, -math.inf
        for r in range(_BLOCK_ROWS):
            lowest = min(lowest, low[r * n + j])
            highest = max(highest, high[r * n + j])
        if _outside(limits, j, lowest, highest, tolerance):
            return True
    return False


def _rotation_matrix(value: ArrayLike) -> FloatArray:
    rotation = as_float_array("target_orientation", value)
    if rotation.shape != (3, 3):
        raise ValueError(f"target_orientation must be a 3x3 rotation matrix, got shape {rotation.shape}")
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6) or np.linalg.det(rotation) <= 0.0:
        raise ValueError(f"target_orientation must be a rotation matrix (orthonormal, det +1), got {rotation.tolist()}")
    return rotation


@dataclass(frozen=True)
class _HandFit:
    """The least-squares problem of :func:`solve_ik`: the hand pose to reach and how far an arm's hand is from it."""

    arm: Arm
    posed: PosedArm | None  # the arm, when an orientation is asked for
    position: FloatArray
    orientation: FloatArray | None
    weight: float  # [m/rad]: scales orientation errors against position errors

    def residual(self, q: FloatArray) -> tuple[FloatArray, float, float]:
        """Stacked error [position; weight * rotation vector], position error [m], angle error [rad]."""
        if self.posed is None or self.orientation is None:
            error = self.position - self.arm.fk(q)
            return error, float(np.linalg.norm(error)), 0.0
        pose = self.posed.fk_pose(q)
        position_error = self.position - pose[:3, 3]
        angle_error = Rotation.from_matrix(self.orientation @ pose[:3, :3].T).as_rotvec()
        error = np.concatenate([position_error, self.weight * angle_error])
        return error, float(np.linalg.norm(position_error)), float(np.linalg.norm(angle_error))

    def jacobian(self, q: FloatArray) -> FloatArray:
        if self.posed is None:
            return np.asarray(self.arm.jacobian(q))
        jacobian = np.array(self.posed.pose_jacobian(q))
        jacobian[3:] *= self.weight
        return jacobian


def _damped_step(jacobian: FloatArray, error: FloatArray, damping: float, free: NDArray[np.bool_]) -> FloatArray:
    """Damped least-squares step J^T (J J^T + damping^2 I)^-1 e over the free joints."""
    step = np.zeros(jacobian.shape[1])
    j = jacobian[:, free]
    step[free] = j.T @ np.linalg.solve(j @ j.T + damping**2 * np.eye(j.shape[0]), error)
    return step


def _descend(
    fit: _HandFit, q: FloatArray, limits: FloatArray, tolerances: tuple[float, float], max_iterations: int
) -> tuple[FloatArray, float, float]:
    """Levenberg-Marquardt from ``q`` with steps projected onto the joint limits."""
    lower, upper = limits[:, 0], limits[:, 1]
    error, position_error, angle_error = fit.residual(q)
    cost = float(error @ error)
    damping = 1e-2
    for _ in range(max_iterations):
        if position_error <= tolerances[0] and angle_error <= tolerances[1]:
            break
        jacobian = fit.jacobian(q)
        free = np.ones(q.shape[0], dtype=bool)
        for _ in range(q.shape[0]):  # active set: drop joints pressed against a limit
            step = _damped_step(jacobian, error, damping, free)
            pressing = free & (((q <= lower) & (step < 0.0)) | ((q >= upper) & (step > 0.0)))
            if not pressing.any() or pressing.sum() == free.sum():
                break
            free &= ~pressing
        trial = np.clip(q + step, lower, upper)
        trial_error, trial_position, trial_angle = fit.residual(trial)
        trial_cost = float(trial_error @ trial_error)
        if trial_cost < cost:
            stalled = cost - trial_cost <= 1e-14 * cost and damping < 1e-6
            q, error, cost = trial, trial_error, trial_cost
            position_error, angle_error = trial_position, trial_angle
            damping = max(damping / 3.0, 1e-9)
            if stalled:
                break
        else:
            damping *= 5.0
            if damping > 1e4:
                break
    return q, position_error, angle_error


def solve_ik(
    arm: Arm,
    target_position: ArrayLike,
    q_start: ArrayLike,
    target_orientation: ArrayLike | None = None,
    *,
    tolerance: float = 1e-6,
    orientation_tolerance: float = 1e-6,
    orientation_weight: float = 0.1,
    max_iterations: int = 200,
    restarts: int = 10,
    seed: int = 0,
) -> FloatArray:
    """Goal posture that puts the hand at ``target_position`` (and ``target_orientation``), within the limits.

    Damped least squares (Levenberg-Marquardt) from ``q_start``; each step is projected onto the joint limits
    and joints pressed against a limit are left out of the next step. If that start does not converge, up to
    ``restarts`` further starts drawn uniformly within the limits (seeded, so the answer is reproducible) are
    tried; the first posture that meets the tolerances is returned. For a redundant arm the answer is the one
    the descent finds from ``q_start``, usually close to it.

    Parameters
    ----------
    arm : Arm
        Any arm; with ``target_orientation`` also a :class:`~mvreach.arms.protocols.PosedArm` (``fk_pose`` and
        ``pose_jacobian``: :class:`~mvreach.arms.human.HumanArm`, :class:`~mvreach.arms.urdf.UrdfArm`).
    target_position : array_like, shape (hand_dim,)
        Hand position [m], in the arm's base frame.
    q_start : array_like, shape (n,)
        Start posture [rad], within the limits.
    target_orientation : array_like, shape (3, 3), optional
        Rotation matrix of the hand frame in the base frame.
    tolerance : float
        Largest accepted hand position error [m].
    orientation_tolerance : float
        Largest accepted orientation error [rad] (angle of the residual rotation).
    orientation_weight : float
        Length [m] that weighs one radian of orientation error against position error in the least squares.
    max_iterations : int
        Iterations per start.
    restarts : int
        Extra random starts after ``q_start`` fails.
    seed : int
        Seed of the random starts.

    Returns
    -------
    ndarray, shape (n,)
        Goal posture [rad] within the limits.

    Raises
    ------
    ValueError
        If no start reaches ``target_position`` within the tolerances and the joint limits (beyond reach, or
        only reachable outside the limits); the message names it and the residual distance.
    """
    has_attributes("arm", arm, ARM_MEMBERS, "an Arm")
    q0 = check_joint_positions(arm, "q_start", q_start)
    if q0.ndim != 1:
        raise ValueError(f"q_start must be one posture of shape ({arm.n_joints},), got shape {q0.shape}")
    check_within_limits(arm, "q_start", q0)
    goal_hand = as_vector("target_position", target_position, arm.hand_dim)
    orientation, posed = None, None
    if target_orientation is not None:
        if not isinstance(arm, PosedArm):
            raise TypeError(
                f"target_orientation needs an arm with fk_pose and pose_jacobian; {type(arm).__name__} has no pose"
            )
        orientation, posed = _rotation_matrix(target_orientation), arm
    tolerances = (
        positive_scalar("tolerance", tolerance),
        positive_scalar("orientation_tolerance", orientation_tolerance),
    )
    fit = _HandFit(arm, posed, goal_hand, orientation, positive_scalar("orientation_weight", orientation_weight))
    max_iterations = count("max_iterations", max_iterations, minimum=1)
    restarts = count("restarts", restarts, minimum=0)
    limits = np.asarray(arm.limits, dtype=float)
    q0 = np.clip(q0, limits[:, 0], limits[:, 1])
    distance = float(np.linalg.norm(goal_hand))
    reach = arm.reach if isinstance(arm, BoundedReachArm) else None
    if reach is not None and distance > reach + tolerances[0]:
        raise ValueError(
            f"target_position {goal_hand} is beyond the reach of this arm: it is {distance:.4g} m "
            f"from the base, the straight arm reaches {reach:.4g} m (residual distance "
            f"{distance - reach:.3g} m)"
        )
    random = np.random.default_rng(seed)
    sample_low = np.where(np.isfinite(limits[:, 0]), limits[:, 0], -np.pi)
    sample_high = np.where(np.isfinite(limits[:, 1]), limits[:, 1], np.pi)
    best = (np.inf, np.inf)
    for attempt in range(restarts + 1):
        start = q0 if attempt == 0 else random.uniform(sample_low, sample_high)
        q, position_error, angle_error = _descend(fit, start, limits, tolerances, max_iterations)
        if position_error <= tolerances[0] and angle_error <= tolerances[1]:
            return q
        if (position_error, angle_error) < best:
            best = (position_error, angle_error)
    message = (
        f"target_position {goal_hand} is not reachable by this {type(arm).__name__} within its joint "
        f"limits: the closest hand position found is {best[0]:.3g} m away (residual distance; "
        f"tolerance {tolerances[0]:g} m) after {restarts + 1} starts"
    )
    if orientation is not None:
        message += f", with an orientation error of {best[1]:.3g} rad (tolerance {tolerances[1]:g} rad)"
    raise ValueError(message)
