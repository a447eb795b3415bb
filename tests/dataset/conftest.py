"""A Dask scheduler and 2 workers started as separate processes on localhost, shared by the dataset tests.

The ``cluster`` fixture runs ``dask scheduler`` and two ``dask worker`` processes (each a nanny with one
worker process of one thread, so a killed worker process is restarted), the way ``mvreach dataset
--scheduler ADDRESS`` meets a real cluster. Their logs go to files in a temporary folder; a failing test that
used the cluster gets their last lines in its report.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")
pytest.importorskip("pandas")

from mvreach.dataset import TEMPLATE  # noqa: E402

WORKERS = 2
#: A hand box that inverse kinematics reaches from the template's start box (the IK makes shards slow).
HAND_LOW = [0.0, -0.45, -0.25]
HAND_HIGH = [0.1, -0.35, -0.15]


def small_spec(**changes: Any) -> dict[str, Any]:
    """The template spec, small: 240 motions in 8 shards at 50 Hz."""
    data = tomllib.loads(TEMPLATE)
    data.update(count=240, shard_size=30)
    data["motion"]["rate"] = 50.0
    data["motion"]["durations"] = [0.8, 1.0]
    del data["motion"]["duration"]
    for key, value in changes.items():
        data[key] = value
    return data


def slow_spec() -> dict[str, Any]:
    """4 shards of 100 motions with hand goals by inverse kinematics: ~0.7 s a shard, to catch one in flight."""
    return small_spec(count=400, shard_size=100, goal={"hand_low": HAND_LOW, "hand_high": HAND_HIGH})


def shard_bytes(out: Path) -> dict[str, bytes]:
    """``{file name: bytes}`` of the shards in ``out/shards``."""
    return {path.name: path.read_bytes() for path in sorted((out / "shards").glob("shard-*"))}


def toml_text(data: dict[str, Any]) -> str:
    """A minimal TOML writer for the spec's tables (numbers, strings, lists)."""

    def value(item: Any) -> str:
        return repr(item) if not isinstance(item, str) else f'"{item}"'

    lines = [f"{key} = {value(item)}" for key, item in data.items() if not isinstance(item, dict)]
    for key, table in data.items():
        if isinstance(table, dict):
            lines.append(f"[{key}]")
            lines.extend(f"{name} = {value(item)}" for name, item in table.items())
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Cluster:
    """A running scheduler and its workers: OS processes, each the leader of its own process group."""

    scheduler_address: str
    scheduler: subprocess.Popen[bytes]
    workers: tuple[subprocess.Popen[bytes], ...]
    logs: Path

    def log_tail(self, lines: int = 40) -> str:
        """The last ``lines`` lines of each process's log."""
        return _log_tail(self.logs, lines)


def _log_tail(logs: Path, lines: int = 40) -> str:
    parts = []
    for path in sorted(logs.glob("*.log")):
        text = path.read_text(errors="replace").splitlines()[-lines:]
        parts.append(f"--- {path.name} ---\n" + "\n".join(text))
    return "\n".join(parts)


def _dask(command: str) -> list[str]:
    """``dask COMMAND`` next to this Python, or ``python -m distributed.cli.dask_COMMAND``."""
    script = Path(sys.executable).with_name("dask")
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script), command]
    return [sys.executable, "-m", f"distributed.cli.dask_{command}"]


def _start(args: list[str], log: Path) -> subprocess.Popen[bytes]:
    with log.open("wb") as file:
        return subprocess.Popen(
            args,
            stdin=subprocess.DEVNULL,
            stdout=file,
            stderr=subprocess.STDOUT,
            cwd=log.parent,
            start_new_session=True,  # its own process group: the nanny's worker process goes with it
        )


def _signal_group(process: subprocess.Popen[bytes], sig: signal.Signals) -> None:
    try:
        os.killpg(process.pid, sig)
    except ProcessLookupError:
        pass


def _stop(processes: list[subprocess.Popen[bytes]]) -> None:
    """SIGTERM each group (workers before the scheduler), SIGKILL what is left after a grace time, and reap."""
    for group in (processes[1:], processes[:1]):
        for process in group:
            _signal_group(process, signal.SIGTERM)
        deadline = time.monotonic() + 10
        for process in group:
            try:
                process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    for process in processes:
        _signal_group(process, signal.SIGKILL)  # children still alive in the group, and a leader that hung
        process.wait()


def _scheduler_address(file: Path, scheduler: subprocess.Popen[bytes], timeout: float) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if scheduler.poll() is not None:
            raise RuntimeError(f"dask scheduler exited with code {scheduler.returncode}\n{_log_tail(file.parent)}")
        try:
            return str(json.loads(file.read_text())["address"])
        except (OSError, ValueError, KeyError):  # not written yet, or half written
            time.sleep(0.05)
    raise TimeoutError(f"dask scheduler wrote no address to {file} in {timeout} s")


@pytest.fixture(scope="session")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cluster]:
    """A scheduler and 2 workers (nanny + one single-threaded worker process each) on 127.0.0.1, as processes."""
    import distributed

    logs = tmp_path_factory.mktemp("dask-cluster")
    scheduler_file = logs / "scheduler.json"
    processes: list[subprocess.Popen[bytes]] = []
    try:
        scheduler = _start(
            [
                *_dask("scheduler"),
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--dashboard-address",
                "127.0.0.1:0",  # its HTTP server (health, metrics) still listens: on loopback, any free port
                "--scheduler-file",
                str(scheduler_file),
            ],
            logs / "scheduler.log",
        )
        processes.append(scheduler)
        address = _scheduler_address(scheduler_file, scheduler, timeout=300)
        for index in range(WORKERS):
            worker_args = [
                *_dask("worker"),
                address,
                "--nworkers",
                "1",
                "--nthreads",
                "1",
                "--host",
                "127.0.0.1",
                "--no-dashboard",
                "--dashboard-address",
                "127.0.0.1:0",
                "--local-directory",
                str(logs / f"worker-{index}"),
                "--death-timeout",
                "60",  # a worker whose scheduler is gone exits by itself
            ]
            processes.append(_start(worker_args, logs / f"worker-{index}.log"))
        try:
            with distributed.Client(address, timeout=300) as client:
                client.wait_for_workers(WORKERS, timeout=300)
        except Exception as error:
            raise RuntimeError(f"the dask cluster did not start: {error}\n{_log_tail(logs)}") from error
        yield Cluster(address, scheduler, tuple(processes[1:]), logs)
    finally:
        _stop(processes)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Any:
    """A failing test that used the cluster shows the tail of the scheduler's and workers' logs."""
    report = yield
    cluster = getattr(item, "funcargs", {}).get("cluster")
    if report.failed and isinstance(cluster, Cluster):
        report.sections.append(("dask cluster logs", cluster.log_tail()))
    return report
