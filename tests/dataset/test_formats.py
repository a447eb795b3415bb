"""Parquet and Zarr shards: the same motions either way, dense arrays equal to the rows, Zarr deterministic."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import mvreach.dataset as ds

from .conftest import small_spec


def spec_of(fmt: str) -> ds.DatasetSpec:
    data = small_spec(count=60, shard_size=25, noise={"samples": 2}, format=fmt)
    data["motion"]["durations"] = {"low": 0.6, "high": 1.0, "step": 0.2}
    return ds.parse_spec(data)


@pytest.fixture(scope="module")
def both(cluster: Any, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The same spec written as Parquet and as Zarr on the 2-worker cluster."""
    folder = tmp_path_factory.mktemp("formats")
    outs = {fmt: folder / fmt for fmt in ("parquet", "zarr")}
    for fmt, out in outs.items():
        ds.generate(spec_of(fmt), out, scheduler=cluster.scheduler_address, progress=False)
    return outs


def test_both_formats_hold_the_same_motions(both: dict[str, Path]) -> None:
    parquet, zarr = ds.open_arrays(both["parquet"]), ds.open_arrays(both["zarr"])
    assert sorted(parquet) == sorted(zarr)
    for name in parquet:
        assert parquet[name].shape == zarr[name].shape, name
        np.testing.assert_array_equal(parquet[name], zarr[name], err_msg=name)
    assert ds.verify(both["zarr"]) == [] and ds.verify(both["parquet"]) == []
    assert sorted((both["zarr"] / "shards").iterdir())[0].name == "shard-00000.zarr.zip"


def test_dense_arrays_are_the_rows_padded_with_nan(both: dict[str, Path]) -> None:
    frame, dense = ds.open_dataset(both["parquet"]), ds.open_arrays(both["zarr"])
    assert list(dense["motion"]) == list(frame.motion) == list(range(60))
    longest = max(len(t) for t in frame.t)
    assert dense["q"].shape == (60, longest, 7) and dense["hand"].shape == (60, longest, 3)
    assert len(set(dense["length"])) == 3  # three durations on the grid: three sample counts
    for i, row in enumerate(frame.itertuples()):
        length = int(dense["length"][i])
        assert length == len(row.t)
        np.testing.assert_array_equal(dense["t"][i, :length], row.t)
        np.testing.assert_array_equal(dense["q"][i, :length], np.stack(row.q))
        np.testing.assert_array_equal(dense["qdd"][i, :length], np.stack(row.qdd))
        assert np.isnan(dense["q"][i, length:]).all() and np.isnan(dense["t"][i, length:]).all()
        np.testing.assert_array_equal(dense["start"][i], row.start)
        assert dense["peak_time_ratio"][i] == row.peak_time_ratio
        noise = np.array([np.stack(path) for path in row.noise_q])  # (K, M, n)
        m = int(dense["noise_length"][i])
        np.testing.assert_array_equal(dense["noise_q"][i, :, :m], noise)
        assert np.isnan(dense["noise_q"][i, :, m:]).all()


def test_zarr_shards_are_byte_identical_with_one_worker(both: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "zarr"
    ds.generate(spec_of("zarr"), out, workers=1, progress=False)
    for path in sorted((both["zarr"] / "shards").iterdir()):
        assert (out / "shards" / path.name).read_bytes() == path.read_bytes(), path.name


def test_a_corrupt_zarr_shard_is_regenerated(cluster: Any, both: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "zarr"
    spec = spec_of("zarr")
    ds.generate(spec, out, scheduler=cluster.scheduler_address, progress=False)
    victim = out / "shards" / "shard-00001.zarr.zip"
    victim.write_bytes(victim.read_bytes()[:-10])
    assert ds.verify(out) != []
    assert ds.generate(spec, out, scheduler=cluster.scheduler_address, progress=False).generated == (1,)
    assert victim.read_bytes() == (both["zarr"] / "shards" / victim.name).read_bytes()


def test_open_refuses_a_zarr_dataset_and_names_open_arrays(both: dict[str, Path]) -> None:
    with pytest.raises(ValueError, match="open_arrays"):
        ds.open_dataset(both["zarr"])
    with pytest.raises(FileNotFoundError, match="no manifest"):
        ds.open_arrays(both["zarr"] / "shards")


def test_an_unknown_format_names_the_field() -> None:
    with pytest.raises(ds.SpecError, match="^format: must be one of parquet, zarr"):
        ds.parse_spec(small_spec(format="hdf5"))


def test_a_rerun_removes_temporary_files_left_by_a_killed_worker(both: dict[str, Path], tmp_path: Path) -> None:
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(both["parquet"], out)
    stale = out / "shards" / ".shard-00001.parquet.12345.tmp"
    stale.write_bytes(b"half a shard")
    assert ds.generate(spec_of("parquet"), out, progress=False).generated == ()  # complete: no cluster needed
    assert not stale.exists() and ds.verify(out) == []


@pytest.mark.parametrize("dtype", ["int32", "int64", "float32", "float64"])
def test_arrow_arrays_hold_the_numpy_numbers(dtype: str) -> None:
    """Shard columns are Arrow arrays built on the numpy buffers: the same numbers, in C order, of the same type,
    from a non-contiguous array too; anything but numbers is refused."""
    import pyarrow as pa

    from mvreach.dataset.parquet import _numbers

    values = (np.arange(24).reshape(4, 6) * 1.5 - 7).astype(dtype)[:, ::2]  # (4, 3), not contiguous
    array = _numbers(values, pa)
    assert array.type == pa.from_numpy_dtype(np.dtype(dtype)) and array.null_count == 0
    np.testing.assert_array_equal(array.to_numpy(), values.reshape(-1))
    with pytest.raises(TypeError, match="holds numbers, got dtype bool"):
        _numbers(np.array([True, False]), pa)


def test_writing_a_shard_imports_no_pandas(tmp_path: Path) -> None:
    """A worker writes Parquet without pandas (pyarrow.array would import it: 0.35 s at a worker's first shard)."""
    script = (
        "import sys\n"
        "import mvreach.dataset as ds\n"
        "from mvreach.dataset.shards import generate_shard\n"
        f"generate_shard(ds.parse_spec({small_spec(count=4, shard_size=2)!r}), 0, {str(tmp_path)!r})\n"
        "print(sorted(name for name in sys.modules if name.split('.')[0] == 'pandas'))\n"
    )
    found = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert found.stdout.strip() == "[]"
    assert len(list(tmp_path.glob("shard-00000.parquet"))) == 1
