"""The older path of :mod:`mvreach.evaluation.two_link`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.two_link import *  # noqa: F403
from mvreach.evaluation.two_link import __all__ as __all__
