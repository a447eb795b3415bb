"""The comparison's table: the rows (one model on one movement), their medians per set and model, and the
measures on which no mvreach model is the best.

"Best" is the lowest score of :func:`mvreach.metrics.registry.score` (lower, or closer to the reference), ties
within 1e-9 relative or 1e-12 absolute counting as best for both. In a set with recorded humans
(:data:`HUMAN_ROW`) the shape measures (:data:`HUMAN_TARGETED`) are best when closest to the humans' median.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from mvreach.evaluation.scoring import MEASURES, Measure, score

__all__ = [
    "HUMAN_ROW",
    "HUMAN_TARGETED",
    "MVREACH_PREFIX",
    "Loss",
    "Row",
    "judged_measures",
    "losses",
    "medians",
    "not_best",
]

#: Prefix of the mvreach models' names: the models whose losses the table names.
MVREACH_PREFIX = "mvreach"
_TIE = 1e-9
#: Absolute tie [unit of the measure]: rounding-level differences (e.g. endpoint errors of 1e-17 m) are ties.
_TIE_ABSOLUTE = 1e-12


@dataclass(frozen=True)
class Row:
    """One model on one movement.

    Attributes
    ----------
    set_name, movement, model : str
        Names of the set, the movement and the model.
    measures : Mapping[str, float or None]
        Every measure of :data:`~mvreach.evaluation.scoring.MEASURES` (None: undefined or failed).
    error : str or None
        Why the model could not plan the movement.
    """

    set_name: str
    movement: str
    model: str
    measures: Mapping[str, float | None]
    error: str | None = None


@dataclass(frozen=True)
class Loss:
    """A measure of a set on which no mvreach model is the best.

    Attributes
    ----------
    measure : str
        The measure.
    best_model : str
        The model with the best median.
    best : float
        Its median.
    best_mvreach_model : str
        The best mvreach model on that measure.
    best_mvreach : float
        Its median.
    """

    measure: str
    best_model: str
    best: float
    best_mvreach_model: str
    best_mvreach: float


def medians(rows: Sequence[Row]) -> dict[str, dict[str, dict[str, float | None]]]:
    """Median of every measure per set and model over the rows that define it (None when none does)."""
    values: dict[str, dict[str, dict[str, list[float]]]] = {}
    for row in rows:
        per_model = values.setdefault(row.set_name, {}).setdefault(row.model, {m.name: [] for m in MEASURES})
        for name, value in row.measures.items():
            if value is not None and math.isfinite(value):
                per_model[name].append(value)
    return {
        set_name: {
            model: {name: (float(np.median(v)) if v else None) for name, v in per_measure.items()}
            for model, per_measure in per_set.items()
        }
        for set_name, per_set in values.items()
    }


def _best(
    measure: Measure, table: Mapping[str, Mapping[str, float | None]], names: Sequence[str]
) -> tuple[str, float] | None:
    scored = [(score(measure, v), name, v) for name in names if (v := table[name].get(measure.name)) is not None]
    if not scored:
        return None
    _, name, value = min(scored)
    return name, value


def _is_tied(measure: Measure, value: float, best: float) -> bool:
    a, b = score(measure, value), score(measure, best)
    return a <= b + max(_TIE * max(abs(b), abs(a)), _TIE_ABSOLUTE)


#: The row of the recorded humans (UE-ADL set) and the measures on which "best" means "closest to it".
HUMAN_ROW = "human_recorded"
HUMAN_TARGETED = ("straightness", "peak_time_ratio", "peak_to_mean_speed", "squared_jerk")


def judged_measures(table: Mapping[str, Mapping[str, float | None]]) -> tuple[Measure, ...]:
    """The measures as judged in one set: with a recorded human row, the shape measures are best when closest
    to the humans' median (:data:`HUMAN_TARGETED`); otherwise as :data:`MEASURES` says."""
    human = table.get(HUMAN_ROW)
    if human is None:
        return MEASURES
    return tuple(
        replace(m, better="closer", reference=human[m.name])
        if m.name in HUMAN_TARGETED and human.get(m.name) is not None
        else m
        for m in MEASURES
    )


def losses(table: Mapping[str, Mapping[str, float | None]]) -> tuple[Loss, ...]:
    """The measures of one set's medians ``{model: {measure: median}}`` on which every mvreach model is beaten
    (by another model: the recorded humans are the reference, not a competitor)."""
    models = [name for name in table if name != HUMAN_ROW]
    ours = [name for name in models if name.startswith(MVREACH_PREFIX)]
    found = []
    for measure in judged_measures(table):
        best, best_ours = _best(measure, table, models), _best(measure, table, ours)
        if best is None or best_ours is None or _is_tied(measure, best_ours[1], best[1]):
            continue
        found.append(Loss(measure.name, best[0], best[1], best_ours[0], best_ours[1]))
    return tuple(found)


def not_best(table: Mapping[str, Mapping[str, float | None]], model: str) -> list[str]:
    names: list[str] = []
    if model == HUMAN_ROW:
        return names
    for measure in judged_measures(table):
        value = table[model].get(measure.name)
        best = _best(measure, table, [name for name in table if name != HUMAN_ROW])
        if value is not None and best is not None and not _is_tied(measure, value, best[1]):
            names.append(measure.name)
    return names
