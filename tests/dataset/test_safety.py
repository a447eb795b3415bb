"""Datasets that cannot mix, lie or hang (issue 23, fuzzing findings 4-12), without a cluster.

Datasets are built in this process (:func:`build`: the shards of :func:`mvreach.dataset.shards.generate_shard`
and the manifest of :func:`mvreach.dataset.manifest.write_manifest`, what ``generate`` writes); a run that
should be refused before any work meets a local cluster that fails the test if it is started
(:func:`no_cluster`). The fake schedulers are sockets on 127.0.0.1 served by a thread of the test.
"""

from __future__ import annotations

import json
import shutil
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

import mvreach.dataset as ds
from mvreach.cli import main
from mvreach.dataset.manifest import write_manifest
from mvreach.dataset.shards import generate_shard, shard_name

from .conftest import small_spec, toml_text


def tiny(**changes: Any) -> dict[str, Any]:
    """The small spec with 4 motions in 2 shards at 50 Hz."""
    return small_spec(count=4, shard_size=2, **changes)


def build(out: Path, spec: ds.DatasetSpec, shards: list[int] | None = None) -> dict[str, str]:
    """Write ``shards`` (default: all) of ``spec`` into ``out`` with their manifest, as generate does."""
    (out / "shards").mkdir(parents=True, exist_ok=True)
    checksums = {}
    for k in range(spec.n_shards) if shards is None else shards:
        _, digest = generate_shard(spec, k, str(out / "shards"))
        checksums[shard_name(k, spec.format)] = digest
    write_manifest(out, spec, checksums, complete=len(checksums) == spec.n_shards)
    return checksums


