"""The older path of :mod:`mvreach.evaluation.model_comparison`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.model_comparison import (
    HUMAN_ROW,
    HUMAN_TARGETED,
    MVREACH_PREFIX,
    ComparisonResult,
    Loss,
    Row,
    judged_measures,
    losses,
    medians,
    run_comparison,
    write_markdown,
)

__all__ = [
    "HUMAN_ROW",
    "HUMAN_TARGETED",
    "MVREACH_PREFIX",
    "ComparisonResult",
    "Loss",
    "Row",
    "judged_measures",
    "losses",
    "medians",
    "run_comparison",
    "write_markdown",
]
