"""Read a dataset back: :func:`open_dataset` as one pandas DataFrame (Parquet), :func:`open_arrays` as dense arrays.

The same without mvreach, in one line (without the checks of :func:`open_dataset`: every shard file there, listed or
not, complete or not, none checked against its sha256)::

    import pandas; frame = pandas.read_parquet(out / "shards")          # Parquet: one row per motion

(a per-sample column holds each motion's samples flat, row after row: ``frame.q[i].reshape(-1, n)`` is motion
i's (N, n) joint path [rad], :mod:`mvreach.dataset.parquet`), or for a Zarr dataset, one shard::

    import zarr; shard = zarr.open_group(zarr.storage.ZipStore(out / "shards/shard-00000.zarr.zip", mode="r"))
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._extras import require
from mvreach.dataset.arrays import NOISE, TRAJECTORIES, ShardArrays
from mvreach.dataset.manifest import MANIFEST, Manifest, read_manifest, shard_files
from mvreach.dataset.parquet import SAMPLE_WIDTH
from mvreach.dataset.storage import sha256
from mvreach.dataset.zarr_store import dense_arrays, dimensions

__all__ = ["open_arrays", "open_dataset", "verify"]


def _manifest(out: str | Path) -> Manifest:
    """The checked manifest of ``out`` (:func:`mvreach.dataset.manifest.read_manifest`)."""
    manifest = read_manifest(out)
    if manifest is None:
        raise FileNotFoundError(f"out: {str(out)!r} holds no dataset (no {MANIFEST})")
    return manifest


def _checked_bytes(path: Path, digest: str) -> bytes:
    """The bytes of a shard file, once their sha256 is the manifest's ``digest``; ``ValueError`` otherwise."""
    data = path.read_bytes()
    if hashlib.sha256(data).hexdigest() != digest:
        raise ValueError(
            f"{path}: the shard's sha256 differs from the manifest's: the file changed after it was written (a "
            "damaged disk or copy, an edit); rerun the generation into the same folder to regenerate it"
        )
    return data


def _shards(out: str | Path, manifest: Manifest, allow_incomplete: bool) -> list[Path]:
    """The paths of the shards the manifest lists, in shard order; ``ValueError`` if some are missing (not
    written yet, or deleted) unless ``allow_incomplete``."""
    folder = Path(out) / "shards"
    present = [folder / name for name in manifest.names() if name in manifest.shards and (folder / name).is_file()]
    if len(present) < manifest.n_shards and not allow_incomplete:
        listed = len(manifest.shards)
        lost = f"; {listed - len(present)} listed shard file(s) are gone" if len(present) < listed else ""
        raise ValueError(
            f"out: {str(out)!r} holds an incomplete dataset: {len(present)} of its {manifest.n_shards} shards "
            f"({manifest.count:,} motions in all){lost}. Complete it by running the generation again into the same "
            "folder (mvreach dataset SPEC --out DIR), or pass allow_incomplete=True to read the shards there"
        )
    return present


def open_dataset(out: str | Path, allow_incomplete: bool = False) -> Any:
    """The Parquet dataset in ``out`` as a ``pandas.DataFrame`` sorted by ``motion``, read with pyarrow.

    Only the shards the manifest lists are read, each checked against its sha256 as it is read.

    Parameters
    ----------
    out : str or Path
        A dataset folder written by :func:`mvreach.dataset.generate` with ``format = "parquet"`` (for Zarr, use
        :func:`open_arrays`).
    allow_incomplete : bool
        Read the shards there of a dataset whose generation has not finished (killed, or still running), instead
        of the default ``ValueError`` that says how many shards are missing.

    Raises
    ------
    ValueError
        An incomplete dataset (without ``allow_incomplete``), a shard whose sha256 differs from the manifest's,
        a malformed manifest (:class:`mvreach.dataset.manifest.ManifestError`, naming the file and the key).

    Returns
    -------
    pandas.DataFrame
        One row per motion: parameters, metrics and trajectories (see :mod:`mvreach.dataset.shards`): ``t`` (N,),
        ``q`` (N, n) and the other per-sample columns as arrays (N, width) per row; with noise, ``noise_q`` and
        ``noise_hand`` as (K, M, width).
    """
    pa = require("pyarrow", "dataset", "mvreach datasets")
    manifest = _manifest(out)
    if manifest.format != "parquet":
        raise ValueError(f"out: {str(out)!r} is a {manifest.format} dataset: read it with mvreach.dataset.open_arrays")
    tables = [_parquet_table(path, manifest) for path in _shards(out, manifest, allow_incomplete)]
    if not tables:
        raise FileNotFoundError(f"out: {str(out)!r} holds no shards yet")
    table = pa.concat_tables(tables)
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


