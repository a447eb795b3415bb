"""The comparison's report writer: ``compare.md`` (:func:`write_markdown`) and ``compare.json`` (:func:`write_json`).

``compare.json``: ``{"measures": {name: {"unit", "target"}}, "sets": {set: [movement, ...]}, "models": [...],
"rows": [{"set", "movement", "model", "measures": {name: value or null}, "error": str or null}, ...],
"medians": {set: {model: {measure: value or null}}}, "losses": {set: [{"measure", "best_model", "best",
"best_mvreach_model", "best_mvreach"}, ...]}, "skipped": {set: ["<trial>: <reason>", ...]}, "limits": {"limits":
{"velocity", "acceleration", "jerk"}, "columns": {column: unit}, "rows": [{"set", "movement", "model", "values":
{column: value or null}, "error"}, ...], "medians": {set: {model: {column: value or null}}}, "duration_ratios": {set:
{model: median whole duration / Ruckig's}}}}`` (``"limits"`` only
with a limits table, :mod:`mvreach.evaluation.limits_comparison`).

``compare.md``: per set a table of the median of each measure per model, a column ``not best on`` naming, for
each model, the measures on which another model is better, and a line ``mvreach loses on: ...`` naming the
measures on which no mvreach model is the best (or closest to the reference) and which model is; then, per set,
the limits table: mvreach's natural motion and Ruckig's time-optimal one under the same limits, side by side.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from mvreach.evaluation.comparison_table import Loss, Row, losses, not_best
from mvreach.evaluation.limits_comparison import LIMIT_COLUMNS, TIME_OPTIMAL, LimitedRow, Limits, duration_ratios
from mvreach.evaluation.movement import Model, Movement
from mvreach.evaluation.scoring import MEASURES

__all__ = ["write_json", "write_markdown"]


def _format(value: float | None) -> str:
    return "-" if value is None else f"{value:.4g}"


def _listed(value: float | tuple[float, ...]) -> float | list[float]:
    return [float(v) for v in value] if isinstance(value, tuple) else float(value)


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


def _limits_lines(
    set_name: str, limits: Limits, limited: Sequence[LimitedRow], per_model: Mapping[str, Mapping[str, float | None]]
) -> list[str]:
    """The limits table of one set: its heading, what it holds, one row per model, the failures."""
    lines = ["", f"### {set_name}: the same limits, each model's own duration", ""]
    lines.append(
        f"Limits per joint: {limits.describe()}. From the same start to the same goal at rest, each model takes the "
        "time it needs: mvreach plans with `duration=None` (the shape at 1 s, its time stretched to the limits; "
        "whole duration = movement + settling), Ruckig time-optimally. Use = largest peak / limit over the joints on "
        "the samples; the shape measures take the model's own whole duration as T."
    )
    lines.append("")
    header = [f"{name} [{unit}]" if unit else name for name, unit in LIMIT_COLUMNS.items()]
    lines.append("| model | " + " | ".join(header) + " |")
    lines.append("|" + "---|" * (len(LIMIT_COLUMNS) + 1))
    for model, values in per_model.items():
        lines.append(f"| {model} | " + " | ".join(_format(values.get(name)) for name in LIMIT_COLUMNS) + " |")
    ratios = duration_ratios(limited).get(set_name, {})
    if ratios:
        parts = ", ".join(f"{model} {ratio:.3g}" for model, ratio in ratios.items())
        lines += ["", f"Whole duration / {TIME_OPTIMAL}'s (median over the movements): {parts}."]
    messages = [row.error for row in limited if row.set_name == set_name and row.error is not None]
    for message, movements in _grouped(messages):
        lines.append(f"- not planned: {message}" if len(movements) == 1 else
                     f"- not planned on {len(movements)} movements ({movements[0]}, ...): {message}")  # fmt: skip
    return lines


def write_markdown(
    path: Path,
    table: Mapping[str, Mapping[str, Mapping[str, float | None]]],
    errors: Mapping[str, list[str]],
    skipped: Mapping[str, Sequence[str]] | None = None,
    limits: Limits | None = None,
    limited: Sequence[LimitedRow] = (),
    limited_table: Mapping[str, Mapping[str, Mapping[str, float | None]]] | None = None,
) -> Path:
    """Write ``compare.md``: per set the medians table, the ``not best on`` column and the ``mvreach loses on`` line,
    then the models' failures and the recorded trials left out (``skipped``, ``{set: ["<trial>: <reason>"]}``),
    then the limits table (``limits``: the medians ``limited_table`` of the rows ``limited``,
    :mod:`mvreach.evaluation.limits_comparison`) with its failures."""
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
            lines.append(f"| {model} | " + " | ".join(cells) + f" | {', '.join(not_best(per_model, model)) or '-'} |")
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
        if limits is not None and limited_table is not None and set_name in limited_table:
            lines += _limits_lines(set_name, limits, limited, limited_table[set_name])
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def write_json(
    path: Path,
    rows: Sequence[Row],
    table: Mapping[str, Any],
    found: Mapping[str, tuple[Loss, ...]],
    sets: Mapping[str, Sequence[Movement]],
    models: Sequence[Model],
    skipped: Mapping[str, Sequence[str]],
    limits: Limits | None = None,
    limited: Sequence[LimitedRow] = (),
    limited_table: Mapping[str, Any] | None = None,
) -> Path:
    """Write ``compare.json`` (the structure of the module docstring) to ``path``; returns ``path``."""
    data = {
        "measures": {m.name: {"unit": m.unit, "target": m.reference} for m in MEASURES},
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
    if limits is not None:
        data["limits"] = {
            "limits": {kind: _listed(getattr(limits, kind)) for kind in ("velocity", "acceleration", "jerk")},
            "columns": dict(LIMIT_COLUMNS),
            "rows": [
                {
                    "set": r.set_name,
                    "movement": r.movement,
                    "model": r.model,
                    "values": dict(r.values),
                    "error": r.error,
                }
                for r in limited
            ],
            "medians": dict(limited_table or {}),
            "duration_ratios": duration_ratios(limited),
        }
    path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return path
