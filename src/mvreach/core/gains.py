"""solve_gains(): every gain of eqs. 45-56 (k_i1..k_i5 and k0) on a time grid.

The gains are integrated in the dimensionless, ratio form of :mod:`mvreach.core.profile`, so nothing overflows or
turns into NaN even where the raw k underflow (``t_f / sigma`` of a few hundred and beyond): the raw gains
shrink like ``exp(-(t_f - t) / sigma)`` (Proposition 1) while the law's position gain stays finite.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array, as_vector, count, positive_per_joint, positive_scalar
from mvreach._recent import Recent
from mvreach.core.gain_tables import fill_lagged, fill_paper
from mvreach.core.p0_table import TABLE
from mvreach.core.profile import check_p0, lag_breakdown_message, lag_tau_step, tau_step
from mvreach.core.riccati import LAG_STATES
from mvreach.core.universal import LAGGED, PAPER, Curves, integrate_curves
from mvreach.core.weights import check_lag, check_lag_ratio, check_weights, dimensionless_weights, plain_vector

#: Fewest grid intervals solve_gains uses.
MIN_INTERVALS = 200
#: Most grid values (intervals x joints) per gain table: the tables take about 160 bytes per value.
MAX_GRID_VALUES = 2_000_000


#: The arrays of :class:`Gains` computed on first access (all at once, from one table function).
TABLES: tuple[str, ...] = (
    "k",
    "k0",
    "ratio_r",
    "ratio_p",
    "log_k2",
    "ratio_m",
    "ratio_w",
    "feedback",
    "feedback_rate",
    "feedforward",
    "feedforward_rate",
    "riccati",
)


def _table(name: str) -> property:
    def read(self: Gains) -> FloatArray:
        return self._computed[name]

    read.__doc__ = f"``{name}``: see the class docstring (computed on first access)."
    return property(read)


@dataclass(frozen=True, eq=False)
class Gains:
    """Gains of the minimum-variance law on a time grid.

    Every law is ``u = -K_e (q - qbar) - K_v qd - K_a qdd - f`` with the gains ``feedback`` = (K_e, K_v, K_a)
    and the goal-velocity term f = ``feedforward``; ``K_a = 0`` for the paper's law (lag 0), whose u is the
    joint acceleration. With ``lag > 0`` u is the command of the lagged plant ``d(qdd)/dt = (u - qdd) / lag``
    (docs/lag_law.md).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Times [s] from 0 to t_f, uniform.
    k : ndarray, shape (N, n, 5), or (N, n, 6) with lag > 0
        Raw gains k_i1..k_i5 of the value function (43) for every joint i. They shrink like
        ``exp(-(t_f - t) / sigma_i)`` and underflow to 0 for long horizons; the law uses the ratios below.
        With lag > 0: the coefficients of V in the error, of e^2, qd^2, qdd^2, e qd, e qdd and qd qdd
        (e = q - qbar, eq. L5).
    k0 : ndarray, shape (N,)
        The constant term k0 of (43) (eq. 50); with lag > 0 the constant of V written in q.
    sigma : ndarray, shape (n,)
        Variance scale factors.
    weights : ndarray, shape (2n,)
        ``diag(D)``, positions first.
    goal : ndarray, shape (2n,)
        Desired final state qbar: positions [rad], then velocities [rad/s].
    ratio_r, ratio_p : ndarray, shape (N, n)
        Dimensionless R = sigma k_i5 / k_i2 and Pn = sigma^2 (k_i1 k_i2 - k_i5^2 / 4) / k_i2^2.
    log_k2 : ndarray, shape (N, n)
        ``log(k_i2)``, finite where k_i2 underflows.
    ratio_m, ratio_w : ndarray, shape (N, n)
        Goal-velocity parts M of k_i4 / k_i2 and W of sigma k_i3 / k_i2 (see :mod:`mvreach.core.profile`).
        With lag > 0, ``ratio_r = 2 sigma^2 K_e`` (so :attr:`position_gain` keeps its meaning), ``log_k2`` is
        the log of the qd^2 coefficient, and ``ratio_p``, ``ratio_m``, ``ratio_w`` are 0.
    lag : ndarray, shape (n,)
        Lag [s] of the smooth-onset law; 0 for the paper's law.
    feedback, feedback_rate : ndarray, shape (N, n, 3)
        (K_e [1/s^2], K_v [1/s], K_a [1]) and their time derivatives (per second).
    feedforward, feedforward_rate : ndarray, shape (N, n)
        The goal-velocity term f [rad/s^2] of the law and its time derivative.
    riccati : ndarray, shape (N, n, 6)
        With lag > 0 the normalised Riccati states (Q11, Q12, Q13, Q22, Q23, log P33) of eq. L10; empty
        (shape (N, n, 0)) for lag 0.
    tables : callable
        Returns the dict of the arrays above (:data:`TABLES`); called once, on first access to any of them, so
        that planning a law costs little until its gains are read (:func:`solve_gains`).
    curves : Curves
        The universal curves the gains are read from (:mod:`mvreach.core.universal`): :class:`mvreach.FeedbackLaw`
        samples them at each call, so that it is built without reading the tables.
    """

    t: FloatArray
    sigma: FloatArray
    weights: FloatArray
    goal: FloatArray
    lag: FloatArray
    tables: Callable[[], dict[str, FloatArray]] = field(repr=False)
    curves: Curves = field(repr=False)

    @cached_property
    def _computed(self) -> dict[str, FloatArray]:
        arrays = self.tables()
        missing = set(TABLES) - set(arrays)
        if missing:
            raise ValueError(f"Gains.tables() must return every array of TABLES, missing {sorted(missing)}")
        return arrays

    k = _table("k")
    k0 = _table("k0")
    ratio_r = _table("ratio_r")
    ratio_p = _table("ratio_p")
    log_k2 = _table("log_k2")
    ratio_m = _table("ratio_m")
    ratio_w = _table("ratio_w")
    feedback = _table("feedback")
    feedback_rate = _table("feedback_rate")
    feedforward = _table("feedforward")
    feedforward_rate = _table("feedforward_rate")
    riccati = _table("riccati")

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return int(self.sigma.shape[0])

    @property
    def duration(self) -> float:
        """Movement time t_f [s]."""
        return float(self.t[-1])

    @property
    def position_gain(self) -> FloatArray:
        """``g_i = k_i5 / (2 sigma_i k_i2)`` [1/s^2], shape (N, n).

        The law is ``u = -g (q - qbar) - qd / sigma`` plus a goal-velocity term."""
        gain: FloatArray = self.ratio_r / (2.0 * self.sigma**2)
        return gain

    @property
    def velocity_gain(self) -> FloatArray:
        """``1 / sigma_i`` [1/s], shape (n,): the constant velocity gain of the law."""
        return 1.0 / self.sigma

    @cached_property
    def has_lag(self) -> bool:
        """True for the smooth-onset law (lag > 0)."""
        return bool((self.lag > 0.0).any())

    def proposition1_residual(self) -> FloatArray:
        """Relative residual of Proposition 1, shape (N, n).

        ``(k_i1 k_i2 - k_i5^2 / 4) / (d_i d_{n+i} exp(-(t_f - t) / sigma_i)) - 1``, computed in log space so
        that it stays meaningful where the raw gains underflow. With lag > 0 its analog (eq. L12):
        ``det P / (a_i b_i c_i exp(-(1/sigma_i + 2/lag_i)(t_f - t))) - 1``, which needs acceleration weights
        c_i > 0 (with c_i = 0, det P = 0 for all t). Computed from the normalised Riccati states, it loses
        digits where det P falls far below the product of P's diagonal, i.e. where
        ``(1/sigma_i + 2/lag_i)(t_f - t)`` is large (about 1e-9 at 10, 1e-5 at 20).
        """
        n = self.n_joints
        a, b = self.weights[:n], self.weights[n : 2 * n]
        tau = (self.t[-1] - self.t)[:, None] / self.sigma
        if self.has_lag:
            c = self.weights[2 * n :]
            if np.any(c <= 0.0):
                raise ValueError("the determinant invariant of the lag law needs acceleration weights > 0")
            q11, q12, q13, q22, q23, log_p33 = np.moveaxis(self.riccati, -1, 0)
            det_q = q11 * (q22 - q23**2) - q12 * (q12 - q23 * q13) + q13 * (q12 * q23 - q22 * q13)
            # dimensionless det P = C0 / P0 exp(-(1 + 2 s / lag) tau), C0 / P0 = b c / (a^2 s^6)
            log_lhs = 3.0 * log_p33 + np.log(det_q)
            log_rhs = np.log(b * c / (a**2 * self.sigma**6)) - (1.0 + 2.0 * self.sigma / self.lag) * tau
            residual: FloatArray = np.expm1(log_lhs - log_rhs)
            return residual
        # k1 k2 - k5^2/4 = k2^2 Pn / s^2
        log_lhs = 2.0 * self.log_k2 + np.log(self.ratio_p) - 2.0 * np.log(self.sigma)
        log_rhs = np.log(a * b) - tau
        relative: FloatArray = np.expm1(log_lhs - log_rhs)
        return relative


def check_goal(goal: ArrayLike, n_joints: int | None = None) -> tuple[FloatArray, FloatArray]:
    """Split ``goal`` (n,) positions or (2n,) positions+velocities into (positions, velocities)."""
    array = as_vector("goal", goal)
    if n_joints is None:
        return array, np.zeros_like(array)
    if array.shape[0] == n_joints:
        return array, np.zeros(n_joints)
    if array.shape[0] == 2 * n_joints:
        return array[:n_joints].copy(), array[n_joints:].copy()
    raise ValueError(
        f"goal must have n = {n_joints} positions or 2n = {2 * n_joints} positions and velocities, "
        f"got length {array.shape[0]}"
    )


def solve_gains(
    sigma: ArrayLike,
    duration: float,
    goal: ArrayLike,
    weights: ArrayLike | None = None,
    n_intervals: int | None = None,
    lag: ArrayLike = 0.0,
) -> Gains:
    """Integrate the gain equations 45-50 backward from their boundary conditions 51-56.

    Parameters
    ----------
    sigma : float or array_like, shape (n,)
        Variance scale factors sigma_i > 0. A scalar is shared by all joints (then ``n`` comes from
        ``goal``).
    duration : float
        Movement time t_f [s] > 0.
    goal : array_like, shape (n,) or (2n,)
        The law's target q-bar (the glossary's *target*): the positions [rad] it drives the joints toward,
        optionally followed by final velocities [rad/s] (eqs. 53-54). :func:`mvreach.reach` aims it beyond the
        landing goal for exact landing (``aim="goal"``, see :mod:`mvreach.core.rollout`).
        With an array ``sigma`` of length n, a length-2n goal is read as positions and velocities; with a
        scalar sigma, goal is positions only.
    weights : array_like, shape (2n,) or, with lag > 0, (3n,), optional
        ``diag(D)``, positions first; default :func:`mvreach.core.weights.default_weights`
        (:func:`mvreach.core.weights.check_weights` for the acceleration weights of the lag law).
    n_intervals : int, optional
        Number of uniform grid intervals. By default it is fine enough for fourth-order Runge-Kutta to be
        accurate to about 1e-9 relative (:func:`mvreach.core.profile.tau_step`), and at least 200.
    lag : float or array_like, shape (n,)
        Lag [s] >= 0 of the smooth-onset law (docs/lag_law.md); 0 is the paper's law. Goal velocities need
        lag 0.

    Returns
    -------
    Gains

    Examples
    --------
    >>> import mvreach as mr
    >>> gains = mr.solve_gains([0.2, 0.3], 0.8, goal=[0.5, 1.0])
    >>> gains.k.shape[1:], bool(abs(gains.proposition1_residual()).max() < 1e-8)
    ((2, 5), True)
    """
    key = _settings_key(sigma, weights, lag) if type(lag) is np.ndarray else None  # a plain lag: nothing remembered
    known = _RECENT_GAIN_SETTINGS.get(key) if key is not None else None
    if known is not None:  # these settings passed the checks before (a controller's): the goal and duration only
        s, d, lags, lagged = known[0].copy(), known[1].copy(), known[2].copy(), known[3]
        target, target_velocity = check_goal(goal, s.shape[0])
        t_f = positive_scalar("duration", duration)
        _check_goal_velocities(lagged, target_velocity)
    else:
        if isinstance(sigma, np.ndarray) and sigma.dtype == np.float64 and sigma.ndim == 1:
            sigma_array: FloatArray = sigma  # checked by positive_per_joint below (once, not twice)
        else:
            sigma_array = as_float_array("sigma", sigma)
        if sigma_array.ndim > 1 or sigma_array.shape == (0,):
            raise ValueError(f"sigma must be a scalar or shape (n,) with n >= 1, got shape {sigma_array.shape}")
        n_joints = int(sigma_array.shape[0]) if sigma_array.ndim == 1 else None
        target, target_velocity = check_goal(goal, n_joints)
        s = positive_per_joint("sigma", sigma_array, target.shape[0])
        t_f = positive_scalar("duration", duration)
        lags = check_lag(lag, target.shape[0])
        lagged = max(lags.tolist()) > 0.0  # check_lag: every lag >= 0
        if lagged:
            check_lag_ratio(lags, s)
        _check_goal_velocities(lagged, target_velocity)
        d = check_weights(weights, target.shape[0], lag=lags)
        if key is not None:
            _RECENT_GAIN_SETTINGS.keep(key, (s.copy(), d.copy(), lags.copy(), lagged))
    # the gains' tables are computed on first read, from these: copies where they are the caller's own arrays
    # (changing one after the call would otherwise change gains computed later; the target is copied into goal)
    if s is sigma:
        s = s.copy()
    if lags is lag:
        lags = lags.copy()
    if d is weights and d.flags.writeable:
        d = d.copy()
    return gains_of_checked(s, d, lags, t_f, target, target_velocity, n_intervals, lagged)


def gains_of_checked(
    s: FloatArray,
    d: FloatArray,
    lags: FloatArray,
    t_f: float,
    target: FloatArray,
    target_velocity: FloatArray | None = None,
    n_intervals: int | None = None,
    lagged: bool | None = None,
) -> Gains:
    """:func:`solve_gains` of settings that passed its checks: sigma ``s`` (n,), ``d`` = diag(D) (2n,) or (3n,),
    ``lags`` (n,) [s] (with lags, goal velocities zero), as :func:`mvreach.core.rollout.Rollout` checks them too,
    and the duration ``t_f`` [s] > 0 and ``target`` (n,) [rad] (``target_velocity`` (n,) [rad/s], default zero).
    What a controller of a checked problem calls, without checking its settings again. The gains keep ``s``,
    ``d`` and ``lags`` (not copied: the caller hands over arrays nothing else changes); ``lagged`` is whether
    some lag is > 0 (worked out if None)."""
    n = target.shape[0]
    if target_velocity is None:
        target_velocity = np.zeros(n)
    if lagged is None:
        lagged = max(lags.tolist()) > 0.0
    # Table path (the paper's law, P0 in the table's range, t_f / sigma within it): the curves are Lagrange
    # combinations of the P0 table's (mvreach.core.p0_table), so a new sigma integrates nothing.
    # Bank path: gains read the banked universal curves, one per (P0, C0, lag / sigma), integrated once to steady
    # state and reused by every duration and replan. Motions integrate the same ODE themselves (sampling.py:
    # one-off parameters, only t_f / sigma of it, on the sample nodes, without the GIL); tests/core/test_two_paths.py
    # checks that both agree to h^4.
    tabled = None if lagged else TABLE.curves(s, d, t_f)
    curves: Curves | None = None if tabled is None else tabled[0]
    breakdowns: FloatArray | None = None  # the tau where each lag curve breaks down, if any does
    banked = None if curves is not None else _banked_curves(s, d, lags, lagged, t_f)
    if banked is not None:
        curves, breakdowns, shortest_step = banked
    if n_intervals is not None:
        intervals = count("n_intervals", n_intervals, minimum=1)
    elif tabled is not None:
        intervals = max(MIN_INTERVALS, math.ceil(t_f / tabled[1]))
    else:
        if banked is None:  # integrated below with the accurate step (the banked curves were integrated with it)
            p0 = s**2 * d[:n] / d[n : 2 * n]
            shortest_step = float((s * (lag_tau_step(p0, lags / s) if lagged else tau_step(p0))).min())
        intervals = max(MIN_INTERVALS, math.ceil(t_f / shortest_step))
    if intervals * n > MAX_GRID_VALUES:
        raise ValueError(
            f"duration / sigma = {t_f / s.min():.3g} needs {intervals:,} grid intervals for accurate gains, "
            f"{intervals * n:,} values per table for {n} joint(s), more than {MAX_GRID_VALUES:,} (about "
            f"{MAX_GRID_VALUES * 160 / 2**30:.2g} GiB of gain tables); use a shorter duration, a larger sigma, or "
            "n_intervals for a coarser grid"
        )
    t = _time_grid(intervals, t_f)
    if curves is None:  # not bankable (extreme weights or lags): integrate the same curves on this grid
        p0, c0 = _dimensionless_weights(s, d, lagged)
        curves, breakdowns = integrate_curves(lagged, p0, c0, lags / s, (t_f / intervals) / s, intervals + 1)
    if lagged and breakdowns is not None and (t_f / s >= breakdowns * (1.0 - 1e-12)).any():
        j = int(np.argmax(t_f / s - breakdowns))
        broken_at = t_f / float(s[j]) - float(breakdowns[j])
        raise ValueError(lag_breakdown_message(float(s[j]), float(lags[j]), t_f, broken_at))
    return _banked_gains(t, s, d, target, target_velocity, lags, curves, lagged)


def _check_goal_velocities(lagged: bool, target_velocity: FloatArray) -> None:
    """``ValueError`` for goal velocities (n,) other than zero with a lag: the lag law of docs/lag_law.md ends at
    rest. (In Python floats: a numpy reduction took 1.5 us of a 15 us solve.)"""
    if lagged and any(target_velocity.tolist()):
        raise ValueError("goal velocities need lag = 0: the lag law of docs/lag_law.md ends at rest")


def _settings_key(sigma: object, weights: object, lag: object) -> bytes | None:
    """The key of :data:`_RECENT_GAIN_SETTINGS` for sigma and lag given as float64 arrays (n,) and weights as None or
    one (:func:`mvreach.core.weights.plain_vector`: a controller's, a problem's checked settings), None for any
    other arguments (checked every call)."""
    shape: tuple[int, ...] = getattr(sigma, "shape", ())
    if len(shape) != 1 or not (plain_vector(sigma, shape) and plain_vector(lag, shape)):
        return None
    if weights is None:
        return sigma.tobytes() + lag.tobytes()
    n = shape[0]
    if plain_vector(weights, (2 * n,)) or plain_vector(weights, (3 * n,)):
        return sigma.tobytes() + lag.tobytes() + weights.size.to_bytes(2, "little") + weights.tobytes()
    return None


#: The checked (sigma, weights, lag) of recent settings given as arrays (:func:`_settings_key`): a controller for a
#: new goal has its problem's checked settings, and their checks cost a third of solve_gains.
_RECENT_GAIN_SETTINGS: Recent[bytes, tuple[FloatArray, FloatArray, FloatArray, bool]] = Recent(64)


#: Recent time grids of the gains, read-only, by (intervals, t_f): a loop that replans at one duration (with a new
#: sigma each time) builds its grid once.
_RECENT_GRIDS: Recent[tuple[int, float], FloatArray] = Recent(64)


def _time_grid(intervals: int, duration: float) -> FloatArray:
    """The gains' uniform grid ``k duration / intervals``, k = 0 ... intervals, ending at ``duration`` exactly
    (read-only, shared by the gains of that grid)."""
    key = (intervals, duration)
    grid = _RECENT_GRIDS.get(key)
    if grid is None:
        grid = np.arange(intervals + 1, dtype=np.float64) * (duration / intervals)  # linspace, cheaper
        grid[-1] = duration
        grid.flags.writeable = False
        _RECENT_GRIDS.keep(key, grid)
    return grid


def _dimensionless_weights(s: FloatArray, d: FloatArray, lagged: bool) -> tuple[FloatArray, FloatArray]:
    """P0 and C0 (n,) of every joint (:func:`mvreach.core.weights.dimensionless_weights`), C0 = 0 without a lag:
    the paper's law has no acceleration state."""
    p0, c0 = dimensionless_weights(s, d)
    return p0, (c0 if lagged else np.zeros(s.shape[0]))


