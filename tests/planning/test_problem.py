"""ReachProblem: the resolver's numbers against independent references, max_samples against the samples
planned, describe() naming every rule, and reach() as resolve + sample."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import mvreach as mr
from mvreach.core.rollout import DEFAULT_SETTLE, PAPER_SETTLE_FRACTION, PAPER_SETTLE_SHARE, rollout
from mvreach.planning.limits import MAX_DURATION_OVER_SIGMA, duration_lower_bound
from mvreach.planning.preset import load_preset
from mvreach.planning.problem import ReachProblem
from mvreach.planning.rules import PostureRule, SettleRule, TimingRule

PRESET = load_preset("human")
HUMAN = mr.HumanArm()
PLANAR = mr.PlanarArm([0.3, 0.33])
MOTION_FIELDS = ("t", "q", "qd", "qdd", "qddd", "target", "sigma", "lag", "weights")


def _same_motion(a: mr.Motion, b: mr.Motion) -> None:
    for name in MOTION_FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.duration, a.settle) == (b.duration, b.settle)


def test_the_problem_samples_as_the_core_rollout_of_its_own_numbers() -> None:
    """For fixed durations the problem's motion is the core rollout of the problem's per-joint sigma, weights,
    lag and settling time (the core knows no presets, arms or rules), bit for bit."""
    rng = np.random.default_rng(11)
    for case in range(8):
        n = int(rng.integers(2, 8))
        start, goal = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
        duration = float(rng.uniform(0.3, 1.5))
        arguments = {
            "sigma": rng.uniform(0.1, 0.4, n) if case % 2 else None,
            "lag": float(rng.uniform(0.01, 0.06)) if case % 3 == 0 else None,
            "settle": None if case % 4 else float(rng.uniform(0.0, 0.4)),
            "rate": float(rng.uniform(50, 1500)),
            "aim": ("goal", "paper")[case % 2],
        }
        if n == 7 and case % 2 == 0:
            arguments["preset"] = PRESET
        problem = ReachProblem.resolve(start, goal, duration, **arguments)
        reference = rollout(
            start, goal, duration, sigma=problem.sigma, weights=problem.weights, lag=problem.lag,
            settle=problem.settle.settle(duration), rate=arguments["rate"], aim=arguments["aim"],
        )  # fmt: skip
        _same_motion(problem.sample(), reference)


def test_the_preset_rules_give_the_preset_numbers() -> None:
    """Preset on HumanArm: sigma by group (q1-q3 shoulder, q4 elbow, q5-q7 distal), weights 1, v, a v lag^2,
    the settling time the preset's share f of the whole time, so T_s = t_f f / (1 - f)."""
    start, goal = np.full(7, 0.1), np.full(7, 0.3)
    problem = ReachProblem.resolve(start, goal, 0.9, arm=HUMAN, preset="human")
    expected_sigma = [PRESET.shoulder_sigma] * 3 + [PRESET.elbow_sigma] + [PRESET.distal_sigma] * 3
    np.testing.assert_array_equal(problem.sigma, expected_sigma)
    v, a, lag = PRESET.velocity_weight, PRESET.acceleration_factor, PRESET.lag
    np.testing.assert_allclose(problem.weights, [1.0] * 7 + [v] * 7 + [a * v * lag * lag] * 7, rtol=1e-15)
    np.testing.assert_array_equal(problem.lag, np.full(7, lag))
    f = PRESET.settle_fraction
    assert problem.settle == SettleRule("share_of_total_time", f)
    t_s = problem.settle.settle(0.9)
    assert t_s == pytest.approx(0.9 * f / (1 - f), rel=1e-15)
    assert t_s / (0.9 + t_s) == pytest.approx(f, rel=1e-14)
    assert dict(problem.origins) == {"sigma": "preset", "weights": "preset", "lag": "preset"}
    # what is given wins over the preset, and a lag of 0 drops the acceleration weights
    given = ReachProblem.resolve(start, goal, 0.9, arm=HUMAN, preset="human", sigma=0.25, lag=0.0, settle=0.2)
    np.testing.assert_array_equal(given.sigma, np.full(7, 0.25))
    assert given.weights.shape == (14,) and given.settle == SettleRule("seconds", 0.2)
    assert dict(given.origins) == {"sigma": "given", "weights": "preset", "lag": "given"}


