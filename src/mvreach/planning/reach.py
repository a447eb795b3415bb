"""reach(): the planning layer over :func:`mvreach.core.rollout.rollout`.

It adds what needs an arm or a search: hand goals solved by inverse kinematics (``goal_hand``), joint-limit
checks and warnings, ``sigma="auto"`` (:mod:`mvreach.sigma`), presets fitted to people
(:mod:`mvreach.planning.preset`), and velocity / acceleration / jerk limits with the shortest duration that
respects them (:mod:`mvreach.planning.limits`). Landing is explained in :mod:`mvreach.core.rollout`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import (
    FloatArray,
    as_float_array,
    as_positions,
    as_vector,
    has_attributes,
    positive_scalar,
)
from mvreach._warn import warn
from mvreach.core.motion import Motion
from mvreach.core.rollout import (
    DEFAULT_RATE,
    DEFAULT_SETTLE,
    DEFAULT_SIGMA,
    PAPER_SETTLE_SHARE,
    Rollout,
    broadcast_postures,
)
from mvreach.planning.limits import (
    MAX_DURATION_OVER_SIGMA,
    RELATIVE_TOLERANCE,
    RateLimits,
    check_rate_limits,
    continuous_peaks,
    describe_break,
    duration_lower_bound,
    shortest_duration,
    worst_excess,
)

__all__ = ["DEFAULT_SETTLE", "DEFAULT_SIGMA", "JointLimitWarning", "reach"]

#: Longest movement time [s] the search for the shortest duration within limits considers.
MAX_SEARCHED_DURATION = 1e6


class JointLimitWarning(UserWarning):
    """A planned motion leaves the arm's joint limits on the way (the law itself knows no limits)."""


