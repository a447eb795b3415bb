"""The variance-scale-factor table of the planar two-link arm (Fig. 3): its data type, the shipped copy and the
table in use. The lookup rules are in :mod:`mvreach.sigma.lookup`, the fit that makes the table in
:mod:`mvreach.experiments.sigma_table_fit` (above the library: it runs reach).
"""

from __future__ import annotations

import functools
import json
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._checks import FloatArray, as_float_array, file_path

#: File name of the shipped table inside the package's ``data`` folder.
TABLE_FILE = "sigma_table.json"
_FORMAT = "mvreach.sigma_table"


_ARRAYS = ("q2_start", "heading", "sigma1", "sigma2", "path_area", "peak_time")


@dataclass(frozen=True, eq=False)
class SigmaTable:
    """Fitted variance scale factors of the two-link arm (Fig. 3).

    Attributes
    ----------
    q2_start : ndarray, shape (R,)
        Initial elbow angles q2(0) [rad], increasing.
    heading : ndarray, shape (H,)
        Joint-space headings theta = atan2(dq2, dq1) [rad] in [0, 2 pi), increasing.
    sigma1, sigma2 : ndarray, shape (R, H)
        Fitted sigma_1 (shoulder) and sigma_2 (elbow), dimensionless.
    path_area : ndarray, shape (R, H)
        J_traj [m^2] of the fitted motion.
    peak_time : ndarray, shape (R, H)
        Time of peak hand speed t_peak [s] of the fitted motion.
    metadata : dict
        The fit's settings (:class:`mvreach.experiments.sigma_table_fit.FitSettings`): link lengths, duration,
        weights, ...
    """

    q2_start: FloatArray
    heading: FloatArray
    sigma1: FloatArray
    sigma2: FloatArray
    path_area: FloatArray
    peak_time: FloatArray
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in _ARRAYS:  # read-only copies: the shipped table is shared (cached)
            array = np.array(getattr(self, name), dtype=float)
            array.flags.writeable = False
            object.__setattr__(self, name, array)
        q2, heading = self.q2_start, self.heading
        shape = (q2.size, heading.size)
        if q2.ndim != 1 or heading.ndim != 1 or any(getattr(self, n).shape != shape for n in _ARRAYS[2:]):
            raise ValueError(f"q2_start (R,) and heading (H,) must be 1-D and the other arrays (R, H) = {shape}")
        if np.any(np.diff(q2) <= 0.0) or np.any(np.diff(heading) <= 0.0) or q2.size == 0 or heading.size == 0:
            raise ValueError("q2_start and heading must be non-empty and strictly increasing")
        if heading[0] < 0.0 or heading[-1] >= 2.0 * np.pi:
            raise ValueError(f"heading must lie in [0, 2 pi) rad, got {heading[0]} .. {heading[-1]}")
        if np.any(self.sigma1 <= 0.0) or np.any(self.sigma2 <= 0.0):
            raise ValueError("sigma1 and sigma2 must be > 0")

    def to_json(self) -> str:
        """JSON text, one table row per line; floats are written by ``repr``, so they read back exactly."""

        def dump(value: FloatArray) -> str:
            if value.ndim == 1:
                return json.dumps(value.tolist())
            return "[\n  " + ",\n  ".join(json.dumps(row) for row in value.tolist()) + "\n ]"

        items = [f'"format": "{_FORMAT}"', '"version": 1', f'"metadata": {json.dumps(self.metadata, sort_keys=True)}']
        items += [f'"{name}": {dump(getattr(self, name))}' for name in _ARRAYS]
        return "{\n " + ",\n ".join(items) + "\n}\n"

    @classmethod
    def from_json(cls, text: str) -> SigmaTable:
        """Inverse of :meth:`to_json`; ``ValueError`` / ``TypeError`` if ``text`` holds no sigma table."""
        data = json.loads(text)
        if not isinstance(data, dict) or data.get("format") != _FORMAT:
            raise ValueError(f"not a sigma table: the JSON must have format {_FORMAT!r}")
        missing = [name for name in (*_ARRAYS, "metadata") if name not in data]
        if missing:
            raise ValueError(f"not a sigma table: the JSON has no {', '.join(missing)}")
        arrays = {name: as_float_array(name, data[name]) for name in _ARRAYS}  # numbers only, no NaN
        if not isinstance(data["metadata"], dict):
            raise ValueError(
                f"not a sigma table: metadata must be a JSON object, got {type(data['metadata']).__name__}"
            )
        return cls(**arrays, metadata=dict(data["metadata"]))

    def save(self, path: str | Path) -> None:
        """Write the table to ``path`` as JSON."""
        Path(path).write_text(self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> SigmaTable:
        """Read a table written by :meth:`save`."""
        return cls.from_json(Path(path).read_text())


@functools.lru_cache(maxsize=1)
def shipped_table() -> SigmaTable:
    """The table shipped with mvreach (``mvreach/data/sigma_table.json``), read once."""
    return SigmaTable.from_json(resources.files("mvreach").joinpath("data", TABLE_FILE).read_text())


_ACTIVE: list[SigmaTable] = []  # the table set by use_table(), if any


def use_table(table: SigmaTable | str | os.PathLike[str] | None) -> SigmaTable:
    """Make ``table`` (a SigmaTable or the path of a saved one) the default of :func:`planar`, :func:`spatial`
    and ``reach(sigma="auto")``; ``None`` restores the shipped table. Returns the table now in use.

    Raises ``TypeError`` for anything else than a SigmaTable, a path (``str`` / :class:`os.PathLike`) or None,
    ``FileNotFoundError`` for a missing file and ``ValueError`` for a folder, an unreadable file or one that
    holds no sigma table, each naming ``table``. On an error the table in use stays as it was.
    """
    chosen = None
    if isinstance(table, SigmaTable):
        chosen = table
    elif table is not None:
        chosen = _read_table(file_path("table", table))
    _ACTIVE.clear()
    if chosen is not None:
        _ACTIVE.append(chosen)
    return active_table()


def _read_table(path: Path) -> SigmaTable:
    """The table saved at ``path``; errors name the argument ``table`` and the path."""
    shown = repr(str(path)) if len(str(path)) <= 60 else repr(str(path)[:57] + "...")
    try:
        if path.is_dir():
            raise ValueError(f"table {shown} is a folder, not a sigma table file")
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"table {shown}: sigma table file not found") from None
    except UnicodeDecodeError:
        raise ValueError(f"table {shown}: not a sigma table (not UTF-8 text)") from None
    except OSError as error:  # a name too long, no permission, ...
        raise ValueError(f"table {shown} cannot be read: {error.strerror or error}") from None
    try:
        return SigmaTable.from_json(text)
    except (ValueError, TypeError, RecursionError) as error:  # bad JSON, no table, malformed arrays
        raise ValueError(f"table {shown}: {error}") from None


def active_table() -> SigmaTable:
    """The default table: the one set by :func:`use_table`, else :func:`shipped_table`."""
    return _ACTIVE[0] if _ACTIVE else shipped_table()
