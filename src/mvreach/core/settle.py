"""The post-movement settling phase (the paper's eqs. 57-58, in a well-defined reading).

The paper switches at t_f to a finite-time law that brings the joint velocity smoothly to zero, with its
parameters "determined from the acceleration and velocity at the final time". Read literally,
``qd = tanh(a (t - t_f)) + b`` reaches zero only when ``|qd(t_f)| < 1`` in whatever units. mvreach keeps the
intent (velocity and acceleration continuous at t_f, velocity driven to zero in a fixed finite time T_s,
no reversal of direction) with a law that is *linear* in the state at t_f. With ``x = (t - t_f) / T_s``,
``v0 = qd(t_f)`` and ``a0 = qdd(t_f)`` the velocity is

    qd = (v0 (1 + c x) + a0 T_s x) (1 - x)^c,        x in [0, 1],

which starts at v0 with slope a0 and ends at rest with zero acceleration. The order ``c = max(2, 1 - rho)``,
``rho = a0 T_s / v0``, is 2 (a cubic Hermite blend) unless the joint is braking hard at t_f, where a larger c
keeps the velocity from changing sign. ``rho`` does not depend on the amplitude of the motion (both v0 and
a0 scale with it), so the whole motion stays proportional to its amplitude, which makes exact landing
possible (see :mod:`mvreach.core.rollout`).
"""

from __future__ import annotations

from typing import TypeVar

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray

Quintic = TypeVar("Quintic", float, FloatArray)


def minimum_jerk(x: Quintic) -> tuple[Quintic, Quintic, Quintic, Quintic]:
    """The minimum-jerk quintic ``m(x) = 10 x^3 - 15 x^4 + 6 x^5`` and its first three derivatives in x.

    The one implementation of the quintic in mvreach: the make-up term of the landing plan here, and the
    minimum-jerk baselines of the evaluation layer. :data:`minimum_jerk_kernel` is the same
    function compiled for the numba kernels.

    Parameters
    ----------
    x : float or ndarray, shape (N,)
        Phase fraction in [0, 1] (not clipped): m goes from 0 to 1, and its first two derivatives are 0 at
        both ends.

    Returns
    -------
    m, dm, d2m, d3m : float or ndarray, shape of ``x``
        The quintic and its first, second and third derivatives with respect to x (dimensionless).

    Examples
    --------
    >>> minimum_jerk(0.5)
    (0.5, 1.875, 0.0, -30.0)
    """
    rest = 1.0 - x
    return (
        x * x * x * (10.0 - 15.0 * x + 6.0 * x * x),
        30.0 * x * x * rest * rest,
        60.0 * x * rest * (1.0 - 2.0 * x),
        60.0 - 360.0 * x + 360.0 * x * x,
    )


#: :func:`minimum_jerk` compiled for scalars inside the numba kernels.
minimum_jerk_kernel = nb.njit(cache=True, inline="always")(minimum_jerk)


@nb.njit(cache=True, inline="always")
def settle_order(v0: float, a0: float, settle: float) -> float:
    """Order c >= 2 of the blend for the state (v0, a0) at t_f and settling time ``settle`` [s]."""
    if v0 == 0.0:
        return 2.0
    return max(2.0, 1.0 - a0 * settle / v0)


@nb.njit(cache=True, inline="always")
def settle_sample(v0: float, a0: float, settle: float, order: float, x: float) -> tuple[float, float, float, float]:
    """Displacement since t_f [rad], velocity [rad/s], acceleration [rad/s^2] and jerk [rad/s^3] at phase
    fraction ``x = (t - t_f) / T_s`` of the blend for (v0, a0), ``settle`` T_s [s] > 0 and ``order`` c from
    :func:`settle_order`. The jerk is finite, as c >= 2. One power per call: (1 - x)^(c - 2)."""
    c = order
    rest = 1.0 - x
    rest_c2 = 1.0 if c == 2.0 else rest ** (c - 2.0)
    rest_c1 = rest_c2 * rest
    rest_c = rest_c1 * rest
    slope = c * v0 + a0 * settle  # v = (v0 + slope x) (1 - x)^c
    # integral of (v0 + slope y)(1 - y)^c dy from 0 to x, with w = 1 - y
    integral = (v0 + slope) * (1.0 - rest_c * rest) / (c + 1.0) - slope * (1.0 - rest_c * rest * rest) / (c + 2.0)
    velocity = (v0 + slope * x) * rest_c
    acceleration = (slope * rest_c - c * (v0 + slope * x) * rest_c1) / settle
    jerk = (-2.0 * c * slope * rest_c1 + c * (c - 1.0) * (v0 + slope * x) * rest_c2) / (settle * settle)
    return settle * integral, velocity, acceleration, jerk


