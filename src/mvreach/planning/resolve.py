"""The rules of the one resolver of reach's arguments, :meth:`mvreach.planning.problem.ReachProblem.resolve`:
every rule that turns the arguments of :func:`mvreach.reach` into the numbers of a problem.

In the order the resolver applies them (the order of the checks, whose messages ``tests/test_bad_inputs.py``
pins): :func:`resolve_postures`, :func:`resolve_limits`, :func:`resolve_settings`, the core's checks, and
:func:`resolve_timing`:

1. the goal posture (:class:`~mvreach.planning.rules.PostureRule`): ``goal`` as given, or the inverse kinematics
   of ``goal_hand`` from ``start`` (:func:`mvreach.arms.ik.solve_ik`); with an arm, start and goal within its
   joint limits;
2. the limits (:func:`mvreach.planning.limits.check_rate_limits`: given, or the arm's own);
3. the settling time (:class:`~mvreach.planning.rules.SettleRule`): ``settle`` seconds if given; else the
   preset's share of the whole time; else, when t_f is searched, the paper's share of t_f
   (:data:`mvreach.core.rollout.PAPER_SETTLE_SHARE`); else :data:`mvreach.core.rollout.DEFAULT_SETTLE`;
4. the preset's sigma, weights and lag where not given (:meth:`mvreach.planning.preset.Preset.problem_part`),
   then the defaults, then ``sigma="auto"`` (:func:`mvreach.sigma.for_arm`);
5. the per-joint numbers of the core problem (:meth:`mvreach.core.rollout.Rollout.from_postures`);
6. the timing (:class:`~mvreach.planning.rules.TimingRule`): the fixed duration, and with limits how the
   shortest motion within them is found: the shape at ``shape_duration`` stretched in time (the default,
   :mod:`mvreach.planning.time_scaling`; a settling time in seconds becomes that share of the shape duration,
   :func:`shape_settle`), or the fixed-sigma search interval (:func:`mvreach.planning.limits.search_interval`).
"""

from __future__ import annotations

import functools
import os
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import (
    FloatArray,
    as_float_array,
    as_positions,
    as_vector,
    choice,
    has_attributes,
    positive_scalar,
)
from mvreach.arms.base import check_within_limits
from mvreach.arms.ik import solve_ik
from mvreach.arms.protocols import Arm, anatomical_layout
from mvreach.core.rollout import (
    DEFAULT_SETTLE,
    DEFAULT_SIGMA,
    PAPER_SETTLE_SHARE,
    Rollout,
    broadcast_postures,
)
from mvreach.planning.limits import RateLimits, check_rate_limits, search_interval
from mvreach.planning.natural_duration import checked_natural_duration
from mvreach.planning.natural_posture import PostureModel, knows_arm, natural_posture
from mvreach.planning.preset import Preset, PresetPart, load_preset
from mvreach.planning.rules import TIMINGS, PostureRule, SettleRule, TimingRule
from mvreach.planning.time_scaling import DEFAULT_SHAPE_DURATION
from mvreach.sigma.lookup import checked_for_arm

__all__ = [
    "DEFAULT_SETTLE_RULE",
    "PAPER_SETTLE_RULE",
    "POSTURES",
    "joint_names",
    "natural_movement_time",
    "posture_model",
    "resolve_limits",
    "resolve_postures",
    "resolve_preset",
    "resolve_settings",
    "resolve_timing",
    "shape_settle",
]

#: The settling time when none is given and t_f is fixed.
DEFAULT_SETTLE_RULE = SettleRule("seconds", DEFAULT_SETTLE, "default")
#: The settling time when none is given and t_f is not (it is found within limits): the paper's proportion of t_f.
PAPER_SETTLE_RULE = SettleRule(
    "share_of_duration", PAPER_SETTLE_SHARE, "the paper's 0.3 s after 0.8 s, as t_f is not given"
)
_GIVEN_POSTURE = PostureRule("given")
#: The rules of ``reach(posture=...)`` for a hand goal: the human posture model, or the nearest inverse kinematics.
POSTURES: tuple[str, ...] = ("human", "nearest")


def resolve_preset(preset: Any) -> Preset | None:
    """Rule 0: the preset, a name (``"human"``), a preset file's path or a Preset, loaded once; or None."""
    if preset is None or isinstance(preset, Preset):
        return preset
    if isinstance(preset, str | os.PathLike):
        return load_preset(preset)
    raise TypeError(f"preset must be a name such as 'human', a preset file path or a Preset, got {preset!r}")


