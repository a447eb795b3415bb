"""Measure the timings and sizes that README.md and docs/ quote, write docs/measured.json, render the pages.

The pages state no timing or size typed by hand: each one sits in a generated region,

    <!-- measured:begin NAME -->
    ... rendered from docs/measured.json by this script ...
    <!-- measured:end NAME -->

and tests/test_docs.py checks that every region matches what :func:`render` makes of docs/measured.json.

Measuring runs the commands the docs time (``mvreach reproduce``, ``compare``, ``validate-human``,
``fit-preset``, ``sigma-table``, the first motion after an install with an empty numba cache, the batch
example of docs/users/datasets.md), the speed benchmarks of ``benchmarks/run.py`` (idle and with busy loops,
as ``make bench``), the dataset throughput of ``benchmarks/dataset.py`` and the installed size of every extra
(from the installed distributions' file lists). The
machine it runs on, its load and the date go into the file's ``meta``.

Run: ``.venv/bin/python benchmarks/measure_docs.py`` (``make measured``): measure (several minutes), write
docs/measured.json, render the pages. ``--render`` only renders the pages from the existing file;
``--bench-only`` and ``--dataset-only`` measure one part anew and keep the rest.
``--data DIR``: the UE-ADL folder (default ``../shared/data/ue-adl``; without it the human-data rows are left
out).
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import importlib.util
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
MEASURED = ROOT / "docs" / "measured.json"
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
REGION = re.compile(r"(<!-- measured:begin (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- measured:end (?P=name) -->)", re.S)
BIN = Path(sys.executable).parent
DEFAULT_DATA = ROOT.parent / "shared" / "data" / "ue-adl"

# The batch example of docs/users/datasets.md ("A batch"), planned warm (numba compiled, caches filled).
BATCH_EXAMPLE = """
import time
import numpy as np
import mvreach as mr

rng = np.random.default_rng(0)
B, n = 10_000, 7
human = mr.HumanArm()
low, high = human.limits[:, 0], human.limits[:, 1]
middle, half = (low + high) / 2, (high - low) / 2
start = middle + 0.5 * half * rng.uniform(-1, 1, (B, n))
goal = middle + 0.5 * half * rng.uniform(-1, 1, (B, n))
sigma = rng.uniform(0.1, 0.4, (B, n))
mr.reach(start[:10], goal[:10], 1.0, sigma=sigma[:10], rate=100.0, dtype="float32")  # compile and warm up
times = []
for _ in range(3):
    begin = time.perf_counter()
    mr.reach(start, goal, 1.0, sigma=sigma, rate=100.0, dtype="float32")
    times.append(time.perf_counter() - begin)
print(sorted(times)[1])
"""
FIRST_MOTION = "import mvreach as mr; mr.reach([0.0, 1.5], [0.4, 1.0], 0.8, sigma=0.2, arm=mr.PlanarArm([0.35, 0.35]))"
IMPORT_TIME = "import time; begin = time.perf_counter(); import mvreach; print(time.perf_counter() - begin)"


# ---------------------------------------------------------------------------------------------------- measuring


def timed(command: list[str], cwd: Path, env: dict[str, str] | None = None) -> float:
    """Wall time [s] of ``command`` run to completion; a failure raises with the command's last error lines."""
    begin = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode:
        raise RuntimeError(f"{' '.join(command)} failed ({done.returncode}): {done.stderr[-2000:]}")
    return time.perf_counter() - begin


def printed_number(code: str, env: dict[str, str] | None = None) -> float:
    """The number the Python ``code`` prints last (run in a fresh interpreter)."""
    output = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True)
    return float(output.stdout.split()[-1])


