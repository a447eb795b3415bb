"""The comparison runner: every model on every movement, written as ``compare.json``, ``compare.md`` and figures.

:func:`run_comparison` plans each :class:`~mvreach.compare.base.Movement` of each set with each
:class:`~mvreach.compare.base.Model` ``repeats`` times in the same process, keeps the first trajectory, takes
the median wall time of the repeats as the runtime and measures the trajectory
(:func:`mvreach.compare.measures.measure_trajectory`). A model that cannot plan or measure a movement
(``ValueError`` or ``TypeError``, e.g. a preset the arm does not support) gets a row with its error and no
measures. The ``ue_adl`` set holds the usable recorded trials only (:mod:`mvreach.human.usable`, the rule of
``validate-human``); the others are listed under ``skipped``.

Output in ``out``:

* ``compare.json``: ``{"measures": {name: {"unit", "target"}}, "sets": {set: [movement, ...]}, "models": [...],
  "rows": [{"set", "movement", "model", "measures": {name: value or null}, "error": str or null}, ...],
  "medians": {set: {model: {measure: value or null}}}, "losses": {set: [{"measure", "best_model", "best",
  "best_mvreach_model", "best_mvreach"}, ...]}, "skipped": {set: ["<trial>: <reason>", ...]}}``;
* ``compare.md``: per set a table of the median of each measure per model, a column ``not best on`` naming, for
  each model, the measures on which another model is better, and a line ``mvreach loses on: ...`` naming the
  measures on which no mvreach model is the best (or closest to the reference) and which model is;
* ``compare_<set>.png``: hand paths (top) and hand-speed profiles (bottom), one panel per model
  (:func:`mvreach.plotting.compare.plot_comparison`).

"Best" is the lowest score of :func:`mvreach.compare.measures.score` (lower, or closer to the reference), ties
within 1e-9 relative or 1e-12 absolute counting as best for both. Endpoint variances are each model's own (in
its own noise scale: mvreach's sigma-scaled law noise, the plant noise of iLQG / Harris-Wolpert), so their
comparison across models says little; the table shows them for completeness.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._checks import count
from mvreach.compare.base import Model, Movement, Trajectory
from mvreach.compare.measures import MEASURES, Measure, measure_trajectory, score

__all__ = ["ComparisonResult", "Loss", "Row", "losses", "medians", "run_comparison", "write_markdown"]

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
        Every measure of :data:`~mvreach.compare.measures.MEASURES` (None: undefined or failed).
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


@dataclass(frozen=True)
class ComparisonResult:
    """What :func:`run_comparison` computed and wrote.

    Attributes
    ----------
    rows : tuple of Row
        Every model x movement.
    medians : dict
        ``{set: {model: {measure: median or None}}}``.
    losses : dict
        ``{set: (Loss, ...)}``.
    files : tuple of Path
        The files written.
    trajectories : dict
        ``{set: {model: [Trajectory or None per movement]}}``.
    skipped : dict
        ``{set: ("<trial>: <reason>", ...)}``: recorded trials left out as not usable (the ``ue_adl`` set).
    """

    rows: tuple[Row, ...]
    medians: dict[str, dict[str, dict[str, float | None]]]
    losses: dict[str, tuple[Loss, ...]]
    files: tuple[Path, ...]
    trajectories: dict[str, dict[str, list[Trajectory | None]]]
    skipped: dict[str, tuple[str, ...]] = field(default_factory=dict)


def _plan_timed(model: Model, movement: Movement, repeats: int) -> tuple[Trajectory, float]:
    times = []
    trajectory = None
    for _ in range(repeats):
        begin = time.perf_counter()
        result = model.plan(movement)
        times.append(time.perf_counter() - begin)
        trajectory = result if trajectory is None else trajectory
    assert trajectory is not None
    return trajectory, float(np.median(times))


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
        replace(m, target=human[m.name]) if m.name in HUMAN_TARGETED and human.get(m.name) is not None else m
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


def _not_best(table: Mapping[str, Mapping[str, float | None]], model: str) -> list[str]:
    names: list[str] = []
    if model == HUMAN_ROW:
        return names
    for measure in judged_measures(table):
        value = table[model].get(measure.name)
        best = _best(measure, table, [name for name in table if name != HUMAN_ROW])
        if value is not None and best is not None and not _is_tied(measure, value, best[1]):
            names.append(measure.name)
    return names


def _format(value: float | None) -> str:
    return "-" if value is None else f"{value:.4g}"


def _grouped(messages: Sequence[str]) -> list[tuple[str, list[str]]]:
    """Messages ``"<model> on <movement>: <error>"`` grouped by model and error: [(message, [movement, ...])]."""
    groups: dict[tuple[str, str], list[str]] = {}
    for message in messages:
        head, _, error = message.partition(": ")
        model, _, movement = head.partition(" on ")
        groups.setdefault((model, error), []).append(movement)
    return [
        (f"{model} on {names[0]}: {error}" if len(names) == 1 else f"{model}: {error}", names)
        for (model, error), names in groups.items()
    ]


def write_markdown(
    path: Path,
    table: Mapping[str, Mapping[str, Mapping[str, float | None]]],
    errors: Mapping[str, list[str]],
    skipped: Mapping[str, Sequence[str]] | None = None,
) -> Path:
    """Write ``compare.md``: per set the medians table, the ``not best on`` column and the ``mvreach loses on`` line,
    then the models' failures and the recorded trials left out (``skipped``, ``{set: ["<trial>: <reason>"]}``)."""
    lines = ["# Model comparison", ""]
    lines.append(
        "Median over the movements of each set. Better is lower, except peak time / T (closer to 0.5) and "
        "peak / mean speed (closer to 1.875); in a set with recorded humans (`human_recorded`) the shape measures "
        "(straightness, peak time, peak / mean speed, squared jerk) are best when closest to the humans' median. "
        "Endpoint variances are in each model's own noise scale."
    )
    for set_name, per_model in table.items():
        lines += ["", f"## {set_name}", ""]
        header = [f"{m.name} [{m.unit}]" if m.unit else m.name for m in MEASURES]
        lines.append("| model | " + " | ".join(header) + " | not best on |")
        lines.append("|" + "---|" * (len(MEASURES) + 2))
        for model, values in per_model.items():
            cells = [_format(values.get(m.name)) for m in MEASURES]
            lines.append(f"| {model} | " + " | ".join(cells) + f" | {', '.join(_not_best(per_model, model)) or '-'} |")
        found = losses(per_model)
        lines.append("")
        if found:
            parts = [
                f"{loss.measure} (best {loss.best_model} {loss.best:.4g}; "
                f"{loss.best_mvreach_model} {loss.best_mvreach:.4g})"
                for loss in found
            ]
            lines.append("mvreach loses on: " + "; ".join(parts) + ".")
        else:
            lines.append("mvreach loses on: none (an mvreach model is best on every measure).")
        for message, movements in _grouped(errors.get(set_name, [])):
            lines.append(f"- not planned: {message}" if len(movements) == 1 else
                         f"- not planned on {len(movements)} movements ({movements[0]}, ...): {message}")  # fmt: skip
        left_out = (skipped or {}).get(set_name, ())
        if left_out:
            lines.append(f"- {len(left_out)} recorded trial(s) left out as not usable:")
            lines += [f"  - {note}" for note in left_out]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def run_comparison(
    out: str | Path,
    models: Sequence[Model] | None = None,
    sets: Mapping[str, Sequence[Movement]] | None = None,
    repeats: int = 3,
    progress: bool = True,
    figures: bool = True,
    ue_adl: str | Path | None = None,
) -> ComparisonResult:
    """Run every model on every movement and write ``compare.json``, ``compare.md`` and the figures into ``out``.

    Parameters
    ----------
    out : str or Path
        Output folder, created with its parents.
    models : sequence of Model, optional
        Default :func:`mvreach.compare.baselines.default_models`.
    sets : mapping of str to sequence of Movement, optional
        Default :func:`mvreach.compare.movements.movement_sets`.
    repeats : int
        Plans per model and movement; the runtime is their median [s].
    progress : bool
        Show a tqdm progress bar on standard error.
    figures : bool
        Draw the PNG figures (needs matplotlib, the ``plot`` extra).
    ue_adl : str or Path, optional
        A UE-ADL folder: adds the ``"ue_adl"`` set, with the recorded human as a row (default sets only).

    Returns
    -------
    ComparisonResult
    """
    from tqdm import tqdm

    from mvreach.compare.baselines import RecordedHumanModel, default_models
    from mvreach.compare.movements import load_ue_adl, movement_sets

    n_repeats = count("repeats", repeats, minimum=1)
    chosen_models = tuple(default_models()) if models is None else tuple(models)
    chosen_sets = movement_sets() if sets is None else dict(sets)
    skipped: dict[str, tuple[str, ...]] = {}
    if sets is None and ue_adl is not None:
        recorded = load_ue_adl(ue_adl)  # usable trials only, the rule of validate-human (mvreach.human.usable)
        chosen_sets["ue_adl"] = recorded.movements
        if recorded.skipped:
            skipped["ue_adl"] = recorded.skipped
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    rows: list[Row] = []
    errors: dict[str, list[str]] = {}
    trajectories: dict[str, dict[str, list[Trajectory | None]]] = {}
    total = sum(len(v) for v in chosen_sets.values()) * len(chosen_models)
    with tqdm(total=total, disable=not progress, desc="compare", unit="plan") as bar:
        for set_name, movements in chosen_sets.items():
            per_set = trajectories.setdefault(set_name, {})
            for model in chosen_models:
                kept = per_set.setdefault(model.name, [])
                for movement in movements:
                    bar.set_postfix_str(f"{model.name} {movement.name}", refresh=False)
                    if isinstance(model, RecordedHumanModel) and movement.recording is None:
                        kept.append(None)  # no recording in this set: no row, no note
                        bar.update()
                        continue
                    try:
                        trajectory, runtime = _plan_timed(model, movement, n_repeats)
                        values: dict[str, float | None] = dict(measure_trajectory(movement, trajectory))
                    except (ValueError, TypeError) as error:  # one movement's failure never ends the run
                        message = f"{model.name} on {movement.name}: {type(error).__name__}: {error}"
                        errors.setdefault(set_name, []).append(message)
                        rows.append(Row(set_name, movement.name, model.name, {m.name: None for m in MEASURES}, message))
                        kept.append(None)
                    else:
                        values["runtime"] = runtime
                        rows.append(Row(set_name, movement.name, model.name, values))
                        kept.append(trajectory)
                    bar.update()
    table = medians(rows)
    found = {set_name: losses(per_model) for set_name, per_model in table.items()}
    files = [_write_json(folder / "compare.json", rows, table, found, chosen_sets, chosen_models, skipped)]
    files.append(write_markdown(folder / "compare.md", table, errors, skipped))
    if figures:
        from mvreach.plotting.compare import plot_comparison

        for set_name, movements in chosen_sets.items():
            figure = plot_comparison(movements, trajectories[set_name], title=set_name)
            path = folder / f"compare_{set_name}.png"
            figure.savefig(path, dpi=110)
            import matplotlib.pyplot as plt

            plt.close(figure)
            files.append(path)
    return ComparisonResult(tuple(rows), table, found, tuple(files), trajectories, skipped)


def _write_json(
    path: Path,
    rows: Sequence[Row],
    table: Mapping[str, Any],
    found: Mapping[str, tuple[Loss, ...]],
    sets: Mapping[str, Sequence[Movement]],
    models: Sequence[Model],
    skipped: Mapping[str, Sequence[str]],
) -> Path:
    data = {
        "measures": {m.name: {"unit": m.unit, "target": m.target} for m in MEASURES},
        "sets": {name: [movement.name for movement in movements] for name, movements in sets.items()},
        "models": [model.name for model in models],
        "rows": [
            {
                "set": r.set_name,
                "movement": r.movement,
                "model": r.model,
                "measures": dict(r.measures),
                "error": r.error,
            }
            for r in rows
        ],
        "medians": table,
        "losses": {name: [vars(loss) for loss in items] for name, items in found.items()},
        "skipped": {name: list(notes) for name, notes in skipped.items()},
    }
    path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return path
