"""The lag law with lags long against sigma over long horizons (issue 27, item 2; docs/lag_law.md sections 5, 10).

For lag / sigma = L > 4 the normalised Riccati system (L10) has a fixed point that is a saddle in reverse time:
the direction that changes det Q grows at up to 1/2 - 2/L per unit tau, and mvreach's integrators put the states
back on the invariant of eq. L12 after every step (``riccati.lag_on_invariant``). Before, the gains were off by
4.6e-6 (L = 10), 9.1e-5 (L = 20) and 2.8e-4 (L = 50) at t_f / sigma = 50, up to 3.5e-3 with C0 = 1e-3, and
longer motions were refused. The references (tests/references/lag.py) integrate the triangular square root of
the raw P of eq. L6 with DOP853 at rtol 1e-13, which holds det P however small it is; the raw (L6) solved directly
has the same saddle and is off by 0.7 at L = 50, t_f / sigma = 150. Tolerances are the issue's: 1e-7 of each gain's
largest magnitude (mvreach's RK4 at its documented step is about 6e-10 here), 1e-6 rad for trajectories, 1e-9 for
the landing.
"""

from __future__ import annotations

import numpy as np
import pytest
from references.lag import lag_closed_loop, lag_feedback, rank2_riccati, raw_riccati, triangular_riccati

import mvreach as mr
from mvreach.core import profile, riccati

GAIN_TOL = 1e-7
TRAJECTORY_TOL = 1e-6
LANDING_TOL = 1e-9


def relative_error(values, reference):
    """Largest error of each column of (K, m) over its own largest magnitude."""
    return np.abs(values - reference).max(axis=0) / np.abs(reference).max(axis=0)


# ------------------------------------------------------------------------------------------------ the references
@pytest.mark.parametrize(
    "sigma, lag, duration, a, b, c",
    [(0.2, 0.06, 0.8, 1.0, 0.1, 0.0), (0.6, 0.3, 2.0, 2.0, 1.0, 0.05), (0.1, 0.5, 1.0, 1.0, 0.1, 0.0),
     (0.1, 1.0, 2.0, 1.0, 0.1, 1e-3)],
)  # fmt: skip
def test_the_triangular_reference_is_the_raw_riccati_equation_where_that_one_holds(sigma, lag, duration, a, b, c):
    """Short horizons or lag / sigma <= 10 over t_f / sigma <= 20: there the raw (L6) is accurate."""
    t = np.linspace(0.0, duration, 501)
    raw = raw_riccati(sigma, lag, duration, a, b, c)(t)
    triangular = triangular_riccati(sigma, lag, duration, a, b, c)(t)
    scale = np.abs(raw).max(axis=-1, keepdims=True)
    assert np.abs(triangular - raw).max() < 1e-10 * scale.max()
    assert relative_error(lag_feedback(lambda _: triangular, sigma, lag, t),
                          lag_feedback(lambda _: raw, sigma, lag, t)).max() < 1e-10  # fmt: skip


def test_the_two_square_roots_agree_where_the_raw_equation_does_not():
    """C0 = 0 at lag / sigma = 50 over t_f / sigma = 150, where the raw (L6) is off by 0.7: the rank-2 square root
    (a second derivation) and the triangular one agree to 1e-10, the raw one does not."""
    sigma, lag, duration = 0.1, 5.0, 15.0
    t = np.linspace(0.0, duration, 1501)
    triangular = lag_feedback(triangular_riccati(sigma, lag, duration, 1.0, 0.1, 0.0), sigma, lag, t)
    rank2 = lag_feedback(rank2_riccati(sigma, lag, duration, 1.0, 0.1), sigma, lag, t)
    assert relative_error(triangular, rank2).max() < 1e-10
    raw = lag_feedback(raw_riccati(sigma, lag, duration, 1.0, 0.1, 0.0), sigma, lag, t)
    assert relative_error(raw, rank2).max() > 1e-3  # the saddle, as documented


# ------------------------------------------------------------------------------------------------ the projection
def det_q(y):
    q11, q12, q13, q22, q23 = y[:5]
    return q11 * (q22 - q23**2) - q12 * (q12 - q13 * q23) + q13 * (q12 * q23 - q22 * q13)


def normalised_states(sigma, lag, duration, a, b, c, t):
    """(Q11, Q12, Q13, Q22, Q23, log P33) of the dimensionless P (state (e, s v, s^2 alpha), divided by a) from the
    triangular reference: what lag_riccati integrates."""
    p = triangular_riccati(sigma, lag, duration, a, b, c)(t)
    scale = np.array([1.0, 1.0 / sigma, 1.0 / sigma**2])  # physical state = diag(scale) dimensionless state
    p = p * (scale[:, None] * scale[None, :])[..., None] / a
    p33 = p[2, 2]
    return np.stack([p[0, 0], p[0, 1], p[0, 2], p[1, 1], p[1, 2]]) / p33, np.log(p33)


