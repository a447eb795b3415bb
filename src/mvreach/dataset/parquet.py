"""Parquet shards: one row per motion, trajectories as flat list columns (the default format).

Parquet keeps parameters, metrics and trajectories of different lengths (durations differ) together, one row
per motion, readable by pandas, pyarrow, polars and DuckDB: ``pandas.read_parquet(out / "shards")``. The
columns are those of :class:`mvreach.dataset.shards.ShardArrays`:

- numbers, and ``fixed_size_list<double, n>`` for per-joint values (``start``, ``goal``, ``target``, ``sigma``);
- ``list<float>`` (``list<double>`` with ``dtype = "float64"``) for a per-sample quantity: motion i's N_i
  samples of width w, row after row (C order), so ``frame.q[i].reshape(-1, n)`` is its (N_i, n) joint path.
  The width is the field's ``sample_width`` metadata (1 for ``t``); :func:`mvreach.dataset.open_dataset` returns the
  (N_i, w) arrays;
- with noise, ``list<list<float>>`` for ``noise_q`` and ``noise_hand``: K sample paths per motion, each flat.

Why flat lists and no compression: the trajectories are 99 % of a shard. Parquet writes a nested
``list<fixed_size_list<double, n>>`` column 1.3 times slower than the flat one, and LZ4 (with byte-stream
split) saves only 18 % of the bytes of these floats for 1.8 times the encoding time (2,000 motions of the human
arm in float64, 53 MB: 48 ms flat and uncompressed, 85 ms with LZ4, 110 ms nested with LZ4).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from mvreach._extras import require
from mvreach.dataset.arrays import NOISE, ShardArrays

__all__ = ["PARQUET_OPTIONS", "SAMPLE_WIDTH", "arrow_table", "write_parquet"]

#: Parquet encoding of the shards (see the module docstring); statistics are written for the per-motion
#: numbers only.
PARQUET_OPTIONS: dict[str, Any] = {"compression": "none", "use_dictionary": False}
#: Field metadata key of a per-sample column: the number of values per sample.
SAMPLE_WIDTH = b"sample_width"


def _numbers(values: np.ndarray, pa: Any) -> Any:
    """A numpy array of numbers as a flat Arrow array over the same memory (C order). Built from its buffer:
    ``pyarrow.array`` would first import pandas to look for a pandas object, 0.35 s at a worker's first shard."""
    flat = np.ascontiguousarray(values).reshape(-1)
    if flat.dtype.kind not in "iuf":  # Arrow packs booleans in bits, and other kinds are not numbers
        raise TypeError(f"a shard column holds numbers, got dtype {flat.dtype}")
    return pa.Array.from_buffers(pa.from_numpy_dtype(flat.dtype), flat.size, [None, pa.py_buffer(flat)])


def _values(array: np.ndarray, pa: Any) -> Any:
    """A numpy array (rows,) as an Arrow array, (rows, width) as ``fixed_size_list<width>``."""
    if array.ndim == 1:
        return _numbers(array, pa)
    return pa.FixedSizeListArray.from_arrays(_numbers(array, pa), array.shape[-1])


def _listed(offsets: np.ndarray, values: Any, pa: Any) -> Any:
    return pa.ListArray.from_arrays(_numbers(np.asarray(offsets, dtype=np.int32), pa), values)


def _width(values: np.ndarray) -> int:
    return int(np.prod(values.shape[1:], dtype=np.int64))


def _noise_column(paths: list[np.ndarray], pa: Any) -> Any:
    """``list<list<double>>`` of per-motion arrays (K, M_i, width): K flat sample paths each."""
    per_path = np.cumsum([0] + [motion[0].size for motion in paths for _ in range(motion.shape[0])])
    per_motion = np.cumsum([0] + [motion.shape[0] for motion in paths])
    flat = np.concatenate([motion.reshape(-1) for motion in paths])
    return _listed(per_motion, _listed(per_path, _numbers(flat, pa), pa), pa)


def arrow_table(arrays: ShardArrays) -> Any:
    """The shard as a ``pyarrow.Table``, one row per motion (the layout of the module docstring)."""
    pa = require("pyarrow", "dataset", "mvreach datasets")
    data = {name: _values(values, pa) for name, values in arrays.columns.items()}
    widths = {}
    for name, values in arrays.trajectories.items():
        widths[name] = _width(values)
        data[name] = _listed(arrays.offsets * widths[name], _numbers(values, pa), pa)
    if arrays.noise is not None:
        times = arrays.noise[NOISE[0]]
        data[NOISE[0]] = _listed(np.cumsum([0] + [t.shape[0] for t in times]), _numbers(np.concatenate(times), pa), pa)
        for name in NOISE[1:]:
            data[name] = _noise_column(arrays.noise[name], pa)
        widths.update({name: widths[name.removeprefix("noise_")] for name in NOISE})  # noise_q is a q, and so on
    fields = [
        pa.field(name, column.type, metadata={SAMPLE_WIDTH: str(widths[name])} if name in widths else None)
        for name, column in data.items()
    ]
    return pa.Table.from_arrays(list(data.values()), schema=pa.schema(fields))


class _HashingFile:
    """A binary file that also feeds every byte written to a sha256 (what pyarrow needs of a file-like sink)."""

    closed = False

    def __init__(self, file: BinaryIO) -> None:
        self.file = file
        self.digest = hashlib.sha256()

    def write(self, data: bytes) -> int:
        self.digest.update(data)
        return self.file.write(data)

    def tell(self) -> int:
        return self.file.tell()

    def writable(self) -> bool:
        return True

    def flush(self) -> None:
        self.file.flush()

    def close(self) -> None:
        """Left to the owner of the file."""


def write_parquet(arrays: ShardArrays, path: Path) -> str:
    """Write the shard to ``path`` as Parquet (:data:`PARQUET_OPTIONS`) and return the hex sha256 of the bytes
    written.

    The bytes are hashed as pyarrow writes them, page by page while they are in the cache, instead of read back
    (or encoded whole into memory first: 1.8 times slower, 81 against 146 ms for 2,000 motions, 27 MB).
    """
    pq = require("pyarrow.parquet", "dataset", "mvreach datasets")
    per_motion = [name for name, values in arrays.columns.items() if values.ndim == 1]
    with Path(path).open("wb") as file:
        sink = _HashingFile(file)
        pq.write_table(arrow_table(arrays), sink, write_statistics=per_motion, **PARQUET_OPTIONS)
    return sink.digest.hexdigest()
