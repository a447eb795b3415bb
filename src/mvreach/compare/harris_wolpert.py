"""The older path of :mod:`mvreach.evaluation.harris_wolpert`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.harris_wolpert import *  # noqa: F403
from mvreach.evaluation.harris_wolpert import __all__ as __all__
