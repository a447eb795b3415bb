"""ReachProblem: what :func:`mvreach.reach` plans, resolved from its arguments into one frozen value.

After Ruckig's ``InputParameter``: the problem is a value, its validation (:meth:`ReachProblem.resolve`, the one
resolver :mod:`mvreach.planning.resolve`) is apart from its solving (:meth:`ReachProblem.sample`), and it can be
asked about itself before anything is planned: how many samples its motion has (:meth:`ReachProblem.max_samples`)
and where each of its numbers comes from (:meth:`ReachProblem.describe`). ``reach(...)`` is
``ReachProblem.resolve(...).sample()``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray
from mvreach._warn import warn
from mvreach.arms.ik import leaves_limits, limit_violations, range_leaves_limits
from mvreach.arms.protocols import Arm
from mvreach.core.motion import DeferredHand, Motion, recorded_position_range, with_hand
from mvreach.core.rollout import DEFAULT_RATE, Rollout
from mvreach.core.sampling import sample_count
from mvreach.planning.limits import KINDS, UNITS, RateLimits, continuous_peaks, plan_within_limits
from mvreach.planning.resolve import (
    auto_sigma,
    joint_names,
    natural_movement_time,
    resolve_limits,
    resolve_postures,
    resolve_preset,
    resolve_settings,
    resolve_timing,
    shape_settle,
)
from mvreach.planning.rules import PostureRule, SettleRule, TimingRule
from mvreach.planning.template import RECENT_TEMPLATES, ProblemTemplate, template_key
from mvreach.planning.time_scaling import plan_shape, scale_reference

__all__ = ["JointLimitWarning", "ReachProblem"]


class JointLimitWarning(UserWarning):
    """A planned motion leaves the arm's joint limits on the way (the law itself knows no limits)."""


def _in_motion_shape(name: str, doc: str) -> Any:
    """A property reading the Rollout's array ``name`` (B, ...) in the shape of the motion: without its batch
    axis for one motion."""

    def read(problem: ReachProblem) -> FloatArray:
        values: FloatArray = getattr(problem.rollout, name)
        return values if problem.rollout.batched else values[0]

    return property(read, doc=doc)


@dataclass(frozen=True, eq=False)
class LawSettings:
    """What the feedback law of one motion needs of it (:meth:`ReachProblem.law_settings`).

    Attributes
    ----------
    duration, settle : float
        Movement time t_f [s] and settling time T_s [s].
    target : ndarray, shape (n,)
        The law's target q-bar [rad] (beyond the goal for exact landing, :mod:`mvreach.core.rollout`).
    sigma, lag : ndarray, shape (n,)
        Variance scale factors and lags [s].
    weights : ndarray, shape (2n,) or (3n,)
        ``diag(D)``.
    time_scale : float
        The motion's time scale k (:attr:`mvreach.Motion.time_scale`).

    The settings are checked, as :func:`~mvreach.core.gains.solve_gains` checks them: the rollout's (its checks
    are solve_gains'), or those of the stretched motion (:func:`~mvreach.planning.time_scaling.scaled_rollout`:
    sigma and lag scaled by k > 0, the velocity and acceleration weights by k^2 and k^4: still positive, with the
    same lag / sigma, P0 and C0).
    """

    duration: float
    settle: float
    target: FloatArray
    sigma: FloatArray
    weights: FloatArray
    lag: FloatArray
    time_scale: float