def command_timings(work: Path, data: Path | None) -> dict[str, dict[str, Any]]:
    """Each timed command: ``{"command": shell text, "seconds": wall time}``."""
    mvreach = str(BIN / "mvreach")
    env = os.environ | {"MPLBACKEND": "Agg"}
    commands: dict[str, list[str]] = {
        "reproduce": [mvreach, "reproduce", "--out", "report", "--quiet"],
        "sigma_table": [mvreach, "sigma-table", "-o", "sigma_table.json", "--quiet"],
        "compare": [mvreach, "compare", "--out", "compare", "--quiet"],
    }
    if data is not None:
        commands |= {
            "compare_ue_adl": [mvreach, "compare", "--out", "compare_ue_adl", "--ue-adl", str(data), "--repeats", "1",
                               "--quiet"],
            "validate_human": [mvreach, "validate-human", str(data), "--out", "human", "--quiet"],
            "fit_preset": [mvreach, "fit-preset", str(data), "--out", "preset.json", "--quiet"],
        }  # fmt: skip
    results: dict[str, dict[str, Any]] = {}
    for name, command in commands.items():
        seconds = timed(command, work, env)
        shown = " ".join(["mvreach", *command[1:]]).replace(str(data), "DATA_DIR") if data else " ".join(command)
        results[name] = {"command": shown.replace(mvreach, "mvreach"), "seconds": round(seconds, 1)}
        print(f"{name}: {seconds:.1f} s", flush=True)
    cache = work / "numba_cache"
    cold_env = os.environ | {"NUMBA_CACHE_DIR": str(cache)}
    results["first_motion"] = {
        "command": "the first mr.reach after an install (empty numba cache: the kernels compile)",
        "seconds": round(timed([sys.executable, "-c", FIRST_MOTION], work, cold_env), 1),
    }
    results["next_process_motion"] = {
        "command": "the same in a new process (compiled kernels read from the cache)",
        "seconds": round(timed([sys.executable, "-c", FIRST_MOTION], work, cold_env), 1),
    }
    imports = [printed_number(IMPORT_TIME) for _ in range(5)]
    results["import"] = {
        "command": "import mvreach (median of 5 fresh processes)",
        "seconds": statistics.median(imports),
    }
    results["batch_example"] = {
        "command": "the batch example of docs/users/datasets.md, warm (median of 3 calls)",
        "seconds": round(printed_number(BATCH_EXAMPLE), 2),
    }
    compare_md = work / "compare" / "compare.md"
    results["compare"]["table"] = compare_md.read_text() if compare_md.is_file() else ""
    return results


def requirements_of(name: str, extras: set[str]) -> set[str]:
    """The installed distributions ``name[extras]`` needs, itself included (normalised names)."""
    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name

    found: set[str] = set()
    done: set[tuple[str, frozenset[str]]] = set()
    todo = [(name, frozenset(extras))]
    while todo:
        current, wanted = todo.pop()
        if (canonicalize_name(current), wanted) in done:
            continue
        done.add((canonicalize_name(current), wanted))
        try:
            dist = importlib.metadata.distribution(current)
        except importlib.metadata.PackageNotFoundError:
            continue
        found.add(canonicalize_name(current))
        for text in dist.requires or []:
            requirement = Requirement(text)
            marker = requirement.marker
            if marker is None or any(marker.evaluate({"extra": extra}) for extra in wanted or {""}):
                todo.append((requirement.name, frozenset(requirement.extras)))
    return found


def dist_bytes(name: str) -> int:
    """Bytes on disk of the installed distribution ``name`` (its RECORD's files)."""
    dist = importlib.metadata.distribution(name)
    total = 0
    for file in dist.files or []:
        path = Path(str(dist.locate_file(file)))
        if path.is_file() and not path.is_symlink():
            total += path.stat().st_size
    return total


def folder_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file() and not p.is_symlink())


def sizes() -> dict[str, Any]:
    """Installed sizes [bytes]: the core's packages, what each extra adds to them, all extras, this venv."""
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    core = requirements_of("mvreach", set()) - {"mvreach"}
    added = {}
    for extra in extras:
        closure = requirements_of("mvreach", {extra}) - {"mvreach"} - core
        added[extra] = sum(dist_bytes(name) for name in closure)
    venv = Path(sys.prefix)
    return {
        "core": sum(dist_bytes(name) for name in core),
        "extras": added,
        "venv": folder_bytes(venv),
        "venv_path": venv.name,
    }


def _run_module() -> Any:
    """benchmarks/run.py, loaded as a module."""
    spec = importlib.util.spec_from_file_location("mvreach_benchmarks", ROOT / "benchmarks" / "run.py")
    assert spec is not None and spec.loader is not None
    run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run)
    return run


#: benchmarks/run.py, loaded once.
RUN = _run_module()
#: Its suffix of the rows of a call over Ruckig's plan + sample, in short blocks in turn.
OVER_RUCKIG: str = RUN.OVER_RUCKIG