def test_settle_rules_follow_the_arguments() -> None:
    start, goal = [0.0, 1.0], [0.5, 1.4]
    assert ReachProblem.resolve(start, goal, 0.8).settle == SettleRule("seconds", DEFAULT_SETTLE)
    assert ReachProblem.resolve(start, goal, 0.8, settle=0.1).settle == SettleRule("seconds", 0.1)
    searched = ReachProblem.resolve(start, goal, None, max_velocity=2.0)
    assert searched.settle == SettleRule("share_of_duration", 0.3 / 0.8)
    fixed_sigma = ReachProblem.resolve(start, goal, None, max_velocity=2.0, settle=0.2, timing="fixed-sigma")
    assert fixed_sigma.settle == SettleRule("seconds", 0.2)
    # the shape-keeping default: 0.2 s is the settling time of the shape at its shape duration, scaled with t_f
    shaped = ReachProblem.resolve(start, goal, None, max_velocity=2.0, settle=0.2, shape_duration=0.8)
    assert shaped.settle == SettleRule("share_of_duration", 0.2 / 0.8)
    assert shaped.sample().settle == pytest.approx(0.25 * shaped.sample().duration, rel=1e-15)
    motion = searched.sample()
    assert motion.settle == pytest.approx(0.375 * motion.duration, rel=1e-15)
    # the paper's shares, of t_f and of T, are one rule: 0.3 s after 0.8 s
    assert PAPER_SETTLE_SHARE == pytest.approx(0.375, rel=1e-15)
    assert PAPER_SETTLE_FRACTION == pytest.approx(0.3 / 1.1, rel=1e-15)
    assert SettleRule("share_of_total_time", PAPER_SETTLE_FRACTION).settle_share == pytest.approx(0.375, rel=1e-15)
    assert mr.Preset(0.1, 0.2, 0.3, 0.1).settle_fraction == PAPER_SETTLE_FRACTION


def test_the_timing_rule_holds_the_search_interval_of_the_limits() -> None:
    """The interval against the kinematic bound and the 30 sigma ceiling, computed here from the amplitudes."""
    start, goal = np.array([0.0, 1.0]), np.array([0.5, 1.4])
    problem = ReachProblem.resolve(
        start, goal, None, sigma=[0.2, 0.3], max_acceleration=[5.0, 8.0], timing="fixed-sigma"
    )
    assert problem.timing.searched and problem.limits is not None
    lower = duration_lower_bound(np.abs(goal - start), problem.limits, 0.0, 0.375)
    amplitude, a_max = np.abs(goal - start), np.array([5.0, 8.0])
    # rest to rest over t_f (1 + 0.375): 2 sqrt(A / a_max) bounds the whole time
    assert lower == pytest.approx(float(np.max(2 * np.sqrt(amplitude / a_max))) / 1.375, rel=1e-12)
    upper = max(MAX_DURATION_OVER_SIGMA * 0.3, 2 * lower)
    assert problem.timing == TimingRule(None, lower, upper, method="fixed-sigma")
    assert problem.timing.lower is not None and problem.timing.upper is not None
    assert problem.timing.lower <= problem.sample().duration <= problem.timing.upper
    # a fast law (sigma 0.01 s) under a slow limit: 2 x the kinematic bound, not 30 sigma, is the ceiling the
    # search walks up to (here in vain: the law's peaks scale with 1 / sigma, whatever t_f)
    fast = ReachProblem.resolve(start, goal, None, sigma=0.01, max_velocity=1.0, timing="fixed-sigma")
    assert fast.timing.lower is not None and fast.timing.upper == 2.0 * fast.timing.lower > 30 * 0.01
    with pytest.raises(ValueError, match=f"no duration up to {fast.timing.upper:.4g} s keeps every joint"):
        fast.sample()
    fixed = ReachProblem.resolve(start, goal, 2.0, sigma=0.2)
    assert fixed.timing == TimingRule(2.0) and not fixed.timing.searched and fixed.limits is None