@dataclass(frozen=True, eq=False)
class ReachProblem:
    """A reach, resolved: the postures, the law's per-joint settings and the rules of t_f, T_s and the goal.

    Built by :meth:`resolve` from the arguments of :func:`mvreach.reach` (all of them, with its checks and
    messages); ``reach(...)`` is ``ReachProblem.resolve(...).sample()``, to the bit.

    Attributes
    ----------
    rollout : Rollout
        The joint-space problem of the core (:class:`mvreach.core.rollout.Rollout`): start and goal postures,
        per-joint sigma, lag and weights, each with a batch axis, the rate, the aim and the dtype. The
        properties below read it in the shape of the motion, (n,) or (B, n).
    settle : SettleRule
        The settling time T_s [s] for any t_f (seconds, a share of t_f or a share of T = t_f + T_s).
    timing : TimingRule
        The movement time t_f [s]: fixed, or the shortest within ``limits``: the shape at ``shape_duration``
        stretched in time (the default), or the fixed-sigma search with its interval.
    posture : PostureRule
        How ``goal`` was obtained: given, or by inverse kinematics from a hand goal.
    limits : RateLimits or None
        Velocity, acceleration and jerk limits (3, n) [rad/s, rad/s^2, rad/s^3] (given or the arm's), or None.
    arm : Arm or None
        The arm: the motion's ``hand`` by forward kinematics, and a :class:`JointLimitWarning` if it leaves the
        joint limits on the way.
    origins : dict of str to str
        Where ``sigma``, ``weights`` and ``lag`` come from: ``"given"``, ``"default"``, ``"preset"`` or (sigma)
        ``"auto"``.

    Notes
    -----
    The arrays are not copied on access: like a :class:`~mvreach.core.motion.Motion`'s, do not change them in
    place. ``==`` compares every number (arrays by value) and the arm by identity.

    Examples
    --------
    >>> import mvreach as mr
    >>> problem = mr.ReachProblem.resolve([0.0, 1.0], [0.5, 1.4], duration=0.8, sigma=0.2)
    >>> problem.sigma, problem.settle.settle(0.8), problem.max_samples()
    (array([0.2, 0.2]), 0.3, 1101)
    >>> motion = problem.sample()
    >>> motion.t.shape[0] == problem.max_samples() and bool(abs(motion.q[-1] - problem.goal).max() < 1e-9)
    True
    >>> "T_s = 0.3 s (default)" in problem.describe()
    True
    """

    rollout: Rollout
    settle: SettleRule
    timing: TimingRule
    posture: PostureRule = field(default_factory=PostureRule)
    limits: RateLimits | None = None
    arm: Arm | None = None
    origins: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def resolve(
        cls,
        start: ArrayLike,
        goal: ArrayLike | None = None,
        duration: float | None = None,
        sigma: ArrayLike | str | None = None,
        weights: ArrayLike | None = None,
        arm: Arm | None = None,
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
        posture: str | None = None,
        timing: str = "shape",
        shape_duration: float | None = None,
    ) -> ReachProblem:
        """The problem of :func:`mvreach.reach` for these arguments (each as documented there).

        The one resolver of reach's arguments: the goal posture (``goal_hand`` by inverse kinematics), the
        limits (given or the arm's), the preset's sigma, weights, lag and settling, the defaults and
        ``sigma="auto"``, the core's per-joint numbers and the timing with its search interval, in this order,
        by the rules of :mod:`mvreach.planning.resolve`. Nothing is sampled. Bad input raises ``ValueError`` /
        ``TypeError`` naming the argument, with the messages of :func:`mvreach.reach`.
        """
        hand_goal = (goal_hand, goal_orientation, posture)
        plain = (duration, sigma, weights, settle, lag, rate, aim, max_velocity, max_acceleration, max_jerk, dtype,
                 posture, timing, shape_duration)  # fmt: skip
        key = template_key(plain, arm, preset)
        template = RECENT_TEMPLATES.get(key) if key is not None else None
        if template is not None:  # the same arguments but the postures: only the rules that read them
            start_b, goal_b, batched, posture_rule = resolve_postures(start, goal, arm, hand_goal, template.preset,
                                                                      template.arm)  # fmt: skip
            if template.serves(arm, preset, start_b.shape, batched):
                return cls._from_template(template, (start_b, goal_b), posture_rule, plain)
        chosen = resolve_preset(preset)
        start_b, goal_b, batched, posture_rule = resolve_postures(start, goal, arm, hand_goal, chosen)
        given_limits = max_velocity is not None or max_acceleration is not None or max_jerk is not None
        limits_asked = given_limits or shape_duration is not None or timing != "shape"
        natural = chosen is not None and chosen.duration is not None and not limits_asked
        limits, t_f = resolve_limits(
            (max_velocity, max_acceleration, max_jerk), duration, start_b.shape[1], arm, natural
        )
        source = "given"
        if t_f is None and natural:  # the arm's own limits, if any, then check it as they check a given duration
            assert chosen is not None
            t_f, source = natural_movement_time(chosen, arm, (start_b, goal_b), batched, posture_rule), "natural"
        settings = resolve_settings((start_b, goal_b), t_f is None, (sigma, weights, lag), settle, chosen, arm)
        sigma, weights, lag, settle_rule, origins = settings
        names = joint_names(arm)
        rollout = Rollout.from_postures(start_b, goal_b, batched, sigma, weights, lag, rate, aim, dtype, names)
        timing_rule = resolve_timing(t_f, limits, rollout, settle_rule, source, timing, shape_duration)
        settle_rule = shape_settle(settle_rule, timing_rule)
        if key is not None and limits is None:  # nothing but the postures' shape (and sigma="auto") read them
            RECENT_TEMPLATES.keep(key, ProblemTemplate(
                arm, preset, chosen, start_b.shape, batched, t_f if source == "given" else None, dict(origins),
                settle_rule, rollout.with_postures(start_b, goal_b),
            ))  # fmt: skip
        return cls._of(rollout, settle_rule, timing_rule, posture_rule, limits, arm, origins)

    @classmethod
    def _from_template(
        cls,
        template: ProblemTemplate,
        postures: tuple[FloatArray, FloatArray],
        posture_rule: PostureRule,
        plain: tuple[Any, ...],
    ) -> ReachProblem:
        """The problem of :meth:`resolve` from a template of its arguments (:mod:`mvreach.planning.template`) and
        the resolved postures: the natural duration, ``sigma="auto"`` and the timing rule, the rest as kept."""
        _, sigma, _, _, _, _, _, _, _, _, _, _, timing, shape_duration = plain  # the rest is in the template
        arm, batched = template.arm, template.batched
        t_f, source = template.duration, "given"
        if t_f is None:
            assert template.preset is not None  # a template without a duration has a natural one
            t_f, source = natural_movement_time(template.preset, arm, postures, batched, posture_rule), "natural"
        if template.origins["sigma"] == "auto":  # sigma="auto" reads the postures; the other settings as kept
            rollout = template.rollout.with_sigma(*postures, auto_sigma(sigma, arm, *postures))
        else:
            rollout = template.rollout.with_postures(*postures)
        timing_rule = resolve_timing(t_f, None, rollout, template.settle, source, timing, shape_duration)
        return cls._of(rollout, shape_settle(template.settle, timing_rule), timing_rule, posture_rule, None, arm,
                       dict(template.origins))  # fmt: skip

    @classmethod
    def _of(
        cls,
        rollout: Rollout,
        settle: SettleRule,
        timing: TimingRule,
        posture: PostureRule,
        limits: RateLimits | None,
        arm: Arm | None,
        origins: Mapping[str, str],
    ) -> ReachProblem:
        """The problem of these fields, set at once: the frozen __init__'s seven object.__setattr__ cost 1 us of a
        25 us replan."""
        problem = object.__new__(cls)
        problem.__dict__.update(
            rollout=rollout, settle=settle, timing=timing, posture=posture, limits=limits, arm=arm, origins=origins
        )
        return problem

    # ------------------------------------------------------------------ the numbers, in the motion's shape
    start = _in_motion_shape("start", "Start joint positions [rad], (n,) or (B, n).")
    goal = _in_motion_shape("goal", "Goal joint positions [rad], where the motion ends, (n,) or (B, n).")
    sigma = _in_motion_shape("sigma", "Variance scale factors sigma_i > 0 (eq. 39), (n,) or (B, n).")
    weights = _in_motion_shape("weights", "``diag(D)`` (eq. 12), (2n,) or (3n,) with a lag, or (B, 2n) / (B, 3n).")
    lag = _in_motion_shape("lag", "Smooth-onset lags [s] >= 0, (n,) or (B, n).")

    @property
    def rate(self) -> float:
        """Sampling rate [Hz] of :meth:`sample` when none is given."""
        return self.rollout.rate

    @property
    def aim(self) -> str:
        """``"goal"`` (lands exactly at the goal) or ``"paper"`` (aims the law at the goal itself)."""
        return "goal" if self.rollout.land else "paper"

    @property
    def dtype(self) -> str:
        """``"float64"`` or ``"float32"``: the precision of the sampled arrays."""
        return np.dtype(self.rollout.dtype).name

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return int(self.rollout.start.shape[1])

    @property
    def batch_size(self) -> int | None:
        """Number of motions B of a batch, or None for one motion."""
        return int(self.rollout.start.shape[0]) if self.rollout.batched else None

    # ------------------------------------------------------------------ questions before planning
    def samples(self, duration: float, rate: float | None = None) -> float:
        """Samples per motion at movement time ``duration`` = t_f [s] and ``rate`` [Hz] (default :attr:`rate`).

        Exactly the length of the motion's ``t`` (:func:`mvreach.core.sampling.sample_times`): the times
        ``k / rate`` up to the whole time t_f + T_s (T_s from :attr:`settle`) and that end itself. An int, or
        ``inf`` where the whole time x rate overflows.
        """
        return sample_count(duration + self.settle.settle(duration), self.rate if rate is None else float(rate))

    def max_samples(self, rate: float | None = None) -> float:
        """The most samples per motion that :meth:`sample` returns at ``rate`` [Hz] (default :attr:`rate`).

        Exact with a fixed duration (:meth:`samples` at it) and with the shape-keeping timing of limits (at the
        stretched duration, :meth:`time_scale`, which plans the reference motion to know it); with the fixed-sigma
        search, the count at the upper end of the search interval (the longest motion the search plans). An int,
        or ``inf``. With limits, a fixed duration and ``timing="fixed-sigma"``, the search that names the shortest
        duration when the fixed one breaks a limit plans motions of up to ``samples(timing.upper)``.
        """
        timing = self.timing
        if timing.duration is None and timing.shape_duration is not None:  # the motion stretched in time
            return self.samples(self.time_scale() * timing.shape_duration, rate)
        duration = timing.duration if timing.duration is not None else timing.upper
        assert duration is not None  # a timing rule has a duration or a search interval
        return self.samples(duration, rate)

    def time_scale(self) -> float:
        """The time scale k of the motion :meth:`sample` returns (:attr:`Motion.time_scale`): with limits and the
        shape-keeping timing of ``duration=None``, the smallest k that meets them, from the motion at the shape
        duration (planned for it, on the check grid of :func:`~mvreach.planning.limits.continuous_peaks`); else 1.0."""
        timing, limits = self.timing, self.limits
        if limits is None or timing.duration is not None or timing.shape_duration is None:
            return 1.0
        t_ref = timing.shape_duration
        return scale_reference(self.rollout, t_ref, self.settle.settle(t_ref), limits)[0]

    # ------------------------------------------------------------------ solving
    def sample(self, rate: float | None = None, dtype: str | None = None) -> Motion:
        """The motion: ``q``, ``qd``, ``qdd``, ``qddd`` of shape (N, n), or (B, N, n) for a batch.

        Parameters
        ----------
        rate : float, optional
            Sampling rate [Hz] > 0; default :attr:`rate`. The shortest duration within limits does not depend on
            it (the limits hold on the continuous motion).
        dtype : {"float64", "float32"}, optional
            Precision of the sampled arrays; default :attr:`dtype`.

        Returns
        -------
        Motion
            With an arm, ``hand`` holds the hand path; a motion that leaves the joint limits on the way comes with
            a :class:`JointLimitWarning`. With limits, a fixed duration that breaks one raises ``ValueError``
            naming the shortest duration that respects them (:func:`mvreach.planning.limits.plan_within_limits`).
        """
        rollout = self.rollout
        if rate is not None or dtype is not None:
            rollout = Rollout.from_postures(
                rollout.start, rollout.goal, rollout.batched, rollout.sigma, rollout.weights, rollout.lag,
                self.rate if rate is None else rate, self.aim, self.dtype if dtype is None else dtype,
                rollout.joint_names,
            )  # fmt: skip
        settle, timing = self.settle.settle, self.timing
        single = False  # a single problem's motion made as one, not as the first of a batch
        if self.limits is None:
            duration = timing.duration
            assert duration is not None  # a timing rule without limits has its duration
            single = not rollout.batched
            motion = rollout.sample(duration, settle(duration), single)
        elif timing.duration is None and timing.shape_duration is not None:  # the shape, stretched in time
            motion = plan_shape(rollout, timing.shape_duration, settle(timing.shape_duration), self.limits)
        else:

            def plan(movement_time: float) -> Motion:
                return rollout.sample(movement_time, settle(movement_time))

            peaks = lambda motion: continuous_peaks(rollout, motion)  # noqa: E731
            motion = plan_within_limits(plan, peaks, self.timing, self.limits, rollout.joint_names)
        if self.arm is not None:
            motion = with_hand(motion, _hand_path(self.arm, motion.q))
            _warn_limit_violations(self.arm, motion.q, recorded_position_range(motion))
        return motion if rollout.batched or single else motion.first()

    def law_settings(self) -> LawSettings:
        """What the feedback law of this single-motion problem needs of its motion (:class:`LawSettings`): the
        numbers of :meth:`sample`'s motion, to the bit. Without limits they come without sampling the motion
        (the landing needs the residuals of the unit profiles only), so that a controller is built quickly; with
        limits the motion is planned (the time scale needs its peaks)."""
        if self.batch_size is not None:
            raise ValueError("start and goal must be single postures of shape (n,)")
        rollout, timing = self.rollout, self.timing
        if self.limits is None:
            duration = timing.duration
            assert duration is not None  # a timing rule without limits has its duration
            settle = self.settle.settle(duration)
            target = rollout.landing_target(duration, settle)
            return LawSettings(duration, settle, target, rollout.sigma[0], rollout.weights[0], rollout.lag[0], 1.0)
        plan = self.sample()
        return LawSettings(
            plan.duration, plan.settle, plan.target, plan.sigma, plan.weights, plan.lag, plan.time_scale
        )  # fmt: skip

    # ------------------------------------------------------------------ describing
    def describe(self) -> str:
        """A summary of the problem, one rule or setting a line, saying where each number comes from."""
        batch = "" if self.batch_size is None else f"a batch of {self.batch_size} motions, "
        names = self.rollout.joint_names or tuple(f"joint{j + 1}" for j in range(self.n_joints))
        lines = [
            f"ReachProblem: {batch}{self.n_joints} joints ({', '.join(names)})"
            + ("" if self.arm is None else f", arm {type(self.arm).__name__}"),
            f"  start:   {_numbers(self.start)} rad",
            f"  goal:    {_numbers(self.goal)} rad, {self.posture.describe()}",
            f"  timing:  {self.timing.describe()}",
            f"  settle:  {self.settle.describe()}",
        ]
        for name in ("sigma", "weights", "lag"):
            unit = " s" if name == "lag" else ""
            lines.append(f"  {name + ':':<8} {_numbers(getattr(self, name))}{unit} ({self.origins.get(name, 'given')})")
        if self.limits is None:
            lines.append("  limits:  none")
        else:
            for kind, values in zip(KINDS, self.limits.values, strict=True):
                if np.isfinite(values).any():
                    lines.append(f"  limits:  {kind} {_numbers(values)} {UNITS[kind]}")
        aim = "lands at rest exactly at the goal" if self.aim == "goal" else "aims the law at the goal (stops short)"
        lines.append(f"  aim:     {self.aim}: {aim}")
        count = self.max_samples()
        how = "at most " if self.timing.duration is None and self.timing.shape_duration is None else ""
        lines.append(f"  samples: {self.rate:g} Hz, {self.dtype}, {how}{count:,} per motion")
        return "\n".join(lines)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ReachProblem):
            return NotImplemented
        mine, theirs = self.rollout, other.rollout
        arrays = ("start", "goal", "sigma", "lag", "weights")
        return (
            all(np.array_equal(getattr(mine, name), getattr(theirs, name)) for name in arrays)
            and (mine.rate, mine.land, mine.dtype, mine.batched, mine.joint_names)
            == (theirs.rate, theirs.land, theirs.dtype, theirs.batched, theirs.joint_names)
            and (self.settle, self.timing, self.posture) == (other.settle, other.timing, other.posture)
            and ((self.limits is None and other.limits is None) or (
                self.limits is not None and other.limits is not None
                and np.array_equal(self.limits.values, other.limits.values)
            ))
            and self.arm is other.arm
            and dict(self.origins) == dict(other.origins)
        )  # fmt: skip

    __hash__ = None  # type: ignore[assignment]  # holds arrays


