"""Sampling the law's motion: the compiled kernel that fills a :class:`mvreach.core.motion.Motion`.

Every joint's noise-free motion is its amplitude times one universal profile (:mod:`mvreach.core.profile`), and
the settling phase (:mod:`mvreach.core.settle`) is linear in the state at t_f, so the kernel also aims each joint
for exact landing (the landing rule: :mod:`mvreach.core.rollout`).
"""

from __future__ import annotations

import functools
import math
import struct
from typing import NamedTuple

import numba as nb
import numpy as np

from mvreach._checks import FloatArray
from mvreach._recent import Recent
from mvreach.core import steady
from mvreach.core.lag_curves import CURVES, GAIN_COLUMNS, joints_key, lag_unit_final_state, lag_unit_profile
from mvreach.core.motion import Motion, motion_of, with_position_range
from mvreach.core.profile import MAX_P0, check_p0, lag_breakdown_message, unit_motions
from mvreach.core.settle import settle_order, settle_sample, settle_travel
from mvreach.core.steady import (
    MAX_STEPS,
    _tails_wanted,
    integration_step_of,
    integration_steps,
    no_tails,
    paper_tail_free,
    steady_tails,
    tail_free_duration,
)
from mvreach.core.threads import share_out
from mvreach.core.weights import dimensionless_weights

#: Smallest accepted ``1 - kappa``: below it the motion barely moves and landing is ill-posed.
_MIN_TRAVEL_FRACTION = 1e-6


def sample_times(duration: float, settle: float, rate: float) -> FloatArray:
    """Times ``k / rate`` up to ``duration + settle`` followed by that end time itself, shape (N,).

    The last interval is between :data:`MIN_LAST_INTERVAL` and 1 + :data:`MIN_LAST_INTERVAL` sample periods: a
    grid time closer to the end than that is left out (merged into the last interval), so that the end, at rest
    at the goal, stays the last sample. A last interval of 1e-12 s (``duration + settle`` just past a grid time)
    made interpolation, finite differences and nanosecond time stamps meaningless (issue 23). An end within 1.5
    sample periods gives the two samples 0 and the end.
    """
    end = duration + settle
    times = np.arange(int(sample_count(end, rate)), dtype=np.float64) / rate  # int(inf): OverflowError
    times[-1] = end
    return times


def sample_count(end: float, rate: float) -> float:
    """The number N of :func:`sample_times` up to ``end`` = duration + settle [s] at ``rate`` [Hz], without
    building them: an int, or ``inf`` where ``end x rate`` overflows."""
    periods = end * rate
    if not math.isfinite(periods):
        return math.inf
    return max(1, math.ceil(periods - MIN_LAST_INTERVAL)) + 1


#: Shortest last sample interval of :func:`sample_times`, in sample periods 1 / rate.
MIN_LAST_INTERVAL = 0.5


#: Largest output one call may allocate [bytes]: q, qd, qdd and qddd together.
MAX_OUTPUT_BYTES = 8 * 2**30


def check_output_size(end: float, rate: float, batch: int, n_joints: int, itemsize: int = 8) -> None:
    """Refuse, before allocating, a motion whose four output arrays would exceed :data:`MAX_OUTPUT_BYTES`."""
    samples = end * rate + 2.0
    size = 4.0 * samples * batch * n_joints * itemsize
    if not size <= MAX_OUTPUT_BYTES:  # also catches inf
        raise ValueError(
            f"duration + settle = {end:g} s at rate = {rate:g} Hz gives {samples:.3g} samples per joint: "
            f"{batch} motion(s) x {n_joints} joint(s) would take {size / 2**30:.3g} GiB, more than the "
            f"{MAX_OUTPUT_BYTES / 2**30:g} GiB a call may allocate; lower the rate or the duration, or split the batch"
        )


#: Integration steps (joints x samples x substeps) above which a batch is shared out over threads
#: (:func:`mvreach.core.threads.share_out`); below it the calling thread does all the work. Set above the
#: crossover that ``benchmarks/crossover.py`` measures (where threads start to gain: a few 7-joint motions of
#: their own sigma at 100 Hz).
PARALLEL_WORK = 25_000
#: Written joint samples that count as one integration step there: writing a motion from its unit profiles (a
#: preset's batch) costs this much less per sample than integrating it (the same script's second crossover).
SAMPLES_PER_STEP = 6


@nb.njit(cache=True, inline="always")
def _aim(kappa, start, goal, land):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(amplitude, offset) with q - goal = amplitude (e - offset) for the unit profile e of residual kappa.

    Landing aims at qbar = goal - kappa amplitude, which makes q(end) - goal = amplitude (kappa - kappa) = 0;
    the paper aims at the goal itself (offset 0)."""
    if land:
        travel = 1.0 - kappa
        return ((start - goal) / travel if travel > 0.0 else 0.0), kappa  # no travel: refused by _check_landing
    return start - goal, 0.0


@nb.njit(cache=True)
def _movement_nodes(t_start, first, h_max, dt, t_f, stride):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Integration nodes [s] from ``t_start`` to t_f, at most ``h_max`` apart, through every ``stride``-th sample
    time ``k dt`` for ``first <= k < t_f / dt`` (k - first a multiple of ``stride``) and t_f itself: (nodes, node
    index of each of those outputs, their columns k; t_f's is the last, ``floor(t_f / dt)`` or one more where t_f
    falls between samples). :func:`mvreach.core.profile.unit_motions` fills the samples between outputs."""
    last_on_grid = int(math.floor(t_f / dt + 1e-9))
    has_tail = t_f - last_on_grid * dt > 1e-12 * max(1.0, t_f)
    end_column = last_on_grid + (1 if has_tail else 0)
    n_out = (end_column - first + stride - 1) // stride + 1
    ends, columns = np.empty(n_out), np.empty(n_out, dtype=np.int64)
    for o in range(n_out):
        columns[o] = first + o * stride
        ends[o] = columns[o] * dt
    ends[n_out - 1], columns[n_out - 1] = t_f, end_column
    counts = np.empty(n_out, dtype=np.int64)
    previous, n_nodes = t_start, 1
    for o in range(n_out):
        counts[o] = max(0, int(math.ceil((ends[o] - previous) / h_max - 1e-9)))
        n_nodes += counts[o]
        previous = ends[o]
    node_t, outputs = np.empty(n_nodes), np.empty(n_out, dtype=np.int64)
    node_t[0], previous, i = t_start, t_start, 0
    for o in range(n_out):
        width = (ends[o] - previous) / max(1, counts[o])
        for c in range(1, counts[o]):
            node_t[i + c] = previous + c * width
        i += counts[o]
        node_t[i] = ends[o]
        outputs[o] = i
        previous = ends[o]
    return node_t, outputs, columns


