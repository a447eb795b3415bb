"""Checks of a spec's motions before any work starts: a shard's memory, and probe motions at the spec's extremes.

:func:`mvreach.reach` checks its arguments in several places (the settings of the law, the settling time
against the duration, landing against sigma), so the spec is not checked again by hand here: a few probe
motions are planned, in the calling process, exactly as a shard plans its motions
(:func:`mvreach.dataset.motions.plan_motions`), at the shortest and the longest duration and the smallest and
the largest sigma of the spec. A value reach refuses (a lag or settling time too short, a rate too low or too
high for sigma, zero weights, a duration too short to land, ...) is refused there, as a :class:`SpecError`
naming the spec field, instead of once per shard inside the workers.

A spec planned within limits without a duration has no longest duration to bound a shard's memory with: its two
corner probes (opposite corners of the boxes, the smallest and the largest sigma) and :data:`LIMIT_PROBE_DRAWS`
motions drawn from the spec are resolved first, and the longest of their stretched movement times
(:meth:`~mvreach.planning.problem.ReachProblem.time_scale`, computed without sampling the stretched motion) stands
for every motion's. That is an estimate, not a bound: a shard may hold a longer motion than any probe (with
``sigma = "auto"`` the largest stretch comes from a joint that barely moves, not from the largest movement). As
the estimate counts every motion of a shard at the longest, a shard's total is overestimated wherever the
stretches vary (their mean lies well below their maximum).
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from mvreach.arms.protocols import Arm
from mvreach.core.rollout import DEFAULT_SETTLE
from mvreach.dataset.draws import draw_motions
from mvreach.dataset.motions import motion_problems, plan_motions
from mvreach.dataset.spec_types import MAX_SHARDS, DatasetSpec, SpecError
from mvreach.planning.preset import load_preset
from mvreach.planning.problem import ReachProblem

__all__ = [
    "BYTES_PER_VALUE",
    "LIMIT_PROBE_DRAWS",
    "MAX_SHARD_BYTES",
    "NOISE_BYTES_PER_VALUE",
    "check_motion_rules",
    "check_shard_memory",
    "motion_bytes",
]

#: Most memory [bytes] a shard may be estimated to need in its worker (:func:`motion_bytes` per motion).
MAX_SHARD_BYTES = 2 * 2**30
#: Bytes of memory per value of a sample while a shard is generated: float64 computation, then the stored copy.
#: Measured peaks (tracemalloc, HumanArm, 250 motions at 100 Hz and 1 kHz): 7.4 bytes per value in float32,
#: 13.3 in float64; 16 bounds both.
BYTES_PER_VALUE = 16
#: The same per value of a Monte Carlo sample path (joints and hand): the paths of one motion are simulated in
#: float64 and their hand computed by forward kinematics in one call, then kept in the stored dtype. Measured
#: (warm, HumanArm, K = 20 or 100 paths, 100 or 400 Hz): 44 to 71 bytes per value.
NOISE_BYTES_PER_VALUE = 80
#: Motions drawn from the spec to estimate, without durations, the longest stretched motion (besides the
#: corner probes): measured with sigma = "auto" on the human arm under velocity and acceleration limits, the
#: time scale k of 400 motions had p50 1.14, p90 4.1, p99 11.3 and max 24.4, and the corners gave 3.0 (the
#: largest k comes from a joint that barely moves, whose sigma "auto" makes tiny, not from the largest move).
LIMIT_PROBE_DRAWS = 64
#: The reach() keyword (first word of its messages) -> the spec field it comes from, in [motion].
_FIELDS = {"lag": "lag", "settle": "settle", "rate": "rate", "weights": "weights", "sigma": "sigma",
           "duration": "duration", "max_velocity": "max_velocity", "max_acceleration": "max_acceleration",
           "max_jerk": "max_jerk", "shape_duration": "shape_duration", "timing": "timing"}  # fmt: skip


def _longest(spec: DatasetSpec) -> float:
    durations = spec.durations
    assert durations is not None  # a spec without durations measures its probes (_probe_longest)
    return max(durations.values) if durations.values else durations.high


def _shortest(spec: DatasetSpec) -> float:
    durations = spec.durations
    assert durations is not None
    return min(durations.values) if durations.values else durations.low


def _settle(spec: DatasetSpec, duration: float) -> float:
    """The settling time [s] of a motion of ``duration`` (the spec's, the preset's settle rule or reach's
    default)."""
    if spec.settle is not None:
        return spec.settle
    if spec.preset is not None:
        return load_preset(spec.preset).settle_rule.settle(duration)
    return DEFAULT_SETTLE


def _movement_time(problem: ReachProblem) -> float:
    """The movement time t_f [s] of a problem's motion without a duration: the stretched shape's
    (:meth:`ReachProblem.time_scale` x its shape duration), or the upper end of the fixed-sigma search."""
    timing = problem.timing
    if timing.shape_duration is not None:
        return problem.time_scale() * timing.shape_duration
    assert timing.upper is not None  # the fixed-sigma search has its interval
    return float(timing.upper)


def _probe_times(problems: list[tuple[np.ndarray, ReachProblem]]) -> list[tuple[float, ReachProblem]]:
    return [(_movement_time(problem), problem) for _, problem in problems]


def motion_bytes(spec: DatasetSpec, n_joints: int, hand_dim: int, longest: tuple[float, float] | None = None) -> float:
    """Estimated memory [bytes] one motion of the longest duration takes while its shard is generated.

    Its ``(t_f + T_s) rate + 2`` samples of t, q, qd, qdd, qddd (n each) and the hand (d) at
    :data:`BYTES_PER_VALUE` each, and with ``[noise]`` K sample paths of ``t_f rate + 2`` samples of the joints
    and the hand at :data:`NOISE_BYTES_PER_VALUE`. ``longest`` = (t_f, T_s) [s] of the longest motion; default
    the spec's longest duration and its settling time (given for a spec without durations: its probes').
    """
    t_f, settle = (_longest(spec), _settle(spec, _longest(spec))) if longest is None else longest
    samples = math.floor((t_f + settle) * spec.rate) + 2
    paths = spec.noise_samples * (math.floor(t_f * spec.rate) + 2) * (n_joints + hand_dim)
    return float(BYTES_PER_VALUE * samples * (4 * n_joints + hand_dim + 1) + NOISE_BYTES_PER_VALUE * paths)


def check_shard_memory(
    spec: DatasetSpec, n_joints: int, hand_dim: int, longest: tuple[float, float] | None = None
) -> None:
    """``SpecError`` naming ``shard_size`` (or ``motion.rate`` if one motion is too large) when a shard is
    estimated (:func:`motion_bytes`, ``longest`` as there) to need more than :data:`MAX_SHARD_BYTES` of
    memory."""
    per_motion = motion_bytes(spec, n_joints, hand_dim, longest)
    size = min(spec.shard_size, spec.count)
    if size * per_motion <= MAX_SHARD_BYTES:
        return
    bound = f"the {MAX_SHARD_BYTES / 2**30:g} GiB bound per worker"
    t_f = _longest(spec) if longest is None else longest[0]
    if per_motion > MAX_SHARD_BYTES:
        lower = "the durations" if longest is None else "raise the limits"
        raise SpecError(
            f"motion.rate: one motion of up to {t_f:g} s (and its settling phase) at {spec.rate:g} Hz "
            f"needs about {per_motion / 2**30:.3g} GiB of memory, above {bound}: lower motion.rate or {lower}"
            + (" or noise.samples" if spec.noise_samples else "")
        )
    raise SpecError(
        f"shard_size: a shard of {size:,} motions needs about {size * per_motion / 2**30:.3g} GiB of memory "
        f"({per_motion / 2**20:.3g} MiB per motion of up to {t_f:g} s at {spec.rate:g} Hz), above "
        f"{bound}: give shard_size <= {int(MAX_SHARD_BYTES // per_motion):,}, or lower motion.rate"
    )


def _probe_parameters(spec: DatasetSpec) -> dict[str, Any]:
    """Probe motions (the ``drawn`` parameters of :func:`mvreach.dataset.motions.plan_motions`): each extreme
    duration (or, without durations, none) with the smallest and the largest sigma, between opposite corners of
    the start and goal boxes (the largest movement of every joint, in either direction)."""
    durations = [0.0] if spec.durations is None else sorted({_shortest(spec), _longest(spec)})
    low_goal = spec.goal_low if spec.goal_low is not None else spec.start_low
    high_goal = spec.goal_high if spec.goal_high is not None else spec.start_high
    start = np.array([spec.start_low, spec.start_high] * len(durations))
    goal = np.array([high_goal, low_goal] * len(durations))
    sigma: Any = spec.sigma
    if isinstance(spec.sigma, tuple):
        sigma = np.array([spec.sigma[0], spec.sigma[1]] * len(durations))
    elif isinstance(spec.sigma, np.ndarray | float):
        sigma = np.broadcast_to(spec.sigma, start.shape).copy()
    duration = None if spec.durations is None else np.repeat(np.asarray(durations, dtype=float), 2)
    return {"start": start, "goal": goal, "duration": duration, "sigma": sigma}


def _drawn_probes(spec: DatasetSpec, arm: Arm) -> dict[str, Any]:
    """:data:`LIMIT_PROBE_DRAWS` motions drawn as a shard draws them (:func:`mvreach.dataset.draws.draw_motions`)
    from a generator of the probes' own (the seed's spawn key past every shard's)."""
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(MAX_SHARDS,)))
    return draw_motions(spec, arm, rng, min(LIMIT_PROBE_DRAWS, spec.count))


