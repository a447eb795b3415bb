"""The steady-state tail of long motions: bounded time and memory for any t_f / sigma.

In reverse dimensionless time tau = (t_f - t) / sigma the gains of a joint settle on the Riccati fixed point
(for the paper's law R = 1/2, Pn = 1/16: a critically damped joint) after some tau_s that depends on the
dimensionless weights only (:func:`mvreach.core.universal.steady_point` finds it, with the bank's steady test:
a relative change below 1e-13 per unit tau). Before the switch time t_sw = t_f - sigma (tau_s + 1) the
motion obeys a linear ODE with constant coefficients, x' = A x for x = (e, de/dT, d2e/dT2) and T = t /
sigma, so it is propagated exactly from sample to sample with Phi = expm(A dt / sigma); Runge-Kutta integrates
only the last tau_s + 1 of dimensionless time. A joint then costs at most :data:`MAX_STEPS` Runge-Kutta steps
(about 60 ms and 16 bytes x steps of scratch per paper-law joint, 48 bytes per lagged joint) plus one 3x3
product per sample, whatever t_f / sigma is; a motion that would need more is refused with a ValueError
that says which parameter to change.
"""

from __future__ import annotations

import functools
import math

import numba as nb
import numpy as np
import scipy.linalg

from mvreach._checks import FloatArray
from mvreach.core.profile import MAX_P0, lag_breakdown_message, lag_tau_step_of, motion_tau_step_of
from mvreach.core.riccati import LAG_STATES
from mvreach.core.threads import one_blas_thread
from mvreach.core.universal import steady_point

#: Lagged joints with t_f / sigma above this look for a steady-state tail; shorter motions are integrated whole.
TAIL_MIN_TAU = 20.0
#: The same for joints of the paper's law. Their gains are steady (the test of
#: :func:`mvreach.core.universal.steady_point`) no earlier than tau = 109.6 for any P0: the states start at
#: R = 0 and approach the fixed point R = 1/2, Pn = 1/16, where the linearised system decays at rate 1/4, so
#: a relative change of 1e-13 takes about ln(1e13) / (1/4) = 120 (tests/core/test_long_motions.py scans P0
#: from 1e-14 to :data:`~mvreach.core.profile.MAX_P0`). Below this a search would find no tail, and cost as
#: much as integrating the motion (``sigma="auto"``'s distal joints, t_f / sigma of about 100).
PAPER_TAIL_MIN_TAU = 105.0
#: Most Runge-Kutta steps one joint's motion may take.
MAX_STEPS = 4_000_000


@nb.njit(cache=True, inline="always")
def integration_step_of(sigma, p0, lag):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`integration_steps` of one joint (floats), inside compiled kernels: the one rule."""
    return lag_tau_step_of(p0, lag / sigma) if lag > 0.0 else motion_tau_step_of(p0)


@nb.njit(cache=True)
def _integration_steps(sigma, p0, lag, steps):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`integration_step_of` of every joint of C-contiguous arrays of one shape into ``steps``."""
    flat_sigma, flat_p0, flat_lag, flat_steps = sigma.ravel(), p0.ravel(), lag.ravel(), steps.ravel()
    for i in range(flat_sigma.shape[0]):
        flat_steps[i] = integration_step_of(flat_sigma[i], flat_p0[i], flat_lag[i])


def integration_steps(sigma: FloatArray, p0: FloatArray, lag: FloatArray) -> FloatArray:
    """The accurate Runge-Kutta step in dimensionless time of every joint's motion
    (:func:`mvreach.core.profile.motion_tau_step_of`, :func:`mvreach.core.profile.lag_tau_step` for lagged joints);
    arrays of one shape."""
    sigma_c, p0_c, lag_c = (np.ascontiguousarray(a, dtype=np.float64) for a in (sigma, p0, lag))
    steps = np.empty(sigma_c.shape)
    _integration_steps(sigma_c, p0_c, lag_c, steps)
    return steps


def tails_wanted(sigma: FloatArray, p0: FloatArray, lag: FloatArray, duration: float, wanted: np.ndarray) -> bool:
    """Mark in ``wanted`` (B, n) the joints of parameters (B, n) that look for a tail in :func:`steady_tails`:
    t_f / sigma above :data:`PAPER_TAIL_MIN_TAU` (:data:`TAIL_MIN_TAU` for lagged joints), or more than
    :data:`MAX_STEPS` steps of their accurate step (:func:`integration_steps`: ``motion_tau_step_of``,
    ``lag_tau_step_of``). Returns whether any does. The thresholds are read here, at each call."""
    return bool(_tails_wanted(sigma, p0, lag, duration, wanted, PAPER_TAIL_MIN_TAU, TAIL_MIN_TAU))


