"""Sampled motions of the law: the :class:`Motion` result and the compiled kernel that fills it.

Every joint's noise-free motion is its amplitude times one universal profile (:mod:`mvreach.profile`), and
the settling phase (:mod:`mvreach.settle`) is linear in the state at t_f, so the kernel also aims each joint
for exact landing (see :mod:`mvreach.rollout`).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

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
        hand = None if self.hand is None else self.hand[0]
        return Motion(
            self.t, self.q[0], self.qd[0], self.qdd[0], self.qddd[0], self.aim[0], self.sigma[0], self.duration,
            self.settle, self.lag[0], self.weights[0], hand, self.joint_names,
        )  # fmt: skip


def sample_times(duration: float, settle: float, rate: float) -> FloatArray:
    """Times ``k / rate`` before ``duration + settle`` followed by that end time itself, shape (N,)."""
    end = duration + settle
    count = max(1, math.ceil(end * rate - 1e-9))
    times = np.arange(count + 1, dtype=np.float64) / rate
    times[-1] = end
    return times


#: Integration steps (columns x samples x substeps) above which the batch kernel runs on numba's thread pool;
#: below it one thread does all the work (measured crossover, benchmarks/run.py: see README "Speed").
PARALLEL_WORK = 200_000


@nb.njit(cache=True, inline="always")
def _aim(kappa, start, goal, land):  # pragma: no cover - numba
    """(amplitude, offset) with q - goal = amplitude (e - offset) for the unit profile e of residual kappa.

    Landing aims at qbar = goal - kappa amplitude, which makes q(end) - goal = amplitude (kappa - kappa) = 0;
    the paper aims at the goal itself (offset 0)."""
    if land:
        return (start - goal) / (1.0 - kappa), kappa
    return start - goal, 0.0


@nb.njit(cache=True)
def _motion_column(s, p0, c0, lag, m, t_out, dt, t_f, settle, start, goal, land, q, qd, qdd, qddd):  # noqa: E501  # pragma: no cover
    """One joint's motion from ``start`` to ``goal`` at the sample times, settling included, into the 1-D
    (N,) views ``q, qd, qdd, qddd``. Returns kappa = e(t_f + settle) of its unit profile e (e(0) = 1 at rest,
    law aimed at 0): every motion is ``goal + amplitude (e - offset)`` (:func:`_aim`). With start 1, goal 0
    and ``land`` False the outputs are the unit profile itself and its derivatives."""
    n_samples = t_out.shape[0]
    last_on_grid = int(math.floor(t_f / dt + 1e-9))
    tail = t_f - last_on_grid * dt
    has_tail = tail > 1e-12 * max(1.0, t_f)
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
    if lag > 0.0:
        buf = np.empty((n_nodes, LAG_STATES))
        unit_motion_lag(node_t, s, p0, c0, s / lag, buf, phi, dphi, ddphi, dddphi, m)
    else:
        unit_motion(node_t, s, p0, np.empty(n_nodes), np.empty(n_nodes), phi, dphi, ddphi, dddphi, m)
    e_f, v_f, a_f, j_f = phi[n_move - 1], dphi[n_move - 1], ddphi[n_move - 1], dddphi[n_move - 1]
    order = settle_order(v_f, a_f, settle)
    kappa = e_f + settle_travel(v_f, a_f, settle, order)
    amplitude, offset = _aim(kappa, start, goal, land)
    for k in range(n_samples):
        if k <= last_on_grid and (k < n_samples - 1 or settle == 0.0 and not has_tail):
            e, v, acc, jerk = phi[k], dphi[k], ddphi[k], dddphi[k]
        elif settle == 0.0:
            e, v, acc, jerk = e_f, v_f, a_f, j_f
        else:
            x = 1.0 if k == n_samples - 1 else min(1.0, (t_out[k] - t_f) / settle)  # the end exactly
            displacement, v, acc = settle_state(v_f, a_f, settle, order, x)
            e, jerk = e_f + displacement, settle_jerk(v_f, a_f, settle, order, x)
        _write_sample(q, qd, qdd, qddd, k, goal, amplitude, offset, e, v, acc, jerk)
    return kappa


@nb.njit(cache=True, inline="always")
def _write_sample(q, qd, qdd, qddd, k, goal, amplitude, offset, e, v, acc, jerk):  # pragma: no cover - numba
    """Sample k of a motion from its unit profile's (e, de/dt, d2e/dt2, d3e/dt3): q = goal + amplitude (e - offset)."""
    q[k] = goal + amplitude * (e - offset)
    qd[k] = amplitude * v
    qdd[k] = amplitude * acc
    qddd[k] = amplitude * jerk


