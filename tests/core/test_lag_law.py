"""The smooth-onset (lag) law of docs/lag_law.md against independent references.

References never use mvreach's normalised form (Q = P / P33 in dimensionless time): the gains are checked
against a backward DOP853 solve (rtol 1e-12) of the raw dimensional 3x3 Riccati equation (eq. L6) with the
terminal cost of eq. L4, and the motion against a forward DOP853 solve of the closed loop built from those
reference gains. Tolerances: the issue's 1e-7 of each gain's largest magnitude and 1e-6 rad for trajectories.
RK4 at the documented step is about 1e-9 accurate. The raw P is badly scaled (its entries span many decades
when the lag is short and P0 large), so the gains taken from it lose digits: the reference runs at rtol 1e-13,
where it agrees with itself at 1e-14 to about 5e-9 (at 1e-12 only to 1e-7). The raw (L6) is a reference only for
lag / sigma below about 4 or short horizons (these cases: lag / sigma up to 6, t_f / sigma up to 40); longer lags
over longer horizons are in tests/core/test_lag_long.py, against a square-root reference.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import mvreach as mr
from mvreach.core.profile import LAG_STEP_FACTOR

REF_RTOL = 1e-13
GAIN_TOL = 1e-7
TRAJECTORY_TOL = 1e-6


def reference_riccati(sigma, lag, duration, a, b, c):
    """Dense backward solution of -dP/dt = A'P + PA - P B B' P / (sigma B'PB) for one joint, P (3, 3)."""
    big_a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / lag]])
    big_b = np.array([0.0, 0.0, 1.0 / lag])

    def rhs(t, y):
        p = y.reshape(3, 3)
        pb = p @ big_b
        return -(big_a.T @ p + p @ big_a - np.outer(pb, pb) / (sigma * big_b @ pb)).ravel()

    terminal = np.array([[a, 0.0, 0.0], [0.0, b, b * lag], [0.0, b * lag, b * lag**2 + c]])
    return solve_ivp(rhs, (duration, 0.0), terminal.ravel(), method="DOP853", rtol=REF_RTOL, atol=1e-30,
                     dense_output=True)  # fmt: skip


def reference_feedback(solution, sigma, lag, t):
    """(K_e, K_v, K_a) of u = -B'P x / (sigma B'PB) = -(lag / sigma) P[2] x / P33, at times t (K,)."""
    p = solution.sol(t).reshape(3, 3, -1)
    return np.stack([lag * p[2, 0] / (sigma * p[2, 2]), lag * p[2, 1] / (sigma * p[2, 2]),
                     np.full(p.shape[-1], lag / sigma)], axis=-1)  # fmt: skip


def random_cases(count, seed):
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(count):
        sigma = float(np.exp(rng.uniform(np.log(0.05), np.log(0.6))))
        lag = float(np.exp(rng.uniform(np.log(0.005), np.log(0.3))))
        duration = float(rng.uniform(0.2, 2.0))
        velocity = float(np.exp(rng.uniform(np.log(1e-3), np.log(1.0))))
        acceleration = 0.0 if rng.random() < 0.5 else float(np.exp(rng.uniform(np.log(1e-6), np.log(1e-2))))
        cases.append((sigma, lag, duration, 1.0, velocity, acceleration))
    return cases


CASES = [(0.2, 0.06, 0.8, 1.0, 0.1, 0.0), (0.05, 0.005, 0.3, 1.0, 0.01, 0.0), (0.6, 0.3, 2.0, 2.0, 1.0, 0.05)]
CASES += random_cases(12, seed=2014)


@pytest.mark.parametrize("case", CASES)
def test_gains_equal_an_independent_backward_solve(case):
    sigma, lag, duration, a, b, c = case
    gains = mr.solve_gains([sigma], duration, [0.3], weights=[a, b, c], lag=lag)
    reference = reference_feedback(reference_riccati(sigma, lag, duration, a, b, c), sigma, lag, gains.t)
    error = np.abs(gains.feedback[:, 0] - reference).max(axis=0) / np.abs(reference).max(axis=0)
    assert np.all(error < GAIN_TOL), error
    # the law between grid points (Hermite interpolation) too
    law = mr.FeedbackLaw(gains)
    t_mid = 0.5 * (gains.t[1:] + gains.t[:-1])[::7]
    between = reference_feedback(reference_riccati(sigma, lag, duration, a, b, c), sigma, lag, t_mid)
    error = np.abs(law.feedback(t_mid)[:, 0] - between).max(axis=0) / np.abs(between).max(axis=0)
    assert np.all(error < GAIN_TOL), error


