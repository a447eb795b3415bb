"""share_out: chunks on the calling thread and the pool, or everything on the calling thread (serial(), one item,
parallel False)."""

from __future__ import annotations

import threading

import pytest
from threadpoolctl import ThreadpoolController

from mvreach.core import threads

#: Deadline [s] for a thread to start: generous, for a busy machine (the poll returns as soon as it has).
DEADLINE = 300.0


def recording_kernel() -> tuple[list[tuple[int, int, str]], object]:
    calls: list[tuple[int, int, str]] = []
    lock = threading.Lock()

    def kernel(first: int, last: int) -> None:
        with lock:
            calls.append((first, last, threading.current_thread().name))

    return calls, kernel


@pytest.fixture
def two_threads(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(threads, "THREADS", 2)
    monkeypatch.setattr(threads, "_pool", None)


def chunks_of(calls: list[tuple[int, int, str]]) -> list[int]:
    """The chunk bounds that ``calls`` covered, ascending; checks they cover their range once, no gap, no overlap."""
    ranges = sorted((a, b) for a, b, _ in calls)
    assert all(b > a for a, b in ranges)
    assert all(previous[1] == following[0] for previous, following in zip(ranges, ranges[1:], strict=False))
    return [ranges[0][0]] + [b for _, b in ranges]


@pytest.mark.parametrize(("n_items", "threads_"), [(1000, 2), (100, 2), (2, 2), (3, 2), (1000, 4), (7, 3), (64, 5)])
def test_chunk_bounds_cover_the_items_once_and_shrink(n_items: int, threads_: int) -> None:
    """Ascending from 0 to n_items; each chunk is what is left over 2 x threads (guided), but no smaller than the
    smallest chunk (or what is left), so that chunks never grow and the first is the largest."""
    bounds = threads.chunk_bounds(n_items, threads_)
    sizes = [b - a for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    assert bounds[0] == 0 and bounds[-1] == n_items and min(sizes) >= 1
    smallest = max(1, n_items // (threads._SMALLEST_CHUNK * threads_))
    for first, size in zip(bounds[:-1], sizes, strict=True):
        left = n_items - first
        assert size == min(left, max(smallest, left // (2 * threads_)))
    assert sizes == sorted(sizes, reverse=True)


@pytest.mark.usefixtures("two_threads")
def test_parallel_work_is_chunked_over_the_calling_thread_and_the_pool() -> None:
    """Every chunk of chunk_bounds runs once, some on the calling thread and some on the pool: a chunk on either
    side waits until the other side has run one, which it can, as the waiting chunk holds only its own (no timed
    wait decides it; the deadline is for a side that never comes)."""
    calls, record = recording_kernel()
    caller = threading.current_thread().name
    ran = {True: threading.Event(), False: threading.Event()}  # by "on the calling thread"

    def kernel(first: int, last: int) -> None:
        record(first, last)  # type: ignore[operator]
        mine = threading.current_thread().name == caller
        ran[mine].set()
        assert ran[not mine].wait(DEADLINE), f"the other side ran no chunk within {DEADLINE:.0f} s"

    threads.share_out(kernel, 100, True)
    assert chunks_of(calls) == threads.chunk_bounds(100, 2)
    names = {name for _, _, name in calls}
    assert caller in names and any(name.startswith("mvreach") for name in names)


@pytest.mark.usefixtures("two_threads")
def test_an_error_in_a_chunk_is_raised_after_every_chunk_has_ended() -> None:
    """The calling thread's chunk raises while a pool thread's chunk is still running: the error comes out of
    share_out only once that chunk has ended (the arrays are the caller's again), and no chunk starts after it."""
    caller, raised = threading.current_thread().name, threading.Event()
    running, started_after, lock = [0], [0], threading.Lock()

    def kernel(first: int, last: int) -> None:
        if threading.current_thread().name == caller:
            raised.set()
            raise ValueError(f"chunk {first}")
        with lock:
            running[0] += 1
            started_after[0] += raised.is_set()
        try:
            raised.wait(DEADLINE)
        finally:
            with lock:
                running[0] -= 1

    with pytest.raises(ValueError, match="chunk"):
        threads.share_out(kernel, 100, True)
    assert running == [0]
    assert started_after[0] <= 1  # at most the chunk claimed as the error came


@pytest.mark.usefixtures("two_threads")
def test_a_helper_that_has_not_started_is_not_waited_for() -> None:
    """With the pool's one thread busy elsewhere, the calling thread takes every chunk and returns at once: the
    helper still queued for the pool is called off (not awaited until the pool thread is free)."""
    calls, kernel = recording_kernel()
    release = threading.Event()
    busy = threads._thread_pool().submit(release.wait, DEADLINE)
    try:
        threads.share_out(kernel, 100, True)
        assert not busy.done(), "share_out waited for the pool's busy thread"
    finally:
        release.set()
    assert chunks_of(calls) == threads.chunk_bounds(100, 2)
    assert {name for _, _, name in calls} == {threading.current_thread().name}


@pytest.mark.usefixtures("two_threads")
def test_serial_keeps_all_work_on_the_calling_thread_and_nests() -> None:
    calls, kernel = recording_kernel()
    with threads.serial():
        with threads.serial():
            threads.share_out(kernel, 100, True)
        threads.share_out(kernel, 100, True)  # still inside the outer block
    assert calls == [(0, 100, threading.current_thread().name)] * 2
    calls.clear()
    threads.share_out(kernel, 100, True)  # the block is over: chunks again
    assert chunks_of(calls) == threads.chunk_bounds(100, 2)


@pytest.mark.usefixtures("two_threads")
def test_serial_is_per_thread() -> None:
    """A thread inside serial() does not make another thread's work serial.

    The holder stays inside serial() until the work is done, however long that takes (no timed waits, which a
    busy machine could outlast and so let the test pass without a thread inside serial())."""
    calls, kernel = recording_kernel()
    inside, done = threading.Event(), threading.Event()

    def hold() -> None:
        with threads.serial():
            inside.set()
            done.wait()

    holder = threading.Thread(target=hold)
    holder.start()
    try:
        assert inside.wait(DEADLINE), f"the holder thread did not enter serial() within {DEADLINE:.0f} s"
        threads.share_out(kernel, 100, True)
    finally:
        done.set()
        holder.join()
    assert chunks_of(calls) == threads.chunk_bounds(100, 2)


def blas_threads() -> list[int]:
    return [library["num_threads"] for library in ThreadpoolController().info() if library["user_api"] == "blas"]


def test_one_blas_thread_limits_blas_and_restores_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """Within the block every BLAS library runs one thread; after it (also after an error) they run as before."""
    monkeypatch.setattr(threads, "_blas", None)
    with ThreadpoolController().limit(limits=2, user_api="blas"):
        before = blas_threads()
        assert before and all(count == 2 for count in before)
        with threads.one_blas_thread():
            assert all(count == 1 for count in blas_threads())
        assert blas_threads() == before
        with pytest.raises(RuntimeError), threads.one_blas_thread():
            raise RuntimeError
        assert blas_threads() == before
