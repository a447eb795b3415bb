"""Independent references for the lag law (docs/lag_law.md) that stay accurate where lag >> sigma.

mvreach integrates the normalised Q = P / P33 (eq. L10) and puts it back on the invariant of eq. L12 after
every step. These helpers use neither: they integrate a square root of the raw dimensional P of eq. L6 with
``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-13), backward from the terminal cost of eq. L4.

Why a square root. The raw (L6) solved directly (tests/core/test_lag_law.py) is exact in principle, but for
lag / sigma > 4 its solution sits near a saddle: the direction that changes det P grows at up to
(1/2 - 2 sigma / lag) / sigma in reverse time, so its own rounding grows by exp(23) at lag / sigma = 50,
t_f / sigma = 50 and it is off by 0.7 at t_f / sigma = 150. A factor P = L L' with L lower triangular, pivots in
the order (e, v, alpha), keeps that direction in one number: det P = (L11 L22 L33)^2, and

    dL/dt_rev = L Phi(X),   X = L^{-1} (dP/dt_rev) L^{-T} = N + N' - w w' / (sigma |w|^2),   N = L^{-1} A' L,
    w = L'B,

where Phi takes the strict lower triangle of X and half its diagonal. The third column of A'L is
(0, 0, -L33 / lag), so N_13 = N_23 = 0, N_33 = -1 / lag and

    dL33/dt_rev = L33 (-1 / lag - w3^2 / (2 sigma |w|^2)),

relative to L33 itself: the small pivot (sqrt(c) at t_f, 0 for c = 0) keeps its relative accuracy however small
it is. Row 3 needs only L33 N_3j = (A'L)_3j - L31 N_1j - L32 N_2j, so nothing is divided by L33 and c = 0 (P of
rank 2) needs no special case. L11^2 = P11 and L22^2 = det P[:2, :2] / P11 stay positive: P's null direction
(for c = 0) always has an acceleration component. Checked against the raw (L6) where that one is reliable, and
at lag / sigma = 50, t_f / sigma = 150 against mpmath's Taylor solver at 60 digits (2.6e-12 in Q13, Q23 with
c = 1e-9 sigma^4, where a 3 x 3 square root without the triangular structure is off by 9e-2: it cannot hold a
det P that small against its large entries).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

REF_RTOL = 1e-13


def plant(lag):
    """A (3, 3) and B (3,) of eq. L2 for one joint."""
    return np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / lag]]), np.array([0.0, 0.0, 1.0 / lag])


def triangular_riccati(sigma, lag, duration, a, b, c, rtol=REF_RTOL):
    """P(t) of eq. L6 for one joint from its triangular square root (module docstring): a callable of times t
    (K,) [s] in [0, duration] returning P (3, 3, K)."""
    big_a, _ = plant(lag)
    # L decays like exp(-(t_f - t) / (4 sigma)) (P33 like exp(-tau / 2) at the rank-2 fixed point): integrate
    # L exp(kappa t_rev), which stays within a few decades of 1, so that a fixed atol is negligible throughout
    kappa = 0.25 / sigma
    start = np.array([np.sqrt(a), 0.0, np.sqrt(b), 0.0, np.sqrt(b) * lag, np.sqrt(c)])  # L11 L21 L22 L31 L32 L33

    def rhs(_t_rev, y):
        l11, l21, l22, l31, l32, l33 = y
        factor = np.array([[l11, 0.0, 0.0], [l21, l22, 0.0], [l31, l32, l33]])
        al = big_a.T @ factor
        n1 = al[0] / l11  # rows 1 and 2 of N = L^{-1} A'L
        n2 = (al[1] - l21 * n1) / l22
        l33_n3 = al[2] - l31 * n1 - l32 * n2  # L33 times row 3 of N
        row = factor[2]  # w = L'B = row / lag, so w w' / (sigma |w|^2) = row row' / (sigma P33)
        r = np.outer(row, row) / (sigma * (row @ row))
        phi11, phi21, phi22 = n1[0] - 0.5 * r[0, 0], n2[0] + n1[1] - r[1, 0], n2[1] - 0.5 * r[1, 1]
        l33_phi31, l33_phi32 = l33_n3[0] - l33 * r[2, 0], l33_n3[1] - l33 * r[2, 1]
        phi33 = -1.0 / lag - 0.5 * r[2, 2]
        d = np.array([l11 * phi11, l21 * phi11 + l22 * phi21, l22 * phi22, l31 * phi11 + l32 * phi21 + l33_phi31,
                      l32 * phi22 + l33_phi32, l33 * phi33])  # fmt: skip
        return d + kappa * y

    solution = solve_ivp(rhs, (0.0, duration), start, method="DOP853", rtol=rtol, atol=1e-22, dense_output=True)
    assert solution.success, solution.message

    def p_of(t):
        t_rev = duration - np.asarray(t, dtype=float)
        l11, l21, l22, l31, l32, l33 = solution.sol(t_rev) * np.exp(-kappa * t_rev)
        zero = np.zeros_like(l11)
        factor = np.array([[l11, zero, zero], [l21, l22, zero], [l31, l32, l33]])
        return np.einsum("ikn,jkn->ijn", factor, factor)

    return p_of


def rank2_riccati(sigma, lag, duration, a, b, rtol=REF_RTOL):
    """P(t) of eq. L6 with c = 0 from a (3, 2) square root P = Z Z', dZ/dt_rev = A'Z - Z w w' / (2 sigma |w|^2)
    with w = Z'B (then dZ Z' + Z dZ' is the right side of L6): rank 2 by construction, a second derivation
    to check :func:`triangular_riccati` against."""
    big_a, big_b = plant(lag)
    start = np.array([[np.sqrt(a), 0.0], [0.0, np.sqrt(b)], [0.0, np.sqrt(b) * lag]])  # P_f = Z Z' (eq. L4)

    def rhs(_t_rev, y):
        z = y.reshape(3, 2)
        w = z.T @ big_b
        return (big_a.T @ z - np.outer(z @ w, w) / (2.0 * sigma * (w @ w))).ravel()

    solution = solve_ivp(rhs, (0.0, duration), start.ravel(), method="DOP853", rtol=rtol, atol=1e-300,
                         first_step=1e-6 * sigma, dense_output=True)  # fmt: skip
    assert solution.success, solution.message

    def p_of(t):
        z = solution.sol(duration - np.asarray(t, dtype=float)).reshape(3, 2, -1)
        return np.einsum("ikn,jkn->ijn", z, z)

    return p_of


def lag_feedback(p_of, sigma, lag, t):
    """(K_e, K_v) (K, 2) of u = -B'P x / (sigma B'PB) = -(lag / sigma) P[2] x / P33 (eq. L8) at times t (K,)."""
    p = p_of(np.asarray(t, dtype=float))
    return np.stack([lag * p[2, 0] / (sigma * p[2, 2]), lag * p[2, 1] / (sigma * p[2, 2])], axis=-1)


def lag_closed_loop(start, goal, duration, sigma, lag, gains_of, times):
    """Forward DOP853 of q' = qd, qd' = qdd, qdd' = (u - qdd) / lag with u = -K_e e - K_v qd - (lag / sigma) qdd
    for joints (n,) from rest; ``gains_of[j](t)`` gives joint j's (K_e, K_v) at a time t. Returns q, qd, qdd
    (len(times), n)."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    n, sigma, lag = start.shape[0], np.broadcast_to(sigma, start.shape), np.broadcast_to(lag, start.shape)

    def rhs(t, y):
        e, v, acc = y.reshape(3, n)
        gain = np.array([gains_of[j](t) for j in range(n)])
        u = -(gain[:, 0] * e + gain[:, 1] * v + (lag / sigma) * acc)
        return np.concatenate([v, acc, (u - acc) / lag])

    y0 = np.concatenate([start - goal, np.zeros(2 * n)])
    solution = solve_ivp(rhs, (0.0, duration), y0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=times)
    assert solution.success, solution.message
    e, v, acc = solution.y.reshape(3, n, -1)
    return e.T + goal, v.T, acc.T