@nb.njit(cache=True, inline="always")
def _group_step(s, p0, group, k):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The longest Runge-Kutta step [s] accurate for all the paper's-law joints ``group[:k]``: the shortest of their
    accurate steps (:func:`integration_step_of`) in seconds."""
    step = math.inf
    for jj in range(k):
        j = group[jj]
        step = min(step, s[j] * integration_step_of(s[j], p0[j], 0.0))
    return step


@nb.njit(cache=True)
def _steady_samples(mats, times, s, profile):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Samples 0 ... k_sw of a joint whose gains are steady before its switch time t_sw (see
    :func:`steady_tails`): exact propagation of the constant-gain motion, x(k + 1) = Phi x(k), into ``profile``
    (4, M). Returns the state (e, de/dT, d2e/dT2) at t_sw."""
    phi, to_switch, rates = mats[0], mats[1], mats[2]
    x, y = np.array([1.0, 0.0, 0.0]), np.empty(3)
    for k in range(int(times[2]) + 1):
        profile[0, k] = x[0]
        profile[1, k] = x[1] / s
        profile[2, k] = (rates[0, 0] * x[0] + rates[0, 1] * x[1] + rates[0, 2] * x[2]) / (s * s)
        profile[3, k] = (rates[1, 0] * x[0] + rates[1, 1] * x[1] + rates[1, 2] * x[2]) / (s * s * s)
        transition = to_switch if k == int(times[2]) else phi
        for r in range(3):
            y[r] = transition[r, 0] * x[0] + transition[r, 1] * x[1] + transition[r, 2] * x[2]
        x[:] = y
    return x


@nb.njit(cache=True, inline="always")
def _same(i, j, s, p0, c0, lag, substeps, tails):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Whether joints i and j have the same settings (so the same unit profile)."""
    if s[i] == s[j] and p0[i] == p0[j] and c0[i] == c0[j] and lag[i] == lag[j]:
        return substeps[i] == substeps[j] and tails[i] == tails[j]
    return False


@nb.njit(cache=True, inline="always")
def _twin(j, done, s, p0, c0, lag, substeps, tails):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """An earlier joint already integrated whose settings equal joint j's, or -1."""
    for i in range(j):
        if done[i] and _same(i, j, s, p0, c0, lag, substeps, tails):
            return i
    return -1


#: Fewest Runge-Kutta steps over a movement. A short one (t_f / sigma well below 1) barely moves: landing scales its
#: unit profile by 1 / (1 - kappa), its travel, down to :data:`_MIN_TRAVEL_FRACTION`, and so the integration's
#: error too. Its few steps of the accurate length (:func:`integration_step_of`) left errors of 5e-7 of the motion
#: (t_f / sigma = 0.07, a travel of 7e-6, 5 steps); 64 bring them below 1e-10 for a few dozen steps more.
MIN_MOVEMENT_NODES = 64


#: Cost of integrating k joints side by side on one node grid, in units of one joint alone: max(1 + LANE_FILL
#: (k - 1), LANE_COST k). One joint's steps are a chain of dependent operations that leaves the core mostly idle,
#: so a second and third joint run almost free; from about four on each joint costs its own work. Both are ratios
#: from timing :func:`_unit_profiles` with 1 to 7 joints of one substep count (benchmarks/lanes.py prints them).
LANE_FILL, LANE_COST = 0.13, 0.42


@nb.njit(cache=True, inline="always")
def _lanes_cost(k):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The cost of k joints side by side on one grid per node (:data:`LANE_FILL`, :data:`LANE_COST`)."""
    return max(1.0 + LANE_FILL * (k - 1), LANE_COST * k)


@nb.njit(cache=True)
def _side_by_side(j, done, s, p0, c0, lag, substeps, tails, group):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The paper's-law joints integrated side by side with joint j into ``group``, marked done: j itself, then the
    joints after it not yet done without a tail whose substep counts make the shared grid cheaper than their own
    (:func:`_lanes_cost`: a joint alone wastes most of the core). Returns (how many, the substep count of the
    grid, the largest of theirs: each joint is integrated with steps no longer than its own). A joint with a tail
    is integrated alone. A twin of an earlier joint (:func:`_same`: sigma="auto"'s shoulder and distal joints share
    one sigma) is not integrated again: the caller marks it done once its twin is (:func:`_twin`) and copies its
    twin's units afterwards."""
    n_joints = s.shape[0]
    done[j], group[0], k, grid = True, j, 1, substeps[j]
    if lag[j] != 0.0 or tails[j] >= 0:
        return k, grid
    # the other candidates: one joint per setting (a twin of an earlier joint is left to the caller, which marks it
    # done once its twin is integrated)
    candidate = np.zeros(n_joints, dtype=np.bool_)
    for jj in range(j + 1, n_joints):
        candidate[jj] = not done[jj] and lag[jj] == 0.0 and tails[jj] < 0
        for i in range(jj):
            candidate[jj] = candidate[jj] and not _same(i, jj, s, p0, c0, lag, substeps, tails)
    for jj in range(j + 1, n_joints):  # j's own substep count: always cheaper together
        if candidate[jj] and substeps[jj] == grid:
            group[k], done[jj], candidate[jj] = jj, True, False
            k += 1
    while True:  # then the other counts, largest first, while joining the grid costs less than a grid of their own
        count, lanes = -1, 0
        for jj in range(j + 1, n_joints):
            if candidate[jj] and substeps[jj] > count:
                count, lanes = substeps[jj], 0
            lanes += candidate[jj] and substeps[jj] == count
        if count < 0:
            return k, grid
        joined = max(grid, count)
        if joined * _lanes_cost(k + lanes) > grid * _lanes_cost(k) + count * _lanes_cost(lanes):
            return k, grid  # smaller counts cost less on their own still
        for jj in range(j + 1, n_joints):
            if candidate[jj] and substeps[jj] == count:
                group[k], done[jj], candidate[jj] = jj, True, False
                k += 1
        grid = joined


