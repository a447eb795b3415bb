"""Exact mean and covariance of the stochastic closed loop (eq. 39 under the law 44), no Monte Carlo.

Joints decouple. For joint i with error x = (e, ed) = (q_i - qbar_i, qd_i), u = -K x with
K = (g_i(t), 1 / sigma_i), and Ito noise ``sqrt(sigma_i) |u| dw``, the mean m and covariance S obey the
linear ODEs (docs/method.md)

    dm/dt = A_cl m,        dS/dt = A_cl S + S A_cl' + sigma_i K (S + m m') K' B B',

with A_cl = A - B K', A = [[0, 1], [0, 0]] and B = (0, 1)'. With a lag (docs/lag_law.md, eq. L13) the state
is x = (e, qd, qdd), K = (K_e, K_v, K_a), A = [[0, 1, 0], [0, 0, 1], [0, 0, -1/lag_i]] and
B = (0, 0, 1/lag_i)': the same equations in three states. The law is the paper's: aimed at ``goal`` with zero
goal velocity, over the movement [0, t_f] (no settling phase). Endpoint samples are heavy-tailed
(docs/method.md): prefer these moments to sample variances.

Numerics. The equations are homogeneous in the amplitude A_i = q_i(0) - qbar_i: m = A_i m1 and S = A_i^2 S1,
with (m1, S1) the moments of a unit amplitude. They are integrated for A_i = 1, in the dimensionless time
tau = t / t_f and state (e, qd t_f[, qdd t_f^2]), and scaled back; so the tolerances (rtol 1e-10, atol 1e-14)
are relative to the amplitude and do not depend on the units of time (t_f = 1e-50 s with sigma = 1e-51 s
gives the moments of t_f = 10 s with sigma = 1 s, up to the scaling), and amplitudes whose squares overflow
(|A_i| > :data:`MAX_AMPLITUDE`) are refused up front. The closed loop is stiff for t_f / sigma >> 1 (rates up
to about 1/sigma, or 1/lag + 1/sigma): LSODA switches to BDF there (1,100 evaluations and 0.06 s at
t_f / sigma = 1e4, where the explicit DOP853 needed 20,000 and 1.4 s). The integrated covariances are exact only to
those tolerances: each joint's block is symmetrised and its negative eigenvalues (rounding: at most 1e-8 of
the block's largest eigenvalue plus 1e-12, in the dimensionless units) are set to 0, so that every
covariance returned is positive semidefinite and its variances are >= 0. A larger negative eigenvalue, a
failed or overflowing integration, or non-finite gains raise a ValueError naming the movement.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from mvreach._checks import FloatArray, as_vector, positive_scalar, single_movement
from mvreach.core.gains import Gains, solve_gains
from mvreach.core.law import FeedbackLaw

_RTOL = 1e-10
_ATOL = 1e-14
#: Largest amplitude |start - goal| [rad] accepted: its square, the scale of the second moments, must be finite.
MAX_AMPLITUDE = 1e154
#: Negative eigenvalues of a covariance block larger than this fraction of its largest one plus _CLIP_ABSOLUTE
#: (in the dimensionless units of the integration: amplitude 1, time t_f) are an integration failure.
_CLIP_RELATIVE = 1e-8
_CLIP_ABSOLUTE = 1e-12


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
    """Right-hand side of the moment equations in the dimensionless time tau = t / t_f and state
    (e, qd t_f[, qdd t_f^2]) (module docstring), for a unit amplitude."""
    a, b = plant_matrices(law.gains.lag)
    n, d = b.shape
    t_f = law.gains.duration
    powers = t_f ** np.arange(d)  # D = diag(1, t_f[, t_f^2])
    a_hat = t_f * a * (powers[:, None] / powers[None, :])  # t_f D A D^-1
    b_hat = b * powers / t_f  # D B / t_f
    gain_scale = t_f**2 / powers  # K_hat = t_f^2 K D^-1 = (K_e t_f^2, K_v t_f[, K_a])
    noise_input = (sigma / t_f)[:, None, None] * b_hat[:, :, None] * b_hat[:, None, :]

    def rhs(tau: float, y: FloatArray) -> FloatArray:
        mean = y[: n * d].reshape(n, d)
        cov = y[n * d :].reshape(n, d, d)
        gain = law.feedback(min(tau * t_f, t_f))[:, :d] * gain_scale  # (n, d)
        closed = a_hat - b_hat[:, :, None] * gain[:, None, :]
        second = cov + mean[:, :, None] * mean[:, None, :]
        second_u = np.einsum("ni,nij,nj->n", gain, second, gain)  # E[u^2] t_f^4
        d_cov = closed @ cov + cov @ closed.transpose(0, 2, 1) + second_u[:, None, None] * noise_input
        derivative = np.concatenate([np.einsum("nij,nj->ni", closed, mean).ravel(), d_cov.ravel()])
        if not np.isfinite(derivative).all():  # LSODA would retry smaller steps for ever
            raise _Overflow
        return derivative

    return rhs


class _Overflow(ArithmeticError):
    """The moment equations' right-hand side overflowed (gains too large for float64)."""


def _largest_gain(law: FeedbackLaw) -> float:
    return float(np.abs(law.gains.feedback).max())


