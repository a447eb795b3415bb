"""The older path of :mod:`mvreach.human.minimum_jerk` (the minimum-jerk motions); the models built on them are
:mod:`mvreach.evaluation.reference_models`."""

from __future__ import annotations

from mvreach.human.minimum_jerk import (
    MinimumJerkMotion,
    minimum_jerk_fraction,
    minimum_jerk_hand,
    minimum_jerk_joint,
)

__all__ = ["MinimumJerkMotion", "minimum_jerk_fraction", "minimum_jerk_hand", "minimum_jerk_joint"]