def reach(
    start: ArrayLike,
    goal: ArrayLike | None = None,
    duration: float | None = None,
    sigma: ArrayLike | str | None = None,
    weights: ArrayLike | None = None,
    arm: Any | None = None,
    settle: float | None = None,
    lag: ArrayLike | None = None,
    rate: float = DEFAULT_RATE,
    aim: str = "goal",
    goal_hand: ArrayLike | None = None,
    goal_orientation: ArrayLike | None = None,
    preset: Any = None,
    max_velocity: ArrayLike | None = None,
    max_acceleration: ArrayLike | None = None,
    max_jerk: ArrayLike | None = None,
    dtype: str = "float64",
) -> Motion:
    """Noise-free closed-loop motion of the minimum-variance law (eq. 44) plus the settling phase.

    Parameters
    ----------
    start, goal : array_like, shape (n,) or (B, n)
        Start and goal joint positions [rad]. The arm starts at rest. A batch gives B motions at once.
    duration : float or None
        Movement time t_f [s] > 0 of the optimal law. None (with limits) picks the shortest t_f at which the
        motion respects every limit, sigma, weights, lag and settle kept as given (:mod:`mvreach.planning.limits`).
    sigma : float or array_like, shape (n,) or (B, n), or "auto"
        Variance scale factors sigma_i > 0 (eq. 39); default :data:`DEFAULT_SIGMA`. ``"auto"`` picks them from
        the paper's table (planar two-link arms) or 7-DOF mapping; it needs ``arm``.
    weights : array_like, shape (2n,) or (B, 2n), optional
        ``diag(D)`` of the cost (12), positions first; default :func:`mvreach.core.weights.default_weights`.
        With ``lag > 0`` also (3n,) / (B, 3n), accelerations last (:func:`mvreach.core.weights.check_weights`).
    arm : Arm, optional
        Fills ``Motion.hand`` by forward kinematics and enables ``sigma="auto"`` and ``goal_hand``. With an
        arm, start and goal must lie within its joint limits (``ValueError`` otherwise); a motion that
        leaves the limits on the way is returned unchanged with a :class:`JointLimitWarning` saying which
        joints and by how much (mvreach reports, it never clips).
    settle : float
        Settling time T_s [s] after t_f (:mod:`mvreach.core.settle`); default :data:`DEFAULT_SETTLE`. With 0
        the motion ends at t_f, at the goal but generally still moving; a nonzero T_s must be at least
        :data:`mvreach._checks.MIN_SETTLE_RATIO` (1e-6) x t_f (``ValueError`` below: see there why).
    lag : float or array_like, shape (n,) or (B, n)
        Time constant [s] >= 0 of a first-order lag between the law's command and the joint acceleration,
        ``d(qdd)/dt = (u - qdd) / lag``, with the signal-dependent noise on u: the minimum-variance law of that
        third-order plant (docs/lag_law.md) starts with zero acceleration and finite jerk. 0 (the default) is
        the paper's law exactly.
    rate : float
        Sampling rate [Hz] > 0.
    aim : {"goal", "paper"}
        ``"goal"`` aims the law so that the arm ends at rest exactly at ``goal``; ``"paper"`` aims it at
        ``goal`` itself, as the paper does, so the arm stops short.
    goal_hand : array_like, shape (d,), optional
        A hand-space goal [m] (d = 2 planar, 3 spatial) instead of ``goal``: the goal posture is solved by
        inverse kinematics from ``start`` within the joint limits (:func:`mvreach.arms.ik.solve_ik`); an
        unreachable target raises ``ValueError`` naming it. Needs ``arm`` and one start posture.
    goal_orientation : array_like, shape (3, 3), optional
        Hand orientation (rotation matrix) to reach with ``goal_hand``, for arms with a pose (``fk_pose``).
    preset : str, path or Preset, optional
        Parameters fitted to human reaches (:mod:`mvreach.planning.preset`): ``"human"`` is the one shipped with the
        package, fitted on the UE-ADL recordings. It sets sigma per joint group (shoulder, elbow, the rest: from
        the arm's ``shoulder_joints`` and ``elbow_joint``, or the HumanArm layout for 7 joints), the weights,
        the lag and the settling time ``duration * f / (1 - f)`` for its settling share f. Arguments given
        explicitly (``sigma``, ``weights``, ``lag``, ``settle``) override the preset's.
    max_velocity, max_acceleration, max_jerk : float or array_like, shape (n,), optional
        Limits [rad/s, rad/s^2, rad/s^3] > 0 (``inf`` for none) on the continuous motion, between its samples
        and in the settling phase too, whatever the rate (:func:`mvreach.planning.limits.continuous_peaks`).
        With ``arm``, a limit not given defaults to the arm's own (``arm.max_velocity`` etc., e.g. the URDF's
        ``<limit velocity=...>``). A ``duration`` whose motion breaks a limit raises ``ValueError`` naming the
        joint, the limit, the value reached and the shortest duration that respects them all.
        ``max_jerk`` needs ``lag > 0``: the paper's law steps its acceleration at t = 0. With
        ``duration=None`` and no ``settle`` given, the settling time keeps the paper's proportion 0.3 / 0.8 of t_f.
    dtype : {"float64", "float32"}
        Precision of the sampled q, qd, qdd, qddd (computed in float64 either way); float32 halves the memory
        of large batches.

    Returns
    -------
    Motion
        ``q``, ``qd``, ``qdd``, ``qddd`` of shape (N, n), or (B, N, n) for batched input.

    Notes
    -----
    Measured (``make bench``, 2 cores): one 7-joint motion at 1 kHz over 1.3 s takes 0.05 ms p50 when replanned
    with the settings of a recent call (its unit profiles are reused) and 0.29 ms idle / 0.26 ms with 3
    busy-loop processes running with new ones (a single motion runs on the calling thread); with a 0.05 s lag
    1.8 ms idle, 2.4 ms busy.

    Examples
    --------
    >>> import mvreach as mr
    >>> motion = mr.reach([0.0, 1.0], [0.5, 1.4], duration=0.8, sigma=0.2)
    >>> bool(abs(motion.q[-1] - [0.5, 1.4]).max() < 1e-9 and abs(motion.qd[-1]).max() == 0.0)
    True
    """
    start_array = as_positions("start", start)
    if arm is not None:
        has_attributes("arm", arm, ("n_joints", "joint_names", "limits", "fk"), "an Arm (PlanarArm, HumanArm, UrdfArm)")
    goal = _resolve_goal(arm, start_array, goal, goal_hand, goal_orientation)
    goal_array = as_positions("goal", goal, n_joints=start_array.shape[-1])
    if arm is not None:
        _check_arm_postures(arm, start_array, goal_array)
    n_joints = start_array.shape[-1]
    start_b, goal_b = broadcast_postures(start_array, goal_array)
    limits = check_rate_limits(max_velocity, max_acceleration, max_jerk, n_joints, arm)
    if duration is None and limits is None:
        raise TypeError(
            "duration is required: the movement time t_f [s] > 0 (or give max_velocity / max_acceleration / "
            "max_jerk, or an arm that declares them, to pick the shortest duration within those limits)"
        )
    t_f = None if duration is None else positive_scalar("duration", duration)
    # the settling time scales with t_f for a preset, and when the duration is searched (the paper's 0.3 / 0.8)
    settle_per_second = PAPER_SETTLE_SHARE if duration is None and settle is None else None
    if preset is not None:
        sigma, weights, lag, preset_settle_per_second = _preset_arguments(preset, arm, n_joints, sigma, weights, lag)
        settle_per_second = preset_settle_per_second if settle is None else None
    sigma = DEFAULT_SIGMA if sigma is None else sigma
    t_s = positive_scalar("settle", DEFAULT_SETTLE if settle is None else settle, allow_zero=True)
    names = (tuple(getattr(arm, "joint_names", ())) or None) if arm is not None else None
    if isinstance(sigma, str):
        sigma = _auto_sigma(sigma, arm, start_b, goal_b)
    batched = start_array.ndim == 2 or goal_array.ndim == 2
    problem = Rollout.from_postures(start_b, goal_b, batched, sigma, weights, lag, rate, aim, dtype, names)
    if limits is not None and limits.has_jerk and not np.any(problem.lag > 0.0):
        raise ValueError(
            "max_jerk needs lag > 0: the paper's law (lag = 0) steps its acceleration at t = 0, an unbounded "
            "jerk; give lag= (e.g. 0.05 s) for a smooth onset with finite jerk"
        )

    def plan(movement_time: float) -> Motion:
        settling = t_s if settle_per_second is None else settle_per_second * movement_time
        return problem.sample(movement_time, settling)

    if limits is None:
        assert t_f is not None
        batch_motion = plan(t_f)
    else:
        amplitude = np.abs(problem.goal - problem.start).max(axis=0)
        planner = (plan, lambda motion: continuous_peaks(problem, motion))
        batch_motion = _plan_within_limits(
            planner, t_s, settle_per_second, t_f, limits, amplitude, problem.sigma, names
        )
    if arm is not None:
        batch_motion = replace(batch_motion, hand=_hand_path(arm, batch_motion.q))
        _warn_limit_violations(arm, batch_motion.q)
    return batch_motion if problem.batched else batch_motion.first()


