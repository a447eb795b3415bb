"""The older path of :mod:`mvreach.evaluation.movement_sets`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.movement_sets import *  # noqa: F403
from mvreach.evaluation.movement_sets import __all__ as __all__