def _random_problems(seed: int, count: int) -> list[dict[str, object]]:
    """Arguments of reach: presets, sigma='auto', goal_hand, limits, fixed and searched durations, rates. A
    limit is given as ``limit_factor`` x the peak of the motion planned at 1 s (fixed duration: at it)."""
    rng = np.random.default_rng(seed)
    problems: list[dict[str, object]] = []
    while len(problems) < count:
        kind = len(problems) % 4
        rate = float(rng.uniform(30.0, 1500.0))
        duration = None if rng.random() < 0.5 else float(rng.uniform(0.2, 1.5))
        factor = 1.0 + float(rng.uniform(0.02, 1.0))  # feasible at 1 s (searched) or at the fixed duration
        if kind == 0:  # planar, sigma auto, a hand goal
            start = np.array([0.3, 1.4]) + rng.uniform(-0.2, 0.2, 2)
            hand = PLANAR.fk(start + rng.uniform(-0.4, 0.4, 2))
            arguments = {"start": start, "goal_hand": hand, "arm": PLANAR, "sigma": "auto"}
        elif kind == 1:  # the human preset on HumanArm
            middle = HUMAN.limits.mean(axis=1)
            start, goal = middle + rng.uniform(-0.2, 0.2, 7), middle + rng.uniform(-0.2, 0.2, 7)
            arguments = {"start": start, "goal": goal, "arm": HUMAN, "preset": "human"}
        elif kind == 2:  # a batch, own sigma and lag, a settling time given
            start, goal = rng.uniform(-1, 1, (3, 3)), rng.uniform(-1, 1, (3, 3))
            arguments = {"start": start, "goal": goal, "sigma": rng.uniform(0.1, 0.3, (3, 3)), "lag": 0.03,
                         "settle": float(rng.choice([0.0, rng.uniform(0.05, 0.4)]))}  # fmt: skip
        else:  # the default sigma, a jerk limit with a lag
            arguments = {"start": rng.uniform(-1, 1, 2), "goal": rng.uniform(-1, 1, 2), "lag": 0.05}
        limited = duration is None or rng.random() < 0.3
        problems.append({**arguments, "duration": duration, "rate": rate, "limit_factor": factor if limited else None})
    return problems


@pytest.mark.parametrize("arguments", _random_problems(5, 16), ids=lambda a: "")
def test_max_samples_bounds_the_samples_planned_and_is_exact_for_fixed_durations(arguments) -> None:
    arguments = dict(arguments)
    factor = arguments.pop("limit_factor")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # joint limits left on the way, sigma table ranges: not checked here
        if factor is not None:
            nominal = mr.reach(**{**arguments, "duration": arguments["duration"] or 1.0})
            kind = "max_jerk" if "lag" in arguments and "sigma" not in arguments else "max_velocity"
            rows = {"max_velocity": motion_peak(nominal.qd), "max_jerk": motion_peak(nominal.qddd)}
            arguments[kind] = factor * rows[kind]
        problem = ReachProblem.resolve(**arguments)
        motion = problem.sample()
    assert problem.timing.searched == (arguments["duration"] is None)
    count = motion.t.shape[0]
    if problem.timing.searched:
        assert count <= problem.max_samples()
        assert problem.samples(motion.duration) == count  # the count at the duration found is exact
    else:
        assert problem.max_samples() == count
    rate = 0.5 * problem.rate
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert problem.samples(motion.duration, rate) == problem.sample(rate=rate).t.shape[0]


def motion_peak(values: np.ndarray) -> np.ndarray:
    """Largest |value| of every joint over the samples (and the batch), (n,)."""
    return np.abs(values.reshape(-1, values.shape[-1])).max(axis=0)


def test_samples_is_the_length_of_the_sample_times_at_the_edges() -> None:
    """Whole times just below, at and just above a sample time, and one too long to count."""
    for settle in (0.0, 0.3, 0.30049, 0.3005, 0.30051):
        problem = ReachProblem.resolve([0.0, 1.0], [0.5, 1.4], 0.8, settle=settle, rate=1000.0)
        assert problem.max_samples() == problem.sample().t.shape[0], settle
    huge = ReachProblem.resolve([0.0, 1.0], [0.5, 1.4], 1e308, rate=1e9)
    assert huge.max_samples() == float("inf")


def test_reach_is_resolve_and_sample_to_the_bit() -> None:
    cases = [
        {"start": [0.0, 1.0], "goal": [0.5, 1.4], "duration": 0.8, "sigma": 0.2},
        {"start": [0.3, 1.2], "goal_hand": [0.2, 0.4], "duration": 0.8, "arm": PLANAR, "sigma": "auto"},
        {"start": np.full(7, 0.1), "goal": np.full(7, 0.3), "duration": 0.9, "preset": "human", "arm": HUMAN},
        {"start": [0.0, 1.0], "goal": [0.5, 1.4], "duration": None, "lag": 0.05, "max_jerk": 300.0, "rate": 200.0},
    ]
    for arguments in cases:
        motion, problem = mr.reach(**arguments), ReachProblem.resolve(**arguments)
        _same_motion(motion, problem.sample())
        if motion.hand is not None:
            np.testing.assert_array_equal(motion.hand, problem.sample().hand)
        _same_motion(mr.reach(**{**arguments, "rate": 333.0}), problem.sample(rate=333.0))
        assert problem.sample(dtype="float32").q.dtype == np.float32


