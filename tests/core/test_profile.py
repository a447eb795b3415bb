"""mvreach.core.profile: the dimensionless profiles against independent references.

References never use profile.py's code: the Riccati pair is a tight ``solve_ivp`` (DOP853, rtol 1e-12) of
R' = 2 Pn - R^2 / 2, Pn' = Pn (1 - 2 R) from R(0) = 0, Pn(0) = P0 in reverse dimensionless time tau, the
motion a second tight solve of e'' = -(R / 2) e - e' forward in T = t / s from e = 1 at rest. Proposition 1
(the determinant k_i1 k_i2 - k_i5^2 / 4 = a b exp(-tau)) reads Pn = P0 exp(tau - 2 int_0^tau R) in these
variables, and the lag law's normalised states are checked against the raw 3x3 Riccati equation (L6) with
sigma = 1 (docs/lag_law.md). The module docstring of profile.py promises global errors below 1e-9 of the
amplitude at the step of :func:`tau_step`; that is the tolerance here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from references.profiles import RTOL, reference_motion, reference_riccati
from scipy.integrate import solve_ivp

from mvreach.core import profile, riccati

#: Global error of the RK4 profiles at tau_step, of the unit amplitude (module docstring of profile.py).
PROFILE_TOL = 1e-9


def run_unit_motions(s, p0, duration, step_scale=1.0, state=None):
    """unit_motions on uniform nodes no coarser than tau_step for every joint; returns nodes, buffers, profiles."""
    s, p0 = np.asarray(s, dtype=float), np.asarray(p0, dtype=float)
    n = s.shape[0]
    h = step_scale * float(np.min(profile.tau_step(p0) * s))
    count = math.ceil(duration / h) + 1
    node_t = np.linspace(0.0, duration, count)
    joints = np.arange(n, dtype=np.int64)
    start = np.zeros((n, 2)) if state is None else np.array(state, dtype=float)
    if state is None:
        start[:, 0] = 1.0
    r_buf, p_buf = np.empty((count, n)), np.empty((count, n))
    profiles = np.full((n, 4, count), np.nan)
    outputs = np.arange(count, dtype=np.int64)
    written = profile.unit_motions(node_t, s, p0, joints, start, r_buf, p_buf, profiles, outputs, outputs, 1.0)
    assert written == count
    return node_t, r_buf, p_buf, profiles


# t_f / s from a tenth to 150, P0 from 1e-4 to the accepted maximum 1e4
CASES = [(0.5, 0.25), (4.0, 0.04), (4.0, 1.0), (20.0, 1e-4), (20.0, 100.0), (150.0, 0.25), (3.0, 1e4), (0.1, 2.0)]


@pytest.mark.parametrize("tau_f, p0", CASES)
def test_riccati_buffers_match_solve_ivp(tau_f, p0):
    s = 0.2
    node_t, r_buf, p_buf, _ = run_unit_motions([s], [p0], tau_f * s)
    tau = (node_t[-1] - node_t) / s
    ref = reference_riccati(p0, tau_f)(tau)
    np.testing.assert_allclose(r_buf[:, 0], ref[0], rtol=0, atol=PROFILE_TOL * max(1.0, np.abs(ref[0]).max()))
    np.testing.assert_allclose(p_buf[:, 0], ref[1], rtol=1e-8, atol=1e-14 * p0)
    assert r_buf[-1, 0] == 0.0 and p_buf[-1, 0] == p0  # the terminal conditions at t_f


def assert_matches_reference(got, big_t, s, p0, tau_f):
    """Position, velocity [1/s], acceleration [1/s^2] and jerk [1/s^3] of a unit profile ``got`` (4, M) at the
    times ``big_t`` = t / s against the tight references, within the documented accuracy."""
    motion, riccati = reference_motion(p0, tau_f)
    e, ed = motion(big_t)
    r, pn = riccati(tau_f - big_t)
    edd = -0.5 * r * e - ed
    jerk = (pn - 0.25 * r * r) * e - 0.5 * r * ed - edd  # d/dT of e'', with dR/dT = -(2 Pn - R^2 / 2)
    scale = max(1.0, np.abs(r).max())  # the acceleration and jerk scale with the largest gain
    np.testing.assert_allclose(got[0], e, rtol=0, atol=PROFILE_TOL)
    np.testing.assert_allclose(got[1] * s, ed, rtol=0, atol=PROFILE_TOL)
    np.testing.assert_allclose(got[2] * s**2, edd, rtol=0, atol=PROFILE_TOL * scale)
    np.testing.assert_allclose(got[3] * s**3, jerk, rtol=0, atol=10 * PROFILE_TOL * scale**2)


@pytest.mark.parametrize("tau_f, p0", CASES)
def test_unit_motion_matches_solve_ivp(tau_f, p0):
    """Position, velocity [1/s], acceleration [1/s^2] and jerk [1/s^3] of the unit profile from rest."""
    s = 0.3
    node_t, _, _, profiles = run_unit_motions([s], [p0], tau_f * s)
    assert_matches_reference(profiles[0], node_t / s, s, p0, tau_f)
    assert profiles[0, 0, 0] == 1.0 and profiles[0, 1, 0] == 0.0  # starts at rest at the unit error


@pytest.mark.parametrize("tau_f, p0", CASES)
def test_samples_between_nodes_match_solve_ivp(tau_f, p0):
    """Nodes at the motion's own step through every fourth sample, and t_f between two samples: the samples
    between nodes (the nodes' quintic Hermite interpolants, the last interval ending at t_f its own) meet the
    accuracy of the nodes, and every sample is written."""
    s = 0.3
    duration = tau_f * s
    dt = float(profile.motion_tau_step_of(p0)) * s / (4.0 + 1.0 / math.pi)  # four sample intervals per step
    last = math.floor(duration / dt)
    assert duration - last * dt > 1e-3 * dt  # t_f falls between two samples
    columns = np.append(np.arange(0, last + 1, 4), last + 1).astype(np.int64)
    node_t = np.append(columns[:-1] * dt, duration)
    outputs = np.arange(columns.shape[0], dtype=np.int64)
    profiles = np.full((1, 4, last + 2), np.nan)
    r_buf, p_buf = np.empty((node_t.shape[0], 1)), np.empty((node_t.shape[0], 1))
    state = np.array([[1.0, 0.0]])
    joints = np.zeros(1, dtype=np.int64)
    written = profile.unit_motions(node_t, np.array([s]), np.array([p0]), joints, state, r_buf, p_buf, profiles,
                                   outputs, columns, dt)  # fmt: skip
    assert written == columns.shape[0] and not np.isnan(profiles).any()
    times = np.append(np.arange(last + 1) * dt, duration)
    assert_matches_reference(profiles[0], times / s, s, p0, tau_f)


def test_joints_on_shared_nodes_are_independent_and_equal_their_single_profiles():
    """Two joints with different sigma and P0 integrated side by side give each joint's own profile; the
    state argument sets each joint's start (an initial velocity here)."""
    s, p0 = np.array([0.15, 0.4]), np.array([0.04, 3.0])
    duration = 1.2
    state = np.array([[1.0, 0.0], [-0.5, 0.7]])
    node_t, _, _, both = run_unit_motions(s, p0, duration, state=state)
    for j in range(2):
        tau_f = duration / s[j]
        motion, _ = reference_motion(p0[j], tau_f, state=state[j])
        e, ed = motion(node_t / s[j])
        np.testing.assert_allclose(both[j, 0], e, rtol=0, atol=PROFILE_TOL)
        np.testing.assert_allclose(both[j, 1] * s[j], ed, rtol=0, atol=PROFILE_TOL)


def test_outputs_may_share_a_node_and_start_at_an_offset():
    s, p0 = np.array([0.2]), np.array([0.25])
    node_t = np.linspace(0.0, 0.8, 401)
    joints = np.zeros(1, dtype=np.int64)
    outputs = np.array([0, 0, 200, 200, 400], dtype=np.int64)
    profiles = np.full((1, 4, 7), np.nan)
    state = np.array([[1.0, 0.0]])
    r_buf, p_buf = np.empty((401, 1)), np.empty((401, 1))
    columns = np.arange(2, 7, dtype=np.int64)
    assert profile.unit_motions(node_t, s, p0, joints, state, r_buf, p_buf, profiles, outputs, columns, 1.0) == 5
    assert np.isnan(profiles[0, :, :2]).all()  # before ``first``: untouched
    np.testing.assert_array_equal(profiles[0, :, 2], profiles[0, :, 3])
    np.testing.assert_array_equal(profiles[0, :, 4], profiles[0, :, 5])
    motion, _ = reference_motion(0.25, 4.0)
    np.testing.assert_allclose(profiles[0, 0, 2:], motion(np.array([0.0, 0.0, 2.0, 2.0, 4.0]))[0], atol=1e-9)


@pytest.mark.parametrize("tau_f, p0", CASES)
def test_proposition1_determinant_invariant(tau_f, p0):
    """k_i1 k_i2 - k_i5^2 / 4 = a b exp(-tau) is Pn = P0 exp(tau - 2 int_0^tau R dtau'): checked on the
    computed buffers with a fourth-order (Hermite) quadrature of R, whose slopes come from (R, Pn)."""
    s = 0.25
    node_t, r_buf, p_buf, _ = run_unit_motions([s], [p0], tau_f * s)
    tau = ((node_t[-1] - node_t) / s)[::-1]
    r, pn = r_buf[::-1, 0], p_buf[::-1, 0]
    slope = 2.0 * pn - 0.5 * r * r
    h = np.diff(tau)
    pieces = 0.5 * h * (r[:-1] + r[1:]) + h**2 / 12.0 * (slope[:-1] - slope[1:])
    integral = np.concatenate([[0.0], np.cumsum(pieces)])
    np.testing.assert_allclose(np.log(pn / p0), tau - 2.0 * integral, rtol=0, atol=1e-8 * max(1.0, tau_f))


def test_long_horizon_reaches_the_riccati_fixed_point():
    """As tau grows (R, Pn) tends to the stable fixed point (1/2, 1/16) whatever P0."""
    for p0 in (1e-4, 0.25, 100.0):
        _, r_buf, p_buf, _ = run_unit_motions([1.0], [p0], 200.0)
        assert r_buf[0, 0] == pytest.approx(0.5, abs=1e-9)
        assert p_buf[0, 0] == pytest.approx(1.0 / 16.0, abs=1e-9)


def test_the_documented_step_is_needed_for_the_documented_accuracy():
    """At tau_step and at a motion's step (MOTION_STEP_FACTOR times it) the profile meets 1e-9; at eight times
    tau_step it does not (the test can see the step)."""
    tau_f, p0, s = 6.0, 100.0, 0.2
    motion, _ = reference_motion(p0, tau_f)
    errors = []
    for scale in (1.0, profile.MOTION_STEP_FACTOR, 8.0):
        node_t, _, _, profiles = run_unit_motions([s], [p0], tau_f * s, step_scale=scale)
        errors.append(np.abs(profiles[0, 0] - motion(node_t / s)[0]).max())
    assert errors[0] <= errors[1] <= PROFILE_TOL < errors[2]
    assert float(profile.motion_tau_step_of(p0)) == profile.MOTION_STEP_FACTOR * float(profile.tau_step(p0))


def test_universality_one_profile_per_duration_ratio_and_p0():
    """The profile in T = t / s depends on (t_f / s, P0) only: sigma 0.1 and 0.4 at the same t_f / s agree."""
    p0, ratio = 0.5, 5.0
    a = run_unit_motions([0.1], [p0], ratio * 0.1)
    b = run_unit_motions([0.4], [p0], ratio * 0.4)
    assert a[0].shape == b[0].shape
    np.testing.assert_allclose(a[3][0, 0], b[3][0, 0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(a[3][0, 1] * 0.1, b[3][0, 1] * 0.4, rtol=0, atol=1e-12)


# ------------------------------------------------------------------------------------------ steps and checks
def test_tau_step_shrinks_like_one_over_sqrt_p0_above_a_quarter():
    p0 = np.array([1e-6, 0.1, 0.25, 1.0, 100.0, 1e4])
    expected = [0.01, 0.01, 0.01, 0.005, 0.0005, 0.00005]
    np.testing.assert_allclose(profile.tau_step(p0), expected, rtol=1e-15)
    assert profile.tau_step(0.04) == profile.MAX_TAU_STEP


def test_lag_tau_step_shrinks_with_the_lag_ratio_below_one():
    np.testing.assert_allclose(
        profile.lag_tau_step(0.25, [1e-3, 1.0, 1e3]), 0.02 * np.array([1e-3 / 1.001, 0.5, 1e3 / 1001])
    )
    np.testing.assert_allclose(profile.lag_tau_step(100.0, 1.0), 0.02 / 20.0 * 0.5)  # tau_step(100) = 0.01 / 20


def test_check_p0_accepts_the_range_and_names_the_joint_and_weights():
    sigma = np.array([0.2, 0.3])
    profile.check_p0(np.array([1e-12, profile.MAX_P0]), sigma, np.array([1.0, 2.0, 3.0, 4.0]))  # both ends
    weights = np.array([1.0, 5e6, 1.0, 2.0])
    p0 = sigma**2 * weights[:2] / weights[2:]
    with pytest.raises(ValueError, match=r"weights: joint 1 has position weight a = 5e\+06 and velocity weight b = 2"):
        profile.check_p0(p0, sigma, weights)
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match=r"weights: joint 0 .*accepted 0 < P0 <= 10000"):
            profile.check_p0(np.array([bad, 0.1]), sigma, np.array([1.0, 1.0, 1.0, 1.0]))


def test_check_p0_names_the_joint_in_a_batch():
    sigma = np.full((3, 2), 0.2)
    weights = np.ones((3, 4))
    p0 = np.full((3, 2), 0.04)
    p0[2, 0] = 2e4
    with pytest.raises(ValueError, match=r"joint 0 .* P0 = sigma\^2 a / b = 20000"):
        profile.check_p0(p0, sigma, weights)


# ------------------------------------------------------------------------------------------ the lag law
def test_lag_breaks_down_on_non_finite_or_non_positive_diagonals():
    good = np.array([0.5, 0.1, 0.2, 0.3, 0.1, -4.0])
    assert not profile.lag_breaks_down(good)
    for index, value in ((0, 0.0), (0, -1e-300), (3, 0.0), (3, -2.0), (1, np.nan), (5, np.inf), (2, -np.inf)):
        y = good.copy()
        y[index] = value
        assert profile.lag_breaks_down(y), (index, value)
    y = good.copy()
    y[[1, 2, 4, 5]] = -7.0  # the off-diagonal states and log P33 may be negative
    assert not profile.lag_breaks_down(y)


def test_lag_breakdown_message_names_the_numbers_and_where():
    text = profile.lag_breakdown_message(0.02, 0.2, 1.5)
    assert "lag = 0.2 s" in text and "sigma = 0.02" in text and "lag / sigma = 10" in text
    assert "duration = 1.5 s" in text and "before t = 0" in text
    assert "at t = 0.0246 s" in profile.lag_breakdown_message(0.02, 0.2, 1.5, tau=1.23)


def terminal_cost(a: float, b: float, c: float, lag: float, e: float, v: float, alpha: float) -> float:
    """The lag law's terminal cost (L3) in physical units: a e^2 + b (v + lag alpha)^2 + c alpha^2."""
    return a * e * e + b * (v + lag * alpha) ** 2 + c * alpha * alpha


@pytest.mark.parametrize(
    "s, lag, a, b, c", [(0.2, 0.05, 1.0, 0.1, 0.0), (0.35, 0.3, 2.5, 0.4, 0.07), (0.1, 0.02, 0.3, 2.0, 5.0)]
)
def test_lag_terminal_is_the_terminal_cost_L3(s, lag, a, b, c):
    """The normalised terminal states (eq. L11) against the terminal cost (L3) itself: its matrix P_f by
    polarisation of the cost at physical states (not the matrix of L4/L11 written out), taken to the
    dimensionless state (e, s v, s^2 alpha), divided by a, then normalised by its P33."""
    basis = np.eye(3)
    cost = lambda x: terminal_cost(a, b, c, lag, *x)  # noqa: E731
    p_f = np.array([[0.5 * (cost(basis[i] + basis[j]) - cost(basis[i]) - cost(basis[j])) for j in range(3)]
                    for i in range(3)])  # fmt: skip
    np.fill_diagonal(p_f, [cost(basis[i]) for i in range(3)])
    scale = np.diag([1.0, 1.0 / s, 1.0 / s**2])  # physical state = scale @ dimensionless state
    p0_matrix = scale @ p_f @ scale / a
    q = p0_matrix / p0_matrix[2, 2]
    expected = [q[0, 0], q[0, 1], q[0, 2], q[1, 1], q[1, 2], np.log(p0_matrix[2, 2])]
    p0, c0, inv_lag = s * s * a / b, c / (a * s**4), s / lag
    tol = 1e-13 * np.abs(expected).max()  # rounding of the polarisation
    np.testing.assert_allclose(riccati.lag_terminal(p0, c0, inv_lag), expected, rtol=1e-13, atol=tol)
    node_t = np.array([0.0, 1e-3])  # the integrator starts from the same states at t_f
    buf = np.empty((2, profile.LAG_STATES))
    profile.lag_riccati(node_t, s, p0, c0, inv_lag, buf)
    np.testing.assert_allclose(buf[-1], expected, rtol=1e-13, atol=tol)


def reference_lag_p(lag_n: float, p0: float, c0: float, tau_f: float):
    """Dense backward solution of the raw (L6) in dimensionless units (sigma = 1, a = 1, b = 1 / P0, c = C0)."""
    big_a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / lag_n]])
    big_b = np.array([0.0, 0.0, 1.0 / lag_n])

    def rhs(_tau, y):  # d/dtau = -d/dt
        p = y.reshape(3, 3)
        pb = p @ big_b
        return (big_a.T @ p + p @ big_a - np.outer(pb, pb) / (big_b @ pb)).ravel()

    b = 1.0 / p0
    terminal = np.array([[1.0, 0.0, 0.0], [0.0, b, b * lag_n], [0.0, b * lag_n, b * lag_n**2 + c0]])
    sol = solve_ivp(rhs, (0.0, tau_f), terminal.ravel(), method="DOP853", rtol=RTOL, atol=1e-30, dense_output=True)
    assert sol.success, sol.message
    return sol.sol


