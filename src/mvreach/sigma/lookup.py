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

Both are computed motion by motion by the compiled kernels of :mod:`mvreach.sigma.spatial_kernel`, the one
implementation of these rules (a few microseconds a motion); this module checks the arguments and gives the
warnings and errors.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_positions, choice, count, has_attributes
from mvreach._warn import warn
from mvreach.arms.protocols import AnatomicalArm, Arm, JointFramedArm, anatomical_layout
from mvreach.sigma.spatial_kernel import (
    AMPLITUDE_OUTSIDE,
    PARALLEL_ELBOW_AXIS,
    Q2_OUTSIDE,
    ZERO_ELBOW_AXIS,
    ZERO_UPPER_ARM,
    planar_rows,
    spatial_rows,
    table_arrays,
)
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
    start = as_positions(names[0], q_start, n_joints=n_joints)
    goal = as_positions(names[1], q_goal, n_joints=n_joints)
    if start.shape == goal.shape:  # nothing to broadcast: copies of shape (B, n)
        return np.array(start, ndmin=2), np.array(goal, ndmin=2)
    start, goal = np.atleast_2d(start), np.atleast_2d(goal)
    try:
        start, goal = np.broadcast_arrays(start, goal)
    except ValueError as error:
        raise ValueError(
            f"{names[0]} and {names[1]} must have matching batch sizes, got {start.shape}, {goal.shape}"
        ) from error
    return np.array(start), np.array(goal)


def _planar_lookup(table: SigmaTable, q2: FloatArray, delta: FloatArray, mode: str) -> FloatArray:
    """Rows (sigma_1, sigma_2), shape (B, 2), for elbow angles q2 (B,) and displacements delta (B, 2)."""
    arrays, problem = table_arrays(table)
    sigma = np.empty((len(q2), 2))
    flags = planar_rows(np.ascontiguousarray(q2), np.ascontiguousarray(delta), arrays, _limits(), sigma)
    _check_range(table, flags, mode, problem)
    return sigma


def _limits() -> tuple[float, float, float]:
    """The kernels' ``limits``: the static tolerance and the amplitude range [rad]."""
    return (STATIC_TOLERANCE, float(AMPLITUDE_RANGE[0]), float(AMPLITUDE_RANGE[1]))


def _check_range(table: SigmaTable, flags: tuple[int, int, int], mode: str, problem: str | None) -> None:
    """Warn or raise (``mode``) for the motions the kernel flagged out of range (``flags``: the flags or-ed, the
    counts of q2(0) and of amplitudes outside); then raise the table's ``problem``
    (:func:`~mvreach.sigma.spatial_kernel.table_arrays`), if any."""
    every, q2_outside, amplitude_outside = flags
    if every & (Q2_OUTSIDE | AMPLITUDE_OUTSIDE) and mode != "ignore":
        problems = []
        if every & Q2_OUTSIDE:
            low, high = table.q2_start[0], table.q2_start[-1]
            problems.append(
                f"{q2_outside} start(s) with |q2(0)| outside the fitted [{low}, {high}] rad (the nearest row is used)"
            )
        if every & AMPLITUDE_OUTSIDE:
            problems.append(
                f"{amplitude_outside} motion(s) with amplitudes outside {AMPLITUDE_RANGE} "
                f"rad (the table was fitted at {table.metadata.get('amplitude', 0.5)} rad; its values are used as "
                "they are)"
            )
        if mode == "raise":
            raise ValueError("sigma table out of range: " + "; ".join(problems))
        warn("sigma table: " + "; ".join(problems), SigmaRangeWarning)
    if problem is not None:
        raise ValueError(problem)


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
    link = choice("rotation", rotation, ("link", "direction")) == "link"
    mapped = _mapping(arm, shoulder, elbow, start, goal, link, table, out_of_range)
    return ShoulderElbowMotion(
        mapped.omega_s,
        mapped.alpha,
        mapped.q_s,
        start[:, elbow],
        goal[:, elbow],
        mapped.planar[:, 0],
        mapped.planar[:, 1],
        mapped.shoulder_joint,
        mapped.sigma,
    )


class _Mapped(NamedTuple):
    """The outputs of :func:`~mvreach.sigma.spatial_kernel.spatial_rows` (see :class:`ShoulderElbowMotion`)."""

    omega_s: FloatArray
    alpha: FloatArray
    q_s: FloatArray
    planar: FloatArray  # (B, 2): sigma_s, sigma_e
    shoulder_joint: np.ndarray
    sigma: FloatArray


