"""ReachController: the online form of reach() lands at rest at the goal, also after a push."""

from __future__ import annotations

import numpy as np
import pytest

import mvreach as mr
from mvreach.core.settle import landing_acceleration, settle_order, settle_state, settle_travel

START, GOAL, DURATION = np.array([0.0, 1.5]), np.array([0.4, 1.0]), 0.8


def run(controller, dt, push_at=None, push=None, end=1.1):
    """Integrate q'' = u with u held over each step (exact for piecewise-constant u); returns t, q, qd."""
    q, qd = START.copy(), np.zeros(2)
    times, positions, velocities = [], [], []
    for k in range(int(round(end / dt)) + 1):
        t = k * dt
        if push_at is not None and k == int(round(push_at / dt)):
            qd = qd + push
        times.append(t)
        positions.append(q.copy())
        velocities.append(qd.copy())
        u = controller(t, q, qd)
        q, qd = q + qd * dt + 0.5 * u * dt**2, qd + u * dt
    return np.array(times), np.array(positions), np.array(velocities)


@pytest.mark.parametrize("v0,a0", [(1.0, -2.0), (1.0, -20.0), (0.5, 3.0)])
def test_landing_without_a_miss_is_the_blend_and_with_one_lands(v0, a0):
    duration = 0.3
    order = settle_order(v0, a0, duration)
    goal = 0.2 + settle_travel(v0, a0, duration, order)
    x = np.linspace(0.0, 1.0, 2001)
    expected = np.array([settle_state(v0, a0, duration, order, value)[2] for value in x])
    np.testing.assert_allclose(landing_acceleration(0.2, v0, a0, goal, duration, x), expected, atol=1e-10)
    # with a miss of 0.05 rad: integrate the acceleration (trapezoids) and land at rest on the new goal
    u = landing_acceleration(0.2, v0, a0, goal + 0.05, duration, x)
    dt = duration / (x.size - 1)
    velocity = v0 + np.concatenate([[0.0], np.cumsum(0.5 * (u[1:] + u[:-1]) * dt)])
    position = 0.2 + np.sum(0.5 * (velocity[1:] + velocity[:-1]) * dt)
    # trapezoid error O(dt^2) ~ 1e-7
    assert velocity[-1] == pytest.approx(0.0, abs=1e-6) and u[-1] == pytest.approx(0.0, abs=1e-9)
    assert position == pytest.approx(goal + 0.05, abs=1e-6)
    assert u[0] == pytest.approx(a0)


def test_unperturbed_controller_reproduces_reach_at_first_order_in_dt():
    motion = mr.reach(START, GOAL, DURATION, sigma=0.2, rate=1000.0)
    errors = []
    for dt in (2e-4, 1e-4):
        controller = mr.ReachController(START, GOAL, DURATION, sigma=0.2)
        t, q, _ = run(controller, dt)
        stride = int(round(1e-3 / dt))
        errors.append(np.abs(q[::stride] - motion.q).max())
    assert errors[1] < 2e-4
    assert 1.6 < errors[0] / errors[1] < 2.4  # the error is the integrator's, O(dt)


def test_controller_lands_after_a_push_where_open_loop_replay_does_not():
    dt, push = 1e-4, np.array([0.4, -0.3])
    controller = mr.ReachController(START, GOAL, DURATION, sigma=0.2)
    _, q, qd = run(controller, dt, push_at=0.4, push=push)
    assert np.abs(q[-1] - GOAL).max() < 1e-4 and np.abs(qd[-1]).max() < 1e-3
    motion = mr.reach(START, GOAL, DURATION, sigma=0.2, rate=1.0 / dt)

    def replay(t, q, qd):
        return motion.qdd[min(int(round(t / dt)), motion.qdd.shape[0] - 1)]

    _, q_open, _ = run(replay, dt, push_at=0.4, push=push)
    assert np.abs(q_open[-1] - GOAL).max() > 0.05


def test_controller_inputs_and_reset():
    controller = mr.ReachController(START, GOAL, DURATION, sigma=0.2)
    with pytest.raises(TypeError, match="sigma"):
        mr.ReachController(START, GOAL, DURATION, sigma="auto")
    with pytest.raises(ValueError, match="q must have 2 joints"):
        controller(0.1, [0.0], [0.0])
    with pytest.raises(ValueError, match="t must be >= 0"):
        controller(-0.1, START, np.zeros(2))
    controller(0.9, START, np.zeros(2))  # latches the settling plan from this state
    first = controller(0.95, GOAL, np.zeros(2))
    controller.reset()
    controller(0.9, START + 0.1, np.zeros(2))
    again = controller(0.95, GOAL, np.zeros(2))
    assert np.all(first != 0.0) and not np.allclose(first, again)
    np.testing.assert_array_equal(controller(1.2, GOAL, np.zeros(2)), 0.0)


