"""Read a dataset back: :func:`open` as one pandas DataFrame (Parquet), :func:`open_arrays` as dense arrays.

The same without mvreach, in one line::

    import pandas; frame = pandas.read_parquet(out / "shards")          # Parquet: one row per motion

(a per-sample column holds each motion's samples flat, row after row: ``frame.q[i].reshape(-1, n)`` is motion
i's (N, n) joint path [rad], :mod:`mvreach.dataset.parquet`), or for a Zarr dataset, one shard::

    import zarr; shard = zarr.open_group(zarr.storage.ZipStore(out / "shards/shard-00000.zarr.zip", mode="r"))
"""

from __future__ import annotations

import builtins
import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._extras import require
from mvreach.dataset.manifest import MANIFEST
from mvreach.dataset.parquet import SAMPLE_WIDTH
from mvreach.dataset.shards import SUFFIXES, shard_name

__all__ = ["open", "open_arrays", "verify"]


def _manifest(out: str | Path) -> dict[str, Any]:
    path = Path(out) / MANIFEST
    if not path.is_file():
        raise FileNotFoundError(f"out: {str(out)!r} holds no dataset (no {MANIFEST})")
    with builtins.open(path) as file:
        manifest: dict[str, Any] = json.load(file)
    return manifest


def _format(manifest: dict[str, Any]) -> str:
    return str(manifest["spec"].get("format", "parquet"))


def _shard_paths(out: str | Path, fmt: str) -> list[Path]:
    return sorted((Path(out) / "shards").glob(f"shard-*{SUFFIXES[fmt]}"))


def open(out: str | Path) -> Any:  # noqa: A001 - mr.dataset.open is the name the issue asks for
    """The Parquet dataset in ``out`` as a ``pandas.DataFrame`` sorted by ``motion``, read with pyarrow.

    Parameters
    ----------
    out : str or Path
        A dataset folder written by :func:`mvreach.dataset.generate` with ``format = "parquet"`` (for Zarr, use
        :func:`open_arrays`).

    Returns
    -------
    pandas.DataFrame
        One row per motion: parameters, metrics and trajectories (see :mod:`mvreach.dataset.shards`): ``t`` (N,),
        ``q`` (N, n) and the other per-sample columns as arrays (N, width) per row; with noise, ``noise_q`` and
        ``noise_hand`` as (K, M, width).
    """
    pq = require("pyarrow.parquet", "dataset", "mvreach datasets")
    fmt = _format(_manifest(out))
    if fmt != "parquet":
        raise ValueError(f"out: {str(out)!r} is a {fmt} dataset: read it with mvreach.dataset.open_arrays")
    table = pq.read_table([str(path) for path in _shard_paths(out, fmt)])
    frame = table.to_pandas().sort_values("motion", ignore_index=True)
    for name in table.column_names:
        width = _sample_width(table, name)
        if width > 1 and name.startswith("noise_"):  # K flat paths: (K, M_i, width)
            frame[name] = [np.stack(list(paths)).reshape(len(paths), -1, width) for paths in frame[name]]
        elif width > 1:
            frame[name] = [samples.reshape(-1, width) for samples in frame[name]]
    return frame


@contextmanager
def _zarr_group(path: Path) -> Iterator[Any]:
    """The Zarr group of a zipped shard, open for reading."""
    zarr = require("zarr", "dataset", "Zarr dataset shards")
    store = zarr.storage.ZipStore(path, mode="r")
    try:
        yield zarr.open_group(store, mode="r")
    finally:
        store.close()


def _zarr_shard(path: Path) -> dict[str, np.ndarray]:
    with _zarr_group(path) as group:
        return {name: array[...] for name, array in group.arrays()}