@nb.njit(cache=True)
def _tails_wanted(sigma, p0, lag, duration, wanted, paper_min_tau, lag_min_tau):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover  # fmt: skip
    """:func:`tails_wanted`, compiled, with its two thresholds."""
    some = False
    for b in range(sigma.shape[0]):
        for j in range(sigma.shape[1]):
            span = duration / sigma[b, j]
            step = integration_step_of(sigma[b, j], p0[b, j], lag[b, j])
            wanted[b, j] = span > (lag_min_tau if lag[b, j] > 0.0 else paper_min_tau) or span / step > MAX_STEPS
            some = some or wanted[b, j]
    return some


def tail_free_duration(sigma: FloatArray, p0: FloatArray, lag: FloatArray) -> float:
    """A movement time t_f [s] up to which no joint of parameters (B, n) looks for a steady tail (:func:`steady_tails`
    then has none, and raises nothing): the rule of :func:`tails_wanted` solved for t_f, the smallest over the
    joints of sigma min(its threshold, :data:`MAX_STEPS` x step), less a relative 1e-9 for the rounding of that
    rule's quotients. For a replanning loop with one setting and new durations (a preset's natural one)."""
    threshold = np.where(lag > 0.0, TAIL_MIN_TAU, PAPER_TAIL_MIN_TAU)
    limit = sigma * np.minimum(threshold, MAX_STEPS * integration_steps(sigma, p0, lag))
    return float(limit.min()) * (1.0 - 1e-9)


def paper_tail_free(sigma: FloatArray, duration: float) -> bool:
    """Whether no joint of the paper's law (no lag) with variance scales ``sigma`` (accepted P0, any shape) looks
    for a steady tail at ``duration`` [s], by the rule of :func:`tails_wanted` without its per-joint pass: t_f /
    sigma at most :data:`PAPER_TAIL_MIN_TAU` for all, and the step count t_f / (sigma step) at most
    :data:`MAX_STEPS` even at the smallest step of any accepted P0 (the largest quotient is the smallest sigma's:
    rounded division is monotone). For a single motion's new settings (sigma="auto"'s), where the search costs
    more than the motion's other checks."""
    span_free = min(PAPER_TAIL_MIN_TAU, MAX_STEPS * _SMALLEST_TAU_STEP * (1.0 - 1e-9))
    return duration / float(sigma.min()) <= span_free


#: The paper's-law Runge-Kutta step [tau] at the largest accepted P0: the smallest step of any accepted joint.
_SMALLEST_TAU_STEP = float(motion_tau_step_of(MAX_P0))


#: The ``mats`` and ``times`` of :func:`steady_tails` without tails (empty, so shared).
_NO_TAIL_MATS, _NO_TAIL_TIMES = np.zeros((0, 3, 3, 3)), np.zeros((0, 3))


def no_tails(shape: tuple[int, ...]) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """What :func:`steady_tails` returns for parameters of ``shape`` (B, n) where no joint has a tail. A single
    motion's index (B = 1) is one array per joint count, shared by every call (sigma="auto" and a preset plan one
    motion after another, and a new array each time was a measurable part of a call): it is read, never written."""
    if shape[0] == 1:
        return _single_motion_no_tails(shape[1]), _NO_TAIL_MATS, _NO_TAIL_TIMES
    return np.full(shape, -1, dtype=np.int64), _NO_TAIL_MATS, _NO_TAIL_TIMES


@functools.lru_cache(maxsize=64)
def _single_motion_no_tails(n_joints: int) -> np.ndarray:
    """The tail index (1, n) of one motion of ``n_joints`` joints without tails, all -1 (shared, see no_tails)."""
    return np.full((1, n_joints), -1, dtype=np.int64)


def steady_tails(
    sigma: FloatArray, p0: FloatArray, c0: FloatArray, lag: FloatArray, duration: float, rate: float
) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """The steady-state tails of a batch of motions (parameters (B, n)).

    Returns
    -------
    index : ndarray of int64, shape (B, n)
        Row of the joint's tail in the two other arrays, or -1 where the joint is integrated whole.
    mats : ndarray, shape (K, 3, 3, 3)
        Per tail: Phi = expm(A dt / sigma), the propagator from the last sample before t_sw to t_sw, and the
        rows that give (d2e/dT2, d3e/dT3) from x (third row zero).
    times : ndarray, shape (K, 3)
        Per tail: t_sw [s], the largest Runge-Kutta step after it [s], and the index k_sw of the last sample
        at or before t_sw.

    Raises
    ------
    ValueError
        When a joint would need more than :data:`MAX_STEPS` Runge-Kutta steps, or its lag states break down
        before t = 0 (:func:`mvreach.core.riccati.lag_breaks_down`).
    """
    wanted = np.empty(sigma.shape, dtype=np.bool_)
    if not tails_wanted(sigma, p0, lag, duration, wanted):  # short motions (the usual case): no tails, at once
        return no_tails(sigma.shape)
    step = integration_steps(sigma, p0, lag)
    span = duration / sigma
    steps_needed = span / step
    index = np.full(sigma.shape, -1, dtype=np.int64)
    mats: list[FloatArray] = []
    times: list[list[float]] = []
    dt = 1.0 / rate
    # a tail depends on (sigma, P0, C0, lag) alone (duration and rate are shared): one per distinct joint, so a
    # batch of motions with one preset's settings computes its n tails once, not B n times
    keys = np.stack([sigma[wanted], p0[wanted], c0[wanted], lag[wanted]], axis=-1)
    distinct, first, which = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    rows, columns = np.nonzero(wanted)
    tail_of = np.full(distinct.shape[0], -1, dtype=np.int64)
    with one_blas_thread():  # the propagators' expm, without waking BLAS threads that would busy-wait after it
        for u in range(distinct.shape[0]):
            b, j = int(rows[first[u]]), int(columns[first[u]])
            tail = _tail(b, j, sigma, p0, c0, lag, step, span, steps_needed, duration, rate, dt)
            if tail is not None:
                tail_of[u] = len(mats)
                mats.append(tail[0])
                times.append(tail[1])
    index[rows, columns] = tail_of[np.ravel(which)]
    if not mats:
        return index, _NO_TAIL_MATS, _NO_TAIL_TIMES
    return index, np.array(mats), np.array(times)


