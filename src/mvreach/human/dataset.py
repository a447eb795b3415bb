"""The older path of :mod:`mvreach.human.recordings` and :mod:`mvreach.human.readers` (UE-ADL data are
"recordings"; "dataset" is :mod:`mvreach.dataset`): every name re-exported."""

from __future__ import annotations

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
from mvreach.human.recordings import (
    Dataset,
    Recordings,
    Trial,
    discover_trials,
    load_trial,
    open_dataset,
    open_recordings,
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
