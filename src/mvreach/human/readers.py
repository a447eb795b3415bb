"""Readers of the UE-ADL files: Vicon marker exports (:func:`read_markers`), the authors' angle files
(:func:`read_angles`) and the hand length of a static trial (:func:`static_hand_length`).

Every reader raises ``ValueError`` naming the file (and line / column) for malformed content; a file is read
plain or ``.xz`` compressed (:func:`~mvreach.human.layouts.read_text`). :mod:`mvreach.human.recordings` assembles
trials from what they read.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mvreach._checks import FloatArray
from mvreach.human.layouts import read_text

__all__ = [
    "ANGLE_COLUMNS",
    "MAX_RECORDED_ANGLE_DEG",
    "RECORDED_LIMITS",
    "AngleData",
    "MarkerData",
    "read_angles",
    "read_markers",
    "static_hand_length",
]

#: Columns of an angle file, in order; the last seven are the arm joints in HumanArm order.
ANGLE_COLUMNS: tuple[str, ...] = (
    "Finger Velocity",
    "Scap_X",
    "Scap_Y",
    "Scap_Z",
    "Shoulder horiz abd-adduction",
    "Shoulder flexion-extension",
    "Shoulder internal-external rotation",
    "elbow flexion-extension",
    "forearm pronation-supination",
    "wrist flexion-extension",
    "wrist radial-ulnar deviation",
)
#: Largest magnitude [deg] of a recorded angle (scapula and arm columns) that the loader accepts; a file with a
#: larger one is refused (:func:`read_angles`). Evidence: no joint of the human arm turns more than 180 deg from
#: its neutral posture (the largest normative ranges, shoulder flexion and abduction, are 0-180 deg; elbow
#: flexion 0-150, forearm pronation / supination 0-80 each, wrist 0-80), the authors' angles are rotations
#: relative to a near-neutral static pose, and a Cardan decomposition gives angles in (-180, 180]; the 160
#: trials of the development set stay within 89.2 deg (elbow flexion). Beyond it a value is a corrupt cell
#: (a 1e308 deg angle made compare's human peak / mean speed 16.7 instead of 2.35), not a posture.
MAX_RECORDED_ANGLE_DEG = 180.0
#: Joint limits [rad] of the arms built for recorded trials (see :meth:`Trial.arm`): +-MAX_RECORDED_ANGLE_DEG,
#: so that every accepted posture lies within them.
RECORDED_LIMITS: tuple[tuple[float, float], ...] = (
    (-np.radians(MAX_RECORDED_ANGLE_DEG), np.radians(MAX_RECORDED_ANGLE_DEG)),
) * 7
_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


def _trim(line: str, n_columns: int) -> str:
    """Drop surplus trailing commas (Vicon ends some lines with one), keeping empty cells that are data."""
    surplus = line.count(",") - (n_columns - 1)
    return line[:-surplus] if surplus > 0 and line.endswith("," * surplus) else line


def _parse_table(path: Path, lines: list[str], first_line: int, n_columns: int, allow_empty: bool) -> FloatArray:
    """Numeric rows (comma separated) -> (rows, n_columns); empty cells -> NaN if ``allow_empty``."""
    rows = [_trim(line, n_columns) for line in lines if line.strip()]
    if not rows:
        raise ValueError(f"{path}: no data rows after the header (line {first_line} onwards)")
    try:
        if any(row.count(",") != n_columns - 1 for row in rows):
            raise ValueError("ragged")
        body = "\n".join(rows)
        if allow_empty:  # empty cells -> nan (two passes catch runs of empty cells)
            body = f"\n{body}\n".replace(",,", ",nan,").replace(",,", ",nan,")
            body = body.replace("\n,", "\nnan,").replace(",\n", ",nan\n")
        data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2, dtype=float)
        if not allow_empty and not np.isfinite(data).all():
            raise ValueError("not finite")
        return data
    except ValueError:
        pass
    for number, line in ((k, line) for k, line in enumerate(lines, start=first_line) if line.strip()):
        cells = _trim(line, n_columns).split(",")  # locate the offending cell for the message
        if len(cells) != n_columns:
            raise ValueError(f"{path}: line {number} has {len(cells)} cells, expected {n_columns}")
        for column, cell in enumerate(cells, start=1):
            where = f"{path}: line {number}, column {column}"
            if not cell.strip():
                if allow_empty:
                    continue
                raise ValueError(f"{where} is empty")
            try:
                value = float(cell)
            except ValueError:
                raise ValueError(f"{where}: {cell!r} is not a number") from None
            if not np.isfinite(value) and not allow_empty:
                raise ValueError(f"{where} is {cell!r}, not a finite number")
    raise ValueError(f"{path}: data rows could not be parsed")  # pragma: no cover


@dataclass(frozen=True)
class MarkerData:
    """One Vicon trajectories export.

    Attributes
    ----------
    rate : float
        Sampling rate [Hz].
    frames : ndarray of int, shape (F,)
        Vicon frame numbers (consecutive).
    positions : dict of str to ndarray, shape (F, 3)
        Marker positions [m] in the lab frame, keyed by marker name without the subject prefix
        (``"RFTP"``); NaN where the marker was not seen.
    """

    rate: float
    frames: np.ndarray
    positions: dict[str, FloatArray] = field(repr=False)

    def marker(self, name: str, path: Path | str = "") -> FloatArray:
        """Positions (F, 3) [m] of ``name``, or ValueError if the file has no such marker."""
        if name not in self.positions:
            raise ValueError(f"{path}: marker {name!r} is not in the file (has {', '.join(self.positions)})")
        return self.positions[name]


def read_markers(path: str | Path) -> MarkerData:
    """Read a Vicon Nexus "Trajectories" CSV export (plain or ``.xz``).

    Lines: 1 ``Trajectories``, 2 the rate [Hz], 3 marker names (``Subject:NAME``, one per x-y-z triplet), 4
    ``Frame, Sub Frame, X, Y, Z, ...``, 5 units (mm, cm or m), then one row per frame; empty cell = gap.
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    if len(lines) < 6:
        raise ValueError(
            f"{path}: truncated header: a Vicon export has 5 header lines and data rows, "
            f"the file has {len(lines)} lines"
        )
    if lines[0].strip().strip(",") != "Trajectories":
        raise ValueError(
            f"{path}: line 1 must be 'Trajectories' (Vicon Nexus trajectories export), got {lines[0][:40]!r}"
        )
    try:
        rate = float(lines[1].split(",")[0])
    except ValueError:
        raise ValueError(f"{path}: line 2 must be the sampling rate in Hz, got {lines[1][:40]!r}") from None
    if not np.isfinite(rate) or rate <= 0.0:
        raise ValueError(f"{path}: line 2: sampling rate must be > 0 Hz, got {rate}")
    names = lines[2].split(",")
    axes = lines[3].split(",")
    units = lines[4].split(",")
    starts = [i for i, name in enumerate(names) if name.strip()]
    if not starts or starts[0] < 2 or any(b - a != 3 for a, b in zip(starts, starts[1:], strict=False)):
        raise ValueError(f"{path}: line 3 must name one marker per x-y-z column triplet after Frame, Sub Frame")
    if [cell.strip() for cell in axes[:2]] != ["Frame", "Sub Frame"]:
        raise ValueError(f"{path}: line 4 must start with 'Frame,Sub Frame', got {lines[3][:40]!r}")
    n_columns = starts[-1] + 3
    scale = {}
    for start in starts:
        name = names[start].strip()
        if [cell.strip().upper() for cell in axes[start : start + 3]] != ["X", "Y", "Z"]:
            raise ValueError(f"{path}: line 4: marker {name} must have columns X, Y, Z")
        unit = {cell.strip() for cell in units[start : start + 3]}
        if len(unit) != 1 or not unit <= set(_UNITS):
            raise ValueError(f"{path}: line 5: units of marker {name} must be one of mm, cm, m; got {sorted(unit)}")
        scale[name.split(":")[-1]] = (start, _UNITS[unit.pop()])
    data = _parse_table(path, lines[5:], 6, n_columns, allow_empty=True)
    if np.isnan(data[:, 0]).any():
        raise ValueError(f"{path}: the Frame column has empty cells")
    frames = data[:, 0].astype(int)
    if np.any(np.diff(frames) != 1):
        raise ValueError(f"{path}: Frame numbers must be consecutive (no dropped frames)")
    positions = {name: data[:, start : start + 3] * factor for name, (start, factor) in scale.items()}
    return MarkerData(rate, frames, positions)


