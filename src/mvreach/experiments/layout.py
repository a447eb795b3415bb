"""The older path of :mod:`mvreach.evaluation.paper_layout`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.paper_layout import *  # noqa: F403
from mvreach.evaluation.paper_layout import __all__ as __all__