@nb.njit(cache=True)
def _fill_column(
    column, start, goal, s, p0, c0, lag, substeps, t_out, dt, t_f, settle, land, q, qd, qdd, qddd, aim, residual
):  # noqa: E501  # pragma: no cover
    """Motion of joint ``column % n`` of batch entry ``column // n`` into the output arrays."""
    b, j = column // start.shape[1], column % start.shape[1]
    kappa = _motion_column(
        s[b, j], p0[b, j], c0[b, j], lag[b, j], substeps[b, j], t_out, dt, t_f, settle, start[b, j], goal[b, j],
        land, q[b, :, j], qd[b, :, j], qdd[b, :, j], qddd[b, :, j],
    )  # fmt: skip
    amplitude, offset = _aim(kappa, start[b, j], goal[b, j], land)
    residual[b, j] = kappa
    aim[b, j] = goal[b, j] - offset * amplitude


@nb.njit(cache=True)
def _unit_profiles(s, p0, c0, lag, substeps, t_out, dt, t_f, settle, units, kappa):  # pragma: no cover - numba
    """The unit profiles (n, 4, N) and kappa (n,) of one motion's joints (parameters of shape (n,))."""
    for j in range(s.shape[0]):
        unit = units[j]
        kappa[j] = _motion_column(
            s[j], p0[j], c0[j], lag[j], substeps[j], t_out, dt, t_f, settle, 1.0, 0.0, False,
            unit[0], unit[1], unit[2], unit[3],
        )  # fmt: skip


@nb.njit(cache=True)
def _write_motion(units, kappa, start, goal, land, q, qd, qdd, qddd, aim, residual):  # pragma: no cover - numba
    """One motion (batch entry 0) from the unit profiles of its joints, written as _motion_column writes it."""
    for j in range(start.shape[1]):
        amplitude, offset = _aim(kappa[j], start[0, j], goal[0, j], land)
        residual[0, j] = kappa[j]
        aim[0, j] = goal[0, j] - offset * amplitude
        unit, q_j, qd_j, qdd_j, qddd_j = units[j], q[0, :, j], qd[0, :, j], qdd[0, :, j], qddd[0, :, j]
        for k in range(unit.shape[1]):
            e, v, acc, jerk = unit[0, k], unit[1, k], unit[2, k], unit[3, k]
            _write_sample(q_j, qd_j, qdd_j, qddd_j, k, goal[0, j], amplitude, offset, e, v, acc, jerk)


#: Unit profiles of recent single motions, keyed by every parameter but start and goal (see sample_motion).
_RECENT_PROFILES: dict[bytes, tuple[FloatArray, FloatArray]] = {}
#: Profiles kept at most (a 7-joint 1.3 s motion at 1 kHz takes 0.3 MB).
_MAX_RECENT_PROFILES = 64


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
    if batch == 1:  # a control loop replans with the same settings: the unit profiles repeat exactly
        key = b"".join(v.tobytes() for v in (sigma, p0, c0, lag)) + struct.pack("3d", duration, settle, rate)
        profiles = _RECENT_PROFILES.get(key)
        if profiles is None:
            units, kappas = np.empty((n_joints, 4, t_out.shape[0])), np.empty(n_joints)
            args = (t_out, 1.0 / rate, duration, settle, units, kappas)
            substeps = substeps_per_sample(sigma, p0, rate, lag)
            _unit_profiles(sigma[0], p0[0], c0[0], lag[0], substeps[0], *args)
            if len(_RECENT_PROFILES) >= _MAX_RECENT_PROFILES:
                _RECENT_PROFILES.clear()
            profiles = _RECENT_PROFILES[key] = (units, kappas)
        _write_motion(*profiles, start, goal, land, q, qd, qdd, qddd, qbar, kappa)
        return _finish(
            start, goal, duration, settle, sigma, weights, lag, land, joint_names, t_out, outputs, qbar, kappa
        )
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
    return _finish(start, goal, duration, settle, sigma, weights, lag, land, joint_names, t_out, outputs, qbar, kappa)


def _finish(
    start: FloatArray,
    goal: FloatArray,
    duration: float,
    settle: float,
    sigma: FloatArray,
    weights: FloatArray,
    lag: FloatArray,
    land: bool,
    joint_names: tuple[str, ...] | None,
    t_out: FloatArray,
    outputs: list[FloatArray],
    qbar: FloatArray,
    kappa: FloatArray,
) -> Motion:
    """The Motion, after the check that landing is possible."""
    if land and (1.0 - kappa < _MIN_TRAVEL_FRACTION).any():
        raise ValueError(
            f"duration = {duration:g} s is too short for sigma = {sigma.min():g}: the law would move the arm less "
            f"than {_MIN_TRAVEL_FRACTION:g} of the way, so it cannot land at the goal; use a longer duration, "
            "a larger settle or aim='paper'"
        )
    q, qd, qdd, qddd = outputs
    return Motion(t_out, q, qd, qdd, qddd, qbar, sigma, duration, settle, lag, weights, None, joint_names)