def bench() -> dict[str, Any]:
    """benchmarks/run.py's table as ``make bench`` measures it: idle, then with cores + 1 busy loops."""
    idle = RUN._in_fresh_process()
    loops = RUN._busy_processes()
    try:
        time.sleep(0.5)
        busy = RUN._in_fresh_process()
    finally:
        for process in loops:
            process.kill()
            process.wait()
    return {"idle": idle, "busy": busy, "busy_loops": len(loops), **ruckig_ratio_entries(RUN)}


#: benchmarks/dataset.py's arguments for the docs: fewer motions and rounds than its defaults, a few minutes.
DATASET_ARGUMENTS = ["--count", "40000", "--rounds", "2"]


def dataset_throughput() -> dict[str, Any]:
    """benchmarks/dataset.py's results (:func:`dataset.measure`) for :data:`DATASET_ARGUMENTS`, in a process of
    its own (it starts local Dask clusters)."""
    with tempfile.TemporaryDirectory() as folder:
        results = Path(folder) / "dataset.json"
        command = [sys.executable, str(ROOT / "benchmarks" / "dataset.py"), *DATASET_ARGUMENTS, "--json", str(results)]
        subprocess.run(command, check=True, cwd=ROOT)
        found: dict[str, Any] = json.loads(results.read_text())
    return found


def ruckig_ratio_entries(run: Any) -> dict[str, dict[str, float]]:
    """Median and range of mvreach's natural motion under limits over Ruckig's time-optimal duration (benchmarks/
    run.py ``ruckig_ratios``): the whole motion and the movement alone."""
    whole, movement = run.ruckig_ratios()
    summary = lambda ratios: {"median": statistics.median(ratios), "low": min(ratios), "high": max(ratios)}  # noqa: E731
    return {"ruckig_duration_ratio": summary(whole), "ruckig_movement_ratio": summary(movement)}


def load() -> tuple[float, float, float]:
    return os.getloadavg()


def measure(data: Path | None) -> dict[str, Any]:
    """Every measurement, with the conditions it was taken in."""
    started = datetime.datetime.now(datetime.UTC)
    load_before = load()
    with tempfile.TemporaryDirectory() as folder:
        timings = command_timings(Path(folder), data)
    result = {
        "meta": {
            "written_by": "benchmarks/measure_docs.py (make measured)",
            "date": started.strftime("%Y-%m-%d %H:%M UTC"),
            "mvreach": importlib.metadata.version("mvreach"),
            "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                     text=True).stdout.strip(),
            "python": platform.python_version(),
            "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()}",
            "load_average_before": [round(x, 2) for x in load_before],
            "conditions": "",
        },
        "timings": timings,
        "sizes": sizes(),
        "bench": bench(),
        "dataset": dataset_throughput(),
    }  # fmt: skip
    result["meta"]["load_average_after"] = [round(x, 2) for x in load()]
    result["meta"]["minutes"] = round((datetime.datetime.now(datetime.UTC) - started).total_seconds() / 60, 1)
    return result


# ---------------------------------------------------------------------------------------------------- rendering


def seconds(value: float) -> str:
    """A wall time for people: ``0.8 s``, ``39 s``, ``3.7 min``."""
    if value < 10:
        return f"{value:.1f} s" if value >= 0.1 else f"{value * 1e3:.0f} ms"
    if value < 120:
        return f"{value:.0f} s"
    return f"{value / 60:.1f} min"


def gigabytes(value: float) -> str:
    return f"{value / 1e9:.2f} GB" if value >= 1e8 else f"{value / 1e6:.0f} MB"


def bench_value(name: str, value: float) -> str:
    """A benchmark figure: a rate for the rows named "... [unit/s]" (the batch rows' motions/s), else a time [s]
    in us, ms or s."""
    if name.endswith("/s]"):
        return f"{value:,.0f} {name[name.rindex('[') + 1 : -1]}"
    if name.endswith(OVER_RUCKIG):
        return f"{value:.2f} x"
    if value >= 1.0:
        return f"{value:.2f} s"
    return f"{value * 1e6:,.1f} us" if value < 1e-3 else f"{value * 1e3:,.2f} ms"


