"""Independent references for the unit profiles: tight DOP853 solves of the ratio form in dimensionless time.

The Riccati pair R' = 2 Pn - R^2 / 2, Pn' = Pn (1 - 2 R) from R(0) = 0, Pn(0) = P0 in reverse time tau, and the
closed loop e'' = -(R / 2) e - e' forward in T = t / sigma from rest, solved by ``scipy.integrate.solve_ivp``
(never by mvreach's own integrator). Used by tests/core/test_profile.py and tests/core/test_realtime.py.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

RTOL = 1e-12


def reference_riccati(p0: float, tau_f: float):
    """Dense DOP853 solution of (R, Pn) in reverse dimensionless time tau on [0, tau_f]."""

    def rhs(_tau, y):
        r, p = y
        return [2.0 * p - 0.5 * r * r, p * (1.0 - 2.0 * r)]

    sol = solve_ivp(rhs, (0.0, tau_f), [0.0, p0], method="DOP853", rtol=RTOL, atol=1e-30, dense_output=True)
    assert sol.success, sol.message
    return sol.sol


def reference_motion(p0: float, tau_f: float, state=(1.0, 0.0)):
    """Dense solution of e'' = -(R(tau_f - T) / 2) e - e' on T in [0, tau_f], and the Riccati solution."""
    riccati = reference_riccati(p0, tau_f)

    def rhs(big_t, y):
        r = riccati(tau_f - big_t)[0]
        return [y[1], -0.5 * r * y[0] - y[1]]

    sol = solve_ivp(rhs, (0.0, tau_f), list(state), method="DOP853", rtol=RTOL, atol=1e-14, dense_output=True)
    assert sol.success, sol.message
    return sol.sol, riccati


def travelled_fraction(p0: float, tau_f: float, big_t: np.ndarray) -> np.ndarray:
    """d = 1 - e of the unit profile from rest at the times T = t / sigma, by a DOP853 solve of d'' = (R/2)(1 - d)
    - d' itself (not 1 - e), so that its relative accuracy holds for a motion that barely moves."""
    riccati = reference_riccati(p0, tau_f)

    def rhs(big_t_, y):
        r = riccati(tau_f - big_t_)[0]
        return [y[1], 0.5 * r * (1.0 - y[0]) - y[1]]

    d = solve_ivp(rhs, (0.0, tau_f), [0.0, 0.0], method="DOP853", rtol=RTOL, atol=1e-30, dense_output=True)
    assert d.success, d.message
    return d.sol(np.minimum(big_t, tau_f))[0]