def test_under_limits_the_controller_runs_the_stretched_motion():
    """duration=None with limits (issue 26): the controller's law is that of the shape stretched in time (the
    plan's scaled sigma and weights), so the closed loop follows reach()'s motion and keeps its limits."""
    limits = {"max_velocity": 0.5, "max_acceleration": 3.0}
    motion = mr.reach(START, GOAL, None, sigma=0.2, rate=1e4, **limits)
    controller = mr.ReachController(START, GOAL, None, sigma=0.2, **limits)
    assert controller.time_scale == motion.time_scale > 1.0
    assert controller.duration == motion.duration and controller.settle == motion.settle
    np.testing.assert_array_equal(controller.law.gains.sigma, motion.sigma)
    t, q, qd = run(controller, 1e-4, end=motion.t[-1])
    assert np.abs(q - motion.q[: q.shape[0]]).max() < 1e-3  # the integrator's O(dt) error
    assert np.abs(qd).max() <= 0.5 * (1 + 1e-3)
    assert np.abs(q[-1] - GOAL).max() < 1e-4


@pytest.mark.parametrize(
    "options",
    [
        {"duration": 0.8, "sigma": [0.2, 0.3]},
        {"duration": 0.8, "sigma": [0.2, 0.3], "lag": 0.05},
        {"duration": 0.8, "sigma": 0.25, "aim": "paper"},
        {"duration": 1.4, "sigma": [0.04, 0.05]},  # t_f / sigma beyond 20: the steady tails
    ],
)
def test_the_controller_takes_the_plan_of_reach_without_sampling_it(options):
    """law_settings() gives the law's target, durations and settings of reach()'s motion to the bit, without
    sampling the motion (the controller first: reach's motion would leave its residuals in the motion memo)."""
    controller = mr.ReachController(START, GOAL, **options)
    motion = mr.reach(START, GOAL, **options)
    np.testing.assert_array_equal(controller.target, motion.target)
    assert (controller.duration, controller.settle, controller.time_scale) == (
        motion.duration,
        motion.settle,
        motion.time_scale,
    )
    np.testing.assert_array_equal(controller.law.gains.sigma, motion.sigma)
    np.testing.assert_array_equal(controller.law.gains.weights, motion.weights)


@pytest.mark.parametrize(
    "options",
    [
        {"duration": 0.8, "sigma": [0.2, 0.3]},
        {"duration": 0.8, "sigma": [0.2, 0.3], "lag": 0.05},
        {"duration": None, "sigma": 0.2, "lag": 0.05, "max_velocity": 0.5, "max_acceleration": 3.0},  # stretched
        {"duration": 1.4, "sigma": [0.04, 0.05]},
    ],
)
def test_the_controllers_gains_are_those_of_solve_gains(options):
    """The controller builds its gains from the problem's checked settings without checking them again
    (gains_of_checked): every table equals solve_gains' of the same settings, to the bit."""
    controller = mr.ReachController(START, GOAL, **options)
    gains = controller.law.gains
    again = mr.solve_gains(gains.sigma.copy(), controller.duration, controller.target, gains.weights.copy(),
                           lag=gains.lag.copy())  # fmt: skip
    for name in ("t", "sigma", "weights", "lag", "goal", "k", "k0", "feedback", "feedback_rate", "riccati"):
        np.testing.assert_array_equal(getattr(gains, name), getattr(again, name), err_msg=name)
    assert gains.has_lag == again.has_lag


def test_the_human_preset_controllers_gains_are_those_of_solve_gains():
    """The same for the human preset's controller on a HumanArm (a template's settings, a natural duration)."""
    arm = mr.HumanArm()
    low, high = arm.limits[:, 0], arm.limits[:, 1]
    rng = np.random.default_rng(3)
    for _ in range(3):
        start, goal = low + (high - low) * rng.uniform(0.3, 0.7, (2, arm.n_joints))
        controller = mr.ReachController(start, goal, preset="human", arm=arm)
        gains = controller.law.gains
        again = mr.solve_gains(gains.sigma.copy(), float(gains.t[-1]), gains.goal[: arm.n_joints].copy(),
                               gains.weights.copy(), lag=gains.lag.copy())  # fmt: skip
        controller.lag[:] = 1.0  # the controller's own lag, not the gains' (which read theirs on first use)
        for name in ("t", "lag", "k", "k0", "feedback", "feedback_rate", "riccati"):
            np.testing.assert_array_equal(getattr(gains, name), getattr(again, name), err_msg=name)