#: The banked curves of a parameter set (:func:`_banked_curves`): the curves, the tau (n,) where each lag curve
#: breaks down (None where none does) and the shortest of their steps [s] (sigma times the tau step).
BankedCurves = tuple[Curves, FloatArray | None, float]
#: Banked curves of recent parameter sets: (sigma, D, lag) bytes -> (their :data:`BankedCurves`, the t_f [s] they
#: cover).
_RECENT_CURVES: Recent[bytes, tuple[BankedCurves, float]] = Recent(256)


def _banked_curves(
    s: FloatArray, d: FloatArray, lags: FloatArray, lagged: bool, duration: float = math.inf
) -> BankedCurves | None:
    """Every joint's banked universal curve (:mod:`mvreach.core.universal`) for motions up to ``duration`` [s]
    long (a curve that is not steady by t_f / sigma is banked only that far), as :data:`BankedCurves`; None where
    a curve cannot be banked; ValueError for weights beyond :func:`mvreach.core.profile.check_p0`. Remembered per
    parameter set, so a control loop that replans with the same sigma, weights and lag looks nothing up twice."""
    key = s.tobytes() + d.tobytes() + lags.tobytes()
    found = _RECENT_CURVES.get(key)
    bank = LAGGED if lagged else PAPER
    if found is not None and found[0][0].array is bank.bank and duration <= found[1]:
        return found[0]
    p0, c0 = _dimensionless_weights(s, d, lagged)
    check_p0(p0, s, d)  # here, not per call: remembered parameter sets were checked when first seen
    keys = list(zip(p0.tolist(), c0.tolist(), (lags / s).tolist(), (duration / s).tolist(), strict=True))
    # the bank is emptied when full (memory cap), which makes offsets taken before stale: then every curve of
    # this parameter set is banked again in the fresh bank, so the gains never depend on what was banked before
    # (a dataset's shards are byte-identical whatever ran before them in the process)
    for _ in range(2):
        generation = bank.generation
        entries = [bank.entry(*key) for key in keys]
        table = bank.bank
        if None in entries:
            return None  # not bankable: integrate directly
        if bank.generation == generation:
            break
    else:
        return None  # emptied twice meanwhile (other threads): integrate directly
    offsets, rows, steps = (np.array(column) for column in zip(*entries, strict=True))
    # entries of older bank arrays are stale (the bank grows by concatenation): drop them, or each would
    # keep its own copy of the bank alive
    _RECENT_CURVES.drop_where(lambda value: value[0][0].array is not table)
    breakdowns = np.array([bank.breakdown(*key[:3]) for key in keys])
    banked = (Curves.single(table, offsets, rows, steps), breakdowns if np.isfinite(breakdowns).any() else None,
              float((s * steps).min()))  # fmt: skip
    _RECENT_CURVES.keep(key, (banked, duration))
    return banked


