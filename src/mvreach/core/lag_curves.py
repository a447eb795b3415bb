"""The lag law's motion from its universal curve: gains and closed-loop transition matrices on a fixed tau grid.

A joint of the lag law moves along one universal curve of (P0, C0, lag / sigma) (docs/lag_law.md, eq. L14): the
closed loop is linear, ``x' = A(tau) x`` with ``x = (e, s qd, s^2 qdd)`` in forward dimensionless time, and its
coefficients depend on the time to go tau = (t_f - t) / sigma only. So its curve is integrated once on the grid
``tau_i = i h`` from tau = 0, with the step of the bank (:func:`mvreach.core.profile.lag_tau_step`), and what a
motion needs of it is kept per row (:func:`build_curve`):

- the gains ``Q13``, ``Q23`` and their tau-slopes (``gains``, (R, 4)), read by cubic Hermite interpolation;
- the RK4 step of the closed loop over each interval as a 3 x 3 matrix (``mats``, (R, 3, 3)): ``mats[i]`` takes
  the state at ``tau_{i+1}`` to the state at ``tau_i`` (one step forward in time). The last one has the gains of
  the last row at all stages: past a steady curve's end the loop has constant coefficients.

A motion of any duration then costs one RK4 step from tau_f to the grid, one 3 x 3 product per grid row, and a
quintic Hermite interpolation per sample, vectorized over the samples (:func:`lag_profile`): no Riccati
integration. The same functions run inside the batch kernels, which build a joint's curve on the spot
(:func:`lag_unit_profile`), and on curves kept by :data:`CURVES` for single motions; a kept curve and one built on
the spot hold the same bits, so a motion does not depend on what was planned before it. A new setting costs the
curve's integration once (its Riccati system, with the invariant of :func:`mvreach.core.riccati.lag_on_invariant`,
plus the gains and matrices: about 1.4 x the integration alone).
"""

from __future__ import annotations

import math
import operator
import threading

import numba as nb
import numpy as np

from mvreach._checks import FloatArray
from mvreach._recent import Recent
from mvreach.core.hermite import (
    cubic_hermite_kernel,
    cubic_hermite_slope_kernel,
    cubic_hermite_weights_kernel,
    quintic_hermite_weights_kernel,
)
from mvreach.core.profile import BROKE_DOWN, lag_tau_step_of
from mvreach.core.riccati import LAG_STATES, lag_motion_rhs, lag_rhs
from mvreach.core.rk4 import rk4_step
from mvreach.core.universal import NOT_STEADY
from mvreach.core.universal import _integrate as integrate_curve

#: Columns of ``gains``: Q13, Q23 and their slopes d/dtau.
GAIN_COLUMNS = 4


@nb.njit(cache=True)
def build_curve(p0, c0, lag_ratio, wanted, gains, mats):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Integrate the lag curve of (P0, C0, lag / sigma) for at most ``wanted`` rows and fill ``gains`` (wanted, 4)
    and ``mats`` (wanted, 3, 3) (module docstring). Returns (rows filled, status) with the status of
    :func:`mvreach.core.universal._integrate`: steady, not steady (full) or broken down."""
    h = lag_tau_step_of(p0, lag_ratio)
    inv_lag = 1.0 / lag_ratio
    block = np.empty((wanted + 1, LAG_STATES))  # a bank block: header row (s / lag first), then the rows
    block[0, :] = 0.0
    block[0, 0] = inv_lag
    used, status = integrate_curve(True, p0, c0, inv_lag, h, block[1:])
    if used < 1:
        return used, status
    for i in range(used):  # the rows and their slopes from the ODE, as the bank's sampler reads them at a row
        row = block[1 + i]
        slope = lag_rhs(row, i * h, inv_lag)
        gains[i, 0], gains[i, 1], gains[i, 2], gains[i, 3] = row[2], row[4], slope[2], slope[4]
    relax = 1.0 + inv_lag
    for i in range(used):  # forward in time: from tau_{i+1} (the step's start) to tau_i (its end)
        at_end = (gains[i, 0], gains[i, 1])
        at_start, middle = at_end, at_end  # the last row: steady, constant gains
        if i < used - 1:
            at_start, middle = (gains[i + 1, 0], gains[i + 1, 1]), _hermite_gains(gains, i, 0.5, h)
        for c in range(3):
            unit = (1.0 if c == 0 else 0.0, 1.0 if c == 1 else 0.0, 1.0 if c == 2 else 0.0)
            column = rk4_step(lag_motion_rhs, unit, h, at_start, middle, at_end, relax)
            mats[i, 0, c], mats[i, 1, c], mats[i, 2, c] = column[0], column[1], column[2]
    return used, status


@nb.njit(cache=True, inline="always")
def _hermite_gains(gains, i, x, h):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(Q13, Q23) at tau = (i + x) h from rows i and i + 1."""
    return (
        cubic_hermite_kernel(gains[i, 0], gains[i, 2], gains[i + 1, 0], gains[i + 1, 2], h, x),
        cubic_hermite_kernel(gains[i, 1], gains[i, 3], gains[i + 1, 1], gains[i + 1, 3], h, x),
    )


