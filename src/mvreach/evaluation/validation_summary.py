"""The results of the human validation: model names, medians per model, and who is closest to the humans.

:mod:`mvreach.evaluation.validation` fills a summary with these; :mod:`mvreach.evaluation.validation_report`
writes it as Markdown and :mod:`mvreach.plotting.human` draws it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mvreach._provenance import provenance
from mvreach.evaluation.trial_measures import TrialResult
from mvreach.metrics.registry import ERROR_METRICS, FITTED_MEASURES

MODELS: tuple[str, ...] = ("mvreach", "mvreach_paper", "minimum_jerk_joint", "minimum_jerk_hand")
CALIBRATED = "mvreach_calibrated"
#: The shipped (or given) preset applied untouched, and the same fitted per participant fold.
HUMAN = "mvreach_human"
HUMAN_CV = "mvreach_human_cv"
#: Participant folds of the preset cross-validation (``mvreach_human_cv``).
DEFAULT_PRESET_FOLDS = 4


def aggregate(results: list[TrialResult], models: tuple[str, ...]) -> dict[str, dict[str, float]]:
    """Median of every metric per model over ``results`` (trials lacking a model are left out)."""
    summary: dict[str, dict[str, float]] = {}
    for model in models:
        rows = [r.models[model] for r in results if model in r.models]
        if rows:
            summary[model] = {key: float(np.nanmedian([row[key] for row in rows])) for key in rows[0]}
    return summary


def closest_models(summary: dict[str, dict[str, float]], human: dict[str, float]) -> dict[str, str]:
    """Per metric, the model whose median is closest to the humans (see :data:`ERROR_METRICS`)."""
    choice: dict[str, str] = {}
    for metric in next(iter(summary.values())):
        medians = {model: values[metric] for model, values in summary.items()}
        if metric in ERROR_METRICS or metric == "end_posture_rmse_deg":  # the latter: --from-hand's
            distance = medians
        elif metric == "speed_r2":
            distance = {m: -v for m, v in medians.items()}
        elif metric in human:
            distance = {m: abs(v - human[metric]) for m, v in medians.items()}
        else:
            continue
        best = min(distance.values())
        choice[metric] = " = ".join(m for m, d in distance.items() if d <= best + 1e-9 * max(1.0, abs(best)))
    return choice


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float (NaN, inf) replaced by None, inside dicts, lists and tuples."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


#: The four measures of the preset's acceptance test against ``minimum_jerk_joint`` (``speed_r2``: higher).
HEADLINE_MEASURES: tuple[str, ...] = FITTED_MEASURES
#: The five measures of ``validate-human --from-hand``: the chosen end posture against the recorded one, then
#: the four headline ones.
FROM_HAND_MEASURES: tuple[str, ...] = ("end_posture_rmse_deg", *HEADLINE_MEASURES)


def beats_minimum_jerk(
    summary: dict[str, dict[str, float]], measures: tuple[str, ...] = HEADLINE_MEASURES
) -> dict[str, dict[str, bool]]:
    """Per model, whether its median beats ``minimum_jerk_joint`` on each of ``measures`` (default
    :data:`HEADLINE_MEASURES`; and ``"all"`` of them): lower errors, higher ``speed_r2``, by more than 1e-9 of
    the reference's value (a tie to rounding, e.g. two models landing on one end posture, is no win)."""
    reference = summary.get("minimum_jerk_joint")
    if reference is None:
        return {}
    out: dict[str, dict[str, bool]] = {}
    for model, values in summary.items():
        if model == "minimum_jerk_joint":
            continue
        margin = {m: 1e-9 * max(1.0, abs(reference[m])) for m in measures}  # a tie to rounding is no win
        flags = {
            m: bool(values[m] > reference[m] + margin[m])
            if m == "speed_r2"
            else bool(values[m] < reference[m] - margin[m])
            for m in measures
        }
        out[model] = {**flags, "all": all(flags.values())}
    return out


def summary_head(
    command: str | None,
    data_dir: str | Path,
    results: list[TrialResult],
    people: list[str],
    models: tuple[str, ...],
    measures: tuple[str, ...] = HEADLINE_MEASURES,
) -> dict[str, Any]:
    """The part of ``summary.json`` both validations write: provenance, the data, the models' medians overall and
    per task, the human medians (NaN for a measure no trial has), the closest models and which beat minimum jerk
    on ``measures``."""
    human_values = {key: np.array([r.human[key] for r in results]) for key in results[0].human}
    human = {key: float(np.nanmedian(v)) if np.any(np.isfinite(v)) else float("nan") for key, v in human_values.items()}
    summary_models = aggregate(results, models)
    return {
        "provenance": provenance(command),
        "dataset": str(Path(data_dir).resolve()),
        "n_trials": len(results),
        "participants": people,
        "models": list(models),
        "aggregate": summary_models,
        "human": human,
        "aggregate_by_task": {
            task: aggregate([r for r in results if r.task == task], models)
            for task in sorted({r.task for r in results})
        },
        "closest": closest_models(summary_models, human),
        "beats_minimum_jerk": beats_minimum_jerk(summary_models, measures),
    }
