"""mvreach.dataset: a complete dataset, determinism across workers, resumability, bad specs and the CLI.

The fault tests (a killed worker, a killed run) are in test_cluster.py.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import psutil
import pytest
from click.testing import CliRunner

import mvreach.dataset as ds
from mvreach.cli import main

from .conftest import HAND_HIGH, HAND_LOW, shard_bytes, small_spec


@pytest.fixture(scope="module")
def reference(cluster: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The small spec's dataset generated on the 2-worker cluster."""
    out = tmp_path_factory.mktemp("reference") / "data"
    ds.generate(ds.parse_spec(small_spec()), out, scheduler=cluster.scheduler_address, progress=False)
    return out


def test_dataset_is_complete_and_reads_back(reference: Path) -> None:
    assert ds.verify(reference) == []
    frame = ds.open_dataset(reference)
    assert list(frame.motion) == list(range(240))
    q = np.stack(frame.q[0])
    assert q.shape[1] == 7 and q.shape[0] == len(frame.t[0])
    assert set(frame.duration) == {0.8, 1.0}
    assert np.all(np.stack(frame.sigma) > 0)
    assert np.allclose(q[0], frame.start[0])


def test_open_is_a_deprecated_alias_of_open_dataset(reference: Path) -> None:
    """``mvreach.dataset.open`` (it shadowed the builtin) still reads the dataset, warning with the new name;
    ``from mvreach.dataset import *`` no longer shadows the builtin ``open``."""
    with pytest.warns(
        DeprecationWarning, match=r"mvreach\.dataset\.open is deprecated: use mvreach\.dataset\.open_dataset"
    ):
        old = ds.open
    assert old is ds.open_dataset
    assert list(old(reference).motion) == list(range(240))
    namespace: dict[str, Any] = {}
    exec("from mvreach.dataset import *", namespace)
    assert "open" not in namespace and "open_dataset" in namespace
    with pytest.raises(AttributeError, match="no attribute 'opne'"):
        ds.opne  # noqa: B018


