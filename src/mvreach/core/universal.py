"""The universal gain profiles, integrated once per parameter set and cached in memory.

docs/method.md: in reverse dimensionless time tau = (t_f - t) / sigma the gains of a joint depend on tau
and on the dimensionless weights only (P0 = sigma^2 a / b for the paper's law; also C0 and the lag ratio for
the lag law, docs/lag_law.md), not on t_f. A movement of any duration uses the first t_f / sigma of one
curve. So each curve is integrated once, from tau = 0 until it reaches its steady state (the Riccati fixed
point, where the states change by less than 1e-13 relative per unit tau; or only up to the t_f / sigma the
motions so far need, if that comes first: :meth:`ProfileBank.entry`), with the one RK4 step
of :mod:`mvreach.core.rk4`, and kept in a bank. A gain at any tau is then a cubic Hermite interpolation
between two bank rows, with the exact slopes from the ODEs; past the steady state the states continue along
their last slope (constant for the ratios; linear for log P33 and for the goal-velocity parts M, W, whose
linearised flow is nilpotent there). Curves that would need more than :data:`MAX_ROWS` rows (extreme weight
ratios or lags far below sigma) are not banked: callers integrate them directly. The paper's law has a faster
source still, for P0 in its range: the P0 table (:mod:`mvreach.core.p0_table`), whose curves :func:`sample`
combines from their neighbours in ln P0 (:class:`Curves` says which curves, with which weights).

Columns of the paper's bank: R, Pn, L + tau/2, M, W and the integrals I_RR, I_RM, I_MM of
``exp(L) R R``, ``exp(L) R M``, ``exp(L) M M`` over tau, which give k0 (eq. 50) for any goal (see
:mod:`mvreach.core.profile`). Columns of the lag bank: Q11, Q12, Q13, Q22, Q23, log P33 (eq. L10).
"""

from __future__ import annotations

import math
import threading
from typing import NamedTuple

import numba as nb
import numpy as np

from mvreach._checks import FloatArray
from mvreach.core.hermite import cubic_hermite_kernel, cubic_hermite_slope_kernel
from mvreach.core.profile import BROKE_DOWN, lag_tau_step, tau_step
from mvreach.core.riccati import (
    LAG_STATES,
    lag_breaks_down,
    lag_log_det0,
    lag_projected,
    lag_rhs,
    lag_terminal,
    paper_rhs,
    riccati_rhs,
)
from mvreach.core.rk4 import rk4_step

#: Columns of the paper's bank.
PAPER_STATES = 8
#: Largest number of rows one curve may take; beyond it the caller integrates directly.
MAX_ROWS = 400_000
#: The banks are emptied when they would hold more than this many floats (64 MB).
MAX_BANK_FLOATS = 8_000_000
#: Relative change per unit tau below which a curve counts as steady.
_STEADY = 1e-13
#: Statuses of an integrated curve (BROKE_DOWN: see :func:`mvreach.core.riccati.lag_breaks_down`).
NOT_STEADY, STEADY = 0, 1


@nb.njit(cache=True, inline="always")
def _settles(lag_law, column):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """True for the columns that become constant at steady state (the ratios and the integrals); the log
    columns and the goal-velocity parts M, W keep a constant slope there."""
    return column < 5 if lag_law else column in (0, 1, 5, 6, 7)


@nb.njit(cache=True, inline="always")
def _advance(rhs, lag_law, inv_lag, log_det0, y, tau, h):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """One RK4 step of length h from tau: (the new states, the largest relative change per unit tau of the
    columns that settle: the steady test). Lag states are put back on their invariant after the step where lag /
    sigma needs it (:func:`mvreach.core.riccati.lag_on_invariant`, ``log_det0`` = ln(C0 / P0))."""
    new = rk4_step(rhs, y, h, tau, tau + 0.5 * h, tau + h, inv_lag)
    if lag_law:
        new = lag_projected(new, tau + h, log_det0, inv_lag)
    change = 0.0
    for c in range(len(y)):
        if _settles(lag_law, c):  # the change actually made (the ODE's rounding floor is ~1e-13)
            change = max(change, abs(new[c] - y[c]) / (h * max(1.0, abs(new[c]))))
    return new, change