def _numbers(values: FloatArray) -> str:
    """An array's values, 4 significant digits, long ones elided."""
    return np.array2string(np.asarray(values), precision=4, separator=", ", threshold=16, max_line_width=10**6)


def _hand_path(arm: object, q: FloatArray) -> DeferredHand:
    """The hand path (..., d) [m] of the joint path ``q`` (..., n), in one forward-kinematics call when
    :attr:`Motion.hand` is first read (:class:`~mvreach.core.motion.DeferredHand`); the arm is checked now.

    One call, not blocks of postures: measured over 262,000 postures (200 motions of 1.31 s at 1 kHz, CPU
    time), blocks of 4,096 were no faster for any arm (HumanArm 91 ms in one call, 97 ms in blocks; the Panda
    URDF 1.21 s, 1.39 s; PlanarArm 24 ms either way, its temporaries three times q's size in one call).
    """
    fk = getattr(arm, "fk", None)
    if fk is None or getattr(arm, "n_joints", None) != q.shape[-1]:
        raise TypeError(
            f"arm must be an Arm with fk() and n_joints = {q.shape[-1]} (PlanarArm, HumanArm, UrdfArm), "
            f"got {type(arm).__name__}"
        )
    return DeferredHand(fk, q)


def _warn_limit_violations(arm: Arm, q: FloatArray, q_range: FloatArray | None = None) -> None:
    """A :class:`JointLimitWarning` naming the joints whose positions ``q`` (..., n) leave the arm's limits;
    ``q_range`` (..., n, 2), if known, their extremes (:func:`mvreach.core.motion.recorded_position_range`)."""
    tolerance = 1e-9  # [rad]: rounding, not a violation
    # the usual case: no report to build; from the range the sampler recorded (a batch's positions are not read
    # again), else in one pass over q
    if not (leaves_limits(arm, q, tolerance) if q_range is None else range_leaves_limits(arm, q_range, tolerance)):
        return
    report = limit_violations(arm, q, tolerance)  # some joint leaves (leaves_limits is report.any, exactly)
    worst = np.max(report.overshoot.reshape(-1, q.shape[-1]), axis=0)
    details = ", ".join(f"{name} by {worst[arm.joint_names.index(name)]:.3g} rad" for name in report.joint_names)
    warn(
        f"the motion leaves the joint limits on the way: {details}. The law knows no limits; the motion is "
        "returned as planned (try a longer duration, other sigma or an intermediate goal)",
        JointLimitWarning,
    )
