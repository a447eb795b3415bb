"""Where and how a dataset's files are written: the shard file names, atomic writes and sha256 checksums."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

__all__ = ["SUFFIXES", "file_digest", "sha256", "shard_name", "write_atomic"]

Written = TypeVar("Written")

#: File name endings of the formats.
SUFFIXES = {"parquet": ".parquet", "zarr": ".zarr.zip"}


def shard_name(k: int, format: str = "parquet") -> str:  # noqa: A002 - the spec field's name
    """File name of shard ``k`` inside ``DIR/shards``."""
    return f"shard-{k:05d}{SUFFIXES[format]}"


def write_atomic(write: Callable[[Path], Written], path: Path) -> Written:
    """Call ``write(tmp)`` for a temporary file beside ``path``, rename it to ``path`` (``os.replace``) and return
    what ``write`` returned."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        written = write(tmp)
        os.replace(tmp, path)
        return written
    finally:
        if tmp.exists():
            tmp.unlink()


def file_digest(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


#: Hex sha256 of a file's bytes (the shards' checksum).
sha256 = file_digest