def check_finite_gains(gains: Gains) -> None:
    """ValueError naming the movement if a gain of ``gains`` (K_e, K_v, K_a on its grid) is not finite."""
    if not np.isfinite(gains.feedback).all():
        raise ValueError(
            f"the gains of the law are not finite for sigma = {gains.sigma}, duration = {gains.duration:g} s, "
            f"lag = {gains.lag} s: neither the moments nor sample paths of this movement can be computed"
        )


def positive_semidefinite(cov: FloatArray) -> FloatArray:
    """Covariance blocks (..., d, d) in the dimensionless units of the integration (module docstring),
    symmetrised, with negative eigenvalues set to 0.

    Blocks that are already positive semidefinite are only symmetrised; the others are rebuilt from their
    clipped eigen-decomposition, whose diagonal (the variances) is >= 0 in floating point. A negative eigenvalue
    below ``-(1e-8 x largest eigenvalue + 1e-12)`` is not rounding: ValueError.
    """
    sym = 0.5 * (cov + np.swapaxes(cov, -1, -2))
    eigenvalues = np.linalg.eigvalsh(sym)
    lowest, highest = eigenvalues[..., 0], eigenvalues[..., -1]
    diagonal = np.diagonal(sym, axis1=-2, axis2=-1).min(axis=-1)
    if np.any(lowest < -(_CLIP_RELATIVE * np.maximum(highest, 0.0) + _CLIP_ABSOLUTE)):
        raise ValueError(
            f"the integrated covariance has an eigenvalue of {lowest.min():.3g} (largest {highest.max():.3g}, "
            "dimensionless): the moment equations were not integrated accurately"
        )
    negative = (lowest < 0.0) | (diagonal < 0.0)
    if negative.any():
        values, vectors = np.linalg.eigh(sym[negative])
        rebuilt = (vectors * np.maximum(values, 0.0)[..., None, :]) @ np.swapaxes(vectors, -1, -2)
        sym[negative] = 0.5 * (rebuilt + np.swapaxes(rebuilt, -1, -2))
    return sym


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
        Start positions and the law's target q-bar [rad] (the posture the law drives toward, as the paper aims it;
        no landing correction).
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
    q0, target, t_f, s = single_movement(start, goal, duration, sigma)
    n = q0.shape[0]
    if times is None:
        t_eval = np.linspace(0.0, t_f, 201)
    else:
        t_eval = as_vector("times", times)
        if np.any(np.diff(t_eval) <= 0.0) or t_eval[0] < 0.0 or t_eval[-1] > t_f:
            raise ValueError(f"times must be increasing and lie in [0, duration] = [0, {t_f:g}] s")
    amplitude = q0 - target
    if np.any(np.abs(amplitude) > MAX_AMPLITUDE):
        raise ValueError(
            f"start - goal must be at most {MAX_AMPLITUDE:g} rad in magnitude for every joint (its square, the "
            f"scale of the second moments, must be a finite float), got {amplitude}"
        )
    law = FeedbackLaw(solve_gains(s, t_f, target, weights, lag=lag))
    check_finite_gains(law.gains)
    d = 3 if law.has_lag else 2
    mean0 = np.zeros((n, d))
    mean0[:, 0] = 1.0  # unit amplitude, scaled below
    y0 = np.concatenate([mean0.ravel(), np.zeros(n * d * d)])
    rhs = _moment_rhs(law, s)
    failure = f"the moment equations could not be integrated for start = {q0}, goal = {target}, "
    failure += f"duration = {t_f:g} s, "
    failure += f"sigma = {s}, lag = {law.gains.lag}"
    with np.errstate(over="ignore", invalid="ignore"):
        try:
            solution = solve_ivp(rhs, (0.0, 1.0), y0, method="LSODA", t_eval=t_eval / t_f, rtol=_RTOL, atol=_ATOL)
        except _Overflow:
            raise ValueError(
                f"{failure} (their rates overflow float64: gains up to {_largest_gain(law):.3g})"
            ) from None
    if not solution.success or solution.y.shape[1] != t_eval.shape[0] or not np.isfinite(solution.y).all():
        raise ValueError(f"{failure} ({solution.message})")
    count = t_eval.shape[0]
    powers = t_f ** np.arange(d)  # back from (e, qd t_f[, qdd t_f^2]) and the unit amplitude
    unit_covs = positive_semidefinite(solution.y[n * d :].reshape(n, d, d, count).transpose(3, 0, 1, 2))
    with np.errstate(over="ignore", invalid="ignore"):
        means = solution.y[: n * d].reshape(n, d, count) * amplitude[:, None, None] / powers[:, None]
        covs = unit_covs * (amplitude**2)[:, None, None] / (powers[:, None] * powers[None, :])
    if not np.isfinite(covs).all() or not np.isfinite(means).all():
        raise ValueError(
            f"the second moments overflow float64 for start - goal = {amplitude} rad, duration = {t_f:g} s and "
            f"sigma = {s} (the variances scale like the amplitude squared, those of qd and qdd also with the "
            "gains): scale the movement down"
        )
    means[:, 0] += target[:, None]
    mean = means.transpose(2, 1, 0).reshape(count, d * n)  # components first, then joints
    cov = np.zeros((count, d * n, d * n))
    joints = np.arange(n)
    for i in range(d):
        for k in range(d):
            cov[:, i * n + joints, k * n + joints] = covs[:, :, i, k]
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