@nb.njit(cache=True, inline="always")
def _gains_at(gains, rows, h, tau):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(Q13, Q23, dQ13/dtau, dQ23/dtau) at ``tau``: Hermite between rows, constant past the last row."""
    i = int(tau / h)
    if i >= rows - 1:
        return gains[rows - 1, 0], gains[rows - 1, 1], 0.0, 0.0
    x = tau / h - i
    q13, q23 = _hermite_gains(gains, i, x, h)
    d13 = cubic_hermite_slope_kernel(gains[i, 0], gains[i, 2], gains[i + 1, 0], gains[i + 1, 2], h, x)
    d23 = cubic_hermite_slope_kernel(gains[i, 1], gains[i, 3], gains[i + 1, 1], gains[i + 1, 3], h, x)
    return q13, q23, d13, d23


@nb.njit(cache=True, inline="always")
def _node(x, q13, q23, d13, d23, relax):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(e, v, a, j, j') of the state x: the jerk j = a' and its slope (forward dimensionless time, dQ/dT =
    -dQ/dtau)."""
    e, v, a = x[0], x[1], x[2]
    jerk = -q13 * e - q23 * v - relax * a
    return e, v, a, jerk, d13 * e - q13 * v + d23 * v - q23 * a - relax * jerk


@nb.njit(cache=True, inline="always")
def _first_step(gains, rows, h, relax, tau_start, start):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(n, the gains at tau_start, the state at node n): the partial RK4 step from tau_start down to the node n
    = floor(tau_start / h) of the grid."""
    n = int(tau_start / h)
    if n * h > tau_start:
        n -= 1
    delta = tau_start - n * h
    g0 = _gains_at(gains, rows, h, tau_start)
    x = start
    if delta > 0.0:
        gm = _gains_at(gains, rows, h, tau_start - 0.5 * delta)
        at_n = (gains[min(n, rows - 1), 0], gains[min(n, rows - 1), 1])
        x = rk4_step(lag_motion_rhs, start, delta, (g0[0], g0[1]), (gm[0], gm[1]), at_n, relax)
    return n, g0, x


@nb.njit(cache=True, inline="always")
def _step(mats, r, x):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The state one row on (forward in time): ``mats[r] x``."""
    return (
        mats[r, 0, 0] * x[0] + mats[r, 0, 1] * x[1] + mats[r, 0, 2] * x[2],
        mats[r, 1, 0] * x[0] + mats[r, 1, 1] * x[1] + mats[r, 1, 2] * x[2],
        mats[r, 2, 0] * x[0] + mats[r, 2, 1] * x[1] + mats[r, 2, 2] * x[2],
    )