@dataclass(frozen=True)
class AngleData:
    """One angle file of the recordings' authors (100 Hz, trimmed to onset..offset).

    ``finger_velocity`` (N,): their fingertip speed (their unit; only its shape is used, to align with the raw
    file); ``scapula`` (N, 3): Scap_X, Scap_Y, Scap_Z [deg]; ``arm`` (N, 7): the arm angles [deg], HumanArm order.
    """

    finger_velocity: FloatArray
    scapula: FloatArray
    arm: FloatArray


def _normalise(name: str) -> str:
    return " ".join(name.strip().lower().split())


def read_angles(path: str | Path) -> AngleData:
    """Read an angle file: a header with :data:`ANGLE_COLUMNS`, then at least 3 rows of numbers [deg], every
    angle within +-:data:`MAX_RECORDED_ANGLE_DEG` (``ValueError`` naming the file, line and column otherwise).

    Some files of the published repository's history have no header: a first line of
    ``len(ANGLE_COLUMNS)`` numbers is read as data in the order of :data:`ANGLE_COLUMNS`.
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    if not lines or not lines[0].strip():
        raise ValueError(f"{path}: empty file or missing header line")
    header = [_normalise(cell) for cell in lines[0].split(",")]
    if len(header) == len(ANGLE_COLUMNS) and all(_is_number(cell) for cell in header):
        header, first = [_normalise(column) for column in ANGLE_COLUMNS], 0
    else:
        first = 1
    for column in ANGLE_COLUMNS:
        if _normalise(column) not in header:
            raise ValueError(f"{path}: missing column {column!r} in the header")
    if len(header) != len(ANGLE_COLUMNS):
        raise ValueError(f"{path}: header has {len(header)} columns, expected {len(ANGLE_COLUMNS)}")
    data = _parse_table(path, lines[first:], first + 1, len(ANGLE_COLUMNS), allow_empty=False)
    if data.shape[0] < 3:
        raise ValueError(f"{path}: needs at least 3 rows of angles, got {data.shape[0]}")
    order = [header.index(_normalise(column)) for column in ANGLE_COLUMNS]
    data = data[:, order]
    _check_angle_range(path, data, order, [k for k, line in enumerate(lines[first:], start=first + 1) if line.strip()])
    return AngleData(data[:, 0], data[:, 1:4], data[:, 4:])


def _check_angle_range(path: Path, data: FloatArray, order: list[int], line_numbers: list[int]) -> None:
    """ValueError naming the file, line and column of the first angle (columns 1.. of ``data``, in
    :data:`ANGLE_COLUMNS` order; ``order`` maps them to the file's columns) beyond :data:`MAX_RECORDED_ANGLE_DEG`."""
    beyond = np.abs(data[:, 1:]) > MAX_RECORDED_ANGLE_DEG
    if not beyond.any():
        return
    row, column = (int(k) for k in np.argwhere(beyond)[0])
    raise ValueError(
        f"{path}: line {line_numbers[row]}, column {order[column + 1] + 1} ({ANGLE_COLUMNS[column + 1]}): "
        f"{data[row, column + 1]:g} deg is not a human joint angle; accepted |angle| <= {MAX_RECORDED_ANGLE_DEG:g} "
        "deg (no arm joint turns further from its neutral posture)"
    )


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def static_hand_length(path: str | Path, side: str) -> float | None:
    """Wrist (styloid midpoint) to fingertip distance [m] in a static trial, or None if not measurable."""
    try:
        static = read_markers(path)
        points = [np.nanmean(static.marker(f"{side}{name}", path), axis=0) for name in ("SPR", "SPU", "FTP")]
    except (FileNotFoundError, ValueError):
        return None
    if any(not np.all(np.isfinite(point)) for point in points):
        return None
    return float(np.linalg.norm(points[2] - 0.5 * (points[0] + points[1])))
