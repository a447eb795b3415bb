"""The right-hand sides of the core's ODEs, compiled with numba: the Riccati systems and the closed loops they
drive, each written once (docs/method.md, docs/lag_law.md).

All take ``(y, at, args)`` and return the derivative as a tuple (the form :func:`mvreach.core.rk4.rk4_step`
takes); ``y`` may be a tuple or an array row. Time runs in reverse dimensionless time tau = (t_f - t) / sigma
for the Riccati systems, in forward dimensionless time T = t / sigma for the motions.

The paper's law (:mod:`mvreach.core.profile` has the derivation): R = sigma k_i5 / k_i2 and
Pn = sigma^2 (k_i1 k_i2 - k_i5^2 / 4) / k_i2^2 obey

    R' = 2 Pn - R^2 / 2,     Pn' = Pn (1 - 2 R),     R(0) = 0,  Pn(0) = P0 = sigma^2 a / b,

and the error e = q - qbar of the noise-free motion e'' = -(R / 2) e - e'.

The smooth-onset (lagged) law, docs/lag_law.md. Per joint, dimensionless state x = (e, s qd, s^2 qdd) in
forward time T = t / s, lag L = lag / s; the Riccati matrix P of V = a x' P x, normalised as Q = P / P33
(the equation is homogeneous of degree one in P, eq. L9), obeys in reverse time tau (eq. L10)

    Q11' = -Q13^2 - g Q11          Q12' = Q11 - Q13 Q23 - g Q12     Q13' = Q12 - Q13 (1 + 1/L) - g Q13
    Q22' = 2 Q12 - Q23^2 - g Q22   Q23' = Q13 + Q22 - Q23 (1 + 1/L) - g Q23
    (log P33)' = g = 2 Q23 - 2/L - 1

from P(0) = [[1, 0, 0], [0, 1/P0, L/P0], [0, L/P0, L^2/P0 + C0]] (eq. L11: terminal cost on the position, on the
velocity the joint keeps once the lag has passed, qd + lag qdd, and C0 = c / (a s^4) >= 0 on the acceleration
itself). The law is u s^2 = -L (Q13 e + Q23 x2 + x3) (eq. L8), so x3' = -Q13 e - Q23 x2 - (1 + 1/L) x3.
Every integrator of (L10) puts the states back on the invariant of eq. L12 after each step
(:func:`lag_on_invariant`): for L > 4 the system is unstable off it.
"""

from __future__ import annotations

import math

import numba as nb

#: Number of states of the normalised lag Riccati system: Q11, Q12, Q13, Q22, Q23 and log P33.
LAG_STATES = 6


@nb.njit(cache=True, inline="always")
def riccati_rhs(y, _tau, _args):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(R, Pn)' of the paper's law in reverse dimensionless time."""
    r, p = y[0], y[1]
    return 2.0 * p - 0.5 * r * r, p * (1.0 - 2.0 * r)


@nb.njit(cache=True, inline="always")
def paper_rhs(y, tau, _args):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The eight states of the paper's bank (:mod:`mvreach.core.universal`): (R, Pn) of :func:`riccati_rhs`,
    L + tau/2 (k_i2 = b exp(L)), the goal-velocity parts M, W, and the integrands exp(L) (R R, R M, M M)."""
    dr, dp = riccati_rhs(y, tau, _args)
    r, log_k2, m_v, w_v = y[0], y[2] - 0.5 * tau, y[3], y[4]
    decay = math.exp(log_k2)
    return (dr, dp, r - 0.5, w_v - m_v * r, w_v * (1.0 - r) - 0.5 * m_v * r, decay * r * r, decay * r * m_v,
            decay * m_v * m_v)  # fmt: skip


@nb.njit(cache=True, inline="always")
def lag_rhs(y, _tau, inv_lag):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(Q11, Q12, Q13, Q22, Q23, log P33)' of the lag law (eq. L10); ``inv_lag = s / lag``."""
    q11, q12, q13, q22, q23 = y[0], y[1], y[2], y[3], y[4]
    g = 2.0 * q23 - 2.0 * inv_lag - 1.0  # (dP33/dtau) / P33
    relax = 1.0 + inv_lag
    return (-q13 * q13 - g * q11, q11 - q13 * q23 - g * q12, q12 - relax * q13 - g * q13,
            2.0 * q12 - q23 * q23 - g * q22, q13 + q22 - relax * q23 - g * q23, g)  # fmt: skip


