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
from mvreach.profile import LAG_STATES, lag_tau_step, tau_step, unit_motion_lag, unit_motions
from mvreach.settle import settle_order, settle_sample, settle_travel
from mvreach.threads import share_out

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


#: Integration steps (joints x samples x substeps) above which a batch is shared out over threads
#: (:func:`mvreach.threads.share_out`); below it the calling thread does all the work (measured crossover,
#: benchmarks/run.py: see README "Speed").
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
def _movement_nodes(m, dt, t_f):  # pragma: no cover - numba
    """Integration nodes [s] from 0 to t_f: m per sample interval, and m spread over the last partial one."""
    last_on_grid = int(math.floor(t_f / dt + 1e-9))
    tail = t_f - last_on_grid * dt
    m_tail = int(math.ceil(m * tail / dt)) if tail > 1e-12 * max(1.0, t_f) else 0
    n_nodes = last_on_grid * m + m_tail + 1
    node_t = np.empty(n_nodes)
    for k in range(last_on_grid * m + 1):
        node_t[k] = k * (dt / m)
    for k in range(1, m_tail + 1):
        node_t[last_on_grid * m + k] = last_on_grid * dt + k * (tail / m_tail)
    node_t[n_nodes - 1] = t_f
    return node_t


@nb.njit(cache=True)
def _unit_profiles(s, p0, c0, lag, substeps, t_out, dt, t_f, settle, units, kappa):  # pragma: no cover - numba
    """The unit profiles ``units`` (n, 4, N) (e and its first three time derivatives at the sample times,
    settling included) and their residuals ``kappa`` (n,) = e(t_f + settle) of one motion's joints, from the
    parameters (n,) of its joints. e(0) = 1 at rest, law aimed at 0: every motion is ``goal + amplitude (e -
    offset)`` (:func:`_aim`). Joints of the paper's law with the same substep count are integrated side by side
    (:func:`unit_motions`); lagged joints one by one."""
    n_joints, n_samples = s.shape[0], t_out.shape[0]
    last_on_grid = int(math.floor(t_f / dt + 1e-9))
    has_tail = t_f - last_on_grid * dt > 1e-12 * max(1.0, t_f)
    n_move = last_on_grid + 1 + (1 if has_tail else 0)
    move = np.empty((n_joints, 4, n_move))
    done = np.zeros(n_joints, dtype=np.bool_)
    for j in range(n_joints):
        if done[j]:
            continue
        node_t = _movement_nodes(substeps[j], dt, t_f)
        if lag[j] > 0.0:
            buf = np.empty((node_t.shape[0], LAG_STATES))
            unit_motion_lag(node_t, s[j], p0[j], c0[j], s[j] / lag[j], buf, move[j, 0], move[j, 1], move[j, 2],
                            move[j, 3], substeps[j])  # fmt: skip
            done[j] = True
            continue
        group = np.empty(n_joints, dtype=np.int64)
        k = 0
        for jj in range(j, n_joints):
            if not done[jj] and lag[jj] == 0.0 and substeps[jj] == substeps[j]:
                group[k] = jj
                done[jj] = True
                k += 1
        scratch = np.empty((2, node_t.shape[0], k))
        unit_motions(node_t, s, p0, group[:k], scratch[0], scratch[1], move, substeps[j])
    for j in range(n_joints):
        e_f, v_f, a_f, j_f = (
            move[j, 0, n_move - 1],
            move[j, 1, n_move - 1],
            move[j, 2, n_move - 1],
            move[j, 3, n_move - 1],
        )
        order = settle_order(v_f, a_f, settle)
        kappa[j] = e_f + settle_travel(v_f, a_f, settle, order)
        unit = units[j]
        for k in range(n_samples):
            if k <= last_on_grid and (k < n_samples - 1 or settle == 0.0 and not has_tail):
                for c in range(4):
                    unit[c, k] = move[j, c, k]
            elif settle == 0.0:
                unit[0, k], unit[1, k], unit[2, k], unit[3, k] = e_f, v_f, a_f, j_f
            else:
                x = 1.0 if k == n_samples - 1 else min(1.0, (t_out[k] - t_f) / settle)  # the end exactly
                displacement, unit[1, k], unit[2, k], unit[3, k] = settle_sample(v_f, a_f, settle, order, x)
                unit[0, k] = e_f + displacement