def test_one_worker_gives_byte_identical_shards(reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "one"
    ds.generate(ds.parse_spec(small_spec()), out, workers=1, progress=False)  # the default LocalCluster path
    assert shard_bytes(out) == shard_bytes(reference)
    assert (out / "manifest.json").read_text() == (reference / "manifest.json").read_text()


def test_rerun_regenerates_missing_and_corrupt_shards(cluster: Any, reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "data"
    spec = ds.parse_spec(small_spec())
    ds.generate(spec, out, scheduler=cluster.scheduler_address, progress=False)
    (out / "shards" / "shard-00001.parquet").unlink()
    with (out / "shards" / "shard-00004.parquet").open("r+b") as file:
        file.seek(100)
        file.write(b"corrupt")
    result = ds.generate(spec, out, scheduler=cluster.scheduler_address, progress=False)
    assert result.generated == (1, 4)
    assert shard_bytes(out) == shard_bytes(reference)
    assert ds.generate(spec, out, progress=False).generated == ()  # complete: no cluster is even started


def test_hand_goals_by_inverse_kinematics() -> None:
    data = small_spec(count=4, shard_size=4)
    data["goal"] = {"hand_low": HAND_LOW, "hand_high": HAND_HIGH}
    spec = ds.parse_spec(data)
    from mvreach.dataset.shards import shard_arrays

    arrays = shard_arrays(spec, 0)
    assert arrays.columns["goal"].shape == (4, 7)


@pytest.mark.parametrize("durations", [[1.0], [0.8, 1.0]], ids=["one duration (views)", "two (copies)"])
def test_shard_samples_are_the_batch_motions(durations: list[float]) -> None:
    """The stored samples (float64), motion after motion, are those of ``mr.reach`` on the shard's drawn
    parameters (batch and single planning agree to 1e-12)."""
    import mvreach as mr
    from mvreach.dataset.draws import draw_parameters
    from mvreach.dataset.shards import TRAJECTORIES, shard_arrays
    from mvreach.dataset.spec import build_arm

    data = small_spec(count=12, shard_size=6, dtype="float64")
    data["motion"]["durations"] = durations
    spec = ds.parse_spec(data)
    arrays = shard_arrays(spec, 1)
    arm = build_arm(spec.arm)
    drawn = draw_parameters(spec, arm, 1)
    for i in range(6):
        with warnings.catch_warnings():  # sigma-table ranges, as the dataset silences them
            warnings.simplefilter("ignore")
            alone = mr.reach(drawn["start"][i], drawn["goal"][i], float(drawn["duration"][i]), sigma="auto", arm=arm,
                             rate=50.0)  # fmt: skip
        rows = slice(arrays.offsets[i], arrays.offsets[i + 1])
        for name in TRAJECTORIES:
            assert arrays.trajectories[name].dtype == np.float64
            np.testing.assert_allclose(arrays.trajectories[name][rows], getattr(alone, name), atol=1e-12, err_msg=name)


@pytest.mark.parametrize("durations", [[1.0], [0.8, 1.0]], ids=["one duration (views)", "two (copies)"])
def test_float32_samples_are_the_float64_ones_rounded(durations: list[float]) -> None:
    """dtype = "float32" (the default) stores the float64 samples rounded (t, q, qd, qdd exactly so); the hand is
    the arm's of the rounded posture: |dq| <= 2^-24 pi = 1.9e-7 rad per joint, through 7 joints and at most
    0.7 m of lever, so within 1e-6 m of the float64 hand. Per-motion values stay float64: the parameters equal,
    the metrics those of that hand path (a 1e-6 m change of a path ~0.3 m long, whose area is ~1e-3 m^2 and whose
    speeds are ~1 m/s, changes them by less than 1e-4 relative)."""
    from mvreach.dataset.shards import METRICS, TRAJECTORIES, shard_arrays

    shards = {}
    for dtype in ("float32", "float64"):
        data = small_spec(count=12, shard_size=6, dtype=dtype)
        data["motion"]["durations"] = durations
        shards[dtype] = shard_arrays(ds.parse_spec(data), 1)
    single, double = shards["float32"], shards["float64"]
    for name in TRAJECTORIES[:-1]:
        assert single.trajectories[name].dtype == np.float32
        np.testing.assert_array_equal(single.trajectories[name], double.trajectories[name].astype(np.float32))
    assert single.trajectories["hand"].dtype == np.float32
    np.testing.assert_allclose(single.trajectories["hand"], double.trajectories["hand"], rtol=0, atol=1e-6)
    for name, values in double.columns.items():
        if name in METRICS:
            np.testing.assert_allclose(single.columns[name], values, rtol=1e-4, err_msg=name)
        else:
            np.testing.assert_array_equal(single.columns[name], values, err_msg=name)


def test_shard_write_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A shard write that dies half-way leaves the shard already there untouched, and no temporary file."""
    import mvreach.dataset.shards as shards
    from mvreach.dataset.shards import generate_shard, shard_name

    spec = ds.parse_spec(small_spec(count=4, shard_size=2))
    path = tmp_path / shard_name(0)
    generate_shard(spec, 0, str(tmp_path))
    before = path.read_bytes()

    def crash(arrays: Any, where: Path) -> None:
        Path(where).write_bytes(before[: len(before) // 2])
        raise OSError("disk full")

    monkeypatch.setattr(shards, "write_parquet", crash)  # the writer generate_shard calls
    with pytest.raises(OSError, match="disk full"):
        generate_shard(spec, 0, str(tmp_path))
    assert path.read_bytes() == before
    assert [file.name for file in tmp_path.iterdir()] == [path.name]


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda d: d["arm"].update(name="octopus"), "arm.name"),
        (lambda d: d["motion"].update(sigma=-1.0), "motion.sigma"),
        (lambda d: d["motion"].update(sigma={"low": 0.0, "high": 1.0}), "motion.sigma.low"),
        (lambda d: d["start"]["high"].__setitem__(0, 3.0), "start.high"),
        (lambda d: d["goal"]["low"].__setitem__(6, -2.0), "goal.low"),
        (lambda d: d.update(goal={"hand_low": [5.0, 5.0, 5.0], "hand_high": [6.0, 6.0, 6.0]}), "goal.hand_low"),
        (lambda d: d.update(shard_size=0), "shard_size"),
        (lambda d: d.update(count=0), "count"),
        (lambda d: d["motion"].update(durations=[1.0, 0.0]), "motion.durations"),
        (lambda d: d.update(colour="red"), "colour"),
        (lambda d: d.update(dtype="float16"), "dtype"),
    ],
)
def test_bad_spec_names_the_field(change: Any, field: str) -> None:
    data = small_spec()
    change(data)
    with pytest.raises(ds.SpecError, match=rf"^{field}[: ]"):
        ds.parse_spec(data)


def test_missing_output_parent_is_refused_before_work(tmp_path: Path) -> None:
    with pytest.raises(ds.SpecError, match="^out: "):
        ds.generate(ds.parse_spec(small_spec()), tmp_path / "no" / "data", progress=False)


def test_cli_template_and_errors(tmp_path: Path) -> None:
    runner = CliRunner()
    template = runner.invoke(main, ["dataset", "--template"])
    assert template.exit_code == 0
    ds.parse_spec(tomllib.loads(template.output))
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(template.output.replace('name = "human"', 'name = "octopus"'))
    bad = runner.invoke(main, ["dataset", str(spec_file), "--out", str(tmp_path / "data")])
    assert bad.exit_code == 1 and "spec field arm.name" in bad.output
    spec_file.write_text(template.output)
    missing = runner.invoke(main, ["dataset", str(spec_file), "--out", str(tmp_path / "no" / "data")])
    assert missing.exit_code == 1 and "--out" in missing.output


def test_shard_generation_tunes_the_heap_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """generate_shard sets glibc's heap thresholds (Dask's trim threshold makes every temporary array of a batch a
    fresh mapping: a third slower, mvreach.dataset.shards.HEAP_SETTINGS), through mallopt, which succeeds here."""
    import sys

    import mvreach.dataset.shards as shards

    calls: list[int] = []
    real = shards.tune_heap
    monkeypatch.setattr(shards, "tune_heap", lambda: calls.append(1) or real())
    shards.generate_shard(ds.parse_spec(small_spec(count=2, shard_size=1)), 0, str(tmp_path))
    assert calls == [1]
    assert real() is (sys.platform == "linux")  # glibc here: both mallopt calls returned 1


def test_local_cluster_runs_with_its_settings() -> None:
    """The embedded cluster's scheduler, nannies and workers run with CLUSTER_CONFIG on top of the whole Dask
    configuration, not instead of it, and its workers with SkipFinalization; a worker a nanny restarts gets
    both too; the caller's configuration is left as it was."""
    import dask
    import distributed

    from mvreach.dataset.local_cluster import CLUSTER_CONFIG, SkipFinalization, local_client

    def milliseconds(setting: str) -> float:
        return 1000.0 * float(dask.utils.parse_timedelta(CLUSTER_CONFIG[setting]))

    def worker_settings(dask_worker: Any) -> tuple[bool, float, float, Any, bool]:
        return (
            "profile" in dask_worker.periodic_callbacks,
            dask_worker.periodic_callbacks["tick"].callback_time,
            dask_worker.periodic_callbacks["memory_monitor"].callback_time,
            dask.config.get("distributed.comm.timeouts.connect"),
            isinstance(dask_worker.plugins.get(SkipFinalization.name), SkipFinalization),
        )

    def scheduler_settings(dask_scheduler: Any) -> tuple[float, float, float]:
        callbacks = dask_scheduler.periodic_callbacks
        return callbacks["tick"].callback_time, callbacks["monitor"].callback_time, callbacks["stealing"].callback_time

    before = dask.config.merge(dask.config.config)
    tick = milliseconds("distributed.admin.tick.interval")
    memory = milliseconds("distributed.worker.memory.monitor-interval")
    expected = (False, tick, memory, dask.config.get("distributed.comm.timeouts.connect"), True)
    with local_client(1) as client:
        assert dask.config.get("distributed") == before["distributed"]
        (found,) = client.run(worker_settings).values()
        assert found == expected
        assert client.run_on_scheduler(scheduler_settings) == (
            tick,
            milliseconds("distributed.admin.system-monitor.interval"),
            milliseconds("distributed.scheduler.work-stealing-interval"),
        )
        (nanny,) = client.cluster.workers.values()
        assert isinstance(nanny, distributed.Nanny) and nanny.periodic_callbacks["tick"].callback_time == tick
        client.restart_workers(list(client.scheduler_info()["workers"]))
        (found,) = client.run(worker_settings).values()
        assert found == expected


_MARKER = """
import sys, types
class Marker:
    def __del__(self, path={path!r}, open=open):
        open(path, "w").write("finalized")
module = types.ModuleType("mvreach_test_marker")
module.marker = Marker()
sys.modules[module.__name__] = module
"""


@pytest.mark.parametrize("skip", [False, True])
def test_a_process_can_end_without_finalizing(skip: bool, tmp_path: Path) -> None:
    """end_without_finalizing ends the process with status 0, its output flushed, before module teardown (which
    would call the planted object's __del__; the case without it shows that it does)."""
    marker = tmp_path / "finalized"
    script = _MARKER.format(path=str(marker)) + "print('done', end='')\n"
    if skip:
        script += "import atexit\nfrom mvreach.dataset.local_cluster import end_without_finalizing\n"
        script += "atexit.register(end_without_finalizing)\n"
    ended = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert (ended.returncode, ended.stdout, marker.exists()) == (0, "done", not skip)


def test_local_cluster_workers_end_without_finalizing(tmp_path: Path) -> None:
    """A local cluster's worker process ends without module teardown once the cluster is closed."""
    from mvreach.dataset.local_cluster import local_client

    marker = tmp_path / "finalized"

    def plant(source: str) -> None:
        exec(source, {})  # noqa: S102 - the test's own marker module

    with local_client(1) as client:
        client.run(plant, _MARKER.format(path=str(marker)))
        (pid,) = client.run(os.getpid).values()
    assert not marker.exists()
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