def test_raw_value_function_coefficients_equal_the_reference():
    sigma, lag, duration, a, b, c = 0.25, 0.05, 0.7, 1.5, 0.2, 0.003
    gains = mr.solve_gains([sigma], duration, [0.0], weights=[a, b, c], lag=lag)
    p = reference_riccati(sigma, lag, duration, a, b, c).sol(gains.t).reshape(3, 3, -1)
    expected = np.stack([p[0, 0], p[1, 1], p[2, 2], 2 * p[0, 1], 2 * p[0, 2], 2 * p[1, 2]], axis=-1)
    error = np.abs(gains.k[:, 0] - expected).max(axis=0) / np.abs(expected).max(axis=0)
    assert np.all(error < GAIN_TOL), error


@pytest.mark.parametrize("case", [(0.3, 0.1, 0.5, 1.0, 0.1, 1e-3), (0.2, 0.05, 0.3, 2.0, 0.5, 0.01)])
def test_determinant_invariant(case):
    """det P = a b c exp(-(1/sigma + 2/lag)(t_f - t)) (eq. L12), on horizons where it is computable."""
    sigma, lag, duration, a, b, c = case
    gains = mr.solve_gains([sigma], duration, [1.0], weights=[a, b, c], lag=lag)
    exponent = (1.0 / sigma + 2.0 / lag) * (duration - gains.t)
    residual = gains.proposition1_residual()[exponent < 10.0]
    # RK4's global error, h^4: 1e-8 at the paper's step, LAG_STEP_FACTOR^4 times that at the lag law's
    assert np.abs(residual).max() < 1e-8 * LAG_STEP_FACTOR**4


def closed_loop_reference(start, goal, duration, sigma, lag, weights, times):
    """Forward DOP853 of q' = qd, qd' = qdd, qdd' = (u - qdd) / lag with u from the reference gains."""
    n = len(start)
    solutions = [reference_riccati(sigma[j], lag, duration, weights[j], weights[n + j], 0.0) for j in range(n)]

    def rhs(t, y):
        e, v, acc = y.reshape(3, n)
        gain = np.array([reference_feedback(sol, sigma[j], lag, np.array([t]))[0] for j, sol in enumerate(solutions)])
        u = -(gain[:, 0] * e + gain[:, 1] * v + gain[:, 2] * acc)
        return np.concatenate([v, acc, (u - acc) / lag])

    y0 = np.concatenate([np.asarray(start) - goal, np.zeros(2 * n)])
    solution = solve_ivp(rhs, (0.0, duration), y0, method="DOP853", rtol=1e-11, atol=1e-13, t_eval=times)
    e, v, acc = solution.y.reshape(3, n, -1)
    return e.T + goal, v.T, acc.T


@pytest.mark.parametrize("rate", [1000.0, 137.0])
def test_reach_equals_the_closed_loop_of_the_reference_gains(rate):
    start, goal, duration, sigma, lag = np.array([0.1, 1.2]), np.array([0.7, 0.4]), 0.8, np.array([0.2, 0.35]), 0.05
    weights = np.array([1.0, 1.0, 0.1, 0.03])
    motion = mr.reach(start, goal, duration, sigma=sigma, weights=weights, lag=lag, settle=0.0, aim="paper", rate=rate)
    q, qd, qdd = closed_loop_reference(start, goal, duration, sigma, lag, weights, motion.t)
    assert np.abs(motion.q - q).max() < TRAJECTORY_TOL
    assert np.abs(motion.qd - qd).max() < 10 * TRAJECTORY_TOL
    assert np.abs(motion.qdd - qdd).max() < 100 * TRAJECTORY_TOL


