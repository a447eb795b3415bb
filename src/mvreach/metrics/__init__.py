"""Measures of how human-like a motion is, and the one registry of measures that the evaluation shares.

* :mod:`~mvreach.metrics.paths`: path straightness, speed profile shape, jerk and Fitts' law of a hand path;
* :mod:`~mvreach.metrics.agreement`: a model against a recording on normalised time (resampling, RMSE,
  rigid registration, R^2, peak time);
* :mod:`~mvreach.metrics.registry`: every measure by name, with its unit, sense and function
  (``mvreach compare``, ``mvreach validate-human`` and the preset fit read it).

All path measures take the hand path as an array of shape (N, d), d = 2 or 3, sampled densely enough that
straight segments between samples are a good approximation (1 kHz sampling is far more than enough).
"""

from __future__ import annotations

from mvreach.metrics.paths import (
    FittsFit,
    PathMetrics,
    batch_path_metrics,
    fitts_fit,
    integrated_squared_jerk,
    max_deviation_ratio,
    path_area,
    path_metrics,
    peak_fraction,
    peak_time_ratio,
    peak_to_mean_speed,
    point_speed,
    speed,
)
from mvreach.metrics.registry import AGREEMENT_MEASURES, MOTION_MEASURES, Measure, score

__all__ = [
    "AGREEMENT_MEASURES",
    "MOTION_MEASURES",
    "FittsFit",
    "Measure",
    "PathMetrics",
    "batch_path_metrics",
    "fitts_fit",
    "integrated_squared_jerk",
    "max_deviation_ratio",
    "path_area",
    "path_metrics",
    "peak_fraction",
    "peak_time_ratio",
    "peak_to_mean_speed",
    "point_speed",
    "score",
    "speed",
]
