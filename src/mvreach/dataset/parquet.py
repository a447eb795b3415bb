"""Parquet shards: one row per motion, trajectories as list columns (the default format).

Parquet keeps parameters, metrics and trajectories of different lengths (durations differ) together, one row
per motion, readable by pandas, pyarrow, polars and DuckDB: ``pandas.read_parquet(out / "shards")``. The
columns are those of :class:`mvreach.dataset.shards.ShardArrays`: numbers, ``fixed_size_list<double, n>``
for per-joint values, ``list<fixed_size_list<double, n>>`` for trajectories (and a list of those for the
noise paths).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mvreach._extras import require
from mvreach.dataset.shards import NOISE, ShardArrays

__all__ = ["PARQUET_OPTIONS", "arrow_table", "write_parquet"]

#: Parquet encoding of the shards: byte-stream-split floats under LZ4, statistics for the per-motion columns only
#: (measured on 2,000 motions of the human arm, 54.6 MB uncompressed: 43.7 MB in 0.11-0.19 s, against 42.6 MB in
#: 0.23-0.37 s for zstd level 1 with statistics, and 0.08-0.12 s uncompressed).
PARQUET_OPTIONS: dict[str, Any] = {
    "compression": "lz4",
    "use_byte_stream_split": True,
    "use_dictionary": False,
}


def _values(array: np.ndarray, pa: Any) -> Any:
    """A numpy array (rows,) as an Arrow array, (rows, width) as ``fixed_size_list<width>``."""
    flat = np.ascontiguousarray(array)
    if flat.ndim == 1:
        return pa.array(flat)
    return pa.FixedSizeListArray.from_arrays(pa.array(flat.reshape(-1)), flat.shape[-1])


def _listed(offsets: np.ndarray, values: Any, pa: Any) -> Any:
    return pa.ListArray.from_arrays(pa.array(np.asarray(offsets, dtype=np.int32), type=pa.int32()), values)


def _noise_column(paths: list[np.ndarray], pa: Any) -> Any:
    """``list<list<fixed_size_list<width>>>`` of per-motion arrays (K, M_i, width): K sample paths each."""
    per_path = np.cumsum([0] + [motion.shape[1] for motion in paths for _ in range(motion.shape[0])])
    per_motion = np.cumsum([0] + [motion.shape[0] for motion in paths])
    flat = np.concatenate([motion.reshape(-1, motion.shape[2]) for motion in paths])
    return _listed(per_motion, _listed(per_path, _values(flat, pa), pa), pa)


def arrow_table(arrays: ShardArrays) -> Any:
    """The shard as a ``pyarrow.Table``, one row per motion."""
    pa = require("pyarrow", "dataset", "mvreach datasets")
    data = {name: _values(values, pa) for name, values in arrays.columns.items()}
    for name, values in arrays.trajectories.items():
        data[name] = _listed(arrays.offsets, _values(values, pa), pa)
    if arrays.noise is not None:
        times = arrays.noise[NOISE[0]]
        data[NOISE[0]] = _listed(np.cumsum([0] + [t.shape[0] for t in times]), pa.array(np.concatenate(times)), pa)
        for name in NOISE[1:]:
            data[name] = _noise_column(arrays.noise[name], pa)
    return pa.table(data)


def write_parquet(arrays: ShardArrays, path: Path) -> None:
    """Write the shard to ``path`` as Parquet (:data:`PARQUET_OPTIONS`)."""
    pq = require("pyarrow.parquet", "dataset", "mvreach datasets")
    per_motion = [name for name, values in arrays.columns.items() if values.ndim == 1]
    pq.write_table(arrow_table(arrays), path, write_statistics=per_motion, **PARQUET_OPTIONS)
