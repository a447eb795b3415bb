"""Model vs human vs minimum jerk on recorded reaches: per-trial metrics, summary, figures and report.

Per trial (:func:`compare_trial`) the start and end postures are the first and last rows of the authors' angle
file and the recorded time T is its length ``(N - 1) / rate``. The models, all on a HumanArm sized to the participant
(:meth:`~mvreach.human.recordings.Trial.arm`) and sampled at the recording's rate:

* ``mvreach``: :func:`mvreach.reach` with ``sigma="auto"`` (the paper's 7-DOF mapping), lands on the end posture;
* ``mvreach_paper``: the same with ``aim="paper"`` (aims at the end posture and stops short of it);
* ``minimum_jerk_joint`` / ``minimum_jerk_hand``: :mod:`mvreach.human.minimum_jerk`;
* ``mvreach_human``: the shipped preset (:func:`mvreach.planning.preset.load_preset`, ``"human"``) or a given one,
  applied untouched: nothing is fitted on the folder being validated;
* ``mvreach_human_cv``: the preset's own fold-out figures: its parameters are fitted
  (:func:`mvreach.human.fit.fit_preset`, from fixed defaults) on the participants of all folds but one and
  evaluated on that one; the participants (sorted ids) are split into :data:`DEFAULT_PRESET_FOLDS` contiguous
  folds, so every participant is evaluated exactly once;
* ``mvreach_calibrated`` (optional): the joint-RMSE grid calibration of :mod:`mvreach.evaluation.calibration`,
  fitted on half the participants and evaluated on the other half (two folds).

Movement / settling split: the model's movement time is ``t_f = (1 - f) T`` and its settling phase
``T_s = f T``; ``f = 0.3 / 1.1`` (the paper's 0.8 s movement + 0.3 s settling, section 4.1) for ``mvreach``,
fitted for the presets, so the model's whole motion spans the recorded time.

The measures (joint RMSE, speed R^2, peak-time error, hand path RMSE after a rigid registration, ...) are
defined in :mod:`mvreach.evaluation.trial_measures`, which compares one trial; this module runs the folders, the
cross-validations, the medians, the figures and the report.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from mvreach._checks import count
from mvreach.evaluation.calibration import calibrate
from mvreach.evaluation.model_set import validation_laws
from mvreach.evaluation.movement import Model
from mvreach.evaluation.mvreach_models import DEFAULT_SETTLE_FRACTION, PresetLaw
from mvreach.evaluation.trial_measures import TrialCurves, TrialResult, compare_trial
from mvreach.evaluation.validation_report import format_report
from mvreach.evaluation.validation_summary import (
    CALIBRATED,
    DEFAULT_PRESET_FOLDS,
    HUMAN,
    HUMAN_CV,
    MODELS,
    json_safe,
    summary_head,
)
from mvreach.human.fit import DEFAULT_EVALUATIONS, fit_preset, prepare_trial
from mvreach.human.recordings import Trial, open_recordings
from mvreach.human.usable import load_usable
from mvreach.metrics.agreement import GRID_SIZE
from mvreach.planning.preset import Preset, load_preset

__all__ = ["participant_folds", "run_validation"]


def _add_model(
    loaded: list[Trial],
    results: list[TrialResult],
    curves: dict[str, TrialCurves],
    indices: list[int],
    name: str,
    law: Model,
) -> None:
    """Run model ``name`` on the trials ``indices`` and add its metrics and curves to theirs (in place)."""
    for i in indices:
        extra, curve = compare_trial(loaded[i], {name: law}, baselines=False)
        results[i] = replace(results[i], models={**results[i].models, name: extra.models[name]})
        for kind in ("q", "hand", "speed"):
            getattr(curves[results[i].name], kind)[name] = getattr(curve, kind)[name]


def _cross_calibrate(
    loaded: list[Trial], results: list[TrialResult], curves: dict[str, TrialCurves], people: list[str], progress: bool
) -> dict[str, Any]:
    """Two folds split by participant (sorted ids, first half / second half): fit on one, add the fitted model
    to the results and curves of the other (in place). Returns the fitted settings per fold."""
    folds = [people[: len(people) // 2], people[len(people) // 2 :]]
    calibration = {}
    for fold, (train, test) in enumerate([(folds[0], folds[1]), (folds[1], folds[0])]):
        law, score = calibrate([loaded[i] for i, r in enumerate(results) if r.participant in train], progress)
        sigma = law.sigma if isinstance(law.sigma, tuple) else (float("nan"),)
        calibration[f"fold{fold + 1}"] = {
            "train": train,
            "test": test,
            "train_mean_joint_rmse_deg": score,
            "shoulder_sigma": sigma[0],
            "distal_sigma": sigma[-1],
            "velocity_weight": law.velocity_weight,
            "settle_fraction": law.settle_fraction,
        }
        _add_model(
            loaded, results, curves, [i for i, r in enumerate(results) if r.participant in test], CALIBRATED, law
        )
    return calibration


def participant_folds(people: list[str], folds: int) -> list[list[str]]:
    """Sorted participant ids split into ``folds`` contiguous groups of (nearly) equal size."""
    ordered = sorted(people)
    bounds = np.linspace(0, len(ordered), folds + 1).round().astype(int)
    return [ordered[bounds[k] : bounds[k + 1]] for k in range(folds)]


def _cross_validate_preset(
    loaded: list[Trial],
    results: list[TrialResult],
    curves: dict[str, TrialCurves],
    people: list[str],
    folds: int,
    evaluations: int | None,
    progress: bool,
) -> dict[str, Any]:
    """Fit the preset on all folds but one and add it as :data:`HUMAN_CV` to that fold's trials (in place).

    Every fit starts from :data:`mvreach.human.fit.DEFAULT_START` (never from a shipped preset). Returns the
    fitted parameters, training objective and medians per fold.
    """
    prepared_trials = [prepare_trial(trial) for trial in loaded]
    report: dict[str, Any] = {}
    for k, test in enumerate(participant_folds(people, folds)):
        train = [person for person in people if person not in test]
        fit = fit_preset(
            [prepared for prepared, r in zip(prepared_trials, results, strict=True) if r.participant in train],
            max_evaluations=evaluations or DEFAULT_EVALUATIONS,
            progress=progress,
            command=f"mvreach validate-human (participant fold {k + 1} of {folds})",
        )
        parameters = fit.preset.as_dict()
        report[f"fold{k + 1}"] = {
            "train": train,
            "test": test,
            "fitted_on": fit.preset.provenance["participants"],
            "parameters": {key: parameters[key] for key in ("sigma", "velocity_weight", "acceleration_factor",
                                                            "lag", "settle_fraction")},
            "train_objective": fit.objective,
            "start_objective": fit.start_objective,
            "train_medians": fit.medians,
            "train_medians_minimum_jerk_joint": fit.reference_medians,
            "evaluations": fit.evaluations,
            "runtime_s": fit.runtime_s,
        }  # fmt: skip
        indices = [i for i, r in enumerate(results) if r.participant in test]
        _add_model(loaded, results, curves, indices, HUMAN_CV, PresetLaw(fit.preset))
    return report


def run_validation(
    data_dir: str | Path,
    out_dir: str | Path,
    progress: bool = True,
    sigma: float | str = "auto",
    settle_fraction: float = DEFAULT_SETTLE_FRACTION,
    calibrated: bool = True,
    figures: bool = True,
    limit: int | None = None,
    preset: str | Path | Preset | None = "human",
    preset_folds: int = DEFAULT_PRESET_FOLDS,
    fit_evaluations: int | None = None,
    command: str | None = None,
) -> dict[str, Any]:
    """Compare the models with every trial of a ue-adl-layout folder; write summary.json, report.md, figures.

    Parameters
    ----------
    data_dir : path
        The recordings' folder, either layout (e.g. participants.csv, raw/, angles/, static/); trials are discovered
        from file names.
    out_dir : path
        Output folder (created): ``summary.json``, ``report.md`` and PNG figures.
    progress : bool
        Show tqdm progress bars.
    sigma : float or "auto"
        Variance scale factor of the ``mvreach`` and ``mvreach_paper`` models.
    settle_fraction : float
        Share of the recorded time given to the settling phase of those two models.
    calibrated : bool
        Also fit and evaluate ``mvreach_calibrated`` (two folds split by participant; needs >= 2 participants).
    figures : bool
        Write the PNG figures.
    limit : int, optional
        Use only the first ``limit`` trials (quick looks; the summary says so).
    preset : str, path, Preset or None
        The ``mvreach_human`` model: a shipped preset name, a preset JSON file or a Preset; None leaves it out.
    preset_folds : int
        Participant folds of ``mvreach_human_cv`` (>= 2, at most the number of participants; 0 leaves it out).
    fit_evaluations : int, optional
        Objective evaluations of each fold's fit (default :data:`mvreach.human.fit.DEFAULT_EVALUATIONS`).
    command : str, optional
        The command recorded in the summary's ``provenance`` and the report (default: this process's command line).

    Returns
    -------
    dict
        The summary written to ``summary.json`` (keys ``provenance`` (version, date, command), ``trials``,
        ``aggregate`` [model][metric] medians, ``human`` medians, ``aggregate_by_task``, ``closest``,
        ``beats_minimum_jerk``, ``calibration``, ``preset``, ``preset_cv``, ``skipped``, ``settings``).
    """
    started = time.perf_counter()
    if count("preset_folds", preset_folds) == 1:
        raise ValueError(f"preset_folds must be 0 (no cross-validation) or an integer >= 2, got {preset_folds!r}")
    chosen = None if preset is None else load_preset(preset)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    recordings = open_recordings(data_dir)
    names = recordings.trials[:limit] if limit else recordings.trials
    laws = validation_laws(sigma, settle_fraction, chosen)
    loaded: list[Trial] = []
    results: list[TrialResult] = []
    curves: dict[str, TrialCurves] = {}
    skipped = list(recordings.notes)
    for trial_id in tqdm(names, desc="validate-human", unit="trial", disable=not progress):
        try:
            trial = load_usable(recordings, trial_id)  # the rule compare --ue-adl and fit-preset apply too
            result, curve = compare_trial(trial, laws)
        except (ValueError, FileNotFoundError, np.linalg.LinAlgError) as error:
            skipped.append(f"{trial_id.name}: {error}")
            continue
        loaded.append(trial)
        results.append(result)
        curves[result.name] = curve
    if not results:
        raise ValueError(f"{data_dir}: no trial could be compared: {skipped[:3]}")
    people = sorted({r.participant for r in results})
    notes = []
    if preset_folds > len(people):
        notes.append(f"{HUMAN_CV} left out: {len(people)} participant(s), fewer than preset_folds = {preset_folds}")
        preset_folds = 0
    models = MODELS + ((HUMAN,) if chosen is not None else ())
    calibration = _cross_calibrate(loaded, results, curves, people, progress) if calibrated and len(people) > 1 else {}
    if calibration:
        models = (*models, CALIBRATED)
    preset_cv: dict[str, Any] = {}
    if preset_folds:
        preset_cv = _cross_validate_preset(loaded, results, curves, people, preset_folds, fit_evaluations, progress)
        models = (*models, HUMAN_CV)
    summary: dict[str, Any] = {
        **summary_head(command, data_dir, results, people, models),
        "calibration": calibration,
        "preset": {} if chosen is None else {"source": str(preset) if not isinstance(preset, Preset) else "given",
                                              **chosen.as_dict()},
        "preset_cv": preset_cv,
        "skipped": skipped,
        "notes": notes,
        "settings": {"sigma": sigma, "settle_fraction": settle_fraction, "grid_size": GRID_SIZE, "limit": limit,
                     "preset_folds": preset_folds, "fit_evaluations": fit_evaluations},
        "trials": [r.as_dict() for r in results],
    }  # fmt: skip
    if figures:
        from mvreach.plotting.human import (  # optional: the plot extra (matplotlib)
            plot_metric_distributions,
            plot_trial_overlay,
            representative_trials,
        )

        shown = (HUMAN, "minimum_jerk_joint") if chosen is not None else None
        summary["figures"] = []
        for name in representative_trials(results, model=HUMAN if chosen is not None else "mvreach"):
            figure_path = out / f"trial_{name}.png"
            plot_trial_overlay(curves[name], next(r for r in results if r.name == name), figure_path, models=shown)
            summary["figures"].append(figure_path.name)
        plot_metric_distributions(results, models, out / "metric_distributions.png")
        summary["figures"].append("metric_distributions.png")
    summary["runtime_s"] = time.perf_counter() - started
    (out / "summary.json").write_text(json.dumps(json_safe(summary), indent=1))
    (out / "report.md").write_text(format_report(summary))
    return summary