def _plan_within_limits(
    planner: tuple[Callable[[float], Motion], Callable[[Motion], FloatArray]],
    settle: float,
    settle_per_second: float | None,
    duration: float | None,
    limits: RateLimits,
    amplitude: FloatArray,
    sigma: FloatArray,
    joint_names: tuple[str, ...] | None,
) -> Motion:
    """The motion planned at ``duration``, checked against ``limits``; with ``duration`` None, at the
    shortest duration that respects them (:func:`mvreach.planning.limits.shortest_duration`). ``planner`` is
    (plan: movement time -> Motion, peaks: Motion -> its continuous peaks (3, n),
    :func:`mvreach.planning.limits.continuous_peaks`): limits hold between the samples too."""
    plan, peaks_of = planner

    def excess(movement_time: float) -> float:
        try:
            motion = plan(movement_time)
        except ValueError:  # too short to land
            return np.inf
        return worst_excess(peaks_of(motion), limits)[0]

    def search() -> float:
        fixed_settle = settle if settle_per_second is None else 0.0
        lower = duration_lower_bound(amplitude, limits, fixed_settle, settle_per_second or 0.0)
        if not lower <= MAX_SEARCHED_DURATION:  # also inf, from limits as small as 5e-324
            raise ValueError(
                f"the limits need a movement time of at least {lower:.4g} s (amplitude / max_velocity, "
                "2 sqrt(amplitude / max_acceleration), (32 amplitude / max_jerk)^(1/3)), beyond the "
                f"{MAX_SEARCHED_DURATION:g} s searched: raise the limits or give a duration"
            )
        upper = MAX_DURATION_OVER_SIGMA * float(sigma.max())
        found = shortest_duration(excess, lower, max(upper, 2.0 * lower))
        if found is None:
            peaks = peaks_of(plan(max(upper, 2.0 * lower)))
            raise ValueError(
                f"no duration up to {max(upper, 2.0 * lower):.4g} s keeps every joint within its limits with these "
                f"sigma, weights and lag: there {describe_break(peaks, limits, joint_names)}. The law's own time "
                "scale is sigma: a larger sigma (or a lag) slows it down"
            )
        return found

    if duration is None:
        return plan(search())
    motion = plan(duration)
    peaks = peaks_of(motion)
    if worst_excess(peaks, limits)[0] > 1.0 + RELATIVE_TOLERANCE:
        raise ValueError(
            f"duration = {duration:g} s breaks a limit: {describe_break(peaks, limits, joint_names)}; the shortest "
            f"duration that respects every limit is {_round_up(search()):.6g} s (duration=None, or no --duration "
            "on the command line, plans at it)"
        )
    return motion


