"""The older path of :mod:`mvreach.human.minimum_jerk`: its public names, re-exported."""

from __future__ import annotations

from mvreach.human.minimum_jerk import *  # noqa: F403
from mvreach.human.minimum_jerk import __all__ as __all__