@pytest.fixture
def no_cluster(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """A local cluster that fails the test when a run starts one; the worker counts asked for are recorded."""
    import mvreach.dataset.local_cluster as local_cluster

    asked: list[int] = []

    def refuse(workers: int) -> Any:
        asked.append(workers)
        raise AssertionError(f"a local cluster of {workers} workers was started")

    monkeypatch.setattr(local_cluster, "local_client", refuse)
    return asked


def manifest_of(out: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((out / "manifest.json").read_text())
    return data


# --- 4. a deleted or corrupt manifest lets another spec mix with the old shards ----------------------------------


def test_shards_without_a_manifest_are_not_mixed_with_another_spec(tmp_path: Path, no_cluster: list[int]) -> None:
    out = tmp_path / "data"
    build(out, ds.parse_spec(tiny()))
    (out / "manifest.json").unlink()
    other = tiny()
    other["motion"]["rate"] = 40.0
    with pytest.raises(ds.SpecError, match=r"^out: .*holds 2 shard file\(s\) .*no manifest\.json") as error:
        ds.generate(ds.parse_spec(other), out, progress=False)
    assert "another output folder" in str(error.value) and str(out) in str(error.value)
    assert no_cluster == [] and sorted(p.name for p in (out / "shards").iterdir()) == [shard_name(0), shard_name(1)]


@pytest.mark.parametrize("text", ["{not json", "", "\x00\x01"], ids=["broken", "empty", "binary"])
def test_an_unparseable_manifest_is_an_error_naming_the_file(tmp_path: Path, no_cluster: list[int], text: str) -> None:
    out = tmp_path / "data"
    build(out, ds.parse_spec(tiny()))
    (out / "manifest.json").write_text(text)
    other = tiny()
    other["motion"]["rate"] = 40.0
    with pytest.raises(ds.SpecError, match=r"^out: .*manifest\.json: not valid JSON"):
        ds.generate(ds.parse_spec(other), out, progress=False)
    for read in (ds.open_dataset, ds.open_arrays, ds.verify):
        with pytest.raises(ValueError, match=rf"{out / 'manifest.json'}: not valid JSON"):
            read(out)
    assert no_cluster == []


# --- 5. an incomplete dataset is read silently ---------------------------------------------------------------------


def test_an_incomplete_dataset_is_refused_unless_allowed(tmp_path: Path) -> None:
    out = tmp_path / "data"
    spec = ds.parse_spec(small_spec(count=6, shard_size=2))
    build(out, spec, shards=[0, 2])  # shard 1 in flight when the run was killed
    for read in (ds.open_dataset, ds.open_arrays):
        with pytest.raises(ValueError, match=r"incomplete dataset: 2 of its 3 shards .*allow_incomplete=True"):
            read(out)
    frame = ds.open_dataset(out, allow_incomplete=True)
    assert list(frame.motion) == [0, 1, 4, 5]
    assert list(ds.open_arrays(out, allow_incomplete=True)["motion"]) == [0, 1, 4, 5]
    (out / "shards" / shard_name(2)).unlink()  # a listed shard deleted
    with pytest.raises(ValueError, match=r"1 of its 3 shards .*; 1 listed shard file\(s\) are gone"):
        ds.open_dataset(out)


def test_only_the_shards_the_manifest_lists_are_read(tmp_path: Path) -> None:
    """A shard that landed after the run's manifest was final (its client killed) is no part of the dataset."""
    out = tmp_path / "data"
    spec = ds.parse_spec(small_spec(count=6, shard_size=2))
    build(out, spec, shards=[0, 2])
    generate_shard(spec, 1, str(out / "shards"))  # on disk, unlisted
    assert list(ds.open_dataset(out, allow_incomplete=True).motion) == [0, 1, 4, 5]


# --- 6. resuming mixes shards of a changed preset or URDF file, or of another mvreach version ----------------------


def preset_spec(preset: Path) -> dict[str, Any]:
    data = tiny()
    del data["motion"]["sigma"]
    data["motion"]["preset"] = str(preset)
    return data


def test_resume_refuses_shards_of_a_changed_preset_file(tmp_path: Path, no_cluster: list[int]) -> None:
    import mvreach

    preset = tmp_path / "preset.json"
    shutil.copy(Path(mvreach.__file__).parent / "data" / "preset_human.json", preset)
    out = tmp_path / "data"
    build(out, ds.parse_spec(preset_spec(preset)), shards=[0])
    fitted = json.loads(preset.read_text())
    fitted["velocity_weight"] = 1.1 * fitted["velocity_weight"]
    preset.write_text(json.dumps(fitted))
    with pytest.raises(ds.SpecError, match=r"^out: the content of motion\.preset has changed"):
        ds.generate(ds.parse_spec(preset_spec(preset)), out, progress=False)
    assert no_cluster == []


def test_resume_refuses_shards_of_a_changed_urdf_file(tmp_path: Path, no_cluster: list[int]) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(PLANAR_URDF.format(length=0.3))
    data = tiny(arm={"urdf": str(urdf), "tip": "tip"}, start={"low": [0.1, 0.2], "high": [0.3, 0.4]},
                goal={"low": [0.5, 0.6], "high": [0.7, 0.8]})  # fmt: skip
    data["motion"]["sigma"] = 0.2
    out = tmp_path / "data"
    build(out, ds.parse_spec(data), shards=[0])
    urdf.write_text(PLANAR_URDF.format(length=0.35))
    with pytest.raises(ds.SpecError, match=r"^out: the content of arm\.urdf has changed"):
        ds.generate(ds.parse_spec(data), out, progress=False)
    assert no_cluster == []


def test_resume_refuses_shards_of_another_mvreach_version(tmp_path: Path, no_cluster: list[int]) -> None:
    out = tmp_path / "data"
    spec = ds.parse_spec(tiny())
    build(out, spec, shards=[0])
    manifest = manifest_of(out)
    manifest["mvreach_version"] = "0.0.1"
    (out / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ds.SpecError, match=r"^out: .*written by mvreach 0\.0\.1, this is "):
        ds.generate(spec, out, progress=False)
    assert no_cluster == []


PLANAR_URDF = """<robot name="two">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="tip"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="10"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="10"/></joint>
  <joint name="end" type="fixed"><parent link="fore"/><child link="tip"/><origin xyz="{length} 0 0"/></joint>
</robot>
"""


# --- 7. open() never checks the manifest's sha256 ------------------------------------------------------------------


@pytest.mark.parametrize("fmt", ["parquet", "zarr"])
def test_a_flipped_bit_in_a_shard_is_refused_when_read(tmp_path: Path, fmt: str) -> None:
    out = tmp_path / "data"
    build(out, ds.parse_spec(tiny(format=fmt)))
    path = out / "shards" / shard_name(1, fmt)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01  # a sample's value, in the middle of the trajectories
    path.write_bytes(bytes(data))
    readers = [ds.open_arrays] if fmt == "zarr" else [ds.open_dataset, ds.open_arrays]
    for read in readers:
        with pytest.raises(ValueError, match=rf"{path}: the shard's sha256 differs from the manifest's"):
            read(out)


# --- 8. --scheduler accepts any address ------------------------------------------------------------------------------


class FakeServer:
    """A TCP server on 127.0.0.1 that answers every connection with ``reply`` and then stalls (reads nothing)."""

    def __init__(self, reply: bytes) -> None:
        self.socket = socket.create_server(("127.0.0.1", 0))
        self.reply = reply
        self.connections: list[socket.socket] = []
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    @property
    def address(self) -> str:
        return f"tcp://127.0.0.1:{self.socket.getsockname()[1]}"

    def _serve(self) -> None:
        while True:
            try:
                connection, _ = self.socket.accept()
            except OSError:  # closed
                return
            self.connections.append(connection)
            connection.sendall(self.reply)

    def close(self) -> None:
        self.socket.close()
        for connection in self.connections:
            connection.close()


@pytest.fixture
def fake_server(request: pytest.FixtureRequest) -> Iterator[FakeServer]:
    server = FakeServer(request.param)
    yield server
    server.close()


@pytest.mark.parametrize("fake_server", [b"HTTP/1.1 400 Bad Request\r\n\r\n" * 4], indirect=True, ids=["http"])
def test_a_server_that_is_not_dask_is_refused_naming_the_address(fake_server: FakeServer, tmp_path: Path) -> None:
    with pytest.raises(ConnectionError, match=rf"^scheduler: '{fake_server.address}' does not speak Dask's protocol"):
        ds.generate(ds.parse_spec(tiny()), tmp_path / "data", scheduler=fake_server.address, progress=False)


@pytest.mark.parametrize("fake_server", [b"\x01" + b"\x00" * 7, b""], indirect=True, ids=["8 bytes", "silent"])
def test_a_scheduler_that_stalls_times_out_naming_the_address(fake_server: FakeServer, tmp_path: Path) -> None:
    began = time.monotonic()
    with pytest.raises(ConnectionError, match=rf"^scheduler: '{fake_server.address}' did not answer .* within 1 s"):
        ds.generate(ds.parse_spec(tiny()), tmp_path / "data", scheduler=fake_server.address, progress=False, timeout=1)
    assert time.monotonic() - began < 60  # a deadline, not a hang (1 s asked: generous for a loaded machine)


@pytest.mark.parametrize("fake_server", [b"\x01" + b"\x00" * 7], indirect=True, ids=["8 bytes"])
def test_cli_names_the_scheduler_option_and_passes_tls_settings(
    fake_server: FakeServer, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(toml_text(tiny()))
    runner = CliRunner()
    args = ["dataset", str(spec_file), "--out", str(tmp_path / "data"), "--no-progress"]
    stalled = runner.invoke(main, [*args, "--scheduler", fake_server.address, "--timeout", "1"])
    assert stalled.exit_code == 1
    assert stalled.output.startswith(f"error: --scheduler: '{fake_server.address}' did not answer"), stalled.output
    import mvreach.dataset.run as run

    seen: list[Any] = []

    def connect(address: str, security: Any, timeout: float) -> Any:
        seen.append((address, security, timeout))
        raise ConnectionError(f"scheduler: {address!r}: recorded")

    monkeypatch.setattr(run, "connect_scheduler", connect)
    ca, cert, key = (tmp_path / name for name in ("ca.pem", "cert.pem", "key.pem"))
    for path in (ca, cert, key):
        path.write_text("test")
    tls = ["--tls-ca-file", str(ca), "--tls-cert", str(cert), "--tls-key", str(key)]
    recorded = runner.invoke(main, [*args, "--scheduler", "tls://127.0.0.1:1", *tls])
    assert recorded.exit_code == 1 and "recorded" in recorded.output
    ((address, security, timeout),) = seen
    assert (address, timeout) == ("tls://127.0.0.1:1", 30.0)
    assert (security.tls_ca_file, security.tls_client_cert, security.tls_client_key) == (str(ca), str(cert), str(key))
    assert security.require_encryption is True
    assert runner.invoke(main, [*args, *tls]).exit_code == 2  # TLS files without --scheduler: a usage error


# --- 9. and 10. unbounded shard counts, workers and shard memory ---------------------------------------------------


def test_a_shard_count_beyond_the_bound_is_refused_up_front() -> None:
    began = time.monotonic()
    with pytest.raises(
        ds.SpecError, match=r"^count: .* 1,000,000,000,000,000 shards, more than 100,000: raise shard_size"
    ):
        ds.parse_spec(small_spec(count=10**15, shard_size=1))
    assert time.monotonic() - began < 30
    ds.parse_spec(small_spec(count=100_000, shard_size=1), check_ik=False)  # the bound itself is accepted


def test_local_workers_are_capped_at_the_pending_shards(tmp_path: Path, no_cluster: list[int]) -> None:
    from mvreach.dataset.run import available_cores

    spec = ds.parse_spec(small_spec(count=8, shard_size=2))  # 4 shards
    build(tmp_path / "data", spec, shards=[0, 1, 2])  # 1 left
    with pytest.raises(AssertionError, match="local cluster"):
        ds.generate(spec, tmp_path / "data", workers=12, progress=False)
    with pytest.raises(AssertionError, match="local cluster"):
        ds.generate(spec, tmp_path / "other", workers=12, progress=False)
    assert no_cluster == [1, min(4, available_cores())]


@pytest.mark.parametrize(
    ("changes", "field"),
    [({"motion.rate": 1e6}, "shard_size"), ({"motion.rate": 1e9, "shard_size": 1, "count": 1}, "motion.rate"),
     ({"noise": {"samples": 2000}}, "shard_size")],
    ids=["rate 1e6", "rate 1e9, one motion", "noise"],
)  # fmt: skip
def test_a_shard_too_large_for_memory_is_refused_saying_how_to_fix_it(changes: dict[str, Any], field: str) -> None:
    data = small_spec()
    for key, value in changes.items():
        if key.startswith("motion."):
            data["motion"][key.removeprefix("motion.")] = value
        else:
            data[key] = value
    began = time.monotonic()
    with pytest.raises(ds.SpecError, match=rf"^{field}: .* GiB of memory.*above the 2 GiB bound") as error:
        ds.parse_spec(data)
    assert time.monotonic() - began < 30
    assert ("shard_size <=" in str(error.value)) == (field == "shard_size")


@pytest.mark.parametrize(
    "changes",
    [{"dtype": "float64"}, {"dtype": "float32"}, {"noise": {"samples": 20}}],
    ids=["float64", "float32", "noise"],
)
def test_the_memory_estimate_bounds_a_measured_shard(changes: dict[str, Any]) -> None:
    """The estimate of :func:`mvreach.dataset.probe.motion_bytes` is above the peak traced while a shard is made
    as a worker makes it (numpy's allocations, on the calling thread only), and within a factor 4 of it (so the
    bound is not far too strict)."""
    from mvreach.dataset.probe import motion_bytes

    spec = ds.parse_spec(small_spec(count=40, shard_size=40, **changes))
    peak = _traced_peak(spec)
    estimate = 40 * motion_bytes(spec, 7, 3)
    assert peak < estimate < 4 * peak, (peak, estimate)


def _traced_peak(spec: ds.DatasetSpec) -> int:
    import tracemalloc

    from mvreach.core.threads import serial
    from mvreach.dataset.shards import shard_arrays

    shard_arrays(spec, 0)  # imports and caches first
    tracemalloc.start()
    try:
        # as generate_shard runs it: with mvreach's thread pool the peak depends on how the threads' temporaries
        # overlap (1.18-1.66 MB in five runs of the float64 case), on the calling thread alone it is repeatable
        with serial():
            shard_arrays(spec, 0)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


# --- 11. values reach refuses fail only inside the workers -----------------------------------------------------------


@pytest.mark.parametrize(
    ("motion", "field"),
    [
        ({"lag": 1e-9}, "motion.lag"),
        ({"settle": 1e-15}, "motion.settle"),
        ({"rate": 1e-300}, "motion.rate"),
        ({"sigma": 1e300}, "motion.sigma"),
        ({"sigma": 1e-300}, "motion.sigma"),
        ({"weights": [0.0] * 14}, "motion.weights"),
        ({"durations": [1e-6, 1.0]}, "motion.durations"),
        ({"durations": {"low": 0.5, "high": 1.0, "step": 1e-300}}, "motion.durations.step"),
        ({"sigma": {"low": 0.2, "high": 1e300}}, "motion.sigma"),
    ],
    ids=["lag", "settle", "rate", "sigma large", "sigma small", "zero weights", "too short", "step", "sigma range"],
)
def test_values_reach_refuses_are_refused_by_the_spec_check(motion: dict[str, Any], field: str) -> None:
    data = small_spec()
    data["motion"].update(motion)
    with pytest.raises(ds.SpecError, match=rf"^{field}: ") as error:
        ds.parse_spec(data)
    assert "--" not in str(error.value) and "aim=" not in str(error.value)


def test_cli_refuses_a_spec_reach_refuses_before_any_work(tmp_path: Path, no_cluster: list[int]) -> None:
    data = tiny()
    data["motion"]["lag"] = 1e-9
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(toml_text(data))
    result = CliRunner().invoke(main, ["dataset", str(spec_file), "--out", str(tmp_path / "data")])
    assert result.exit_code == 1 and no_cluster == []
    assert result.output.startswith("error: spec field motion.lag: lag must be 0 or at least"), result.output
    assert "--lag" not in result.output and "Traceback" not in result.output
    assert not (tmp_path / "data").exists()


# --- 12. a malformed manifest gives tracebacks -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("change", "key"),
    [
        (lambda m: [m], "must be a JSON object"),
        (lambda m: {k: v for k, v in m.items() if k != "shards"}, "shards: missing"),
        (lambda m: {**m, "shards": ["shard-00000.parquet"]}, "shards: must be an object"),
        (lambda m: {**m, "spec": "seed = 0"}, "spec: must be an object"),
        (lambda m: {**m, "n_shards": 7}, "n_shards: must be ceil"),
        (lambda m: {**m, "count": "4"}, "count: must be an integer"),
        (lambda m: {**m, "shards": {**m["shards"], "shard-00009.parquet": "0" * 64}}, "shards.shard-00009.parquet"),
        (lambda m: {**m, "shards": {"shard-00000.parquet": 12}}, "shards.shard-00000.parquet: must be a hex sha256"),
        (lambda m: {**m, "spec": {**m["spec"], "format": "hdf5"}}, "spec.format: must be one of"),
        (lambda m: {**m, "complete": "yes"}, "complete: must be true or false"),
    ],
    ids=["list", "no shards", "shards list", "spec text", "n_shards", "count text", "unknown shard", "digest",
         "format", "complete"],
)  # fmt: skip
def test_a_malformed_manifest_is_an_error_naming_the_file_and_key(
    tmp_path: Path, no_cluster: list[int], change: Any, key: str
) -> None:
    out = tmp_path / "data"
    spec = ds.parse_spec(tiny())
    build(out, spec)
    (out / "manifest.json").write_text(json.dumps(change(manifest_of(out))))
    where = str(out / "manifest.json")
    for read in (ds.open_dataset, ds.open_arrays, ds.verify):
        with pytest.raises(ValueError, match=key) as error:
            read(out)
        assert str(error.value).startswith(where), str(error.value)
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(toml_text(tiny()))
    result = CliRunner().invoke(main, ["dataset", str(spec_file), "--out", str(out)])
    assert result.exit_code == 1 and no_cluster == []
    assert result.output.startswith(f"error: --out: {where}: "), result.output
    assert key.split(":")[0] in result.output and "internal error" not in result.output


def test_verify_of_a_huge_count_reports_instead_of_running_out_of_memory(tmp_path: Path) -> None:
    out = tmp_path / "data"
    spec = ds.parse_spec(tiny())
    build(out, spec)
    manifest = manifest_of(out)
    manifest.update(count=10**12, shard_size=5 * 10**11, n_shards=2)
    manifest["spec"].update(count=10**12, shard_size=5 * 10**11)
    (out / "manifest.json").write_text(json.dumps(manifest))
    problems = ds.verify(out)
    assert problems == [
        f"{shard_name(0)}: holds 2 motions, not motions 0 to {5 * 10**11 - 1}",
        f"{shard_name(1)}: holds 2 motions, not motions {5 * 10**11} to {10**12 - 1}",
    ]
    assert np.all(ds.open_dataset(out).motion == [0, 1, 2, 3])  # the rows are what they are; verify says they are wrong


def test_a_tls_scheduler_is_reached_with_its_certificates_only(tmp_path: Path) -> None:
    """A ``dask scheduler`` on tls://127.0.0.1 that requires client certificates (one self-signed certificate is
    the CA, the scheduler's and the client's): the client with its Security connects and sees the scheduler;
    without it, a ConnectionError names the address."""
    import subprocess

    import distributed

    from mvreach.dataset.scheduler import connect_scheduler

    from .conftest import _dask, _scheduler_address, _start, _stop

    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(key), "-out", str(cert), "-days",
         "1", "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1"],
        check=True, capture_output=True, timeout=120,
    )  # fmt: skip
    files = ["--tls-ca-file", str(cert), "--tls-cert", str(cert), "--tls-key", str(key)]
    scheduler = _start(
        [*_dask("scheduler"), "--protocol", "tls", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
         "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(tmp_path / "scheduler.json"), *files],
        tmp_path / "scheduler.log",
    )  # fmt: skip
    try:
        address = _scheduler_address(tmp_path / "scheduler.json", scheduler, timeout=120)
        assert address.startswith("tls://127.0.0.1:")
        security = distributed.Security(
            tls_ca_file=str(cert), tls_client_cert=str(cert), tls_client_key=str(key), require_encryption=True
        )
        with connect_scheduler(address, security, timeout=60) as client:
            assert client.scheduler_info()["address"] == address
        with pytest.raises(ConnectionError, match=rf"^scheduler: .*{address}"):
            connect_scheduler(address, timeout=10)
    finally:
        _stop([scheduler])


def test_a_run_records_its_spec_before_any_shard(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A run killed before its first shard is recorded still leaves a manifest of its spec, so shards its
    workers write afterwards are accounted for (and the next run of another spec is refused)."""
    import contextlib

    import mvreach.dataset.local_cluster as local_cluster

    class Killed(BaseException):
        pass

    class Client:
        def scheduler_info(self) -> dict[str, Any]:
            return {}

        def submit(self, *args: Any, **kwargs: Any) -> Any:
            raise Killed

    monkeypatch.setattr(local_cluster, "local_client", lambda workers: contextlib.nullcontext(Client()))
    out = tmp_path / "data"
    spec = ds.parse_spec(tiny())
    with pytest.raises(Killed):
        ds.generate(spec, out, progress=False)
    manifest = manifest_of(out)
    assert (manifest["complete"], manifest["shards"], manifest["count"]) == (False, {}, 4)
    assert ds.verify(out) == ["manifest lists 0 of 2 shards", f"shards on disk differ from the expected ones: "
                              f"{[shard_name(0), shard_name(1)]}"]  # fmt: skip