def conditions(measured: dict[str, Any], part: str | None = None) -> str:
    """Where and when, and how busy the machine was (1-minute load averages at the start and at the end); for
    ``part`` = "bench" the benchmark's own when it was measured alone (``--bench-only``)."""
    meta = {**measured["meta"], **measured.get(part or "", {}).get("meta", {})}
    note = f" {meta['conditions']}" if meta.get("conditions") else ""
    return (
        f"*Measured by `{meta.get('command', 'make measured')}` on {meta['date']} ({meta['machine']}, Python "
        f"{meta['python']}, mvreach {meta['mvreach']}; load average {meta['load_average_before'][0]:.1f} at the start, "
        f"{meta['load_average_after'][0]:.1f} at the end).{note}*"
    )


TIMED_ROWS = {
    "import": "`import mvreach`",
    "first_motion": "the first motion after an install (the numba kernels compile once)",
    "next_process_motion": "the first motion of a later process (compiled kernels from the cache)",
    "batch_example": "the batch of 10,000 motions in {doc}`users/datasets`",
    "reproduce": "`mvreach reproduce` (`make report`)",
    "sigma_table": "`mvreach sigma-table` (what `reproduce --refit` adds)",
    "compare": "`mvreach compare`",
    "compare_ue_adl": "`mvreach compare --ue-adl DATA_DIR --repeats 1` (development set)",
    "validate_human": "`mvreach validate-human DATA_DIR` (`make validate`, 160 development trials)",
    "fit_preset": "`mvreach fit-preset DATA_DIR` (160 development trials)",
}


def render_timings(measured: dict[str, Any]) -> str:
    lines = ["| what | wall time |", "| --- | --- |"]
    for key, label in TIMED_ROWS.items():
        if key in measured["timings"]:
            lines.append(f"| {label} | {seconds(measured['timings'][key]['seconds'])} |")
    return "\n".join(lines) + "\n\n" + conditions(measured) + "\n"


def render_sizes(measured: dict[str, Any]) -> str:
    found = measured["sizes"]
    lines = ["| install | size on disk |", "| --- | --- |", f"| the core's packages | {gigabytes(found['core'])} |"]
    for extra, size in found["extras"].items():
        if extra not in ("all", "dev"):
            implied = " (with `urdf`)" if extra == "robots" else ""
            lines.append(f"| + `{extra}`{implied} | {gigabytes(size)} |")
    lines.append(f"| + `all` (every extra; shared packages counted once) | {gigabytes(found['extras']['all'])} |")
    lines.append(f"| + `dev` (the test and lint tools) | {gigabytes(found['extras']['dev'])} |")
    lines.append(f"| the whole `.venv` of `make test` (`.[all,dev]`, pip, caches) | {gigabytes(found['venv'])} |")
    note = (
        "*Sizes of the installed packages' files (their pip records), measured by `make measured` on "
        f"{measured['meta']['date']}; what an extra adds leaves out the packages the core already has.*"
    )
    return "\n".join(lines) + "\n\n" + note + "\n"