def test_smooth_onset_exact_landing_and_finite_jerk():
    start, goal = np.array([0.0, 1.0, -0.3]), np.array([0.5, 1.4, 0.4])
    motion = mr.reach(start, goal, 0.8, sigma=[0.2, 0.3, 0.1], lag=0.06, rate=1000.0)
    assert np.all(motion.qdd[0] == 0.0) and np.all(motion.qd[0] == 0.0)
    assert np.abs(motion.q[-1] - goal).max() < 1e-9
    assert np.all(motion.qd[-1] == 0.0) and np.abs(motion.qdd[-1]).max() < 1e-12
    assert np.all(np.isfinite(motion.qddd))
    # continuity: no sample-to-sample step in qdd beyond what the jerk allows
    dt = np.diff(motion.t)[:, None]
    assert np.all(np.abs(np.diff(motion.qdd, axis=0)) <= np.abs(motion.qddd).max(axis=0) * dt * 1.0001)
    # the jerk is the derivative of qdd (central differences, away from the jerk's corner at t_f)
    inner = (np.abs(motion.t[1:-1] - 0.8) > 2.5e-3) & (motion.t[1:-1] < 1.1 - 2e-2)
    central = (motion.qdd[2:] - motion.qdd[:-2]) / (motion.t[2:] - motion.t[:-2])[:, None]
    scale = np.abs(motion.qddd).max()
    assert np.abs(central - motion.qddd[1:-1])[inner].max() < 1e-3 * scale


def test_paper_law_jerk_is_the_derivative_of_its_acceleration():
    motion = mr.reach([0.0, 1.0], [0.5, 1.4], 0.8, sigma=0.2, rate=2000.0)
    # away from the corners of the jerk: t_f and the end of the settling phase, where (1 - x)^(c - 2) has one
    inner = (np.abs(motion.t[1:-1] - 0.8) > 2e-3) & (motion.t[1:-1] > 1e-3) & (motion.t[1:-1] < 1.1 - 2e-2)
    central = (motion.qdd[2:] - motion.qdd[:-2]) / (motion.t[2:] - motion.t[:-2])[:, None]
    assert np.abs(central - motion.qddd[1:-1])[inner].max() < 1e-3 * np.abs(motion.qddd).max()


def test_lag_zero_is_the_paper_law_exactly():
    kwargs = {"sigma": [0.2, 0.3], "rate": 500.0}
    paper = mr.reach([0.0, 1.0], [0.5, 1.4], 0.8, **kwargs)
    zero = mr.reach([0.0, 1.0], [0.5, 1.4], 0.8, lag=0.0, **kwargs)
    for field in ("q", "qd", "qdd", "qddd", "target"):
        np.testing.assert_array_equal(getattr(paper, field), getattr(zero, field))
    gains = mr.solve_gains([0.2, 0.3], 0.8, [0.5, 1.4], lag=0.0)
    np.testing.assert_array_equal(gains.feedback[..., 2], 0.0)
    np.testing.assert_allclose(gains.feedback[..., 0], gains.position_gain, rtol=1e-15)


def test_converges_to_the_paper_law_at_first_order_in_the_lag():
    """max |q_lag - q_paper| over the whole motion (settling included) halves with the lag."""
    paper = mr.reach([0.0, 1.0], [0.5, 1.4], 0.8, sigma=0.2)
    errors = []
    for lag in (4e-3, 2e-3, 1e-3):
        motion = mr.reach([0.0, 1.0], [0.5, 1.4], 0.8, sigma=0.2, lag=lag)
        errors.append(np.abs(motion.q - paper.q).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 1.8) & (ratios < 2.2)), (errors, ratios)
    # away from t_f (a layer of a few lags) the gains converge at first order too: K_e -> g, K_v -> 1/sigma
    paper_gains = mr.solve_gains(0.2, 0.8, [1.0])
    times = paper_gains.t[paper_gains.t < 0.75]
    gaps = []
    for lag in (2e-3, 1e-3):
        law = mr.FeedbackLaw(mr.solve_gains(0.2, 0.8, [1.0], lag=lag))
        gaps.append(np.abs(law.feedback(times)[:, 0, :2] - paper_gains.feedback[: times.shape[0], 0, :2]).max())
    assert 1.8 < gaps[0] / gaps[1] < 2.2, gaps


def euler_maruyama_recursion_lag(start, goal, duration, sigma, lag, dt):
    """Exact mean and covariance of (e, qd, qdd) of one joint after simulate()'s Euler-Maruyama recursion."""
    law = mr.FeedbackLaw(mr.solve_gains(sigma, duration, [goal], lag=lag))
    steps = int(round(duration / dt))
    feedback = law.feedback(np.arange(steps) * dt)[:, 0]
    mean = np.array([start - goal, 0.0, 0.0])
    second = np.outer(mean, mean)
    for gain in feedback:
        transition = np.array([[1.0, dt, 0.0], [0.0, 1.0, dt], [-gain[0] * dt / lag, -gain[1] * dt / lag,
                               1.0 - (1.0 + gain[2]) * dt / lag]])  # fmt: skip
        control_second_moment = gain @ second @ gain
        mean = transition @ mean
        second = transition @ second @ transition.T
        second[2, 2] += sigma * dt * control_second_moment / lag**2
    return mean, second - np.outer(mean, mean)


