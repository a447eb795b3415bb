"""The comparison's report writer: ``compare.md`` (:func:`write_markdown`) and ``compare.json`` (:func:`write_json`).

``compare.json``: ``{"measures": {name: {"unit", "target"}}, "sets": {set: [movement, ...]}, "models": [...],
"rows": [{"set", "movement", "model", "measures": {name: value or null}, "error": str or null}, ...],
"medians": {set: {model: {measure: value or null}}}, "losses": {set: [{"measure", "best_model", "best",
"best_mvreach_model", "best_mvreach"}, ...]}, "skipped": {set: ["<trial>: <reason>", ...]}}``.

``compare.md``: per set a table of the median of each measure per model, a column ``not best on`` naming, for
each model, the measures on which another model is better, and a line ``mvreach loses on: ...`` naming the
measures on which no mvreach model is the best (or closest to the reference) and which model is.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from mvreach.evaluation.comparison_table import Loss, Row, losses, not_best
from mvreach.evaluation.movement import Model, Movement
from mvreach.evaluation.scoring import MEASURES

__all__ = ["write_json", "write_markdown"]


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
    path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return path
