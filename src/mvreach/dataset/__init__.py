"""Natural-motion datasets at scale on Dask (the ``dataset`` extra: dask[distributed], pyarrow, tqdm).

A TOML spec (:mod:`~mvreach.dataset.spec`) describes the arm and the distributions of starts, goals,
durations and sigma, and optionally Monte Carlo noise samples per motion; :func:`generate` writes shards
(:mod:`~mvreach.dataset.shards`) and a manifest with a sha256 per shard (:mod:`~mvreach.dataset.manifest`).
:func:`open_dataset` reads a Parquet dataset back as one pandas DataFrame (or ``pandas.read_parquet(out / "shards")``),
:func:`open_arrays` either format as dense (motion, time, joint) arrays: both read only the shards the manifest
lists, check each one's sha256, and refuse an incomplete dataset unless ``allow_incomplete=True``.

Parquet is the default (:mod:`~mvreach.dataset.parquet`): one row per motion keeps parameters, metrics and
trajectories of different lengths (durations differ) together, readable by pandas, pyarrow, polars and DuckDB.
Zarr (``format = "zarr"``, :mod:`~mvreach.dataset.zarr_store`) stores dense arrays padded with NaN, for tensor
loaders.

Examples
--------
>>> import mvreach.dataset as ds  # doctest: +SKIP
>>> ds.generate("spec.toml", "out", workers=2)  # doctest: +SKIP
>>> frame = ds.open_dataset("out")  # doctest: +SKIP

``open``, the former name of :func:`open_dataset`, still works and warns (``DeprecationWarning``): it shadowed the
builtin ``open`` in ``from mvreach.dataset import *``.
"""

from __future__ import annotations

from typing import Any

from mvreach._warn import warn
from mvreach.dataset.manifest import ManifestError
from mvreach.dataset.read import open_arrays, open_dataset, verify
from mvreach.dataset.run import GenerateResult, check_out, generate
from mvreach.dataset.spec import TEMPLATE, DatasetSpec, Durations, SpecError, load_spec, parse_spec

__all__ = [
    "TEMPLATE",
    "check_out",
    "DatasetSpec",
    "Durations",
    "GenerateResult",
    "ManifestError",
    "SpecError",
    "generate",
    "load_spec",
    "open_arrays",
    "open_dataset",
    "parse_spec",
    "verify",
]


def __getattr__(name: str) -> Any:
    """``open``: the deprecated alias of :func:`open_dataset` (a ``DeprecationWarning`` naming it)."""
    if name == "open":
        warn(
            "mvreach.dataset.open is deprecated: use mvreach.dataset.open_dataset (the same function; 'open' "
            "shadowed the builtin)",
            DeprecationWarning,
        )
        return open_dataset
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
