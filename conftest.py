"""Doctest collection of ``src/mvreach`` (``--doctest-modules``): skip modules whose optional extra is absent.

The run's caches (the P0 table of mvreach.core.p0_table) go to a temporary folder, removed at exit, not to the
user's ``~/.cache``: ``MVREACH_CACHE_DIR`` is set for the tests and the processes they start.

Most modules import their extras on use (``mvreach._extras.require``) and so import everywhere; the ones in
:data:`NEEDS` import an extra when they are imported, so on a core install (no extras) their doctests are not
collected rather than failing to import. The test suite itself lives in tests/ (its own conftest.py).
"""

from __future__ import annotations

import atexit
import importlib.util
import os
import shutil
import tempfile
from pathlib import Path

import pytest

SOURCE = Path(__file__).parent / "src" / "mvreach"

if "MVREACH_CACHE_DIR" not in os.environ:
    _CACHE = tempfile.mkdtemp(prefix="mvreach-test-cache-")
    os.environ["MVREACH_CACHE_DIR"] = _CACHE
    atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)

#: Package folders (relative to src/mvreach) that import an optional module on import -> that module.
NEEDS = {"plotting": "matplotlib"}


def installed(module: str) -> bool:
    """True when ``module`` can be imported (found on the path)."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """True for src/mvreach files whose folder needs an extra that is not installed (None: pytest decides)."""
    try:
        relative = collection_path.resolve().relative_to(SOURCE.resolve())
    except ValueError:
        return None
    if relative.parts and relative.parts[0] in NEEDS and not installed(NEEDS[relative.parts[0]]):
        return True
    return None