def _round_up(value: float, digits: int = 6) -> float:
    """``value`` rounded up at its ``digits``-th significant digit (a quoted shortest duration stays feasible)."""
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(value)))
    return math.ceil(value * scale) / scale


def _preset_arguments(
    preset: Any, arm: Any, n_joints: int, sigma: Any, weights: Any, lag: Any
) -> tuple[Any, Any, Any, float]:
    """(sigma, weights, lag) from ``preset``, keeping the ones given explicitly (not None), and the preset's
    settling time per second of movement time."""
    from mvreach.planning.preset import Preset, load_preset

    if isinstance(preset, str | os.PathLike):
        preset = load_preset(preset)
    if not isinstance(preset, Preset):
        raise TypeError(f"preset must be a name such as 'human', a preset file path or a Preset, got {preset!r}")
    shoulder = tuple(getattr(arm, "shoulder_joints", ()) or ()) or None
    elbow = getattr(arm, "elbow_joint", None) if shoulder else None
    if sigma is None:  # the preset's sigma per group (shoulder, elbow, distal): the arm must say which joint is which
        try:
            sigma = preset.sigma(n_joints, shoulder, elbow)
        except ValueError as error:
            if shoulder is not None:
                raise
            what = f"{type(arm).__name__} with {n_joints} joints" if arm is not None else f"{n_joints} joints"
            raise ValueError(
                f"preset: its sigma is per joint group (shoulder, elbow, distal), and which joint is which is not "
                f"known for {what} (HumanArm, the Panda and human_urdf arms declare it; 7 joints without an arm "
                "are taken as HumanArm's); pass sigma (one number or one per joint), which overrides the preset's"
            ) from error
    lag = preset.lag if lag is None else lag
    if weights is None:
        weights = preset.weights(n_joints)
        if not np.any(np.asarray(lag) > 0.0):  # a lag of 0 given over a lagged preset: no acceleration weights
            weights = weights[: 2 * n_joints]
    return sigma, weights, lag, preset.settle_per_second