@nb.njit(cache=True, inline="always")
def _paper_terminal(p0):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The paper's bank states at tau = 0: R = 0, Pn = P0, L = 0, M = -2, W = 0 and the integrals 0."""
    return 0.0, p0, 0.0, -2.0, 0.0, 0.0, 0.0, 0.0


@nb.njit(cache=True, inline="always")
def _earliest_steady(lag_law, p0, inv_lag):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The tau before which no curve counts as steady: the states start near P0 (P0 / lag^2 for the lag law)
    and grow at a rate of at least one, so tiny terminal values would pass the change test long before the
    fixed point."""
    start = p0 * inv_lag * inv_lag if lag_law else p0
    return 10.0 + max(0.0, -math.log(min(p0, 1.0))) + max(0.0, -math.log(min(start, 1.0)))


@nb.njit(cache=True)
def _integrate(lag_law, p0, c0, inv_lag, h, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Fill ``out`` (rows, k) from tau = 0 with step h until steady, full or broken down (lag law,
    :func:`mvreach.core.riccati.lag_breaks_down`); returns (rows filled, status)."""
    earliest = _earliest_steady(lag_law, p0, inv_lag)
    if lag_law:
        log_det0 = lag_log_det0(p0, c0)
        return _integrate_curve(lag_rhs, True, inv_lag, log_det0, lag_terminal(p0, c0, inv_lag), earliest, h, out)
    return _integrate_curve(paper_rhs, False, inv_lag, 0.0, _paper_terminal(p0), earliest, h, out)


@nb.njit(cache=True)
def integrate_paper_curve(p0, h, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Fill every row of ``out`` (rows, 8) with the paper's curve for P0 from tau = 0 with step h (no steady stop:
    the rows of the P0 table, :mod:`mvreach.core.p0_table`, align across P0)."""
    _integrate_curve(paper_rhs, False, 0.0, 0.0, _paper_terminal(p0), math.inf, h, out)


@nb.njit(cache=True, inline="always")
def _integrate_curve(rhs, lag_law, inv_lag, log_det0, y, earliest, h, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`_integrate` from the states ``y`` at tau = 0, with the right-hand side ``rhs``."""
    for c in range(len(y)):
        out[0, c] = y[c]
    for i in range(1, out.shape[0]):
        y, change = _advance(rhs, lag_law, inv_lag, log_det0, y, (i - 1) * h, h)
        if lag_law and lag_breaks_down(y):
            return i, BROKE_DOWN
        for c in range(len(y)):
            out[i, c] = y[c]
        if change < _STEADY and i > 10 and i * h > earliest:
            return i + 1, STEADY
    return out.shape[0], NOT_STEADY


