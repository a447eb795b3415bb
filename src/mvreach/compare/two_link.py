"""The older path of :mod:`mvreach.evaluation.two_link`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.two_link import (
    LI_TODOROV,
    TwoLinkArm,
)

__all__ = ["LI_TODOROV", "TwoLinkArm"]