@nb.njit(cache=True)
def _unit_profiles(s, p0, c0, lag, substeps, tails, tail_mats, tail_times, curves, t_out, dt, t_f, settle, units, kappa):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover  # fmt: skip
    """The unit profiles ``units`` (n, 4, N) (e and its first three time derivatives at the sample times,
    settling included) and their residuals ``kappa`` (n,) = e(t_f + settle) of one motion's joints, from the
    parameters (n,) of its joints. e(0) = 1 at rest, law aimed at 0: every motion is ``goal + amplitude (e -
    offset)`` (:func:`_aim`). A joint whose settings equal an earlier joint's copies its profile; joints of the
    paper's law are integrated side by side on shared grids (:func:`unit_motions`, :func:`_side_by_side`); lagged joints
    one by one on their universal curves (:func:`mvreach.core.lag_curves.lag_unit_profile`; ``curves`` = (gains,
    mats, at) of :meth:`mvreach.core.lag_curves.KeptCurves.offsets`, ``at[j, 0]`` -1 where joint j's curve is
    built here). Paper's-law joints with ``tails[j] >= 0`` have a steady-state
    tail (:func:`steady_tails`, row ``tails[j]`` of ``tail_mats``, ``tail_times``): exact propagation up to
    their switch time, Runge-Kutta only after it.

    Motion path: the Riccati states are integrated here over the motion's own nodes, not read from the bank of
    :mod:`mvreach.core.universal` that the gains use: a motion needs only t_f / sigma of a curve (the bank holds
    it to steady state, tau of about 40-200), batches and datasets bring one-off (sigma, D, lag) by the thousand,
    and this kernel runs without the GIL on worker threads while the bank is a locked Python structure. Same
    right-hand side and RK4 step; tests/core/test_two_paths.py checks that both paths agree to h^4."""
    n_joints, n_samples = s.shape[0], t_out.shape[0]
    last_on_grid = int(math.floor(t_f / dt + 1e-9))
    has_tail = t_f - last_on_grid * dt > 1e-12 * max(1.0, t_f)
    n_move = last_on_grid + 1 + (1 if has_tail else 0)
    # the movement's columns straight into the units where they fit (the samples up to t_f, then t_f itself as the
    # next column, which the settling samples overwrite after reading it); else beside them (an end merged into
    # the last grid sample before t_f)
    direct = n_move <= n_samples
    move = units if direct else np.empty((n_joints, 4, n_move))
    state = np.zeros((n_joints, 3))  # (e, de/dT, d2e/dT2) where each joint's integration starts
    state[:, 0] = 1.0  # at rest at t = 0; joints with a tail start from their switch state instead
    done = np.zeros(n_joints, dtype=np.bool_)
    t_move = np.empty(n_move)  # the times of move's columns: the samples up to t_f, and t_f
    for k in range(n_move):
        t_move[k] = k * dt
    t_move[n_move - 1] = t_f
    for j in range(n_joints):
        if done[j]:
            continue
        twin = _twin(j, done, s, p0, c0, lag, substeps, tails)
        if twin >= 0:  # a joint with the same settings (a preset's group): its twin's units, copied below
            done[j] = True
            continue
        group = np.empty(n_joints, dtype=np.int64)
        k, grid = _side_by_side(j, done, s, p0, c0, lag, substeps, tails, group)
        t_start, first, h_max = 0.0, 0, dt / grid
        if tails[j] >= 0:
            times = tail_times[tails[j]]
            state[j] = _steady_samples(tail_mats[tails[j]], times, s[j], move[j])
            t_start, first, h_max = times[0], int(times[2]) + 1, times[1]
        if lag[j] > 0.0:
            start = (state[j, 0], state[j, 1], state[j, 2])
            lag_unit_profile(s[j], p0[j], c0[j], lag[j], t_start, start, t_move, move[j], first, curves, j)
            done[j] = True
            continue
        # one substep per sample and no tail: the nodes may skip samples, through every stride-th one; a short
        # movement takes at least MIN_MOVEMENT_NODES steps
        skips = grid == 1 and tails[j] < 0
        h_node = min(_group_step(s, p0, group, k) if skips else h_max, (t_f - t_start) / MIN_MOVEMENT_NODES)
        stride = max(1, int(math.floor(h_node / dt + 1e-9))) if skips else 1
        node_t, outputs, columns = _movement_nodes(t_start, first, h_node, dt, t_f, stride)
        scratch = np.empty((2, node_t.shape[0], k))
        unit_motions(node_t, s, p0, group[:k], state, scratch[0], scratch[1], move, outputs, columns, dt)
    for j in range(n_joints):
        twin = _twin(j, done, s, p0, c0, lag, substeps, tails)
        if twin >= 0:  # the same settings: the same unit profile, settling included
            kappa[j] = kappa[twin]
            units[j] = units[twin]
            continue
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
                if not direct:
                    for c in range(4):
                        unit[c, k] = move[j, c, k]
            elif settle == 0.0:
                unit[0, k], unit[1, k], unit[2, k], unit[3, k] = e_f, v_f, a_f, j_f
            else:
                x = 1.0 if k == n_samples - 1 else min(1.0, (t_out[k] - t_f) / settle)  # the end exactly
                displacement, unit[1, k], unit[2, k], unit[3, k] = settle_sample(v_f, a_f, settle, order, x)
                unit[0, k] = e_f + displacement


@nb.njit(cache=True)
def _aim_joints(kappa, b, start, goal, land, target, residual, amplitude, offset):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The law's target and the residuals of batch entry b ((B, n) arrays), and the joints' amplitude and offset
    (n,) (:func:`_aim`), from their residuals kappa (n,)."""
    for j in range(start.shape[1]):
        amplitude[j], offset[j] = _aim(kappa[j], start[b, j], goal[b, j], land)
        residual[b, j] = kappa[j]
        target[b, j] = goal[b, j] - offset[j] * amplitude[j]


#: Largest finite float32: float32 outputs beyond it would hold inf.
_FLOAT32_MAX = float(np.finfo(np.float32).max)


@nb.njit(cache=True, inline="always")
def _position(goal, amplitude, e, offset):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The position [rad] of a joint whose unit profile is at ``e``: the one expression of :func:`_write_motion`
    and its position range (so that the range holds the written values to the bit)."""
    return goal + amplitude * (e - offset)


#: Samples of a block of :func:`_unit_range`.
_RANGE_LANES = 8


