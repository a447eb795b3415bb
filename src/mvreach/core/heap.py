"""The process heap for batches: glibc's malloc settings under which large outputs are reused, not faulted in.

A batch's outputs (q, qd, qdd, qddd: megabytes each) are new arrays every call. With glibc's defaults they are
mapped afresh for each call (above the mmap threshold) or given back to the system when freed (past the trim
threshold), so every call pays the kernel to fault in and zero their pages again: a large share of a batch's time
(``make bench`` measures a batch of 1,000 human-preset motions with and without :func:`tune_heap`).
:func:`tune_heap` keeps them on the heap. It changes the whole process (the memory freed stays with it, up to
:data:`HEAP_SETTINGS`' trim threshold), so mvreach never calls it on its own, except in the dataset's shard workers
(:func:`mvreach.dataset.shards.generate_shard`), processes of its own.
"""

from __future__ import annotations

import ctypes
import functools

__all__ = ["HEAP_SETTINGS", "tune_heap"]

#: glibc heap settings of a process that plans batches: allocations up to 32 MiB from the heap, trimmed past 256
#: MiB. Dask's nannies start workers with MALLOC_TRIM_THRESHOLD_ = 65536, which also fixes the mmap threshold at
#: 128 KiB: every temporary array of a batch is then mapped and faulted in afresh, and a worker planned 35 % fewer
#: motions per second (756 against 1,168 per second, one thread, 2,000 HumanArm motions at 100 Hz; 1,156 with
#: these settings). Option numbers of glibc's ``malloc.h``.
HEAP_SETTINGS = {"M_MMAP_THRESHOLD": (-3, 32 * 2**20), "M_TRIM_THRESHOLD": (-1, 256 * 2**20)}


@functools.cache
def tune_heap() -> bool:
    """Apply :data:`HEAP_SETTINGS` to this process through glibc's ``mallopt`` (once).

    For a process that plans many batches (``mr.reach`` on (B, n) starts and goals): their outputs then reuse the
    memory of earlier ones instead of being faulted in afresh (module docstring). The setting holds for the whole
    process and cannot be undone.

    Returns
    -------
    bool
        True where glibc took the settings; False where there is no glibc (macOS, musl): nothing is changed there.

    Examples
    --------
    >>> import mvreach as mr
    >>> mr.tune_heap() in (True, False)
    True
    """
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return False
    return all(libc.mallopt(option, value) == 1 for option, value in HEAP_SETTINGS.values())
