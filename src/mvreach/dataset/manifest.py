"""The manifest ``DIR/manifest.json``: the spec, the package version and a sha256 per shard.

A rerun keeps a shard whose file's sha256 matches the manifest and regenerates missing or corrupt ones (and
any shard the manifest does not list yet). A manifest written for another spec is refused.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from mvreach._version import __version__
from mvreach.dataset.shards import shard_name, write_atomic
from mvreach.dataset.spec import DatasetSpec

__all__ = ["MANIFEST", "load_manifest", "pending_shards", "run_id", "sha256", "write_manifest"]

MANIFEST = "manifest.json"


def sha256(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _spec_json(spec: DatasetSpec) -> Any:
    return json.loads(json.dumps(dict(spec.source), default=str))


def run_id(spec: DatasetSpec, out: Path) -> str:
    """A short digest of the spec and the output folder: the shards' Dask task keys carry it, so two datasets
    generated at once on one scheduler never share a task (same spec, other folder included)."""
    text = json.dumps({"spec": _spec_json(spec), "out": str(out)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_manifest(out: Path, spec: DatasetSpec) -> dict[str, str]:
    """The shard checksums ``{file name: sha256}`` of an existing manifest for the same spec ({} if none).

    Raises ``ValueError`` naming ``--out`` if the folder holds a manifest of another spec.
    """
    path = out / MANIFEST
    if not path.is_file():
        return {}
    try:
        manifest = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return {}
    if manifest.get("spec") != _spec_json(spec):
        raise ValueError(f"out: {str(out)!r} holds a dataset of another spec; choose another folder")
    shards = manifest.get("shards", {})
    return {str(name): str(digest) for name, digest in shards.items()}


def pending_shards(out: Path, spec: DatasetSpec, checksums: dict[str, str]) -> list[int]:
    """Shards to (re)generate: missing from the manifest, missing on disk, or whose sha256 differs."""
    pending = []
    for k in range(spec.n_shards):
        name = shard_name(k, spec.format)
        path = out / "shards" / name
        if name not in checksums or not path.is_file() or sha256(path) != checksums[name]:
            pending.append(k)
    return pending


def write_manifest(out: Path, spec: DatasetSpec, checksums: dict[str, str], complete: bool) -> None:
    """Write the manifest atomically (:func:`mvreach.dataset.shards.write_atomic`)."""
    manifest = {
        "mvreach_version": __version__,
        "spec": _spec_json(spec),
        "count": spec.count,
        "shard_size": spec.shard_size,
        "n_shards": spec.n_shards,
        "complete": complete,
        "shards": {name: checksums[name] for name in sorted(checksums)},
    }
    text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    write_atomic(lambda tmp: tmp.write_text(text), out / MANIFEST)
