"""mvreach.dataset on a scheduler and workers that are separate processes: a killed worker, a killed run.

Both fault tests use :func:`slow_spec` (4 shards of ~0.7 s each), so that a shard is caught while a worker
computes it and a run is killed with some shards written and some not. Their deadlines are for a loaded 2-core
machine (a deadline only bounds how long a failure takes to show, so it is generous).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from typing import Any

import pytest

import mvreach.dataset as ds
from mvreach.dataset.manifest import run_id
from mvreach.dataset.shards import shard_name

from .conftest import WORKERS, Cluster, shard_bytes, slow_spec, small_spec, toml_text


def wait_for(condition: Any, timeout: float, what: str, interval: float = 0.01) -> Any:
    """Poll ``condition()`` until it returns something truthy (returned); ``AssertionError`` after ``timeout``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if value := condition():
            return value
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def is_dead(pid: int) -> bool:
    """The process is gone or a zombie: it runs no more code."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except FileNotFoundError:
        return True
    return fields[0] in ("Z", "X")


def listed(out: Path) -> set[str]:
    """Shard names the manifest lists (none before it exists)."""
    try:
        return set(json.loads((out / "manifest.json").read_text())["shards"])
    except FileNotFoundError:
        return set()


def on_disk(out: Path) -> set[str]:
    return {path.name for path in (out / "shards").glob("shard-*.parquet")}


@pytest.fixture(scope="module")
def slow_reference(cluster: Cluster, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The slow spec's dataset generated on the cluster, uninterrupted."""
    out = tmp_path_factory.mktemp("slow-reference") / "data"
    ds.generate(ds.parse_spec(slow_spec()), out, scheduler=cluster.scheduler_address, progress=False)
    assert ds.verify(out) == []
    return out


def test_cluster_runs_in_separate_processes(cluster: Cluster) -> None:
    import distributed

    with distributed.Client(cluster.scheduler_address) as client:
        assert client.run_on_scheduler(os.getpid) == cluster.scheduler.pid != os.getpid()
        parents = client.run(os.getppid)  # each worker process is the child of one nanny we started
        assert len(parents) == WORKERS
        assert sorted(parents.values()) == sorted(process.pid for process in cluster.workers)


def test_killed_worker_loses_no_shard(cluster: Cluster, slow_reference: Path, tmp_path: Path) -> None:
    import distributed

    out = tmp_path / "data"
    spec = ds.parse_spec(slow_spec())
    prefix = f"mvreach-shard-{run_id(spec, ds.check_out(out))}-"
    errors: list[BaseException] = []

    def run() -> None:
        try:
            ds.generate(spec, out, scheduler=cluster.scheduler_address, progress=False)
        except BaseException as error:  # noqa: BLE001 - reported by the assertion below
            errors.append(error)

    def executing(dask_worker: Any) -> tuple[int, list[str]]:
        """On a worker: its pid and the keys of the tasks its threads are running now."""
        return os.getpid(), [str(ts.key) for ts in dask_worker.state.executing]

    with distributed.Client(cluster.scheduler_address) as client:
        started = client.run_on_scheduler(time.time)
        killed = None  # the address of the worker killed, once it is
        thread = threading.Thread(target=run)
        thread.start()
        try:

            def in_flight() -> tuple[str, int, str] | None:
                assert thread.is_alive(), f"the run ended before a shard was caught in flight ({errors})"
                for address, (pid, keys) in client.run(executing).items():
                    shards = [key for key in keys if key.startswith(prefix)]
                    if shards:
                        return address, pid, shards[0]
                return None

            address, pid, key = wait_for(in_flight, 120, "a worker executing a shard")
            name = shard_name(int(key.removeprefix(prefix)))
            assert name not in on_disk(out) and name not in listed(out)
            os.kill(pid, signal.SIGKILL)  # the worker process (a child of a nanny the cluster fixture started)
            killed = address
            wait_for(lambda: is_dead(pid), 120, f"worker {pid} to die")
            assert name not in on_disk(out)  # it died before writing the shard: the shard was in flight
            thread.join(timeout=600)
            assert not thread.is_alive() and errors == []
        finally:
            thread.join(timeout=600)
            # the nanny restarts the worker process at a new address: 2 workers again for the next tests
            wait_for(
                lambda: len(workers := client.scheduler_info()["workers"]) == WORKERS and killed not in workers,
                300,
                "the nanny to restart the killed worker",
                interval=0.1,
            )
        assert ds.verify(out) == []
        assert name in on_disk(out) and name in listed(out)
        assert shard_bytes(out) == shard_bytes(slow_reference)
        assert (out / "manifest.json").read_text() == (slow_reference / "manifest.json").read_text()

        # the scheduler saw the key processing on the removed worker, released it and computed it again
        removals = [
            (stamp, event)
            for stamp, event in client.get_events("all")
            if stamp >= started and event.get("action") == "remove-worker" and event.get("worker") == address
        ]
        assert len(removals) == 1
        removed_at, removal = removals[0]
        assert key in removal["processing-tasks"] and not removal["expected"]
        story = client.run_on_scheduler(
            lambda dask_scheduler: [(t[1], t[2], t[5]) for t in dask_scheduler.story(key) if t[0] == key]
        )
        after = [(start, finish) for start, finish, stamp in story if stamp >= removed_at]
        assert after[0] == ("processing", "released")
        assert ("waiting", "processing") in after or ("queued", "processing") in after
        assert ("processing", "memory") in after


