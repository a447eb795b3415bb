"""Generate a dataset on Dask: a local cluster by default, or an existing scheduler by its address."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mvreach._extras import require
from mvreach.dataset.manifest import MANIFEST, load_manifest, pending_shards, run_id, write_manifest
from mvreach.dataset.scheduler import CONNECT_TIMEOUT, connect_scheduler
from mvreach.dataset.shards import generate_shard, shard_name
from mvreach.dataset.spec import DatasetSpec, SpecError, load_spec

__all__ = ["GenerateResult", "available_cores", "check_out", "generate", "local_workers"]


@dataclass(frozen=True)
class GenerateResult:
    """What :func:`generate` did.

    Attributes
    ----------
    out : Path
        The dataset folder.
    generated : tuple of int
        Shards written by this run.
    skipped : tuple of int
        Shards kept because their sha256 matched the manifest.
    workers : int or None
        Worker processes of the local cluster (:func:`local_workers`); None with a scheduler, or with nothing
        to generate.
    """

    out: Path
    generated: tuple[int, ...]
    skipped: tuple[int, ...]
    workers: int | None = None


def check_out(out: str | Path) -> Path:
    """The output folder; ``SpecError`` naming ``out`` if its parent folder does not exist or is no folder."""
    path = Path(out).expanduser().absolute()
    if not path.parent.is_dir():
        raise SpecError(f"out: the parent folder {str(path.parent)!r} of the output folder does not exist")
    if path.exists() and not path.is_dir():
        raise SpecError(f"out: {str(path)!r} exists and is not a folder")
    return path


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity where the system tells it, else the CPU count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def local_workers(requested: int | None, pending: int) -> int:
    """Worker processes of the local cluster for ``pending`` shards: ``requested`` (default: one per core),
    at most one per pending shard and one per core. A worker runs one shard at a time on one thread, and each
    takes about 140 MB before its first shard (12 workers for 4 shards took 1.67 GB): more of them than
    shards or cores only costs memory."""
    cores = available_cores()
    return max(1, min(requested or cores, pending, cores))


def _dashboard(client: Any) -> str | None:
    try:
        if "dashboard" not in client.scheduler_info().get("services", {}):
            return None
        return str(client.dashboard_link)
    except Exception:  # noqa: BLE001 - the address is a courtesy, never a reason to fail
        return None


def generate(
    spec: DatasetSpec | str | Path,
    out: str | Path,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    security: Any = None,
    timeout: float = CONNECT_TIMEOUT,
) -> GenerateResult:
    """Generate (or complete) the dataset of ``spec`` in ``out``: ``out/shards/*.parquet`` and ``out/manifest.json``.

    Parameters
    ----------
    spec : DatasetSpec, str or Path
        A checked spec or the path of a TOML spec (:func:`mvreach.dataset.spec.load_spec`).
    out : str or Path
        Dataset folder; created if missing, but its parent must exist.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``, ``tls://host:8786``). Default: a
        ``LocalCluster`` with ``workers`` worker processes of one thread each, closed at the end
        (:func:`mvreach.dataset.local_cluster.local_client`). A scheduler can run any code in this process
        (Dask's protocol unpickles its messages): give only one you run or trust
        (:mod:`mvreach.dataset.scheduler`).
    workers : int, optional
        Worker processes of the local cluster (>= 1); default one per core; at most one per core and one per
        shard to generate (:func:`local_workers`). Ignored with ``scheduler``.
    progress : bool
        Show a tqdm bar over shards (on standard error) and print the dashboard address.
    security : distributed.Security, optional
        TLS settings for ``scheduler``; default ``distributed.Security()``, which reads the
        ``distributed.comm.tls`` settings of the Dask configuration.
    timeout : float
        Seconds [> 0] to connect to ``scheduler`` and hear it answer as a Dask scheduler; ``ConnectionError``
        naming the address after it.

    The local cluster starts its workers as new processes, which import the caller's main module: in a
    script, call this under ``if __name__ == "__main__":`` (a clear ``RuntimeError`` says so otherwise).

    Returns
    -------
    GenerateResult
        Shards generated and skipped. Shards whose file matches the manifest's sha256 are skipped; missing or
        corrupt ones are regenerated. The manifest is rewritten after every shard, so a killed run loses at
        most the shards in flight; their half-written temporary files are removed by the next run (one run at a
        time per folder).
    """
    if not isinstance(spec, DatasetSpec):
        spec = load_spec(spec)
    path = check_out(out)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SpecError(f"workers: must be an integer >= 1, got {workers!r}")
    if isinstance(timeout, bool) or not isinstance(timeout, int | float) or not 0 < timeout < float("inf"):
        raise SpecError(f"timeout: must be a number of seconds > 0, got {timeout!r}")
    checksums = load_manifest(path, spec)
    (path / "shards").mkdir(parents=True, exist_ok=True)
    # half-written by a killed run or worker
    for stale in [*(path / "shards").glob(".shard-*.tmp"), *path.glob(f".{MANIFEST}.*.tmp")]:
        stale.unlink(missing_ok=True)
    pending = pending_shards(path, spec, checksums)
    skipped = tuple(k for k in range(spec.n_shards) if k not in set(pending))
    for k in pending:
        checksums.pop(shard_name(k, spec.format), None)
    if not pending:
        write_manifest(path, spec, checksums, complete=True)
        return GenerateResult(path, (), skipped)
    distributed = require("distributed", "dataset", "mvreach datasets")
    used_workers = None
    if scheduler is None:
        from mvreach.dataset.local_cluster import local_client  # optional: the dataset extra (imports dask)

        used_workers = local_workers(workers, len(pending))
        connection = local_client(used_workers)
    else:
        connection = connect_scheduler(scheduler, security, float(timeout))
    with connection as client:
        # the spec on record before any shard can land: a killed run leaves no shard its manifest does not explain
        write_manifest(path, spec, checksums, complete=False)
        if progress and (link := _dashboard(client)) is not None:
            print(f"dask dashboard: {link}", file=sys.stderr)
        folder = str(path / "shards")
        identity = run_id(spec, path)
        futures = [
            client.submit(generate_shard, spec, k, folder, key=f"mvreach-shard-{identity}-{k}", pure=False)
            for k in pending
        ]
        bar = None
        if progress:
            tqdm = require("tqdm", "dataset", "the dataset progress bar")
            bar = tqdm.tqdm(total=spec.n_shards, initial=len(skipped), unit="shard", file=sys.stderr)
        try:
            for future in distributed.as_completed(futures):
                k, digest = future.result()
                checksums[shard_name(k, spec.format)] = digest
                write_manifest(path, spec, checksums, complete=len(checksums) == spec.n_shards)
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
    return GenerateResult(path, tuple(pending), skipped, used_workers)