@nb.njit(cache=True, nogil=True)
def _unit_range(units, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The smallest and largest unit position e of each joint over the samples after the first, ``out`` (n, 2),
    from the unit profiles ``units`` (n, 4, N) (the first sample of a motion is its start, written as given).
    Blocks of :data:`_RANGE_LANES` samples at once, one running extreme per lane (a loop of fixed length without
    a carried dependence, which the compiler vectorizes), then over the lanes and the samples left over."""
    low, high = np.empty(_RANGE_LANES), np.empty(_RANGE_LANES)
    for j in range(units.shape[0]):
        row = units[j, 0, 1:]
        low[:], high[:] = math.inf, -math.inf
        blocks = row.shape[0] // _RANGE_LANES
        for b in range(blocks):
            for i in range(_RANGE_LANES):
                value = row[b * _RANGE_LANES + i]
                low[i] = value if value < low[i] else low[i]
                high[i] = value if value > high[i] else high[i]
        lowest, highest = low.min(), high.max()
        for k in range(blocks * _RANGE_LANES, row.shape[0]):
            lowest, highest = min(lowest, row[k]), max(highest, row[k])
        out[j, 0], out[j, 1] = lowest, highest


@nb.njit(cache=True)
def _write_motion(units, kappa, b, start, goal, land, q, qd, qdd, qddd, target, residual, e_range, q_range):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover - numba
    """Batch entry b of the motion from the unit profiles of its joints: q = goal + amplitude (e - offset),
    which lands when e ends at offset = kappa (to rounding). The first sample is the start, bit for bit.
    Returns False when a value overflowed (inf or NaN).

    With ``q_range`` (not None) also the smallest and largest position of each joint over the motion into
    ``q_range[b]`` (n, 2), in q's dtype, from ``e_range`` (n, 2) (:func:`_unit_range` of ``units``) and the start
    (batches: a single motion's warning reads its few positions again, which costs less): the position is a
    monotone function of e in rounded arithmetic (a subtraction, a product and a sum, each rounded to nearest, as
    is the cast to float32), so its extremes over the samples are the positions of e's extremes, to the bit."""
    n_joints = start.shape[1]
    amplitude, offset = np.empty(n_joints), np.empty(n_joints)
    _aim_joints(kappa, b, start, goal, land, target, residual, amplitude, offset)
    check = 0.0  # stays 0 unless a value is inf or NaN (0 x inf is NaN)
    # float32 outputs: the largest magnitude too, as a finite float64 may overflow float32 (the loop is
    # unswitched on this flag, so float64 outputs pay nothing for it)
    narrow, peak = q.itemsize < 8, 0.0
    q_b, qd_b, qdd_b, qddd_b, goal_b = q[b], qd[b], qdd[b], qddd[b], goal[b]
    for k in range(units.shape[2]):  # rows of the time-major outputs are contiguous
        for j in range(n_joints):
            # locals, not reads of what was just stored: the check then waits on no store (a third faster)
            a = amplitude[j]
            x0 = _position(goal_b[j], a, units[j, 0, k], offset[j])
            x1, x2, x3 = a * units[j, 1, k], a * units[j, 2, k], a * units[j, 3, k]
            q_b[k, j], qd_b[k, j], qdd_b[k, j], qddd_b[k, j] = x0, x1, x2, x3
            check += 0.0 * (x0 + x1 + x2 + x3)
            if narrow:
                peak = max(peak, max(abs(x0), abs(x1), abs(x2), abs(x3)))
    for j in range(n_joints):  # e(0) = 1 exactly: the start as given, not within rounding of it
        q_b[0, j] = start[b, j]
    if q_range is None:
        return check == 0.0 and peak <= _FLOAT32_MAX
    for j in range(n_joints):
        lowest = highest = start[b, j]
        if units.shape[2] > 1:
            ends = (_position(goal_b[j], amplitude[j], e_range[j, 0], offset[j]),
                    _position(goal_b[j], amplitude[j], e_range[j, 1], offset[j]))  # fmt: skip
            lowest, highest = min(lowest, ends[0], ends[1]), max(highest, ends[0], ends[1])
        q_range[b, j, 0], q_range[b, j, 1] = lowest, highest
    return check == 0.0 and peak <= _FLOAT32_MAX


def _shared_times(duration: float, settle: float, rate: float) -> FloatArray:
    """:func:`sample_times`, read-only and remembered for a few timings: the motions of single plans share them
    (their ``t``; a change in place would change every motion of that timing, so none is allowed)."""
    key = (duration, settle, rate)
    times = _RECENT_TIMES.get(key)
    if times is None:
        times = sample_times(duration, settle, rate)
        times.flags.writeable = False
        _RECENT_TIMES.keep(key, times)
    return times


#: Read-only sample times of recent single motions' timings (see _shared_times).
_RECENT_TIMES: Recent[tuple[float, float, float], FloatArray] = Recent(8)


#: Unit profiles, residuals and sample times of recent single motions, keyed by every parameter but start and
#: goal (see sample_motion).
#: At most 8 (a 7-joint 1.3 s motion at 1 kHz takes 0.3 MB): a control loop's or an evaluation's few durations. More
#: keep megabytes alive, and the motion of a new duration is then written into memory that left the caches long
#: ago (64 made the human preset's p50 for a new goal about 5 % slower, its unit profiles' kernel 15 %).
#: Kept only from the second time a key comes (:func:`_kept_profiles`): sigma="auto" and a preset's natural duration
#: bring a new key every call, and keeping those filled the caches with profiles no call read again.
_RECENT_PROFILES: Recent[bytes, tuple[FloatArray, FloatArray, FloatArray]] = Recent(8)
#: Keys of :data:`_RECENT_PROFILES` seen once (see _kept_profiles).
_SEEN_PROFILES: Recent[bytes, bool] = Recent(64)


def _kept_profiles(
    key: bytes, profiles: tuple[FloatArray, FloatArray, FloatArray]
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``profiles`` of a single motion, kept in :data:`_RECENT_PROFILES` if their key came before (a control loop's
    replanning: its second call keeps them, the next ones read them); a key seen for the first time is only noted,
    so that the profiles' memory is free for the next call's, still warm in the caches."""
    if _SEEN_PROFILES.get(key) is None:
        _SEEN_PROFILES.keep(key, True)
        return profiles
    return _RECENT_PROFILES.keep(key, profiles)


@nb.njit(cache=True, nogil=True)
def _reach_kernel(  # type: ignore[no-untyped-def]
    first,
    last,
    start,
    goal,
    s,
    p0,
    c0,
    lag,
    substeps,
    tails,
    tail_mats,
    tail_times,
    curves,
    t_out,
    dt,
    t_f,
    settle,
    land,
    q,
    qd,
    qdd,
    qddd,
    target,
    residual,
    finite,
    q_range,
):  # noqa: E501  # pragma: no cover
    """Batch entries first ... last - 1, without the GIL (threads of :func:`mvreach.core.threads.share_out` share a
    batch)."""
    units, kappa = np.empty((start.shape[1], 4, t_out.shape[0])), np.empty(start.shape[1])
    e_range = np.empty((start.shape[1], 2))
    for b in range(first, last):
        _unit_profiles(s[b], p0[b], c0[b], lag[b], substeps[b], tails[b], tail_mats, tail_times, curves, t_out, dt,
                       t_f, settle, units, kappa)  # fmt: skip
        _unit_range(units, e_range)
        finite[b] = _write_motion(units, kappa, b, start, goal, land, q, qd, qdd, qddd, target, residual, e_range,
                                  q_range)  # fmt: skip


@nb.njit(cache=True, nogil=True)
def _profiles_kernel(first, last, rows, s, p0, c0, lag, substeps, tails, tail_mats, tail_times, curves, t_out, dt, t_f, settle, units, kappas, e_ranges):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover  # fmt: skip
    """The unit profiles of the batch entries ``rows[first:last]`` into ``units[first:last]``, their residuals and
    their ranges (:func:`_unit_range`), without the GIL (one per distinct setting of a batch, see
    :func:`sample_motion`)."""
    for u in range(first, last):
        b = rows[u]
        _unit_profiles(s[b], p0[b], c0[b], lag[b], substeps[b], tails[b], tail_mats, tail_times, curves, t_out, dt,
                       t_f, settle, units[u], kappas[u])  # fmt: skip
        _unit_range(units[u], e_ranges[u])


@nb.njit(cache=True, nogil=True)
def _write_kernel(first, last, which, units, kappas, e_ranges, start, goal, land, q, qd, qdd, qddd, target, residual, finite, q_range):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover  # fmt: skip
    """Batch entries first ... last - 1 from the unit profiles ``units[which[b]]``, without the GIL."""
    for b in range(first, last):
        u = which[b]
        finite[b] = _write_motion(units[u], kappas[u], b, start, goal, land, q, qd, qdd, qddd, target, residual,
                                  e_ranges[u], q_range)  # fmt: skip


def _horizons(duration: float, sigma: FloatArray, tails: np.ndarray, tail_times: FloatArray) -> FloatArray:
    """The tau up to which the joints of one motion (parameters (1, n)) read their curves: t_f / sigma, or from
    a steady tail's switch time t_sw on, (t_f - t_sw) / sigma."""
    if not tail_times.size:  # no tails (the usual case)
        horizon: FloatArray = duration / sigma[0]
        return horizon
    switch = tail_times[np.maximum(tails[0], 0), 0]
    horizon = (duration - np.where(tails[0] >= 0, switch, 0.0)) / sigma[0]
    return horizon


@functools.lru_cache(maxsize=64)
def _built_here(n_joints: int) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """The ``curves`` argument of :func:`_unit_profiles` where every lag joint's curve is built in the kernel (a
    batch's: its threads do not share the kept curves). One per joint count, shared by every call: the kernels
    read it, never write it."""
    return _NO_GAINS, _NO_MATS, np.full((n_joints, 2), -1, dtype=np.int64)


@functools.lru_cache(maxsize=64)
def _no_acceleration_weights(n_joints: int) -> FloatArray:
    """C0 (1, n) of a motion without acceleration weights, all 0 (shared as :func:`_built_here`'s arrays are)."""
    return np.zeros((1, n_joints))


_NO_GAINS, _NO_MATS = np.empty((0, GAIN_COLUMNS)), np.empty((0, 3, 3))


def substeps_per_sample(
    sigma: FloatArray, p0: FloatArray, rate: float, lag: FloatArray | None = None, tails: np.ndarray | None = None
) -> np.ndarray:
    """Runge-Kutta steps per sample interval so that every step is accurate
    (:func:`mvreach.core.steady.integration_steps`). Joints with a steady-state tail (``tails >= 0``) choose their
    steps after the switch themselves (1 here); a sample interval that would need more than
    :data:`mvreach.core.steady.MAX_STEPS` steps is a ValueError naming ``rate``."""
    substeps = np.empty(sigma.shape, dtype=np.int64)
    most = _substeps(sigma, p0, _NO_LAG if lag is None else lag, _NO_TAIL_ROWS if tails is None else tails,
                     1.0 / rate, substeps)  # fmt: skip
    if not most <= MAX_STEPS:
        raise ValueError(
            f"rate = {rate:g} Hz is too low for sigma = {sigma.min():g}: one sample interval would need "
            f"{most:.3g} Runge-Kutta steps (more than {MAX_STEPS:,}); sample faster and keep every k-th sample"
        )
    return substeps


#: The ``lag`` and ``tails`` of :func:`_substeps` when there are none.
_NO_LAG, _NO_TAIL_ROWS = np.zeros((0, 0)), np.zeros((0, 0), dtype=np.int64)


@nb.njit(cache=True)
def _substeps(sigma, p0, lag, tails, period, substeps):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`substeps_per_sample` of parameters (B, n) into ``substeps`` (B, n), each at least 1; returns the
    most steps any joint's sample interval needs (NaN if some count is NaN). ``lag`` and ``tails`` of shape (0, 0)
    are none (zero lag, no tail); ``period`` = 1 / rate [s]."""
    most = -math.inf
    for b in range(sigma.shape[0]):
        for j in range(sigma.shape[1]):
            lag_j = lag[b, j] if lag.shape[0] else 0.0
            step = integration_step_of(sigma[b, j], p0[b, j], lag_j)
            count = np.ceil(period / (sigma[b, j] * step) - 1e-9)  # a float: math.ceil's int64 would overflow
            if tails.shape[0] and tails[b, j] >= 0:
                count = 1.0
            most = math.nan if math.isnan(count) or math.isnan(most) else max(most, count)
            substeps[b, j] = max(count, 1.0) if count <= MAX_STEPS else 1
    return most


def _prepare(
    start: FloatArray, duration: float, settle: float, rate: float, sigma: FloatArray, weights: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(P0, C0, sample times) of a batch, after the checks of :func:`check_p0` and :func:`check_output_size`."""
    p0, c0 = _checked_weights(start, duration, settle, rate, sigma, weights)
    return p0, c0, sample_times(duration, settle, rate)


def _checked_weights(
    start: FloatArray, duration: float, settle: float, rate: float, sigma: FloatArray, weights: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """(P0, C0) of a batch after the checks of :func:`_prepare`, without the sample times; remembered for a few
    joints' (sigma, weights) (a preset's, a control loop's), copies handed out."""
    small = sigma.size <= 64
    key = struct.pack("3q", *sigma.shape, weights.shape[-1]) + sigma.tobytes() + weights.tobytes() if small else b""
    found = _RECENT_WEIGHTS.get(key) if small else None
    if found is None:
        found = dimensionless_weights(sigma, weights)
        check_p0(found[0], sigma, weights)
        if small:
            _RECENT_WEIGHTS.keep(key, found)
    check_output_size(duration + settle, rate, start.shape[0], start.shape[1])
    return found[0].copy(), found[1].copy()


#: (P0, C0) of recent (sigma, weights) of a few joints, checked (see _checked_weights).
_RECENT_WEIGHTS: Recent[bytes, tuple[FloatArray, FloatArray]] = Recent(64)


def accurate_step(sigma: FloatArray, weights: FloatArray, lag: FloatArray) -> FloatArray:
    """The accurate Runge-Kutta step [s] of every joint, (B, n): sigma times its dimensionless step
    (:func:`mvreach.core.steady.integration_steps`), a time below which the motion has no detail."""
    step: FloatArray = sigma * integration_steps(sigma, dimensionless_weights(sigma, weights)[0], lag)
    return step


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
    single: bool = False,
) -> Motion:
    """Batched motion (B, N, n) for checked arguments: start, goal, sigma, lag (B, n), weights (B, 2n | 3n); with
    ``single`` (B = 1) the one motion (N, n), ``Motion.first()`` of it without the batch made first.

    Raises ``ValueError`` when landing is asked for (``land``) and the law would move a joint less than
    :data:`_MIN_TRAVEL_FRACTION` of the way (too short a duration for its sigma).
    """
    batch, n_joints = start.shape
    target = np.empty((batch, n_joints))
    kappa = np.empty((batch, n_joints))
    finite = np.empty(batch, dtype=np.bool_)
    q_range: FloatArray | None = None  # a batch's: each joint's smallest and largest position
    if batch == 1:  # a control loop replans with the same settings: the unit profiles repeat exactly
        units, kappas, t_out = _single_profiles(start, duration, settle, rate, sigma, weights, lag)
        outputs: list[FloatArray] = [np.empty((1, t_out.shape[0], n_joints), dtype=dtype) for _ in range(4)]
        q, qd, qdd, qddd = outputs
        finite[0] = _write_motion(units, kappas, 0, start, goal, land, q, qd, qdd, qddd, target, kappa, None, None)
    else:
        q_range = np.empty((batch, n_joints, 2), dtype=dtype)
        # motions with the same settings (a preset's batch) have the same unit profiles: integrated once each
        keys = np.concatenate([sigma, weights, lag], axis=1)
        # one setting for the whole batch (a preset's), found without sorting: its parameters from the first row
        # alone (the others are the same numbers, so are their checks and errors)
        one_setting = bool((keys == keys[:1]).all())
        rows_of = slice(0, 1) if one_setting else slice(None)
        sigma_p, lag_p = sigma[rows_of], lag[rows_of]
        p0, c0, t_out = _prepare(start, duration, settle, rate, sigma_p, weights[rows_of])
        tails, tail_mats, tail_times = steady_tails(sigma_p, p0, c0, lag_p, duration, rate)
        substeps = substeps_per_sample(sigma_p, p0, rate, lag_p, tails)
        # computed in float64 anyway, stored in dtype
        outputs = [np.empty((batch, t_out.shape[0], n_joints), dtype=dtype) for _ in range(4)]
        postures = (np.ascontiguousarray(start), np.ascontiguousarray(goal))
        parameters = (sigma_p, np.ascontiguousarray(p0), np.ascontiguousarray(c0), lag_p, substeps, tails, tail_mats,
                      tail_times, _built_here(n_joints), t_out, 1.0 / rate, duration, settle)  # fmt: skip
        work = int(substeps.sum()) * t_out.shape[0] * (batch if one_setting else 1)  # the whole batch's steps
        if one_setting:
            first, which = np.zeros(1, dtype=np.int64), np.zeros(batch, dtype=np.int64)
        else:
            first, which = np.unique(keys, axis=0, return_index=True, return_inverse=True)[1:]
        if first.shape[0] <= batch // 2:
            units = np.empty((first.shape[0], n_joints, 4, t_out.shape[0]))
            kappas, e_ranges = np.empty((first.shape[0], n_joints)), np.empty((first.shape[0], n_joints, 2))
            rows = first.astype(np.int64)
            share_out(_profiles_kernel, rows.shape[0], work * rows.shape[0] > PARALLEL_WORK * batch, rows,
                      *parameters, units, kappas, e_ranges)  # fmt: skip
            share_out(_write_kernel, batch, batch * n_joints * t_out.shape[0] > PARALLEL_WORK * SAMPLES_PER_STEP,
                      np.ravel(which).astype(np.int64), units, kappas, e_ranges, *postures, land, *outputs, target,
                      kappa, finite, q_range)  # fmt: skip
        else:
            share_out(_reach_kernel, batch, work > PARALLEL_WORK, *postures, *parameters, land, *outputs, target,
                      kappa, finite, q_range)  # fmt: skip
    _check_landing(start, goal, duration, sigma, lag, land, kappa, finite)
    q, qd, qdd, qddd = outputs
    if single:
        return motion_of(t_out, q[0], qd[0], qdd[0], qddd[0], target[0], sigma[0], duration, settle, lag[0],
                         weights[0], None, joint_names)  # fmt: skip
    motion = motion_of(t_out, q, qd, qdd, qddd, target, sigma, duration, settle, lag, weights, None, joint_names)
    return motion if q_range is None else with_position_range(motion, q_range)


def _settings_key(sigma: FloatArray, weights: FloatArray, lag: FloatArray) -> bytes:
    """The key of :data:`_RECENT_JOINTS`: a single motion's settings (1, n), with their lengths (the bytes of
    settings of other joint counts may run alike)."""
    return struct.pack("2q", sigma.shape[-1], weights.shape[-1]) + sigma.tobytes() + weights.tobytes() + lag.tobytes()


def _profiles_key(settings: bytes, duration: float, settle: float, rate: float) -> bytes:
    """The key of :data:`_RECENT_PROFILES`: a single motion's :func:`_settings_key` and its timing."""
    return settings + struct.pack("3d", duration, settle, rate)


class _Joints(NamedTuple):
    """What a single motion's settings give at any duration, checked (:func:`_single_joints`)."""

    #: P0 and C0 (1, n) (:func:`dimensionless_weights`; :func:`mvreach.core.profile.check_p0` passed).
    p0: FloatArray
    c0: FloatArray
    #: lag / sigma (n,).
    lag_ratio: FloatArray
    #: Every joint has a lag (its curve is walked whatever the rate: no substeps).
    lagged: bool
    #: t_f [s] up to which no joint has a steady tail (:func:`mvreach.core.steady.tail_free_duration`); None
    #: until the settings come again (a stream of new settings, sigma="auto"'s, does not pay for it).
    tail_free: float | None
    #: :func:`mvreach.core.lag_curves.joints_key` of the joints (their kept curves' key), None without a lag.
    curves_key: bytes | None


def _single_joints(key: bytes, sigma: FloatArray, weights: FloatArray, lag: FloatArray) -> _Joints:
    """:class:`_Joints` of one motion's settings (1, n), remembered by their :func:`_settings_key` ``key``: a
    replanning loop's settings, planned for new durations and goals."""
    found = _RECENT_JOINTS.get(key)
    if found is None:
        p0, c0 = dimensionless_weights(sigma, weights)
        check_p0(p0, sigma, weights)
        lag_ratio, lags = lag[0] / sigma[0], lag.ravel().tolist()
        curves_key = joints_key(p0[0], c0[0], lag_ratio) if any(lags) else None
        found = _RECENT_JOINTS.keep(key, _Joints(p0, c0, lag_ratio, min(lags) > 0.0, None, curves_key))
    elif found.tail_free is None:  # the settings again: now their tail-free duration pays
        found = _RECENT_JOINTS.keep(key, found._replace(tail_free=tail_free_duration(sigma, found.p0, lag)))
    return found


#: :class:`_Joints` of recent single motions' settings.
_RECENT_JOINTS: Recent[bytes, _Joints] = Recent(64)


def _known_tail_free(joints: _Joints, sigma: FloatArray, duration: float) -> bool:
    """Whether no joint of one motion's settings (``sigma`` (1, n)) has a steady tail at ``duration`` [s], without
    the search: the record of the settings says so, or they have no lag and
    :func:`mvreach.core.steady.paper_tail_free` holds."""
    if joints.tail_free is not None:
        return duration <= joints.tail_free
    return joints.curves_key is None and paper_tail_free(sigma, duration)


def _single_tails(
    joints: _Joints, sigma: FloatArray, lag: FloatArray, duration: float, rate: float
) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """:func:`mvreach.core.steady.steady_tails` of one motion, at once where its duration is tail-free."""
    if _known_tail_free(joints, sigma, duration):
        return no_tails(sigma.shape)
    return steady_tails(sigma, joints.p0, joints.c0, lag, duration, rate)


def _single_profiles(
    start: FloatArray,
    duration: float,
    settle: float,
    rate: float,
    sigma: FloatArray,
    weights: FloatArray,
    lag: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(unit profiles (n, 4, N), residuals kappa (n,), sample times (N,)) of one motion (parameters (1, n)),
    remembered by every parameter but start and goal."""
    settings = _settings_key(sigma, weights, lag)
    key = _profiles_key(settings, duration, settle, rate)
    profiles = _RECENT_PROFILES.get(key)
    if profiles is None:
        n_joints = sigma.shape[1]
        paper = None  # new settings of the paper's law: their checks in one compiled call, no record
        if _RECENT_JOINTS.get(settings) is None and weights.shape[1] == 2 * n_joints:
            paper = _new_paper_settings(duration, rate, sigma, weights, lag)
        joints = None if paper is not None else _single_joints(settings, sigma, weights, lag)  # _prepare's order
        check_output_size(duration + settle, rate, 1, n_joints)
        t_out = _shared_times(duration, settle, rate)
        if joints is None:
            assert paper is not None
            p0, substeps = paper
            c0 = _no_acceleration_weights(n_joints)  # p0 * 0: P0 is finite and positive here
            tails, tail_mats, tail_times = no_tails(sigma.shape)
            curves = _built_here(n_joints)
        else:
            p0, c0 = joints.p0, joints.c0
            tails, tail_mats, tail_times = _single_tails(joints, sigma, lag, duration, rate)
            # lag joints walk their curves whatever the rate: substeps only for the paper's law
            lagged = joints.lagged
            substeps = np.ones(sigma.shape, np.int64) if lagged else substeps_per_sample(sigma, p0, rate, lag, tails)
            if joints.curves_key is not None:  # some joint has a lag
                horizons = _horizons(duration, sigma, tails, tail_times)
                curves = CURVES.offsets(p0[0], c0[0], joints.lag_ratio, horizons, joints.curves_key)
            else:
                curves = _built_here(n_joints)
        units, kappas = np.empty((n_joints, 4, t_out.shape[0])), np.empty(n_joints)
        parameters = (sigma[0], p0[0], c0[0], lag[0], substeps[0], tails[0], tail_mats, tail_times, curves)
        _unit_profiles(*parameters, t_out, 1.0 / rate, duration, settle, units, kappas)
        profiles = _kept_profiles(key, (units, kappas, t_out))
    return profiles


def _new_paper_settings(
    duration: float, rate: float, sigma: FloatArray, weights: FloatArray, lag: FloatArray
) -> tuple[FloatArray, np.ndarray] | None:
    """(P0, substeps) (1, n) of new settings (1, n) of the paper's law (no lag, no acceleration weights) whose
    joints have no steady tail, checked in one compiled call (:func:`_paper_settings`) instead of the records of
    :func:`_single_joints` (sigma="auto" brings new settings every call); None for anything else (a lag, a P0 out
    of range, a tail, too many substeps), which the general path then plans or refuses with its messages, in its
    order."""
    n_joints = sigma.shape[1]
    p0, substeps = np.empty((1, n_joints)), np.empty((1, n_joints), dtype=np.int64)
    thresholds = (steady.PAPER_TAIL_MIN_TAU, steady.TAIL_MIN_TAU)  # read at each call, as tails_wanted does
    if not _paper_settings(sigma, weights, lag, duration, 1.0 / rate, *thresholds, p0, substeps):
        return None
    return p0, substeps


@nb.njit(cache=True)
def _paper_settings(sigma, weights, lag, duration, period, paper_min_tau, lag_min_tau, p0, substeps):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover - numba
    """Whether settings (1, n) with weights (1, 2n) are the paper's law (no lag) with every P0 accepted
    (:func:`mvreach.core.profile.check_p0`), no joint looking for a steady tail (the rule of
    :func:`mvreach.core.steady.tails_wanted`, its thresholds given) and at most MAX_STEPS substeps per sample
    (:func:`_substeps`); P0 (:func:`dimensionless_weights`, the same operations in the same order: the same bits)
    into ``p0`` and the substeps into ``substeps`` (1, n)."""
    n = sigma.shape[1]
    for j in range(n):
        if lag[0, j] != 0.0:
            return False
        p0[0, j] = sigma[0, j] * sigma[0, j] * weights[0, j] / weights[0, n + j]
        if not 0.0 < p0[0, j] <= MAX_P0:  # NaN fails too
            return False
    if _tails_wanted(sigma, p0, lag, duration, np.empty(sigma.shape, dtype=np.bool_), paper_min_tau, lag_min_tau):
        return False
    return _substeps(sigma, p0, _NO_LAG, _NO_TAIL_ROWS, period, substeps) <= MAX_STEPS


def _single_residuals(
    start: FloatArray,
    duration: float,
    settle: float,
    rate: float,
    sigma: FloatArray,
    weights: FloatArray,
    lag: FloatArray,
) -> FloatArray:
    """The residuals kappa (n,) of :func:`_single_profiles`, to the bit. Where every joint has a lag and none a
    steady tail, without the profiles: a lag joint's state at t_f does not depend on the sample times
    (:mod:`mvreach.core.lag_curves`), so the kernel walks its curve to t_f and writes nothing else."""
    settings = _settings_key(sigma, weights, lag)
    profiles = _RECENT_PROFILES.get(_profiles_key(settings, duration, settle, rate))
    if profiles is not None:
        return profiles[1]
    joints = _single_joints(settings, sigma, weights, lag)  # the checks of sample_motion, in its order
    if joints.lagged:
        check_output_size(duration + settle, rate, 1, sigma.shape[1])
        # tail-free as the record knows it, else by the search of the tails (what _single_tails does, as a yes/no)
        tail_free = _known_tail_free(joints, sigma, duration)
        if tail_free or max(steady_tails(sigma, joints.p0, joints.c0, lag, duration, rate)[0].ravel().tolist()) < 0:
            kappas = np.empty(sigma.shape[1])
            curves = CURVES.offsets(
                joints.p0[0], joints.c0[0], joints.lag_ratio, duration / sigma[0], joints.curves_key
            )
            _lag_residuals(sigma[0], joints.p0[0], joints.c0[0], lag[0], curves, duration, settle, kappas)
            return kappas
    return _single_profiles(start, duration, settle, rate, sigma, weights, lag)[1]


@nb.njit(cache=True)
def _lag_residuals(s, p0, c0, lag, curves, t_f, settle, kappa):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The residuals kappa (n,) of :func:`_unit_profiles` for lagged joints without steady tails, from each joint's
    state at t_f alone (:func:`mvreach.core.lag_curves.lag_unit_final_state`: the same walk along its curve, the
    same bits)."""
    done = np.ones(s.shape[0], dtype=np.bool_)
    no_tails = np.full(s.shape[0], -1, dtype=np.int64)
    for j in range(s.shape[0]):
        twin = _twin(j, done, s, p0, c0, lag, no_tails, no_tails)
        if twin >= 0:
            kappa[j] = kappa[twin]
            continue
        e_f, v_f, a_f = lag_unit_final_state(s[j], p0[j], c0[j], lag[j], t_f, curves, j)
        kappa[j] = e_f + settle_travel(v_f, a_f, settle, settle_order(v_f, a_f, settle))


def landing_target(
    start: FloatArray,
    goal: FloatArray,
    duration: float,
    settle: float,
    rate: float,
    sigma: FloatArray,
    weights: FloatArray,
    lag: FloatArray,
    land: bool,
) -> FloatArray:
    """The law's target q-bar (n,) of :func:`sample_motion`'s motion for one start and goal ((1, n), checked
    arguments as there), to the bit, without writing the motion: what a controller needs of the plan."""
    kappas = _single_residuals(start, duration, settle, rate, sigma, weights, lag)
    target, kappa = _aimed(kappas, start, goal, land)
    _check_landing(start, goal, duration, sigma, lag, land, kappa, _ONE_FINITE)
    result: FloatArray = target[0]
    return result


@nb.njit(cache=True)
def _aimed(kappas, start, goal, land):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(target, residuals) (1, n) of one motion ((1, n) postures) from its residuals kappa (n,):
    :func:`_aim_joints`, its arrays made here (four numpy allocations less in Python)."""
    n = start.shape[1]
    target, residual = np.empty((1, n)), np.empty((1, n))
    _aim_joints(kappas, 0, start, goal, land, target, residual, np.empty(n), np.empty(n))
    return target, residual


#: The finite flags of one motion whose values were not written (:func:`landing_target`), read-only.
_ONE_FINITE = np.ones(1, dtype=np.bool_)
_ONE_FINITE.flags.writeable = False


def _check_landing(
    start: FloatArray,
    goal: FloatArray,
    duration: float,
    sigma: FloatArray,
    lag: FloatArray,
    land: bool,
    kappa: FloatArray,
    finite: np.ndarray,
) -> None:
    """ValueError where the lag states broke down, landing is impossible, or the motion overflowed."""
    if kappa.size <= 64:  # a single motion's few joints: the usual all-clear in Python floats, at once
        values = kappa.ravel().tolist()
        landable = not land or 1.0 - max(values) >= _MIN_TRAVEL_FRACTION  # (1 - k, rounded, falls with k)
        if all(map(math.isfinite, values)) and landable and all(finite.tolist()):
            return
    if not math.isfinite(float(kappa.sum())):  # the lag states broke down (riccati.lag_breaks_down)
        b, j = (int(i[0]) for i in np.nonzero(~np.isfinite(kappa)))
        raise ValueError(lag_breakdown_message(float(sigma[b, j]), float(lag[b, j]), duration))
    refused = (1.0 - kappa < _MIN_TRAVEL_FRACTION) if land else np.zeros(kappa.shape, dtype=bool)
    if refused.any():
        b, j = (int(i[0]) for i in np.nonzero(refused))  # the first refused joint names its own sigma
        where = f" (motion {b}, joint {j})" if kappa.shape[0] > 1 else (f" (joint {j})" if kappa.shape[1] > 1 else "")
        raise ValueError(
            f"duration = {duration:g} s is too short for sigma = {float(sigma[b, j]):g}{where}: the law would move "
            "the arm less "
            f"than {_MIN_TRAVEL_FRACTION:g} of the way, so it cannot land at the goal; use a longer duration, "
            "a larger settle or aim='paper'"
        )
    if not finite.all():
        b = int(np.argmin(finite))
        raise ValueError(
            f"start and goal are too large for sigma = {sigma[b].min():g}: the motion's velocities, accelerations "
            f"and jerks (the amplitude |start - goal| = {np.abs(start[b] - goal[b]).max():g} times about "
            "1 / sigma^3) overflow the output's float type; use smaller positions or a larger sigma"
        )
