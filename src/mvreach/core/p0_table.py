"""The paper law's universal curves tabulated over P0: a new sigma costs a lookup, not an integration.

Without a lag the gains of a joint depend on reverse dimensionless time tau = (t_f - t) / sigma and on
P0 = sigma^2 a / b only (:mod:`mvreach.core.universal`). This table holds the curves (all eight columns of the
paper's bank) for P0 on a uniform grid in ln P0 (spacing :data:`LOG_STEP`), for tau up to :data:`TAU_END`. The
curve of any P0 in [:data:`MIN_P0`, :data:`MAX_P0`] is the Lagrange combination of its :data:`STENCIL`
neighbours in ln P0, row by row (:func:`mvreach.core.universal.sample` does the combining, at the two rows
around the tau it is asked for), so planning with a new sigma reads the table instead of integrating.

Accuracy: the combination is within about 3e-9 (relative, measured over P0 from 1e-5 to 4 and tau up to 150 in
the design of this table) of the curve integrated for that P0, and the gains are within 1e-7 of a tight
``solve_ivp`` of the gain equations (tests/core/test_p0_table.py). The curves of one segment of P0 share their
Runge-Kutta step, the one :func:`mvreach.core.profile.tau_step` gives the largest P0 of the segment, and every
:data:`STRIDE`-th row is kept, so the rows of neighbours align.

The table is built at first use (a fraction of a second) and cached on disk as a ``.npy`` file named by
:data:`TABLE_VERSION` and the table's parameters, in ``$MVREACH_CACHE_DIR`` (empty: no disk cache), else
``$XDG_CACHE_HOME/mvreach``, else ``~/.cache/mvreach``. A cached file is used only if its shape is right and its
first curve equals a fresh integration to the bit; otherwise it is rebuilt. Nothing is committed to the
repository.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import tempfile
import threading
from pathlib import Path

import numba as nb
import numpy as np

from mvreach._checks import FloatArray
from mvreach.core.profile import tau_step, tau_step_of
from mvreach.core.universal import PAPER_STATES, Curves, integrate_paper_curve

#: Version of the table's layout and contents: bump it when the integration or the layout changes.
TABLE_VERSION = 1
#: Spacing of the nodes in ln P0.
LOG_STEP = 0.125
#: Lagrange nodes per curve (degree STENCIL - 1 in ln P0).
STENCIL = 8
#: Largest tau = t_f / sigma the table covers; longer horizons integrate their curves (the bank).
TAU_END = 60.0
#: Every STRIDE-th Runge-Kutta row is kept.
STRIDE = 2
#: Segments of P0, each with the Runge-Kutta step of its largest node (the step shrinks like 1 / sqrt(P0)).
SEGMENTS: tuple[tuple[float, float], ...] = ((1e-4, 0.25), (0.25, 1.0), (1.0, 4.0))
#: The P0 the table covers.
MIN_P0, MAX_P0 = SEGMENTS[0][0], SEGMENTS[-1][1]


class _Layout:
    """Where the curves of each segment lie in the table: first node index j (node P0 = exp(j LOG_STEP)), node
    count, rows per curve, the stored tau step and the first row."""

    def __init__(self) -> None:
        half = STENCIL // 2
        first, nodes, rows, steps, starts = [], [], [], [], []
        start = 1  # row 0 stays zero, like the bank's
        for low, high in SEGMENTS:
            j_low = math.floor(math.log(low) / LOG_STEP) - (half - 1)
            j_high = math.ceil(math.log(high) / LOG_STEP) + half
            step = STRIDE * float(tau_step(math.exp(j_high * LOG_STEP)))
            count = j_high - j_low + 1
            row_count = math.ceil(TAU_END / step) + 2
            first.append(j_low)
            nodes.append(count)
            rows.append(row_count)
            steps.append(step)
            starts.append(start)
            start += count * row_count
        self.first = np.array(first, dtype=np.int64)
        self.nodes = np.array(nodes, dtype=np.int64)
        self.rows = np.array(rows, dtype=np.int64)
        self.steps = np.array(steps)
        self.starts = np.array(starts, dtype=np.int64)
        self.total_rows = start
        self.log_bounds = np.log(np.array(SEGMENTS))
        #: Per segment: first node index, rows per curve, first row, stored step, node count (for the kernel).
        self.segments = np.stack([self.first, self.rows, self.starts, self.steps, self.nodes], axis=1).astype(float)

    def key(self) -> str:
        """Names the table's contents (its parameters and version)."""
        text = repr((TABLE_VERSION, LOG_STEP, STENCIL, TAU_END, STRIDE, SEGMENTS, PAPER_STATES, self.steps.tolist()))
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _integrate_node(layout: _Layout, segment: int, node: int) -> FloatArray:
    """The stored rows (rows, 8) of one node's curve."""
    step = float(layout.steps[segment]) / STRIDE
    full = np.empty((STRIDE * (int(layout.rows[segment]) - 1) + 1, PAPER_STATES))
    integrate_paper_curve(math.exp((int(layout.first[segment]) + node) * LOG_STEP), step, full)
    kept: FloatArray = full[::STRIDE]
    return kept


def _build(layout: _Layout) -> FloatArray:
    table = np.zeros((layout.total_rows, PAPER_STATES))
    for segment in range(len(SEGMENTS)):
        rows = int(layout.rows[segment])
        for node in range(int(layout.nodes[segment])):
            start = int(layout.starts[segment]) + node * rows
            table[start : start + rows] = _integrate_node(layout, segment, node)
    return table