def _hand_path(arm: object, q: FloatArray) -> FloatArray:
    fk = getattr(arm, "fk", None)
    if fk is None or getattr(arm, "n_joints", None) != q.shape[-1]:
        raise TypeError(
            f"arm must be an Arm with fk() and n_joints = {q.shape[-1]} (PlanarArm, HumanArm, UrdfArm), "
            f"got {type(arm).__name__}"
        )
    flat = q.reshape(-1, q.shape[-1])
    if flat.shape[0] <= _FK_BLOCK:
        return np.asarray(fk(q))
    # in blocks: the temporaries of a vectorized fk stay in cache instead of being faulted in afresh each call
    first = np.asarray(fk(flat[:_FK_BLOCK]))
    hand = np.empty((flat.shape[0], *first.shape[1:]))
    hand[:_FK_BLOCK] = first
    for begin in range(_FK_BLOCK, flat.shape[0], _FK_BLOCK):
        hand[begin : begin + _FK_BLOCK] = fk(flat[begin : begin + _FK_BLOCK])
    return hand.reshape(*q.shape[:-1], *first.shape[1:])


#: Postures per forward-kinematics call of :func:`_hand_path`: the temporaries of a vectorized fk stay small
#: (measured with HumanArm's vectorized chain, 262,000 postures: 0.62 s in blocks of 4,096, 0.92 s in one call).
_FK_BLOCK = 4096


def _resolve_goal(
    arm: Any, start: FloatArray, goal: ArrayLike | None, goal_hand: ArrayLike | None, orientation: ArrayLike | None
) -> ArrayLike:
    """The goal posture: ``goal`` itself, or the inverse kinematics of ``goal_hand`` from ``start``."""
    if goal_hand is None:
        if orientation is not None:
            raise ValueError("goal_orientation needs goal_hand")
        if goal is None:
            raise TypeError("goal is required: joint positions, or goal_hand= (a hand position) with arm=")
        return goal
    if goal is not None:
        raise ValueError("give either goal (joint positions) or goal_hand (a hand position), not both")
    if arm is None:
        raise ValueError("goal_hand needs arm= to solve the inverse kinematics")
    if start.ndim != 1:
        raise ValueError(f"goal_hand works with one start posture of shape (n,), got start of shape {start.shape}")
    target = as_vector("goal_hand", goal_hand, size=getattr(arm, "hand_dim", None))
    if orientation is not None:
        orientation = as_float_array("goal_orientation", orientation)
        if orientation.shape != (3, 3):
            raise ValueError(f"goal_orientation must be a 3x3 rotation matrix, got shape {orientation.shape}")
    from mvreach.arms.ik import solve_ik

    return solve_ik(arm, target, start, target_orientation=orientation)


def _check_arm_postures(arm: Any, start: FloatArray, goal: FloatArray) -> None:
    from mvreach.arms.base import check_within_limits

    n_joints = getattr(arm, "n_joints", None)
    if n_joints != start.shape[-1]:
        raise ValueError(
            f"arm has {n_joints} joints but start has {start.shape[-1]}: give one position per joint of the arm"
        )
    check_within_limits(arm, "start", start)
    check_within_limits(arm, "goal", goal)


def _warn_limit_violations(arm: Any, q: FloatArray) -> None:
    from mvreach.arms.ik import leaves_limits, limit_violations

    tolerance = 1e-9  # [rad]: rounding, not a violation
    if not leaves_limits(arm, q, tolerance):  # the usual case, in one pass: no report to build
        return
    report = limit_violations(arm, q, tolerance)  # some joint leaves (leaves_limits is report.any, exactly)
    worst = np.max(report.overshoot.reshape(-1, q.shape[-1]), axis=0)
    details = ", ".join(f"{name} by {worst[arm.joint_names.index(name)]:.3g} rad" for name in report.joint_names)
    warn(
        f"the motion leaves the joint limits on the way: {details}. The law knows no limits; the motion is "
        "returned as planned (try a longer duration, other sigma or an intermediate goal)",
        JointLimitWarning,
    )


def _auto_sigma(sigma: str, arm: object | None, start: FloatArray, goal: FloatArray) -> FloatArray:
    if sigma != "auto":
        raise ValueError(f"sigma must be a positive number, an array of them, or 'auto'; got {sigma!r}")
    if arm is None:
        raise ValueError("sigma='auto' needs arm= (a PlanarArm with 2 links or a 7-DOF arm)")
    from mvreach import sigma as sigma_tables

    return sigma_tables.for_arm(arm, start, goal)