def _split(offsets: Any, values: np.ndarray) -> list[np.ndarray]:
    bounds = np.asarray(offsets)
    return [values[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def _sample_width(table: Any, name: str) -> int:
    """Values per sample of a per-sample column (its ``sample_width`` field metadata)."""
    return int((table.schema.field(name).metadata or {}).get(SAMPLE_WIDTH, b"1"))


def _sample_rows(column: Any, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample offsets (rows + 1,) and samples (S, width) of a flat ``list<double>`` column."""
    values = np.asarray(column.flatten())
    return np.asarray(column.offsets) // width, values.reshape(-1, width) if width > 1 else values


def _parquet_shard(path: Path) -> dict[str, np.ndarray]:
    """A Parquet shard as the dense arrays of :func:`mvreach.dataset.zarr_store.dense_arrays`."""
    from mvreach.dataset.shards import NOISE, TRAJECTORIES, ShardArrays
    from mvreach.dataset.zarr_store import dense_arrays

    pq = require("pyarrow.parquet", "dataset", "mvreach datasets")
    table = pq.read_table(path)
    columns: dict[str, np.ndarray] = {}
    trajectories: dict[str, np.ndarray] = {}
    noise: dict[str, list[np.ndarray]] = {}
    offsets = np.asarray(table.column("t").combine_chunks().offsets)
    for name in table.column_names:
        column = table.column(name).combine_chunks()
        if name in TRAJECTORIES:
            trajectories[name] = _sample_rows(column, _sample_width(table, name))[1]
        elif name == NOISE[0]:
            noise[name] = _split(*_sample_rows(column, 1))
        elif name in NOISE:  # list<list<double>>: motions of K flat paths
            width = _sample_width(table, name)
            paths = _split(*_sample_rows(column.flatten(), width))
            noise[name] = [np.stack(paths[a:b]) for a, b in zip(column.offsets[:-1], column.offsets[1:], strict=True)]
        elif hasattr(column.type, "list_size"):
            columns[name] = np.asarray(column.flatten()).reshape(len(column), column.type.list_size)
        else:
            columns[name] = np.asarray(column)
    return dense_arrays(ShardArrays(columns, offsets, trajectories, noise or None))


def open_arrays(out: str | Path) -> dict[str, np.ndarray]:
    """The dataset in ``out`` (Parquet or Zarr) as dense arrays, motions in order.

    Returns
    -------
    dict of str to ndarray
        Per-motion values (motion,) or (motion, joint); per-sample ones (motion, time, width) and ``t``
        (motion, time), padded with NaN after each motion's ``length`` samples; with noise samples
        ``noise_q`` (motion, sample, time, joint), ``noise_hand``, ``noise_t`` and ``noise_length``
        (:mod:`mvreach.dataset.zarr_store`).
    """
    from mvreach.dataset.zarr_store import dimensions

    fmt = _format(_manifest(out))
    read = _zarr_shard if fmt == "zarr" else _parquet_shard
    shards = [read(path) for path in _shard_paths(out, fmt)]
    if not shards:
        raise FileNotFoundError(f"out: {str(out)!r} holds no shards")
    merged = {}
    for name in shards[0]:
        parts = [shard[name] for shard in shards]
        for axis, dimension in enumerate(dimensions(name, parts[0])):
            if dimension.startswith("time"):  # shards pad to their own longest motion: pad to the longest of all
                longest = max(part.shape[axis] for part in parts)
                parts = [_pad_axis(part, axis, longest) for part in parts]
        merged[name] = np.concatenate(parts)
    order = np.argsort(merged["motion"], kind="stable")
    return {name: values[order] for name, values in merged.items()}


def _pad_axis(array: np.ndarray, axis: int, length: int) -> np.ndarray:
    """``array`` padded with NaN along ``axis`` to ``length``."""
    if array.shape[axis] == length:
        return array
    widths = [(0, 0)] * array.ndim
    widths[axis] = (0, length - array.shape[axis])
    return np.pad(array, widths, constant_values=np.nan)


def verify(out: str | Path) -> list[str]:
    """Problems of a dataset folder: shards missing, corrupt or unlisted, motions lost or duplicated ([] if none)."""
    from mvreach.dataset.manifest import sha256

    manifest = _manifest(out)
    fmt = _format(manifest)
    folder = Path(out)
    problems = []
    names = {shard_name(k, fmt) for k in range(manifest["n_shards"])}
    if set(manifest["shards"]) != names:
        problems.append(f"manifest lists {len(manifest['shards'])} of {len(names)} shards")
    on_disk = {path.name for path in _shard_paths(out, fmt)}
    if on_disk != names:
        problems.append(f"shards on disk differ from the expected ones: {sorted(on_disk ^ names)}")
    motions: list[int] = []
    for name in sorted(names & on_disk):
        path = folder / "shards" / name
        if manifest["shards"].get(name) != sha256(path):
            problems.append(f"{name}: sha256 differs from the manifest")
            continue  # corrupt: its motions count as lost, and it may not even be readable
        motions.extend(_motions(path, fmt))
    if sorted(motions) != list(range(manifest["count"])):
        problems.append(f"motions lost or duplicated: {len(motions)} rows, {len(set(motions))} distinct")
    return problems


def _motions(path: Path, fmt: str) -> list[int]:
    """The global motion indices stored in one shard."""
    if fmt == "zarr":
        with _zarr_group(path) as group:
            return [int(m) for m in group["motion"][...]]
    pq = require("pyarrow.parquet", "dataset", "mvreach datasets")
    return [int(m) for m in pq.read_table(path, columns=["motion"]).column("motion").to_pylist()]
