"""The older path of the model comparison, now in :mod:`mvreach.evaluation` (``mvreach compare --out DIR``).

``mr.compare`` keeps its names: :func:`run_comparison` (writes ``compare.json``, ``compare.md`` and the figures),
:class:`Movement`, :class:`Trajectory`, :class:`Model`, :func:`default_models`, :func:`movement_sets` and
:class:`ComparisonResult`, each re-exported from :mod:`mvreach.evaluation`; so do its modules' old paths
(``mvreach.compare.base``, ``.baselines``, ``.movements``, ``.measures``, ``.run``, ``.two_link``, ``.ilqg``,
``.harris_wolpert``).
"""

from __future__ import annotations

from mvreach.evaluation.model_comparison import ComparisonResult, run_comparison
from mvreach.evaluation.model_set import default_models
from mvreach.evaluation.movement import Model, Movement, Trajectory
from mvreach.evaluation.movement_sets import movement_sets

__all__ = ["ComparisonResult", "Model", "Movement", "Trajectory", "default_models", "movement_sets", "run_comparison"]