@nb.njit(cache=True)
def lag_final_state(gains, mats, rows, h, inv_lag, s, tau_start, start):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Position, velocity [1/s] and acceleration [1/s^2] at t_f of :func:`lag_profile`'s motion, the same bits as
    its last sample, without the samples (what a landing target needs)."""
    n, _, x = _first_step(gains, rows, h, 1.0 + inv_lag, tau_start, start)
    last = rows - 1
    for i in range(n - 1, -1, -1):
        x = _step(mats, min(i, last), x)
    inv_s = 1.0 / s
    return x[0] * 1.0, x[1] * inv_s, x[2] * (inv_s * inv_s)


@nb.njit(cache=True)
def lag_profile(gains, mats, rows, h, inv_lag, s, tau_f, tau_start, start, t_out, profile, first):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover - numba
    """The noise-free motion of a lag joint on a curve of :func:`build_curve` (``rows`` rows of step ``h``; at least
    floor(tau_start / h) + 2 unless steady) from the dimensionless state ``start`` = (e, de/dT, d2e/dT2) at
    tau_start (tau_f = t_f / s for the unit motion from rest, e = 1), at the times ``t_out`` (M,) [s] ascending
    from the start whose last is t_f: position, velocity [1/s], acceleration [1/s^2] and jerk [1/s^3] into
    ``profile[0:4, first + o]``.

    Three passes: the nodes, forward in time along the curve (:func:`_walk`); each sample's interval between two
    nodes and its fraction of it (:func:`_locate`); the samples from the two nodes of their interval
    (:func:`_spread`, :func:`_interpolate`). The last passes are loops over samples without branches, which the
    compiler vectorizes (about half the time of one loop walking nodes and samples together, the same bits).
    """
    nodes = np.empty((5, int(tau_start / h) + 3))
    n = _walk(gains, mats, rows, h, 1.0 + inv_lag, tau_start, start, nodes)
    m = t_out.shape[0]
    fraction, width, interval = np.empty(m), np.empty(m), np.empty(m, dtype=np.int32)
    _locate(n, h, tau_f, tau_start, 1.0 / s, t_out, fraction, width, interval)
    ends = np.empty((10, m))
    _spread(nodes, interval, ends)
    _interpolate(fraction, width, ends, 1.0 / s, profile, first)


@nb.njit(cache=True)
def _walk(gains, mats, rows, h, relax, tau_start, start, nodes):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The nodes (e, v, a, j, j') of :func:`lag_profile`'s motion into ``nodes`` (5, >= n + 2): column i the node at
    tau = i h (i = n ... 0, one RK4 step of the closed loop each, :func:`_step`), column n + 1 the start at
    tau_start; returns n = floor(tau_start / h)."""
    n, g0, x = _first_step(gains, rows, h, relax, tau_start, start)
    last = rows - 1
    node = _node(start, g0[0], g0[1], g0[2], g0[3], relax)
    for c in range(5):
        nodes[c, n + 1] = node[c]
    for i in range(n, -1, -1):
        r = min(i, last)
        if i < n:
            x = _step(mats, r, x)
        beyond = i > last
        node = _node(x, gains[r, 0], gains[r, 1], 0.0 if beyond else gains[r, 2], 0.0 if beyond else gains[r, 3], relax)
        for c in range(5):
            nodes[c, i] = node[c]
    return n