def _mapping(
    arm: SpatialLayoutArm,
    shoulder: tuple[int, ...],
    elbow: int,
    start: FloatArray,
    goal: FloatArray,
    link: bool,
    table: SigmaTable | None,
    out_of_range: str,
    checked: bool = False,
) -> _Mapped:
    """The 7-DOF mapping of the checked postures start, goal (B, n) by the compiled kernel; the errors and
    warnings in the order of the definitions: joint frames, upper arm, elbow axis, ``out_of_range``, range.
    ``checked``: the postures were checked for the arm (:func:`checked_for_arm`)."""
    origins, axes = _frames(arm, np.concatenate([start, goal]), checked)  # one call for both postures
    chosen = table if table is not None else active_table()
    arrays, problem = table_arrays(chosen)
    n_motions, n_joints = start.shape
    mapped = _Mapped(
        np.empty((n_motions, 3)),
        np.empty(n_motions),
        np.empty(n_motions),
        np.empty((n_motions, 2)),
        np.empty(n_motions, dtype=np.int64),
        np.empty((n_motions, n_joints)),
    )
    flags = spatial_rows(
        np.ascontiguousarray(origins), np.ascontiguousarray(axes), start, goal, np.array(shoulder, dtype=np.int64),
        elbow, link, arrays, _limits(), *mapped,
    )  # fmt: skip
    every = flags[0]
    if every & ZERO_UPPER_ARM:
        raise ValueError(
            "the upper arm (shoulder to elbow) has zero length: the arm's joint frames cannot define the mapping"
        )
    if every & ZERO_ELBOW_AXIS:
        raise ValueError("the elbow axis has zero length: the arm's joint frames cannot define the mapping")
    if every & PARALLEL_ELBOW_AXIS:
        raise ValueError(
            "the elbow axis made perpendicular to the upper arm (it is parallel to it) has zero length: the arm's "
            "joint frames cannot define the mapping"
        )
    _check_range(chosen, flags, choice("out_of_range", out_of_range, ("warn", "ignore", "raise")), problem)
    return mapped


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
    layout = _auto_layout(arm)
    start_b, goal_b = _pair(start, goal, layout.n_joints, ("start", "goal"))
    return _mapped_sigma(arm, layout, start_b, goal_b, False)


def checked_for_arm(arm: Arm, start: FloatArray, goal: FloatArray) -> FloatArray:
    """:func:`for_arm` of postures already checked for ``arm``: float64 arrays (B, n) of finite angles [rad], one
    per joint of the arm, as rule 1 of :func:`mvreach.reach` leaves them. The arm's layout is read once for the
    last arm asked (:func:`_auto_layout`'s errors then), and its joint frames come unchecked where it has them
    (``joint_frames_unchecked``): ``sigma="auto"`` of a replanning loop."""
    kept = _LAST_LAYOUT[0]
    if kept is not None and kept[0] is arm:
        layout = kept[1]
    else:
        layout = _auto_layout(arm)
        _LAST_LAYOUT[0] = (arm, layout)
    return _mapped_sigma(arm, layout, start, goal, True)


class _AutoLayout(NamedTuple):
    """What :func:`for_arm` reads of an arm: its mapping (:func:`auto_sigma_mapping`), joint count and the joints
    of the spatial mapping (:func:`_spatial_joints`; for the planar one (0,) and 1)."""

    mapping: str
    n_joints: int
    shoulder: tuple[int, ...]
    elbow: int


#: The last arm of :func:`checked_for_arm` and its layout (the arm itself, so identity is safe).
_LAST_LAYOUT: list[tuple[object, _AutoLayout] | None] = [None]


def _auto_layout(arm: Arm) -> _AutoLayout:
    """The arm's :class:`_AutoLayout`, with the errors of :func:`for_arm` for an arm without a mapping."""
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
    if mapping == "spatial" and isinstance(arm, AnatomicalArm) and isinstance(arm, JointFramedArm):
        shoulder_joints, elbow_joint, _ = _spatial_joints(arm)
        return _AutoLayout(mapping, n_joints, shoulder_joints, elbow_joint)
    return _AutoLayout(mapping, n_joints, (0,), 1)


def _mapped_sigma(arm: Arm, layout: _AutoLayout, start: FloatArray, goal: FloatArray, checked: bool) -> FloatArray:
    """sigma (B, n) of checked postures (B, n) by the arm's mapping; ``checked``: the postures were checked for
    the arm (its unchecked joint frames may be read)."""
    if layout.mapping == "spatial":  # _auto_layout checked that the arm has the spatial layout and joint frames
        spatial_arm = cast("SpatialLayoutArm", arm)
        return _mapping(spatial_arm, layout.shoulder, layout.elbow, start, goal, True, None, "warn", checked).sigma
    return planar(start, goal)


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


def _frames(arm: SpatialLayoutArm, q: FloatArray, checked: bool = False) -> tuple[FloatArray, FloatArray]:
    """The arm's joint frames at postures ``q`` (M, n), checked for their shapes; where ``checked`` (the postures
    were checked for the arm) from its ``joint_frames_unchecked`` if it has one."""
    frames = getattr(arm, "joint_frames_unchecked", None) if checked else None
    origins, axes = (np.asarray(a, dtype=float) for a in (frames or arm.joint_frames)(q))
    expected = (*q.shape, 3)
    if origins.shape != expected or axes.shape != expected:
        raise ValueError(
            f"arm.joint_frames(q) must return origins and axes of shape {expected} for q of shape "
            f"{q.shape}, got {origins.shape} and {axes.shape}"
        )
    return origins, axes
