"""reach() against a tight solve_ivp of the closed loop q'' = u(t, q, qd) of eq. 44, plus settling and landing.

Reference: raw gains from the backward DOP853 solve of eqs. 45-56 (tests/references/gains.py), aimed at Motion.target
(zero goal velocity); the closed loop from rest at ``start`` is integrated with DOP853 at rtol 1e-11. The
settling phase is re-implemented from the formula documented in mvreach/settle.py and integrated with quad.
"""

from __future__ import annotations

import numpy as np
import pytest
from references.gains import reference_gains, reference_law
from scipy.integrate import quad, solve_ivp

import mvreach as mr
import mvreach.core.weights

Q_TOL = 1e-6  # rad (acceptance item 5)

REACH_CASES = {
    # name: sigma, duration, rate, weights (None: default), settle
    "s0.05-tf0.5-1000Hz": (0.05, 0.5, 1000.0, None, 0.3),
    "s0.1-tf0.8-137Hz": (0.1, 0.8, 137.0, None, 0.3),
    "s0.2-tf0.8-1000Hz": (0.2, 0.8, 1000.0, None, 0.3),
    "s0.2-tf0.8-137Hz-settle0": (0.2, 0.8, 137.0, None, 0.0),
    "s0.5-tf1.5-137Hz": (0.5, 1.5, 137.0, None, 0.25),
    "s(0.05,0.3)-tf1.2-1000Hz-D": (np.array([0.05, 0.3]), 1.2, 1000.0, np.array([1.0, 2.0, 1e-2, 5.0]), 0.3),
    "s(0.5,0.1)-tf2.9-137Hz-D": (np.array([0.5, 0.1]), 2.9, 137.0, np.array([3.0, 1.0, 1.0, 1e-3]), 0.4),
}
START = np.array([0.1, 1.2])
GOAL = np.array([0.6, 0.7])


def reference_closed_loop(start, aim, duration, sigma, weights):
    """Dense solution x = (q, qd) of q'' = u(t, q, qd) (eq. 44, raw reference gains aimed at ``aim``)."""
    n = start.shape[0]
    sigma = np.broadcast_to(np.asarray(sigma, dtype=float), (n,))
    gains = reference_gains(sigma, duration, aim, weights)

    def rhs(t, x):
        return np.concatenate([x[n:], reference_law(gains, n, sigma, min(t, duration), x[:n], x[n:])])

    sol = solve_ivp(
        rhs,
        (0.0, duration),
        np.concatenate([start, np.zeros(n)]),
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
        dense_output=True,
    )
    assert sol.success, sol.message

    def accel(t, x):
        return reference_law(gains, n, sigma, t, x[:n], x[n:])

    return sol.sol, accel


def documented_settle(v0, a0, settle, x):
    """mvreach/settle.py, as documented: qd = (v0 (1 + c x) + a0 T_s x)(1 - x)^c, c = max(2, 1 - a0 T_s / v0).

    Returns (displacement since t_f, velocity, acceleration); displacement by adaptive quadrature."""
    c = 2.0 if v0 == 0.0 else max(2.0, 1.0 - a0 * settle / v0)

    def velocity(y):
        return (v0 * (1.0 + c * y) + a0 * settle * y) * (1.0 - y) ** c

    def acceleration(y):
        return (
            (c * v0 + a0 * settle) * (1.0 - y) ** c
            - c * (v0 * (1.0 + c * y) + a0 * settle * y) * (1.0 - y) ** (c - 1.0)
        ) / settle

    displacement = settle * quad(velocity, 0.0, x, epsabs=1e-14, epsrel=1e-13)[0]
    return displacement, velocity(x), acceleration(x)


def reference_motion(motion, start, weights):
    """Reference q, qd, qdd at every Motion.t: closed loop up to t_f, documented settling after it."""
    n = start.shape[0]
    t_f, t_s = motion.duration, motion.settle
    weights = mvreach.core.weights.default_weights(n) if weights is None else weights
    sol, accel = reference_closed_loop(start, motion.target, t_f, motion.sigma, weights)
    x_f = sol(t_f)
    a_f = accel(t_f, x_f)
    q, qd, qdd = (np.empty((motion.t.shape[0], n)) for _ in range(3))
    for k, t in enumerate(motion.t):
        if t <= t_f:
            x = sol(t)
            q[k], qd[k], qdd[k] = x[:n], x[n:], accel(t, x)
        else:
            for j in range(n):
                dq, v, a = documented_settle(x_f[n + j], a_f[j], t_s, min(1.0, (t - t_f) / t_s))
                q[k, j], qd[k, j], qdd[k, j] = x_f[j] + dq, v, a
    return q, qd, qdd


