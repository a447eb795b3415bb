"""The older path of :mod:`mvreach.evaluation.paper_layout` (the paper's planar workspace, section 4.1, which the
experiments and the comparison share): every name re-exported."""

from __future__ import annotations

from mvreach.evaluation.paper_layout import (
    ALTERNATIVE_TARGETS,
    DURATION,
    LINK_LENGTHS,
    MOVEMENTS,
    SETTLE,
    TARGETS,
    movement_postures,
    planar_arm,
    two_link_posture,
)

__all__ = [
    "ALTERNATIVE_TARGETS",
    "DURATION",
    "LINK_LENGTHS",
    "MOVEMENTS",
    "SETTLE",
    "TARGETS",
    "movement_postures",
    "planar_arm",
    "two_link_posture",
]
