"""Loader of UE-ADL: Vicon marker exports, the authors' joint angles and participants' lengths.

The dataset comes in two layouts, the compressed development copy (``participants.csv``, ``raw/``, ``angles/``,
``static/``) and the published one (a clone of MiaH-kin/UE_ADLdatabase: ``ADLinfo.xlsx`` and one folder per
participant); :mod:`mvreach.human.layouts` tells them apart and knows where each file is. This module reads the
files and assembles trials. Trials are discovered from the file names (nothing is hard-coded): a trial is a reach
(task F or A) with both a raw and an angle file. Every reader raises ``FileNotFoundError`` for a missing file
(naming it and the layout) and ``ValueError`` naming the file (and line / column) for malformed content.

How a :class:`Trial` is assembled
---------------------------------
* Postures: the last seven angle columns, in degrees, become the 7 joints of
  :class:`~mvreach.arms.human.HumanArm` in radians, in the same order (its conventions match this dataset).
  The angle file is already trimmed to the movement, so its first and last rows are the start and end
  postures and the recorded time is ``T = (N - 1) / rate`` (:attr:`Trial.recorded_time`).
* Alignment: the angle file has no frame numbers. Its Finger Velocity column is located in the raw recording
  by the lag of largest correlation with the low-passed raw fingertip speed (:func:`~mvreach.human.onset.align`;
  correlation median 0.99 on the development set); the raw samples of that window give the human hand path.
* Hand path: fingertip marker (``<S>FTP``) minus the centroid of the acromion cluster (``<S>SHO1..4``), in the
  lab axes (x right, y forward, z up: the HumanArm base frame), low-passed at 10 Hz, in metres.
* Arm size: upper arm and forearm from the participants sheet (``<S>UA``, ``<S>LA``, mm). Hand (wrist to fingertip)
  from the static trial: distance from the midpoint of the radial and ulnar styloids (``<S>SPR``, ``<S>SPU``) to
  the fingertip; if that file or those landmarks are missing, Winter's ratio 0.108 x height.
* Gaps (empty cells) inside a marker's recording are filled by linear interpolation in time; the count of
  filled samples in the trial window is kept in :attr:`Trial.filled_samples`.
"""

from __future__ import annotations

import functools
import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray
from mvreach.arms.human import WINTER_LENGTH_RATIOS, HumanArm
from mvreach.human.layouts import (
    PARTICIPANT_COLUMNS,
    Layout,
    Participant,
    TrialId,
    detect_layout,
    parse_trial_name,
    read_participants,
    read_participants_xlsx,
    read_text,
)
from mvreach.human.onset import (
    DEFAULT_THRESHOLD,
    MovementWindow,
    align,
    detect_movement,
    fill_gaps,
    lowpass,
    tangential_speed,
)