def test_describe_names_every_rule() -> None:
    problem = ReachProblem.resolve(
        [0.3, 1.2], goal_hand=[0.2, 0.4], duration=None, arm=PLANAR, sigma="auto", max_velocity=[2.0, 3.0]
    )
    text = problem.describe()
    lines = text.splitlines()
    assert lines[0].startswith("ReachProblem: 2 joints") and "PlanarArm" in lines[0]
    assert "inverse kinematics" in text and "[0.2, 0.4] m" in text  # the posture rule
    assert "t_f = k x 1 s: the motion at t_f = 1 s stretched in time by the smallest k" in text  # the timing rule
    searched = ReachProblem.resolve([0.3, 1.2], [0.5, 1.0], None, max_velocity=2.0, timing="fixed-sigma").describe()
    assert "t_f = the shortest within the limits with sigma held fixed, searched in [" in searched
    assert "at most " in searched
    assert "T_s = 0.375 x t_f (the paper's 0.3 s after 0.8 s" in text  # the settle rule
    assert "sigma:" in text and "(auto)" in text and "weights:" in text and "(default)" in text
    assert "limits:  velocity [2., 3.] rad/s" in text and "aim:     goal" in text
    assert f"Hz, float64, {problem.max_samples():,} per motion" in text  # exact: the stretch is known
    assert problem.max_samples() == problem.sample().t.shape[0]
    fixed = ReachProblem.resolve(np.full(7, 0.1), np.full(7, 0.3), 0.9, preset=PRESET).describe()
    assert "t_f = 0.9 s (fixed)" in fixed and "(preset)" in fixed
    f = PRESET.settle_fraction
    assert f"T_s = {f:.6g} x the whole time T = t_f + T_s, so {f / (1 - f):.6g} x t_f (preset)" in fixed
    assert "goal posture as given" in fixed and "limits:  none" in fixed and ", 1,191 per motion" in fixed


def test_the_problem_is_a_frozen_value() -> None:
    a = ReachProblem.resolve([0.0, 1.0], [0.5, 1.4], 0.8, sigma=0.2)
    b = ReachProblem.resolve(np.array([0.0, 1.0]), (0.5, 1.4), 0.8, sigma=[0.2, 0.2])
    assert a == b and a != ReachProblem.resolve([0.0, 1.0], [0.5, 1.4], 0.8, sigma=0.21)
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.settle = SettleRule("seconds", 0.1)  # type: ignore[misc]
    with pytest.raises(TypeError):
        hash(a)
    given = np.array([0.0, 1.0])
    c = ReachProblem.resolve(given, [0.5, 1.4], 0.8)
    given[0] = 9.0  # the problem holds its own copy of the postures
    assert c.start[0] == 0.0 and c == ReachProblem.resolve([0.0, 1.0], [0.5, 1.4], 0.8)
    assert a.batch_size is None and ReachProblem.resolve(np.zeros((3, 2)), [0.5, 1.4], 0.8).batch_size == 3


@pytest.mark.parametrize(
    ("build", "error", "message"),
    [
        (lambda: SettleRule("minutes", 1.0), ValueError, "kind must be one of"),
        (lambda: SettleRule("seconds", -0.1), ValueError, r"value of a 'seconds' settle rule must be in \[0, inf\)"),
        (lambda: SettleRule("share_of_total_time", 1.0), ValueError, r"must be in \[0, 1\)"),
        (lambda: PostureRule("natural_guess"), ValueError, "kind must be one of"),
        (lambda: PostureRule("inverse_kinematics"), ValueError, "goal_hand is given with, and only with"),
        (lambda: TimingRule(None), ValueError, "needs a duration, a search interval"),
        (lambda: TimingRule(None, 0.1, 1.0), ValueError, "shape_duration with, and only with, method 'shape'"),
        (lambda: TimingRule(None, method="quick"), ValueError, "method must be one of"),
        (lambda: TimingRule(1.0, 0.5, None), ValueError, "lower and upper"),
    ],
)
def test_rules_refuse_bad_values_naming_them(build, error, message) -> None:
    with pytest.raises(error, match=message):
        build()


def test_the_controller_resolves_through_the_same_resolver() -> None:
    """ReachController's settling time and aim are the problem's (preset's share of T; the landing aim)."""
    start, goal = np.full(7, 0.1), np.full(7, 0.3)
    controller = mr.ReachController(start, goal, 0.9, preset="human")
    problem = ReachProblem.resolve(start, goal, 0.9, preset="human")
    assert controller.settle == problem.settle.settle(0.9)
    np.testing.assert_array_equal(controller.target, problem.sample().target)
    np.testing.assert_array_equal(controller.goal, problem.goal)
    with pytest.raises(ValueError, match="single postures"):
        mr.ReachController(np.zeros((2, 2)), [0.5, 1.4], 0.8)