BENCH_ROWS = {
    "reach(preset='human', arm=HumanArm()), new goal each call, 1 kHz": '`reach(start, goal, preset="human", '
    "arm=mr.HumanArm())`, a new goal every call",
    "reach(duration=1, sigma='auto', arm=HumanArm()), new goal each call, 1 kHz": "`reach(..., 1.0, "
    'sigma="auto", arm=mr.HumanArm())`, a new goal every call',
    "reach, one 7-joint motion, 1 kHz, 1.3 s": "one 7-joint reach, 1 kHz, 1.3 s, replanned with the same settings "
    "(new start and goal)",
    "reach, one 7-joint motion, 1 kHz, 1.3 s, new sigma each call": "the same with a new sigma every call (nothing "
    "reused)",
    "Ruckig calculate + 1,301 at_time samples, 7 joints": "Ruckig calculate + 1,301 samples, same move",
    "reach, one 7-joint motion with lag 0.05 s, 1 kHz, 1.3 s, new sigma each call": "the same reach with lag 0.05 "
    "s, new sigma every call",
    "solve_gains, 7 joints, t_f = 1 s": "`solve_gains`, 7 joints (arrays computed on first read)",
    "FeedbackLaw(solve_gains(...)), 7 joints, new sigma each call": "`FeedbackLaw(solve_gains(...))`, 7 joints, a "
    "new sigma every call",
    "ReachController, 7 joints, new sigma each call": "`ReachController`, 7 joints, a new sigma every call",
    "ReachController(preset='human', arm=HumanArm()), new goal each call": "`ReachController(..., "
    'preset="human", arm=mr.HumanArm())`, a new goal every call',
    "FeedbackLaw.step, 7 joints": "`FeedbackLaw.step`, 7 joints",
    "FeedbackLaw(t, q, qd) (checked), 7 joints": "`law(t, q, qd)` (checked), 7 joints",
    "ReachController.step, 7 joints": "`ReachController.step`, 7 joints",
    "ReachController.step after t_f (settling, re-planned each call), 7 joints": "`ReachController.step` after "
    "t_f (settling re-planned from the measured state)",
    "reach, two-link 0.6 s (0.44 + 0.16 settle), 100 Hz": "two-link 0.6 s reach at 100 Hz",
    "reach, batch of 1,000 7-joint motions, own sigma, float64 [motions/s]": "batch of 1,000 7-joint motions (own "
    "sigma), float64",
    "reach, batch of 1,000 7-joint motions, own sigma, float32 [motions/s]": "the same, float32",
    "reach, batch of 1,000 human-preset motions, 1 s, 100 Hz, 1 thread(s) [motions/s]": "batch of 1,000 "
    "human-preset motions, 1 s at 100 Hz, on 1 thread",
    "reach, batch of 1,000 human-preset motions, 1 s, 100 Hz, 2 thread(s) [motions/s]": "the same on 2 threads",
    "reach, the same batch in a fresh process, default heap, 1 thread(s) [motions/s]": "the same batch first thing "
    "in a fresh process, glibc's default heap, 1 thread",
    "reach, the same batch in a fresh process, default heap, 2 thread(s) [motions/s]": "the same on 2 threads",
    "reach, the same batch in a fresh process, after mr.tune_heap(), 1 thread(s) [motions/s]": "the same after "
    "`mr.tune_heap()`, 1 thread",
    "reach, the same batch in a fresh process, after mr.tune_heap(), 2 thread(s) [motions/s]": "the same on 2 threads",
    "simulate, 10,000 samples of one 7-joint motion, dt = 1 ms": "`simulate`, 10,000 noisy paths of one 7-joint "
    "motion, dt = 1 ms",
}


def render_bench(measured: dict[str, Any]) -> str:
    found = measured["bench"]
    lines = ["| | p50 | p50, busy loops | p99, busy loops |", "|---|---|---|---|"]
    for key, label in BENCH_ROWS.items():
        if key in found["idle"]:
            idle, busy = found["idle"][key], found["busy"][key]
            lines.append(
                f"| {label} | {bench_value(key, idle[0])} | {bench_value(key, busy[0])} | {bench_value(key, busy[1])} |"
            )
    ratio, movement = found["ruckig_duration_ratio"], found.get("ruckig_movement_ratio")
    moving = (
        f"; the movement alone, without the settling, {movement['median']:.2f} x ({movement['low']:.2f}-"
        f"{movement['high']:.2f})"
        if movement
        else ""
    )
    return (
        "\n".join(lines)
        + f"\n\nUnder velocity, acceleration and jerk limits with no duration given, the natural motion (its shape "
        f"kept, its time stretched until the first limit binds) takes {ratio['median']:.2f} x Ruckig's time-optimal "
        f"duration under the same limits (sigma 0.2, lag 0.05 s, 20 random 7-joint moves, range {ratio['low']:.2f}-"
        f"{ratio['high']:.2f}){moving}.\n\n"
        f"*`benchmarks/run.py` (`make bench`): p50 in a fresh process, then again with {found['busy_loops']} busy-loop "
        "processes in sessions of their own; Ruckig in the same process. Batch rows are rates (the p99 one: the rate "
        "of the 99th-percentile call).* " + conditions(measured, "bench") + "\n"
    )


#: The README's speed rows: the calls users make, over Ruckig's plan + sample of the same run.
SPEED_ROWS = {
    "reach(preset='human', arm=HumanArm()), new goal each call, 1 kHz": "the human preset, a new goal",
    "reach(duration=1, sigma='auto', arm=HumanArm()), new goal each call, 1 kHz": '`sigma="auto"`, a new goal',
    "reach, one 7-joint motion, 1 kHz, 1.3 s": "one sigma, replanned (new start and goal)",
    "reach, one 7-joint motion, 1 kHz, 1.3 s, new sigma each call": "a new sigma every call",
}
RUCKIG_ROW = "Ruckig calculate + 1,301 at_time samples, 7 joints"


