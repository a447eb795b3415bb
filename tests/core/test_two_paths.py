"""The two paths of the same Riccati equation agree: gains from the banked universal curves, motions from their own
integration over the motion's nodes (docs/architecture.md, "The numerical core").

:func:`mvreach.solve_gains` (and so FeedbackLaw and ReachController) reads the curves of
:mod:`mvreach.core.universal`, integrated once to their steady state and interpolated between rows (cubic
Hermite); :func:`mvreach.rollout` (and so reach) integrates the same right-hand side (core/riccati.py) with the
same RK4 step (core/rk4.py) over t_f / sigma only, on nodes through the sample times (or every few of them at a
high rate, the samples between from quintic Hermite interpolants). Both are fourth order, with dimensionless
steps of at most ``h = motion_tau_step_of(P0)`` (twice the bank's tau_step; lag_tau_step for lagged joints, both
paths), so they must agree to ``h^4`` (1.6e-7 at the largest step, 0.02): ONE tolerance for both checks,
relative to the largest position gain and to the amplitude of the motion. Measured: 1e-9 and below.

1. The position gain g = R / (2 sigma^2) read off the motion (its samples obey qdd = -g (q - qbar) - qd / sigma
   with the motion path's own R at every sample) against ``solve_gains(...).position_gain`` on the same times.
2. The motion itself against the closed loop of FeedbackLaw (bank path) integrated by DOP853 (rtol 1e-12).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import mvreach as mr
from mvreach.core.profile import lag_tau_step, motion_tau_step_of

#: (sigma (n,), velocity over position weight, t_f [s], rate [Hz], lag [s]).
CASES = [
    ([0.2, 0.35], 0.1, 0.8, 1000.0, 0.0),
    ([0.05, 0.5, 0.15], 2.0, 1.2, 500.0, 0.0),
    ([0.1], 0.01, 0.5, 2000.0, 0.0),  # P0 = 1: a shorter step
    ([0.2, 0.3], 0.1, 0.8, 1000.0, 0.05),
]


def tolerance(sigma: np.ndarray, weights: np.ndarray, lag: float) -> float:
    """``h^4`` for the largest dimensionless RK4 step h either path may take (the method's global error)."""
    n = sigma.shape[0]
    p0 = sigma**2 * weights[:n] / weights[n : 2 * n]
    step = lag_tau_step(p0, lag / sigma) if lag > 0.0 else motion_tau_step_of(p0)
    return float(np.max(step)) ** 4


def problem(sigma: list[float], ratio: float, lag: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    s = np.array(sigma)
    n = s.shape[0]
    return s, np.linspace(-0.5, 0.4, n), np.linspace(0.8, -0.2, n), np.r_[np.ones(n), np.full(n, ratio)]


@pytest.mark.parametrize("sigma, ratio, duration, rate, lag", [case for case in CASES if case[4] == 0.0])
def test_the_motions_gains_are_the_banked_gains(sigma, ratio, duration, rate, lag):
    s, start, goal, weights = problem(sigma, ratio, lag)
    motion = mr.rollout(start, goal, duration, sigma=s, weights=weights, settle=0.0, rate=rate, aim="paper")
    intervals = round(duration * rate)
    gains = mr.solve_gains(s, duration, goal, weights, n_intervals=intervals)
    np.testing.assert_allclose(gains.t, motion.t[: intervals + 1], rtol=0, atol=1e-12 * duration)
    error = motion.q[: intervals + 1] - motion.target
    from_motion = -(motion.qdd[: intervals + 1] + motion.qd[: intervals + 1] / s) / error
    readable = np.abs(error) > 1e-3 * np.abs(start - goal)  # away from zero crossings of q - qbar
    assert readable.mean() > 0.9
    banked = gains.position_gain
    worst = float((np.abs(from_motion - banked)[readable]).max() / np.abs(banked).max())
    assert worst <= tolerance(s, weights, lag), f"position gain: motion path vs bank path {worst:.3g}"


@pytest.mark.parametrize("sigma, ratio, duration, rate, lag", CASES)
def test_the_motion_is_the_banked_laws_closed_loop(sigma, ratio, duration, rate, lag):
    s, start, goal, weights = problem(sigma, ratio, lag)
    n = s.shape[0]
    if lag > 0.0:
        weights = np.r_[weights, np.zeros(n)]
    motion = mr.rollout(start, goal, duration, sigma=s, weights=weights, settle=0.0, rate=rate, lag=lag, aim="paper")
    law = mr.FeedbackLaw(mr.solve_gains(s, duration, goal, weights, lag=lag))

    def closed_loop(t: float, x: np.ndarray) -> np.ndarray:
        q, qd, qdd = x[:n], x[n : 2 * n], x[2 * n :]
        time = min(t, duration)
        if lag > 0.0:
            return np.concatenate([qd, qdd, (law(time, q, qd, qdd=qdd) - qdd) / lag])
        return np.concatenate([qd, law(time, q, qd)])

    x0 = np.concatenate([start, np.zeros(n), np.zeros(n if lag > 0.0 else 0)])
    times = motion.t[motion.t <= duration]
    sol = solve_ivp(closed_loop, (0.0, duration), x0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=times)
    assert sol.success, sol.message
    tol = tolerance(s, weights, lag)
    amplitude = np.abs(start - goal).max()
    worst_q = float(np.abs(sol.y[:n].T - motion.q[: times.shape[0]]).max() / amplitude)
    worst_qd = float(np.abs(sol.y[n : 2 * n].T - motion.qd[: times.shape[0]]).max() / np.abs(motion.qd).max())
    assert max(worst_q, worst_qd) <= tol, f"motion path vs bank path: q {worst_q:.3g}, qd {worst_qd:.3g}"
