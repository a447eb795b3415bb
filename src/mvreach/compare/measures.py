"""The older path of :mod:`mvreach.evaluation.scoring`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.scoring import (
    MEASURES,
    Measure,
    measure_trajectory,
    movement_window,
    score,
)

__all__ = ["MEASURES", "Measure", "measure_trajectory", "movement_window", "score"]