@nb.njit(cache=True)
def _locate(n, h, tau_f, tau_start, inv_s, t_out, fraction, width, interval):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Each sample's interval (between the nodes i and i + 1 of :func:`_walk`: the largest i <= n with i h <= tau,
    the interval n ending at tau_start), its ``width`` in tau and the sample's ``fraction`` of it from the earlier
    node. In floats (the index too: AVX2 has no vector int64 conversions), so that the loop vectorizes. The
    fractions come from tau itself, not from a sum of steps, so they carry no rounding of their own; the last
    sample is t_f exactly (tau = 0, fraction 1)."""
    last, top = t_out.shape[0] - 1, float(n)
    for o in range(t_out.shape[0]):
        tau = 0.0 if o == last else tau_f - t_out[o] * inv_s
        below = np.floor(tau / h)  # i h <= tau rounded as the product i h itself: the quotient corrected by one
        below = below + 1.0 if (below + 1.0) * h <= tau else below
        below = below - 1.0 if below * h > tau else below
        i = min(max(below, 0.0), top)
        tau_early = tau_start if i == top else (i + 1.0) * h
        span = tau_early - i * h
        inv_span = 1.0 / span if span > 0.0 else 0.0
        end = span <= 0.0 or i == 0.0 and o == last
        fraction[o] = 1.0 if end else min(1.0, max(0.0, (tau_early - tau) * inv_span))
        width[o] = span
        interval[o] = np.int32(i)


@nb.njit(cache=True)
def _spread(nodes, interval, ends):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The nodes of each sample's interval side by side: ``ends`` (10, M) rows 0-4 the earlier node (i + 1), rows
    5-9 the later one (i), so that :func:`_interpolate` reads them contiguously."""
    for o in range(interval.shape[0]):
        i = interval[o]
        for c in range(5):
            ends[c, o] = nodes[c, i + 1]
            ends[5 + c, o] = nodes[c, i]


@nb.njit(cache=True)
def _interpolate(fraction, width, ends, inv_s, profile, first):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The samples into ``profile[0:4, first:]``: the quintic Hermite interpolants of e, v and a (from e, v, a, j,
    j' at the two nodes), smooth to rounding between nodes (a high rate's samples too), and the cubic one of the
    jerk j (from j and j'), scaled from dimensionless time to seconds."""
    scale_v = 1.0 * inv_s
    scale_a = scale_v * inv_s
    scale_j = scale_a * inv_s
    e0, e1, e2, e3, e4 = ends[0], ends[1], ends[2], ends[3], ends[4]
    l0, l1, l2, l3, l4 = ends[5], ends[6], ends[7], ends[8], ends[9]
    position, velocity = profile[0, first:], profile[1, first:]
    acceleration, jerk = profile[2, first:], profile[3, first:]
    for o in range(fraction.shape[0]):
        q0, q1, q2, q3, q4, q5 = quintic_hermite_weights_kernel(width[o], fraction[o])
        position[o] = (q0 * e0[o] + q1 * e1[o] + q2 * e2[o] + q3 * l0[o] + q4 * l1[o] + q5 * l2[o]) * 1.0
        velocity[o] = (q0 * e1[o] + q1 * e2[o] + q2 * e3[o] + q3 * l1[o] + q4 * l2[o] + q5 * l3[o]) * scale_v
        acceleration[o] = (q0 * e2[o] + q1 * e3[o] + q2 * e4[o] + q3 * l2[o] + q4 * l3[o] + q5 * l4[o]) * scale_a
        w0, w1, w2, w3 = cubic_hermite_weights_kernel(width[o], fraction[o])
        jerk[o] = (w0 * e3[o] + w1 * e4[o] + w2 * l3[o] + w3 * l4[o]) * scale_j


@nb.njit(cache=True, inline="always")
def _curve_of(s, p0, c0, lag, tau_start, curves, j):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(gains, mats, rows, h, usable) of joint j's curve to tau_start: its kept one (``curves`` = (gains, mats, at)
    of :meth:`KeptCurves.offsets`, ``at[j]`` its offset and rows) or, where ``at[j, 0]`` is -1, one built here (a
    batch kernel's joint), the same bits either way; not usable where it broke down before tau_start."""
    kept_gains, kept_mats, at = curves
    offset, rows = at[j, 0], at[j, 1]
    lag_ratio = lag / s
    h = lag_tau_step_of(p0, lag_ratio)
    if offset >= 0:
        return kept_gains[offset : offset + rows], kept_mats[offset : offset + rows], rows, h, True
    wanted = rows_for(tau_start, h)
    gains, mats = np.empty((wanted, GAIN_COLUMNS)), np.empty((wanted, 3, 3))
    rows, status = build_curve(p0, c0, lag_ratio, wanted, gains, mats)
    return gains, mats, rows, h, not (status == BROKE_DOWN and rows < wanted)


@nb.njit(cache=True)
def lag_unit_profile(s, p0, c0, lag, t_start, start, t_out, profile, first, curves, j):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover - numba
    """:func:`lag_profile` of joint j (sigma ``s``, P0, C0, ``lag`` [s]) from ``start`` at ``t_start`` [s] (0 and (1,
    0, 0) for the unit motion from rest; a steady tail's switch, :mod:`mvreach.core.steady`) into ``profile``
    (4, M) at the times ``t_out[first:]``, whose last is t_f, on its curve (:func:`_curve_of`). Returns False where
    the curve broke down before t_start (``profile`` is then NaN)."""
    t_f = t_out[t_out.shape[0] - 1]
    tau_f, tau_start = t_f / s, (t_f - t_start) / s
    gains, mats, rows, h, usable = _curve_of(s, p0, c0, lag, tau_start, curves, j)
    if not usable:
        profile[:, :] = np.nan
        return False
    lag_profile(gains, mats, rows, h, 1.0 / (lag / s), s, tau_f, tau_start, start, t_out[first:], profile, first)
    return True


@nb.njit(cache=True)
def lag_unit_final_state(s, p0, c0, lag, t_f, curves, j):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`lag_final_state` of joint j's unit motion from rest (:func:`lag_unit_profile`'s last sample, to the
    bit); NaN where its curve broke down."""
    tau_f = t_f / s
    gains, mats, rows, h, usable = _curve_of(s, p0, c0, lag, tau_f, curves, j)
    if not usable:
        return math.nan, math.nan, math.nan
    return lag_final_state(gains, mats, rows, h, 1.0 / (lag / s), s, tau_f, (1.0, 0.0, 0.0))


@nb.njit(cache=True, inline="always")
def rows_for(tau_f, h):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Rows a motion of tau_f reads of a curve of step h: nodes 0 ... floor(tau_f / h) + 1."""
    return int(tau_f / h) + 3


