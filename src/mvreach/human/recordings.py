"""The UE-ADL recordings: a folder of them (:func:`open_recordings`) and one trial (:class:`Trial`, :func:`load_trial`).

The recordings come in two layouts, the compressed development copy (``participants.csv``, ``raw/``, ``angles/``,
``static/``) and the published one (a clone of MiaH-kin/UE_ADLdatabase: ``ADLinfo.xlsx`` and one folder per
participant); :mod:`mvreach.human.layouts` tells them apart and knows where each file is,
:mod:`mvreach.human.readers` reads the files, and this module assembles trials. Trials are discovered from the file
names (nothing is hard-coded): a trial is a reach (task F or A) with both a raw and an angle file. Every reader
raises ``FileNotFoundError`` for a missing file (naming it and the layout) and ``ValueError`` naming the file (and
line / column) for malformed content.

How a :class:`Trial` is assembled
---------------------------------
* Postures: the last seven angle columns, in degrees, become the 7 joints of
  :class:`~mvreach.arms.human.HumanArm` in radians, in the same order (its conventions match these recordings).
  The angle file is already trimmed to the movement, so its first and last rows are the start and end
  postures and the recorded time is ``T = (N - 1) / rate`` (:attr:`Trial.recorded_time`).
* Alignment: the angle file has no frame numbers. Its Finger Velocity column is located in the raw recording
  by the row offset of largest correlation with the low-passed raw fingertip speed (:func:`~mvreach.human.onset.align`;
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
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray
from mvreach._warn import warn
from mvreach.arms.human import WINTER_LENGTH_RATIOS, HumanArm
from mvreach.arms.protocols import Arm
from mvreach.human.layouts import (
    PARTICIPANT_COLUMNS,
    Layout,
    Participant,
    TrialId,
    detect_layout,
    parse_trial_name,
    read_participants,
    read_participants_xlsx,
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
from mvreach.human.readers import (
    ANGLE_COLUMNS,
    MAX_RECORDED_ANGLE_DEG,
    RECORDED_LIMITS,
    AngleData,
    MarkerData,
    read_angles,
    read_markers,
    static_hand_length,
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
    "Recording",
    "Recordings",
    "Trial",
    "TrialId",
    "detect_layout",
    "discover_trials",
    "load_trial",
    "open_dataset",
    "open_recordings",
    "parse_trial_name",
    "read_angles",
    "read_markers",
    "read_participants",
    "read_participants_xlsx",
    "static_hand_length",
]


@functools.lru_cache(maxsize=64)
def _cached_hand_length(path: str, mtime: float, side: str) -> float | None:
    return static_hand_length(path, side)


@dataclass(frozen=True)
class Recording:
    """A recorded human motion (a UE-ADL trial's :attr:`Trial.recording`): the one definition of its hand paths.

    The hand path of the recorded angles on the movement's arm is :meth:`kinematic_hand`: it is measured as
    every model's hand is (forward kinematics of joint angles), and it is the ``human_recorded`` row of
    ``mvreach compare`` (:mod:`mvreach.evaluation`); the validation measures against both
    (``hand_path_rmse_mm``: the marker path, ``hand_path_rmse_fk_mm``: the kinematic one).

    Attributes
    ----------
    t : FloatArray, shape (N,)
        Sample times [s] from the first sample.
    q : FloatArray, shape (N, n)
        The recorded joint angles [rad].
    hand : FloatArray, shape (N, 3) or None
        The recorded hand path [m]: the fingertip marker relative to the acromion cluster, lab axes
        (see the module docstring), where the recording has one.
    rate : float or None
        The sampling rate [Hz] of ``t``.
    """

    t: FloatArray
    q: FloatArray
    hand: FloatArray | None = None
    rate: float | None = None

    def kinematic_hand(self, arm: Arm) -> FloatArray:
        """Hand positions (N, d) [m] of the recorded angles on ``arm``, by its forward kinematics."""
        return np.asarray(arm.fk(self.q), dtype=float)


@dataclass(frozen=True)
class Trial:
    """One recorded reach, ready for comparison with models (the choices: see the module docstring).

    Attributes: ``id``, ``participant``, ``rate`` [Hz]; ``q`` (N, 7) the authors' angles [rad], HumanArm order,
    onset..offset; ``hand`` (N, 3) fingertip minus acromion-cluster centroid [m], lab axes, same samples; ``lag_rows``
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
    lag_rows: int
    alignment: float
    window: MovementWindow
    upper_arm: float
    forearm: float
    hand_length: float
    hand_length_source: str
    filled_samples: int

    @property
    def lag(self) -> int:
        """Deprecated name of :attr:`lag_rows` (a row offset, not the smooth-onset lag in seconds)."""
        warn("Trial.lag is deprecated: use Trial.lag_rows (a row offset)", DeprecationWarning)
        return self.lag_rows

    @property
    def recorded_time(self) -> float:
        """Recorded time T [s] of the angle file, ``(N - 1) / rate``: the models run t_f + T_s = T over it."""
        return float(self.q.shape[0] - 1) / self.rate

    @property
    def t(self) -> FloatArray:
        """Sample times [s] from onset, shape (N,)."""
        return np.arange(self.q.shape[0]) / self.rate

    @property
    def recording(self) -> Recording:
        """The trial as a :class:`Recording`: its times, angles, hand path and rate."""
        return Recording(self.t, np.asarray(self.q, dtype=float), self.hand, self.rate)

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
        The recordings' folder, in either layout.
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
    lag_rows, correlation = align(angles.finger_velocity, speed)
    window = slice(lag_rows, lag_rows + n)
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
        lag_rows,
        correlation,
        detect_movement(speed, threshold),
        person.upper_arm[side],
        person.forearm[side],
        hand_length,
        source,
        int(gaps.sum()),
    )


@dataclass(frozen=True)
class Recordings:
    """A folder of UE-ADL recordings: its participants and the trials found in it (see :func:`open_recordings`)."""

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


def open_recordings(root: str | Path) -> Recordings:
    """Read the participants sheet and discover the trials of a folder of recordings (nothing is loaded yet).

    Parameters
    ----------
    root : path
        A folder in the compressed layout (participants.csv, raw/, angles/, static/) or the published one (a
        clone of https://github.com/MiaH-kin/UE_ADLdatabase: ADLinfo.xlsx and one folder per participant); the
        layout is told from what is on disk (:func:`~mvreach.human.layouts.detect_layout`).

    Returns
    -------
    Recordings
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
    :attr:`Recordings.notes` and loading that participant's trials raises ``ValueError`` repeating it.
    """
    layout = detect_layout(root)
    skipped: dict[str, str] = {}
    participants = layout.read_participants(skipped=skipped)
    trials, notes = layout.discover()
    if not trials:
        raise ValueError(f"{layout.describe()}: no trials found (each needs a raw and an angle file)")
    rows = [f"{message}; participant row skipped" for message in skipped.values()]
    return Recordings(layout.root, participants, tuple(trials), (*rows, *notes), skipped, layout)


#: The older names of :class:`Recordings` and :func:`open_recordings` ("dataset" is :mod:`mvreach.dataset`).
Dataset = Recordings
open_dataset = open_recordings
