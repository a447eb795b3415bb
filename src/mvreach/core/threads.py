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

import numpy as np
from threadpoolctl import ThreadpoolController

#: Threads of the pool: the CPUs this process may run on, or the environment variable ``MVREACH_NUM_THREADS``.
THREADS = int(os.environ.get("MVREACH_NUM_THREADS", "0") or 0) or len(os.sched_getaffinity(0))
#: Chunks per thread, so that threads finishing early take more work.
_CHUNKS_PER_THREAD = 4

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
            _pool = ThreadPoolExecutor(THREADS, thread_name_prefix="mvreach")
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
    ``kernel(0, n_items, *args)``;
    otherwise contiguous chunks run on the pool and this returns when all are done (re-raising the first
    error). The kernel must release the GIL and write only to the items of its range.
    """
    threads = min(THREADS, n_items)
    if not parallel or threads <= 1 or getattr(_calling_thread_only, "active", False):
        kernel(0, n_items, *args)
        return
    bounds = np.linspace(0, n_items, _CHUNKS_PER_THREAD * threads + 1).astype(np.int64)
    pool = _thread_pool()
    futures = [
        pool.submit(kernel, int(a), int(b), *args) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a
    ]
    for future in futures:
        future.result()
