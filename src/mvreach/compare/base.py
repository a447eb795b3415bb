"""The older path of :mod:`mvreach.evaluation.movement`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.movement import *  # noqa: F403
from mvreach.evaluation.movement import __all__ as __all__
