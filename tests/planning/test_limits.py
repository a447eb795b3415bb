"""Velocity, acceleration and jerk limits (mvreach.planning.limits through reach()), property-tested with hypothesis.

The fixed-sigma search (``timing="fixed-sigma"``, the default before issue 26; the shape-keeping default is
tested in test_time_scaling.py). Each example draws a 7-joint problem (start, goal, sigma per joint, lag,
limits per joint) and checks the three promises of that search: a motion planned with duration=None respects
every limit on every sample (to 1e-9 relative); it is tight (1 % shorter breaks a limit, which reach()
reports); and a breaking duration raises ValueError naming the joint, the limit, the value reached and the
shortest duration. The limits hold in continuous time too, at any rate (issue 23): the fuzz cases that broke
them between samples are checked against the same motion sampled at 200 kHz, and so is the shortest duration
without a settling phase.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

import mvreach as mr
from mvreach.planning.limits import KINDS, RELATIVE_TOLERANCE, check_rate_limits, peak_rates

N = 7


def _problem(seed: int):
    """A 7-joint problem whose limits are 0.6-1.5 times the peaks of its own 0.6 s motion (so most are feasible)."""
    rng = np.random.default_rng(seed)
    start = rng.uniform(-1.5, 1.5, N)
    goal = start + rng.uniform(-1.2, 1.2, N)
    sigma = rng.uniform(0.08, 0.4, N)
    lag = float(rng.choice([0.0, rng.uniform(0.02, 0.12)]))
    nominal = mr.reach(start, goal, 0.6, sigma=sigma, lag=lag, settle=0.225)
    peaks = peak_rates(nominal.qd, nominal.qdd, nominal.qddd) * rng.uniform(0.6, 1.5, (3, N))
    limits = {"max_velocity": peaks[0], "max_acceleration": None, "max_jerk": None}
    if rng.random() < 0.7:
        limits["max_acceleration"] = peaks[1]
    if lag > 0.0 and rng.random() < 0.7:
        limits["max_jerk"] = peaks[2]
    return start, goal, sigma, lag, limits


def _within(motion, limits_kwargs):
    limits = check_rate_limits(**limits_kwargs, n_joints=N)
    peaks = peak_rates(motion.qd, motion.qdd, motion.qddd)
    return np.all(peaks <= limits.values * (1.0 + RELATIVE_TOLERANCE))


#: Seeds are drawn, not built: shrinking them teaches nothing, so hypothesis only generates.
PROPERTY = settings(
    max_examples=25,
    deadline=None,
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=[HealthCheck.too_slow],
)


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1), rate=st.sampled_from([250.0, 1000.0]))
def test_shortest_duration_respects_every_limit_and_is_tight(seed, rate):
    start, goal, sigma, lag, limits = _problem(seed)
    try:
        motion = mr.reach(start, goal, None, sigma=sigma, lag=lag, rate=rate, timing="fixed-sigma", **limits)
    except ValueError as error:  # limits below what the law reaches at any t_f (its time scale is sigma)
        assert "no duration up to" in str(error)
        assume(False)
    assert _within(motion, limits)
    assert motion.settle == pytest.approx(motion.duration * 0.3 / 0.8)
    assert np.abs(motion.q[-1] - goal).max() < 1e-9 * max(1.0, np.abs(goal).max())
    shorter = 0.99 * motion.duration
    with pytest.raises(ValueError, match="breaks a limit") as caught:
        mr.reach(
            start, goal, shorter, sigma=sigma, lag=lag, rate=rate, settle=0.3 / 0.8 * shorter, timing="fixed-sigma",
            **limits,
        )  # fmt: skip
    message = str(caught.value)
    assert re.search(
        r"joint 'joint\d' reaches [\d.e+-]+ rad/s(\^2|\^3)?, [\d.e+-]+ % above its (velocity|acceleration|jerk) limit",
        message,
    )
    shortest = float(re.search(r"shortest duration that respects every limit is ([\d.e+-]+) s", message).group(1))
    # with the settling time held at the value given, the shortest duration is longer than the breaking one and
    # respects every limit (it differs from motion.duration, whose settling time scaled with t_f)
    assert shortest > shorter
    within = mr.reach(start, goal, shortest, sigma=sigma, lag=lag, rate=rate, settle=0.3 / 0.8 * shorter, **limits)
    assert _within(within, limits)


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1), factor=st.floats(1.0, 3.0))
def test_a_given_duration_either_respects_the_limits_or_says_which(seed, factor):
    start, goal, sigma, lag, limits = _problem(seed)
    duration = factor * 0.3
    try:
        motion = mr.reach(start, goal, duration, sigma=sigma, lag=lag, **limits)
    except ValueError as error:
        assert "breaks a limit" in str(error) or "no duration" in str(error)
        return
    assert _within(motion, limits)


def test_panda_defaults_to_its_urdf_velocity_limits():
    panda = mr.load_arm("panda")
    np.testing.assert_allclose(panda.max_velocity, [2.175] * 4 + [2.61] * 3)
    q0 = panda.limits.mean(axis=1)
    with pytest.raises(ValueError, match=r"joint 'panda_joint\d' reaches .* above its velocity limit 2\.175 rad/s"):
        mr.reach(q0, q0 + 1.0, 0.3, arm=panda)
    motion = mr.reach(q0, q0 + 1.0, None, arm=panda)
    assert np.abs(motion.qd).max(axis=0).max() <= 2.175 * (1 + 1e-9)
    assert np.abs(motion.qd).max() > 2.175 * 0.999  # tight
    # limits given explicitly override the arm's; inf means none
    free = mr.reach(q0, q0 + 1.0, 0.3, arm=panda, max_velocity=np.inf)
    assert np.abs(free.qd).max() > 2.175


def test_jerk_limit_needs_a_lag_and_arguments_are_checked():
    with pytest.raises(ValueError, match="max_jerk needs lag > 0"):
        mr.reach([0.0], [1.0], None, sigma=0.2, max_jerk=50.0)
    with pytest.raises(TypeError, match="duration is required"):
        mr.reach([0.0], [1.0], None, sigma=0.2)
    for bad in (0.0, -1.0, float("nan"), [1.0, 2.0]):
        with pytest.raises(ValueError, match="max_velocity"):
            mr.reach([0.0], [1.0], 0.8, sigma=0.2, max_velocity=bad)
    with pytest.raises(TypeError, match="max_acceleration"):
        mr.reach([0.0], [1.0], 0.8, sigma=0.2, max_acceleration="fast")


def test_infeasible_limits_of_the_fixed_sigma_search_are_reported():
    with pytest.raises(ValueError, match="no duration up to .* use the default timing='shape'"):
        mr.reach([0.0], [1.0], None, sigma=0.02, settle=0.0, max_velocity=0.01, timing="fixed-sigma")
    # the default keeps the shape and stretches time: the same limits are met, tightly
    motion = mr.reach([0.0], [1.0], None, sigma=0.02, settle=0.0, max_velocity=0.01)
    assert np.abs(motion.qd).max() == pytest.approx(0.01, rel=1e-6) and motion.time_scale > 1.0


def test_batches_share_the_shortest_duration():
    start = np.zeros((3, 2))
    goal = np.array([[0.5, 0.2], [1.0, -0.4], [0.2, 0.1]])
    batch = mr.reach(start, goal, None, sigma=0.2, max_velocity=1.0)
    assert np.abs(batch.qd).max() <= 1.0 * (1 + 1e-9)
    single = mr.reach(start[1], goal[1], None, sigma=0.2, max_velocity=1.0)
    assert batch.duration == pytest.approx(single.duration, rel=1e-5)  # the largest reach decides


def _random_arm_urdf(rng: np.random.Generator, velocity: np.ndarray) -> str:
    """A random 7-revolute-joint serial URDF: random offsets, axes and position limits, the given velocity limits."""
    links = "".join(f'<link name="l{i}"/>' for i in range(9))
    joints = []
    for i in range(7):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        offset = rng.uniform(-0.3, 0.3, 3)
        low = -float(rng.uniform(1.0, 3.0))
        joints.append(
            f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
            f'<origin xyz="{offset[0]:.4f} {offset[1]:.4f} {offset[2]:.4f}"/>'
            f'<axis xyz="{axis[0]:.4f} {axis[1]:.4f} {axis[2]:.4f}"/>'
            f'<limit lower="{low:.3f}" upper="{-low:.3f}" effort="10" velocity="{velocity[i]:.9g}"/></joint>'
        )
    tip = '<joint name="tip" type="fixed"><parent link="l7"/><child link="l8"/><origin xyz="0.1 0 0"/></joint>'
    return f'<robot name="random">{links}{"".join(joints)}{tip}</robot>'


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1))
def test_random_urdf_arms_limits_default_to_the_urdf_and_hold(seed):
    """Random 7-DOF URDF arms: the URDF's velocity limits (plus random acceleration and jerk limits given to the
    arm) hold on every sample of the shortest motion, which is tight."""
    rng = np.random.default_rng(seed)
    state = rng.bit_generator.state
    probe = mr.UrdfArm(_random_arm_urdf(rng, np.ones(N)), tip="l8")
    start = rng.uniform(0.0, 0.5, N) * probe.limits[:, 0]
    goal = rng.uniform(0.0, 0.5, N) * probe.limits[:, 1]
    lag = 0.05
    nominal = mr.reach(start, goal, 0.6, sigma=0.2, lag=lag, settle=0.225, arm=probe, max_velocity=np.inf)
    peaks = peak_rates(nominal.qd, nominal.qdd, nominal.qddd) * rng.uniform(0.6, 1.5, (3, N))
    rng.bit_generator.state = state  # the same random arm, now with velocity limits from the peaks
    arm = mr.UrdfArm(_random_arm_urdf(rng, peaks[0]), tip="l8", max_acceleration=peaks[1], max_jerk=peaks[2])
    assert np.all(np.isfinite(arm.max_velocity))
    try:
        motion = mr.reach(start, goal, None, sigma=0.2, lag=lag, arm=arm, timing="fixed-sigma")
    except ValueError as error:
        assert "no duration up to" in str(error)
        assume(False)
    np.testing.assert_allclose(arm.max_velocity, peaks[0], rtol=1e-8)  # read from the URDF (9 digits written)
    limits = {"max_velocity": arm.max_velocity, "max_acceleration": peaks[1], "max_jerk": peaks[2]}
    assert _within(motion, limits)
    assert np.allclose(motion.hand[-1], arm.fk(goal), atol=1e-9)
    with pytest.raises(ValueError, match=r"joint 'j\d' reaches .* above its (velocity|acceleration|jerk) limit"):
        mr.reach(
            start, goal, 0.99 * motion.duration, sigma=0.2, lag=lag, arm=arm, settle=0.375 * 0.99 * motion.duration
        )
    shaped = mr.reach(start, goal, None, sigma=0.2, lag=lag, arm=arm)  # the default: never refused, tight
    assert _within(shaped, limits)
    assert np.max(peak_rates(shaped.qd, shaped.qdd, shaped.qddd) / np.stack(list(limits.values()))) > 1 - 1e-6


def _fine_peaks(motion, start, goal, **settings):
    """Reference peaks (3, n) of the continuous motion: the same motion (its t_f and settling time, no limits)
    sampled at 200 kHz or more, on a grid through t_f. Its samples are the motion's exact values (checked against
    a tight solve_ivp of the closed loop in test_reach.py); between them it misses a peak by at most about
    (h / sigma)^2 / 8 < 1e-7, so it can only under-state one."""
    rate = math.ceil(2e5 * motion.duration) / motion.duration
    fine = mr.reach(start, goal, motion.duration, settle=motion.settle, rate=rate, **settings)
    return peak_rates(fine.qd, fine.qdd, fine.qddd)


#: Limits hold in continuous time to this relative excess: the check grid's parabolic refinement is third order
#: in its spacing (under 1e-9 against a 200 kHz reference on random problems), the integration accurate to 1e-9.
CONTINUOUS_TOLERANCE = 1e-6

#: Issue 23, fuzzing finding 1: duration=None met the limits at its few samples only (true peak in brackets).
BETWEEN_SAMPLES = {
    "acceleration, 10 Hz (1.99x)": (
        [0.0], [0.7668], {"sigma": 1.491}, 10.0, {"max_acceleration": 144.2}, "acceleration",
    ),
    "velocity, 2 samples at rest (1.6x)": ([0.0098], [0.0], {}, 100.0, {"max_velocity": 1.0}, "velocity"),
    "jerk step at t_f, 1.4e-8 s after a 200 Hz sample (1.012x)": (
        [0.0], [1.2647], {"sigma": 0.7878, "lag": 0.185}, 200.0, {"max_jerk": 466.86}, "jerk",
    ),
}  # fmt: skip


@pytest.mark.parametrize("name", list(BETWEEN_SAMPLES))
def test_limits_hold_between_the_samples_at_any_rate(name):
    start, goal, settings, rate, limit, kind = BETWEEN_SAMPLES[name]
    motion = mr.reach(start, goal, None, rate=rate, timing="fixed-sigma", **settings, **limit)
    value = next(iter(limit.values()))
    peak = _fine_peaks(motion, start, goal, **settings)[KINDS.index(kind), 0]
    assert peak <= value * (1.0 + CONTINUOUS_TOLERANCE)
    assert peak >= value * (1.0 - 1e-3)  # and still the shortest: the limit is reached
    # independent of the output rate: the same motion at 1 kHz and 10 kHz
    for other in (1000.0, 1e4):
        other_motion = mr.reach(start, goal, None, rate=other, timing="fixed-sigma", **settings, **limit)
        assert other_motion.duration == pytest.approx(motion.duration)
    # a given duration that breaks the limit between samples only is refused
    with pytest.raises(ValueError, match=f"above its {kind} limit"):
        mr.reach(start, goal, 0.999 * motion.duration, settle=motion.settle, rate=rate, **settings, **limit)


#: Issue 23, fuzzing finding 2: with settle=0 the search started at the rest-to-rest bound 2 sqrt(A / a_max),
#: which a motion that ends moving can beat: it returned 2.000 s at 0.71x the limit, while 1.6 s peaks at 0.96x.
WITHOUT_SETTLING = {
    "acceleration, the issue's case": ({"sigma": 1.0}, {"max_acceleration": 1.0}, "acceleration"),
    "velocity": ({"sigma": 0.3}, {"max_velocity": 0.8}, "velocity"),
    "jerk, with a lag": ({"sigma": 0.5, "lag": 0.1}, {"max_jerk": 20.0}, "jerk"),
}


@pytest.mark.parametrize("name", list(WITHOUT_SETTLING))
def test_without_settling_the_duration_is_the_shortest(name):
    """The returned duration keeps the limit (continuous peaks); 0.1 % shorter breaks it."""
    settings, limit, kind = WITHOUT_SETTLING[name]
    value, row = next(iter(limit.values())), KINDS.index(kind)
    motion = mr.reach([0.0], [1.0], None, settle=0.0, timing="fixed-sigma", **settings, **limit)
    assert motion.settle == 0.0 and motion.t[-1] == motion.duration
    assert _fine_peaks(motion, [0.0], [1.0], **settings)[row, 0] <= value * (1.0 + CONTINUOUS_TOLERANCE)
    shorter = mr.reach([0.0], [1.0], 0.999 * motion.duration, settle=0.0, **settings)
    assert _fine_peaks(shorter, [0.0], [1.0], **settings)[row, 0] > value
    if name.startswith("acceleration"):
        assert motion.duration < 1.6