def raw_riccati(sigma, lag, duration, a, b, c, rtol=REF_RTOL):
    """P(t) of eq. L6 solved directly (as tests/core/test_lag_law.py does): reliable for lag / sigma below about 4,
    or over short horizons (module docstring); here to check :func:`triangular_riccati` where it is."""
    big_a, big_b = plant(lag)

    def rhs(_t, y):
        p = y.reshape(3, 3)
        pb = p @ big_b
        return -(big_a.T @ p + p @ big_a - np.outer(pb, pb) / (sigma * big_b @ pb)).ravel()

    terminal = np.array([[a, 0.0, 0.0], [0.0, b, b * lag], [0.0, b * lag, b * lag**2 + c]])  # eq. L4
    solution = solve_ivp(rhs, (duration, 0.0), terminal.ravel(), method="DOP853", rtol=rtol, atol=1e-30,
                         dense_output=True)  # fmt: skip
    assert solution.success, solution.message
    return lambda t: solution.sol(np.asarray(t, dtype=float)).reshape(3, 3, -1)


def travelled_fraction(sigma, p0, c0, lag, duration, times):
    """d = 1 - e of the lag law's unit motion from rest (e = 1, at rest, zero acceleration) at ``times`` (K,) [s],
    with the dimensionless weights P0 and C0 (a = 1, b = sigma^2 / P0, c = C0 sigma^4): the raw Riccati (L6) by
    :func:`raw_riccati` (short horizons here) and its gains (:func:`lag_feedback`), then the closed loop of
    :func:`lag_closed_loop` in d itself, not 1 - e, so that its relative accuracy holds for a motion that barely
    moves."""
    p_of = raw_riccati(sigma, lag, duration, 1.0, sigma**2 / p0, c0 * sigma**4)

    def loop(t, y):  # y = (d, qd, qdd), e = 1 - d: the closed loop of lag_closed_loop, in d
        gain_e, gain_v = lag_feedback(p_of, sigma, lag, [t])[0]
        u = -(gain_e * (1.0 - y[0]) + gain_v * y[1] + (lag / sigma) * y[2])
        return [-y[1], y[2], (u - y[2]) / lag]

    solution = solve_ivp(loop, (0.0, duration), [0.0, 0.0, 0.0], method="DOP853", rtol=REF_RTOL, atol=1e-30,
                         t_eval=times)  # fmt: skip
    assert solution.success, solution.message
    return solution.y[0]
