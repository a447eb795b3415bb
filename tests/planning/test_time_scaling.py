"""duration=None under limits keeps the shape and stretches time (issue 26, mvreach.planning.time_scaling).

The references are independent of the implementation: the reference motion is planned by reach() at its shape
duration, on its own sample grid; the stretched motion is sampled at rate / k so that its samples fall on the
instants k t of the reference's, and the two are compared value by value. The time scale is checked against the
closed form computed here from peaks sampled at 100 kHz, and the limits against the motion re-planned at
100 kHz through the public API with the settings the Motion records.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import mvreach as mr
from mvreach.planning.limits import MIN_SCALE, RateLimits, distinct_numbers, limit_scale, peak_rates

PROBLEMS = {
    "paper's law, velocity and acceleration": (
        [0.0, 1.0, -0.5], [0.8, -0.2, 0.4], {"sigma": 0.2}, {"max_velocity": 1.2, "max_acceleration": 6.0},
    ),
    "lag, all three limits, per joint": (
        [0.0, 1.0, -0.5], [0.8, -0.2, 0.4], {"sigma": [0.2, 0.3, 0.15], "lag": 0.05},
        {"max_velocity": [1.0, 2.0, 1.5], "max_acceleration": [5.0, 9.0, 20.0], "max_jerk": [60.0, 300.0, 40.0]},
    ),
    "lag with acceleration weights (3n)": (
        [0.3], [1.4], {"sigma": 0.25, "lag": 0.04, "weights": [1.0, 0.1, 1e-3]}, {"max_jerk": 80.0},
    ),
    "loose limits: sped up (k < 1)": ([0.0, 0.2], [0.1, 0.3], {"sigma": 0.2}, {"max_velocity": 5.0}),
}  # fmt: skip


def _limit_values(limits: dict, n: int) -> np.ndarray:
    rows = [np.broadcast_to(np.asarray(limits.get(key, np.inf), dtype=float), (n,)) for key in
            ("max_velocity", "max_acceleration", "max_jerk")]  # fmt: skip
    return np.stack(rows)


def _reference(start, goal, settings, shape_duration=1.0, settle=0.375, rate=1000.0):
    return mr.reach(start, goal, shape_duration, settle=settle, rate=rate, **settings)


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_the_motion_is_the_reference_in_stretched_time(name):
    start, goal, settings, limits = PROBLEMS[name]
    motion = mr.reach(start, goal, None, **settings, **limits)
    k = motion.time_scale
    reference = _reference(start, goal, settings)
    stretched = mr.reach(start, goal, None, rate=1000.0 / k, **settings, **limits)
    assert stretched.time_scale == k  # the scale does not depend on the rate
    assert stretched.t.shape == reference.t.shape
    np.testing.assert_allclose(stretched.t, k * reference.t, rtol=1e-12, atol=1e-12)
    assert np.abs(stretched.q - reference.q).max() <= 1e-9  # |q(k t) - q_ref(t)|
    for power, ours, theirs in ((1, stretched.qd, reference.qd), (2, stretched.qdd, reference.qdd),
                                (3, stretched.qddd, reference.qddd)):  # fmt: skip
        assert np.abs(ours * k**power - theirs).max() <= 1e-9 * np.abs(theirs).max()
    # the Motion records the settings actually used: sigma, lag, t_f and T_s times k, P0 and C0 kept
    n = len(start)
    sigma = np.broadcast_to(np.asarray(settings["sigma"], dtype=float), (n,))
    np.testing.assert_allclose(motion.sigma, k * sigma, rtol=1e-15)
    np.testing.assert_allclose(motion.lag, k * np.broadcast_to(settings.get("lag", 0.0), (n,)), rtol=1e-15)
    assert motion.duration == pytest.approx(k, rel=1e-15) and motion.settle == pytest.approx(0.375 * k, rel=1e-15)
    w, w_ref = motion.weights, reference.weights
    np.testing.assert_allclose(w[:n], w_ref[:n], rtol=1e-15)
    np.testing.assert_allclose(w[n : 2 * n], w_ref[n : 2 * n] * k**2, rtol=1e-15)
    np.testing.assert_allclose(w[2 * n :], w_ref[2 * n :] * k**4, rtol=1e-15)
    p0 = motion.sigma**2 * w[:n] / w[n : 2 * n]
    np.testing.assert_allclose(p0, sigma**2 * w_ref[:n] / w_ref[n : 2 * n], rtol=1e-14)
    assert np.abs(motion.q[-1] - goal).max() < 1e-9 and np.all(motion.qd[-1] == 0.0)


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_the_scale_is_the_closed_form_and_every_limit_holds_tightly(name):
    start, goal, settings, limits = PROBLEMS[name]
    values = _limit_values(limits, len(start))
    motion = mr.reach(start, goal, None, **settings, **limits)
    # the closed form from the reference's peaks sampled at 100 kHz (they can only under-state a peak, by
    # about (h / sigma)^2 / 8 < 1e-7)
    fine = _reference(start, goal, settings, rate=1e5)
    peaks = peak_rates(fine.qd, fine.qdd, fine.qddd)
    with np.errstate(divide="ignore"):
        expected = np.nanmax(
            np.where(np.isfinite(values), (peaks / values) ** (1.0 / np.array([[1.0], [2.0], [3.0]])), 0)
        )
    assert motion.time_scale == pytest.approx(expected, rel=1e-6)
    if name.startswith("loose"):
        assert motion.time_scale < 1.0  # sped up to the limit
    # every limit holds on the samples at 1 kHz and 10 kHz, and between them (Motion.at)
    for rate in (1000.0, 1e4):
        sampled = motion if rate == 1000.0 else mr.reach(start, goal, None, rate=rate, **settings, **limits)
        assert np.all(peak_rates(sampled.qd, sampled.qdd, sampled.qddd) <= values * (1 + 1e-9))
    inner = (motion.t[:-1, None] + np.diff(motion.t)[:, None] * np.linspace(0.05, 0.95, 10)).ravel()
    state = motion.at(inner)
    assert np.all(np.abs(state.qd).max(axis=0) <= values[0] * (1 + 1e-9))
    assert np.all(np.abs(state.qdd).max(axis=0) <= values[1] * (1 + 1e-9))
    # and the binding one is used: the same motion at 100 kHz through the public API, its own settings
    dense = mr.reach(start, goal, motion.duration, sigma=motion.sigma, lag=motion.lag, weights=motion.weights,
                     settle=motion.settle, rate=1e5)  # fmt: skip
    used = peak_rates(dense.qd, dense.qdd, dense.qddd) / values
    assert 1 - 1e-6 <= used.max() <= 1 + 1e-9


def test_the_closed_form_scale():
    limits = RateLimits(np.array([[1.0, np.inf], [4.0, np.inf], [np.inf, 8.0]]))
    peaks = np.array([[0.5, 9.0], [16.0, 9.0], [1e9, 64.0]])  # joint 2: jerk only, (64 / 8)^(1/3) = 2
    assert limit_scale(peaks, limits) == pytest.approx(2.0, rel=1e-15)
    peaks[2, 1] *= 27.0
    assert limit_scale(peaks, limits) == pytest.approx(6.0, rel=1e-15)  # jerk: the cube root
    peaks[1, 0] *= 9.0
    assert limit_scale(peaks, limits) == pytest.approx(6.0, rel=1e-15)  # acceleration: the square root
    assert limit_scale(np.zeros((3, 2)), limits) == MIN_SCALE


def test_a_batch_shares_one_scale_and_a_motion_at_rest_is_planned():
    start = np.zeros((3, 2))
    goal = np.array([[0.5, 0.2], [1.0, -0.4], [0.2, 0.1]])
    batch = mr.reach(start, goal, None, sigma=0.2, max_velocity=1.0)
    single = mr.reach(start[1], goal[1], None, sigma=0.2, max_velocity=1.0)  # the largest reach decides
    assert batch.time_scale == pytest.approx(single.time_scale, rel=1e-12)
    assert batch.first().time_scale == batch.time_scale
    assert np.abs(batch.qd).max() == pytest.approx(1.0, rel=1e-6)
    still = mr.reach([0.4, 0.4], [0.4, 0.4], None, sigma=0.2, max_velocity=1.0)
    assert still.time_scale == MIN_SCALE and np.all(still.q == 0.4)


def test_settle_and_shape_duration():
    start, goal = [0.0, 1.0], [0.5, 1.4]
    # a settling time given in seconds is the shape's, at its shape duration: it scales with t_f
    motion = mr.reach(start, goal, None, sigma=0.2, settle=0.3, shape_duration=0.8, max_velocity=0.5)
    assert motion.duration == pytest.approx(0.8 * motion.time_scale, rel=1e-15)
    assert motion.settle == pytest.approx(0.3 * motion.time_scale, rel=1e-15)
    reference = mr.reach(start, goal, 0.8, sigma=0.2, settle=0.3, rate=1000.0)
    stretched = mr.reach(start, goal, None, sigma=0.2, settle=0.3, shape_duration=0.8, max_velocity=0.5,
                         rate=1000.0 / motion.time_scale)  # fmt: skip
    assert np.abs(stretched.q - reference.q).max() <= 1e-9
    # settle=0: the motion ends at t_f, still moving, stretched all the same
    free = mr.reach(start, goal, None, sigma=0.2, settle=0.0, max_acceleration=3.0)
    assert free.settle == 0.0 and free.t[-1] == free.duration
    assert np.abs(free.qdd).max() == pytest.approx(3.0, rel=1e-6)


def test_the_human_preset_keeps_its_shape_at_one_second():
    arm = mr.HumanArm()
    start, goal = np.full(7, 0.1), np.array([0.5, -0.3, 0.4, 1.2, -0.2, 0.3, 0.1])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mr.JointLimitWarning)
        motion = mr.reach(start, goal, None, arm=arm, preset="human", max_velocity=1.0, max_acceleration=5.0)
        reference = mr.reach(start, goal, 1.0, arm=arm, preset="human")
    k = motion.time_scale
    np.testing.assert_allclose(motion.sigma, k * reference.sigma, rtol=1e-15)
    assert motion.duration == pytest.approx(k, rel=1e-15)
    assert motion.settle == pytest.approx(k * reference.settle, rel=1e-12)  # the preset's share of T
    used = np.array([np.abs(motion.qd).max(axis=0).max() / 1.0, np.abs(motion.qdd).max(axis=0).max() / 5.0])
    assert used.max() <= 1 + 1e-9 and used.max() >= 1 - 1e-6


def test_bad_timing_arguments_are_refused_naming_them():
    with pytest.raises(ValueError, match="timing must be one of 'shape', 'fixed-sigma'"):
        mr.reach([0.0], [1.0], None, max_velocity=1.0, timing="fast")
    with pytest.raises(ValueError, match="shape_duration must be > 0"):
        mr.reach([0.0], [1.0], None, max_velocity=1.0, shape_duration=0.0)
    for extra in ({"duration": 0.8}, {"timing": "fixed-sigma"}):
        arguments = {"duration": None, "max_velocity": 1.0, **extra}
        with pytest.raises(ValueError, match="shape_duration is the movement time .s. of the shape kept"):
            mr.reach([0.0], [1.0], shape_duration=0.5, **arguments)
    with pytest.raises(ValueError, match="shape_duration is the movement time .s. of the shape kept"):
        mr.reach([0.0], [1.0], 0.8, shape_duration=0.5)  # no limits


# ---------------------------------------------------------------------------------------- messages (item 3)
def test_values_are_printed_so_that_they_differ_from_the_limit():
    assert distinct_numbers(1.0000001, 1.0) == ("1.0000001", "1")
    assert distinct_numbers(2.5, 2.175) == ("2.5", "2.175")
    assert distinct_numbers(2.17500004, 2.175) == ("2.17500004", "2.175")


def test_a_break_just_above_the_limit_does_not_read_as_equal():
    """The old message read 'reaches 1.234 rad/s, above its velocity limit 1.234 rad/s'."""
    nominal = mr.reach([0.0], [1.0], 1.0, sigma=0.2)
    peak = float(np.abs(nominal.qd).max())
    with pytest.raises(ValueError, match="breaks a limit") as caught:
        mr.reach([0.0], [1.0], 1.0, sigma=0.2, max_velocity=peak * (1 - 1e-7))
    found = re.search(r"reaches ([\d.e+-]+) rad/s, ([\d.e+-]+) % above its velocity limit ([\d.e+-]+) rad/s",
                      str(caught.value))  # fmt: skip
    assert found is not None, str(caught.value)
    value, percent, limit = (float(found.group(i)) for i in (1, 2, 3))
    assert value > limit and 0.0 < percent < 1e-3


@pytest.mark.parametrize("settle", [None, 0.2])
def test_a_breaking_duration_names_the_shortest_of_its_shape_and_the_call_that_plans_it(settle):
    start, goal, settings = [0.0, 1.0], [0.9, 0.2], {"sigma": 0.2, "lag": 0.05}
    limits = {"max_velocity": [1.5, 2.0], "max_acceleration": 6.0, "max_jerk": 100.0}
    extra = {} if settle is None else {"settle": settle}
    with pytest.raises(ValueError, match="duration = 0.6 s breaks a limit: joint 'joint") as caught:
        mr.reach(start, goal, 0.6, **settings, **extra, **limits)
    message = str(caught.value)
    found = re.search(r"t_f = ([\d.e+-]+) s \(\+ ([\d.e+-]+) s settling\).* plan it with duration=None, "
                      r"shape_duration=([\d.e+-]+), settle=([\d.e+-]+)$", message)  # fmt: skip
    assert found is not None, message
    t_f, t_s, shape_duration, given_settle = (float(found.group(i)) for i in (1, 2, 3, 4))
    assert shape_duration == 0.6 and given_settle == (0.3 if settle is None else settle)  # the default 0.3 s
    # the call it names plans exactly what it says, the settling time included
    planned = mr.reach(start, goal, None, shape_duration=shape_duration, settle=given_settle, **settings, **limits)
    assert t_f >= planned.duration > t_f * (1 - 1e-5)  # rounded up at the 6th digit
    assert planned.settle == pytest.approx(t_s, rel=1e-3)
    # the same motion (its shape at 0.6 s) stretched: the given one at the scale k
    given = mr.reach(start, goal, 0.6, **settings, **extra)
    k = planned.time_scale
    stretched = mr.reach(start, goal, None, shape_duration=0.6, settle=given_settle, rate=1000.0 / k, **settings,
                         **limits)  # fmt: skip
    assert np.abs(stretched.q - given.q).max() <= 1e-9


def test_a_natural_duration_that_breaks_the_arms_limits_suggests_a_call_that_plans():
    """The human preset's natural duration checked against the Panda's own velocity limits: the message says
    where the duration comes from, and the suggested call does not fall back on the natural duration again
    (shape_duration asks for the limits' timing)."""
    arm = mr.load_arm("panda")
    q0 = arm.limits.mean(axis=1)
    goal = np.minimum(q0 + np.array([2.5, 1.5, 2.0, 1.0, 2.0, 1.5, 2.5]), arm.limits[:, 1] - 1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mr.JointLimitWarning)
        with pytest.raises(ValueError, match="the preset's natural duration [\\d.]+ s breaks a limit") as caught:
            mr.reach(q0, goal, None, arm=arm, preset="human")
        found = re.search(r"shape_duration=([\d.e+-]+), settle=([\d.e+-]+)$", str(caught.value))
        assert found is not None
        motion = mr.reach(q0, goal, None, arm=arm, preset="human", shape_duration=float(found.group(1)),
                          settle=float(found.group(2)), rate=1e5)  # fmt: skip
    assert np.abs(motion.qd).max(axis=0).max() == pytest.approx(arm.max_velocity.min(), rel=1e-6)
