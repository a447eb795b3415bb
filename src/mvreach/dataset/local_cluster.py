"""The embedded Dask cluster of :func:`mvreach.dataset.generate`: a ``LocalCluster`` tuned for a few long tasks.

Its worker processes (one thread each) run with :data:`CLUSTER_CONFIG` and end without the interpreter's
finalization (:class:`SkipFinalization`). This module imports ``distributed`` (the ``dataset`` extra).
"""

from __future__ import annotations

import atexit
import logging
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import dask.config
import distributed

__all__ = ["CLUSTER_CONFIG", "SkipFinalization", "end_without_finalizing", "local_client"]

#: Dask settings of the local cluster (its scheduler, nannies and workers). Its work is a few long tasks, so it
#: needs neither fine-grained monitoring nor a statistical profiler (that samples the running task's stack every
#: 10 ms: about 5 % of a worker's motions per second). The event-loop tick (20 ms by default), the system and
#: memory monitors and work stealing wake the servers of an idle 2-worker cluster often enough to take 13 % of
#: a core between them; with these intervals, 2 %. A blocked event loop is still reported, after the same
#: ``distributed.admin.tick.limit``.
CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.scheduler.work-stealing-interval": "1s",
}

_MAIN_GUARD = (
    "the local Dask cluster starts its workers as new Python processes, which re-run the main script: call "
    'mvreach.dataset.generate under `if __name__ == "__main__":` in a script (or use the mvreach dataset command)'
)


def end_without_finalizing() -> None:
    """End this process now, with exit status 0, after flushing the logs and the standard streams, skipping the
    rest of the interpreter's finalization (the ``atexit`` hooks registered before this one, module teardown)."""
    logging.shutdown()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


class SkipFinalization(distributed.WorkerPlugin):
    """Ends a worker process, once Dask has closed its worker, without the interpreter's finalization.

    A worker that has planned shards takes about 0.5 s to finalize (numba's compiled code and some 1,500
    modules are freed one by one), and the cluster waits for it at every run's close, after the dataset is
    complete. Python's forked ``multiprocessing`` children skip it the same way (``os._exit``). A worker whose
    event loop ends exits with status 0 either way; the nanny restarts a lost worker whatever its status.
    """

    idempotent = True
    name = "mvreach-skip-finalization"

    def setup(self, worker: Any) -> None:
        """Register :func:`end_without_finalizing` to run first at the worker process's exit."""
        atexit.register(end_without_finalizing)


@contextmanager
def local_client(workers: int) -> Iterator[Any]:
    """A ``distributed.Client`` of a new ``LocalCluster`` of ``workers`` processes of one thread each, with
    :data:`CLUSTER_CONFIG` and :class:`SkipFinalization`; the client and the cluster are closed on exit. A
    script without the ``__main__`` guard (its worker processes would re-run it) gets a clear ``RuntimeError``.
    """
    # the scheduler and the nannies read their settings when they start; a nanny replaces its workers'
    # configuration by its ``config``, top-level key by key: so a copy of the whole of it
    with dask.config.set(CLUSTER_CONFIG):
        try:
            cluster = distributed.LocalCluster(  # type: ignore[no-untyped-call]
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",
                silence_logs=40,
                config=dask.config.merge(dask.config.config),
            )
        except RuntimeError as error:
            raise RuntimeError(f"{error}: {_MAIN_GUARD}") from error
    with cluster, distributed.Client(cluster) as client:  # type: ignore[no-untyped-call]
        client.register_plugin(SkipFinalization())
        yield client
