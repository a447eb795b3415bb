"""The older path of the comparison's models: :mod:`mvreach.evaluation.mvreach_models`,
:mod:`mvreach.evaluation.reference_models` and :mod:`mvreach.evaluation.model_set`, re-exported."""

from __future__ import annotations

from mvreach.evaluation.model_set import default_models
from mvreach.evaluation.movement import DEFAULT_RATE as RATE
from mvreach.evaluation.mvreach_models import MvreachModel
from mvreach.evaluation.reference_models import (
    MinimumJerkHandModel,
    MinimumJerkJointModel,
    RecordedHumanModel,
    RuckigModel,
)

__all__ = [
    "RATE",
    "MinimumJerkHandModel",
    "MinimumJerkJointModel",
    "MvreachModel",
    "RecordedHumanModel",
    "RuckigModel",
    "default_models",
]
