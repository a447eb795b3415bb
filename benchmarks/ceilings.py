"""What a second thread can add to a batch on this machine, measured without mvreach's batch planning: the
ceiling rows under the batch scaling of ``benchmarks/run.py`` (each timed on 1 and on 2 threads of mvreach's
pool, :func:`mvreach.core.threads.share_out`, as the batch kernels share their work).

- Memory: the batch's four output arrays (q, qd, qdd, qddd) written alone, into fresh memory (page faults and
  zeroing included) and again into the same arrays (the memory bandwidth alone).
- The batch's own write kernel (:func:`mvreach.core.sampling._write_kernel`, every motion of the batch from one
  set of unit profiles, as a preset's batch) into the batch's output, and the same kernel with every motion
  written into one small buffer per thread, which stays in the caches: the same computation without its memory
  traffic.
- The cores: a loop of dependent scalar multiply-adds (the second thread gets a core of its own if this one
  scales by 2), and the same loop on 8 lanes at once (vector instructions).

Where the last three scale by much less than 2 on 2 threads, the batch cannot either: no reordering of its work
moves it past what the machine gives the same instructions.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from types import SimpleNamespace

import numpy as np

#: Row names (``{}``: the thread count), in :func:`ceiling_calls`' order.
OUTPUT_FRESH = "  its output alone (q, qd, qdd, qddd) written to fresh memory, {} thread(s) [motions/s]"
OUTPUT_AGAIN = "  the same written again into the same arrays, {} thread(s) [motions/s]"
WRITE_KERNEL = "  its write kernel alone (one set of unit profiles) into its output, {} thread(s) [motions/s]"
WRITE_CACHED = "  the same kernel, every motion into one small buffer per thread (cached), {} thread(s) [motions/s]"
SCALAR_LOOP = "  the machine: 1,000 dependent scalar multiply-adds per item, {} thread(s) [items/s]"
VECTOR_LOOP = "  the same on 8 lanes at once (vector instructions), {} thread(s) [items/s]"
#: The 2 / 1 thread ratios ``benchmarks/run.py`` prints: (what, row name).
RATIOS = (
    ("its output alone", OUTPUT_FRESH),
    ("its output written again into the same arrays", OUTPUT_AGAIN),
    ("its write kernel alone", WRITE_KERNEL),
    ("the same kernel with its output in cache", WRITE_CACHED),
    ("a scalar loop", SCALAR_LOOP),
    ("the same loop on 8 lanes", VECTOR_LOOP),
)
#: Multiply-adds per item of the two loops.
LOOP_LENGTH = 1000


def ceiling_calls(shape: tuple[int, int, int]) -> list[tuple[str, Callable[[], object]]]:
    """(row name, call) of every row above for a batch whose outputs have ``shape`` (B, N, n) [B motions of N
    samples of n joints]: each call handles B items, so that B / its time is the row's rate."""
    from mvreach.core.threads import share_out

    kernels = _kernels()
    batch, samples, joints = shape
    written = fresh_outputs(shape)
    rng = np.random.default_rng(0)
    units = 0.1 * rng.standard_normal((1, joints, 4, samples))  # the kernel's time does not depend on the values
    kappas, e_ranges = np.full((1, joints), 1e-3), np.tile([0.0, 1.0], (1, joints, 1))
    start, goal = rng.uniform(-1.0, 1.0, (batch, joints)), rng.uniform(-1.0, 1.0, (batch, joints))
    aims = [np.zeros(batch, dtype=np.int64), units, kappas, e_ranges, start, goal, True]
    results = [np.empty((batch, joints)), np.empty((batch, joints)), np.empty(batch, dtype=np.bool_)]
    q_range, loops = np.empty((batch, joints, 2)), np.empty(batch)
    return [
        (OUTPUT_FRESH, lambda: fresh_outputs(shape)),
        (OUTPUT_AGAIN, lambda: fill(written)),
        (WRITE_KERNEL, lambda: share_out(kernels.write_batch, batch, True, *aims, *written, *results, q_range)),
        (WRITE_CACHED, lambda: share_out(kernels.write_cached, batch, True, *aims, *written, *results, q_range)),
        (SCALAR_LOOP, lambda: share_out(kernels.scalar_loop, batch, True, loops)),
        (VECTOR_LOOP, lambda: share_out(kernels.vector_loop, batch, True, loops)),
    ]


def fresh_outputs(shape: tuple[int, ...]) -> list[np.ndarray]:
    """Four new float64 arrays of ``shape`` (B, N, n), every value written (:func:`fill`): the memory traffic and
    page faults of a batch's output without any of its computation."""
    return fill([np.empty(shape) for _ in range(4)])


def fill(outputs: list[np.ndarray]) -> list[np.ndarray]:
    """Every value of the four arrays ``outputs`` (B, N, n) written, on mvreach's threads."""
    from mvreach.core.threads import share_out

    share_out(_kernels().fill, outputs[0].shape[0], True, *outputs)
    return outputs


@functools.cache
def _kernels() -> SimpleNamespace:
    """The compiled kernels of the rows (numba and mvreach imported here, in the measuring process only: the
    row names above are read by the process that prints the table too)."""
    import numba as nb

    from mvreach.core.sampling import _write_kernel, _write_motion

    @nb.njit(nogil=True)
    def fill(first: int, last: int, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, qddd: np.ndarray) -> None:
        for b in range(first, last):
            for k in range(q.shape[1]):
                for j in range(q.shape[2]):
                    q[b, k, j], qd[b, k, j], qdd[b, k, j], qddd[b, k, j] = 1.0, 2.0, 3.0, 4.0

    @nb.njit(nogil=True)
    def write_cached(first, last, which, units, kappas, e_ranges, start, goal, land, q, qd, qdd, qddd, target, residual, finite, q_range):  # type: ignore[no-untyped-def]  # noqa: E501  # fmt: skip
        """The batch's write kernel (:func:`mvreach.core.sampling._write_kernel`) with every motion into the same
        buffer of one motion (this thread's): the kernel's work with outputs that stay in the caches (``q`` ...
        ``qddd`` give the shape only)."""
        buffers = [np.empty((1, q.shape[1], q.shape[2])) for _ in range(4)]
        for b in range(first, last):
            u = which[b]
            finite[b] = _write_motion(units[u], kappas[u], 0, start[b : b + 1], goal[b : b + 1], land, buffers[0],
                                      buffers[1], buffers[2], buffers[3], target[b : b + 1], residual[b : b + 1],
                                      e_ranges[u], q_range[b : b + 1])  # fmt: skip

    @nb.njit(nogil=True)
    def scalar_loop(first: int, last: int, out: np.ndarray) -> None:
        for b in range(first, last):
            x = 1.0 + 1e-9 * b
            for _ in range(LOOP_LENGTH):
                x = x * 0.9999999 + 1e-7
            out[b] = x

    @nb.njit(nogil=True)
    def vector_loop(first: int, last: int, out: np.ndarray) -> None:
        lanes = np.empty(8)
        for b in range(first, last):
            lanes[:] = 1.0 + 1e-9 * b
            for _ in range(LOOP_LENGTH):
                for i in range(8):
                    lanes[i] = lanes[i] * 0.9999999 + 1e-7
            out[b] = lanes.sum()

    return SimpleNamespace(fill=fill, write_batch=_write_kernel, write_cached=write_cached, scalar_loop=scalar_loop,
                           vector_loop=vector_loop)  # fmt: skip
