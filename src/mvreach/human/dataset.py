"""The older path of :mod:`mvreach.human.recordings`: its public names, re-exported."""

from __future__ import annotations

from mvreach.human.recordings import *  # noqa: F403
from mvreach.human.recordings import __all__ as __all__
