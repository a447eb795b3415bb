"""Velocity, acceleration and jerk limits: checking a planned motion, and the shortest motion within them.

Two timings meet limits with ``duration=None``. The default, ``timing="shape"``, keeps the shape of the motion
at a reference duration and stretches its time (:mod:`mvreach.planning.time_scaling`): the shortest stretch is
the closed form :func:`limit_scale` of the reference's continuous peaks, so it always exists and is exactly
tight. ``timing="fixed-sigma"`` holds sigma, lag and weights as given and searches t_f
(:func:`shortest_duration`).

Peaks do not fall monotonically with the duration at fixed sigma (measured: the law's own time scale is sigma,
so once t_f / sigma is large a longer t_f no longer slows the joints down, and the peak acceleration and jerk
of the settling phase can rise again; 55 of 60 random settings had some non-monotone stretch). The search of
:func:`shortest_duration` therefore does not assume monotonicity: it walks up a geometric grid of durations
from a kinematic lower bound (5 % steps), refines the first feasible step on a 0.5 % grid, and bisects the
last 0.5 % step down to a relative width of 1e-7. It returns the shortest feasible duration up to windows of
feasibility narrower than the grid steps, and a feasible lower bound as it is.

Peaks are those of the continuous motion (:func:`continuous_peaks`), not of its samples: a motion at 10 Hz
reached 1.99 times its acceleration limit between three samples, and the jerk steps at t_f, between two samples
(issue 23). So the shortest duration does not depend on the output rate.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, positive_limits
from mvreach.core.motion import Motion
from mvreach.core.rollout import Rollout
from mvreach.core.sampling import accurate_step
from mvreach.core.settle import settle_peaks
from mvreach.planning.rules import SettleRule, TimingRule

#: Names of the three limits, in the order of :attr:`RateLimits.values`.
KINDS: tuple[str, ...] = ("velocity", "acceleration", "jerk")
UNITS: dict[str, str] = {"velocity": "rad/s", "acceleration": "rad/s^2", "jerk": "rad/s^3"}
#: A limit counts as respected up to this relative excess (rounding of the peaks).
RELATIVE_TOLERANCE = 1e-9
#: Grid steps of the duration search (ratios) and the final bisection width (relative).
_COARSE_STEP, _FINE_STEP, _BISECTION_WIDTH = 1.05, 1.005, 1e-7
#: The search gives up beyond t_f / sigma = this: the law's own time scale is sigma, and beyond about 30 sigma
#: a longer t_f no longer lowers its peaks (the motion is done early and the rest is a creep).
MAX_DURATION_OVER_SIGMA = 30.0
#: Longest movement time [s] the search for the shortest duration within limits considers.
MAX_SEARCHED_DURATION = 1e6


@dataclass(frozen=True)
class RateLimits:
    """Per-joint limits [rad/s, rad/s^2, rad/s^3]; ``inf`` where a joint has none.

    Attributes
    ----------
    values : ndarray, shape (3, n)
        Velocity, acceleration and jerk limits, in the order of :data:`KINDS`.
    """

    values: FloatArray

    @property
    def has_jerk(self) -> bool:
        """True when some joint has a finite jerk limit."""
        return bool(np.isfinite(self.values[2]).any())


def check_rate_limits(
    max_velocity: ArrayLike | None,
    max_acceleration: ArrayLike | None,
    max_jerk: ArrayLike | None,
    n_joints: int,
    arm: object | None = None,
) -> RateLimits | None:
    """Limits from the arguments (a scalar or one value per joint, each > 0), falling back on the arm's own
    ``max_velocity`` / ``max_acceleration`` / ``max_jerk`` where an argument is None. None when no limit is set.

    Each limit is checked by :func:`mvreach._checks.positive_limits` (real numbers > 0, ``inf`` for none; a
    scalar or shape (n,)); a bad one raises ``ValueError`` / ``TypeError`` naming ``max_<kind>`` (or
    ``arm.max_<kind>`` for the arm's own) and its unit.
    """
    if max_velocity is None and max_acceleration is None and max_jerk is None:
        if arm is None or all(getattr(arm, f"max_{kind}", None) is None for kind in KINDS):
            return None  # no limit given and none of the arm's own: nothing to check (the common case, at once)
    given = {"velocity": max_velocity, "acceleration": max_acceleration, "jerk": max_jerk}
    rows = []
    for kind, value in given.items():
        name = f"max_{kind}"
        if value is None and arm is not None:
            value = getattr(arm, name, None)
            name = f"arm.{name}"  # the arm's own limit: say where a bad one comes from
        if value is None:
            rows.append(np.full(n_joints, np.inf))
            continue
        rows.append(positive_limits(name, value, n_joints, UNITS[kind]))
    values = np.stack(rows)
    return RateLimits(values) if np.isfinite(values).any() else None


def peak_rates(qd: FloatArray, qdd: FloatArray, qddd: FloatArray) -> FloatArray:
    """Largest |qd|, |qdd|, |qddd| of every joint over all samples (and the batch), shape (3, n)."""
    n = qd.shape[-1]
    return np.stack([np.abs(x.reshape(-1, n)).max(axis=0) for x in (qd, qdd, qddd)])


def continuous_peaks(problem: Rollout, motion: Motion) -> FloatArray:
    """Largest |qd|, |qdd|, |qddd| of every joint over the whole continuous ``motion`` (and the batch), (3, n).

    Not only at its samples, whatever the rate. The movement phase [0, t_f] is read on an even grid through
    t_f at most :data:`CHECK_SPACING` accurate Runge-Kutta steps apart (25 samples per sigma for the paper's
    default weights) with at least :data:`_MIN_CHECK_INTERVALS` intervals: the motion's own samples when they
    are such a grid (t_f a sample time), else the motion sampled again on one; each peak between two
    grid samples is refined by the Hermite interpolant through the sampled values and derivatives (velocity:
    quintic, acceleration: cubic, :func:`_hermite_peaks`) or the parabola through three (jerk,
    :func:`_refined_peaks`). The settling phase's peaks
    are exact (:func:`mvreach.core.settle.settle_peaks`, from the state at t_f), the jerk's step at t_f included.
    ``motion`` is ``problem.sample(motion.duration, motion.settle)``, (B, N, n).
    """
    t_f, settle = motion.duration, motion.settle
    intervals = check_intervals(problem, t_f, problem.rate)
    peaks = [peak_rates(motion.qd, motion.qdd, motion.qddd)]
    at_t_f = round(t_f * problem.rate)
    if (
        at_t_f >= intervals
        and abs(motion.t[min(at_t_f, motion.t.shape[0] - 1)] - t_f) <= 1e-12 * max(1.0, t_f)
        and (at_t_f < motion.t.shape[0] - 1 or settle == 0.0)
    ):  # t_f is one of the motion's own samples, and they are fine enough
        own = slice(0, at_t_f + 1)
        peaks.append(_phase_peaks(motion.qd[:, own], motion.qdd[:, own], motion.qddd[:, own], settle, t_f))
        return np.asarray(np.max(peaks, axis=0), dtype=np.float64)
    rows = max(1, _CHECK_VALUES // ((intervals + 1) * motion.n_joints))
    for first in range(0, problem.start.shape[0], rows):
        part = slice(first, first + rows)
        # aimed at the goal itself (amplitude start - goal) at any t_f; rescaled to the motion's amplitude
        check = replace(
            problem, start=problem.start[part], goal=problem.goal[part], sigma=problem.sigma[part],
            lag=problem.lag[part], weights=problem.weights[part], rate=intervals / t_f, land=False,
            dtype=np.float64,
        ).sample(t_f, 0.0)  # fmt: skip
        reached = problem.start[part] - problem.goal[part]
        aimed = problem.start[part] - motion.target[part]
        scale = np.divide(aimed, reached, out=np.zeros_like(aimed), where=reached != 0.0)[:, None, :]
        peaks.append(_phase_peaks(check.qd * scale, check.qdd * scale, check.qddd * scale, settle, t_f))
    return np.asarray(np.max(peaks, axis=0), dtype=np.float64)


def check_intervals(problem: Rollout, t_f: float, rate: float) -> int:
    """Intervals of the check grid of :func:`continuous_peaks` over [0, t_f] (t_f [s]) for a motion of ``problem``
    sampled at ``rate`` [Hz] (0: any rate): at most :data:`CHECK_SPACING` accurate Runge-Kutta steps apart, at
    least :data:`_MIN_CHECK_INTERVALS` and at least the motion's own intervals."""
    spacing = CHECK_SPACING * float(accurate_step(problem.sigma, problem.weights, problem.lag).min())
    intervals = max(_MIN_CHECK_INTERVALS, math.ceil(t_f * rate - 1e-9))
    return max(intervals, min(math.ceil(t_f / spacing - 1e-9), _MAX_CHECK_INTERVALS))


def _phase_peaks(qd: FloatArray, qdd: FloatArray, qddd: FloatArray, settle: float, t_f: float) -> FloatArray:
    """Peaks (3, n) of the movement phase sampled on an even grid through t_f [s] (B, M, n each, the last sample
    at t_f), refined between samples (:func:`_hermite_peaks` for the velocity and the acceleration, whose
    derivatives are sampled too; :func:`_refined_peaks` for the jerk), and of the settling phase of ``settle``
    [s] that follows it."""
    spacing = t_f / max(qd.shape[1] - 1, 1)
    velocity = _hermite_peaks(qd, qdd, qddd, spacing, True)
    acceleration = _hermite_peaks(qdd, qddd, qddd, spacing, False)
    peaks: FloatArray = np.stack([velocity, acceleration, _refined_peaks(qddd)]).max(axis=1)
    if settle > 0.0:
        peaks = np.maximum(peaks, settle_peaks(qd[:, -1], qdd[:, -1], settle).max(axis=1))
    return peaks


#: Spacing of the check grid of :func:`continuous_peaks`, in accurate Runge-Kutta steps
#: (:func:`mvreach.core.sampling.accurate_step`).
CHECK_SPACING = 4.0
#: Fewest check-grid intervals over [0, t_f] (a t_f much shorter than sigma is still sampled finely).
_MIN_CHECK_INTERVALS = 64
#: Most check-grid intervals over [0, t_f] (more only at a finer rate of the motion itself): reached beyond
#: t_f / sigma of about 10,000 with the default weights, where the motion is a steady exponential long before t_f.
_MAX_CHECK_INTERVALS = 2**18
#: Values per array of one check batch (the batch is checked in parts of at most this size: 16 MB each).
_CHECK_VALUES = 2**21


@nb.njit(cache=True)
def _refined_peaks(values):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Largest |value| (B, n) of samples (B, M, n) on an even grid and of the parabolas through each three
    neighbours whose top lies between the outer two (the peak between two samples, to third order in the
    spacing)."""
    batch, count, n = values.shape
    out = np.zeros((batch, n))
    for b in range(batch):
        for j in range(n):
            peak = 0.0
            for k in range(count):
                peak = max(peak, abs(float(values[b, k, j])))
            for k in range(1, count - 1):  # in float64 for float32 samples too
                left, middle = abs(float(values[b, k - 1, j])), abs(float(values[b, k, j]))
                right = abs(float(values[b, k + 1, j]))
                curvature, slope = 2.0 * middle - left - right, right - left
                if curvature > 0.0 and abs(slope) <= 2.0 * curvature:
                    peak = max(peak, middle + slope * slope / (8.0 * curvature))
            out[b, j] = peak
    return out


#: Smallest time scale k: a motion so small that its limits would allow it in under 1 / 1000 of its shape
#: duration (an amplitude below about 1e-6 of what the limits allow in that time) is planned at this scale, its
#: limits then kept with room; one that does not move at all is planned at it too.
MIN_SCALE = 1e-3
#: The power of k by which each kind of peak (velocity, acceleration, jerk) falls when time is stretched by k.
_POWERS = np.array([1.0, 2.0, 3.0])


def limit_scale(peaks: FloatArray, limits: RateLimits) -> float:
    """The smallest time scale k with every peak / k^p within its limit: the largest of ``peak_v / v_max``,
    ``(peak_a / a_max)^(1/2)`` and ``(peak_j / j_max)^(1/3)`` over the joints (and :data:`MIN_SCALE`).

    Parameters
    ----------
    peaks : ndarray, shape (3, n)
        Continuous peaks |qd|, |qdd|, |qddd| of the reference motion [rad/s, rad/s^2, rad/s^3]
        (:func:`mvreach.planning.limits.continuous_peaks`).
    limits : RateLimits
        The limits (3, n); ``inf`` where a joint has none.

    Returns
    -------
    float
        k > 0 (dimensionless): the reference stretched by k reaches ``peaks / k^(1, 2, 3)``.

    Examples
    --------
    >>> import numpy as np
    >>> limits = RateLimits(np.array([[1.0], [4.0], [np.inf]]))
    >>> limit_scale(np.array([[0.5], [16.0], [100.0]]), limits)
    2.0
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # limits as small as 5e-324
        ratio = np.where(np.isfinite(limits.values), peaks / limits.values, 0.0)
        scales = ratio ** (1.0 / _POWERS[:, None])
    return max(float(np.max(scales, initial=0.0)), MIN_SCALE)


def shape_message(scale: float, duration: float, settle: float) -> str:
    """The part of a limit break's message that names the shortest motion of the same shape: ``scale`` = k of
    the motion of movement time ``duration`` [s] and settling time ``settle`` [s], and how to plan it."""
    if not scale * duration <= MAX_SEARCHED_DURATION:
        return (
            f"the same shape would need t_f = {scale * duration:.4g} s (stretched {scale:.4g} times), beyond the "
            f"{MAX_SEARCHED_DURATION:g} s planned: raise the limits"
        )
    shortest = _round_up(scale * duration)
    return (
        f"the shortest motion of the same shape has t_f = {shortest:.6g} s (+ {scale * settle:.4g} s settling): "
        f"the same motion {distinct_numbers(scale, 1.0, 6)[0]} times slower, sigma, lag and the settling time scaled "
        "with it; plan it with "
        f"duration=None, shape_duration={duration!r}, settle={settle!r}"
    )


def check_stretch(scale: float, shape_duration: float) -> None:
    """Refuse (``ValueError`` naming the limits) a stretch of the shape at ``shape_duration`` [s] by ``scale``
    beyond :data:`MAX_SEARCHED_DURATION` (limits as small as 1e-9, or 5e-324: k inf)."""
    if not scale * shape_duration <= MAX_SEARCHED_DURATION:
        raise ValueError(
            f"the limits need a movement time of {scale * shape_duration:.4g} s for the shape at shape_duration = "
            f"{shape_duration:g} s (stretched {scale:.4g} times), beyond the {MAX_SEARCHED_DURATION:g} s planned: "
            "raise the limits"
        )


@nb.njit(cache=True, inline="always")
def _hermite_slope(f0, d0, c0, f1, d1, c1, quintic, x):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(value, derivative) at x in [0, 1] of the Hermite interpolant on one interval in units of its length:
    values f, derivatives d and (quintic) second derivatives c at both ends; cubic without them."""
    if quintic:
        gap_p, gap_v, gap_a = f1 - f0 - d0 - 0.5 * c0, d1 - d0 - c0, c1 - c0
        c3 = 10.0 * gap_p - 4.0 * gap_v + 0.5 * gap_a
        c4 = -15.0 * gap_p + 7.0 * gap_v - gap_a
        c5 = 6.0 * gap_p - 3.0 * gap_v + 0.5 * gap_a
        value = f0 + x * (d0 + x * (0.5 * c0 + x * (c3 + x * (c4 + x * c5))))
        return value, d0 + x * (c0 + x * (3.0 * c3 + x * (4.0 * c4 + x * 5.0 * c5)))
    a2 = 3.0 * (f1 - f0) - 2.0 * d0 - d1
    a3 = 2.0 * (f0 - f1) + d0 + d1
    return f0 + x * (d0 + x * (a2 + x * a3)), d0 + x * (2.0 * a2 + 3.0 * x * a3)


#: Pieces of a sample interval in which :func:`_hermite_peaks` looks for a sign change of the slope.
_HERMITE_PIECES = 4


@nb.njit(cache=True)
def _hermite_peaks(values, slopes, curvatures, spacing, quintic):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Largest |value| (B, n) of samples (B, M, n) on an even grid of ``spacing`` [s] and, between each two, of
    the Hermite interpolant through the values and their sampled derivatives ``slopes`` (cubic, error of fourth
    order in the spacing) and ``curvatures`` (``quintic``: sixth order). Its extrema are the zeros of its
    derivative, found by bisection in each quarter of an interval where that changes sign (to 1e-15 of it)."""
    batch, count, n = values.shape
    out = np.zeros((batch, n))
    for b in range(batch):
        for j in range(n):
            peak = 0.0
            for k in range(count):
                peak = max(peak, abs(float(values[b, k, j])))
            for k in range(count - 1):
                f0, f1 = float(values[b, k, j]), float(values[b, k + 1, j])
                d0, d1 = spacing * float(slopes[b, k, j]), spacing * float(slopes[b, k + 1, j])
                c0 = c1 = 0.0
                if quintic:
                    c0 = spacing * spacing * float(curvatures[b, k, j])
                    c1 = spacing * spacing * float(curvatures[b, k + 1, j])
                left, left_slope = 0.0, d0
                for piece in range(1, _HERMITE_PIECES + 1):
                    right = piece / _HERMITE_PIECES
                    right_slope = _hermite_slope(f0, d0, c0, f1, d1, c1, quintic, right)[1]
                    if left_slope * right_slope < 0.0:
                        low, high, low_slope = left, right, left_slope
                        for _ in range(50):
                            middle = 0.5 * (low + high)
                            slope = _hermite_slope(f0, d0, c0, f1, d1, c1, quintic, middle)[1]
                            if slope * low_slope > 0.0:
                                low, low_slope = middle, slope
                            else:
                                high = middle
                        peak = max(peak, abs(_hermite_slope(f0, d0, c0, f1, d1, c1, quintic, 0.5 * (low + high))[0]))
                    left, left_slope = right, right_slope
            out[b, j] = peak
    return out


def worst_excess(peaks: FloatArray, limits: RateLimits) -> tuple[float, int, int]:
    """(largest peak / limit, kind index, joint index) over the joints and kinds that have a limit."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # limits as small as 5e-324
        ratio = np.where(np.isfinite(limits.values), peaks / limits.values, 0.0)
    kind, joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return float(ratio[kind, joint]), int(kind), int(joint)


def duration_lower_bound(amplitude: FloatArray, limits: RateLimits, settle: float, settle_share: float) -> float:
    """A movement time t_f [s] below which no motion of the amplitudes (n,) [rad] over the whole time
    ``t_f + settle + settle_share t_f`` can respect the limits.

    With a settling phase the motion is rest to rest: A / v_max, 2 sqrt(A / a_max) and (32 A / j_max)^(1/3)
    bound the whole time (bang-bang velocity, acceleration and jerk). Without one (both 0) it starts at rest
    (with zero acceleration where a jerk limit needs a lag) and ends at t_f still moving: A / v_max,
    sqrt(2 A / a_max) and (6 A / j_max)^(1/3) (full acceleration, or full jerk, all the way)."""
    velocity, acceleration, jerk = limits.values
    free_end = settle == 0.0 and settle_share == 0.0
    acceleration_factor, jerk_factor = (2.0, 6.0) if free_end else (4.0, 32.0)
    with np.errstate(over="ignore", divide="ignore"):  # limits as small as 5e-324 give inf: refused by reach
        bounds = np.concatenate(
            [
                amplitude / velocity,
                np.sqrt(acceleration_factor * amplitude / acceleration),
                np.cbrt(jerk_factor * amplitude / jerk),
            ]
        )
    total = float(np.max(bounds, initial=0.0))
    return max((total - settle) / (1.0 + settle_share), 0.01 * total, 1e-3)


def search_interval(amplitude: FloatArray, limits: RateLimits, settle: SettleRule, sigma: FloatArray) -> TimingRule:
    """The interval [lower, upper] of t_f [s] the search for the shortest duration walks, as a timing rule
    without a fixed duration (:class:`~mvreach.planning.rules.TimingRule`).

    ``lower`` is :func:`duration_lower_bound` for the amplitudes (n,) [rad] and the settling rule; ``upper``
    the larger of :data:`MAX_DURATION_OVER_SIGMA` x the largest of ``sigma`` (B, n) and 2 x ``lower``.
    """
    lower = duration_lower_bound(amplitude, limits, settle.seconds, settle.settle_share)
    upper = max(MAX_DURATION_OVER_SIGMA * float(sigma.max()), 2.0 * lower)
    return TimingRule(None, lower, upper, method="fixed-sigma")


def plan_within_limits(
    plan: Callable[[float], Motion],
    peaks_of: Callable[[Motion], FloatArray],
    timing: TimingRule,
    limits: RateLimits,
    joint_names: tuple[str, ...] | None,
) -> Motion:
    """The motion planned at the fixed duration of ``timing``, checked against ``limits``; without one
    (``timing="fixed-sigma"``), at the shortest duration that respects them with sigma, lag and weights held as
    given (:func:`shortest_duration`) in the interval of ``timing``.

    ``plan`` maps a movement time t_f [s] to its Motion, ``peaks_of`` a Motion to its continuous peaks (3, n)
    (:func:`continuous_peaks`): limits hold between the samples too. A fixed duration that breaks a limit raises
    ``ValueError`` naming the joint, the limit, the value reached and the shortest motion of the same shape (the
    closed form :func:`limit_scale` of its own peaks, with how to plan it), and with ``timing="fixed-sigma"`` also
    the shortest duration the search finds with sigma held fixed.

    What the fixed-sigma search guarantees: the duration it returns respects every limit (to
    :data:`RELATIVE_TOLERANCE`), and no duration on its grid below it does (5 % steps from the kinematic bound,
    0.5 % steps in the last one, bisection to 1e-7 relative): it is the shortest up to windows of feasibility
    narrower than those steps, since the peaks are not monotone in t_f. Below the kinematic bound it looks
    nowhere: a feasible bound is returned as it is. It can refuse limits that the default shape-keeping timing
    meets (beyond :data:`MAX_DURATION_OVER_SIGMA` sigma a longer t_f no longer slows the law).
    """
    lower, upper = timing.lower, timing.upper

    def excess(movement_time: float) -> float:
        try:
            motion = plan(movement_time)
        except ValueError:  # too short to land
            return np.inf
        return worst_excess(peaks_of(motion), limits)[0]

    def search() -> float:
        assert lower is not None and upper is not None  # a fixed-sigma timing has its interval
        if not lower <= MAX_SEARCHED_DURATION:  # also inf, from limits as small as 5e-324
            raise ValueError(
                f"the limits need a movement time of at least {lower:.4g} s (amplitude / max_velocity, "
                "2 sqrt(amplitude / max_acceleration), (32 amplitude / max_jerk)^(1/3)), beyond the "
                f"{MAX_SEARCHED_DURATION:g} s searched with sigma held fixed: raise the limits, give a duration, "
                f"or {SHAPE_WAY_OUT}"
            )
        found = shortest_duration(excess, lower, upper)
        if found is None:
            peaks = peaks_of(plan(upper))
            raise ValueError(
                f"no duration up to {upper:.4g} s keeps every joint within its limits with these "
                f"sigma, weights and lag held fixed (timing='fixed-sigma'): there "
                f"{describe_break(peaks, limits, joint_names)}. The law's own time scale is sigma: a larger sigma "
                f"(or a lag) slows it down; or {SHAPE_WAY_OUT}"
            )
        return found

    duration = timing.duration
    if duration is None:
        return plan(search())
    motion = plan(duration)
    peaks = peaks_of(motion)
    if worst_excess(peaks, limits)[0] > 1.0 + RELATIVE_TOLERANCE:
        given = "the preset's natural duration " if timing.source == "natural" else "duration = "
        message = (
            f"{given}{duration:g} s breaks a limit: {describe_break(peaks, limits, joint_names)}; "
            f"{shape_message(limit_scale(peaks, limits), duration, motion.settle)}"
        )
        if lower is not None:
            message += (
                f". With sigma, lag and weights held fixed the shortest duration that respects every limit is "
                f"{_round_up(search()):.6g} s (with settle={motion.settle!r}; timing='fixed-sigma', duration=None "
                "plans the shortest with the settling time a share of it)"
            )
        raise ValueError(message)
    return motion


#: How a refusal of the fixed-sigma search points to the default timing, which meets any limits.
SHAPE_WAY_OUT = (
    "use the default timing='shape', which keeps the motion's shape at shape_duration and stretches its time "
    "(sigma and lag with it) to meet any limits exactly"
)


def _round_up(value: float, digits: int = 6) -> float:
    """``value`` rounded up at its ``digits``-th significant digit (a quoted shortest duration stays feasible)."""
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(value)))
    return math.ceil(value * scale) / scale


def shortest_duration(
    excess: Callable[[float], float], lower: float, upper: float, progress: Callable[[float], None] | None = None
) -> float | None:
    """Smallest t_f in [lower, upper] with ``excess(t_f) <= 1 + RELATIVE_TOLERANCE`` (see the module docstring).

    ``excess`` returns the largest peak / limit of the motion planned with movement time t_f (inf where no
    motion can be planned). Returns None when no grid point up to ``upper`` is feasible.
    """

    def feasible(t: float) -> bool:
        return excess(t) <= 1.0 + RELATIVE_TOLERANCE

    below, t = None, lower
    while not feasible(t):
        below, t = t, t * _COARSE_STEP
        if t > upper:
            return None
    if below is None:  # already feasible at the lower bound: no shorter motion can exist
        return t
    t_fine = below
    for _ in range(math.ceil(math.log(t / below) / math.log(_FINE_STEP))):
        candidate = min(t_fine * _FINE_STEP, t)
        if feasible(candidate):
            t = candidate
            break
        below = t_fine = candidate
    while t - below > _BISECTION_WIDTH * t:
        middle = 0.5 * (below + t)
        if feasible(middle):
            t = middle
        else:
            below = middle
    return t


def describe_break(peaks: FloatArray, limits: RateLimits, joint_names: tuple[str, ...] | None) -> str:
    """'joint NAME reaches 4.89 rad/s, 125 % above its velocity limit 2.175 rad/s' for the worst excess.

    The value reached is printed with as many significant digits (4 at least) as it takes to differ from the
    limit printed with the same digits, so a value just above its limit never reads as equal to it; the excess
    is given relative to the limit."""
    _, kind, joint = worst_excess(peaks, limits)
    name = joint_names[joint] if joint_names else f"joint{joint + 1}"  # as in mvreach.export
    label = KINDS[kind]
    value, limit = float(peaks[kind, joint]), float(limits.values[kind, joint])
    shown, bound = distinct_numbers(value, limit)
    return (
        f"joint {name!r} reaches {shown} {UNITS[label]}, {_percent(value / limit - 1.0)} above its {label} limit "
        f"{bound} {UNITS[label]}"
    )


def distinct_numbers(value: float, limit: float, digits: int = 4) -> tuple[str, str]:
    """``value`` and ``limit`` printed with ``digits`` significant digits, or more until they differ (17 at most:
    distinct floats then differ)."""
    for count in range(digits, 18):
        shown, bound = f"{value:.{count}g}", f"{limit:.{count}g}"
        if shown != bound:
            return shown, bound
    return repr(value), repr(limit)


def _percent(share: float) -> str:
    """A relative excess as a percentage with 3 significant digits (``'1.2e-05 %'`` for tiny ones)."""
    return f"{100.0 * share:.3g} %"
