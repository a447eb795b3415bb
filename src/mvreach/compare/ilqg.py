"""The older path of :mod:`mvreach.evaluation.ilqg`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.ilqg import *  # noqa: F403
from mvreach.evaluation.ilqg import __all__ as __all__
