"""FeedbackLaw: the optimal control (eq. 44, or eq. L8 with a lag) at any time in [0, t_f] and any state."""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_positions, as_vector, positive_scalar
from mvreach.core.gain_tables import law_gains
from mvreach.core.gains import Gains
from mvreach.core.universal import sample

#: Times this far outside [0, t_f] [s, relative to t_f] are clamped to the interval; beyond it, rejected.
_TIME_SLACK = 1e-9


@nb.njit(cache=True, inline="always")
def _joint_gains(lag_law, array, ints, floats, j, tau, buf, scratch):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(K_e, K_v, K_a, f) of joint j at tau from the packed curves (see :func:`law_step`)."""
    used = 6 if lag_law else 5
    sample(lag_law, array, ints[j, 2:], floats[j, 5:], ints[j, 0], ints[j, 1], floats[j, 4], tau, buf, scratch, used)
    return law_gains(lag_law, buf[0], floats[j, 0], floats[j, 1], floats[j, 3])


@nb.njit(cache=True)
def law_step(t, t_f, lag_law, array, ints, floats, q, qd, qdd, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """u of every joint at time ``t`` (clamped to [0, t_f]) into ``out`` (n,); see :meth:`FeedbackLaw.step`.

    The gains' universal curves (:class:`mvreach.core.universal.Curves`) are sampled at tau = (t_f - t) / s.
    ``array`` is their bank; per joint, ``ints`` (n, 2 + m) holds (count, rows, offsets) and ``floats``
    (n, 5 + m) (variance scale s, lag [s], q-bar [rad], goal velocity [rad/s], tau step, weights): few arrays,
    as each argument of a compiled call costs time.
    """
    buf, scratch = np.empty((2, array.shape[1])), np.empty((2, array.shape[1]))
    remaining = t_f - min(max(t, 0.0), t_f)
    for j in range(q.shape[0]):
        k_e, k_v, k_a, f = _joint_gains(lag_law, array, ints, floats, j, remaining / floats[j, 0], buf, scratch)
        out[j] = -k_e * (q[j] - floats[j, 2]) - k_v * qd[j] - k_a * qdd[j] - f
    return out


@nb.njit(cache=True)
def checked_law_step(t, t_f, lag_law, array, ints, floats, q, qd, qdd, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`law_step` if every entry of ``q``, ``qd`` and ``qdd`` is finite (then True), else False and ``out``
    untouched: the finiteness check of the checked call, compiled with it."""
    for j in range(q.shape[0]):
        if not (np.isfinite(q[j]) and np.isfinite(qd[j]) and np.isfinite(qdd[j])):
            return False
    law_step(t, t_f, lag_law, array, ints, floats, q, qd, qdd, out)
    return True


