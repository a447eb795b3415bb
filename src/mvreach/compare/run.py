"""The older path of :mod:`mvreach.evaluation.model_comparison`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.model_comparison import *  # noqa: F403
from mvreach.evaluation.model_comparison import __all__ as __all__
