"""The older path of :mod:`mvreach.evaluation.ilqg`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.ilqg import (
    IlqgCost,
    IlqgModel,
    IlqgResult,
    cost,
    cost_gradient,
    expected_cost,
    solve_ilqg,
)

__all__ = ["IlqgCost", "IlqgModel", "IlqgResult", "cost", "cost_gradient", "expected_cost", "solve_ilqg"]
