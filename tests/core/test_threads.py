"""share_out: chunks on the pool, or everything on the calling thread (serial(), one item, parallel False)."""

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


@pytest.mark.usefixtures("two_threads")
def test_parallel_work_is_chunked_over_the_pool() -> None:
    calls, kernel = recording_kernel()
    threads.share_out(kernel, 100, True)
    assert sorted((a, b) for a, b, _ in calls)[0][0] == 0 and sum(b - a for a, b, _ in calls) == 100
    assert len(calls) == 2 * threads._CHUNKS_PER_THREAD
    assert all(name.startswith("mvreach") for _, _, name in calls)


@pytest.mark.usefixtures("two_threads")
def test_serial_keeps_all_work_on_the_calling_thread_and_nests() -> None:
    calls, kernel = recording_kernel()
    with threads.serial():
        with threads.serial():
            threads.share_out(kernel, 100, True)
        threads.share_out(kernel, 100, True)  # still inside the outer block
    assert calls == [(0, 100, threading.current_thread().name)] * 2
    calls.clear()
    threads.share_out(kernel, 100, True)  # the block is over: the pool again
    assert len(calls) == 2 * threads._CHUNKS_PER_THREAD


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
    assert len(calls) == 2 * threads._CHUNKS_PER_THREAD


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