def resolve_postures(
    start: ArrayLike,
    goal: ArrayLike | None,
    arm: Arm | None,
    hand_goal: tuple[ArrayLike | None, ArrayLike | None, str | None],
    preset: Preset | None,
    known_arm: Arm | None = None,
) -> tuple[FloatArray, FloatArray, bool, PostureRule]:
    """Rule 1: (start, goal) as (B, n) copies, whether the caller gave a batch, and the posture rule.

    ``hand_goal`` is (goal_hand, goal_orientation, posture) as given to :func:`mvreach.reach`. With an arm, start
    and goal must lie within its joint limits, one position per joint of it. ``known_arm``: an arm that passed
    the arm's check before (a template's), not checked again when ``arm`` is it.
    """
    start_array = as_positions("start", start)
    if arm is not None and arm is not known_arm:
        has_attributes("arm", arm, ("n_joints", "joint_names", "limits", "fk"), "an Arm (PlanarArm, HumanArm, UrdfArm)")
    goal, posture = _resolve_goal(arm, start_array, goal, hand_goal, preset)
    goal_array = as_positions("goal", goal, n_joints=start_array.shape[-1])
    if arm is not None:
        _check_arm_postures(arm, start_array, goal_array)
    start_b, goal_b = broadcast_postures(start_array, goal_array)
    batched = start_array.ndim == 2 or goal_array.ndim == 2
    # the problem is a value: copies of the caller's arrays (what came as lists, and the IK's goal, are new)
    if isinstance(start, np.ndarray):
        start_b = np.array(start_b)
    if isinstance(goal, np.ndarray):
        goal_b = np.array(goal_b)
    return start_b, goal_b, batched, posture


def resolve_limits(
    limits: tuple[ArrayLike | None, ArrayLike | None, ArrayLike | None],
    duration: float | None,
    n_joints: int,
    arm: Arm | None,
    natural: bool = False,
) -> tuple[RateLimits | None, float | None]:
    """Rule 2: the (max_velocity, max_acceleration, max_jerk) limits, given or the arm's, and the fixed t_f [s]
    (None: the shortest within the limits, which then must exist, or the natural duration, when ``natural``: the
    preset has one and no limit is given; the arm's own limits then check it)."""
    rate_limits = check_rate_limits(*limits, n_joints, arm)
    if duration is None and rate_limits is None and not natural:
        raise TypeError(
            "duration is required: the movement time t_f [s] > 0 (or give max_velocity / max_acceleration / "
            "max_jerk, or an arm that declares them, to pick the shortest duration within those limits; or a "
            "preset with a natural duration, such as 'human')"
        )
    return rate_limits, None if duration is None else positive_scalar("duration", duration)


def natural_movement_time(preset: Preset, arm: Arm | None, postures: tuple[FloatArray, FloatArray], batched: bool,
                          posture: PostureRule) -> float:  # fmt: skip
    """Rule 2b: the movement time t_f [s] of the preset's natural duration T for this movement (its
    :class:`~mvreach.planning.natural_duration.DurationModel`), ``t_f = (1 - f) T`` (:meth:`Preset.split`)."""
    if batched:
        raise ValueError(
            "duration is required for a batch: the natural duration of a preset is one movement's (give duration=)"
        )
    assert preset.duration is not None  # resolve_limits: natural only with a duration model
    start, goal = postures
    total = checked_natural_duration(preset.duration, arm, start[0], goal[0], posture.goal_hand)  # checked: rule 1
    return preset.split(total)[0]


def resolve_settings(
    postures: tuple[FloatArray, FloatArray],
    searched: bool,
    law: tuple[ArrayLike | str | None, ArrayLike | None, ArrayLike | None],
    settle: float | None,
    preset: Preset | None,
    arm: Arm | None,
) -> tuple[ArrayLike, ArrayLike | None, ArrayLike | None, SettleRule, dict[str, str]]:
    """Rules 3 and 4: (sigma, weights, lag) of ``law`` with the preset's and the defaults where not given and
    ``sigma="auto"`` resolved, the settle rule, and where each of sigma, weights and lag comes from.

    ``postures`` are (start, goal), (B, n) each; ``searched`` is True when t_f is searched.
    """
    sigma, weights, lag = law
    start, goal = postures
    fallback, preset_settle = "default", None  # where what is not given comes from
    if preset is not None:
        part = _preset_part(preset, arm, start.shape[1], sigma, weights, lag)
        fallback, preset_settle = "preset", part.settle
    origins = {
        "sigma": fallback if sigma is None else "given",
        "weights": fallback if weights is None else "given",
        "lag": fallback if lag is None else "given",
    }
    if preset is not None:
        sigma, weights, lag = part.sigma, part.weights, part.lag
    if sigma is None:
        sigma = DEFAULT_SIGMA
    t_s = positive_scalar("settle", DEFAULT_SETTLE if settle is None else settle, allow_zero=True)
    if settle is not None:
        settle_rule = _given_settle(t_s)
    elif preset_settle is not None:
        settle_rule = preset_settle
    else:
        settle_rule = PAPER_SETTLE_RULE if searched else DEFAULT_SETTLE_RULE
    if isinstance(sigma, str):
        sigma, origins["sigma"] = auto_sigma(sigma, arm, start, goal), "auto"
    return sigma, weights, lag, settle_rule, origins


