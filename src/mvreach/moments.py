"""Exact mean and covariance of the stochastic closed loop (eq. 39 under the law 44), no Monte Carlo.

Joints decouple. For joint i with error x = (e, ed) = (q_i - qbar_i, qd_i), u = -K x with
K = (g_i(t), 1 / sigma_i), and Ito noise ``sqrt(sigma_i) |u| dw``, the mean m and covariance S obey the
linear ODEs (DESIGN.md section 2)

    dm/dt = A_cl m,        dS/dt = A_cl S + S A_cl' + sigma_i K (S + m m') K' B B',

with A_cl = A - B K', A = [[0, 1], [0, 0]] and B = (0, 1)'. With a lag (docs/lag_law.md, eq. L13) the state
is x = (e, qd, qdd), K = (K_e, K_v, K_a), A = [[0, 1, 0], [0, 0, 1], [0, 0, -1/lag_i]] and
B = (0, 0, 1/lag_i)': the same equations in three states. They are integrated with DOP853 at rtol 1e-10.
The law is the paper's: aimed at ``goal`` with zero goal velocity, over the movement [0, t_f] (no settling
phase). Endpoint samples are heavy-tailed (DESIGN.md section 2): prefer these moments to sample variances.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from mvreach._checks import FloatArray, as_vector, positive_scalar, single_movement
from mvreach.gains import solve_gains
from mvreach.law import FeedbackLaw

_RTOL = 1e-10


@dataclass(frozen=True)
class Moments:
    """Mean and covariance of the state (q, qd), or (q, qd, qdd) with a lag, positions first, over time.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Times [s] from 0 to t_f.
    mean : ndarray, shape (N, 2n) or (N, 3n)
        E[(q, qd)] [rad, rad/s] (and E[qdd] [rad/s^2] last with a lag).
    cov : ndarray, shape (N, 2n, 2n) or (N, 3n, 3n)
        Covariance of the state; block-diagonal by joint, in the order of ``mean``.
    """

    t: FloatArray
    mean: FloatArray
    cov: FloatArray


def plant_matrices(lag: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Open-loop A (n, d, d) and input B (n, d) of every joint's error state, d = 2 (lag 0) or 3 (lag > 0)."""
    n = lag.shape[0]
    if not np.any(lag > 0.0):
        a = np.zeros((n, 2, 2))
        a[:, 0, 1] = 1.0
        return a, np.tile([0.0, 1.0], (n, 1))
    a = np.zeros((n, 3, 3))
    a[:, 0, 1] = a[:, 1, 2] = 1.0
    a[:, 2, 2] = -1.0 / lag
    b = np.zeros((n, 3))
    b[:, 2] = 1.0 / lag
    return a, b


def _moment_rhs(law: FeedbackLaw, sigma: FloatArray) -> Callable[[float, FloatArray], FloatArray]:
    a, b = plant_matrices(law.gains.lag)
    n, d = b.shape
    noise_input = sigma[:, None, None] * b[:, :, None] * b[:, None, :]  # sigma B B'

    def rhs(t: float, y: FloatArray) -> FloatArray:
        mean = y[: n * d].reshape(n, d)
        cov = y[n * d :].reshape(n, d, d)
        gain = law.feedback(min(t, law.gains.duration))[:, :d]  # (n, d)
        closed = a - b[:, :, None] * gain[:, None, :]
        second = cov + mean[:, :, None] * mean[:, None, :]
        second_u = np.einsum("ni,nij,nj->n", gain, second, gain)  # E[u^2]
        d_cov = closed @ cov + cov @ closed.transpose(0, 2, 1) + second_u[:, None, None] * noise_input
        return np.concatenate([np.einsum("nij,nj->ni", closed, mean).ravel(), d_cov.ravel()])

    return rhs


def state_moments(
    start: ArrayLike,
    goal: ArrayLike,
    duration: float,
    sigma: ArrayLike,
    weights: ArrayLike | None = None,
    times: ArrayLike | None = None,
    lag: ArrayLike = 0.0,
) -> Moments:
    """Exact mean and covariance of (q, qd) over the movement, starting at rest at ``start``.

    Parameters
    ----------
    start, goal : array_like, shape (n,)
        Start positions and the law's goal qbar [rad].
    duration : float
        Movement time t_f [s] > 0.
    sigma : float or array_like, shape (n,)
        Variance scale factors > 0.
    weights : array_like, shape (2n,) or, with lag > 0, (3n,), optional
        ``diag(D)``, positions first.
    times : array_like, shape (N,), optional
        Times in [0, t_f] at which to report; default 201 uniform times.
    lag : float or array_like, shape (n,)
        Lag [s] >= 0 of the smooth-onset law; with lag > 0 the state is (q, qd, qdd), starting at rest with
        zero acceleration, and the noise enters the command (docs/lag_law.md).

    Returns
    -------
    Moments
    """
    q0, qbar, t_f, s = single_movement(start, goal, duration, sigma)
    n = q0.shape[0]
    if times is None:
        t_eval = np.linspace(0.0, t_f, 201)
    else:
        t_eval = as_vector("times", times)
        if np.any(np.diff(t_eval) <= 0.0) or t_eval[0] < 0.0 or t_eval[-1] > t_f:
            raise ValueError(f"times must be increasing and lie in [0, duration] = [0, {t_f:g}] s")
    law = FeedbackLaw(solve_gains(s, t_f, qbar, weights, lag=lag))
    d = 3 if law.has_lag else 2
    mean0 = np.zeros((n, d))
    mean0[:, 0] = q0 - qbar
    y0 = np.concatenate([mean0.ravel(), np.zeros(n * d * d)])
    solution = solve_ivp(_moment_rhs(law, s), (0.0, t_f), y0, method="DOP853", t_eval=t_eval, rtol=_RTOL, atol=1e-14)
    count = t_eval.shape[0]
    means = solution.y[: n * d].reshape(n, d, count)  # joint, component, time
    covs = solution.y[n * d :].reshape(n, d, d, count)
    means[:, 0] += qbar[:, None]
    mean = means.transpose(2, 1, 0).reshape(count, d * n)  # components first, then joints
    cov = np.zeros((count, d * n, d * n))
    joints = np.arange(n)
    for i in range(d):
        for k in range(d):
            cov[:, i * n + joints, k * n + joints] = covs[:, i, k].T
    return Moments(t=t_eval, mean=mean, cov=cov)


def endpoint_moments(
    start: ArrayLike,
    goal: ArrayLike,
    duration: float,
    sigma: ArrayLike,
    weights: ArrayLike | None = None,
    lag: ArrayLike = 0.0,
) -> tuple[FloatArray, FloatArray]:
    """Exact mean (2n,) and covariance (2n, 2n) of (q, qd) at t_f, positions first ((3n,) and (3n, 3n) of
    (q, qd, qdd) with lag > 0).

    See :func:`state_moments` for the parameters.

    Examples
    --------
    >>> import mvreach as mr
    >>> mean, cov = mr.endpoint_moments([0.0], [1.0], 0.8, sigma=0.2)  # D = diag(1, 0.1)
    >>> round(float(cov[0, 0]), 4)
    0.0515
    """
    t_f = positive_scalar("duration", duration)
    moments = state_moments(start, goal, t_f, sigma, weights, times=[0.0, t_f], lag=lag)
    return moments.mean[-1], moments.cov[-1]