def test_exact_moments_mean_follows_the_noise_free_motion():
    start, goal = np.array([0.2, -0.4]), np.array([1.0, 0.3])
    motion = mr.reach(start, goal, 0.8, sigma=[0.2, 0.1], lag=0.05, settle=0.0, aim="paper", rate=500.0)
    moments = mr.state_moments(start, goal, 0.8, [0.2, 0.1], times=motion.t, lag=0.05)
    np.testing.assert_allclose(moments.mean[:, :2], motion.q, atol=1e-7)
    np.testing.assert_allclose(moments.mean[:, 2:4], motion.qd, atol=1e-6)
    np.testing.assert_allclose(moments.mean[:, 4:], motion.qdd, atol=1e-5)


def test_euler_maruyama_recursion_converges_to_the_exact_moments_at_first_order():
    mean, cov = mr.endpoint_moments([0.0], [1.0], 0.8, sigma=0.2, lag=0.05)
    errors = []
    for dt in (1e-3, 1e-4):
        em_mean, em_cov = euler_maruyama_recursion_lag(0.0, 1.0, 0.8, 0.2, 0.05, dt)
        errors.append((abs(em_mean[0] + 1.0 - mean[0]), abs(em_cov[0, 0] - cov[0, 0])))
    for coarse, fine in zip(*errors, strict=True):
        assert 7.0 < coarse / fine < 13.0


def test_monte_carlo_mean_within_four_standard_errors():
    n_samples = 5000
    ensemble = mr.simulate([0.0, 0.5], [1.0, -0.5], 0.8, [0.2, 0.1], n_samples=n_samples, seed=7, dt=1e-4, lag=0.04)
    mean, cov = mr.endpoint_moments([0.0, 0.5], [1.0, -0.5], 0.8, [0.2, 0.1], lag=0.04)
    assert ensemble.endpoint.shape == (n_samples, 6)
    standard_error = np.sqrt(np.diag(cov) / n_samples)
    z = (ensemble.endpoint.mean(axis=0) - mean) / standard_error
    assert np.all(np.abs(z) < 4.0), z


def test_monte_carlo_variance_against_the_recursion_on_a_short_horizon():
    """As for the paper's law (tests/stochastic/test_moments_noise.py): t_f / sigma = 1, bound from the sample
    kurtosis."""
    sigma, lag, duration, n_samples = 0.05, 0.01, 0.05, 20000
    dt = duration / 500
    ensemble = mr.simulate([0.0], [1.0], duration, sigma, n_samples=n_samples, seed=3, dt=dt, lag=lag)
    _, em_cov = euler_maruyama_recursion_lag(0.0, 1.0, duration, sigma, lag, dt)
    for component in range(3):
        sample = ensemble.endpoint[:, component]
        centred = sample - sample.mean()
        kurtosis = max(3.0, np.mean(centred**4) / np.mean(centred**2) ** 2)
        relative_error = sample.var(ddof=1) / em_cov[component, component] - 1.0
        assert abs(relative_error) < 4.0 * np.sqrt((kurtosis - 1.0) / n_samples), component