__all__ = [
    "ANGLE_COLUMNS",
    "MAX_RECORDED_ANGLE_DEG",
    "PARTICIPANT_COLUMNS",
    "RECORDED_LIMITS",
    "AngleData",
    "Dataset",
    "Layout",
    "MarkerData",
    "Participant",
    "Trial",
    "TrialId",
    "detect_layout",
    "discover_trials",
    "load_trial",
    "open_dataset",
    "parse_trial_name",
    "read_angles",
    "read_markers",
    "read_participants",
    "read_participants_xlsx",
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
    """One angle file of the dataset authors (100 Hz, trimmed to onset..offset).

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


@functools.lru_cache(maxsize=64)
def _cached_hand_length(path: str, mtime: float, side: str) -> float | None:
    return static_hand_length(path, side)


@dataclass(frozen=True)
class Trial:
    """One recorded reach, ready for comparison with models (the choices: see the module docstring).

    Attributes: ``id``, ``participant``, ``rate`` [Hz]; ``q`` (N, 7) the authors' angles [rad], HumanArm order,
    onset..offset; ``hand`` (N, 3) fingertip minus acromion-cluster centroid [m], lab axes, same samples; ``lag``
    the raw-file row of the angle file's first sample and ``alignment`` the correlation found there; ``window``
    the onset / offset detected on the raw fingertip speed (raw rows); ``upper_arm``, ``forearm``,
    ``hand_length`` [m] and ``hand_length_source`` (``"static"`` or ``"winter"``); ``filled_samples``, the
    gap-filled marker samples in the window.
    """

    id: TrialId
    participant: Participant
    rate: float
    q: FloatArray
    hand: FloatArray
    lag: int
    alignment: float
    window: MovementWindow
    upper_arm: float
    forearm: float
    hand_length: float
    hand_length_source: str
    filled_samples: int

    @property
    def recorded_time(self) -> float:
        """Recorded time T [s] of the angle file, ``(N - 1) / rate``: the models run t_f + T_s = T over it."""
        return float(self.q.shape[0] - 1) / self.rate

    @property
    def t(self) -> FloatArray:
        """Sample times [s] from onset, shape (N,)."""
        return np.arange(self.q.shape[0]) / self.rate

    def arm(self, limits: ArrayLike | None = RECORDED_LIMITS) -> HumanArm:
        """A HumanArm with this participant's segment lengths and side.

        ``limits`` (7, 2) [rad] default to +-180 deg (:data:`RECORDED_LIMITS`): the recorded angles are marker
        cluster rotations relative to the static pose and can leave the anatomical ranges of HumanArm's
        defaults; ``None`` gives those defaults.
        """
        side = "right" if self.id.side == "R" else "left"
        bounds = None if limits is None else np.asarray(limits, dtype=float)
        return HumanArm(self.upper_arm, self.forearm, self.hand_length, side=side, limits=bounds)  # type: ignore[arg-type]


def load_trial(
    root: str | Path,
    trial: TrialId | str,
    participants: dict[str, Participant],
    threshold: float = DEFAULT_THRESHOLD,
    layout: Layout | None = None,
) -> Trial:
    """Load one trial (raw markers, angles, lengths) and align the angle window with the raw recording.

    Parameters
    ----------
    root : path
        Dataset folder, in either layout.
    trial : TrialId or str
        The trial, e.g. ``"ADL001FR1"``.
    participants : dict
        From :meth:`Layout.read_participants` (participants.csv or ADLinfo.xlsx).
    threshold : float
        Onset / offset fraction of the peak fingertip speed for :attr:`Trial.window`.
    layout : Layout, optional
        The layout of ``root``; found with :func:`~mvreach.human.layouts.detect_layout` if not given.

    Raises
    ------
    FileNotFoundError
        The raw or angle file is missing (the message names it and the layout).
    ValueError
        No participant row for the trial, or malformed content.
    """
    layout = detect_layout(root) if layout is None else layout
    trial_id = parse_trial_name(trial) if isinstance(trial, str) else trial
    if trial_id.participant not in participants:
        raise ValueError(
            f"{layout.participants_file}: no row for participant {trial_id.participant!r} "
            f"(needed by trial {trial_id.name})"
        )
    person = participants[trial_id.participant]
    files = layout.files(trial_id)
    raw_path, angles_path, static_path = files.raw, files.angles, files.static
    for path in (angles_path, raw_path):
        if not path.is_file():
            raise layout.missing(path)
    angles = read_angles(angles_path)
    markers = read_markers(raw_path)
    side = trial_id.side
    fingertip, tip_gaps = fill_gaps(markers.marker(f"{side}FTP", raw_path))
    cluster = [name for name in markers.positions if re.fullmatch(f"{side}SHO\\d*", name)]
    shoulders = [fill_gaps(markers.positions[name]) for name in sorted(cluster)]
    shoulders = [(values, gaps) for values, gaps in shoulders if not np.isnan(values).all()]
    if np.isnan(fingertip).all() or not shoulders:
        raise ValueError(
            f"{raw_path}: needs the fingertip marker {side}FTP and the shoulder cluster {side}SHO*; "
            f"{'fingertip' if np.isnan(fingertip).all() else 'shoulder'} is missing or empty"
        )
    n = angles.arm.shape[0]
    if markers.frames.shape[0] < n:
        raise ValueError(f"{raw_path}: has {markers.frames.shape[0]} frames, fewer than the {n} rows of {angles_path}")
    fingertip = lowpass(fingertip, markers.rate)
    shoulder = lowpass(np.mean([values for values, _ in shoulders], axis=0), markers.rate)
    speed = tangential_speed(fingertip, markers.rate)
    lag, correlation = align(angles.finger_velocity, speed)
    window = slice(lag, lag + n)
    gaps = tip_gaps[window] | np.any([mask[window] for _, mask in shoulders], axis=0)
    length = None if static_path is None else _cached_hand_length(str(static_path), static_path.stat().st_mtime, side)
    source = "static" if length is not None else "winter"
    hand_length = length if length is not None else WINTER_LENGTH_RATIOS[2] * person.height
    return Trial(
        trial_id,
        person,
        markers.rate,
        np.radians(angles.arm),
        (fingertip - shoulder)[window],
        lag,
        correlation,
        detect_movement(speed, threshold),
        person.upper_arm[side],
        person.forearm[side],
        hand_length,
        source,
        int(gaps.sum()),
    )


@dataclass(frozen=True)
class Dataset:
    """A dataset folder: its participants and the trials found in it (see :func:`open_dataset`)."""

    root: Path
    participants: dict[str, Participant]
    trials: tuple[TrialId, ...]
    notes: tuple[str, ...]
    #: Participants whose sheet row was malformed and skipped: ``{id: message with file and line}``.
    skipped_participants: dict[str, str] = field(default_factory=dict)
    #: The layout the folder was read as (found from ``root`` if not given).
    layout: Layout | None = None

    def load(self, trial: TrialId | str) -> Trial:
        """Load one trial (:func:`load_trial`); ValueError for a participant whose row was skipped."""
        trial_id = parse_trial_name(trial) if isinstance(trial, str) else trial
        reason = self.skipped_participants.get(trial_id.participant)
        if reason is not None and trial_id.participant not in self.participants:
            raise ValueError(f"participant {trial_id.participant!r} has no usable row ({reason})")
        return load_trial(self.root, trial_id, self.participants, layout=self.layout)


def discover_trials(root: str | Path) -> tuple[list[TrialId], list[str]]:
    """Trials with both a raw and an angle file under ``root`` (either layout), sorted by name, and notes on
    the files left out (:meth:`~mvreach.human.layouts.Layout.discover`)."""
    return detect_layout(root).discover()


def open_dataset(root: str | Path) -> Dataset:
    """Read the participants sheet and discover the trials of a dataset folder (nothing is loaded yet).

    Parameters
    ----------
    root : path
        A folder in the compressed layout (participants.csv, raw/, angles/, static/) or the published one (a
        clone of https://github.com/MiaH-kin/UE_ADLdatabase: ADLinfo.xlsx and one folder per participant); the
        layout is told from what is on disk (:func:`~mvreach.human.layouts.detect_layout`).

    Returns
    -------
    Dataset
        Participants, trial names, notes on what was left out, and the layout.

    Raises
    ------
    FileNotFoundError
        ``root``, its participants sheet or (compressed) ``raw/`` or ``angles/`` is missing; the message names
        the missing file and the layout the folder was read as.
    MissingExtraError
        Published layout without openpyxl (``pip install 'mvreach[human]'``); a ``ModuleNotFoundError``.
    ValueError
        No trials, or a participants sheet without the needed columns or usable rows.

    Notes
    -----
    A malformed participant row is skipped, not fatal: its message (file, line or row, column) opens
    :attr:`Dataset.notes` and loading that participant's trials raises ``ValueError`` repeating it.
    """
    layout = detect_layout(root)
    skipped: dict[str, str] = {}
    participants = layout.read_participants(skipped=skipped)
    trials, notes = layout.discover()
    if not trials:
        raise ValueError(f"{layout.describe()}: no trials found (each needs a raw and an angle file)")
    rows = [f"{message}; participant row skipped" for message in skipped.values()]
    return Dataset(layout.root, participants, tuple(trials), (*rows, *notes), skipped, layout)
