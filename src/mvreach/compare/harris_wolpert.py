"""The older path of :mod:`mvreach.evaluation.harris_wolpert`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.harris_wolpert import (
    HarrisWolpertModel,
    MinimumVarianceReach,
    hand_covariances,
    minimum_variance_reach,
    simulate,
    state_covariances,
)

__all__ = [
    "HarrisWolpertModel",
    "MinimumVarianceReach",
    "hand_covariances",
    "minimum_variance_reach",
    "simulate",
    "state_covariances",
]