def render_speed(measured: dict[str, Any]) -> str:
    """The README's speed table: the reach calls users make over Ruckig's plan + sample, idle and busy."""
    found = measured["bench"]
    idle, busy = found["idle"], found["busy"]
    lines = ["| one 7-joint motion at 1 kHz | p50 | over Ruckig, p50 (busy) | p99 over Ruckig's p99, busy |",
             "|---|---|---|---|"]  # fmt: skip
    for key, label in SPEED_ROWS.items():
        if key + OVER_RUCKIG in idle:  # in short blocks in turn: the ratio of the same moments
            ratio, loaded, tail = idle[key + OVER_RUCKIG][0], busy[key + OVER_RUCKIG][0], busy[key + OVER_RUCKIG][1]
        elif key in idle and RUCKIG_ROW in idle:  # an earlier record: ratios of separate blocks
            ratio, loaded = idle[key][0] / idle[RUCKIG_ROW][0], busy[key][0] / busy[RUCKIG_ROW][0]
            tail = busy[key][1] / busy[RUCKIG_ROW][1]
        else:
            continue
        lines.append(f"| {label} | {bench_value(key, idle[key][0])} | {ratio:.2f} ({loaded:.2f}) | {tail:.2f} |")
    lines.append(
        f"| Ruckig calculate + sampling, the same move | {bench_value(RUCKIG_ROW, idle[RUCKIG_ROW][0])} | 1 | 1 |"
    )
    return "\n".join(lines) + "\n\n" + conditions(measured, "bench") + "\n"


def render_ruckig(measured: dict[str, Any]) -> str:
    """The README's sentence on the natural motion under limits against Ruckig's time-optimal one."""
    ratio, movement = measured["bench"]["ruckig_duration_ratio"], measured["bench"]["ruckig_movement_ratio"]
    return (
        f"On 20 random 7-joint moves under random limits (sigma 0.2, lag 0.05 s; `benchmarks/run.py`), the whole "
        f"natural motion takes {ratio['median']:.2f} x Ruckig's time-optimal duration under the same limits (median; "
        f"{ratio['low']:.2f}-{ratio['high']:.2f}), the movement without its settling {movement['median']:.2f} x "
        f"({movement['low']:.2f}-{movement['high']:.2f}).\n"
    )


def render_compare(measured: dict[str, Any]) -> str:
    """The first movement set's table of ``mvreach compare`` (compare.md), as the command wrote it."""
    text = measured["timings"]["compare"]["table"]
    table = re.search(r"^\|.*?(?=\n\n|\Z)", text, re.S | re.M)
    loses = re.search(r"^mvreach loses on:.*$", text, re.M)
    body = table.group(0).strip() + "\n" if table else ""
    if loses:
        body += "\n" + loses.group(0).strip() + "\n"
    date = measured["meta"]["date"]
    return body + f"\n*`mvreach compare` run by `make measured` on {date}; the runtimes [s] are that machine's.*\n"


