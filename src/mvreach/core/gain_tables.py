"""Every array of :class:`mvreach.Gains` from the banked universal curves (:mod:`mvreach.core.universal`), in one
compiled pass: the fast path of :func:`mvreach.solve_gains` (about ten microseconds for seven joints once the
curves are banked). The formulas are those of :mod:`mvreach.core.gains` (paper: eqs. 22, 50, 53-54; lag law:
eqs. L5, L8 of docs/lag_law.md); tests/core/test_gains.py checks both paths against the same references.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from mvreach.core.universal import sample


@nb.njit(cache=True, inline="always")
def law_gains(lag_law, states, s, lag, target_velocity):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(K_e [1/s^2], K_v [1/s], K_a, f [rad/s^2]) of the law (eq. 44, or eq. L8 with a lag) from a curve's states
    at one tau, for a joint with variance scale ``s``, ``lag`` [s] and goal velocity [rad/s]."""
    if lag_law:
        lag_n = lag / s
        return lag_n * states[2] / (s * s), lag_n * states[4] / s, lag_n, 0.0
    return states[0] / (2.0 * s * s), 1.0 / s, 0.0, 0.5 * states[3] * target_velocity / s


@nb.njit(cache=True)
def fill_paper(bank, offsets, weights, counts, rows, steps, t, s, a, b, target, target_velocity, k, k0, ratios, feedback, rates, ff):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover  # fmt: skip
    """Paper's law: ``k`` (N, n, 5), ``k0`` (N,), ``ratios`` (5, N, n) = R, Pn, log k2, M, W, ``feedback`` and
    ``rates`` (N, n, 3), ``ff`` (2, N, n) = feedforward and its rate."""
    n_nodes, n_joints = t.shape[0], s.shape[0]
    t_f = t[n_nodes - 1]
    out, scratch = np.empty((2, bank.shape[1])), np.empty((2, bank.shape[1]))
    k0[:] = 0.0
    for j in range(n_joints):
        sj, bj, qj, vj = s[j], b[j], target[j], target_velocity[j]
        for i in range(n_nodes):
            tau = (t_f - t[i]) / sj
            sample(False, bank, offsets[j], weights[j], counts[j], rows[j], steps[j], tau, out, scratch)
            r, p, log_l, m, w = out[0, 0], out[0, 1], out[0, 2] - 0.5 * tau, out[0, 3], out[0, 4]
            k2 = bj * math.exp(log_l)
            k5 = k2 * r / sj
            k1 = k2 * (p + 0.25 * r * r) / (sj * sj)
            k[i, j, 0] = k1
            k[i, j, 1] = k2
            k[i, j, 2] = -2.0 * k1 * qj + k2 * w * vj / sj
            k[i, j, 3] = -k5 * qj + k2 * m * vj
            k[i, j, 4] = k5
            # eq. 50 from the banked integrals of exp(L) R R, exp(L) R M, exp(L) M M
            quad = qj * qj / (sj * sj) * out[0, 5] - 2.0 * qj * vj / sj * out[0, 6] + vj * vj * out[0, 7]
            k0[i] += a[j] * qj * qj + bj * vj * vj - 0.25 * bj * quad
            ratios[0, i, j], ratios[1, i, j], ratios[2, i, j] = r, p, log_l + math.log(bj)
            ratios[3, i, j], ratios[4, i, j] = m, w
            feedback[i, j, 0], feedback[i, j, 1], feedback[i, j, 2], ff[0, i, j] = law_gains(False, out[0], sj, 0.0, vj)
            rates[i, j, 0] = -out[1, 0] / (2.0 * sj**3)  # d/dt = -(1/s) d/dtau
            rates[i, j, 1] = 0.0
            rates[i, j, 2] = 0.0
            ff[1, i, j] = -0.5 * out[1, 3] * vj / (sj * sj)


@nb.njit(cache=True)
def fill_lagged(bank, offsets, weights, counts, rows, steps, t, s, a, lag, target, k, k0, riccati, feedback, rates, log_k2):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover  # fmt: skip
    """Lag law: ``k`` (N, n, 6) (eq. L5), ``k0`` (N,), ``riccati`` (N, n, 6), ``feedback`` and ``rates``
    (N, n, 3) (eq. L8), ``log_k2`` (N, n)."""
    n_nodes, n_joints = t.shape[0], s.shape[0]
    t_f = t[n_nodes - 1]
    out, scratch = np.empty((2, bank.shape[1])), np.empty((2, bank.shape[1]))
    k0[:] = 0.0
    for j in range(n_joints):
        sj = s[j]
        lag_n = lag[j] / sj
        for i in range(n_nodes):
            tau = (t_f - t[i]) / sj
            sample(True, bank, offsets[j], weights[j], counts[j], rows[j], steps[j], tau, out, scratch)
            q11, q12, q13, q22, q23, log_p33 = out[0, 0], out[0, 1], out[0, 2], out[0, 3], out[0, 4], out[0, 5]
            for c in range(6):
                riccati[i, j, c] = out[0, c]
            scale = a[j] * math.exp(log_p33)
            k[i, j, 0] = scale * q11
            k[i, j, 1] = scale * q22 * sj * sj
            k[i, j, 2] = scale * sj**4
            k[i, j, 3] = scale * 2.0 * q12 * sj
            k[i, j, 4] = scale * 2.0 * q13 * sj * sj
            k[i, j, 5] = scale * 2.0 * q23 * sj**3
            k0[i] += k[i, j, 0] * target[j] * target[j]
            log_k2[i, j] = log_p33 + math.log(a[j] * q22 * sj * sj)
            feedback[i, j, 0], feedback[i, j, 1], feedback[i, j, 2], _ = law_gains(True, out[0], sj, lag[j], 0.0)
            rates[i, j, 0] = -lag_n * out[1, 2] / sj**3
            rates[i, j, 1] = -lag_n * out[1, 4] / (sj * sj)
            rates[i, j, 2] = 0.0
