"""The older path of :mod:`mvreach.metrics.agreement` (the agreement of a model with a recording), with
``ERROR_METRICS`` of :mod:`mvreach.metrics.registry`: every name re-exported."""

from __future__ import annotations

from mvreach.metrics.agreement import (
    GRID_SIZE,
    path_rmse,
    peak_time,
    r_squared,
    refined_peak_time,
    resample,
    rigid_transform,
    rmse,
)
from mvreach.metrics.registry import ERROR_METRICS

__all__ = [
    "ERROR_METRICS",
    "GRID_SIZE",
    "path_rmse",
    "peak_time",
    "r_squared",
    "refined_peak_time",
    "resample",
    "rigid_transform",
    "rmse",
]
