"""The evaluation: models planned on the same movements and measured by the same code.

One :class:`Movement` type (a reach, optionally carrying its :class:`Recording`), one :class:`Model` protocol
(``plan(movement) -> Trajectory``), one measures registry (:mod:`mvreach.metrics.registry`), one set of models
(:func:`default_models`). Two commands run on it:

* ``mvreach compare`` (:func:`run_comparison`, :mod:`~mvreach.evaluation.model_comparison`): every model on the
  movement sets of :mod:`~mvreach.evaluation.movement_sets`, into ``compare.json`` and ``compare.md``;
* ``mvreach validate-human`` (:func:`run_validation`, :mod:`~mvreach.evaluation.validation`): mvreach's laws and
  presets and minimum jerk against the UE-ADL recordings (:mod:`mvreach.human`), into ``summary.json`` and
  ``report.md``.

Modules: :mod:`~mvreach.evaluation.movement` (the types), :mod:`~mvreach.evaluation.recorded` (a trial as a
movement), :mod:`~mvreach.evaluation.movement_sets`, :mod:`~mvreach.evaluation.paper_layout` (the paper's planar
workspace), :mod:`~mvreach.evaluation.mvreach_models`, :mod:`~mvreach.evaluation.reference_models` (minimum
jerk, Ruckig, the recorded human), :mod:`~mvreach.evaluation.two_link`, :mod:`~mvreach.evaluation.ilqg`,
:mod:`~mvreach.evaluation.harris_wolpert`, :mod:`~mvreach.evaluation.model_set`, :mod:`~mvreach.evaluation.scoring`
(one motion's measures), :mod:`~mvreach.evaluation.trial_measures` (one trial's), the comparison's
:mod:`~mvreach.evaluation.comparison_table` and :mod:`~mvreach.evaluation.comparison_report`, the validation's
:mod:`~mvreach.evaluation.calibration`, :mod:`~mvreach.evaluation.validation_summary` and
:mod:`~mvreach.evaluation.validation_report`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from mvreach.evaluation.movement import Model, Movement, Recording, Trajectory

if TYPE_CHECKING:
    from mvreach.evaluation.model_comparison import ComparisonResult, run_comparison
    from mvreach.evaluation.model_set import default_models
    from mvreach.evaluation.movement_sets import movement_sets
    from mvreach.evaluation.validation import run_validation

__all__ = [
    "ComparisonResult",
    "Model",
    "Movement",
    "Recording",
    "Trajectory",
    "default_models",
    "movement_sets",
    "run_comparison",
    "run_validation",
]

_LAZY = {
    "ComparisonResult": "mvreach.evaluation.model_comparison",
    "run_comparison": "mvreach.evaluation.model_comparison",
    "default_models": "mvreach.evaluation.model_set",
    "movement_sets": "mvreach.evaluation.movement_sets",
    "run_validation": "mvreach.evaluation.validation",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'mvreach.evaluation' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
