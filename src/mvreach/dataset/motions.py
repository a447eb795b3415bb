"""The motions of a shard as :class:`~mvreach.planning.problem.ReachProblem` values and their samples (what
:func:`mvreach.reach` returns for the same arguments): one batch per distinct duration, or, planned within
limits without a duration, one problem per motion. A shard (:mod:`mvreach.dataset.shards`) and the spec's probe
motions (:mod:`mvreach.dataset.probe`) plan them here.

Why one per motion: ``reach(duration=None, max_...=...)`` of a batch stretches the whole batch by one factor,
the largest its motions need, so a motion would depend on the others drawn into its batch (and its shard's
size). Planned alone, each motion is ``mr.reach(start, goal, None, ...)`` of its own draw, bit for bit."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from mvreach.arms.protocols import Arm
from mvreach.core.motion import Motion
from mvreach.dataset.spec_types import DatasetSpec
from mvreach.planning.problem import ReachProblem

__all__ = ["motion_problem", "motion_problems", "plan_motions"]


def motion_problem(
    spec: DatasetSpec, arm: Arm, drawn: dict[str, Any], rows: np.ndarray, duration: float | None
) -> ReachProblem:
    """The :class:`~mvreach.planning.problem.ReachProblem` of the motions ``rows`` of the drawn parameters
    (``start``, ``goal`` (B, n) [rad], ``sigma``), all of movement time ``duration`` [s] (None: within the
    limits, as one stretch): the spec's arm, rate, dtype, preset, settling time, lag, weights and limits (None:
    reach's defaults, or the preset's, or the arm's), and without a duration its timing and shape duration."""
    sigma = drawn["sigma"]
    timing: dict[str, Any] = {"timing": spec.timing, "shape_duration": spec.shape_duration}
    if duration is not None:  # reach's timing keywords are those of duration=None only
        timing = {}
    limits: dict[str, Any] = dict(spec.limits)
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
        **limits,
        **timing,
    )


def motion_problems(spec: DatasetSpec, arm: Arm, drawn: dict[str, Any]) -> list[tuple[np.ndarray, ReachProblem]]:
    """(rows, batch :func:`motion_problem`) per distinct duration: motions of one duration form one batch;
    without a duration (``drawn["duration"]`` None) every motion is a batch of its own."""
    if drawn["duration"] is None:
        batches: list[tuple[np.ndarray, float | None]] = [(np.array([i]), None) for i in range(len(drawn["start"]))]
    else:
        groups, group_of = np.unique(drawn["duration"], return_inverse=True)
        batches = [(np.flatnonzero(group_of == index), float(duration)) for index, duration in enumerate(groups)]
    with warnings.catch_warnings():  # sigma-table ranges: kept as planned
        warnings.simplefilter("ignore")
        return [(rows, motion_problem(spec, arm, drawn, rows, duration)) for rows, duration in batches]


def plan_motions(
    spec: DatasetSpec, arm: Arm, drawn: dict[str, Any], problems: list[tuple[np.ndarray, ReachProblem]] | None = None
) -> list[tuple[np.ndarray, Motion]]:
    """(rows, batch Motion) of every batch of :func:`motion_problems` (or of ``problems`` already resolved), the
    sample of its problem."""
    planned = []
    for rows, problem in motion_problems(spec, arm, drawn) if problems is None else problems:
        with warnings.catch_warnings():  # joint limits left on the way, sigma-table ranges: kept as planned
            warnings.simplefilter("ignore")
            planned.append((rows, problem.sample()))
    return planned
