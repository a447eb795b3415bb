"""The Markdown report of ``validate-human --from-hand`` (``report.md``), written from a
:func:`~mvreach.evaluation.from_hand_validation.run_from_hand_validation` summary."""

from __future__ import annotations

from typing import Any

from mvreach.evaluation.duration_cv import format_duration_table
from mvreach.evaluation.validation_report import _headline, _preset_cv_section, metric_rows, report_head
from mvreach.evaluation.validation_summary import FROM_HAND_MEASURES, HUMAN_CV

__all__ = ["format_from_hand_report"]


def format_from_hand_report(summary: dict[str, Any]) -> str:
    """Markdown report of a from-hand summary: the medians per model, the five headline measures against minimum
    jerk, the landing and refusal checks, the folds of ``mvreach_human_cv`` and the duration models' table."""
    agg, models, from_hand = summary["aggregate"], summary["models"], summary["from_hand"]
    checks = from_hand["checks"]
    time_given = "the natural duration" if from_hand["natural_duration"] else "the recorded time"
    orientation = ", the recorded end orientation of the hand" if from_hand["with_orientation"] else ""
    about = (
        f"Every model gets the start posture, the hand target (FK of the recorded end posture){orientation} and "
        f"{time_given}; it chooses its own end posture. Medians over trials. Definitions: "
        "`mvreach.evaluation.from_hand` (models), `mvreach.evaluation.trial_measures` (measures)."
    )
    lines = report_head(summary, "mvreach from the hand target vs recorded human reaches", about, list(models))
    for _, label, cells in metric_rows(agg, models):
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += _headline(summary, FROM_HAND_MEASURES)
    tolerance = checks["landing_tolerance_m"]
    lines += [
        "",
        "## Checks",
        "",
        f"- Trials refused: {checks['n_trials_refused']} ({checks['n_refused']} refusals by a model)."
        + "".join(f"\n  - {r['trial']} by {r['model']}: {r['reason']}" for r in checks["refused"]),
        f"- The hand at the end of the plan against the target (tolerance {tolerance:g} m):",
    ]
    for name in models:
        lines.append(
            f"  - {name}: {checks['trials_off_target'][name]} of {checks['trials_planned'][name]} trials off "
            f"target, largest distance {checks['max_landing_error_m'][name]:.3g} m"
            + (
                f"; largest orientation error {turn:.3g} rad"
                if (turn := checks.get("max_orientation_error_rad", {}).get(name)) is not None
                else ""
            )
        )
    if summary.get("preset_cv"):
        lines += _preset_cv_section(summary, HUMAN_CV)
        lines += [""] + [
            f"- {fold}: posture model fitted on {', '.join(c['posture_fitted_on']) or '(none: nearest IK)'}; "
            f"preset on {', '.join(c['fitted_on'])}"
            + (f"; duration on {', '.join(c['duration_fitted_on'])}" if c["duration_fitted_on"] else "")
            for fold, c in summary["preset_cv"].items()
        ]
    if from_hand.get("duration_cv"):
        lines += [
            "",
            "## Natural duration: participant-fold cross-validation of the candidates",
            "",
            "Relative error |T_pred - T| / T on unseen participants (`mvreach.evaluation.duration_cv`); "
            "`power_distance_arm` is the shipped form.",
            "",
            format_duration_table(from_hand["duration_cv"]).rstrip("\n"),
        ]
    if summary["notes"]:
        lines += ["", "## Notes", ""] + [f"- {note}" for note in summary["notes"]]
    if summary["skipped"]:
        lines += ["", "## Skipped", ""] + [f"- {note}" for note in summary["skipped"]]
    return "\n".join(lines) + "\n"
