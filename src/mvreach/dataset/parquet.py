"""Parquet shards: one row per motion, trajectories as flat list columns (the default format).

Parquet keeps parameters, metrics and trajectories of different lengths (durations differ) together, one row
per motion, readable by pandas, pyarrow, polars and DuckDB: ``pandas.read_parquet(out / "shards")``. The
columns are those of :class:`mvreach.dataset.shards.ShardArrays`:

- numbers, and ``fixed_size_list<double, n>`` for per-joint values (``start``, ``goal``, ``target``, ``sigma``);
- ``list<double>`` for a per-sample quantity: motion i's N_i samples of width w, row after row (C order), so
  ``frame.q[i].reshape(-1, n)`` is its (N_i, n) joint path. The width is the field's ``sample_width``
  metadata (1 for ``t``); :func:`mvreach.dataset.open` returns the (N_i, w) arrays;
- with noise, ``list<list<double>>`` for ``noise_q`` and ``noise_hand``: K sample paths per motion, each flat.

Why flat lists and no compression: the trajectories are 99 % of a shard. Parquet writes a nested
``list<fixed_size_list<double, n>>`` column 1.3 times slower than the flat one, and LZ4 (with byte-stream
split) saves only 18 % of the bytes of these floats for 1.8 times the encoding time (2,000 motions of the human
arm, 53 MB: 48 ms flat and uncompressed, 85 ms with LZ4, 110 ms nested with LZ4).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._extras import require
from mvreach.dataset.shards import NOISE, ShardArrays

__all__ = ["PARQUET_OPTIONS", "SAMPLE_WIDTH", "arrow_table", "parquet_bytes", "write_parquet"]

#: Parquet encoding of the shards (see the module docstring); statistics are written for the per-motion
#: numbers only.
PARQUET_OPTIONS: dict[str, Any] = {"compression": "none", "use_dictionary": False}
#: Field metadata key of a per-sample column: the number of values per sample.
SAMPLE_WIDTH = b"sample_width"


def _values(array: np.ndarray, pa: Any) -> Any:
    """A numpy array (rows,) as an Arrow array, (rows, width) as ``fixed_size_list<width>``."""
    flat = np.ascontiguousarray(array)
    if flat.ndim == 1:
        return pa.array(flat)
    return pa.FixedSizeListArray.from_arrays(pa.array(flat.reshape(-1)), flat.shape[-1])


def _listed(offsets: np.ndarray, values: Any, pa: Any) -> Any:
    return pa.ListArray.from_arrays(pa.array(np.asarray(offsets, dtype=np.int32), type=pa.int32()), values)


def _width(values: np.ndarray) -> int:
    return int(np.prod(values.shape[1:], dtype=np.int64))


def _noise_column(paths: list[np.ndarray], pa: Any) -> Any:
    """``list<list<double>>`` of per-motion arrays (K, M_i, width): K flat sample paths each."""
    per_path = np.cumsum([0] + [motion[0].size for motion in paths for _ in range(motion.shape[0])])
    per_motion = np.cumsum([0] + [motion.shape[0] for motion in paths])
    flat = np.concatenate([motion.reshape(-1) for motion in paths])
    return _listed(per_motion, _listed(per_path, pa.array(flat), pa), pa)


def arrow_table(arrays: ShardArrays) -> Any:
    """The shard as a ``pyarrow.Table``, one row per motion (the layout of the module docstring)."""
    pa = require("pyarrow", "dataset", "mvreach datasets")
    data = {name: _values(values, pa) for name, values in arrays.columns.items()}
    widths = {}
    for name, values in arrays.trajectories.items():
        widths[name] = _width(values)
        data[name] = _listed(arrays.offsets * widths[name], pa.array(values.reshape(-1)), pa)
    if arrays.noise is not None:
        times = arrays.noise[NOISE[0]]
        data[NOISE[0]] = _listed(np.cumsum([0] + [t.shape[0] for t in times]), pa.array(np.concatenate(times)), pa)
        widths[NOISE[0]] = 1
        for name in NOISE[1:]:
            data[name] = _noise_column(arrays.noise[name], pa)
            widths[name] = int(arrays.noise[name][0].shape[2])
    fields = [
        pa.field(name, column.type, metadata={SAMPLE_WIDTH: str(widths[name])} if name in widths else None)
        for name, column in data.items()
    ]
    return pa.Table.from_arrays(list(data.values()), schema=pa.schema(fields))


def parquet_bytes(arrays: ShardArrays) -> Any:
    """The shard encoded as a Parquet file in memory (a ``pyarrow.Buffer``, :data:`PARQUET_OPTIONS`)."""
    pa = require("pyarrow", "dataset", "mvreach datasets")
    pq = require("pyarrow.parquet", "dataset", "mvreach datasets")
    per_motion = [name for name, values in arrays.columns.items() if values.ndim == 1]
    sink = pa.BufferOutputStream()
    pq.write_table(arrow_table(arrays), sink, write_statistics=per_motion, **PARQUET_OPTIONS)
    return sink.getvalue()


def write_parquet(arrays: ShardArrays, path: Path) -> str:
    """Write the shard to ``path`` as Parquet (:func:`parquet_bytes`) and return the hex sha256 of the bytes
    written (hashed in memory: the file is not read back)."""
    encoded = memoryview(parquet_bytes(arrays))
    Path(path).write_bytes(encoded)
    return hashlib.sha256(encoded).hexdigest()