def resolve_timing(
    duration: float | None,
    limits: RateLimits | None,
    rollout: Rollout,
    settle: SettleRule,
    source: str = "given",
    method: str = "shape",
    shape_duration: float | None = None,
) -> TimingRule:
    """Rule 6: the timing rule of the fixed ``duration`` t_f [s] (or None) and, with limits, how the shortest
    motion within them is found: ``method`` ``"shape"`` keeps the shape of the motion at ``shape_duration`` [s]
    (default :data:`~mvreach.planning.time_scaling.DEFAULT_SHAPE_DURATION`) and stretches its time
    (:mod:`mvreach.planning.time_scaling`); ``"fixed-sigma"`` searches t_f in the interval of
    :func:`mvreach.planning.limits.search_interval`. A jerk limit needs a lag. ``source``: where a fixed t_f
    comes from, ``"given"`` or ``"natural"``. ``shape_duration`` is only for the shape-keeping timing of
    ``duration=None`` under limits (``ValueError`` otherwise)."""
    choice("timing", method, TIMINGS)
    if shape_duration is not None:
        shape_duration = positive_scalar("shape_duration", shape_duration)
        if duration is not None or limits is None or method != "shape":
            raise ValueError(
                "shape_duration is the movement time [s] of the shape kept under limits when no duration is given "
                "(timing='shape'); give it without a duration, with max_velocity / max_acceleration / max_jerk "
                "or an arm that declares them"
            )
    if limits is None:
        assert duration is not None  # resolve_limits: no limits, a duration
        return _fixed_timing(duration) if source == "given" else TimingRule(duration, source=source)
    if limits.has_jerk and not np.any(rollout.lag > 0.0):
        raise ValueError(
            "max_jerk needs lag > 0: the paper's law (lag = 0) steps its acceleration at t = 0, an unbounded "
            "jerk; give lag= (e.g. 0.05 s) for a smooth onset with finite jerk"
        )
    if method == "shape":
        if duration is not None:  # checked; a break names the shortest motion of its shape, in closed form
            return TimingRule(duration, source=source)
        return TimingRule(None, shape_duration=DEFAULT_SHAPE_DURATION if shape_duration is None else shape_duration)
    amplitude = np.abs(rollout.goal - rollout.start).max(axis=0)
    interval = search_interval(amplitude, limits, settle, rollout.sigma)
    return TimingRule(duration, interval.lower, interval.upper, source, method="fixed-sigma")


def shape_settle(rule: SettleRule, timing: TimingRule) -> SettleRule:
    """The settling rule of a motion stretched in time (``timing`` of method ``"shape"`` without a duration):
    a rule in seconds is the settling time of the shape at its ``shape_duration``, so it becomes that share of
    t_f and scales with it; a share of t_f or of the whole time scales already."""
    if timing.duration is not None or timing.shape_duration is None or rule.kind != "seconds":
        return rule
    source = f"{rule.source}: {rule.value:g} s at the shape duration {timing.shape_duration:g} s, scaled with t_f"
    return SettleRule("share_of_duration", rule.value / timing.shape_duration, source)


@functools.lru_cache(maxsize=256)
def _given_settle(seconds: float) -> SettleRule:
    """The rule of a settling time given in seconds (cached: a replanning loop gives the same one again)."""
    return SettleRule("seconds", seconds, "given")


@functools.lru_cache(maxsize=256)
def _fixed_timing(duration: float) -> TimingRule:
    """The timing rule of a fixed duration without limits (cached, as :func:`_given_settle`)."""
    return TimingRule(duration)


def joint_names(arm: Arm | None) -> tuple[str, ...] | None:
    """The arm's joint names, carried into the Motion (None without an arm, or for an arm without names)."""
    return (tuple(arm.joint_names) or None) if arm is not None else None


def _preset_part(preset: Preset, arm: Arm | None, n_joints: int, sigma: Any, weights: Any, lag: Any) -> PresetPart:
    """The part of ``preset``, keeping sigma, weights and lag given (not None); its sigma groups from the arm's
    ``shoulder_joints`` and ``elbow_joint``."""
    shoulder_joints, elbow_joint = anatomical_layout(arm)
    shoulder, elbow = (shoulder_joints, elbow_joint) if shoulder_joints else (None, None)
    try:  # the preset's sigma per group (shoulder, elbow, distal): the arm must say which joint is which
        return preset.problem_part(n_joints, shoulder, elbow, sigma, weights, lag)
    except ValueError as error:
        if sigma is not None or shoulder is not None:
            raise
        what = f"{type(arm).__name__} with {n_joints} joints" if arm is not None else f"{n_joints} joints"
        raise ValueError(
            f"preset: its sigma is per joint group (shoulder, elbow, distal), and which joint is which is not "
            f"known for {what} (HumanArm, the Panda and human_urdf arms declare it; 7 joints without an arm "
            "are taken as HumanArm's); pass sigma (one number or one per joint), which overrides the preset's"
        ) from error


