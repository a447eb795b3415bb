"""The motions of a shard as :class:`~mvreach.planning.problem.ReachProblem` values and their samples (what
:func:`mvreach.reach` returns for the same arguments): one batch per distinct duration. A shard
(:mod:`mvreach.dataset.shards`) and the spec's probe motions (:mod:`mvreach.dataset.probe`) plan them here."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from mvreach.arms.protocols import Arm
from mvreach.core.motion import Motion
from mvreach.dataset.spec_types import DatasetSpec
from mvreach.planning.problem import ReachProblem

__all__ = ["motion_problem", "plan_motions"]


def motion_problem(
    spec: DatasetSpec, arm: Arm, drawn: dict[str, Any], rows: np.ndarray, duration: float
) -> ReachProblem:
    """The :class:`~mvreach.planning.problem.ReachProblem` of the motions ``rows`` of the drawn parameters
    (``start``, ``goal`` (B, n) [rad], ``sigma``), all of movement time ``duration`` [s]: the spec's arm, rate,
    dtype, preset, settling time, lag and weights (None: reach's defaults, or the preset's)."""
    sigma = drawn["sigma"]
    return ReachProblem.resolve(
        drawn["start"][rows],
        drawn["goal"][rows],
        duration,
        sigma=sigma if sigma is None or isinstance(sigma, str) else sigma[rows],
        weights=spec.weights,
        arm=arm,
        settle=spec.settle,
        lag=spec.lag,
        rate=spec.rate,
        preset=spec.preset,
        dtype=spec.dtype,
    )


def plan_motions(spec: DatasetSpec, arm: Arm, drawn: dict[str, Any]) -> list[tuple[np.ndarray, Motion]]:
    """(rows, batch Motion) per distinct duration: motions of one duration are planned as one batch, the
    sample of its :func:`motion_problem`."""
    groups, group_of = np.unique(drawn["duration"], return_inverse=True)
    planned = []
    for index, duration in enumerate(groups):
        rows = np.flatnonzero(group_of == index)
        with warnings.catch_warnings():  # joint limits left on the way, sigma-table ranges: kept as planned
            warnings.simplefilter("ignore")
            planned.append((rows, motion_problem(spec, arm, drawn, rows, float(duration)).sample()))
    return planned
