"""Dataset throughput: motions/s of ``mvreach.dataset.generate`` with 1 and 2 workers against the batch API.

100,000 motions of the 7-DOF human arm, 1 s at 100 Hz, sigma "auto", in shards of 2,000 (the template spec),
samples stored in float32 (the default; ``--dtype float64`` for the planner's precision, the batch API then
returns float64 too).
The batch API references plan the same motions with ``mr.reach`` in chunks of 2,000, each in a fresh process
(as a worker is), without hand paths (a motion's is computed when first read), metrics or files. A reference's
processes import mvreach and draw their motions first, then start planning together; its rate is all the
motions over the time from that start to the last process's end:

- ``batch API, 1 thread``: one process whose thread pool has one thread (``MVREACH_NUM_THREADS=1``), in the
  environment a Dask nanny gives its workers (``distributed.nanny.pre-spawn-environ``: one OpenBLAS, OpenMP and
  MKL thread, whose busy-waiting OpenBLAS threads would otherwise spend a second core's time) and with the heap
  settings a worker gives itself (:func:`mvreach.dataset.shards.tune_heap`): the reference for one worker
  process per core;
- ``batch API, thread pool``: one process with mvreach's default pool (one thread per core);
- ``2 x batch API, 1 thread``: two such one-thread processes at once, each planning half the motions: what two
  processes get from this machine's two cores and shared memory, the ceiling of two workers.

The references time the planning only. The dataset runs time the whole of ``generate``: the local cluster's
start and close, the workers' imports and warm-up, the metrics and the Parquet files (in a temporary folder).
The rate after start-up counts the dataset's shard files after the first one over the time from the first file
to the last (their modification times): what larger datasets tend to. Against it the references still include
their warm-up (numba's compiled code loaded in the first chunk), about 1 % of their time for 100,000 motions.

This machine's speed drifts over minutes, so the runs are interleaved in rounds and every ratio is taken within a
round; the table gives the medians over rounds.

Run: ``.venv/bin/python benchmarks/dataset.py [--count N] [--shard-size N] [--rounds R] [--dtype float64]
[--json FILE]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
import warnings
from pathlib import Path
from typing import Any

import mvreach as mr
import mvreach.dataset as ds


def spec_data(args: argparse.Namespace) -> dict[str, object]:
    """The template spec with ``args.count`` motions in shards of ``args.shard_size``, samples in ``args.dtype``."""
    data = tomllib.loads(ds.TEMPLATE)
    data.update(count=args.count, shard_size=args.shard_size, dtype=args.dtype)
    return data


def plan_chunk(spec: ds.DatasetSpec, arm: object, drawn: dict[str, object]) -> object:
    """The batch API on one shard's drawn starts and goals, as the template spec plans them (1 s, 100 Hz)."""
    return mr.reach(drawn["start"], drawn["goal"], 1.0, sigma="auto", arm=arm, rate=100.0, dtype=spec.dtype)


def batch_run(spec: ds.DatasetSpec, shards: range) -> float:
    """Plan the dataset's own starts and goals of ``shards`` with the batch API (one chunk per shard) once the
    parent says go (a line on standard input, after this process said ready), and return the wall-clock time
    [s since the epoch] it finished."""
    from mvreach.dataset.draws import draw_parameters

    arm = mr.load_arm("human")
    chunks = [draw_parameters(spec, arm, k) for k in shards]
    print("ready", flush=True)
    sys.stdin.readline()
    for drawn in chunks:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            plan_chunk(spec, arm, drawn)
    return time.time()