@pytest.mark.parametrize("name", list(REACH_CASES))
def test_reach_matches_the_closed_loop_reference(name):
    """q within 1e-6 rad of the reference at every sample (movement and settling); qd and qdd within
    1e-6 rad / sigma and 1e-6 rad / sigma^2 (the law's time scale is sigma)."""
    sigma, duration, rate, weights, settle = REACH_CASES[name]
    motion = mr.reach(START, GOAL, duration, sigma=sigma, weights=weights, settle=settle, rate=rate)
    n_samples = max(1, int(np.ceil((duration + settle) * rate - 0.5))) + 1  # the last interval >= half a period
    assert motion.t.shape == (n_samples,)
    assert motion.q.shape == motion.qd.shape == motion.qdd.shape == (n_samples, 2)
    np.testing.assert_allclose(motion.t[:-1], np.arange(n_samples - 1) / rate, rtol=0, atol=1e-12)
    assert motion.t[-1] == pytest.approx(duration + settle, abs=1e-12)
    q, qd, qdd = reference_motion(motion, START, weights)
    s_min = float(np.min(sigma))
    err_q = np.abs(motion.q - q).max()
    err_qd = np.abs(motion.qd - qd).max() * s_min
    err_qdd = np.abs(motion.qdd - qdd).max() * s_min**2
    assert err_q <= Q_TOL, f"q error {err_q:.3g} rad"
    assert err_qd <= Q_TOL, f"qd error {err_qd:.3g} rad / sigma"
    assert err_qdd <= Q_TOL, f"qdd error {err_qdd:.3g} rad / sigma^2"


@pytest.mark.parametrize("name", list(REACH_CASES))
def test_settling_is_continuous_at_tf_and_ends_at_rest(name):
    """Across t_f, qd and qdd change by no more than the motion's own sample-to-sample changes around t_f
    allow (a jump would show as an outlier); the last sample is at rest (qd = qdd = 0)."""
    sigma, duration, rate, weights, settle = REACH_CASES[name]
    motion = mr.reach(START, GOAL, duration, sigma=sigma, weights=weights, settle=settle, rate=rate)
    if settle == 0.0:
        assert motion.t[-1] == duration  # the motion ends at t_f, generally still moving
        return
    assert np.abs(motion.qd[-1]).max() <= 1e-12 * np.abs(motion.qd).max()
    assert np.abs(motion.qdd[-1]).max() <= 1e-12 * np.abs(motion.qdd).max()
    after = int(np.searchsorted(motion.t, duration, side="right"))  # first settling sample
    for values in (motion.qd, motion.qdd):
        steps = np.abs(np.diff(values, axis=0))
        jump = steps[after - 1]
        neighbours = np.concatenate([steps[after - 6 : after - 1], steps[after : after + 5]])
        assert np.all(jump <= 3.0 * neighbours.max(axis=0) + 1e-12), (jump, neighbours.max(axis=0))
    # the settling velocity keeps its sign (no reversal): documented property of the blend
    sign = np.sign(motion.qd[after - 1])
    assert np.all(motion.qd[after:-1] * sign >= -1e-12)


LANDING_RNG = np.random.default_rng(1985)
LANDINGS = [
    (LANDING_RNG.uniform(-1.0, 1.0, 3), LANDING_RNG.uniform(-1.0, 1.0, 3), float(LANDING_RNG.uniform(0.4, 2.0)))
    for _ in range(5)
]


@pytest.mark.parametrize("start, goal, duration", LANDINGS)
def test_default_motion_lands_exactly_at_the_goal(start, goal, duration):
    """Default reach (aim="goal", settle 0.3 s, 1000 Hz): ends within 1e-9 rad of the goal with zero velocity;
    independently, the reference closed loop aimed at Motion.target plus the documented settling ends at the
    goal to 1e-6 rad (so Motion.target is the right compensated target)."""
    motion = mr.reach(start, goal, duration)
    assert np.abs(motion.q[-1] - goal).max() <= 1e-9
    assert np.abs(motion.qd[-1]).max() <= 1e-12
    np.testing.assert_allclose(motion.sigma, mr.DEFAULT_SIGMA)
    n = start.shape[0]
    sol, accel = reference_closed_loop(
        start, motion.target, duration, motion.sigma, mvreach.core.weights.default_weights(n)
    )
    x_f = sol(duration)
    a_f = accel(duration, x_f)
    end = np.array([x_f[j] + documented_settle(x_f[n + j], a_f[j], 0.3, 1.0)[0] for j in range(n)])
    np.testing.assert_allclose(end, goal, rtol=0, atol=Q_TOL)
    # the compensation is not trivial: the aim differs from the goal
    assert np.abs(motion.target - goal).min() > 1e-3