@nb.njit(cache=True, inline="always")
def motion_rhs(y, r, _args):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(e, e')' of the paper's law in forward dimensionless time, with R at the stage."""
    return y[1], -0.5 * r * y[0] - y[1]


@nb.njit(cache=True, inline="always")
def lag_motion_rhs(y, gains, relax):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(e, e', e'')' of the lag law in forward dimensionless time; ``gains`` = (Q13, Q23) at the stage,
    ``relax = 1 + s / lag``."""
    return y[1], y[2], -gains[0] * y[0] - gains[1] * y[1] - relax * y[2]


@nb.njit(cache=True, inline="always")
def lag_terminal(p0, c0, inv_lag):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The normalised states (Q, log P33) at t_f (eq. L11), a tuple of :data:`LAG_STATES`."""
    lag_n = 1.0 / inv_lag
    p33 = lag_n * lag_n / p0 + c0
    return 1.0 / p33, 0.0, 0.0, 1.0 / (p0 * p33), lag_n / (p0 * p33), math.log(p33)


@nb.njit(cache=True, inline="always")
def lag_on_invariant(y, tau, log_det0, inv_lag):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The lag states ``y`` at ``tau`` moved onto the invariant det P = a b c exp(-(1/s + 2/lag)(t_f - t)) (eq. L12).

    In normalised units det P(0) = C0 / P0 (``log_det0`` = ln(C0 / P0), -inf for C0 = 0: P has rank 2), so
    det Q = det P / P33^3 must equal ``exp(log_det0 - (1 + 2/L) tau - 3 log P33)``. The normalised system (L10)
    does not keep it by itself: for L > 4 its direction off the invariant grows at up to 1/2 - 2/L per unit
    tau (at the rank-2 fixed point, docs/lag_law.md section 5), so the integrator's truncation and rounding
    errors would grow with it. One Newton step along the gradient of det Q over (Q11, Q12, Q13, Q22, Q23) (the
    cofactors; Q33 = 1) puts it back: the residual it leaves is of the order of the square of the error it
    removes. ``y`` is unchanged where the gradient vanishes or the step is not finite."""
    q11, q12, q13, q22, q23 = y[0], y[1], y[2], y[3], y[4]
    c11, c22 = q22 - q23 * q23, q11 - q13 * q13  # cofactors of the symmetric Q with Q33 = 1
    c12, c13, c23 = q13 * q23 - q12, q12 * q23 - q22 * q13, q12 * q13 - q11 * q23
    det = q11 * c11 + q12 * c12 + q13 * c13
    target = math.exp(log_det0 - (1.0 + 2.0 * inv_lag) * tau - 3.0 * y[5])  # 0 for log_det0 = -inf
    norm = c11 * c11 + c22 * c22 + 4.0 * (c12 * c12 + c13 * c13 + c23 * c23)
    k = (target - det) / norm if norm > 0.0 else math.nan
    if not math.isfinite(k):
        return y[0], y[1], y[2], y[3], y[4], y[5]
    return q11 + k * c11, q12 + 2.0 * k * c12, q13 + 2.0 * k * c13, q22 + k * c22, q23 + 2.0 * k * c23, y[5]


#: lag / sigma above which the integrators keep the lag states on their invariant (:func:`lag_on_invariant`): the
#: direction off it grows for L > 4 (at up to 1/2 - 2/L per unit tau) and decays below (at 2/L - 1/2, 1/6 or
#: more for L < 3, where the projection would only cost time: the old, unprojected integration was accurate there).
INVARIANT_LAG_RATIO = 3.0


@nb.njit(cache=True, inline="always")
def lag_kept_on_invariant(inv_lag):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """True where lag / sigma = 1 / ``inv_lag`` exceeds :data:`INVARIANT_LAG_RATIO`: the states are projected."""
    return inv_lag * INVARIANT_LAG_RATIO < 1.0


@nb.njit(cache=True, inline="always")
def lag_projected(y, tau, log_det0, inv_lag):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """What every integrator of (L10) does after an RK4 step: ``y`` put on the invariant (:func:`lag_on_invariant`)
    where lag / sigma needs it (:func:`lag_kept_on_invariant`), else ``y`` as it is."""
    if lag_kept_on_invariant(inv_lag):
        return lag_on_invariant(y, tau, log_det0, inv_lag)
    return y


@nb.njit(cache=True, inline="always")
def lag_log_det0(p0, c0):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """ln(C0 / P0), the log of det P at t_f in normalised units (eq. L12), -inf for C0 = 0: what
    :func:`lag_on_invariant` takes."""
    return math.log(c0 / p0) if c0 > 0.0 else -math.inf


@nb.njit(cache=True, inline="always")
def lag_breaks_down(y):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """True when the normalised lag states (Q11, ..., log P33) are no longer finite with Q11, Q22 > 0.

    A safeguard: callers refuse such motions. Without :func:`lag_on_invariant` the computed Q left the
    positive semidefinite cone for lag / sigma of 5 and more beyond tau of about 10-250 and then blew up; with
    it no case is known that gets here (docs/lag_law.md, section 10)."""
    for c in range(len(y)):
        if not math.isfinite(y[c]):
            return True
    return y[0] <= 0.0 or y[3] <= 0.0
