"""The manifest ``DIR/manifest.json``: the spec, the package version, the inputs' digests and a sha256 per shard.

:func:`read_manifest` is the one reader: it checks the structure and raises :class:`ManifestError` (a
``ValueError``) naming the file and the bad key. :func:`load_manifest` decides whether a run may add shards to
a folder: a rerun keeps a shard whose file's sha256 matches the manifest and regenerates missing or corrupt
ones (and any shard the manifest does not list yet). It refuses a folder whose manifest is of another spec, of
another mvreach version or of changed input files (a URDF, a preset), and shard files that no manifest
accounts for (a manifest deleted, or shards of something else): mixing them would give a dataset whose
manifest does not describe its rows.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mvreach._version import __version__
from mvreach.dataset.spec_types import FORMATS, MAX_SHARDS, DatasetSpec, SpecError
from mvreach.dataset.storage import SUFFIXES, sha256, shard_name, write_atomic

__all__ = [
    "MANIFEST",
    "Manifest",
    "ManifestError",
    "load_manifest",
    "pending_shards",
    "read_manifest",
    "run_id",
    "sha256",
    "shard_files",
    "write_manifest",
]

MANIFEST = "manifest.json"
#: A shard file name: ``shard-`` five or more digits, then a format's suffix.
_SHARD_FILE = re.compile(r"shard-(\d{5,})(" + "|".join(re.escape(suffix) for suffix in SUFFIXES.values()) + r")")
_HEX_DIGEST = re.compile(r"[0-9a-f]{64}")
#: How to start afresh, for the messages of :func:`load_manifest`.
_WAY_OUT = "choose another output folder, or delete that folder's manifest.json and shards/ to start afresh"


class ManifestError(ValueError):
    """A manifest is unreadable or malformed; the message names the file and the key."""


@dataclass(frozen=True)
class Manifest:
    """A checked manifest.

    Attributes
    ----------
    path : Path
        The manifest file.
    mvreach_version : str
        The version that wrote the shards.
    spec : dict
        The spec, as parsed from its TOML.
    count, shard_size, n_shards : int
        Motions, motions per shard and shards of the dataset.
    format : str
        ``"parquet"`` or ``"zarr"``.
    complete : bool
        Whether every shard is listed.
    shards : dict of str to str
        ``{file name: sha256}`` of the shards written so far.
    inputs : dict of str to str
        sha256 of the spec's input files by field (:attr:`mvreach.dataset.spec.DatasetSpec.inputs`).
    """

    path: Path
    mvreach_version: str
    spec: dict[str, Any]
    count: int
    shard_size: int
    n_shards: int
    format: str
    complete: bool
    shards: dict[str, str]
    inputs: dict[str, str]

    def names(self) -> list[str]:
        """The file names of all ``n_shards`` shards, in shard order."""
        return [shard_name(k, self.format) for k in range(self.n_shards)]


def _fail(path: Path, key: str, message: str) -> ManifestError:
    return ManifestError(f"{path}: {key}: {message}")


def _get(data: dict[str, Any], path: Path, key: str, kind: type | tuple[type, ...], what: str) -> Any:
    if key not in data:
        raise _fail(path, key, "missing")
    value = data[key]
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise _fail(path, key, f"must be {what}, got {json.dumps(value)[:80]}")
    return value


def _positive_int(data: dict[str, Any], path: Path, key: str) -> int:
    value: int = _get(data, path, key, int, "an integer >= 1")
    if value < 1:
        raise _fail(path, key, f"must be an integer >= 1, got {value}")
    return value


def _parse(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ManifestError(f"{path}: not a manifest (not UTF-8 text)") from None
    except OSError as error:
        raise ManifestError(f"{path}: cannot read the manifest: {error.strerror}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise ManifestError(f"{path}: not valid JSON ({error.msg}, line {error.lineno} column {error.colno})") from None
    if not isinstance(data, dict):
        raise ManifestError(f"{path}: must be a JSON object, got {type(data).__name__}")
    return data


def read_manifest(out: str | Path) -> Manifest | None:
    """The checked manifest of the dataset folder ``out`` (None if it has none).

    Raises
    ------
    ManifestError
        Naming the file and the key: not JSON, a missing key, a wrong type, counts that do not agree
        (``n_shards`` is ``ceil(count / shard_size)``, at most :data:`mvreach.dataset.spec.MAX_SHARDS`), a
        shard name that is no shard of the dataset, a digest that is no sha256.
    """
    path = Path(out) / MANIFEST
    if not path.is_file():
        return None
    data = _parse(path)
    version = _get(data, path, "mvreach_version", str, "a version string")
    spec = _get(data, path, "spec", dict, "an object (the spec)")
    count, shard_size = _positive_int(data, path, "count"), _positive_int(data, path, "shard_size")
    n_shards = _positive_int(data, path, "n_shards")
    if n_shards != -(-count // shard_size) or n_shards > MAX_SHARDS:
        raise _fail(
            path, "n_shards", f"must be ceil(count / shard_size) = {-(-count // shard_size)} and at most "
            f"{MAX_SHARDS:,}, got {n_shards}",
        )  # fmt: skip
    for key, value in (("count", count), ("shard_size", shard_size)):
        if spec.get(key) != value:
            raise _fail(path, f"spec.{key}", f"must equal {key} = {value}, got {json.dumps(spec.get(key))}")
    fmt = spec.get("format", "parquet")
    if fmt not in FORMATS:
        raise _fail(path, "spec.format", f"must be one of {', '.join(FORMATS)}, got {json.dumps(fmt)}")
    complete = _get(data, path, "complete", bool, "true or false")
    shards = _get(data, path, "shards", dict, "an object {shard file name: sha256}")
    for name, digest in shards.items():
        match = _SHARD_FILE.fullmatch(name)
        if match is None or match.group(2) != SUFFIXES[fmt] or int(match.group(1)) >= n_shards:
            raise _fail(path, f"shards.{name}", f"not a shard of this dataset ({n_shards} {fmt} shards)")
        if not isinstance(digest, str) or _HEX_DIGEST.fullmatch(digest) is None:
            raise _fail(path, f"shards.{name}", f"must be a hex sha256, got {json.dumps(digest)[:80]}")
    if complete and len(shards) != n_shards:
        raise _fail(path, "complete", f"is true, but {len(shards)} of the {n_shards} shards are listed")
    inputs = data.get("inputs", {})
    if not isinstance(inputs, dict) or not all(isinstance(value, str) for value in inputs.values()):
        raise _fail(path, "inputs", "must be an object {spec field: sha256}")
    return Manifest(path, version, spec, count, shard_size, n_shards, str(fmt), complete, dict(shards), inputs)


def _spec_json(spec: DatasetSpec) -> Any:
    return json.loads(json.dumps(dict(spec.source), default=str))


def run_id(spec: DatasetSpec, out: Path) -> str:
    """A short digest of the spec and the output folder: the shards' Dask task keys carry it, so two datasets
    generated at once on one scheduler never share a task (same spec, other folder included)."""
    text = json.dumps({"spec": _spec_json(spec), "out": str(out)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def shard_files(out: Path) -> list[str]:
    """Names of the files in ``out/shards`` that look like shards (of any format), sorted."""
    folder = out / "shards"
    if not folder.is_dir():
        return []
    return sorted(path.name for path in folder.iterdir() if path.name.startswith("shard-"))


def _listing(names: list[str]) -> str:
    return ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")


def load_manifest(out: Path, spec: DatasetSpec) -> dict[str, str]:
    """The shard checksums ``{file name: sha256}`` of the manifest in ``out`` for ``spec`` ({} if none), once it
    is safe to add shards of ``spec`` to the folder.

    Raises ``SpecError`` naming ``out`` if the manifest is malformed (:func:`read_manifest`), of another spec,
    of another mvreach version or of changed input files (:attr:`DatasetSpec.inputs`), or if the folder holds
    shard files that the manifest does not account for (none at all without a manifest).
    """
    try:
        manifest = read_manifest(out)
    except ManifestError as error:
        raise SpecError(f"out: {error}; without a valid manifest its shards cannot be trusted: {_WAY_OUT}") from None
    files = shard_files(out)
    if manifest is None:
        if files:
            raise SpecError(
                f"out: {str(out)!r} holds {len(files)} shard file(s) ({_listing(files)}) but no {MANIFEST} that "
                f"accounts for them (deleted, or never written): new shards would mix with them; choose another output "
                "folder, or delete its shards/ to start afresh"
            )
        return {}
    if manifest.spec != _spec_json(spec):
        raise SpecError(f"out: {str(out)!r} holds a dataset of another spec: {_WAY_OUT}")
    if manifest.mvreach_version != __version__:
        raise SpecError(
            f"out: {str(out)!r} holds shards written by mvreach {manifest.mvreach_version}, this is {__version__}: "
            f"their motions may differ from new ones; {_WAY_OUT}"
        )
    for field in sorted(set(spec.inputs) | set(manifest.inputs)):
        before, now = manifest.inputs.get(field), spec.inputs.get(field)
        if before != now:
            raise SpecError(
                f"out: the content of {field} has changed since the shards in {str(out)!r} were written (sha256 "
                f"{(before or 'none')[:12]} then, {(now or 'none')[:12]} now): new shards would differ from "
                f"theirs; {_WAY_OUT}"
            )
    expected = set(manifest.names())
    foreign = [name for name in files if name not in expected]
    if foreign:
        raise SpecError(
            f"out: {str(out / 'shards')!r} holds {len(foreign)} file(s) that are no shard of this dataset "
            f"({_listing(foreign)}): {_WAY_OUT}"
        )
    return manifest.shards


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
    """Write the manifest atomically (:func:`mvreach.dataset.storage.write_atomic`)."""
    manifest = {
        "mvreach_version": __version__,
        "spec": _spec_json(spec),
        "count": spec.count,
        "shard_size": spec.shard_size,
        "n_shards": spec.n_shards,
        "complete": complete,
        "inputs": dict(sorted(spec.inputs.items())),
        "shards": {name: checksums[name] for name in sorted(checksums)},
    }
    text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    write_atomic(lambda tmp: tmp.write_text(text), out / MANIFEST)