def _spec_message(spec: DatasetSpec, message: str) -> str:
    """A reach() message in the spec's words: the field it comes from first (the one the message opens with, or
    else the first it names, that the spec sets), keyword forms as TOML values."""
    motion = spec.source.get("motion", {})
    opening = re.match(r"[a-z_]+", message)
    named = [opening.group(0)] if opening else []
    named += [key for key in _FIELDS if re.search(rf"\b{key}\b", message)]
    keys = ["durations" if key == "duration" and "durations" in motion else key for key in named if key in _FIELDS]
    given = [key for key in keys if key in motion]
    if given:
        field = f"motion.{given[0]}"
    elif spec.preset is not None and keys and keys[0] in ("lag", "settle", "weights", "sigma"):
        field = "motion.preset"
    else:
        field = "motion"
    text = re.sub(r"\b(lag|settle|shape_duration)=(\d)", r"motion.\1 = \2", message)
    text = text.replace("plan it with duration=None, ", "leave out motion.duration and set ")
    text = text.replace("duration=None", "leave out motion.duration")
    text = re.sub(r", ([^,;]+) or aim='paper'", r" or \1", text).replace(" or aim='paper'", "")
    return f"{field}: {text} (planning a probe motion at the spec's extreme durations and sigmas)"


def check_motion_rules(spec: DatasetSpec, arm: Arm) -> None:
    """Refuse, before any work, a spec whose shards would be too large (:func:`check_shard_memory`) or whose
    motions :func:`mvreach.reach` would refuse: probe motions at the spec's extremes (:func:`_probe_parameters`)
    are planned as a shard plans its motions; ``SpecError`` naming the spec field otherwise."""
    drawn = _probe_parameters(spec)
    try:
        problems = None
        longest = None
        if spec.durations is None:  # the probes' own stretched durations bound the memory (see the module)
            problems = motion_problems(spec, arm, drawn)
            measured = problems + motion_problems(spec, arm, _drawn_probes(spec, arm))
            times = [(t_f, problem.settle.settle(t_f)) for t_f, problem in _probe_times(measured)]
            longest = max(times, key=sum)
        check_shard_memory(spec, int(arm.n_joints), int(arm.hand_dim), longest)
        plan_motions(spec, arm, drawn, problems)
    except (ValueError, TypeError) as error:
        if isinstance(error, SpecError):
            raise
        raise SpecError(_spec_message(spec, str(error))) from None
