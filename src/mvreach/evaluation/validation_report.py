"""The Markdown report of the human validation (``report.md``), written from a
:func:`~mvreach.evaluation.validation.run_validation` summary."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from mvreach.evaluation.calibration import CALIBRATION_GRID
from mvreach.evaluation.validation_summary import CALIBRATED, HEADLINE_MEASURES, HUMAN, HUMAN_CV

_LABELS = {
    "joint_rmse_deg": "joint angle RMSE, 7 joints [deg]",
    "shoulder_elbow_rmse_deg": "joint RMSE, q1-q4 [deg]",
    "end_error_deg": "end posture error [deg]",
    "end_posture_rmse_deg": "chosen end posture RMSE [deg]",
    "speed_r2": "R^2 of normalised hand speed",
    "peak_time_ratio": "time to peak speed / T",
    "peak_time_error": "abs(peak time ratio - human)",
    "hand_path_rmse_mm": "hand path RMSE vs fingertip [mm]",
    "hand_path_rmse_fk_mm": "hand path RMSE vs FK(recorded q) [mm]",
    "max_deviation_ratio": "max deviation / chord",
    "max_deviation_error": "abs(max dev./chord - human)",
    "shoulder_peak_time_ratio": "shoulder speed peak / T",
    "elbow_peak_time_ratio": "elbow speed peak / T",
}


_COUNT = {4: "four", 5: "five"}


def report_head(summary: dict[str, Any], title: str, about: str, columns: list[str]) -> list[str]:
    """The first lines of a validation report: the title with the trial and participant counts, who made it, the
    dataset, ``about`` (what the models get and the definitions), the run time, and the head of the measures'
    table with ``columns`` after its ``metric`` column."""
    return [
        f"# {title} ({summary['n_trials']} trials, {len(summary['participants'])} participants)",
        "",
        _made_by(summary),
        "",
        f"Dataset: `{summary['dataset']}`. {about} Run time {summary.get('runtime_s', float('nan')):.0f} s.",
        "",
        "| metric | " + " | ".join(columns) + " |",
        "|---" * (len(columns) + 1) + "|",
    ]


def metric_rows(agg: dict[str, dict[str, float]], models: list[str]) -> list[tuple[str, str, list[str]]]:
    """(metric, label, the models' cells) for each labelled measure some model has ("-" where one has not; a
    measure none has, e.g. the chosen end posture outside --from-hand, is left out)."""
    return [
        (metric, label, [_number(agg[m][metric]) if metric in agg.get(m, {}) else "-" for m in models])
        for metric, label in _LABELS.items()
        if any(metric in agg.get(m, {}) for m in models)
    ]


def _number(value: float) -> str:
    return "0" if abs(value) < 1e-9 else f"{value:.3g}"


def _headline(summary: dict[str, Any], measures: Sequence[str]) -> list[str]:
    """The four headline measures per model, which model is closest per measure, and who beats minimum jerk."""
    agg, beats = summary["aggregate"], summary.get("beats_minimum_jerk", {})
    lines = [
        "",
        f"## Headline: the {_COUNT.get(len(measures), len(measures))} measures against minimum jerk in joint space",
        "",
        "| model | "
        + " | ".join(_LABELS[m] for m in measures)
        + f" | beats minimum_jerk_joint on all {_COUNT.get(len(measures), len(measures))} |",
        "|---" * (len(measures) + 2) + "|",
    ]
    for model in summary["models"]:
        verdict = "(reference)" if model == "minimum_jerk_joint" else ("yes" if beats[model]["all"] else "no")
        lines.append(f"| {model} | " + " | ".join(_number(agg[model][m]) for m in measures) + f" | {verdict} |")
    lines += [""] + [f"- Closest to the humans in {_LABELS[m]}: **{summary['closest'][m]}**." for m in measures]
    return lines


def _preset_section(summary: dict[str, Any], name: str) -> list[str]:
    preset = summary["preset"]
    provenance = preset.get("provenance", {})
    objective = provenance.get("objective", {})
    overlap = set(provenance.get("participants", [])) & set(summary["participants"])
    sigma = ", ".join(f"{group} {value:.3g}" for group, value in preset["sigma"].items())
    return [
        "",
        f"## {name}: the preset, applied untouched (nothing fitted on this folder)",
        "",
        f"- Source `{preset['source']}`: sigma {sigma}; velocity weight {preset['velocity_weight']:.3g}; "
        f"acceleration factor {preset['acceleration_factor']:.3g}; lag {1e3 * preset['lag']:.0f} ms; settling "
        f"fraction {preset['settle_fraction']:.3f}.",
        f"- Fitted on {', '.join(provenance.get('participants', ['?']))} ({provenance.get('n_trials', '?')} "
        f"trials), mvreach {provenance.get('package_version', '?')}, {provenance.get('date', '?')}: "
        f"`{provenance.get('command', '?')}`; objective {objective.get('value', float('nan')):.4f} "
        f"(start {objective.get('start_value', float('nan')):.4f}).",
        f"- {len(overlap)} of the {len(summary['participants'])} participants validated here were used to fit "
        "it" + (": its figures are in-sample; `mvreach_human_cv` gives fold-out ones." if overlap else "."),
    ]


def _preset_cv_section(summary: dict[str, Any], name: str) -> list[str]:
    lines = [
        "",
        f"## {name}: the preset fitted on other participants (participant-split cross-validation)",
        "",
        "Every fold's fit starts from the fixed defaults of `mvreach.human.fit` (not from the shipped preset); "
        "each participant is evaluated exactly once, by the fit of the folds that exclude it.",
        "",
    ]
    for fold, c in summary["preset_cv"].items():
        p = c["parameters"]
        sigma = "/".join(f"{value:.3g}" for value in p["sigma"].values())
        lines.append(
            f"- {fold}: train {', '.join(c['train'])} -> test {', '.join(c['test'])}: sigma (shoulder/elbow/distal) "
            f"{sigma}, velocity weight {p['velocity_weight']:.3g}, acceleration factor "
            f"{p['acceleration_factor']:.3g}, lag {1e3 * p['lag']:.0f} ms, settling fraction "
            f"{p['settle_fraction']:.3f}; train objective {c['start_objective']:.3f} -> {c['train_objective']:.4f} "
            f"in {c['evaluations']} evaluations ({c['runtime_s']:.0f} s)"
        )
    return lines


def _made_by(summary: dict[str, Any]) -> str:
    made = summary.get("provenance", {})
    return (
        f"Made by mvreach {made.get('mvreach_version', '?')} on {made.get('date', '?')}: `{made.get('command', '?')}`."
    )


def format_report(summary: dict[str, Any]) -> str:
    """Markdown report of a :func:`~mvreach.evaluation.validation.run_validation` summary: per metric the medians of
    every model and the humans, the model closest to the humans, and where the data and the paper disagree."""
    agg, human, models, trials = summary["aggregate"], summary["human"], summary["models"], summary["trials"]
    warned = sum(any("SigmaRangeWarning" in note for note in t["notes"]) for t in trials)
    about = (
        "Medians over trials; human = the recordings. Definitions: `mvreach.evaluation.trial_measures` (measures), "
        "`mvreach.evaluation.validation` (models)."
    )
    lines = report_head(summary, "mvreach vs recorded human reaches", about, ["human", *models, "closest"])
    for metric, label, cells in metric_rows(agg, models):
        lines.append(
            f"| {label} | {f'{human[metric]:.3g}' if metric in human else '-'} | "
            + " | ".join(cells)
            + f" | {summary['closest'].get(metric, '-')} |"
        )
    lines += _headline(summary, HEADLINE_MEASURES)
    if summary.get("preset"):
        lines += _preset_section(summary, HUMAN)
    if summary.get("preset_cv"):
        lines += _preset_cv_section(summary, HUMAN_CV)
    mv = agg.get("mvreach", {})
    lines += [
        "",
        "## Where the data and the paper disagree",
        "",
        f"- The human hand speed peaks early, at a median {human['peak_time_ratio']:.2f} of the movement "
        f"(recorded fingertip; {human['peak_time_ratio_fk']:.2f} for FK of the recorded angles). The paper "
        f"tunes sigma towards a peak at 0.5 (J_vel, section 2.4); mvreach (sigma auto) peaks at "
        f"{mv.get('peak_time_ratio', float('nan')):.2f}, minimum jerk at 0.5 by construction.",
        f"- The shoulder leads the elbow: human shoulder speed peaks at {human['shoulder_peak_time_ratio']:.2f}, "
        f"elbow at {human['elbow_peak_time_ratio']:.2f} of T; mvreach {mv.get('shoulder_peak_time_ratio', 0):.2f}"
        f" and {mv.get('elbow_peak_time_ratio', 0):.2f}.",
        f"- Hand paths are not straight lines: median max deviation / chord {human['max_deviation_ratio']:.3f} "
        f"(a straight minimum-jerk hand path has 0).",
        f"- FK of the recorded angles on the idealised HumanArm reproduces the recorded fingertip to a median "
        f"{human['fk_fingertip_rmse_mm']:.0f} mm RMS after the per-trial rigid registration (rotation median "
        f"{human['fk_registration_angle_deg']:.0f} deg; {human['fk_fingertip_rmse_start_mm']:.0f} mm with start "
        f"points translated only); chord {human['fk_chord_mm']:.0f} mm vs {human['chord_mm']:.0f} mm recorded. "
        "The angles are cluster rotations relative to a static pose that is not the idealised straight arm, "
        "and the scapula angles are not in the 7-DOF arm, so hand-path metrics against the fingertip include "
        "this kinematic error; `hand_path_rmse_fk_mm` removes it.",
        f"- sigma='auto' gives nearly uniform variance scale factors here (median per joint "
        f"{', '.join(f'{v:.3f}' for v in np.median([t['sigma'] for t in trials], axis=0))}); the paper's table "
        f"was fitted on 0.5 rad moves, and {warned} of {len(trials)} trials have shoulder-elbow amplitudes "
        "outside its range (SigmaRangeWarning; its values are used as they are).",
        f"- {sum(t['human']['outside_limits_deg'] > 0 for t in trials)} of {len(trials)} recordings leave "
        f"HumanArm's anatomical joint ranges (median excursion {human['outside_limits_deg']:.1f} deg); the "
        "validation arms use +-180 deg limits so that every recorded posture is accepted.",
        f"- aim='paper' stops short of the recorded end posture: median end error "
        f"{agg.get('mvreach_paper', {}).get('end_error_deg', float('nan')):.1f} deg.",
        f"- Movement / settling split: t_f = {1 - summary['settings']['settle_fraction']:.3f} T, settling "
        f"{summary['settings']['settle_fraction']:.3f} T (the paper's 0.8 s + 0.3 s). Human windows start and "
        "end at 5 % of peak speed, not at rest; every model starts and ends at rest.",
    ]
    if summary["calibration"]:
        lines += ["", "## Calibration (fitted on half the participants, tested on the other half)", ""]
        for fold, c in summary["calibration"].items():
            lines.append(
                f"- {fold}: train {', '.join(c['train'])} -> test {', '.join(c['test'])}: shoulder sigma "
                f"{c['shoulder_sigma']:g}, distal sigma {c['distal_sigma']:g}, velocity weight "
                f"{c['velocity_weight']:g}, settling fraction "
                f"{c['settle_fraction']:.3f} (train mean joint RMSE {c['train_mean_joint_rmse_deg']:.2f} deg)"
            )
        cal, grid = agg.get(CALIBRATED, {}), CALIBRATION_GRID
        values = "; ".join(f"{key} " + ", ".join(f"{v:.3g}" for v in options) for key, options in grid.items())
        mj = agg.get("minimum_jerk_joint", {})
        lines.append(
            f"- Grid: {values}; objective: mean joint RMSE of the training trials. On the test participants "
            f"the joint RMSE is {cal.get('joint_rmse_deg', float('nan')):.2f} deg (mvreach "
            f"{mv.get('joint_rmse_deg', float('nan')):.2f}, minimum jerk in joint space "
            f"{mj.get('joint_rmse_deg', float('nan')):.2f}); its hand speed peaks at "
            f"{cal.get('peak_time_ratio', float('nan')):.2f} of T (human {human['peak_time_ratio']:.2f}) and "
            f"its shoulder / elbow speeds at {cal.get('shoulder_peak_time_ratio', float('nan')):.2f} / "
            f"{cal.get('elbow_peak_time_ratio', float('nan')):.2f} (human "
            f"{human.get('shoulder_peak_time_ratio', float('nan')):.2f} / "
            f"{human.get('elbow_peak_time_ratio', float('nan')):.2f}). A value chosen on the edge of the "
            "grid means the optimum may lie beyond it. The fitted distal sigma is above the paper's range "
            "(0, 0.5]."
        )
    lines += ["", "## Joint RMSE [deg] by task (F = forward, A = across)", ""]
    for task, table in summary["aggregate_by_task"].items():
        lines.append(f"- {task}: " + ", ".join(f"{m} {v['joint_rmse_deg']:.2f}" for m, v in table.items()))
    if summary["skipped"]:
        lines += ["", "## Skipped", ""] + [f"- {note}" for note in summary["skipped"]]
    return "\n".join(lines) + "\n"


def summary_table(summary: dict[str, Any], measures: Sequence[str] = HEADLINE_MEASURES) -> str:
    """A short plain-text table of a :func:`~mvreach.evaluation.validation.run_validation` summary: one row per model,
    one column per measure (each against the recorded humans), the medians of ``summary["aggregate"]``.

    Parameters
    ----------
    summary : dict
        The summary (as written to summary.json).
    measures : sequence of str
        The measures, as named in summary.json; default
        :data:`~mvreach.evaluation.validation_summary.HEADLINE_MEASURES`.

    Returns
    -------
    str
        A title line and the aligned table, each line ending in a newline.
    """
    agg = summary["aggregate"]
    rows = [["model", *measures]]
    rows += [[model, *(_number(agg[model][m]) if m in agg.get(model, {}) else "-" for m in measures)]
             for model in summary["models"]]  # fmt: skip
    widths = [max(len(row[k]) for row in rows) for k in range(len(rows[0]))]
    lines = [f"medians over {summary['n_trials']} trials (all measures: summary.json, report.md):"]
    for row in rows:
        cells = [row[0].ljust(widths[0]), *(cell.rjust(width) for cell, width in zip(row[1:], widths[1:], strict=True))]
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines) + "\n"