@pytest.mark.parametrize("c0", [0.0, 1e-3, 1.0])
def test_lag_on_invariant_keeps_exact_states_and_restores_det_q(c0):
    """On the exact solution the step changes nothing beyond rounding; from states pushed off the invariant it
    restores det Q = (C0 / P0) exp(-(1 + 2/L) tau - 3 log P33) with a residual quadratic in the push."""
    sigma, lag, duration, a, b = 0.1, 2.0, 6.0, 1.0, 0.1
    c = c0 * a * sigma**4
    p0, inv_lag = sigma**2 * a / b, sigma / lag
    log_det0 = np.log(c0 / p0) if c0 > 0.0 else -np.inf
    assert riccati.lag_log_det0(p0, c0) == log_det0
    t = np.array([4.0, 5.0, 5.9])
    q, log_p33 = normalised_states(sigma, lag, duration, a, b, c, t)
    tau = (duration - t) / sigma
    for k in range(t.shape[0]):
        y = (*q[:, k], log_p33[k])
        target = c0 / p0 * np.exp(-(1.0 + 2.0 * inv_lag) * tau[k] - 3.0 * log_p33[k])
        assert abs(det_q(y) - target) < 1e-9 * max(q[:, k].max() ** 2, target)  # the reference is on it
        kept = np.array(riccati.lag_on_invariant(y, tau[k], log_det0, inv_lag))
        np.testing.assert_allclose(kept[:5], q[:, k], rtol=1e-9, atol=1e-9 * np.abs(q[:, k]).max())
        assert kept[5] == log_p33[k]
        residuals = []
        for push in (1e-3, 1e-4):
            pushed = np.array(y) + push * np.array([0.3, -0.2, 0.5, 0.7, -0.4, 0.0]) * np.abs(q[:, k]).max()
            back = np.array(riccati.lag_on_invariant(tuple(pushed), tau[k], log_det0, inv_lag))
            assert abs(det_q(pushed) - target) > 1e-6 * abs(q[:, k]).max() ** 2  # it was off
            residuals.append(abs(det_q(back) - target))
        assert residuals[1] < 0.02 * residuals[0] + 1e-15  # Newton: the residual falls with the square


def test_lag_on_invariant_leaves_states_it_cannot_measure():
    for y in ((np.nan, 0.1, 0.2, 0.3, 0.1, -4.0), (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)):
        back = riccati.lag_on_invariant(y, 1.0, -np.inf, 0.5)
        np.testing.assert_array_equal(back, y)


# ------------------------------------------------------------------------------------------------ the gains
# (lag / sigma, t_f / sigma, P0, C0) at sigma = 0.1 (a = 1, b = sigma^2 / P0, c = C0 sigma^4)
GAIN_CASES = [
    (5.0, 150.0, 0.1, 0.0),
    (10.0, 150.0, 0.1, 0.0),
    (20.0, 150.0, 10.0, 0.0),
    (50.0, 150.0, 0.1, 0.0),
    (50.0, 150.0, 0.001, 0.0),
    (50.0, 50.0, 0.1, 1e-3),
    (10.0, 150.0, 0.1, 1e-9),  # a tiny C0: the solution leaves the rank-2 saddle near t = 0
    (50.0, 150.0, 0.001, 1e-9),
    (20.0, 150.0, 0.1, 1e-3),
    (50.0, 150.0, 10.0, 1.0),
    (1000.0, 150.0, 0.1, 0.0),
]


@pytest.mark.parametrize("case", GAIN_CASES)
def test_gains_equal_the_triangular_reference(case):
    lag_ratio, horizon, p0, c0 = case
    sigma, a = 0.1, 1.0
    lag, duration, b, c = lag_ratio * sigma, horizon * sigma, a * sigma**2 / p0, c0 * a * sigma**4
    gains = mr.solve_gains([sigma], duration, [0.3], weights=[a, b, c], lag=lag)
    # C0 = 0: the rank-2 square root (checked against the triangular one above), faster at lag / sigma = 1000
    reference = (
        triangular_riccati(sigma, lag, duration, a, b, c) if c0 > 0.0 else rank2_riccati(sigma, lag, duration, a, b)
    )
    expected = lag_feedback(reference, sigma, lag, gains.t)
    assert np.all(relative_error(gains.feedback[:, 0, :2], expected) < GAIN_TOL)
    np.testing.assert_array_equal(gains.feedback[:, 0, 2], lag / sigma)
    # also where the gains are far below their largest values (more than 20 sigma before t_f)
    early = (duration - gains.t) / sigma > 20.0
    assert np.all(relative_error(gains.feedback[early, 0, :2], expected[early]) < GAIN_TOL)
    # and between grid points (the law's Hermite interpolation)
    t_mid = 0.5 * (gains.t[1:] + gains.t[:-1])[::11]
    between = mr.FeedbackLaw(gains).feedback(t_mid)[:, 0, :2]
    assert np.all(relative_error(between, lag_feedback(reference, sigma, lag, t_mid)) < GAIN_TOL)