def cache_path(layout: _Layout | None = None) -> Path | None:
    """The table's file on disk (module docstring), or None when ``MVREACH_CACHE_DIR`` is set empty."""
    folder = os.environ.get("MVREACH_CACHE_DIR")
    if folder is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        folder = os.path.join(base, "mvreach")
    if not folder:
        return None
    return Path(folder) / f"p0-table-v{TABLE_VERSION}-{(layout or _Layout()).key()}.npy"


def _read(path: Path, layout: _Layout) -> FloatArray | None:
    """The cached table if it is there, of the right shape, and its first curve is a fresh integration's."""
    try:
        table = np.load(path)
    except (OSError, ValueError):
        return None
    if table.shape != (layout.total_rows, PAPER_STATES) or table.dtype != np.float64:
        return None
    start, rows = int(layout.starts[0]), int(layout.rows[0])
    if not np.array_equal(table[start : start + rows], _integrate_node(layout, 0, 0)):
        return None
    result: FloatArray = table
    return result


def _write(path: Path, table: FloatArray) -> None:
    """Save atomically (a temporary file renamed); an unwritable folder leaves the table in memory only."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
        with os.fdopen(handle, "wb") as file:
            np.save(file, table)
        os.replace(temporary, path)
    except OSError:
        return


class P0Table:
    """The table (module docstring), loaded or built on first use; thread-safe."""

    def __init__(self) -> None:
        self._layout = _Layout()
        self._table: FloatArray | None = None
        self._lock = threading.Lock()

    @property
    def array(self) -> FloatArray:
        """The table's rows (rows, 8): every node's curve, segment after segment."""
        if self._table is None:
            with self._lock:
                if self._table is None:
                    path = cache_path(self._layout)
                    table = _read(path, self._layout) if path is not None else None
                    if table is None:
                        table = _build(self._layout)
                        if path is not None:
                            _write(path, table)
                    self._table = table
        return self._table

    def curves(self, sigma: FloatArray, weights: FloatArray, duration: float) -> tuple[Curves, float] | None:
        """Every joint's curve from the table, for variance scales ``sigma`` (n,), ``weights`` = diag(D) (2n,)
        and movement time ``duration`` [s], with the smallest accurate Runge-Kutta step in t [s] of the joints
        (sigma times :func:`mvreach.core.profile.tau_step`, for the gains' grid); None if a P0 = sigma^2 a / b
        lies outside [:data:`MIN_P0`, :data:`MAX_P0`] or t_f / sigma beyond :data:`TAU_END`."""
        layout, n = self._layout, sigma.shape[0]
        # allocated here: arrays a compiled function returns cost a few microseconds each to box
        offsets, lagrange = np.empty((n, STENCIL), dtype=np.int64), np.empty((n, STENCIL))
        counts, rows, steps = _stencil_counts(n), np.empty(n, dtype=np.int64), np.empty(n)
        grid_step = _stencils(sigma, weights, duration, MIN_P0, MAX_P0, TAU_END, layout.log_bounds, layout.segments,
                              offsets, lagrange, rows, steps)  # fmt: skip
        if grid_step <= 0.0:
            return None
        return Curves(self.array, offsets, lagrange, counts, rows, steps), grid_step


@functools.lru_cache(maxsize=64)
def _stencil_counts(n_joints: int) -> np.ndarray:
    """(n,) of STENCIL, read-only: the curves' count of nodes per joint, the same for every table lookup."""
    counts = np.full(n_joints, STENCIL, dtype=np.int64)
    counts.flags.writeable = False
    return counts


@nb.njit(cache=True)
def _stencils(sigma, weights, duration, min_p0, max_p0, tau_end, log_bounds, segments, offsets, lagrange, rows, steps):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover - numba
    """0.0 if a P0 lies outside [min_p0, max_p0] or t_f / sigma beyond tau_end; else the smallest sigma
    tau_step(P0) of the joints, with per joint the offsets of its STENCIL nodes and their Lagrange weights at ln
    P0 written to ``offsets``, ``lagrange`` (n, STENCIL), its segment's rows and tau step to ``rows``, ``steps``
    (n,). ``segments`` (k, 5) holds every segment's first node index, rows, first row, step and node count
    (:class:`_Layout`)."""
    n = sigma.shape[0]
    grid_step = math.inf
    for j in range(n):
        p0 = sigma[j] * sigma[j] * weights[j] / weights[n + j]
        if not (min_p0 <= p0 <= max_p0 and duration / sigma[j] <= tau_end):
            return 0.0
        grid_step = min(grid_step, sigma[j] * tau_step_of(p0))
    half = STENCIL // 2
    for j in range(n):
        log_p0 = math.log(sigma[j] * sigma[j] * weights[j] / weights[n + j])
        segment = 0
        while log_p0 > log_bounds[segment, 1] and segment < log_bounds.shape[0] - 1:
            segment += 1
        first, segment_rows, start = int(segments[segment, 0]), int(segments[segment, 1]), int(segments[segment, 2])
        x = log_p0 / LOG_STEP
        base = int(math.floor(x)) - (half - 1)
        u = x - base  # the node positions are 0, ..., STENCIL - 1
        for m in range(STENCIL):
            w = 1.0
            for other in range(STENCIL):
                if other != m:
                    w *= (u - other) / (m - other)
            lagrange[j, m] = w
            offsets[j, m] = start + (base + m - first) * segment_rows
        rows[j], steps[j] = segment_rows, segments[segment, 3]
    return grid_step


#: The table of this process.
TABLE = P0Table()