def test_controller_with_lag_lands_after_a_push():
    goal = np.array([0.4, 1.0])
    controller = mr.ReachController([0.0, 1.5], goal, duration=0.8, sigma=0.2, lag=0.05)
    dt, lag = 1e-4, 0.05
    q, qd, qdd = np.array([0.0, 1.5]), np.zeros(2), np.zeros(2)
    for k in range(11001):
        if k == 4000:
            qd = qd + np.array([0.3, -0.2])  # a push mid-motion
        u = controller(k * dt, q, qd, qdd)
        q, qd, qdd = q + qd * dt, qd + qdd * dt, qdd + (u - qdd) * dt / lag
    assert np.abs(q - goal).max() < 2e-3 and np.abs(qd).max() < 2e-2
    with pytest.raises(TypeError, match="qdd"):
        controller(0.1, q, qd)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"lag": -0.1}, "lag"),
        ({"lag": [0.0, 0.1]}, "lag"),
        ({"lag": float("nan")}, "lag"),
        ({"lag": [0.1, 0.1, 0.1]}, "lag"),
        ({"lag": "x"}, "lag"),
        ({"weights": [1, 1, 0.1, 0.1, 1e-3, 1e-3]}, "weights"),
        ({"lag": 0.05, "weights": [1, 1, 0.1, 0.1, -1e-3, 1e-3]}, "weights"),
        ({"lag": 0.05, "weights": [1, 1, 0.1, 0.1, 1e-3]}, "weights"),
    ],
)
def test_bad_lag_arguments_are_refused(kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        mr.reach([0.0, 1.0], [0.5, 1.4], 0.8, sigma=0.2, **kwargs)


def test_goal_velocity_and_qdd_misuse_are_refused():
    with pytest.raises(ValueError, match="goal velocities"):
        mr.solve_gains([0.2], 0.8, [1.0, 0.5], lag=0.05)
    with pytest.raises(TypeError, match="qdd"):
        mr.FeedbackLaw(mr.solve_gains(0.2, 0.8, [1.0], lag=0.05))(0.1, [0.0], [0.0])
    with pytest.raises(TypeError, match="qdd"):
        mr.FeedbackLaw(mr.solve_gains(0.2, 0.8, [1.0]))(0.1, [0.0], [0.0], qdd=[0.0])


def test_a_lag_far_below_sigma_is_refused_with_advice():
    with pytest.raises(ValueError, match="lag=0"):
        mr.reach([0.0], [1.0], 0.8, sigma=0.2, lag=1e-5)
    with pytest.raises(ValueError, match="lag=0"):
        mr.solve_gains(0.2, 0.8, [1.0], lag=1e-5)


def test_random_reaches_with_a_lag_land_and_stay_finite():
    """Seeded sweep: sigma 0.02-1, lag 1e-3 sigma to 0.5 s, t_f 0.1-3 s, b/a 1e-4..1e4, with a settling phase."""
    rng = np.random.default_rng(9)
    refused = 0
    for _ in range(40):
        sigma = float(np.exp(rng.uniform(np.log(0.02), np.log(1.0))))
        lag = float(np.exp(rng.uniform(np.log(1e-3 * sigma), np.log(0.5))))
        duration = float(rng.uniform(0.1, 3.0))
        ratio = float(np.exp(rng.uniform(np.log(1e-4), np.log(1e4))))
        start, goal = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        try:
            motion = mr.reach(start, goal, duration, sigma=sigma, lag=lag, weights=[1, 1, ratio, ratio], rate=200.0)
        except ValueError as error:  # a lag long against t_f can leave too little motion to land, and a
            # lag short against sigma with a stiff P0 can need more steps than the budget (mvreach.core.steady)
            assert "too short" in str(error) or "Runge-Kutta steps (more than" in str(error)
            refused += 1
            continue
        assert np.all(np.isfinite(motion.q)) and np.all(np.isfinite(motion.qddd))
        assert np.abs(motion.q[-1] - goal).max() < 1e-9 * max(1.0, np.abs(start - goal).max() / 1e-3)
        assert np.all(motion.qd[-1] == 0.0) and np.all(motion.qdd[0] == 0.0)
    assert refused <= 10


def test_unperturbed_lagged_controller_reproduces_reach_at_first_order_in_dt():
    """Run on the lagged plant (explicit Euler), the controller follows reach(lag=...) through the settling
    phase, where it commands a + lag j: its error halves with dt (a wrong jerk feedforward would not)."""
    start, goal, lag = np.array([0.0, 1.5]), np.array([0.4, 1.0]), 0.05
    motion = mr.reach(start, goal, 0.8, sigma=0.2, lag=lag, rate=1000.0)
    errors = []
    for dt in (1e-4, 5e-5):
        controller = mr.ReachController(start, goal, duration=0.8, sigma=0.2, lag=lag)
        q, qd, qdd, worst, stride = start.copy(), np.zeros(2), np.zeros(2), 0.0, int(round(1e-3 / dt))
        for k in range(int(round(1.1 / dt)) + 1):
            if k % stride == 0:
                worst = max(worst, np.abs(q - motion.q[k // stride]).max())
            u = controller(k * dt, q, qd, qdd)
            q, qd, qdd = q + qd * dt, qd + qdd * dt, qdd + (u - qdd) * dt / lag
        errors.append(worst)
    assert errors[1] < 1e-4 and 1.7 < errors[0] / errors[1] < 2.3, errors