@nb.njit(cache=True)
def steady_point(lag_law, p0, c0, inv_lag, h, max_steps, y):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Integrate the states the motion needs (R, Pn of the paper's law; Q and log P33 of the lag law) from
    tau = 0 with step h, keeping nothing, until they are steady as the bank decides it; they go to ``y``
    (2 or 6,). Returns the tau of the steady point, -1.0 if it takes more than ``max_steps`` steps, or
    -1 - tau where the lag states break down (:func:`mvreach.core.riccati.lag_breaks_down`) at tau."""
    earliest = _earliest_steady(lag_law, p0, inv_lag)
    if not lag_law:
        r, p = 0.0, p0
        for i in range(1, max_steps + 1):
            r_next, p_next = rk4_step(riccati_rhs, (r, p), h, 0.0, 0.0, 0.0, 0.0)
            change = max(abs(r_next - r) / max(1.0, abs(r_next)), abs(p_next - p) / max(1.0, abs(p_next))) / h
            r, p = r_next, p_next
            if change < _STEADY and i > 10 and i * h > earliest:
                y[0], y[1] = r, p
                return i * h
        return -1.0
    state, log_det0 = lag_terminal(p0, c0, inv_lag), lag_log_det0(p0, c0)
    for i in range(1, max_steps + 1):
        state, change = _advance(lag_rhs, True, inv_lag, log_det0, state, (i - 1) * h, h)
        if lag_breaks_down(state):
            return -i * h - 1.0
        if change < _STEADY and i > 10 and i * h > earliest:
            for c in range(LAG_STATES):
                y[c] = state[c]
            return i * h
    return -1.0


@nb.njit(cache=True)
def sample(lag_law, bank, offsets, weights, count, rows, h, tau, out, scratch, used=-1):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """States and their tau-slopes at ``tau`` from one curve: ``out`` (2, k) = (values, slopes).

    The curve is the weighted sum of the ``count`` curves of ``bank`` at ``offsets[:count]`` with ``weights``
    (rows aligned: one step h, ``rows`` rows each). A banked curve is one offset with weight 1; a curve of the
    P0 table (:mod:`mvreach.core.p0_table`) is the Lagrange combination of its neighbours in log P0. The slopes
    are the ODE's at the combined rows, the values the cubic Hermite interpolant between them. ``scratch``
    (2, k) holds the combined rows (so that nothing is allocated per call). Only the first ``used`` columns
    (all by default) are combined and written: their slopes must need no other column (the law takes 5 of the
    paper's 8, :func:`mvreach.core.gain_tables.law_gains`)."""
    columns = bank.shape[1] if used < 0 else used
    if lag_law:
        inv_lag = bank_inv_lag(bank, offsets[0])
        _sample_curve(lag_rhs, True, inv_lag, bank, offsets, weights, count, rows, h, tau, out, scratch, columns)
    else:
        _sample_curve(paper_rhs, False, 0.0, bank, offsets, weights, count, rows, h, tau, out, scratch, columns)


@nb.njit(cache=True, inline="always")
def _row(bank, offsets, weights, count, index, into, columns):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Row ``index`` of the combined curve, its first ``columns`` written to ``into`` (k,) (the bank's own row for a
    single curve of weight 1)."""
    if count == 1:
        return bank[offsets[0] + index]
    for c in range(columns):
        value = 0.0
        for m in range(count):
            value += weights[m] * bank[offsets[m] + index, c]
        into[c] = value
    return into


@nb.njit(cache=True, inline="always")
def _sample_curve(rhs, lag_law, inv_lag, bank, offsets, weights, count, rows, h, tau, out, scratch, columns):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`sample` with the right-hand side ``rhs`` of the curve's law: the cubic Hermite interpolant
    between two rows, with the exact slopes from the ODE."""
    position = tau / h
    index = int(position)
    if index >= rows - 1:  # steady: continue along the last slope
        last = _row(bank, offsets, weights, count, rows - 1, scratch[0], columns)
        tau_last = (rows - 1) * h
        d_last = rhs(last, tau_last, inv_lag)
        beyond = tau > tau_last * (1.0 + 1e-12)  # past a steady curve's end (not at the end of a grid curve)
        for c in range(columns):
            slope = 0.0 if beyond and _settles(lag_law, c) else d_last[c]
            out[0, c] = last[c] + (tau - tau_last) * slope
            out[1, c] = slope
        return
    y0 = _row(bank, offsets, weights, count, index, scratch[0], columns)
    y1 = _row(bank, offsets, weights, count, index + 1, scratch[1], columns)
    d0, d1 = rhs(y0, index * h, inv_lag), rhs(y1, (index + 1) * h, inv_lag)
    x = position - index
    for c in range(columns):
        out[0, c] = cubic_hermite_kernel(y0[c], d0[c], y1[c], d1[c], h, x)
        out[1, c] = cubic_hermite_slope_kernel(y0[c], d0[c], y1[c], d1[c], h, x)


@nb.njit(cache=True, inline="always")
def bank_inv_lag(bank, offset):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The lag curves keep ``s / lag`` in the row before their first (see :class:`ProfileBank`)."""
    return bank[offset - 1, 0]


_MISSING = (0, 0, 0.0, -math.inf)  # an entry that covers no horizon


class ProfileBank:
    """Banked universal curves of one law (the paper's, or the lag law), keyed by their dimensionless weights.

    A lag curve is stored behind a header row whose first entry is ``s / lag`` (the Riccati system needs it
    to give the slopes). Thread-safe: one lock guards additions.
    """

    def __init__(self, lag_law: bool) -> None:
        self.lag_law = lag_law
        self.columns = LAG_STATES if lag_law else PAPER_STATES
        self.bank = _empty_bank(self.columns)  # rows up to self._used are filled
        self._used = 1  # row 0 stays zero
        #: key -> (offset, rows, step, largest tau it may be read at), None where not bankable.
        self._entries: dict[tuple[float, ...], tuple[int, int, float, float] | None] = {}
        self._breakdowns: dict[tuple[float, ...], float] = {}
        self._lock = threading.Lock()
        #: Counts the times the bank was emptied: offsets taken before a change of generation are stale.
        self.generation = 0

    def entry(
        self, p0: float, c0: float = 0.0, lag_ratio: float = 0.0, horizon: float = math.inf
    ) -> tuple[int, int, float] | None:
        """(offset, rows, step) of the curve for P0 (and C0, lag / s), integrating it first if needed; None if
        it would not fit in :data:`MAX_ROWS` rows. A lag curve that breaks down is banked up to its last
        valid row; :meth:`breakdown` says where.

        With a finite ``horizon`` (the largest tau the caller reads: t_f / sigma) a curve not banked yet is
        integrated only that far if it is not steady by then, a fraction of the cost for short motions of a
        slow-settling curve (a lag law's: its step shrinks with lag / sigma); a later call that needs more
        integrates it again, further."""
        key = (p0, c0, lag_ratio)
        known, found = self._serves(key, horizon)
        if known:
            return found
        with self._lock:
            known, found = self._serves(key, horizon)  # added by another thread meanwhile
            if known:
                return found
            step = float(lag_tau_step(p0, lag_ratio) if self.lag_law else tau_step(p0))
            wanted = math.ceil(horizon / step) + 2 if horizon < math.inf else MAX_ROWS
            rows = min(4096, wanted)
            while True:
                block, used, status = _header_and_curve(self.lag_law, p0, c0, lag_ratio, step, rows)
                if status != NOT_STEADY or rows >= min(wanted, MAX_ROWS):
                    break
                rows = min(4 * rows, wanted, MAX_ROWS)
            if status == NOT_STEADY and rows >= MAX_ROWS:
                self._entries[key] = None
                return None
            needed = self._used + block.shape[0]
            if needed * self.columns > MAX_BANK_FLOATS or needed > self.bank.shape[0]:
                # full: start afresh in a new array (offsets taken before are stale)
                self.bank = _empty_bank(self.columns, 1 + block.shape[0])
                self._used, self._entries, self._breakdowns = 1, {}, {}
                self.generation += 1
                needed = 1 + block.shape[0]
            offset = self._used + 1
            self.bank[self._used : needed] = block
            self._used = needed
            if status == BROKE_DOWN:
                self._breakdowns[key] = used * step
            covered = (used - 1) * step if status == NOT_STEADY else math.inf  # a partial curve: read up to here
            self._entries[key] = (offset, used, step, covered)
            return offset, used, step

    def _serves(self, key: tuple[float, ...], horizon: float) -> tuple[bool, tuple[int, int, float] | None]:
        """(True, the entry or None where not bankable) if what is known of ``key`` serves tau up to ``horizon``;
        (False, None) if the curve must be integrated (further)."""
        found = self._entries.get(key, _MISSING)
        if found is None:
            return True, None
        return (True, found[:3]) if found[3] >= horizon else (False, None)

    def breakdown(self, p0: float, c0: float = 0.0, lag_ratio: float = 0.0) -> float:
        """The tau at which a banked lag curve breaks down (:func:`mvreach.core.riccati.lag_breaks_down`), or inf."""
        return self._breakdowns.get((p0, c0, lag_ratio), math.inf)


def _empty_bank(columns: int, rows: int = 1) -> FloatArray:
    """A bank array of :data:`MAX_BANK_FLOATS` floats (at least ``rows`` rows), row 0 zero and the rest unwritten:
    ``np.empty`` takes address space, not memory, so the pages are only used as curves fill them, and the bank
    never has to grow (a grown bank was copied whole: tens of milliseconds for a new curve in a full one)."""
    bank = np.empty((max(rows, MAX_BANK_FLOATS // columns), columns))
    bank[0] = 0.0
    return bank


PAPER = ProfileBank(lag_law=False)
LAGGED = ProfileBank(lag_law=True)


def _header_and_curve(
    lag_law: bool, p0: float, c0: float, lag_ratio: float, step: float, rows: int
) -> tuple[FloatArray, int, int]:
    """One curve behind its header row (``s / lag`` first, see :class:`ProfileBank`): (block, rows, status)."""
    columns = LAG_STATES if lag_law else PAPER_STATES
    block = np.zeros((rows + 1, columns))
    inv_lag = 1.0 / lag_ratio if lag_law else 0.0
    block[0, 0] = inv_lag
    used, status = _integrate(lag_law, p0, c0, inv_lag, step, block[1:])
    return block[: used + 1], used, status


class Curves(NamedTuple):
    """Every joint's universal curve as :func:`sample` reads it: joint j's curve is the sum over m < ``counts[j]``
    of ``weights[j, m]`` times the curve at ``offsets[j, m]`` of ``array`` (``rows[j]`` rows, tau step
    ``steps[j]``). A banked or integrated curve has one offset of weight 1."""

    array: FloatArray
    offsets: np.ndarray
    weights: FloatArray
    counts: np.ndarray
    rows: np.ndarray
    steps: FloatArray

    @classmethod
    def single(cls, array: FloatArray, offsets: np.ndarray, rows: np.ndarray, steps: FloatArray) -> Curves:
        """One curve per joint (offsets (n,)), each of weight 1."""
        n = offsets.shape[0]
        return cls(array, offsets.reshape(n, 1), np.ones((n, 1)), np.ones(n, dtype=np.int64), rows, steps)


def integrate_curves(
    lag_law: bool, p0: FloatArray, c0: FloatArray, lag_ratio: FloatArray, steps: FloatArray, rows: int
) -> tuple[Curves, FloatArray]:
    """Curves of several joints integrated with the given tau steps (n,) over ``rows`` rows (or until steady),
    laid out like a bank but not kept: (curves, breakdown tau (n,), inf where none),
    as :func:`mvreach.core.gains` samples them. For curves too long to bank, integrated on the time grid of the
    gains instead."""
    blocks = [np.zeros((1, LAG_STATES if lag_law else PAPER_STATES))]
    offsets, used_rows, breakdowns = [], [], []
    for j in range(p0.shape[0]):
        block, used, status = _header_and_curve(
            lag_law, float(p0[j]), float(c0[j]), float(lag_ratio[j]), float(steps[j]), rows
        )
        offsets.append(sum(b.shape[0] for b in blocks) + 1)
        used_rows.append(used)
        breakdowns.append(used * float(steps[j]) if status == BROKE_DOWN else math.inf)
        blocks.append(block)
    array = np.concatenate(blocks)
    curves = Curves.single(array, np.array(offsets), np.array(used_rows), np.asarray(steps, dtype=float))
    return curves, np.array(breakdowns)
