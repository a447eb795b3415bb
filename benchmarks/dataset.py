"""Dataset throughput: motions/s of ``mvreach.dataset.generate`` with 1 and 2 workers against the batch API.

100,000 motions of the 7-DOF human arm, 1 s at 100 Hz, sigma "auto", in shards of 2,000 (the template spec).
The batch API reference plans the same motions (hand paths included) with ``mr.reach`` in chunks of 2,000 in
one process, without metrics or Parquet: once with mvreach's thread pool (one thread per core, the default)
and once with one thread (``MVREACH_NUM_THREADS=1``, in a subprocess, with the heap settings a worker gives
itself, :func:`mvreach.dataset.shards.tune_heap`), the fair reference for one worker process per core. The
dataset runs start their local cluster inside the timing.

Run: ``.venv/bin/python benchmarks/dataset.py [--count N] [--shard-size N]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
import warnings
from pathlib import Path

import mvreach as mr
import mvreach.dataset as ds


def spec_data(count: int, shard_size: int) -> dict[str, object]:
    """The template spec with ``count`` motions, 1 s at 100 Hz."""
    data = tomllib.loads(ds.TEMPLATE)
    data.update(count=count, shard_size=shard_size)
    return data


def batch_rate(spec: ds.DatasetSpec) -> float:
    """Motions/s of the batch API on the dataset's own starts and goals (one chunk per shard)."""
    from mvreach.dataset.draws import draw_parameters

    arm = mr.load_arm("human")
    chunks = [draw_parameters(spec, arm, k) for k in range(spec.n_shards)]
    begin = time.perf_counter()
    for drawn in chunks:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mr.reach(drawn["start"], drawn["goal"], 1.0, sigma="auto", arm=arm, rate=100.0)
    return spec.count / (time.perf_counter() - begin)


def one_thread_batch_rate(count: int, shard_size: int) -> float:
    """:func:`batch_rate` in a subprocess whose thread pool has one thread."""
    env = dict(os.environ, MVREACH_NUM_THREADS="1")
    command = [sys.executable, __file__, "--count", str(count), "--shard-size", str(shard_size), "--batch-only"]
    output = subprocess.run(command, env=env, check=True, capture_output=True, text=True).stdout
    return float(output.split()[-1])


def main() -> None:
    """Print motions/s of the batch API (pool and one thread) and of the dataset with 1 and 2 workers."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=100_000)
    parser.add_argument("--shard-size", type=int, default=2_000)
    parser.add_argument("--batch-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    spec = ds.parse_spec(spec_data(args.count, args.shard_size))
    if args.batch_only:
        from mvreach.dataset.shards import tune_heap

        tune_heap()  # the heap settings of a worker: the comparison measures the pipeline, not malloc
        print(batch_rate(spec))
        return
    pool = batch_rate(spec)
    single = one_thread_batch_rate(args.count, args.shard_size)
    print(
        f"{spec.count:,} motions (7-DOF human arm, 1 s at 100 Hz, shards of {spec.shard_size:,}), "
        f"{os.cpu_count()} cores"
    )
    print(f"{'run':<44} {'motions/s':>10} {'per worker / batch API':>24} {'per worker / 1-thread batch':>28}")
    print(f"{'batch API, 1 process (thread pool)':<44} {pool:>10,.0f}")
    print(f"{'batch API, 1 process, 1 thread, worker heap':<44} {single:>10,.0f}")
    for workers in (1, 2):
        folder = Path(tempfile.mkdtemp()) / "data"
        begin = time.perf_counter()
        ds.generate(spec, folder, workers=workers, progress=False)
        rate = spec.count / (time.perf_counter() - begin)
        size = sum(path.stat().st_size for path in (folder / "shards").iterdir()) / 1e6
        label = f"dataset, {workers} worker(s) ({size:,.0f} MB Parquet)"
        print(f"{label:<44} {rate:>10,.0f} {rate / workers / pool:>24.0%} {rate / workers / single:>28.0%}")
        shutil.rmtree(folder.parent)


if __name__ == "__main__":
    main()