def test_killed_run_resumes_to_identical_dataset(cluster: Cluster, slow_reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "data"
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(toml_text(slow_spec()))
    spec = ds.load_spec(spec_file)
    code = textwrap.dedent(f"""
        import mvreach.dataset as ds
        ds.generate({str(spec_file)!r}, {str(out)!r}, scheduler={cluster.scheduler_address!r}, progress=False)
    """)
    process = subprocess.Popen([sys.executable, "-c", code])
    try:
        wait_for(lambda: listed(out), 60, "the run to record a first shard", interval=0.005)
    finally:
        process.kill()
        process.wait()
    # the run's client is dead: its manifest is final. Shards its workers were computing may still land on
    # disk after this (the tasks run to their end), unlisted.
    kept, written = listed(out), on_disk(out)
    assert process.returncode == -signal.SIGKILL
    assert kept and kept <= written and len(written) < spec.n_shards, (kept, written)  # mid-way: some written, some not
    result = ds.generate(spec_file, out, scheduler=cluster.scheduler_address, progress=False)
    every = {shard_name(k) for k in range(spec.n_shards)}
    regenerated = {shard_name(k) for k in result.generated}
    assert regenerated == every - kept  # exactly the shards the killed run's manifest did not list
    assert every - written <= regenerated < every
    assert {shard_name(k) for k in result.skipped} == kept
    assert ds.verify(out) == []
    assert shard_bytes(out) == shard_bytes(slow_reference)
    assert (out / "manifest.json").read_text() == (slow_reference / "manifest.json").read_text()


def test_two_datasets_at_once_on_one_scheduler_share_no_task(cluster: Cluster, tmp_path: Path) -> None:
    """Two specs with the same seed, and the same spec into two folders, generated at the same time on one
    scheduler: each dataset is complete and equal to its own run alone (the task keys carry spec and folder)."""
    specs = {"a": small_spec(count=60, shard_size=15), "b": small_spec(count=60, shard_size=15)}
    specs["b"]["motion"]["rate"] = 40.0
    jobs = [("a", tmp_path / "a1"), ("a", tmp_path / "a2"), ("b", tmp_path / "b1")]
    # one client process per dataset, as two users of one cluster would run them
    processes = []
    for name, out in jobs:
        spec_file = tmp_path / f"{out.name}.toml"
        spec_file.write_text(toml_text(specs[name]))
        code = (
            "import mvreach.dataset as ds; "
            f"ds.generate({str(spec_file)!r}, {str(out)!r}, scheduler={cluster.scheduler_address!r}, progress=False)"
        )
        processes.append(subprocess.Popen([sys.executable, "-c", code]))
    assert [process.wait(timeout=900) for process in processes] == [0, 0, 0]
    for _, out in jobs:
        assert ds.verify(out) == []
    assert shard_bytes(tmp_path / "a1") == shard_bytes(tmp_path / "a2") != shard_bytes(tmp_path / "b1")
    assert run_id(ds.parse_spec(specs["a"]), tmp_path / "a1") != run_id(ds.parse_spec(specs["a"]), tmp_path / "a2")


def test_cli_on_a_running_scheduler_and_on_the_default_local_cluster(cluster: Cluster, tmp_path: Path) -> None:
    """mvreach dataset SPEC --out DIR --scheduler ADDRESS writes the dataset; without --scheduler it runs
    its own LocalCluster, shows a progress bar over shards and the dashboard address, and gives the same bytes."""
    from click.testing import CliRunner

    from mvreach.cli import main

    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(toml_text(small_spec()))
    runner = CliRunner()
    remote = runner.invoke(
        main, ["dataset", str(spec_file), "--out", str(tmp_path / "remote"), "--scheduler", cluster.scheduler_address,
               "--no-progress"],
    )  # fmt: skip
    assert remote.exit_code == 0, remote.output
    assert "8 shard(s) generated, 0 kept (240 motions)" in remote.stdout
    local = runner.invoke(main, ["dataset", str(spec_file), "--out", str(tmp_path / "local"), "--workers", "2"])
    assert local.exit_code == 0, local.output
    assert "dask dashboard: http://" in local.stderr and "8/8" in local.stderr and "shard" in local.stderr
    assert shard_bytes(tmp_path / "remote") == shard_bytes(tmp_path / "local")
    assert ds.verify(tmp_path / "local") == []