def render_dataset(measured: dict[str, Any]) -> str:
    """docs/users/datasets.md's throughput: benchmarks/dataset.py's rates and ratios, and one shard's stages."""
    found = measured["dataset"]
    rates, ratios, steady, stages = found["rates"], found["ratios"], found["after_startup"], found["stages"]
    plan, arrays, parquet = (stages[name] * 1e3 for name in ("batch API", "shard arrays", "Parquet file"))
    lines = [
        f"`benchmarks/dataset.py {' '.join(DATASET_ARGUMENTS)}`: {found['count']:,} human-arm motions of 1 s at "
        f"100 Hz, {found['dtype']}, in shards of {found['shard_size']:,}; the whole `generate` call timed, the "
        f"cluster's start and close included; medians of {found['rounds']} interleaved rounds.",
        "",
        "| run | motions/s | over its batch API reference (after start-up) |",
        "|---|---|---|",
        f"| batch API, 1 thread | {rates['batch API, 1 thread']:,.0f} | |",
        f"| batch API, its thread pool | {rates['batch API, thread pool']:,.0f} | |",
        f"| 2 x batch API, 1 thread each, side by side | {rates['2 x batch API, 1 thread']:,.0f} | |",
        f"| dataset, 1 worker | {rates['dataset, 1 worker']:,.0f} | {ratios['dataset, 1 worker']['1t']:.0%} of "
        f"the 1-thread batch ({steady['1 worker']:.0%}) |",
        f"| dataset, 2 workers | {rates['dataset, 2 workers']:,.0f} | {ratios['dataset, 2 workers']['2x1t']:.0%} "
        f"of 2 x 1-thread ({steady['2 workers']:.0%}) |",
        "",
        f"A shard of {found['shard_size']:,} motions takes {plan:.0f} ms to plan with the batch API on one "
        f"thread, {arrays - plan:.0f} ms more for its hand paths, metrics and arrays, and {parquet:.0f} ms for "
        "its Parquet file (encoding, sha256, writing into the page cache).",
        "",
        conditions(measured, "dataset"),
    ]
    return "\n".join(lines) + "\n"


RENDERERS: dict[str, Callable[[dict[str, Any]], str]] = {
    "timings": render_timings,
    "sizes": render_sizes,
    "bench": render_bench,
    "compare": render_compare,
    "ruckig": render_ruckig,
    "speed": render_speed,
    "dataset": render_dataset,
}


def render(text: str, measured: dict[str, Any]) -> str:
    """``text`` with every generated region rendered anew from ``measured`` (an unknown region name raises)."""

    def one(match: re.Match[str]) -> str:
        name = match.group("name")
        if name not in RENDERERS:
            raise KeyError(f"unknown generated region {name!r} (known: {', '.join(RENDERERS)})")
        return match.group(1) + RENDERERS[name](measured) + match.group(4)

    return REGION.sub(one, text)


def render_pages(measured: dict[str, Any]) -> list[Path]:
    """Rewrite the generated regions of README.md and docs/; the pages that changed."""
    changed = []
    for page in PAGES:
        text = page.read_text()
        new = render(text, measured)
        if new != text:
            page.write_text(new)
            changed.append(page)
    return changed


def remeasure(part: str, measure_part: Callable[[], dict[str, Any]], command: str, note: str) -> None:
    """Measure ``part`` of docs/measured.json anew with ``measure_part`` (the rest kept), with its own meta: when,
    at which commit, how busy the machine was, and the ``command`` that measured it."""
    measured = json.loads(MEASURED.read_text())
    started, load_before = datetime.datetime.now(datetime.UTC), load()
    measured[part] = measure_part()
    measured[part]["meta"] = {
        "date": started.strftime("%Y-%m-%d %H:%M UTC"),
        "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                 text=True).stdout.strip(),
        "mvreach": importlib.metadata.version("mvreach"),
        "load_average_before": [round(x, 2) for x in load_before],
        "load_average_after": [round(x, 2) for x in load()],
        "conditions": note,
        "command": command,
    }  # fmt: skip
    MEASURED.write_text(json.dumps(measured, indent=1) + "\n")
    print(f"wrote the {part} part of {MEASURED.relative_to(ROOT)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--render", action="store_true", help="only render the pages from docs/measured.json")
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="the UE-ADL folder")
    parser.add_argument("--conditions", default="", help="a note on the machine's state, stored in meta")
    parser.add_argument("--bench-only", action="store_true", help="re-measure only the benchmark table (make bench)")
    parser.add_argument("--dataset-only", action="store_true", help="re-measure only the dataset throughput")
    args = parser.parse_args()
    if args.bench_only or args.dataset_only:
        part, measure_part = ("bench", bench) if args.bench_only else ("dataset", dataset_throughput)
        remeasure(part, measure_part, f"python benchmarks/measure_docs.py --{part}-only", args.conditions)
    elif not args.render:
        data = args.data.resolve() if args.data.is_dir() else None
        measured = measure(data)
        measured["meta"]["conditions"] = args.conditions
        MEASURED.write_text(json.dumps(measured, indent=1) + "\n")
        print(f"wrote {MEASURED.relative_to(ROOT)} in {measured['meta']['minutes']} min")
    measured = json.loads(MEASURED.read_text())
    for page in render_pages(measured):
        print(f"rendered {page.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
