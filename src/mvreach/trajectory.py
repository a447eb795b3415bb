"""Sampled motions of the law: the :class:`Motion` result and the compiled kernel that fills it.

Every joint's noise-free motion is its amplitude times one universal profile (:mod:`mvreach.profile`), and
the settling phase (:mod:`mvreach.settle`) is linear in the state at t_f, so the kernel also aims each joint
for exact landing (see :mod:`mvreach.rollout`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numba as nb
import numpy as np

from mvreach._checks import FloatArray
from mvreach.profile import LAG_STATES, lag_tau_step, tau_step, unit_motion, unit_motion_lag
from mvreach.settle import settle_jerk, settle_order, settle_state, settle_travel

#: Smallest accepted ``1 - kappa``: below it the motion barely moves and landing is ill-posed.
_MIN_TRAVEL_FRACTION = 1e-6


@dataclass(frozen=True)
class Motion:
    """A sampled motion. Time-major; a batch of B motions has a leading batch axis.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times [s]: ``k / rate`` up to the end, whose exact time ``duration + settle`` is the last.
    q, qd, qdd, qddd : ndarray, shape (N, n) or (B, N, n)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2] and jerks [rad/s^3]. With
        ``lag > 0`` the acceleration starts at 0 and is continuous everywhere, and the jerk is finite. With
        ``lag = 0`` (the paper's law) the acceleration steps from 0 to ``qdd[0]`` at t = 0 (an impulse of
        jerk that ``qddd`` does not hold: ``qddd[0]`` is the right-sided jerk).
    aim : ndarray, shape (n,) or (B, n)
        The law's target qbar [rad] (the goal itself with ``aim="paper"``).
    sigma : ndarray, shape (n,) or (B, n)
        Variance scale factors used.
    duration : float
        Movement time t_f [s] of the optimal law; the settling phase follows it.
    settle : float
        Settling time T_s [s].
    lag : ndarray, shape (n,) or (B, n)
        Lag [s] of the smooth-onset law (0: the paper's law).
    weights : ndarray, shape (2n,) / (3n,), or (B, 2n) / (B, 3n)
        ``diag(D)`` used (with a lag: position, velocity and acceleration weights).
    hand : ndarray, shape (N, d) or (B, N, d), or None
        Hand positions [m] (d = 2 planar, 3 spatial) when an arm was given.
    joint_names : tuple of str, or None
        The arm's joint names when an arm was given.
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    qddd: FloatArray
    aim: FloatArray
    sigma: FloatArray
    duration: float
    settle: float
    lag: FloatArray
    weights: FloatArray
    hand: FloatArray | None = None
    joint_names: tuple[str, ...] | None = None

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return int(self.q.shape[-1])

    @property
    def is_batch(self) -> bool:
        """True when the motion holds a batch (B, N, n)."""
        return self.q.ndim == 3

    def first(self) -> Motion:
        """The first motion of a batch as a single motion (N, n)."""
        if not self.is_batch:
            raise ValueError("first() takes a batch (B, N, n); this motion is a single one")
        batched = ("q", "qd", "qdd", "qddd", "aim", "sigma", "lag", "weights", "hand")
        first: dict[str, Any] = {name: getattr(self, name) for name in batched}
        sliced: dict[str, Any] = {name: None if value is None else value[0] for name, value in first.items()}
        return replace(self, **sliced)


def sample_times(duration: float, settle: float, rate: float) -> FloatArray:
    """Times ``k / rate`` before ``duration + settle`` followed by that end time itself, shape (N,)."""
    end = duration + settle
    count = max(1, math.ceil(end * rate - 1e-9))
    return np.append(np.arange(count) / rate, end)


#: Integration steps (columns x samples x substeps) above which the batch kernel runs on numba's thread pool;
#: below it one thread does all the work (measured crossover, benchmarks/run.py: see README "Speed").
PARALLEL_WORK = 200_000


@nb.njit(cache=True)
def _fill_column(
    column, start, goal, s, p0, c0, lag, substeps, t_out, dt, t_f, settle, land, q, qd, qdd, qddd, aim, residual
):  # noqa: E501  # pragma: no cover
    """Motion of joint ``column % n`` of batch entry ``column // n`` into the output arrays."""
    batch, n_joints = start.shape
    n_samples = t_out.shape[0]
    last_on_grid = int(math.floor(t_f / dt + 1e-9))
    tail = t_f - last_on_grid * dt
    has_tail = tail > 1e-12 * max(1.0, t_f)
    b = column // n_joints
    j = column % n_joints
    m = substeps[b, j]
    m_tail = int(math.ceil(m * tail / dt)) if has_tail else 0
    n_nodes = last_on_grid * m + m_tail + 1
    node_t = np.empty(n_nodes)
    for k in range(last_on_grid * m + 1):
        node_t[k] = k * (dt / m)
    for k in range(1, m_tail + 1):
        node_t[last_on_grid * m + k] = last_on_grid * dt + k * (tail / m_tail)
    node_t[n_nodes - 1] = t_f
    n_move = last_on_grid + 1 + (1 if has_tail else 0)
    phi = np.empty(n_move)
    dphi = np.empty(n_move)
    ddphi = np.empty(n_move)
    dddphi = np.empty(n_move)
    if lag[b, j] > 0.0:
        buf = np.empty((n_nodes, LAG_STATES))
        unit_motion_lag(node_t, s[b, j], p0[b, j], c0[b, j], s[b, j] / lag[b, j], buf, phi, dphi, ddphi, dddphi, m)
    else:
        unit_motion(node_t, s[b, j], p0[b, j], np.empty(n_nodes), np.empty(n_nodes), phi, dphi, ddphi, dddphi, m)
    order = settle_order(dphi[n_move - 1], ddphi[n_move - 1], settle)
    kappa = phi[n_move - 1] + settle_travel(dphi[n_move - 1], ddphi[n_move - 1], settle, order)
    residual[b, j] = kappa
    # q - goal = amplitude (phi - offset); landing aims at qbar = goal - kappa amplitude, which makes
    # q(end) - goal = amplitude (kappa - kappa) = 0; the paper aims at the goal (offset 0)
    if land:
        amplitude = (start[b, j] - goal[b, j]) / (1.0 - kappa)
        offset = kappa
    else:
        amplitude = start[b, j] - goal[b, j]
        offset = 0.0
    aim[b, j] = goal[b, j] - offset * amplitude
    q_f = goal[b, j] + amplitude * (phi[n_move - 1] - offset)
    v_f = amplitude * dphi[n_move - 1]
    a_f = amplitude * ddphi[n_move - 1]
    j_f = amplitude * dddphi[n_move - 1]
    for k in range(n_samples):
        if k <= last_on_grid and (k < n_samples - 1 or settle == 0.0 and not has_tail):
            q[b, k, j] = goal[b, j] + amplitude * (phi[k] - offset)
            qd[b, k, j] = amplitude * dphi[k]
            qdd[b, k, j] = amplitude * ddphi[k]
            qddd[b, k, j] = amplitude * dddphi[k]
        elif settle == 0.0:
            q[b, k, j] = q_f
            qd[b, k, j] = v_f
            qdd[b, k, j] = a_f
            qddd[b, k, j] = j_f
        else:
            x = 1.0 if k == n_samples - 1 else min(1.0, (t_out[k] - t_f) / settle)  # the end exactly
            dq, v, acc = settle_state(v_f, a_f, settle, order, x)
            q[b, k, j] = q_f + dq
            qd[b, k, j] = v
            qdd[b, k, j] = acc
            qddd[b, k, j] = settle_jerk(v_f, a_f, settle, order, x)


@nb.njit(cache=True)
def _reach_kernel_serial(
    start, goal, s, p0, c0, lag, substeps, t_out, dt, t_f, settle, land, q, qd, qdd, qddd, aim, residual
):  # noqa: E501  # pragma: no cover
    for column in range(start.shape[0] * start.shape[1]):
        _fill_column(
            column, start, goal, s, p0, c0, lag, substeps, t_out, dt, t_f, settle, land, q, qd, qdd, qddd, aim, residual
        )  # noqa: E501


@nb.njit(cache=True, parallel=True)
def _reach_kernel_parallel(
    start, goal, s, p0, c0, lag, substeps, t_out, dt, t_f, settle, land, q, qd, qdd, qddd, aim, residual
):  # noqa: E501  # pragma: no cover
    for column in nb.prange(start.shape[0] * start.shape[1]):
        _fill_column(
            column, start, goal, s, p0, c0, lag, substeps, t_out, dt, t_f, settle, land, q, qd, qdd, qddd, aim, residual
        )  # noqa: E501


def substeps_per_sample(sigma: FloatArray, p0: FloatArray, rate: float, lag: FloatArray | None = None) -> np.ndarray:
    """Runge-Kutta steps per sample interval so that every step is accurate (:func:`tau_step`,
    :func:`lag_tau_step` for joints with lag > 0)."""
    step = tau_step(p0)
    if lag is not None and (lag > 0.0).any():
        step = np.where(lag > 0.0, lag_tau_step(p0, lag / sigma), step)
    return np.maximum(1, np.ceil((1.0 / rate) / (sigma * step) - 1e-9)).astype(np.int64)


def sample_motion(
    start: FloatArray,
    goal: FloatArray,
    duration: float,
    settle: float,
    rate: float,
    sigma: FloatArray,
    weights: FloatArray,
    lag: FloatArray,
    land: bool,
    dtype: type = np.float64,
    joint_names: tuple[str, ...] | None = None,
) -> Motion:
    """Batched motion (B, N, n) for checked arguments: start, goal, sigma, lag (B, n), weights (B, 2n | 3n).

    Raises ``ValueError`` when landing is asked for (``land``) and the law would move a joint less than
    :data:`_MIN_TRAVEL_FRACTION` of the way (too short a duration for its sigma).
    """
    batch, n_joints = start.shape
    p0 = sigma**2 * weights[:, :n_joints] / weights[:, n_joints : 2 * n_joints]
    c0 = p0 * 0.0
    if weights.shape[1] == 3 * n_joints:
        c0 = weights[:, 2 * n_joints :] / (weights[:, :n_joints] * sigma**4)
    t_out = sample_times(duration, settle, rate)
    shape = (batch, t_out.shape[0], n_joints)
    outputs: list[FloatArray] = [np.empty(shape, dtype=dtype) for _ in range(4)]  # computed in float64 anyway
    q, qd, qdd, qddd = outputs
    qbar = np.empty((batch, n_joints))
    kappa = np.empty((batch, n_joints))
    substeps = substeps_per_sample(sigma, p0, rate, lag)
    # one motion's work never waits on a thread pool: the pool only pays off for large batches
    kernel = _reach_kernel_parallel if int(substeps.sum()) * t_out.shape[0] > PARALLEL_WORK else _reach_kernel_serial
    kernel(
        np.ascontiguousarray(start),
        np.ascontiguousarray(goal),
        sigma,
        np.ascontiguousarray(p0),
        np.ascontiguousarray(c0),
        lag,
        substeps,
        t_out,
        1.0 / rate,
        duration,
        settle,
        land,
        q,
        qd,
        qdd,
        qddd,
        qbar,
        kappa,
    )
    if land and np.any(1.0 - kappa < _MIN_TRAVEL_FRACTION):
        raise ValueError(
            f"duration = {duration:g} s is too short for sigma = {sigma.min():g}: the law would move the arm less "
            f"than {_MIN_TRAVEL_FRACTION:g} of the way, so it cannot land at the goal; use a longer duration, "
            "a larger settle or aim='paper'"
        )
    return Motion(t_out, q, qd, qdd, qddd, qbar, sigma, duration, settle, lag, weights, None, joint_names)