@nb.njit(cache=True, inline="always")
def settle_state(v0: float, a0: float, settle: float, order: float, x: float) -> tuple[float, float, float]:
    """Displacement since t_f [rad], velocity [rad/s] and acceleration [rad/s^2] of :func:`settle_sample`."""
    displacement, velocity, acceleration, _ = settle_sample(v0, a0, settle, order, x)
    return displacement, velocity, acceleration


@nb.njit(cache=True, inline="always")
def settle_jerk(v0: float, a0: float, settle: float, order: float, x: float) -> float:
    """Jerk [rad/s^3] of :func:`settle_sample` at phase fraction ``x``."""
    return settle_sample(v0, a0, settle, order, x)[3]


@nb.njit(cache=True)
def _settle_peaks(velocity, acceleration, settle, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Kernel of :func:`settle_peaks` for flat (K,) arrays, into ``out`` (3, K)."""
    for i in range(velocity.shape[0]):
        v0, a0 = velocity[i], acceleration[i]
        c = settle_order(v0, a0, settle)
        alpha = a0 * settle
        beta = (1.0 + c) * (c * v0 + alpha)  # (1 + c) x the slope of settle_sample
        gamma = (c - 1.0) * alpha + beta
        # the ends, then the zeros of dv/dx, da/dx and dj/dx: (1 - x)^(c - k) times a linear factor each
        candidates = np.array([0.0, 1.0, 0.0, 0.0, 0.0])
        count = 2
        if beta != 0.0:
            candidates[2] = alpha / beta
            candidates[3] = gamma / (beta * c)
            candidates[4] = ((c - 2.0) * gamma + beta * c) / (beta * c * (c - 1.0))
            count = 5
        out[0, i] = out[1, i] = out[2, i] = 0.0
        for k in range(count):
            x = candidates[k]
            if not 0.0 <= x <= 1.0:
                continue
            _, v, a, j = settle_sample(v0, a0, settle, c, x)
            out[0, i] = max(out[0, i], abs(v))
            out[1, i] = max(out[1, i], abs(a))
            out[2, i] = max(out[2, i], abs(j))
    return out


def settle_peaks(velocity: ArrayLike, acceleration: ArrayLike, settle: float) -> FloatArray:
    """Largest |velocity|, |acceleration| and |jerk| over the whole settling phase (x in [0, 1]), exactly.

    The blend's velocity is ``(v0 + S x) (1 - x)^c`` (:func:`settle_sample`), so its velocity, acceleration and
    jerk each have one stationary point in (0, 1) at most, where a linear factor vanishes; the peaks are the
    largest of the values there and at both ends. At x = 0 the jerk is the settling phase's own (it steps at t_f).

    Parameters
    ----------
    velocity, acceleration : array_like, shape (...)
        State v0 [rad/s], a0 [rad/s^2] at t_f, broadcast together.
    settle : float
        Settling time T_s [s] > 0.

    Returns
    -------
    ndarray, shape (3, ...)
        Peak |velocity| [rad/s], |acceleration| [rad/s^2] and |jerk| [rad/s^3] of each blend.
    """
    v0, a0 = np.broadcast_arrays(np.asarray(velocity, dtype=float), np.asarray(acceleration, dtype=float))
    out = np.empty((3, v0.size))
    _settle_peaks(np.ascontiguousarray(v0).ravel(), np.ascontiguousarray(a0).ravel(), float(settle), out)
    return out.reshape(3, *v0.shape)


@nb.njit(cache=True, inline="always")
def settle_travel(v0: float, a0: float, settle: float, order: float) -> float:
    """Distance [rad] the joint travels during a settling phase of ``settle`` T_s [s]; 0 if T_s = 0."""
    if settle <= 0.0:
        return 0.0
    slope = order * v0 + a0 * settle
    return settle * (v0 / (order + 1.0) + slope / ((order + 1.0) * (order + 2.0)))


@nb.njit(cache=True)
def landing_rates(position, velocity, acceleration, goal, remaining, x, lag, out):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover
    """Acceleration + ``lag`` x jerk of :func:`landing_acceleration` for flat (K,) arrays, into ``out`` (K,).

    ``x`` and ``lag`` are (K,) too. With ``lag = 0`` it is the planned acceleration; with a lag it is the
    command ``u = a + lag j`` that makes a lagged plant ``d(qdd)/dt = (u - qdd) / lag`` follow the plan exactly.
    """
    for i in range(position.shape[0]):
        v0, a0, xi = velocity[i], acceleration[i], x[i]
        order = settle_order(v0, a0, remaining)
        miss = goal[i] - position[i] - settle_travel(v0, a0, remaining, order)
        _, _, curvature, third = minimum_jerk_kernel(xi)  # type: ignore[var-annotated]
        planned = settle_state(v0, a0, remaining, order, xi)[2] + miss * curvature / (remaining * remaining)
        if lag[i] > 0.0:
            planned += lag[i] * (settle_jerk(v0, a0, remaining, order, xi) + miss * third / remaining**3)
        out[i] = planned
    return out


def landing_acceleration(
    position: ArrayLike,
    velocity: ArrayLike,
    acceleration: ArrayLike,
    goal: ArrayLike,
    remaining: float,
    x: ArrayLike,
    lag: ArrayLike = 0.0,
) -> FloatArray:
    """Acceleration [rad/s^2] at phase fraction ``x`` of a settling phase that starts from the state
    (position, velocity, acceleration) and ends at rest at ``goal`` after ``remaining`` seconds.

    It is the blend of :func:`settle_state` from (velocity, acceleration) plus the minimum-jerk quintic
    ``miss m(x)`` (:func:`minimum_jerk`) that makes up the ``miss`` between ``goal`` and where the blend alone
    would stop; the quintic starts and ends with zero velocity and acceleration, so continuity at the switch
    and rest at the end are kept. On the nominal motion of :func:`mvreach.reach` the miss is zero and this is
    reach()'s settling phase; after a perturbation it still lands at ``goal``. Arrays broadcast. With ``lag``
    [s] > 0 it returns the command ``a + lag j`` of a lagged plant instead (``j`` the plan's jerk).
    """
    values = (position, velocity, acceleration, goal, x, lag)
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in values))
    p, v, a, g, phase, lags = (np.ascontiguousarray(array).ravel() for array in arrays)
    out = np.empty(p.shape[0])
    landing_rates(p, v, a, g, float(remaining), phase, lags, out)
    return out.reshape(arrays[0].shape)


@nb.njit(cache=True, inline="always")
def landing_state(position, velocity, acceleration, goal, remaining, x):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Position [rad], velocity [rad/s], acceleration [rad/s^2] and jerk [rad/s^3] at phase fraction ``x`` of
    the landing plan of :func:`landing_acceleration` (scalars): the blend of :func:`settle_state` from the
    state (position, velocity, acceleration) plus the minimum-jerk quintic that makes up its ``miss`` of
    ``goal``, over ``remaining`` seconds > 0. At ``x = 1`` it is at rest at ``goal``; its acceleration is the
    one :func:`landing_rates` gives with ``lag = 0``.
    """
    order = settle_order(velocity, acceleration, remaining)
    miss = goal - position - settle_travel(velocity, acceleration, remaining, order)
    displacement, v, a = settle_state(velocity, acceleration, remaining, order, x)
    j = settle_jerk(velocity, acceleration, remaining, order, x)
    fraction, slope, curvature, third = minimum_jerk_kernel(x)  # type: ignore[var-annotated]
    q = position + displacement + miss * fraction
    v += miss * slope / remaining
    a += miss * curvature / (remaining * remaining)  # as in landing_rates
    j += miss * third / remaining**3
    return q, v, a, j
