"""The older path of :mod:`mvreach.evaluation.scoring`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.scoring import *  # noqa: F403
from mvreach.evaluation.scoring import __all__ as __all__