def _tail(
    b: int,
    j: int,
    sigma: FloatArray,
    p0: FloatArray,
    c0: FloatArray,
    lag: FloatArray,
    step: FloatArray,
    span: FloatArray,
    steps_needed: FloatArray,
    duration: float,
    rate: float,
    dt: float,
) -> tuple[FloatArray, list[float]] | None:
    """The tail of joint ``j`` of motion ``b`` (its mats (3, 3, 3) and times (3,) of :func:`steady_tails`), or None
    where the joint is integrated whole."""
    s, h, lagged = float(sigma[b, j]), float(step[b, j]), bool(lag[b, j] > 0.0)
    inv_lag = s / float(lag[b, j]) if lagged else 0.0
    y = np.empty(LAG_STATES if lagged else 2)
    limit = int(min(MAX_STEPS, math.ceil(steps_needed[b, j])))
    tau_s = steady_point(lagged, float(p0[b, j]), float(c0[b, j]), inv_lag, h, limit, y)
    if tau_s < -1.0:  # the lag states broke down at -1 - tau_s, before t = 0 (limit <= span / h)
        raise ValueError(lag_breakdown_message(s, float(lag[b, j]), duration, span[b, j] + 1.0 + tau_s))
    if tau_s < 0.0 or tau_s + 1.0 >= span[b, j]:
        if steps_needed[b, j] > MAX_STEPS:
            raise ValueError(_too_stiff(b, j, s, float(lag[b, j]), float(p0[b, j]), steps_needed[b, j]))
        return None
    if lagged:
        q13, q23 = y[2], y[4]
        a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-q13, -q23, -(1.0 + inv_lag)]])
        rates = np.array([[0.0, 0.0, 1.0], [-q13, -q23, -(1.0 + inv_lag)], [0.0, 0.0, 0.0]])
    else:  # e'' = -(R/2) e - e', e''' = (Pn - R^2/4) e - (R/2) e' - e'' (profile.unit_motions)
        r, pn = y[0], y[1]
        a = np.array([[0.0, 1.0, 0.0], [-0.5 * r, -1.0, 0.0], [0.0, 0.0, 0.0]])
        rates = np.array([[-0.5 * r, -1.0, 0.0], [pn - 0.25 * r * r + 0.5 * r, 1.0 - 0.5 * r, 0.0], [0, 0, 0]])
    t_switch = duration - s * (tau_s + 1.0)
    k_switch = min(int(math.floor(t_switch * rate)), int(math.floor(duration * rate + 1e-9)))
    mats = np.stack([_expm(a, dt / s), _expm(a, (t_switch - k_switch * dt) / s), rates])
    return mats, [t_switch, s * h, float(k_switch)]


def _expm(a: FloatArray, tau: float) -> FloatArray:
    """expm(A tau) of a stable A: scipy's expm of A tau / 2^k, then k squarings that flush entries below 1e-250
    to zero (subnormal numbers would make a long step thousands of times slower, and are zero at this scale)."""
    squarings = max(0, math.ceil(math.log2(max(1.0, tau * float(np.abs(a).sum(axis=0).max())))))
    result: FloatArray = scipy.linalg.expm(a * (tau / 2.0**squarings))
    for _ in range(squarings):
        result = result @ result
        result[np.abs(result) < 1e-250] = 0.0
    return result


def _too_stiff(b: int, j: int, sigma: float, lag: float, p0: float, steps: float) -> str:
    where = f"joint {j}" + (f" of motion {b}" if b else "")
    cause = (
        f"lag = {lag:g} s is small against sigma = {sigma:g} (lag / sigma = {lag / sigma:g}); use a larger lag"
        if lag > 0.0
        else f"P0 = sigma^2 a / b = {p0:g} makes the law stiff; use a larger velocity weight"
    )
    return (
        f"{where} would need {steps:.3g} Runge-Kutta steps (more than {MAX_STEPS:,}) and its gains do not settle "
        f"before t = 0: {cause}, or a shorter duration"
    )