def joints_key(p0: FloatArray, c0: FloatArray, lag_ratio: FloatArray) -> bytes:
    """The key by which :meth:`KeptCurves.offsets` remembers the joints (n,) of a motion: their P0, C0 and lag /
    sigma bytes."""
    return p0.tobytes() + c0.tobytes() + lag_ratio.tobytes()


class KeptCurves:
    """Lag curves of single motions, kept by (P0, C0, lag / sigma) in two buffers (``gains``, ``mats``).

    The buffers have room for :data:`MAX_ROWS` rows from the start (``np.empty`` takes address space, not memory:
    pages are used as curves fill them), and a curve is built straight into them, so keeping one costs nothing
    over building it. Thread-safe: one lock guards additions, and buffers that would overflow are replaced by new
    ones (a kernel still reading the old ones keeps them alive). :meth:`offsets` hands out the buffers with the
    offsets into them.
    """

    #: Rows kept at most (104 bytes each).
    MAX_ROWS = 400_000

    #: The kept curves' gains (MAX_ROWS, 4) and closed-loop steps (MAX_ROWS, 3, 3), filled up to ``_used``.
    gains: FloatArray
    mats: FloatArray

    def __init__(self) -> None:
        self._start_afresh()
        self._lock = threading.Lock()

    def _start_afresh(self) -> None:
        # new buffers: a kernel still reading the old ones (from an earlier offsets()) keeps them alive
        self.gains = np.empty((self.MAX_ROWS, GAIN_COLUMNS))
        self.mats = np.empty((self.MAX_ROWS, 3, 3))
        self._used = 0
        #: key -> (offset, rows, tau up to which the curve may be read: inf for a steady one)
        self._entries: dict[tuple[float, float, float], tuple[int, int, float]] = {}
        #: the P0, C0 and lag / sigma bytes of a motion's joints -> (their ``at``, the tau each may be read to)
        self._recent: Recent[bytes, tuple[np.ndarray, list[float]]] = Recent(256)

    def offsets(
        self, p0: FloatArray, c0: FloatArray, lag_ratio: FloatArray, horizon: FloatArray, known_key: bytes | None = None
    ) -> tuple[FloatArray, FloatArray, np.ndarray]:
        """(gains, mats, at) for joints (n,) with their curves' (offset, rows) in ``at`` (n, 2), read up to tau =
        ``horizon`` (n,) (t_f / sigma, or a steady tail's start); -1 offsets for joints without a lag, whose curve
        broke down before that or would take more than :data:`MAX_ROWS` rows (built on the spot by the
        kernel). ``known_key``: :func:`joints_key` of these joints, if the caller keeps it."""
        recent_key = joints_key(p0, c0, lag_ratio) if known_key is None else known_key
        reach = horizon.tolist()
        with self._lock:
            recent = self._recent.get(recent_key)  # the same joints again (a preset's, a control loop's)
            # each joint read no further than its curve covers (the key's bytes fix the joint count: equal lengths)
            if recent is not None and all(map(operator.le, reach, recent[1])):
                return self.gains, self.mats, recent[0].copy()
        at = np.full((p0.shape[0], 2), -1, dtype=np.int64)
        keys = list(zip(p0.tolist(), c0.tolist(), lag_ratio.tolist(), reach, strict=True))
        with self._lock:
            for _ in range(3):  # again if the buffers started afresh during a pass (its earlier offsets are stale)
                fresh, found = False, {}
                for j, key in enumerate(keys):
                    if key[2] > 0.0:
                        if key not in found:  # joints with one setting (a preset's group) share a curve
                            found[key], emptied = self._entry(*key)
                            fresh = fresh or emptied
                        at[j] = found[key]
                if not fresh:
                    self._remember(recent_key, keys, at)
                    return self.gains, self.mats, at
            at[:] = -1  # more than the buffers hold for one motion: every curve built in the kernel
            return self.gains, self.mats, at

    def _remember(self, recent_key: bytes, keys: list[tuple[float, float, float, float]], at: np.ndarray) -> None:
        """Keep ``at`` of these joints with the tau up to which each may be read (inf without a lag or a kept
        curve: nothing to read there), for :meth:`offsets` of the same joints again. Under the lock."""
        covered = []
        for (p0, c0, lag_ratio, _), (offset, _) in zip(keys, at.tolist(), strict=True):
            entry = self._entries.get((p0, c0, lag_ratio)) if offset >= 0 else None
            covered.append(math.inf if entry is None else entry[2])
        self._recent.keep(recent_key, (at.copy(), covered))

    def _entry(self, p0: float, c0: float, lag_ratio: float, horizon: float) -> tuple[tuple[int, int], bool]:
        """((offset, rows) of the curve, or (-1, -1)), and whether the buffers started afresh."""
        key = (p0, c0, lag_ratio)
        found = self._entries.get(key)
        if found is not None and found[2] >= horizon:
            return (found[0], found[1]), False
        h = float(lag_tau_step_of(p0, lag_ratio))
        needed = math.ceil(horizon / h) + 4  # so that (rows - 3) h >= horizon
        if not needed <= self.MAX_ROWS:
            return (-1, -1), False
        # a partial curve read further is integrated again, further (its old rows stay unused until afresh)
        wanted = min(max(needed, 2 * found[1] if found is not None else 0, 256), self.MAX_ROWS)
        fresh = self._used + wanted > self.MAX_ROWS
        if fresh:
            self._start_afresh()
        offset = self._used
        end = offset + wanted
        used, status = build_curve(p0, c0, lag_ratio, wanted, self.gains[offset:end], self.mats[offset:end])
        if status == BROKE_DOWN:
            return (-1, -1), fresh
        self._used += used
        covered = math.inf if status != NOT_STEADY else (used - 3) * h
        self._entries[key] = (offset, used, covered)
        return (offset, used), fresh


#: The curves of single motions (:func:`mvreach.core.sampling.sample_motion`).
CURVES = KeptCurves()
