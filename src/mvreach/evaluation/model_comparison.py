"""The comparison runner: every model on every movement, written as ``compare.json``, ``compare.md`` and figures.

:func:`run_comparison` plans each :class:`~mvreach.evaluation.movement.Movement` of each set with each
:class:`~mvreach.evaluation.movement.Model` ``repeats`` times in the same process, keeps the first trajectory, takes
the median wall time of the repeats as the runtime and measures the trajectory
(:func:`mvreach.evaluation.scoring.measure_trajectory`). A model that cannot plan or measure a movement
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
* the limits table, in both files (``"limits"`` in ``compare.json``, a section per set in ``compare.md``):
  mvreach's natural motion (``duration=None`` under the limits) and Ruckig's time-optimal one under the same
  velocity / acceleration / jerk limits, each with its own whole duration and the shape measures
  (:mod:`mvreach.evaluation.limits_comparison`); a default model left out for a missing extra (Ruckig without the
  ``compare`` extra) is named under each set's table;
* ``compare_<set>.png``: hand paths (top) and hand-speed profiles (bottom), one panel per model
  (:func:`mvreach.plotting.compare.plot_comparison`).

"Best" is the lowest score of :func:`mvreach.evaluation.scoring.score` (lower, or closer to the reference), ties
within 1e-9 relative or 1e-12 absolute counting as best for both. Endpoint variances are each model's own (in
its own noise scale: mvreach's sigma-scaled law noise, the plant noise of iLQG / Harris-Wolpert), so their
comparison across models says little; the table shows them for completeness.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from mvreach._checks import count
from mvreach.evaluation.comparison_report import write_json, write_markdown
from mvreach.evaluation.comparison_table import (
    HUMAN_ROW,
    HUMAN_TARGETED,
    MVREACH_PREFIX,
    Loss,
    Row,
    judged_measures,
    losses,
    medians,
)
from mvreach.evaluation.limits_comparison import (
    DEFAULT_LIMITS,
    LimitedModel,
    LimitedRow,
    Limits,
    limited_medians,
    run_limited,
)
from mvreach.evaluation.model_set import default_models, missing_default_models
from mvreach.evaluation.movement import Model, Movement, Trajectory
from mvreach.evaluation.movement_sets import load_ue_adl, movement_sets
from mvreach.evaluation.reference_models import RecordedHumanModel
from mvreach.evaluation.runner import plan_movement
from mvreach.evaluation.scoring import MEASURES, measure_trajectory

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
    "plan_timed",
    "run_comparison",
    "write_markdown",
]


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
    limited : tuple of LimitedRow
        The limits table: every model of :mod:`mvreach.evaluation.limits_comparison` x movement (empty without
        limits).
    limited_medians : dict
        ``{set: {model: {column: median or None}}}`` of the limits table.
    """

    rows: tuple[Row, ...]
    medians: dict[str, dict[str, dict[str, float | None]]]
    losses: dict[str, tuple[Loss, ...]]
    files: tuple[Path, ...]
    trajectories: dict[str, dict[str, list[Trajectory | None]]]
    skipped: dict[str, tuple[str, ...]] = field(default_factory=dict)
    limited: tuple[LimitedRow, ...] = ()
    limited_medians: dict[str, dict[str, dict[str, float | None]]] = field(default_factory=dict)


def plan_timed(model: Model, movement: Movement, repeats: int = 1) -> tuple[Trajectory, float]:
    """Plan ``movement`` with ``model`` ``repeats`` times: the first trajectory and the median wall time [s]
    (:func:`mvreach.evaluation.runner.plan_movement`)."""
    planned = plan_movement(model, movement, repeats)
    return planned.trajectory, planned.runtime


def run_comparison(
    out: str | Path,
    models: Sequence[Model] | None = None,
    sets: Mapping[str, Sequence[Movement]] | None = None,
    repeats: int = 3,
    progress: bool = True,
    figures: bool = True,
    ue_adl: str | Path | None = None,
    limits: Limits | None = DEFAULT_LIMITS,
    limited_models: Sequence[LimitedModel] | None = None,
) -> ComparisonResult:
    """Run every model on every movement and write ``compare.json``, ``compare.md`` and the figures into ``out``.

    Parameters
    ----------
    out : str or Path
        Output folder, created with its parents.
    models : sequence of Model, optional
        Default :func:`mvreach.evaluation.model_set.default_models`.
    sets : mapping of str to sequence of Movement, optional
        Default :func:`mvreach.evaluation.movement_sets.movement_sets`.
    repeats : int
        Plans per model and movement; the runtime is their median [s].
    progress : bool
        Show a tqdm progress bar on standard error.
    figures : bool
        Draw the PNG figures (needs matplotlib, the ``plot`` extra).
    ue_adl : str or Path, optional
        A UE-ADL folder: adds the ``"ue_adl"`` set, with the recorded human as a row (default sets only).
    limits : Limits or None
        The velocity, acceleration and jerk limits of the limits table, where mvreach's natural motion
        (``duration=None``) and Ruckig's time-optimal one sit side by side, each taking the time it needs
        (:mod:`mvreach.evaluation.limits_comparison`); None: no limits table.
    limited_models : sequence of LimitedModel, optional
        The rows of the limits table; default :func:`mvreach.evaluation.limits_comparison.limited_models`.

    Returns
    -------
    ComparisonResult
    """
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
                        trajectory, runtime = plan_timed(model, movement, n_repeats)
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
    if models is None:  # a default model left out (Ruckig without the compare extra) is named, not dropped silently
        for set_name in chosen_sets:
            errors.setdefault(set_name, []).extend(missing_default_models())
    limited = () if limits is None else run_limited(chosen_sets, limits, limited_models)
    limited_table = limited_medians(limited)
    table = medians(rows)
    found = {set_name: losses(per_model) for set_name, per_model in table.items()}
    files = [
        write_json(
            folder / "compare.json", rows, table, found, chosen_sets, chosen_models, skipped,
            limits=limits, limited=limited, limited_table=limited_table,
        )
    ]  # fmt: skip
    files.append(write_markdown(folder / "compare.md", table, errors, skipped, limits, limited, limited_table))
    if figures:
        import matplotlib.pyplot as plt  # optional: the plot extra

        from mvreach.plotting.compare import plot_comparison  # optional: the plot extra (matplotlib)

        for set_name, movements in chosen_sets.items():
            figure = plot_comparison(movements, trajectories[set_name], title=set_name)
            path = folder / f"compare_{set_name}.png"
            figure.savefig(path, dpi=110)
            plt.close(figure)
            files.append(path)
    return ComparisonResult(tuple(rows), table, found, tuple(files), trajectories, skipped, limited, limited_table)