def batch_processes(args: argparse.Namespace, threads: int | None, processes: int = 1) -> float:
    """Motions/s of ``processes`` batch processes at once, each planning its share of the shards: all the motions
    over the wall-clock time from a common start (once every process has imported and drawn its motions) to the
    last one's end."""
    env = dict(os.environ)
    if threads is not None:
        import dask.config
        import distributed  # noqa: F401 - its configuration defaults

        env.update({name: str(value) for name, value in dask.config.get("distributed.nanny.pre-spawn-environ").items()})
        env["MVREACH_NUM_THREADS"] = str(threads)
    if -(-args.count // args.shard_size) < processes:
        raise ValueError(f"--count: {processes} batch processes need at least {processes} shards")
    command = [sys.executable, __file__, "--count", str(args.count), "--shard-size", str(args.shard_size), "--dtype",
               args.dtype]  # fmt: skip
    running = [
        subprocess.Popen(
            [*command, "--batch-part", f"{part}/{processes}"],
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        for part in range(processes)
    ]
    for process in running:
        assert process.stdout is not None and process.stdout.readline().strip() == "ready"
    start = time.time()
    for process in running:
        assert process.stdin is not None
        process.stdin.write("go\n")
        process.stdin.flush()
    ends = []
    for process in running:
        output, _ = process.communicate()
        if process.returncode != 0:
            raise RuntimeError(f"batch process failed ({process.returncode})")
        ends.append(float(output.split()[-1]))
    return args.count / (max(ends) - start)


def shard_stages(spec: ds.DatasetSpec, shards: int = 6) -> dict[str, float]:
    """Median seconds per shard, in this process on one thread, of the stages of a shard: its motions planned by
    the batch API alone, the whole of its arrays (planning, metrics, assembly) and its Parquet file (encoding,
    hashing, writing). The first shard warms up and is not counted."""
    from mvreach.core.threads import serial
    from mvreach.dataset.draws import draw_parameters
    from mvreach.dataset.parquet import write_parquet
    from mvreach.dataset.shards import shard_arrays, tune_heap

    tune_heap()
    arm = mr.load_arm("human")
    times: dict[str, list[float]] = {"batch API": [], "shard arrays": [], "Parquet file": []}
    folder = Path(tempfile.mkdtemp())
    with serial(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for k in range(min(shards + 1, spec.n_shards)):
            drawn = draw_parameters(spec, arm, k)
            begin = time.perf_counter()
            plan_chunk(spec, arm, drawn)
            planned = time.perf_counter()
            arrays = shard_arrays(spec, k)
            assembled = time.perf_counter()
            write_parquet(arrays, folder / f"{k}.parquet")
            written = time.perf_counter()
            if k:
                for name, seconds in zip(
                    times, (planned - begin, assembled - planned, written - assembled), strict=True
                ):
                    times[name].append(seconds)
    shutil.rmtree(folder)
    return {name: statistics.median(values) for name, values in times.items()} | {"measured": len(times["batch API"])}


def dataset_rate(spec: ds.DatasetSpec, workers: int) -> tuple[float, float, float]:
    """Motions/s of ``generate`` on a local cluster of ``workers`` (its start and close included), the motions/s
    after start-up (the shards written after the first one over the time from the first file to the last, by
    their modification times) and the MB written."""
    folder = Path(tempfile.mkdtemp()) / "data"
    try:
        begin = time.perf_counter()
        ds.generate(spec, folder, workers=workers, progress=False)
        rate = spec.count / (time.perf_counter() - begin)
        files = [path.stat() for path in (folder / "shards").iterdir()]
        written = sorted(stat.st_mtime for stat in files)
        steady = (len(written) - 1) * spec.shard_size / (written[-1] - written[0])
        size = sum(stat.st_size for stat in files) / 1e6
    finally:
        shutil.rmtree(folder.parent)
    return rate, steady, size


def main() -> None:
    """Print the motions/s of the batch API references and of the dataset with 1 and 2 workers."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=100_000)
    parser.add_argument("--shard-size", type=int, default=2_000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--dtype", default="float32", choices=["float32", "float64"], help="of the stored samples")
    parser.add_argument("--json", help="also write the results to this file (benchmarks/measure_docs.py reads it)")
    parser.add_argument("--batch-part", help=argparse.SUPPRESS)
    args = parser.parse_args()
    spec = ds.parse_spec(spec_data(args))
    if args.batch_part:
        from mvreach.dataset.shards import tune_heap

        tune_heap()  # the heap settings of a worker: the comparison measures the pipeline, not malloc
        part, parts = (int(x) for x in args.batch_part.split("/"))
        print(batch_run(spec, range(part, spec.n_shards, parts)))
        return
    results = measure(spec, args)
    print()
    print_table(results)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n")


def measure(spec: ds.DatasetSpec, args: argparse.Namespace) -> dict[str, Any]:
    """The rates of every run (motions/s, medians over ``args.rounds`` interleaved rounds), their ratios to the
    batch API references within each round, the rates after start-up and one shard's stages: what
    :func:`print_table` prints and ``--json`` writes (``benchmarks/measure_docs.py`` renders docs/users/datasets.md's
    throughput from it)."""
    runs: dict[str, list[float]] = {}
    sizes = []
    steady: dict[str, list[float]] = {}  # after start-up, over the reference of the same round
    for round_ in range(args.rounds):
        measured = {
            "batch API, 1 thread": batch_processes(args, threads=1),
            "dataset, 1 worker": (one_worker := dataset_rate(spec, 1))[0],
            "batch API, thread pool": batch_processes(args, threads=None),
            "2 x batch API, 1 thread": batch_processes(args, threads=1, processes=2),
        }
        measured["dataset, 2 workers"], two_steady, size = dataset_rate(spec, 2)
        sizes.append(size)
        steady.setdefault("1 worker", []).append(one_worker[1] / measured["batch API, 1 thread"])
        steady.setdefault("2 workers", []).append(two_steady / measured["2 x batch API, 1 thread"])
        for name, rate in measured.items():
            runs.setdefault(name, []).append(rate)
        print(f"round {round_ + 1}: " + ", ".join(f"{name} {rate:,.0f}" for name, rate in measured.items()), flush=True)
    one, pool, two = (runs[name] for name in REFERENCES)
    ratios = {
        "dataset, 1 worker": {"1t": [d / b for d, b in zip(runs["dataset, 1 worker"], one, strict=True)]},
        "dataset, 2 workers": {
            "1t": [d / 2 / b for d, b in zip(runs["dataset, 2 workers"], one, strict=True)],
            "2x1t": [d / b for d, b in zip(runs["dataset, 2 workers"], two, strict=True)],
            "pool": [d / b for d, b in zip(runs["dataset, 2 workers"], pool, strict=True)],
        },
    }
    return {
        "count": spec.count, "shard_size": spec.shard_size, "n_shards": spec.n_shards, "dtype": spec.dtype,
        "rounds": args.rounds,
        "cores": os.cpu_count(), "parquet_mb": statistics.median(sizes),
        "rates": {name: statistics.median(rates) for name, rates in runs.items()},
        "ratios": {name: {key: statistics.median(values) for key, values in cells.items()}
                   for name, cells in ratios.items()},
        "round_ratios": {"1 worker / 1-thread batch": ratios["dataset, 1 worker"]["1t"],
                         "2 workers / 2 x 1-thread batch": ratios["dataset, 2 workers"]["2x1t"]},
        "after_startup": {name: statistics.median(values) for name, values in steady.items()},
        "stages": shard_stages(spec),
    }  # fmt: skip


#: The batch API references, in the order of :func:`measure`'s ratios (1 thread, thread pool, 2 x 1 thread).
REFERENCES = ("batch API, 1 thread", "batch API, thread pool", "2 x batch API, 1 thread")


def print_table(results: dict[str, Any]) -> None:
    """The table of :func:`measure`'s ``results``."""
    print(
        f"{results['count']:,} motions (7-DOF human arm, 1 s at 100 Hz, shards of {results['shard_size']:,}, "
        f"{results['dtype']}, {results['parquet_mb']:,.0f} MB of Parquet), {results['cores']} cores, median of "
        f"{results['rounds']} rounds"
    )
    header = ["run", "motions/s", "per worker / 1-thread batch", "/ 2 x 1-thread batch", "/ thread-pool batch"]
    print(f"{header[0]:<26} {header[1]:>10} {header[2]:>28} {header[3]:>21} {header[4]:>20}")
    for name, rate in results["rates"].items():
        cells = results["ratios"].get(name, {})
        shown = [f"{cells[key]:.0%}" if key in cells else "" for key in ("1t", "2x1t", "pool")]
        print(f"{name:<26} {rate:>10,.0f} {shown[0]:>28} {shown[1]:>21} {shown[2]:>20}")
    print("per round, dataset / reference: " + "; ".join(
        f"{name} {', '.join(f'{value:.0%}' for value in values)}" for name, values in results["round_ratios"].items()
    ))  # fmt: skip
    steady = results["after_startup"]
    print(
        "after start-up (the shard files after the first one, over the time from the first to the last): "
        f"1 worker {steady['1 worker']:.0%} of the 1-thread batch, 2 workers {steady['2 workers']:.0%} of 2 x "
        "1-thread batch"
    )
    stages = results["stages"]
    plan, arrays, parquet = (stages[name] for name in ("batch API", "shard arrays", "Parquet file"))
    measured = f"median of {stages['measured']:.0f}"
    print(f"\none shard of {results['shard_size']:,} motions, in this process on one thread ({measured}):")
    print(f"  planned by the batch API     {plan * 1e3:7.0f} ms")
    print(f"  its arrays (+ metrics)       {arrays * 1e3:7.0f} ms  (+{arrays / plan - 1:.0%})")
    print(f"  its Parquet file (+ sha256)  {parquet * 1e3:7.0f} ms  (+{parquet / plan:.0%})")
    whole = results["count"] / results["rates"]["dataset, 1 worker"]
    per_shard = (arrays + parquet) * results["n_shards"]
    print(
        f"  1-worker run: {whole:.1f} s, of which {per_shard:.1f} s these stages and {whole - per_shard:.1f} s the "
        "rest (cluster start and close, the worker's imports and warm-up, Dask)"
    )


if __name__ == "__main__":
    main()