@pytest.mark.parametrize("duration", [1e-2, 1e-3])
def test_short_motion_still_lands(duration):
    """Durations far below sigma (the law barely moves the arm, 1 - kappa -> 0) that still move it more than
    1e-6 of the way: reach() lands within 1e-9 rad of the goal at rest."""
    motion = mr.reach(START, GOAL, duration, sigma=0.5)
    assert np.abs(motion.q[-1] - GOAL).max() <= 1e-9, f"landed {np.abs(motion.q[-1] - GOAL).max():.3g} rad off"
    assert np.abs(motion.qd[-1]).max() <= 1e-12


@pytest.mark.parametrize("duration", [1e-4, 1e-5, 1e-6])
def test_too_short_motion_is_refused_naming_duration(duration):
    """Below the documented travel fraction (the law would move the arm less than 1e-6 of the way) reach()
    refuses to land, naming the duration and the sigma."""
    with pytest.raises(ValueError, match=rf"duration = {duration:g} s is too short for sigma = 0\.5\b"):
        mr.reach(START, GOAL, duration, sigma=0.5)
    # aim="paper" does not land, so it is not refused
    assert np.all(np.isfinite(mr.reach(START, GOAL, duration, sigma=0.5, aim="paper").q))


def test_too_short_refusal_in_a_batch_names_the_refused_sigma():
    """A batch where only the slow motion (sigma 0.5, stiff velocity weight) is too short: the message should
    name 0.5, not 0.01 (which lands on its own)."""
    mr.reach([0.0], [1.0], 0.1, sigma=0.01, weights=[1.0, 1e4])  # lands
    with pytest.raises(ValueError, match=r"too short for sigma = 0\.5\b"):
        mr.reach(np.zeros((2, 1)), np.ones((2, 1)), 0.1, sigma=[[0.01], [0.5]], weights=[1.0, 1e4])


def test_paper_aim_aims_at_the_goal_and_stops_short():
    """aim="paper": Motion.target is the goal itself, the motion is the reference closed loop aimed at the goal,
    and it does not land (the minimum-variance bias)."""
    motion = mr.reach(START, GOAL, 0.8, sigma=0.2, aim="paper")
    np.testing.assert_array_equal(motion.target, GOAL)
    q, _, _ = reference_motion(motion, START, None)
    assert np.abs(motion.q - q).max() <= Q_TOL
    assert np.abs(motion.q[-1] - GOAL).min() > 1e-3
    landed = mr.reach(START, GOAL, 0.8, sigma=0.2, aim="goal")
    assert np.abs(landed.q[-1] - GOAL).max() <= 1e-9


@pytest.mark.parametrize("aim", ["goal", "paper"])
def test_batched_reach_equals_single_motions(aim):
    """start/goal (B, n) with sigma (B, n) give q/qd/qdd (B, N, n) and aim (B, n), row by row equal to the
    single-motion results."""
    rng = np.random.default_rng(7)
    batch, n = 4, 3
    start = rng.uniform(-1.0, 1.0, (batch, n))
    goal = rng.uniform(-1.0, 1.0, (batch, n))
    sigma = rng.uniform(0.05, 0.4, (batch, n))
    motion = mr.reach(start, goal, 0.9, sigma=sigma, rate=137.0, aim=aim)
    assert motion.is_batch
    n_t = motion.t.shape[0]
    assert motion.q.shape == motion.qd.shape == motion.qdd.shape == (batch, n_t, n)
    assert motion.target.shape == (batch, n)
    for b in range(batch):
        single = mr.reach(start[b], goal[b], 0.9, sigma=sigma[b], rate=137.0, aim=aim)
        np.testing.assert_array_equal(single.t, motion.t)
        for field in ("q", "qd", "qdd", "target", "sigma"):
            np.testing.assert_allclose(
                getattr(motion, field)[b], getattr(single, field), rtol=0, atol=1e-13, err_msg=field
            )


def test_batched_goal_with_shared_start():
    """A single start (n,) with goals (B, n) broadcasts to B motions equal to the single ones."""
    goal = np.array([[0.5, -0.2], [1.0, 0.4], [-0.3, 0.0]])
    motion = mr.reach(START, goal, 0.7, sigma=[0.15, 0.25])
    assert motion.q.shape == (3, motion.t.shape[0], 2)
    for b in range(3):
        single = mr.reach(START, goal[b], 0.7, sigma=[0.15, 0.25])
        np.testing.assert_allclose(motion.q[b], single.q, rtol=0, atol=1e-13)
        assert np.abs(motion.q[b, -1] - goal[b]).max() <= 1e-9