@pytest.mark.parametrize("lag_n, p0, c0, tau_f", [(0.3, 0.25, 0.0, 4.0), (1.0, 2.0, 0.5, 8.0), (0.05, 0.04, 0.0, 3.0)])
def test_lag_riccati_matches_the_raw_riccati_equation(lag_n, p0, c0, tau_f):
    s = 0.2
    h = float(profile.lag_tau_step(p0, lag_n)) * s
    node_t = np.linspace(0.0, tau_f * s, math.ceil(tau_f * s / h) + 1)
    buf = np.empty((node_t.shape[0], profile.LAG_STATES))
    assert profile.lag_riccati(node_t, s, p0, c0, 1.0 / lag_n, buf) == -1  # no breakdown
    tau = (node_t[-1] - node_t) / s
    p = reference_lag_p(lag_n, p0, c0, tau_f)(tau).T.reshape(-1, 3, 3)
    p33 = p[:, 2, 2]
    expected = np.stack([p[:, 0, 0], p[:, 0, 1], p[:, 0, 2], p[:, 1, 1], p[:, 1, 2]], axis=1) / p33[:, None]
    scale = np.abs(expected).max(axis=0)
    # 1e-7 relative, the lag law's documented gain accuracy (docs/lag_law.md): Q is a ratio of raw P entries
    np.testing.assert_allclose(buf[:, :5], expected, rtol=1e-7, atol=1e-9 * scale.max())
    np.testing.assert_allclose(buf[:, 5], np.log(p33), rtol=0, atol=1e-8 * max(1.0, tau_f))


def test_lag_riccati_reports_the_breakdown_and_the_motion_is_nan_there():
    """The safeguard (riccati.lag_breaks_down): states that stop being finite are reported at the first node where
    they do, and unit_motion_lag writes NaN. No real case gets there any more (lag / sigma = 10 over tau = 400, which
    used to, is accurate now: tests/core/test_lag_long.py), so a NaN acceleration weight stands in for one."""
    s, lag_n, p0, c0 = 0.02, 10.0, 0.25, float("nan")
    node_t = np.linspace(0.0, 4 * s, 401)
    buf = np.empty((node_t.shape[0], profile.LAG_STATES))
    broken = profile.lag_riccati(node_t, s, p0, c0, 1.0 / lag_n, buf)
    assert broken == node_t.shape[0] - 2  # the first step
    assert profile.lag_breaks_down(buf[broken])
    out = np.zeros((4, node_t.shape[0]))
    state = np.array([1.0, 0.0, 0.0])
    profile.unit_motion_lag(node_t, s, p0, c0, 1.0 / lag_n, state, buf, out, np.arange(node_t.shape[0]), 0)
    assert np.isnan(out).all()
