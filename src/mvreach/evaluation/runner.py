"""The one runner of the evaluation: a model plans a movement (:func:`plan_movement`), timed, with its warnings.

``mvreach compare`` times every plan (the median of ``repeats``) and lets warnings reach the user;
``mvreach validate-human`` plans each model once per trial and keeps its warnings as the trial's notes.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

from mvreach.evaluation.movement import Model, Movement, Trajectory

__all__ = ["Planned", "plan_movement"]


@dataclass(frozen=True)
class Planned:
    """A model's plan of one movement.

    Attributes
    ----------
    trajectory : Trajectory
        The first plan's trajectory.
    runtime : float
        Median wall time of one ``plan`` call over the repeats [s].
    notes : tuple of str
        ``"<Category>: <message>"`` of each distinct warning the plans raised, sorted (only when recorded).
    """

    trajectory: Trajectory
    runtime: float
    notes: tuple[str, ...] = ()


def plan_movement(model: Model, movement: Movement, repeats: int = 1, record_warnings: bool = False) -> Planned:
    """Plan ``movement`` with ``model`` ``repeats`` (>= 1) times in this process.

    ``record_warnings`` keeps every warning the plans raise in :attr:`Planned.notes` instead of letting it
    through. Errors of ``plan`` propagate (the callers decide what a failure means).
    """
    times = []
    trajectory = None
    with warnings.catch_warnings(record=record_warnings) as caught:
        if record_warnings:
            warnings.simplefilter("always")
        for _ in range(repeats):
            begin = time.perf_counter()
            result = model.plan(movement)
            times.append(time.perf_counter() - begin)
            trajectory = result if trajectory is None else trajectory
    assert trajectory is not None  # repeats >= 1
    notes = sorted({f"{w.category.__name__}: {w.message}" for w in caught or ()})
    return Planned(trajectory, float(np.median(times)), tuple(notes))