@nb.njit(cache=True)
def law_gains_at(times, t_f, lag_law, array, ints, floats, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(K_e, K_v, K_a, f) at every time of ``times`` (K,) in [0, t_f] into ``out`` (K, n, 4); the arguments are
    those of :func:`law_step`."""
    buf, scratch = np.empty((2, array.shape[1])), np.empty((2, array.shape[1]))
    for i in range(times.shape[0]):
        for j in range(floats.shape[0]):
            gains = _joint_gains(lag_law, array, ints, floats, j, (t_f - times[i]) / floats[j, 0], buf, scratch)
            out[i, j, 0], out[i, j, 1], out[i, j, 2], out[i, j, 3] = gains
    return out


@nb.njit(cache=True)
def _packed(offsets, weights, counts, rows, steps, s, lag, goal):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The ``ints`` and ``floats`` of :func:`law_step` from a :class:`mvreach.core.universal.Curves` and the
    gains' sigma, lag and goal (2n,)."""
    n, m = offsets.shape
    ints, floats = np.empty((n, 2 + m), dtype=np.int64), np.empty((n, 5 + m))
    for j in range(n):
        ints[j, 0], ints[j, 1] = counts[j], rows[j]
        floats[j, 0], floats[j, 1], floats[j, 2], floats[j, 3], floats[j, 4] = (
            s[j],
            lag[j],
            goal[j],
            goal[n + j],
            steps[j],
        )
        for k in range(m):
            ints[j, 2 + k] = offsets[j, k]
            floats[j, 5 + k] = weights[j, k]
    return ints, floats


class FeedbackLaw:
    """``u = law(t, q, qd)`` (or ``law(t, q, qd, qdd)`` with a lag): the minimum-variance law.

    For the paper's law (eq. 44, lag 0) u is the joint acceleration [rad/s^2]; in the ratio form of the gains,

        u_i = -R_i / (2 sigma_i^2) (q_i - qbar_i) - qd_i / sigma_i - M_i vbar_i / (2 sigma_i),

    which equals ``-(2 k_i2 qd_i + k_i4 + k_i5 q_i) / (2 sigma_i k_i2)``. With lag > 0 (eq. L8 of
    docs/lag_law.md) u is the command [rad/s^2] of the lagged plant ``d(qdd)/dt = (u - qdd) / lag``,

        u_i = -K_e,i (q_i - qbar_i) - K_v,i qd_i - (lag_i / sigma_i) qdd_i,

    and the state includes the acceleration qdd. The law reads the gains' universal curves
    (:attr:`Gains.curves`) at each call, by cubic Hermite interpolation between their rows with the exact
    slopes of the ODE, so it is as accurate at any time as on the gains' grid (error O(h^4)) and is built
    without reading the gain tables.

    Parameters
    ----------
    gains : Gains
        From :func:`mvreach.solve_gains`.

    Examples
    --------
    >>> import mvreach as mr
    >>> law = mr.FeedbackLaw(mr.solve_gains(0.2, 0.8, goal=[1.0]))
    >>> law(0.0, [0.0], [0.0]).shape
    (1,)
    >>> smooth = mr.FeedbackLaw(mr.solve_gains(0.2, 0.8, goal=[1.0], lag=0.05))
    >>> smooth(0.0, [0.0], [0.0], qdd=[0.0]).shape
    (1,)
    """

    def __init__(self, gains: Gains) -> None:
        if not isinstance(gains, Gains):
            raise TypeError(f"gains must be a mvreach.Gains from solve_gains(), got {type(gains).__name__}")
        self.gains = gains
        n = gains.sigma.shape[0]
        self._target = gains.goal[:n]
        self._velocity = gains.goal[n:]
        self._packed_curve: tuple[FloatArray, np.ndarray, FloatArray] | None = None  # on first use (_curve)
        self._lag_law = gains.has_lag
        self._duration = duration = float(gains.t[-1])
        self._state_shape = (n,)
        self._latest_time = duration * (1.0 + _TIME_SLACK)

    @property
    def _curve(self) -> tuple[FloatArray, np.ndarray, FloatArray]:
        """The gains' curves packed for the kernels (:func:`law_step`), made at the first call."""
        if self._packed_curve is None:
            gains, curves = self.gains, self.gains.curves
            ints, floats = _packed(*curves[1:], gains.sigma, gains.lag, gains.goal)
            self._packed_curve = (curves.array, ints, floats)
        return self._packed_curve

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return self.gains.n_joints

    @property
    def has_lag(self) -> bool:
        """True for the smooth-onset law, whose state includes the acceleration."""
        return self.gains.has_lag

    def _interpolate(self, t: float | FloatArray) -> FloatArray:
        """(K_e, K_v, K_a, f) at time(s) ``t``: shape (n, 4) for a scalar, (K, n, 4) for times of shape (K,)."""
        times = np.ascontiguousarray(np.atleast_1d(np.asarray(t, dtype=np.float64)))
        out = np.empty((times.shape[0], self.n_joints, 4))
        law_gains_at(times, self._duration, self._lag_law, *self._curve, out)
        return out.reshape(*np.shape(t), self.n_joints, 4)

    def feedback(self, t: float | ArrayLike) -> FloatArray:
        """Gains (K_e [1/s^2], K_v [1/s], K_a) at ``t``: shape (n, 3) for a scalar time, (K, n, 3) for (K,)."""
        sequence = isinstance(t, list | tuple) or isinstance(t, np.ndarray) and t.ndim > 0
        times = self._check_times(t) if sequence else self._check_time(t)  # type: ignore[arg-type]
        return np.asarray(self._interpolate(times)[..., :3])

    def position_gain(self, t: float | ArrayLike) -> FloatArray:
        """Position gain ``g_i(t)`` [1/s^2]: shape (n,) for a scalar time, (K, n) for times of shape (K,)."""
        return np.asarray(self.feedback(t)[..., 0])

    def step(
        self, t: float, q: FloatArray, qd: FloatArray, qdd: FloatArray | None = None, out: FloatArray | None = None
    ) -> FloatArray:
        """The law for one state, compiled and unchecked, for 1-10 kHz control loops.

        Same value as ``law(t, q, qd, qdd)`` (to rounding), but ``q``, ``qd`` (and ``qdd`` with a lag) must be
        float64 arrays of shape (n,) and are not checked; ``t`` [s] is clamped to [0, t_f]. ``out`` (n,), if
        given, receives u and is returned, so a loop allocates nothing. Use ``law(...)`` for checked input.
        ``make bench`` measures it (row ``FeedbackLaw.step, 7 joints``).
        """
        if out is None:
            out = np.empty(self.n_joints)
        command: FloatArray = law_step(
            float(t), self._duration, self._lag_law, *self._curve, q, qd, qd if qdd is None else qdd, out
        )
        return command

    def _check_times(self, t: ArrayLike) -> FloatArray:
        """Times (K,) in [0, t_f] (a hair past t_f is clamped to it), or ValueError naming ``t``."""
        times = as_vector("t", t)
        t_f = self.gains.duration
        if np.any(times < 0.0) or np.any(times > t_f * (1.0 + _TIME_SLACK)):
            raise ValueError(f"t must lie in [0, t_f] = [0, {t_f:g}] s, got {times.min():g} to {times.max():g}")
        return np.minimum(times, t_f)

    def _check_time(self, t: float) -> float:
        time = positive_scalar("t", t, allow_zero=True)  # refuses arrays, bools, complex, ... naming t
        return float(self._check_times([time])[0])

    def __call__(self, t: float, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike | None = None) -> FloatArray:
        """Control u [rad/s^2] at time ``t`` [s] for positions ``q``, velocities ``qd`` (and, with a lag, the
        accelerations ``qdd``, required then and refused otherwise).

        The states have shape (n,) for one state or (B, n) for a batch; u has the same shape. One state given as
        float64 arrays of shape (n,) with a float time (or a numpy float64) takes a compiled path (shapes and the
        time checked here, finiteness in the kernel; anything else, or a failed check, takes the general path,
        which names the problem): the same u as :meth:`step`, to the bit.
        """
        if (
            type(q) is np.ndarray
            and type(qd) is np.ndarray
            and q.shape == self._state_shape
            and qd.shape == self._state_shape
            and q.dtype == np.float64
            and qd.dtype == np.float64
            and isinstance(t, float)
            and 0.0 <= t <= self._latest_time
        ):
            fast = (
                not self._lag_law
                if qdd is None
                else self._lag_law
                and type(qdd) is np.ndarray
                and qdd.shape == self._state_shape
                and qdd.dtype == np.float64
            )
            if fast:
                out = np.empty(self._state_shape)
                if checked_law_step(t, self._duration, self._lag_law, *self._curve, q, qd, qd if qdd is None else qdd,
                                    out):  # fmt: skip
                    return out
        time = self._check_time(t)
        q_array, qd_array, qdd_array = self.check_state(q, qd, qdd)
        k_e, k_v, k_a, offset = np.moveaxis(self._interpolate(time), -1, 0)
        u = -k_e * (q_array - self._target) - k_v * qd_array - offset
        if qdd_array is not None:
            u = u - k_a * qdd_array
        return np.asarray(u)

    def check_state(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray | None]:
        """(q, qd, qdd) as arrays of one shape, (n,) or (B, n); ``qdd`` is required with a lag, refused without."""
        n = self.n_joints
        q_array = as_positions("q", q, n_joints=n)
        qd_array = as_positions("qd", qd, n_joints=n)
        if q_array.shape != qd_array.shape:
            raise ValueError(f"q and qd must have the same shape, got {q_array.shape} and {qd_array.shape}")
        if self.has_lag and qdd is None:
            raise TypeError("qdd is required with lag > 0: the joint acceleration is part of the lagged plant's state")
        if not self.has_lag and qdd is not None:
            raise TypeError("qdd is only taken with lag > 0 (the paper's law commands the acceleration itself)")
        if qdd is None:
            return q_array, qd_array, None
        qdd_array = as_positions("qdd", qdd, n_joints=n)
        if qdd_array.shape != q_array.shape:
            raise ValueError(f"q and qdd must have the same shape, got {q_array.shape} and {qdd_array.shape}")
        return q_array, qd_array, qdd_array
