"""FeedbackLaw: the optimal control (eq. 44, or eq. L8 with a lag) at any time in [0, t_f] and any state."""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_positions, as_vector, positive_scalar
from mvreach.core.gains import Gains
from mvreach.core.hermite import cubic_hermite, cubic_hermite_kernel

#: Times this far outside [0, t_f] [s, relative to t_f] are clamped to the interval; beyond it, rejected.
_TIME_SLACK = 1e-9


@nb.njit(cache=True)
def law_step(t, step, values, slopes, target, q, qd, qdd, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """u of every joint at time ``t`` (clamped to the grid) into ``out`` (n,); see :meth:`FeedbackLaw.step`.

    ``values`` and ``slopes`` (N, n, 4) hold (K_e, K_v, K_a, f) and their time derivatives on the uniform grid
    of spacing ``step`` [s]; cubic Hermite interpolation between nodes, as in :meth:`FeedbackLaw.__call__`.
    ``target`` (n,) is the law's q-bar.
    """
    last = values.shape[0] - 1
    position = min(max(t / step, 0.0), float(last))
    index = min(int(position), last - 1)
    x = position - index
    for j in range(q.shape[0]):
        gain = np.empty(4)
        for c in range(4):
            gain[c] = cubic_hermite_kernel(
                values[index, j, c], slopes[index, j, c], values[index + 1, j, c], slopes[index + 1, j, c], step, x
            )
        out[j] = -gain[0] * (q[j] - target[j]) - gain[1] * qd[j] - gain[2] * qdd[j] - gain[3]
    return out


@nb.njit(cache=True)
def checked_law_step(t, step, values, slopes, target, q, qd, qdd, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`law_step` if every entry of ``q``, ``qd`` and ``qdd`` is finite (then True), else False and ``out``
    untouched: the finiteness check of the checked call, compiled with it."""
    for j in range(q.shape[0]):
        if not (np.isfinite(q[j]) and np.isfinite(qd[j]) and np.isfinite(qdd[j])):
            return False
    law_step(t, step, values, slopes, target, q, qd, qdd, out)
    return True


class FeedbackLaw:
    """``u = law(t, q, qd)`` (or ``law(t, q, qd, qdd)`` with a lag): the minimum-variance law.

    For the paper's law (eq. 44, lag 0) u is the joint acceleration [rad/s^2]; in the ratio form of the gains,

        u_i = -R_i / (2 sigma_i^2) (q_i - qbar_i) - qd_i / sigma_i - M_i vbar_i / (2 sigma_i),

    which equals ``-(2 k_i2 qd_i + k_i4 + k_i5 q_i) / (2 sigma_i k_i2)``. With lag > 0 (eq. L8 of
    docs/lag_law.md) u is the command [rad/s^2] of the lagged plant ``d(qdd)/dt = (u - qdd) / lag``,

        u_i = -K_e,i (q_i - qbar_i) - K_v,i qd_i - (lag_i / sigma_i) qdd_i,

    and the state includes the acceleration qdd. The gains (:attr:`Gains.feedback`) are interpolated between
    grid times by cubic Hermite polynomials with their exact derivatives, so the law is as accurate between
    grid points as on them (error O(h^4)).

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
        self._target = gains.goal[: gains.n_joints]
        n = gains.n_joints
        # the time-dependent parts, interpolated together: K_e, K_v, K_a and f
        self._values = np.concatenate([gains.feedback, gains.feedforward[..., None]], axis=-1).reshape(-1, 4 * n)
        self._slopes = np.concatenate([gains.feedback_rate, gains.feedforward_rate[..., None]], axis=-1).reshape(
            -1, 4 * n
        )
        self._grid_step = float(gains.t[1] - gains.t[0])
        self._step_values = np.ascontiguousarray(self._values.reshape(-1, n, 4))
        self._step_slopes = np.ascontiguousarray(self._slopes.reshape(-1, n, 4))
        self._state_shape = (n,)
        self._latest_time = gains.duration * (1.0 + _TIME_SLACK)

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
        grid = self.gains.t
        index = np.clip(np.searchsorted(grid, t, side="right") - 1, 0, grid.shape[0] - 2)
        h = grid[index + 1] - grid[index]
        x = np.asarray((t - grid[index]) / h)[..., None]
        step = np.asarray(h)[..., None]
        values, slopes = self._values, self._slopes
        mixed = cubic_hermite(values[index], slopes[index], values[index + 1], slopes[index + 1], step, x)
        return np.asarray(mixed).reshape(*np.shape(t), self.n_joints, 4)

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
        Measured (``make bench``, 7 joints, 2 cores): 1.1 us p50 idle and with 3 busy-loop processes running.
        """
        if out is None:
            out = np.empty(self.n_joints)
        command: FloatArray = law_step(
            float(t), self._grid_step, self._step_values, self._step_slopes, self._target, q, qd,
            qd if qdd is None else qdd, out,
        )  # fmt: skip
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
            if qdd is None:
                if not self.gains.has_lag:
                    out = np.empty(self._state_shape)
                    if checked_law_step(t, self._grid_step, self._step_values, self._step_slopes, self._target, q,
                                        qd, qd, out):  # fmt: skip
                        return out
            elif type(qdd) is np.ndarray and qdd.shape == self._state_shape and qdd.dtype == np.float64:
                if self.gains.has_lag:
                    out = np.empty(self._state_shape)
                    if checked_law_step(t, self._grid_step, self._step_values, self._step_slopes, self._target, q,
                                        qd, qdd, out):  # fmt: skip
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
