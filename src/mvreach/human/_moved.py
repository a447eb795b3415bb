"""The old paths of the validation's modules in :mod:`mvreach.human` (``compare``, ``models``, ``validate``,
``results``, ``report``, ``calibration``), which moved to :mod:`mvreach.evaluation`: each forwards its names.

The names are looked up on first use (:func:`forward`), so that :mod:`mvreach.human` (UE-ADL recordings, onset
detection and the preset fit) imports nothing of the evaluation, which is built on it.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

__all__ = ["forward"]


def forward(module: str) -> Callable[[str], Any]:
    """A module ``__getattr__`` that finds every name in ``module`` (imported on the first look-up)."""

    def __getattr__(name: str) -> Any:
        try:
            return getattr(importlib.import_module(module), name)
        except AttributeError:
            raise AttributeError(f"{module!r} (the new home of this old path) has no attribute {name!r}") from None

    return __getattr__
