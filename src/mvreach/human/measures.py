"""The older path of :mod:`mvreach.metrics.agreement` (and of ``ERROR_METRICS``, now in
:mod:`mvreach.metrics.registry`): its public names, re-exported."""

from __future__ import annotations

from mvreach.metrics.agreement import *  # noqa: F403
from mvreach.metrics.agreement import __all__ as _moved
from mvreach.metrics.registry import ERROR_METRICS

__all__ = ["ERROR_METRICS", *_moved]
