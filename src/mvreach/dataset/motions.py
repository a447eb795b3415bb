"""The motions of a shard planned by :func:`mvreach.reach`: one batch per distinct duration. A shard
(:mod:`mvreach.dataset.shards`) and the spec's probe motions (:mod:`mvreach.dataset.probe`) plan them here."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from mvreach.dataset.spec_types import DatasetSpec
from mvreach.planning.reach import reach

__all__ = ["plan_motions"]


def plan_motions(spec: DatasetSpec, arm: Any, drawn: dict[str, Any]) -> list[tuple[np.ndarray, Any]]:
    """(rows, batch Motion) per distinct duration: motions of one duration are planned as one batch."""
    groups, group_of = np.unique(drawn["duration"], return_inverse=True)
    planned = []
    for index, duration in enumerate(groups):
        rows = np.flatnonzero(group_of == index)
        options: dict[str, Any] = {"arm": arm, "rate": spec.rate, "dtype": spec.dtype}
        if spec.preset is not None:
            options["preset"] = spec.preset
        sigma = drawn["sigma"]
        if sigma is not None:
            options["sigma"] = sigma if isinstance(sigma, str) else sigma[rows]
        for name in ("settle", "lag", "weights"):
            if getattr(spec, name) is not None:
                options[name] = getattr(spec, name)
        with warnings.catch_warnings():  # joint limits left on the way, sigma-table ranges: kept as planned
            warnings.simplefilter("ignore")
            planned.append((rows, reach(drawn["start"][rows], drawn["goal"][rows], float(duration), **options)))
    return planned
