"""Zarr shards: dense (motion, time, joint) arrays, one Zarr v3 group zipped into one file per shard.

For loaders that want tensors (a training set of fixed-length motions is one array per quantity): every
per-sample quantity is an array (motion, time, width) padded with NaN after each motion's last sample,
``length`` (motion,) counts the samples of each motion, and the per-motion values are arrays (motion,) or
(motion, joint). With ``[noise]``: ``noise_q`` (motion, sample, time, joint) and ``noise_hand``, padded the
same way, ``noise_t`` (motion, time) and ``noise_length`` (motion,). Arrays carry their dimension names.

A shard is one zip file (``shard-00000.zarr.zip``, stored entries, fixed time stamps), so it is written
atomically and checksummed like a Parquet shard. Read one with
``zarr.open_group(zarr.storage.ZipStore(path, mode="r"))``, or all of them with
:func:`mvreach.dataset.open_arrays`.
"""

from __future__ import annotations

import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._extras import require
from mvreach.dataset.arrays import NOISE, ShardArrays

__all__ = ["MOTIONS_PER_CHUNK", "dense_arrays", "dimensions", "pad", "write_zarr"]

#: Motions per Zarr chunk (a chunk holds all samples of its motions).
MOTIONS_PER_CHUNK = 256
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def pad(rows: list[np.ndarray], length: int) -> np.ndarray:
    """Arrays (M_i, ...) stacked into (len(rows), length, ...), NaN after each row's own M_i samples."""
    out = np.full((len(rows), length, *rows[0].shape[1:]), np.nan, dtype=rows[0].dtype)
    for i, row in enumerate(rows):
        out[i, : row.shape[0]] = row
    return out


def dense_arrays(arrays: ShardArrays) -> dict[str, np.ndarray]:
    """The shard as dense arrays (see the module docstring)."""
    lengths = arrays.lengths
    longest = int(lengths.max())
    where = arrays.offsets[:-1, None] + np.arange(longest)  # (B, longest); past a motion's end: masked below
    valid = np.arange(longest) < lengths[:, None]
    dense = dict(arrays.columns, length=lengths)
    for name, values in arrays.trajectories.items():
        block = values[np.minimum(where, values.shape[0] - 1)]
        block[~valid] = np.nan
        dense[name] = block
    if arrays.noise is not None:
        times = arrays.noise[NOISE[0]]
        noise_length = np.array([t.shape[0] for t in times])
        dense[NOISE[0]] = pad(times, int(noise_length.max()))
        dense["noise_length"] = noise_length
        for name in NOISE[1:]:  # (K, M_i, w) per motion: pad along the time axis
            paths = [np.swapaxes(motion, 0, 1) for motion in arrays.noise[name]]
            dense[name] = np.swapaxes(pad(paths, int(noise_length.max())), 1, 2)
    return dense


_DIMENSIONS = {
    "t": ("motion", "time"),
    "noise_t": ("motion", "time_noise"),
    "noise_q": ("motion", "sample", "time_noise", "joint"),
    "noise_hand": ("motion", "sample", "time_noise", "axis"),
    "hand": ("motion", "time", "axis"),
}


def dimensions(name: str, array: np.ndarray) -> tuple[str, ...]:
    """Dimension names of the dense array ``name`` of :func:`dense_arrays` (the time axes start with "time")."""
    if name in _DIMENSIONS:
        return _DIMENSIONS[name]
    return ("motion", "time", "joint")[: array.ndim] if array.ndim == 3 else ("motion", "joint")[: array.ndim]


def write_zarr(arrays: ShardArrays, path: Path) -> None:
    """Write the shard to ``path`` as a zipped Zarr v3 group (byte-identical for identical arrays)."""
    zarr = require("zarr", "dataset", "Zarr dataset shards")
    with tempfile.TemporaryDirectory() as folder:
        group = zarr.open_group(zarr.storage.LocalStore(folder), mode="w", zarr_format=3)
        for name, values in dense_arrays(arrays).items():
            chunks = (min(MOTIONS_PER_CHUNK, values.shape[0]), *values.shape[1:])
            group.create_array(
                name, data=values, chunks=chunks, dimension_names=dimensions(name, values), fill_value=_fill(values)
            )
        _zip_folder(Path(folder), path)


def _fill(values: np.ndarray) -> Any:
    return np.nan if values.dtype.kind == "f" else 0


def _zip_folder(folder: Path, path: Path) -> None:
    """Zip a folder's files, sorted, uncompressed (the chunks are), with fixed time stamps: same files, same bytes."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED) as archive:
        for file in sorted(p for p in folder.rglob("*") if p.is_file()):
            info = zipfile.ZipInfo(file.relative_to(folder).as_posix(), date_time=_ZIP_TIME)
            info.external_attr = 0o644 << 16
            archive.writestr(info, file.read_bytes())