def _resolve_goal(
    arm: Arm | None,
    start: FloatArray,
    goal: ArrayLike | None,
    hand_goal: tuple[ArrayLike | None, ArrayLike | None, str | None],
    preset: Preset | None,
) -> tuple[ArrayLike, PostureRule]:
    """The goal posture and its rule: ``goal`` itself, or for ``goal_hand`` the human posture model's posture or
    the nearest inverse kinematics from ``start`` (``posture``; by default the human one where the preset has a
    posture model and the arm is one it knows)."""
    goal_hand, orientation, posture = hand_goal
    if goal_hand is None:
        if orientation is not None:
            raise ValueError("goal_orientation needs goal_hand")
        if posture is not None:
            raise ValueError("posture picks how the goal posture of goal_hand is found: give goal_hand, or no posture")
        if goal is None:
            raise TypeError("goal is required: joint positions, or goal_hand= (a hand position) with arm=")
        return goal, _GIVEN_POSTURE
    if goal is not None:
        raise ValueError("give either goal (joint positions) or goal_hand (a hand position), not both")
    if arm is None:
        raise ValueError("goal_hand needs arm= to solve the inverse kinematics")
    if start.ndim != 1:
        raise ValueError(f"goal_hand works with one start posture of shape (n,), got start of shape {start.shape}")
    hand = as_vector("goal_hand", goal_hand, size=arm.hand_dim if isinstance(arm, Arm) else None)
    if orientation is not None:
        orientation = as_float_array("goal_orientation", orientation)
        if orientation.shape != (3, 3):
            raise ValueError(f"goal_orientation must be a 3x3 rotation matrix, got shape {orientation.shape}")
    model, source = posture_model(posture, preset, arm)
    if model is None:
        rule = PostureRule("inverse_kinematics", hand, orientation)
        return solve_ik(arm, hand, start, target_orientation=orientation), rule
    rule = PostureRule("natural", hand, orientation, source)
    return natural_posture(arm, start, hand, orientation, model=model), rule


def posture_model(posture: str | None, preset: Preset | None, arm: Arm) -> tuple[PostureModel | None, str]:
    """The rule of ``reach(posture=...)`` for a hand goal: the posture model to use (None: the nearest inverse
    kinematics, :func:`mvreach.arms.ik.solve_ik`) and where it comes from.

    ``posture`` None is the default: ``"human"`` where the preset has a posture model and the arm is one the model
    knows, else ``"nearest"``. ``"human"`` takes the preset's model, or without one the shipped human preset's.
    """
    if posture is None:  # the default: the human posture where the preset and the arm support it
        supported = preset is not None and preset.posture is not None and knows_arm(arm)
        posture = "human" if supported else "nearest"
    if choice("posture", posture, POSTURES) == "nearest":
        return None, ""
    if not knows_arm(arm):
        raise ValueError(
            f"posture='human' needs an arm of the human posture model (a HumanArm, or a 7-joint arm that declares "
            f"shoulder_joints, elbow_joint and body_axes), got {type(arm).__name__}; use posture='nearest' (the "
            "inverse kinematics nearest the start)"
        )
    if preset is not None and preset.posture is not None:
        return preset.posture, " of the preset"
    shipped = load_preset("human").posture
    if shipped is None:
        raise ValueError("posture='human': the shipped human preset has no posture model")
    return shipped, " of the shipped human preset"


def _check_arm_postures(arm: Arm, start: FloatArray, goal: FloatArray) -> None:
    n_joints = arm.n_joints
    if n_joints != start.shape[-1]:
        raise ValueError(
            f"arm has {n_joints} joints but start has {start.shape[-1]}: give one position per joint of the arm"
        )
    check_within_limits(arm, "start", start)
    check_within_limits(arm, "goal", goal)


def auto_sigma(sigma: str, arm: Arm | None, start: FloatArray, goal: FloatArray) -> FloatArray:
    """Rule 4's ``sigma="auto"`` (any other string refused, naming sigma) for the postures (B, n) that rule 1
    checked for ``arm``: :func:`mvreach.sigma.lookup.checked_for_arm`."""
    if sigma != "auto":
        raise ValueError(f"sigma must be a positive number, an array of them, or 'auto'; got {sigma!r}")
    if arm is None:
        raise ValueError("sigma='auto' needs arm= (a PlanarArm with 2 links or a 7-DOF arm)")
    return checked_for_arm(arm, start, goal)  # rule 1 checked the postures for the arm