def _banked_gains(
    t: FloatArray,
    s: FloatArray,
    d: FloatArray,
    target: FloatArray,
    target_velocity: FloatArray,
    lags: FloatArray,
    curves: Curves,
    lagged: bool,
) -> Gains:
    """The gains from the universal curves (banked, tabled or integrated: see :func:`solve_gains`), computed on
    first read in one compiled pass; the direct integration of :func:`solve_gains` gives the same gains to about
    1e-9 (1e-8 from the P0 table)."""
    n = s.shape[0]
    size = t.shape[0]
    table_args = (*curves, t, s)
    goal = np.empty(2 * n)  # the tables read the target from here: the caller's goal may change after the call
    goal[:n], goal[n:] = target, target_velocity

    def tables() -> dict[str, FloatArray]:
        target, target_velocity = goal[:n], goal[n:]
        k0, feedback, rates = np.empty(size), np.empty((size, n, 3)), np.empty((size, n, 3))
        zeros = np.zeros((size, n))
        if lagged:
            k, riccati, log_k2 = np.empty((size, n, 6)), np.empty((size, n, LAG_STATES)), np.empty((size, n))
            fill_lagged(*table_args, d[:n], lags, target, k, k0, riccati, feedback, rates, log_k2)
            return {"k": k, "k0": k0, "ratio_r": 2.0 * s**2 * feedback[..., 0], "ratio_p": zeros, "log_k2": log_k2,
                    "ratio_m": zeros, "ratio_w": zeros, "feedback": feedback, "feedback_rate": rates,
                    "feedforward": zeros, "feedforward_rate": zeros, "riccati": riccati}  # fmt: skip
        k, ratios, ff = np.empty((size, n, 5)), np.empty((5, size, n)), np.empty((2, size, n))
        fill_paper(*table_args, d[:n], d[n:], target, target_velocity, k, k0, ratios, feedback, rates, ff)
        return {"k": k, "k0": k0, "ratio_r": ratios[0], "ratio_p": ratios[1], "log_k2": ratios[2],
                "ratio_m": ratios[3], "ratio_w": ratios[4], "feedback": feedback, "feedback_rate": rates,
                "feedforward": ff[0], "feedforward_rate": ff[1], "riccati": np.empty((size, n, 0))}  # fmt: skip

    # the fields set at once (the frozen __init__ sets each through object.__setattr__), has_lag known already
    gains = object.__new__(Gains)
    gains.__dict__.update(t=t, sigma=s, weights=d, goal=goal, lag=lags, tables=tables, curves=curves, has_lag=lagged)
    return gains
