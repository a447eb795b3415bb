"""Variance scale factors from the start and goal postures: the paper's table (Fig. 3) and 7-DOF mapping.

Planar two-link arms (section 2.4). The shipped table (``mvreach/data/sigma_table.json``, made by
:func:`mvreach.experiments.sigma_table_fit.regenerate_table`, whose module docstring documents the fit) holds
sigma_1 (shoulder) and sigma_2 (elbow) for q2(0) = 0.6, 0.7, ..., 2.6 rad and headings
theta = atan2(dq2, dq1) = 0, 5, ..., 355 deg of a 0.5 rad move. :func:`planar` looks a motion up by these rules:

* Invariances of the planar arm: only q2(0) and the displacement matter (rotation in q1); q2 is wrapped to
  (-pi, pi]; the arm at (-q1, -q2) is the mirror image of the arm at (q1, q2), so q2(0) < 0 is looked up at
  -q2(0) with the heading turned by pi.
* q2(0): linear between rows; outside [0.6, 2.6] rad the nearest row, with a :class:`SigmaRangeWarning`.
* Amplitude and duration: the table (0.5 rad, t_f = 0.8 s) is used by heading for every amplitude and duration
  (the paper: results "vary only slightly" with the duration); amplitudes outside :data:`AMPLITUDE_RANGE`
  give a :class:`SigmaRangeWarning`.
* Heading: sigma_i has no effect where joint i does not move (shoulder at theta = pi/2, 3 pi/2; elbow at 0,
  pi) and jumps there (Fig. 3). It is interpolated linearly and periodically only inside the open half circle
  between two such headings, from the columns strictly inside it, never across them; between the outermost
  column and the static heading it is held (the one-sided limit).
* Tie-break: a joint that does not move (``|dq_i| <= 1e-9`` rad) gets the moving joint's sigma (the table
  holds the same rule at the four axis headings); with no motion at all both get sigma_1 of theta = 0.

Spatial arms (section 3, Fig. 4). :func:`spatial` maps a motion of 3 shoulder joints, elbow and wrist onto the
planar chain. The upper-arm rotation from start to goal is, by default (``rotation="link"``), the full rotation
of the upper-arm link, from the frame of the upper-arm direction u (distal shoulder joint origin to elbow joint
origin, both fixed in the upper arm) and the elbow axis (also fixed in it). ``rotation="direction"`` is the
smallest rotation turning u at the start into u at the goal (blind to rotation about the humerus; when u
reverses, the axis is the elbow axis made perpendicular to u). Either gives a unit axis omega_s and alpha in
[0, pi]. Then, as in the paper: q_s = alpha if omega_s . omega_e >= 0 (omega_e: elbow axis at the start; a tie
counts as positive), else -alpha; the planar motion q1: 0 -> q_s, q2: elbow start -> elbow goal gives sigma_s
and sigma_e by :func:`planar`; sigma_s goes to the shoulder joint whose world axis at the start is closest to
omega_s (largest ``|cos|``, the first on a tie), sigma_e to every other joint. For alpha <= 1e-9 rad (pure
elbow or wrist motion) there is no axis and every joint gets sigma_e, which the tie-break makes equal to sigma_s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from mvreach._checks import FloatArray, as_positions, choice, count, has_attributes
from mvreach._warn import warn
from mvreach.arms.protocols import AnatomicalArm, Arm, JointFramedArm, anatomical_layout
from mvreach.sigma.table import SigmaTable, active_table

if TYPE_CHECKING:
    from mvreach.arms.protocols import SpatialLayoutArm

#: Amplitudes sqrt(dq1^2 + dq2^2) [rad] inside which the 0.5 rad table is used without a warning.
AMPLITUDE_RANGE: tuple[float, float] = (0.25, 1.0)
#: A joint whose displacement is at most this [rad] counts as not moving (tie-break rule).
STATIC_TOLERANCE = 1e-9


class SigmaRangeWarning(UserWarning):
    """A motion lies outside the range the sigma table was fitted on; the documented fallback is used."""


def planar(
    q_start: ArrayLike, q_goal: ArrayLike, table: SigmaTable | None = None, out_of_range: str = "warn"
) -> FloatArray:
    """(sigma_1, sigma_2) for a two-link motion, from the fitted table (rules in the module docstring).

    Parameters
    ----------
    q_start, q_goal : array_like, shape (2,) or (B, 2)
        Start and goal joint positions (q1, q2) [rad]; q2 is the elbow angle, 0 with the arm straight.
    table : SigmaTable, optional
        Default :func:`active_table` (the shipped table unless :func:`use_table` set another).
    out_of_range : {"warn", "ignore", "raise"}
        What to do when q2(0) or the amplitude is outside the fitted range: warn with
        :class:`SigmaRangeWarning` and use the documented fallback, use it silently, or raise ``ValueError``.

    Returns
    -------
    ndarray, shape (2,) or (B, 2)
        Variance scale factors (dimensionless, in (0, 0.5]).
    """
    start, goal = _pair(q_start, q_goal, 2)
    mode = choice("out_of_range", out_of_range, ("warn", "ignore", "raise"))
    sigma = _planar_lookup(table if table is not None else active_table(), start[:, 1], goal - start, mode)
    return sigma if np.ndim(q_start) == 2 or np.ndim(q_goal) == 2 else sigma[0]


def _pair(
    q_start: ArrayLike, q_goal: ArrayLike, n_joints: int, names: tuple[str, str] = ("q_start", "q_goal")
) -> tuple[FloatArray, FloatArray]:
    """Start and goal as arrays of shape (B, n), broadcast against each other; errors use ``names``."""
    start = np.atleast_2d(as_positions(names[0], q_start, n_joints=n_joints))
    goal = np.atleast_2d(as_positions(names[1], q_goal, n_joints=n_joints))
    try:
        start, goal = np.broadcast_arrays(start, goal)
    except ValueError as error:
        raise ValueError(
            f"{names[0]} and {names[1]} must have matching batch sizes, got {start.shape}, {goal.shape}"
        ) from error
    return np.array(start), np.array(goal)


def _planar_lookup(table: SigmaTable, q2: FloatArray, delta: FloatArray, mode: str) -> FloatArray:
    """Rows (sigma_1, sigma_2), shape (B, 2), for elbow angles q2 (B,) and displacements delta (B, 2)."""
    q2 = np.pi - np.mod(np.pi - q2, 2.0 * np.pi)  # wrapped to (-pi, pi]
    delta = np.where(q2[:, None] < 0.0, -delta, delta)  # mirror image: (q1, q2) -> (-q1, -q2)
    q2 = np.abs(q2)
    low, high = table.q2_start[0], table.q2_start[-1]
    amplitude = np.hypot(delta[:, 0], delta[:, 1])
    moving = amplitude > STATIC_TOLERANCE
    outside = (q2 < low - 1e-9) | (q2 > high + 1e-9)
    far = moving & ((amplitude < AMPLITUDE_RANGE[0]) | (amplitude > AMPLITUDE_RANGE[1]))
    problems = []
    if np.any(outside):
        problems.append(
            f"{int(outside.sum())} start(s) with |q2(0)| outside the fitted [{low}, {high}] rad (the "
            "nearest row is used)"
        )
    if np.any(far):
        problems.append(
            f"{int(far.sum())} motion(s) with amplitudes outside {AMPLITUDE_RANGE} rad (the table was "
            f"fitted at {table.metadata.get('amplitude', 0.5)} rad; its values are used as they are)"
        )
    if problems and mode == "raise":
        raise ValueError("sigma table out of range: " + "; ".join(problems))
    if problems and mode == "warn":
        warn("sigma table: " + "; ".join(problems), SigmaRangeWarning)
    row, row_weight = _bracket(table.q2_start, np.clip(q2, low, high))
    heading = np.mod(np.arctan2(delta[:, 1], delta[:, 0]), 2.0 * np.pi)
    sigma = np.column_stack([_heading_lookup(table, joint, row, row_weight, heading) for joint in (0, 1)])
    static = np.abs(delta) <= STATIC_TOLERANCE  # tie-break: a static joint takes the moving joint's sigma
    sigma[:, 0] = np.where(static[:, 0], sigma[:, 1], sigma[:, 0])
    sigma[:, 1] = np.where(static[:, 1], sigma[:, 0], sigma[:, 1])
    if not np.all(moving):  # no motion at all: sigma_1 of a pure shoulder motion on both joints
        alone = _heading_lookup(table, 0, row, row_weight, np.zeros(len(q2)))
        sigma[~moving] = alone[~moving, None]
    return sigma


def _bracket(grid: FloatArray, x: FloatArray) -> tuple[np.ndarray, FloatArray]:
    """Left indices (B,) and weights (B,) of linear interpolation on ``grid`` of x, clamped to the grid."""
    if len(grid) == 1:
        return np.zeros(len(x), dtype=np.int64), np.zeros(len(x))
    left = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, len(grid) - 2)
    return left, np.clip((x - grid[left]) / (grid[left + 1] - grid[left]), 0.0, 1.0)


def _heading_lookup(
    table: SigmaTable, joint: int, row: np.ndarray, row_weight: FloatArray, heading: FloatArray
) -> FloatArray:
    """sigma of ``joint`` (B,), interpolated within its half circle of headings, never across a static one."""
    values = table.sigma1 if joint == 0 else table.sigma2
    # joint 0 is static at theta = pi/2, 3 pi/2 and joint 1 at 0, pi: turn so that they are at +-pi/2
    phi = heading - joint * np.pi / 2.0
    result = np.empty(len(heading))
    in_far_half = np.cos(phi) < 0.0  # half circle centred on 0 (False) or on pi (True)
    for (far_half, centre), (columns, column_headings) in zip(
        ((False, 0.0), (True, np.pi)), _half_circles(table, joint), strict=True
    ):
        selected = in_far_half == far_half
        if not selected.any():
            continue
        relative = np.angle(np.exp(1j * (phi[selected] - centre)))
        left, weight = _bracket(column_headings, relative)  # constant beyond the outer columns
        right = np.minimum(left + 1, len(columns) - 1)
        r0 = row[selected]
        r1 = np.minimum(r0 + 1, values.shape[0] - 1)
        at = [(1.0 - weight) * values[r, columns[left]] + weight * values[r, columns[right]] for r in (r0, r1)]
        result[selected] = (1.0 - row_weight[selected]) * at[0] + row_weight[selected] * at[1]
    return result


#: Per table (by identity) and joint: the columns of each half circle, sorted, and their headings there.
_HALF_CIRCLES: dict[tuple[int, int], tuple[SigmaTable, list[tuple[np.ndarray, FloatArray]]]] = {}


def _half_circles(table: SigmaTable, joint: int) -> list[tuple[np.ndarray, FloatArray]]:
    """For the half circles centred on 0 and on pi (turned so that ``joint`` is static at +-pi/2): the table's
    columns strictly inside, in increasing heading, and those headings relative to the centre, in (-pi, pi]."""
    found = _HALF_CIRCLES.get((id(table), joint))
    if found is not None and found[0] is table:
        return found[1]
    phi_grid = table.heading - joint * np.pi / 2.0
    halves = []
    for centre in (0.0, np.pi):
        relative_grid = np.angle(np.exp(1j * (phi_grid - centre)))  # in (-pi, pi]
        inside = np.flatnonzero(np.cos(relative_grid) > 1e-12)  # strictly inside the half circle
        if inside.size == 0:
            raise ValueError("the sigma table has no heading strictly inside a half circle")
        columns = inside[np.argsort(relative_grid[inside])]
        halves.append((columns, relative_grid[columns]))
    if len(_HALF_CIRCLES) > 64:
        _HALF_CIRCLES.clear()
    _HALF_CIRCLES[(id(table), joint)] = (table, halves)
    return halves


@dataclass(frozen=True)
class ShoulderElbowMotion:
    """A spatial arm's motion as the equivalent planar two-link motion (section 3, Fig. 4); batch axis B kept.

    Attributes
    ----------
    omega_s : ndarray, shape (B, 3)
        Unit axis of the upper-arm rotation, world frame (zeros where alpha = 0).
    alpha, q_s : ndarray, shape (B,)
        Rotation angle [rad] in [0, pi], and the planar shoulder angle at the goal, +-alpha [rad].
    elbow_start, elbow_goal : ndarray, shape (B,)
        Elbow angles [rad]: the planar q2 at start and goal.
    sigma_s, sigma_e : ndarray, shape (B,)
        :func:`planar` of (0, elbow_start) -> (q_s, elbow_goal).
    shoulder_joint : ndarray of int, shape (B,)
        Index m of the joint that gets sigma_s; -1 where alpha = 0.
    sigma : ndarray, shape (B, n)
        Variance scale factors of all n joints: sigma_s on joint m, sigma_e on the others.
    """

    omega_s: FloatArray
    alpha: FloatArray
    q_s: FloatArray
    elbow_start: FloatArray
    elbow_goal: FloatArray
    sigma_s: FloatArray
    sigma_e: FloatArray
    shoulder_joint: np.ndarray
    sigma: FloatArray


def shoulder_elbow_motion(
    arm: SpatialLayoutArm,
    q_start: ArrayLike,
    q_goal: ArrayLike,
    rotation: str = "link",
    table: SigmaTable | None = None,
    out_of_range: str = "warn",
) -> ShoulderElbowMotion:
    """Every intermediate quantity of :func:`spatial`; see the module docstring for the definitions.

    Parameters
    ----------
    arm : SpatialLayoutArm
        Has ``n_joints``, ``shoulder_joints`` (3 joint indices), ``elbow_joint``
        (:class:`~mvreach.arms.protocols.AnatomicalArm`) and ``joint_frames(q)`` -> ``(origins, axes)``, each
        of shape ``(..., n, 3)``: a point on each joint axis [m] and the unit axis, in world coordinates
        (:class:`~mvreach.arms.protocols.JointFramedArm`).
    q_start, q_goal : array_like, shape (n,) or (B, n)
        Start and goal joint positions [rad].
    rotation : {"link", "direction"}
        Full rotation of the upper-arm link, or the smallest rotation of the upper-arm direction.
    table, out_of_range
        As in :func:`planar`.
    """
    shoulder, elbow, n_joints = _spatial_joints(arm)
    start, goal = _pair(q_start, q_goal, n_joints)
    mode = choice("rotation", rotation, ("link", "direction"))
    origins, axes = _frames(arm, np.concatenate([start, goal]))  # one call for both postures
    (origins_0, origins_1), (axes_0, axes_1) = np.split(origins, 2), np.split(axes, 2)
    upper_0 = _unit(origins_0[:, elbow] - origins_0[:, shoulder[-1]], "the upper arm (shoulder to elbow)")
    upper_1 = _unit(origins_1[:, elbow] - origins_1[:, shoulder[-1]], "the upper arm (shoulder to elbow)")
    elbow_axis = _unit(axes_0[:, elbow], "the elbow axis")
    if mode == "link":
        relative = _link_frame(upper_1, axes_1[:, elbow]) @ np.swapaxes(_link_frame(upper_0, elbow_axis), -1, -2)
        rotvec = Rotation.from_matrix(relative).as_rotvec()
        alpha = np.linalg.norm(rotvec, axis=-1)
        omega = rotvec / np.maximum(alpha, 1e-300)[:, None]
    else:
        cross = np.cross(upper_0, upper_1)
        alpha = np.arctan2(np.linalg.norm(cross, axis=-1), np.sum(upper_0 * upper_1, axis=-1))
        # a reversed direction has no unique axis: take the elbow axis made perpendicular to u
        fallback = elbow_axis - np.sum(elbow_axis * upper_0, axis=-1, keepdims=True) * upper_0
        use_cross = np.linalg.norm(cross, axis=-1) > 1e-12
        omega = np.where(use_cross[:, None], cross, fallback)
        omega = omega / np.maximum(np.linalg.norm(omega, axis=-1, keepdims=True), 1e-300)
    rotates = alpha > STATIC_TOLERANCE
    alpha = np.where(rotates, alpha, 0.0)
    omega = np.where(rotates[:, None], omega, 0.0)
    q_s = np.where(np.sum(omega * elbow_axis, axis=-1) >= 0.0, alpha, -alpha)
    elbow_start, elbow_goal = start[:, elbow], goal[:, elbow]
    planar_sigma = planar(
        np.stack([np.zeros_like(q_s), elbow_start], axis=-1),
        np.stack([q_s, elbow_goal], axis=-1),
        table=table,
        out_of_range=out_of_range,
    )
    alignment = np.abs(np.einsum("bjk,bk->bj", axes_0[:, list(shoulder)], omega))
    joint_m = np.where(rotates, np.asarray(shoulder)[np.argmax(alignment, axis=-1)], -1)
    sigma = np.repeat(planar_sigma[:, 1:2], n_joints, axis=1)
    rows = np.flatnonzero(rotates)
    sigma[rows, joint_m[rows]] = planar_sigma[rows, 0]
    return ShoulderElbowMotion(
        omega, alpha, q_s, elbow_start, elbow_goal, planar_sigma[:, 0], planar_sigma[:, 1], joint_m, sigma
    )


def spatial(
    arm: SpatialLayoutArm,
    q_start: ArrayLike,
    q_goal: ArrayLike,
    rotation: str = "link",
    table: SigmaTable | None = None,
    out_of_range: str = "warn",
) -> FloatArray:
    """Variance scale factors of a spatial arm by the paper's 7-DOF procedure (section 3, Fig. 4).

    Parameters are those of :func:`shoulder_elbow_motion`.

    Returns
    -------
    ndarray, shape (n,) or (B, n)
        sigma_s on the shoulder joint closest to the upper-arm rotation axis, sigma_e on every other joint.
    """
    result = shoulder_elbow_motion(arm, q_start, q_goal, rotation=rotation, table=table, out_of_range=out_of_range)
    return result.sigma if np.ndim(q_start) == 2 or np.ndim(q_goal) == 2 else result.sigma[0]


def auto_sigma_mapping(arm: object) -> str | None:
    """The mapping ``sigma="auto"`` uses for ``arm``: ``"planar"``, ``"spatial"``, or None if it has none.

    The one check of whether an arm can use ``sigma="auto"`` (:func:`for_arm`, ``mvreach plan``'s default
    sigma). From the arm's :class:`~mvreach.arms.protocols.AnatomicalArm` layout:

    - ``"planar"``, the table of Fig. 3 (:func:`planar`): two joints, ``shoulder_joints == (0,)`` and
      ``elbow_joint == 1`` (a two-link :class:`~mvreach.arms.planar.PlanarArm`);
    - ``"spatial"``, the 7-DOF mapping (:func:`spatial`): three shoulder joints, an elbow and
      ``joint_frames`` (:class:`~mvreach.arms.protocols.JointFramedArm`): :class:`~mvreach.arms.human.HumanArm`,
      the Panda and human_urdf arms;
    - None for ``None`` and every other arm (pass sigma explicitly).

    Raises
    ------
    TypeError
        If ``arm.shoulder_joints`` is no sequence, naming it.
    """
    if not isinstance(arm, AnatomicalArm):
        return None
    shoulder, elbow = anatomical_layout(arm)
    if arm.n_joints == 2 and shoulder == (0,) and elbow == 1:
        return "planar"
    if len(shoulder) == 3 and elbow is not None and isinstance(arm, JointFramedArm):
        return "spatial"
    return None


def for_arm(arm: Arm, start: ArrayLike, goal: ArrayLike) -> FloatArray:
    """``sigma="auto"`` of :func:`mvreach.reach`: sigma of shape (B, n) for start, goal of shape (n,) or (B, n).

    The arm's mapping is :func:`auto_sigma_mapping`'s: :func:`planar` for a two-link planar arm, :func:`spatial`
    for an arm with three shoulder joints, an elbow and joint frames. Errors name the arguments ``arm``,
    ``start`` and ``goal``: ``TypeError`` for an ``arm`` without ``n_joints``, ``ValueError`` for any other arm
    than these two kinds and for bad postures.
    """
    has_attributes("arm", arm, ("n_joints",), "an Arm")
    n_joints = count("arm.n_joints", arm.n_joints, minimum=1)
    mapping = auto_sigma_mapping(arm)
    if mapping is None:
        shoulder, elbow = anatomical_layout(arm)
        raise ValueError(
            "arm must be a two-link planar arm (shoulder_joints == (0,), elbow_joint == 1) or an arm with 3 "
            "shoulder joints, an elbow and joint_frames (HumanArm, UrdfArm) for sigma='auto'; got "
            f"{type(arm).__name__} with n_joints={n_joints}, shoulder_joints={shoulder or None}, "
            f"elbow_joint={elbow}. Pass sigma explicitly."
        )
    start_b, goal_b = _pair(start, goal, n_joints, ("start", "goal"))
    if mapping == "spatial" and isinstance(arm, AnatomicalArm) and isinstance(arm, JointFramedArm):
        return spatial(arm, start_b, goal_b)
    return planar(start_b, goal_b)


def _spatial_joints(arm: SpatialLayoutArm) -> tuple[tuple[int, ...], int, int]:
    shoulder, elbow = anatomical_layout(arm)
    n_joints = arm.n_joints if isinstance(arm, AnatomicalArm) else None
    if len(shoulder) != 3 or elbow is None or not isinstance(n_joints, int) or not isinstance(arm, JointFramedArm):
        raise TypeError(
            "arm must have shoulder_joints (3 joint indices), elbow_joint, n_joints and joint_frames(q); "
            f"got {type(arm).__name__}"
        )
    shoulder = tuple(int(j) for j in shoulder)
    joints = (*shoulder, int(elbow))
    if len(set(joints)) != 4 or min(joints) < 0 or max(joints) >= n_joints:
        raise ValueError(
            f"arm's shoulder_joints {shoulder} and elbow_joint {elbow} must be 4 distinct joints in [0, {n_joints})"
        )
    return shoulder, int(elbow), n_joints


def _frames(arm: SpatialLayoutArm, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    origins, axes = (np.asarray(a, dtype=float) for a in arm.joint_frames(q))
    expected = (*q.shape, 3)
    if origins.shape != expected or axes.shape != expected:
        raise ValueError(
            f"arm.joint_frames(q) must return origins and axes of shape {expected} for q of shape "
            f"{q.shape}, got {origins.shape} and {axes.shape}"
        )
    return origins, axes


def _unit(vector: FloatArray, what: str) -> FloatArray:
    norm = np.linalg.norm(vector, axis=-1, keepdims=True)
    if np.any(norm < 1e-12):
        raise ValueError(f"{what} has zero length: the arm's joint frames cannot define the mapping")
    return np.asarray(vector / norm)


def _link_frame(upper: FloatArray, elbow_axis: FloatArray) -> FloatArray:
    """Rotation matrices (B, 3, 3) of the upper-arm link: columns u, elbow axis made perpendicular, u x it."""
    side = elbow_axis - np.sum(elbow_axis * upper, axis=-1, keepdims=True) * upper
    side = _unit(side, "the elbow axis made perpendicular to the upper arm (it is parallel to it)")
    return np.stack([upper, side, np.cross(upper, side)], axis=-1)
