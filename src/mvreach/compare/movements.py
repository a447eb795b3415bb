"""The older path of :mod:`mvreach.evaluation.movement_sets`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.movement_sets import (
    CENTRE,
    CENTRE_OUT_DURATION,
    RADIUS,
    RecordedSet,
    centre_out,
    load_ue_adl,
    movement_sets,
    paper_planar,
    ue_adl,
)

__all__ = [
    "CENTRE",
    "CENTRE_OUT_DURATION",
    "RADIUS",
    "RecordedSet",
    "centre_out",
    "load_ue_adl",
    "movement_sets",
    "paper_planar",
    "ue_adl",
]