def test_a_lag_riccati_on_the_motion_nodes_equals_the_reference_where_it_used_to_break_down():
    """lag_riccati (the node-grid integration of a motion) at lag / sigma = 10 over tau = 400, P0 = 1/4: it broke
    down (Q left the cone and blew up) before."""
    s, lag_n, p0 = 0.02, 10.0, 0.25
    node_t = np.linspace(0.0, 400 * s, 40001)
    buf = np.empty((node_t.shape[0], profile.LAG_STATES))
    assert profile.lag_riccati(node_t, s, p0, 0.0, 1.0 / lag_n, buf) == -1
    q, log_p33 = normalised_states(s, lag_n * s, node_t[-1], 1.0, s**2 / p0, 0.0, node_t)
    assert np.all(relative_error(buf[:, [2, 4]], q[[2, 4]].T) < GAIN_TOL)
    np.testing.assert_allclose(buf[:, 5], log_p33, rtol=0, atol=1e-8 * 400)


# ------------------------------------------------------------------------------------------------ the motions
@pytest.mark.parametrize("lag_ratio, c0", [(50.0, 0.0), (50.0, 1e-3), (10.0, 0.0)])
def test_long_lagged_reaches_follow_the_reference_closed_loop_and_land(lag_ratio, c0):
    """Two joints, t_f / sigma = 150 and 187.5: the motion against a forward DOP853 closed loop of the reference
    gains; with the settling phase and landing aim it ends at the goal."""
    sigma = np.array([0.1, 0.08])
    lag, duration = lag_ratio * sigma, 15.0
    start, goal = np.array([0.1, 1.2]), np.array([0.7, 0.4])
    weights = np.concatenate([[1.0, 1.0], [0.1, 0.03], c0 * sigma**4])
    motion = mr.reach(start, goal, duration, sigma=sigma, weights=weights, lag=lag, rate=50.0, settle=0.0,
                      aim="paper")  # fmt: skip
    references = [triangular_riccati(sigma[j], lag[j], duration, 1.0, weights[2 + j], weights[4 + j]) for j in (0, 1)]
    gains_of = [lambda t, j=j: lag_feedback(references[j], sigma[j], lag[j], np.array([t]))[0] for j in (0, 1)]
    q, qd, qdd = lag_closed_loop(start, goal, duration, sigma, lag, gains_of, motion.t)
    assert np.abs(motion.q - q).max() < TRAJECTORY_TOL
    assert np.abs(motion.qd - qd).max() < 10 * TRAJECTORY_TOL
    assert np.abs(motion.qdd - qdd).max() < 100 * TRAJECTORY_TOL
    landed = mr.reach(start, goal, duration, sigma=sigma, weights=weights, lag=lag, rate=50.0)
    assert np.abs(landed.q[-1] - goal).max() < LANDING_TOL
    assert np.all(landed.qd[-1] == 0.0) and np.abs(landed.qdd[-1]).max() < 1e-12
    assert np.all(np.isfinite(landed.qddd))


@pytest.mark.parametrize("lag_ratio", [100.0, 10.0])
def test_motions_that_were_refused_as_a_breakdown_are_accurate(lag_ratio):
    """lag / sigma = 10 and 100 over t_f / sigma = 100 (sigma 0.01, 1 s): reach, solve_gains and the controller
    refused them ("lose positive definiteness") before; now the gains are the reference's and the motion lands."""
    sigma, duration = 0.01, 1.0
    lag = lag_ratio * sigma
    gains = mr.solve_gains([sigma], duration, [1.0], lag=lag)
    expected = lag_feedback(triangular_riccati(sigma, lag, duration, 1.0, 0.1, 0.0), sigma, lag, gains.t)
    assert np.all(relative_error(gains.feedback[:, 0, :2], expected) < GAIN_TOL)
    motion = mr.reach([0.0], [1.0], duration, sigma=sigma, lag=lag)
    assert np.isfinite(motion.qddd).all() and abs(motion.q[-1, 0] - 1.0) < LANDING_TOL
    controller = mr.ReachController([0.0], [1.0], duration, sigma=sigma, lag=lag)
    assert np.isfinite(controller(0.5, [0.2], [0.1], [0.0])).all()
