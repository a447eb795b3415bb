"""Sharing compiled work out over plain threads: fork-safe and thread-safe parallelism.

The compiled kernels release the GIL (``nogil=True``) and take a range of work items, so a pool of Python
threads runs them side by side. No OpenMP or TBB runtime is involved (numba's ``parallel=True`` would start
one): a process that has run mvreach can fork (multiprocessing's default on Linux) and the child works, and
calls from several threads at once are safe. Small work never waits on the pool.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

from threadpoolctl import ThreadpoolController

#: Threads that share a batch, the calling thread and ``THREADS - 1`` of the pool: the CPUs this process may run
#: on, or the environment variable ``MVREACH_NUM_THREADS``.
THREADS = int(os.environ.get("MVREACH_NUM_THREADS", "0") or 0) or len(os.sched_getaffinity(0))
#: The smallest chunk of :func:`chunk_bounds` is 1 / (this x threads) of the items.
_SMALLEST_CHUNK = 16

_pool: ThreadPoolExecutor | None = None
_pool_lock = threading.Lock()
_calling_thread_only = threading.local()


#: The BLAS libraries loaded in this process (numpy's and scipy's OpenBLAS), found at the first
#: :func:`one_blas_thread`.
_blas: ThreadpoolController | None = None
_blas_lock = threading.Lock()


def _forget_pool() -> None:
    """After fork the child has none of the parent's threads: it starts a pool of its own when it needs one."""
    global _pool, _pool_lock, _blas_lock
    _pool, _pool_lock, _blas_lock = None, threading.Lock(), threading.Lock()


os.register_at_fork(after_in_child=_forget_pool)


def _thread_pool() -> ThreadPoolExecutor:
    global _pool
    with _pool_lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(max(1, THREADS - 1), thread_name_prefix="mvreach")  # the caller works too
        return _pool


@contextmanager
def serial() -> Iterator[None]:
    """Within this block, :func:`share_out` runs all work on the calling thread (this thread only).

    For callers that parallelize themselves, one task per core: a Dask worker thread
    (:mod:`mvreach.dataset`), whose sibling tasks would otherwise share the cores with mvreach's pool.
    """
    previous = getattr(_calling_thread_only, "active", False)
    _calling_thread_only.active = True
    try:
        yield
    finally:
        _calling_thread_only.active = previous


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Within this block the process's BLAS libraries run every call on the calling thread.

    A BLAS call with more than one thread (scipy's ``expm``, even of a 3x3 matrix) wakes OpenBLAS's worker
    threads, which then busy-wait for the next call for a while. On a loaded machine they take CPU time from
    this process's own threads: the planner's p99 under load doubled (``benchmarks/run.py``). The limit is
    threadpoolctl's and is undone when the block ends; blocks from several threads take turns, so that each
    restores what it found. Libraries loaded after the first block are not limited.
    """
    global _blas
    with _blas_lock:
        if _blas is None:
            _blas = ThreadpoolController()
        with _blas.limit(limits=1, user_api="blas"):
            yield


def share_out(kernel: Callable[..., None], n_items: int, parallel: bool, *args: object) -> None:
    """Run ``kernel(first, last, *args)`` over the items ``0 ... n_items - 1``.

    With ``parallel`` False, or one thread, or one item, or inside :func:`serial`, the calling thread runs
    ``kernel(0, n_items, *args)``. Otherwise the calling thread and ``THREADS - 1`` threads of the pool take the
    chunks of :func:`chunk_bounds` one at a time, in order, until none is left, and this returns when all are done
    (re-raising the first error, after which no new chunk starts). The calling thread starts at once and the
    chunks shrink towards the end: a pool thread that slept takes a while to wake (about 0.1 ms on the 2-core
    virtual machine this was measured on), and a batch of a few milliseconds waited that out on every thread
    before, and then on the last large chunk. The kernel must release the GIL and write only to the items of its
    range.
    """
    threads = min(THREADS, n_items)
    if not parallel or threads <= 1 or getattr(_calling_thread_only, "active", False):
        kernel(0, n_items, *args)
        return
    bounds = chunk_bounds(n_items, threads)
    claim, failed = threading.Lock(), threading.Event()
    claimed = 0

    def work() -> None:
        nonlocal claimed
        while True:
            with claim:
                chunk, claimed = claimed, claimed + 1
            if chunk >= len(bounds) - 1 or failed.is_set():
                return
            try:
                kernel(bounds[chunk], bounds[chunk + 1], *args)
            except BaseException:
                failed.set()
                raise

    pool = _thread_pool()
    helpers = [pool.submit(work) for _ in range(threads - 1)]
    try:
        work()
    finally:  # every helper done, stopped or never started before this returns or raises: the arrays are the
        # caller's again (a helper still waiting for a pool thread, asleep or busy with another call's work, is
        # called off: the calling thread has taken every chunk)
        started = [helper for helper in helpers if not helper.cancel()]
        for helper in started:
            helper.exception()
    for helper in started:
        helper.result()


def chunk_bounds(n_items: int, threads: int) -> list[int]:
    """The bounds of :func:`share_out`'s chunks of ``n_items`` items over ``threads`` threads, ascending from 0
    to ``n_items``: each chunk is 1 / (2 threads) of the items left (guided self-scheduling), at least
    1 / (:data:`_SMALLEST_CHUNK` threads) of all of them, so that the threads finish close together with few
    chunks (each one a kernel call from Python)."""
    smallest = max(1, n_items // (_SMALLEST_CHUNK * threads))
    bounds = [0]
    while bounds[-1] < n_items:
        left = n_items - bounds[-1]
        bounds.append(bounds[-1] + min(left, max(smallest, left // (2 * threads))))
    return bounds
