"""The older path of :mod:`mvreach.evaluation.validation` (the validation moved to :mod:`mvreach.evaluation`).

Its names are looked up there on first use, so that :mod:`mvreach.human` (UE-ADL recordings, onset detection
and the preset fit) imports nothing of the evaluation, which is built on it.
"""

from __future__ import annotations

import importlib
from typing import Any

_MOVED_TO = "mvreach.evaluation.validation"


def __getattr__(name: str) -> Any:
    try:
        return getattr(importlib.import_module(_MOVED_TO), name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r} (see {_MOVED_TO})") from None