@nb.njit(cache=True)
def _write_motion(units, kappa, b, start, goal, land, q, qd, qdd, qddd, aim, residual):  # pragma: no cover - numba
    """Batch entry b of the motion from the unit profiles of its joints: q = goal + amplitude (e - offset),
    which lands exactly when e ends at offset = kappa."""
    n_joints = start.shape[1]
    amplitude, offset = np.empty(n_joints), np.empty(n_joints)
    for j in range(n_joints):
        amplitude[j], offset[j] = _aim(kappa[j], start[b, j], goal[b, j], land)
        residual[b, j] = kappa[j]
        aim[b, j] = goal[b, j] - offset[j] * amplitude[j]
    for k in range(units.shape[2]):  # rows of the time-major outputs are contiguous
        for j in range(n_joints):
            q[b, k, j] = goal[b, j] + amplitude[j] * (units[j, 0, k] - offset[j])
            qd[b, k, j] = amplitude[j] * units[j, 1, k]
            qdd[b, k, j] = amplitude[j] * units[j, 2, k]
            qddd[b, k, j] = amplitude[j] * units[j, 3, k]


#: Unit profiles of recent single motions, keyed by every parameter but start and goal (see sample_motion).
_RECENT_PROFILES: dict[bytes, tuple[FloatArray, FloatArray]] = {}
#: Profiles kept at most (a 7-joint 1.3 s motion at 1 kHz takes 0.3 MB).
_MAX_RECENT_PROFILES = 64


@nb.njit(cache=True, nogil=True)
def _reach_kernel(
    first, last, start, goal, s, p0, c0, lag, substeps, t_out, dt, t_f, settle, land, q, qd, qdd, qddd, aim, residual
):  # noqa: E501  # pragma: no cover
    """Batch entries first ... last - 1, without the GIL (threads of :func:`mvreach.threads.share_out` share a
    batch)."""
    units, kappa = np.empty((start.shape[1], 4, t_out.shape[0])), np.empty(start.shape[1])
    for b in range(first, last):
        _unit_profiles(s[b], p0[b], c0[b], lag[b], substeps[b], t_out, dt, t_f, settle, units, kappa)
        _write_motion(units, kappa, b, start, goal, land, q, qd, qdd, qddd, aim, residual)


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
    if batch == 1:  # a control loop replans with the same settings: the unit profiles repeat exactly
        key = b"".join(v.tobytes() for v in (sigma, p0, c0, lag)) + struct.pack("3d", duration, settle, rate)
        profiles = _RECENT_PROFILES.get(key)
        if profiles is None:
            units, kappas = np.empty((n_joints, 4, t_out.shape[0])), np.empty(n_joints)
            _unit_profiles(
                sigma[0], p0[0], c0[0], lag[0], substeps[0], t_out, 1.0 / rate, duration, settle, units, kappas
            )
            if len(_RECENT_PROFILES) >= _MAX_RECENT_PROFILES:
                _RECENT_PROFILES.clear()
            profiles = _RECENT_PROFILES[key] = (units, kappas)
        _write_motion(profiles[0], profiles[1], 0, start, goal, land, q, qd, qdd, qddd, qbar, kappa)
    else:
        args = (np.ascontiguousarray(start), np.ascontiguousarray(goal), sigma, np.ascontiguousarray(p0),
                np.ascontiguousarray(c0), lag, substeps, t_out, 1.0 / rate, duration, settle, land,
                q, qd, qdd, qddd, qbar, kappa)  # fmt: skip
        share_out(_reach_kernel, batch, int(substeps.sum()) * t_out.shape[0] > PARALLEL_WORK, *args)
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
