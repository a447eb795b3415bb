"""solve_gains() against independent integrations of the paper's raw gain equations.

The references here never use mvreach's ratio formulation (R, Pn, L, M, W): they integrate the raw gains
k_i1..k_i5, k0 of eqs. 45-50 (boundary conditions 51-56) and, for two joints, the eleven k of eq. 20
(boundary conditions 21) with ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-12) backward from t_f.

Tolerances. solve_gains() uses classical RK4 with a dimensionless step of at most 0.02 (documented accuracy
about 1e-9 relative); the DOP853 reference at rtol 1e-12 is three orders tighter. The acceptance bound for
the gains is 1e-7 of each gain's largest magnitude over the grid, for Proposition 1 1e-8 relative.

The reference helpers (``reference_gains``, ``reference_k``, ``reference_law``) live in tests/references/gains.py
(shared with tests/core/test_law.py and tests/planning/test_reach.py).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
from references.gains import (
    GAIN_TOL,
    PROP1_TOL,
    REF_ATOL,
    REF_RTOL,
    reference_gains,
    reference_k,
    split_goal,
    unpack_problem,
)
from scipy.integrate import solve_ivp

import mvreach as mr
import mvreach.core.gains
import mvreach.core.p0_table
import mvreach.core.universal
from mvreach._recent import Recent
from mvreach.core.profile import LAG_STEP_FACTOR


def reference_eq20(sigma, duration, goal, weights):
    """Backward DOP853 solution of the eleven equations (20) with boundary conditions (21), two joints.

    State (k1, ..., k11) exactly as printed in the paper: k1, k2 position, k3, k4 velocity, k5..k8 linear,
    k9, k10 cross terms, k11 the constant.
    """
    s1, s2 = (float(x) for x in sigma)
    d1, d2, d3, d4 = (float(x) for x in weights)
    positions, velocities = split_goal(goal, 2)
    qbar1, qbar2, qbar3, qbar4 = (float(x) for x in np.concatenate([positions, velocities]))

    def rhs(_t, k):
        k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, _k11 = k
        return [
            k9**2 / (4 * s1 * k3),
            k10**2 / (4 * s2 * k4),
            -k9 + k3 / s1,
            -k10 + k4 / s2,
            k7 * k9 / (2 * s1 * k3),
            k8 * k10 / (2 * s2 * k4),
            -k5 + k7 / s1,
            -k6 + k8 / s2,
            -2 * k1 + k9 / s1,
            -2 * k2 + k10 / s2,
            k7**2 / (4 * s1 * k3) + k8**2 / (4 * s2 * k4),
        ]

    qbar = np.array([qbar1, qbar2, qbar3, qbar4])
    k_f = [
        d1,
        d2,
        d3,
        d4,
        -2 * d1 * qbar1,
        -2 * d2 * qbar2,
        -2 * d3 * qbar3,
        -2 * d4 * qbar4,
        0.0,
        0.0,
        float(qbar @ (np.array([d1, d2, d3, d4]) * qbar)),
    ]  # (21)
    sol = solve_ivp(rhs, (duration, 0.0), k_f, method="DOP853", rtol=REF_RTOL, atol=REF_ATOL, dense_output=True)
    assert sol.success, sol.message
    return sol.sol


# --------------------------------------------------------------------------------------------------------
# Seeded parameter sample: the 8 corners of sigma x t_f x d_{n+i}/d_i plus 12 log-uniform draws
# --------------------------------------------------------------------------------------------------------

SIGMA_RANGE = (0.02, 1.0)
DURATION_RANGE = (0.2, 3.0)
RATIO_RANGE = (1e-3, 1e3)  # d_{n+i} / d_i


def _draw_joint(rng):
    sigma = float(np.exp(rng.uniform(*np.log(SIGMA_RANGE))))
    ratio = float(np.exp(rng.uniform(*np.log(RATIO_RANGE))))
    return sigma, ratio


def _combinations():
    corners = [(s, t, r) for s in SIGMA_RANGE for t in DURATION_RANGE for r in RATIO_RANGE]
    rng = np.random.default_rng(20140216)
    draws = []
    for _ in range(12):
        sigma, ratio = _draw_joint(rng)
        draws.append((sigma, float(rng.uniform(*DURATION_RANGE)), ratio))
    return corners + draws


COMBINATIONS = _combinations()
GOAL_KINDS = ("rest", "moving")


@functools.cache
def case(index: int, n: int, kind: str):
    """(sigma (n,), duration, goal, weights (2n,)) for combination ``index``; joint 0 carries the combination,
    the other joints are seeded draws from the same ranges."""
    sigma0, duration, ratio0 = COMBINATIONS[index]
    rng = np.random.default_rng([index, n, GOAL_KINDS.index(kind)])
    sigma, ratio = [sigma0], [ratio0]
    for _ in range(n - 1):
        s, r = _draw_joint(rng)
        sigma.append(s)
        ratio.append(r)
    position_weight = rng.uniform(0.5, 2.0, n)
    weights = np.concatenate([position_weight, position_weight * np.array(ratio)])
    positions = rng.uniform(0.2, 1.5, n) * rng.choice([-1.0, 1.0], n)
    goal = positions if kind == "rest" else np.concatenate([positions, rng.uniform(-2.0, 2.0, n)])
    return np.array(sigma), duration, goal, weights


def _case_id(index):
    sigma, duration, ratio = COMBINATIONS[index]
    return f"s{sigma:.3g}-tf{duration:.3g}-r{ratio:.3g}"


CASE_IDS = [_case_id(i) for i in range(len(COMBINATIONS))]


def as_eq20(k, k0):
    """The n = 2 gains k_ij (N, 2, 5) and k0 (N,) as the eleven k of eq. 20, columns k1..k11 (N, 11)."""
    columns = [k[:, joint, index] for index in range(5) for joint in range(2)]
    return np.column_stack(columns + [k0])


def _worst_relative(got, expected, axis=0):
    """max |got - expected| / max |expected| along ``axis`` (per gain)."""
    return np.abs(got - expected).max(axis=axis) / np.abs(expected).max(axis=axis)


# --------------------------------------------------------------------------------------------------------
# 1. Gains against the raw equations
# --------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", GOAL_KINDS)
@pytest.mark.parametrize("index", range(len(COMBINATIONS)), ids=CASE_IDS)
def test_gains_match_raw_equations_45_to_56(index, kind):
    """k_i1..k_i5 and k0 of three joints equal a backward DOP853 solve of eqs. 45-56 at every grid time."""
    sigma, duration, goal, weights = case(index, 3, kind)
    gains = mr.solve_gains(sigma, duration, goal, weights)
    k_ref, k0_ref = reference_k(reference_gains(sigma, duration, goal, weights), gains.t, 3)
    assert gains.k.shape == k_ref.shape
    err_k = _worst_relative(gains.k, k_ref)  # (n, 5)
    err_k0 = _worst_relative(gains.k0, k0_ref)
    assert err_k.max() <= GAIN_TOL, (
        f"worst k_ij error {err_k.max():.3g} at (i, j) = {np.unravel_index(err_k.argmax(), err_k.shape)}"
    )
    assert err_k0 <= GAIN_TOL, f"k0 error {err_k0:.3g}"


@pytest.mark.parametrize("kind", GOAL_KINDS)
@pytest.mark.parametrize("index", range(len(COMBINATIONS)), ids=CASE_IDS)
def test_gains_match_the_eleven_equations_20(index, kind):
    """For n = 2 the gains equal the eleven k of eq. 20 with BCs 21 (k1=k_11, k2=k_21, k3=k_12, k4=k_22,
    k5=k_13, k6=k_23, k7=k_14, k8=k_24, k9=k_15, k10=k_25, k11=k0)."""
    sigma, duration, goal, weights = case(index, 2, kind)
    gains = mr.solve_gains(sigma, duration, goal, weights)
    ref = reference_eq20(sigma, duration, goal, weights)(gains.t).T  # (N, 11)
    got = as_eq20(gains.k, gains.k0)
    err = _worst_relative(got, ref)
    assert err.max() <= GAIN_TOL, f"worst error {err.max():.3g} in k{err.argmax() + 1}"


def test_eq20_and_eqs45_references_agree():
    """The two references are independent codings of the same equations: they must agree far below
    GAIN_TOL (a check on the test's own reference)."""
    sigma, duration, goal, weights = case(len(COMBINATIONS) - 1, 2, "moving")
    t = np.linspace(0.0, duration, 101)
    k, k0 = reference_k(reference_gains(sigma, duration, goal, weights), t, 2)
    ref20 = reference_eq20(sigma, duration, goal, weights)(t).T
    mapped = as_eq20(k, k0)
    assert _worst_relative(mapped, ref20).max() <= 1e-10


def test_zero_goal_velocity_gives_eq22():
    """With zero goal velocity eq. 22 holds for solve_gains: k_i3 = -2 k_i1 qbar_i, k_i4 = -k_i5 qbar_i."""
    sigma, duration, goal, weights = case(3, 3, "rest")
    gains = mr.solve_gains(sigma, duration, goal, weights)
    k1, k3, k4, k5 = gains.k[..., 0], gains.k[..., 2], gains.k[..., 3], gains.k[..., 4]
    np.testing.assert_allclose(k3, -2.0 * k1 * goal, rtol=1e-14, atol=0)
    np.testing.assert_allclose(k4, -k5 * goal, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(gains.goal, np.concatenate([goal, np.zeros(3)]))


# --------------------------------------------------------------------------------------------------------
# 2. Proposition 1
# --------------------------------------------------------------------------------------------------------


def reference_riccati_matrix(sigma, duration, weights):
    """Backward DOP853 solution of each joint's 2x2 matrix Riccati equation (docs/method.md; DESIGN section 2)

        -dP/dt = A'P + P A - P B B' P / (s B'P B),   A = [[0, 1], [0, 0]],  B = [0, 1]',  P(t_f) = diag(a, b),

    written with the matrices, not per gain, and never using Proposition 1 or the ratio form. P shrinks like
    exp(-(t_f - t) / (2 s)); the equation is homogeneous of degree one in P, so the rescaled
    P~ = exp((t_f - t) / (2 s)) P obeys it plus P~ / (2 s) and stays of order one (rtol 1e-12, atol 1e-14).
    Returns a function of t giving P~ (N, n, 2, 2); k_i1 = P11, k_i2 = P22, k_i5 = 2 P12.
    """
    s = np.asarray(sigma, dtype=float)
    n = s.shape[0]
    big_a, big_b = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([0.0, 1.0])

    def rhs(_t_rev, y):  # d/d(t_f - t)
        p = y.reshape(n, 2, 2)
        pb = p @ big_b
        riccati = big_a.T @ p + p @ big_a - pb[:, :, None] * pb[:, None, :] / (s * (pb @ big_b))[:, None, None]
        return (riccati + p / (2.0 * s)[:, None, None]).ravel()

    terminal = np.zeros((n, 2, 2))
    terminal[:, 0, 0], terminal[:, 1, 1] = weights[:n], weights[n:]
    sol = solve_ivp(rhs, (0.0, duration), terminal.ravel(), method="DOP853", rtol=REF_RTOL, atol=1e-14,
                    dense_output=True)  # fmt: skip
    assert sol.success, sol.message
    return lambda t: sol.sol(duration - np.asarray(t, dtype=float)).T.reshape(-1, n, 2, 2)


@pytest.mark.parametrize("index", range(len(COMBINATIONS)), ids=CASE_IDS)
def test_proposition1(index):
    """Proposition 1, k_i1 k_i2 - k_i5^2/4 = d_i d_{n+i} exp(-(t_f - t)/sigma_i), for solve_gains against an
    independent reference: the 2x2 matrix Riccati equation (:func:`reference_riccati_matrix`), on which
    Proposition 1 holds (to 1e-9, its rounding; the equation, not the code), and solve_gains' raw k_i1, k_i2,
    k_i5 and their determinant equal the reference's at every t to PROP1_TOL (1e-8) relative; k_i1 from k_i5
    and Pn alone would satisfy the identity by construction, so the identity is checked on the reference and
    the gains against it. Also Gains.proposition1_residual() and k_i2 > 0."""
    sigma, duration, goal, weights = case(index, 3, "moving")
    gains = mr.solve_gains(sigma, duration, goal, weights)
    n = 3
    a, b = weights[:n], weights[n:]
    p_scaled = reference_riccati_matrix(sigma, duration, weights)(gains.t)
    det_scaled = np.linalg.det(p_scaled)  # Proposition 1: det P = a b exp(-(t_f - t) / s), so det P~ = a b
    assert np.abs(det_scaled / (a * b) - 1.0).max() <= 1e-9
    decay = np.exp(-(duration - gains.t)[:, None] / (2.0 * sigma))
    representable = decay**2 > 1e-250  # the raw k (about decay) are far from underflow here
    assert representable.all()  # t_f / sigma <= 150 in this sample
    k1, k2, k5 = gains.k[..., 0], gains.k[..., 1], gains.k[..., 4]
    ref1, ref2, ref5 = decay * p_scaled[..., 0, 0], decay * p_scaled[..., 1, 1], 2.0 * decay * p_scaled[..., 0, 1]
    assert np.abs(k1 / ref1 - 1.0).max() <= PROP1_TOL
    assert np.abs(k2 / ref2 - 1.0).max() <= PROP1_TOL
    assert (np.abs(k5 - ref5) / np.sqrt(ref1 * ref2)).max() <= PROP1_TOL  # |k5| <= 2 sqrt(k1 k2); k5(t_f) = 0
    determinant = k1 * k2 - 0.25 * k5**2
    residual_vs_reference = np.abs(determinant / (decay**2 * det_scaled) - 1.0)
    assert residual_vs_reference.max() <= PROP1_TOL, f"Proposition 1 vs the reference {residual_vs_reference.max():.3g}"
    residual = np.abs(gains.proposition1_residual())
    assert residual.shape == (gains.t.shape[0], n)
    assert residual.max() <= PROP1_TOL, f"proposition1_residual() {residual.max():.3g}"
    assert np.all(k2 > 0.0)
    assert np.all(np.isfinite(gains.log_k2))


def test_proposition1_holds_for_the_reference():
    """The reference itself satisfies Proposition 1 to ~rtol: checks the test's equations, not mvreach."""
    sigma, duration, goal, weights = case(1, 3, "moving")
    t = np.linspace(0.0, duration, 301)
    k, _ = reference_k(reference_gains(sigma, duration, goal, weights), t, 3)
    a, b = weights[:3], weights[3:]
    lhs = k[..., 0] * k[..., 1] - 0.25 * k[..., 4] ** 2
    rhs = a * b * np.exp(-(duration - t)[:, None] / sigma)
    assert np.abs(lhs / rhs - 1.0).max() <= 1e-10


def test_proposition1_residual_detects_a_wrong_gain():
    """proposition1_residual() is not identically 0: perturbing the stored ratio Pn by 1e-6 shows up."""
    sigma, duration, goal, weights = case(5, 2, "rest")
    gains = mr.solve_gains(sigma, duration, goal, weights)
    arrays = {name: getattr(gains, name) for name in mvreach.core.gains.TABLES}
    arrays["ratio_p"] = gains.ratio_p * (1.0 + 1e-6)
    broken = dataclasses.replace(gains, tables=lambda: arrays)
    assert np.abs(broken.proposition1_residual()).min() > 0.9e-6


# --------------------------------------------------------------------------------------------------------
# 3. Long horizons
# --------------------------------------------------------------------------------------------------------


def rescaled_reference(sigma, duration, goal, weights):
    """Reference for long horizons, derived from the raw equations (no ratios).

    Eqs. 45-49 are homogeneous of degree one in (k_i1, ..., k_i5), and their dominant solution decays like
    exp(-(t_f - t)/(2 sigma_i)). With tau = t_f - t and y_ij = exp(tau / (2 sigma_i)) k_ij,

        dy/dtau = -f(y) + y / (2 sigma_i),        y(0) = k(t_f),

    where f is the right side of eqs. 45-49: y stays of order one (y_i3, y_i4 grow linearly in tau) and
    never underflows. k0 obeys dk0/dtau = -sum_i exp(-tau/(2 sigma_i)) y_i4^2 / (4 sigma_i y_i2). The
    position gain is g_i = y_i5 / (2 sigma_i y_i2). Integrated with DOP853, rtol 1e-12, over tau in [0, t_f].
    Returns a function of t giving (y (N, n, 5), k0 (N,)).
    """
    s, n, qbar, vbar, a, b = unpack_problem(sigma, goal, weights)

    def rhs(tau, x):
        y1, y2, y3, y4, y5 = x[:-1].reshape(n, 5).T
        out = np.empty_like(x)
        dy = out[:-1].reshape(n, 5)
        half = 0.5 / s
        dy[:, 0] = -(y5**2) / (4.0 * s * y2) + half * y1
        dy[:, 1] = y5 - y2 / s + half * y2
        dy[:, 2] = -y4 * y5 / (2.0 * s * y2) + half * y3
        dy[:, 3] = y3 - y4 / s + half * y4
        dy[:, 4] = 2.0 * y1 - y5 / s + half * y5
        out[-1] = -np.sum(np.exp(-tau * half) * y4**2 / (4.0 * s * y2))
        return out

    terminal = np.stack([a, b, -2.0 * a * qbar, -2.0 * b * vbar, np.zeros(n)], axis=1)
    x0 = np.append(terminal.ravel(), np.sum(a * qbar**2 + b * vbar**2))
    sol = solve_ivp(rhs, (0.0, duration), x0, method="DOP853", rtol=REF_RTOL, atol=1e-14, dense_output=True)
    assert sol.success, sol.message

    def at(t):
        x = sol.sol(duration - np.asarray(t, dtype=float)).T
        return x[:, :-1].reshape(-1, n, 5), x[:, -1]

    return at


LONG_CASES = {
    # name: sigma (n,), duration, weights (2n,), goal (2n,)
    "tf/s=1e4,1e3": (np.array([0.01, 0.1]), 100.0, np.array([1.0, 2.0, 0.1, 0.05]), np.array([0.5, -0.8, 0.3, -0.2])),
    "tf/s=1e4,1e2": (np.array([0.3, 30.0]), 3000.0, np.array([1.0, 1.0, 0.45, 1e3]), np.array([-1.2, 0.4, 0.0, 1.0])),
    "tf/s=3e2,P0=1e3": (np.array([1.0]), 300.0, np.array([1.0, 1e-3]), np.array([0.7, 0.5])),
}


@pytest.mark.parametrize("name", list(LONG_CASES))
def test_long_horizon_gains_finite_and_accurate(name):
    """duration / sigma up to 1e4: every Gains array is finite and the position gain k_i5/(2 sigma k_i2)
    agrees with the rescaled raw integration (:func:`rescaled_reference`) to 1e-7 of its largest value;
    k0 and the representable raw k agree too."""
    sigma, duration, weights, goal = LONG_CASES[name]
    gains = mr.solve_gains(sigma, duration, goal, weights)
    for field in ("t", "k", "k0", "ratio_r", "ratio_p", "log_k2", "ratio_m", "ratio_w"):
        assert np.all(np.isfinite(getattr(gains, field))), field
    assert np.all(np.isfinite(gains.position_gain))
    # every 7th grid point plus the last 2000 (where the gain changes fastest)
    n_t = gains.t.shape[0]
    index = np.union1d(np.arange(0, n_t, 7), np.arange(n_t - 2000, n_t))
    t = gains.t[index]
    y, k0_ref = rescaled_reference(sigma, duration, goal, weights)(t)
    g_ref = y[..., 4] / (2.0 * sigma * y[..., 1])
    g = gains.position_gain[index]
    err_g = _worst_relative(g, g_ref)
    assert err_g.max() <= GAIN_TOL, f"position gain error {err_g.max():.3g}"
    err_k0 = _worst_relative(gains.k0[index], k0_ref)
    assert err_k0 <= GAIN_TOL, f"k0 error {err_k0:.3g}"
    k_ref = y * np.exp(-(duration - t)[:, None, None] / (2.0 * sigma[None, :, None]))
    err_k = _worst_relative(gains.k[index], k_ref)
    assert err_k.max() <= GAIN_TOL, f"raw k error {err_k.max():.3g}"
    law = mr.FeedbackLaw(gains)
    n = sigma.shape[0]
    assert np.all(np.isfinite(law(0.0, goal[:n] + 1.0, np.ones(n))))


@pytest.mark.parametrize("name", list(LONG_CASES))
def test_long_horizon_proposition1_in_log_form(name):
    """Proposition 1 holds to 1e-8 relative also where the raw gains underflow (proposition1_residual() is
    computed from log k_i2). log k_i2 = log d_{n+i} - (t_f - t)/(2 sigma_i) + O(1) is exact to its float
    resolution, about 1e4 * 1e-16 here, so 1e-8 leaves four orders for the integrator."""
    sigma, duration, weights, goal = LONG_CASES[name]
    gains = mr.solve_gains(sigma, duration, goal, weights)
    residual = np.abs(gains.proposition1_residual())
    assert np.all(np.isfinite(residual))
    assert residual.max() <= PROP1_TOL, (
        f"Proposition 1 residual {residual.max():.3g} at (t_f - t)/sigma = "
        f"{((duration - gains.t)[:, None] / sigma)[np.unravel_index(residual.argmax(), residual.shape)]:.4g}"
    )


@pytest.mark.parametrize("name", list(LONG_CASES))
def test_long_horizon_position_gain_reaches_the_riccati_fixed_point(name):
    """Far from t_f the position gain is the steady value 1 / (4 sigma^2).

    Derivation (raw equations, reverse time tau): look for k = c exp(mu tau) v with v = (v1, 1, v5). Eqs.
    46 and 49 give v5 - 1/sigma = mu and 2 v1 = v5 (mu + 1/sigma) = v5^2, eq. 45 gives -v5^2/(4 sigma) =
    mu v1 = mu v5^2/2, so mu = -1/(2 sigma), v5 = k5/k2 = 1/(2 sigma) and g = v5/(2 sigma) = 1/(4 sigma^2).
    Linearized about it, the ratio dynamics have eigenvalues (-1 +- i sqrt 3)/(4 sigma) in tau, so the gain
    is far closer than 1e-9 to it once (t_f - t)/sigma > 200 (also after the large transient of P0 = 1e3,
    where R = sigma k_i5 / k_i2 first rises to about 2 sqrt(P0)).
    """
    sigma, duration, weights, goal = LONG_CASES[name]
    gains = mr.solve_gains(sigma, duration, goal, weights)
    far = (duration - gains.t)[:, None] / sigma > 200.0  # (N, n)
    steady = 1.0 / (4.0 * sigma**2)
    relative = np.abs(gains.position_gain / steady - 1.0)
    assert far[:, 0].any()
    assert relative[far].max() <= 1e-9
    # and not there yet near the end: the test can distinguish the transient
    near = (duration - gains.t)[:, None] / sigma < 2.0
    assert relative[near].max() > 0.1


@pytest.mark.parametrize("lag", [0.0, 0.04])
def test_banked_universal_curves_equal_the_direct_integration(monkeypatch, lag):
    """solve_gains samples cached universal curves (mvreach.core.universal); integrating the gain ODEs directly on
    the grid gives the same gains (two ways to the same answer), goal velocities included for lag 0."""
    rng = np.random.default_rng(17)
    for _ in range(4):
        n = 3
        sigma = rng.uniform(0.05, 0.5, n)
        duration = float(rng.uniform(0.2, 2.0))
        goal = rng.uniform(-1, 1, 2 * n if lag == 0.0 else n)
        weights = np.concatenate([rng.uniform(0.5, 2, n), rng.uniform(1e-3, 1, n)])
        banked = mr.solve_gains(sigma, duration, goal, weights, lag=lag)
        with monkeypatch.context() as patch:
            patch.setattr(mvreach.core.gains, "_banked_curves", lambda *args: None)
            direct = mr.solve_gains(sigma, duration, goal, weights, lag=lag)
        for name in mvreach.core.gains.TABLES:
            a, b = getattr(banked, name), getattr(direct, name)
            if b.size == 0:
                continue
            scale = np.maximum(np.abs(b).max(axis=0), 1e-300)
            tolerance = 1e-7 if name.endswith("rate") else 1e-9  # Hermite slopes are one order less accurate
            tolerance *= LAG_STEP_FACTOR**4 if lag > 0.0 else 1.0  # h^4, and the lag law's step is longer
            assert (np.abs(a - b).max(axis=0) / scale).max() < tolerance, name


@pytest.fixture
def bank_only(monkeypatch):
    """The bank path of solve_gains for every P0: the P0 table (mvreach.core.p0_table) covers no horizon."""
    monkeypatch.setattr(mvreach.core.p0_table, "TAU_END", 0.0)


def test_curves_too_long_to_bank_fall_back_to_direct_integration():
    """A velocity weight 2.5e4 times smaller than the position weight (P0 = 1e3) needs a small step: its curve
    does not settle within the bank's rows, so it is not banked, and the gains are still right."""
    gains = mr.solve_gains([0.2], 0.3, [1.0], weights=[1.0, 4e-5])
    assert mvreach.core.universal.PAPER.entry(0.04 / 4e-5) is None
    assert np.abs(gains.proposition1_residual()).max() < 1e-8


def test_a_bank_emptied_by_its_memory_cap_still_gives_the_right_gains(monkeypatch, bank_only):
    """With a cap so small that every new curve empties the bank, solve_gains falls back to direct integration
    whenever its curves went stale, and the gains stay right (the generation check of mvreach.core.gains)."""
    monkeypatch.setattr(mvreach.core.universal, "MAX_BANK_FLOATS", 1)
    monkeypatch.setattr(mvreach.core.universal, "PAPER", mvreach.core.universal.ProfileBank(lag_law=False))
    monkeypatch.setattr(mvreach.core.gains, "PAPER", mvreach.core.universal.PAPER)
    sigma = np.array([0.2, 0.3, 0.25])
    gains = mr.solve_gains(sigma, 0.8, [0.5, 1.0, -0.2])
    assert mvreach.core.universal.PAPER.generation > 0
    with monkeypatch.context() as patch:
        patch.setattr(mvreach.core.gains, "_banked_curves", lambda *args: None)
        direct = mr.solve_gains(sigma, 0.8, [0.5, 1.0, -0.2])
    np.testing.assert_allclose(gains.feedback, direct.feedback, rtol=1e-9, atol=0)


def test_gains_do_not_depend_on_what_the_bank_held_before(monkeypatch, bank_only):
    """When the bank is emptied half-way through a parameter set (memory cap), the set is banked again in the
    fresh bank: the gains are bit-identical to those of a fresh process, whatever was solved before (what makes
    dataset shards byte-identical whatever ran before them on a worker)."""
    bank = mvreach.core.universal.ProfileBank(lag_law=False)
    monkeypatch.setattr(mvreach.core.universal, "PAPER", bank)
    monkeypatch.setattr(mvreach.core.gains, "PAPER", bank)
    monkeypatch.setattr(mvreach.core.gains, "_RECENT_CURVES", Recent(256))
    first, second = np.array([0.2, 0.3, 0.25]), np.array([0.21, 0.31, 0.26])
    fresh = mr.solve_gains(first, 0.8, [0.5, 1.0, -0.2])
    # room for one parameter set and a half: the second set empties the bank while it is being banked
    monkeypatch.setattr(mvreach.core.universal, "MAX_BANK_FLOATS", int(1.5 * bank._used * bank.columns))
    mvreach.core.gains._RECENT_CURVES.clear()
    mr.solve_gains(second, 0.8, [0.5, 1.0, -0.2])
    assert bank.generation >= 1
    again = mr.solve_gains(first, 0.8, [0.5, 1.0, -0.2])
    np.testing.assert_array_equal(again.feedback, fresh.feedback)


def test_a_curve_is_banked_only_as_far_as_the_motion_needs_until_a_longer_one_asks(monkeypatch, bank_only):
    """A lag curve that settles slowly (its step shrinks with lag / sigma) is integrated only up to t_f / sigma
    for a short motion; a longer motion integrates it further. Its rows are the full curve's, bit for bit, so
    the gains do not depend on which motion came first."""
    bank = mvreach.core.universal.ProfileBank(lag_law=True)
    monkeypatch.setattr(mvreach.core.gains, "LAGGED", bank)
    monkeypatch.setattr(mvreach.core.gains, "_RECENT_CURVES", Recent(256))
    sigma, lag = np.array([0.2]), 0.05
    short = mr.solve_gains(sigma, 0.6, [1.0], lag=lag)
    rows_short = int(short.curves.rows[0])
    assert rows_short * float(short.curves.steps[0]) < 0.6 / 0.2 + 0.01  # up to t_f / sigma = 3, not to steady
    long = mr.solve_gains(sigma, 3.0, [1.0], lag=lag)
    assert long.curves.rows[0] > rows_short
    full = mvreach.core.universal.ProfileBank(lag_law=True)
    p0, c0 = mvreach.core.gains._dimensionless_weights(short.sigma, short.weights, True)
    offset, rows, _ = full.entry(float(p0[0]), float(c0[0]), float(lag / sigma[0]))  # the key solve_gains uses
    assert rows > long.curves.rows[0]  # steady much later
    np.testing.assert_array_equal(
        short.curves.array[short.curves.offsets[0, 0] : short.curves.offsets[0, 0] + rows_short],
        full.bank[offset : offset + rows_short],
    )
    again = mr.solve_gains(sigma, 0.6, [1.0], lag=lag)  # now read from the longer curve
    np.testing.assert_array_equal(again.feedback, short.feedback)


def test_the_time_grid_is_uniform_ends_at_the_duration_and_is_read_only():
    """solve_gains shares one grid between gains of the same (intervals, t_f): it must not be writable."""
    first = mr.solve_gains([0.2, 0.3], 0.7, [0.5, 1.0])
    second = mr.solve_gains([0.21, 0.31], 0.7, [0.1, -1.0])
    intervals = first.t.shape[0] - 1
    assert first.t[-1] == 0.7 and first.t[0] == 0.0
    np.testing.assert_allclose(np.diff(first.t), 0.7 / intervals, rtol=1e-12)
    if second.t.shape == first.t.shape:
        np.testing.assert_array_equal(second.t, first.t)
    with pytest.raises(ValueError, match="read-only"):
        first.t[0] = 1.0


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_remembered_settings_give_the_gains_of_checked_ones(lag):
    """Settings given as float64 arrays (a controller's) are checked once and remembered: the gains of a second call
    with them equal, to the bit, those of the same numbers given as lists (checked every call), and the copies handed
    out are the caller's own (changing one does not change the next gains)."""
    sigma, lag_array = np.array([0.2, 0.3, 0.25]), np.full(3, lag)
    weights = np.array([1.0, 2.0, 1.5, 0.1, 0.2, 0.3] + ([1e-4, 2e-4, 3e-4] if lag else []))
    goal = [0.5, 1.0, -0.2]
    mvreach.core.gains._RECENT_GAIN_SETTINGS.clear()
    mr.solve_gains(sigma, 0.8, goal, weights, lag=lag_array)
    assert len(mvreach.core.gains._RECENT_GAIN_SETTINGS) == 1
    mr.solve_gains(sigma, 0.9, goal, weights, lag=lag_array).weights[:] = 9.0  # remembered: a new duration only
    again = mr.solve_gains(sigma, 0.9, goal, weights, lag=lag_array)
    checked = mr.solve_gains(sigma.tolist(), 0.9, goal, weights.tolist(), lag=lag_array.tolist())
    for name in ("sigma", "weights", "lag", "goal", "t", "feedback", "feedback_rate", "k", "k0"):
        np.testing.assert_array_equal(getattr(again, name), getattr(checked, name), err_msg=name)


def test_remembered_settings_still_check_the_goal_and_duration():
    """Only the settings are remembered: every call checks its goal and duration, and a lag still refuses goal
    velocities."""
    sigma, lag = np.array([0.2, 0.3]), np.array([0.05, 0.05])
    mr.solve_gains(sigma, 0.8, [0.5, 1.0], lag=lag)  # remembered from here on
    with pytest.raises(ValueError, match="duration"):
        mr.solve_gains(sigma, -0.8, [0.5, 1.0], lag=lag)
    with pytest.raises(ValueError, match="goal"):
        mr.solve_gains(sigma, 0.8, [0.5, np.nan], lag=lag)
    with pytest.raises(ValueError, match="goal"):
        mr.solve_gains(sigma, 0.8, [0.5, 1.0, 0.1], lag=lag)
    with pytest.raises(ValueError, match="goal velocities need lag = 0"):
        mr.solve_gains(sigma, 0.8, [0.5, 1.0, 0.1, 0.0], lag=lag)


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_gains_do_not_change_with_the_callers_arrays_after_the_call(lag):
    """The gain tables are computed on first read: changing the sigma, goal or lag arrays given to solve_gains after
    the call (a loop that scales its sigma in place) does not change them."""
    sigma, goal, lags = np.array([0.2, 0.3]), np.array([0.5, 1.0]), np.full(2, lag)
    reference = mr.solve_gains(sigma.copy(), 0.8, goal.copy(), lag=lags.copy() if lag else 0.0)
    gains = mr.solve_gains(sigma, 0.8, goal, lag=lags if lag else 0.0)
    sigma[:], goal[:], lags[:] = 0.5, 9.0, 0.07
    for name in ("sigma", "goal", "lag", "k", "k0", "feedback", "feedback_rate"):
        np.testing.assert_array_equal(getattr(gains, name), getattr(reference, name), err_msg=name)