def _zarr_shard(path: Path, manifest: Manifest) -> dict[str, np.ndarray]:
    """A Zarr shard's arrays, its sha256 checked first."""
    _checked_bytes(path, manifest.shards[path.name])  # then read again, from the page cache: Zarr reads a path
    with _zarr_group(path) as group:
        return {name: array[...] for name, array in group.arrays()}


def _parquet_table(path: Path, manifest: Manifest) -> Any:
    """A Parquet shard's table, read from its bytes once their sha256 is checked."""
    pa = require("pyarrow", "dataset", "mvreach datasets")
    pq = require("pyarrow.parquet", "dataset", "mvreach datasets")
    return pq.read_table(pa.BufferReader(_checked_bytes(path, manifest.shards[path.name])))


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


def _parquet_shard(path: Path, manifest: Manifest) -> dict[str, np.ndarray]:
    """A Parquet shard as the dense arrays of :func:`mvreach.dataset.zarr_store.dense_arrays`."""
    table = _parquet_table(path, manifest)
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


def open_arrays(out: str | Path, allow_incomplete: bool = False) -> dict[str, np.ndarray]:
    """The dataset in ``out`` (Parquet or Zarr) as dense arrays, motions in order.

    Only the shards the manifest lists are read, each checked against its sha256; ``allow_incomplete`` and the
    errors as for :func:`open_dataset`.

    Returns
    -------
    dict of str to ndarray
        Per-motion values (motion,) or (motion, joint); per-sample ones (motion, time, width) and ``t``
        (motion, time), padded with NaN after each motion's ``length`` samples; with noise samples
        ``noise_q`` (motion, sample, time, joint), ``noise_hand``, ``noise_t`` and ``noise_length``
        (:mod:`mvreach.dataset.zarr_store`).
    """
    manifest = _manifest(out)
    read = _zarr_shard if manifest.format == "zarr" else _parquet_shard
    shards = [read(path, manifest) for path in _shards(out, manifest, allow_incomplete)]
    if not shards:
        raise FileNotFoundError(f"out: {str(out)!r} holds no shards yet")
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
    """Problems of a dataset folder ([] if none): shards missing, corrupt or unlisted, a shard whose motions are
    not its own (motions lost or duplicated). ``ManifestError`` naming the file and the key for a malformed
    manifest, ``FileNotFoundError`` without one."""
    manifest = _manifest(out)
    folder = Path(out)
    problems = []
    names = manifest.names()
    if len(manifest.shards) != len(names):
        problems.append(f"manifest lists {len(manifest.shards)} of {len(names)} shards")
    on_disk = set(shard_files(folder))
    expected = set(names)
    if on_disk != expected:
        odd = sorted(on_disk ^ expected)
        problems.append(f"shards on disk differ from the expected ones: {odd[:10]}{' ...' if len(odd) > 10 else ''}")
    for k, name in enumerate(names):
        path = folder / "shards" / name
        if name not in on_disk or name not in manifest.shards:
            continue
        if manifest.shards[name] != sha256(path):
            problems.append(f"{name}: sha256 differs from the manifest")
            continue  # corrupt: its motions count as lost, and it may not even be readable
        motions = _motions(path, manifest.format)
        first = k * manifest.shard_size
        size = min(manifest.shard_size, manifest.count - first)
        if motions.shape != (size,) or not np.array_equal(motions, np.arange(first, first + size)):
            problems.append(f"{name}: holds {motions.size} motions, not motions {first} to {first + size - 1}")
    return problems


def _motions(path: Path, fmt: str) -> np.ndarray:
    """The global motion indices stored in one shard, (motions,)."""
    if fmt == "zarr":
        with _zarr_group(path) as group:
            return np.asarray(group["motion"][...], dtype=np.int64)
    pq = require("pyarrow.parquet", "dataset", "mvreach datasets")
    return np.asarray(pq.read_table(path, columns=["motion"]).column("motion"), dtype=np.int64)
