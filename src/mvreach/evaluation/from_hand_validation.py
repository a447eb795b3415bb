"""``mvreach validate-human --from-hand``: the models given the hand target instead of the recorded end posture.

Every model gets what a user has (:mod:`mvreach.evaluation.from_hand`): the start posture, the hand target (the
forward kinematics of the recorded end posture on the participant-sized arm), the recorded time T or, with
``natural_duration``, the natural duration (:func:`mvreach.planning.natural_duration.natural_duration`), and
with ``with_orientation`` the recorded end orientation of the hand. The measures are those of
:func:`~mvreach.evaluation.trial_measures.compare_trial` plus ``end_posture_rmse_deg``: the RMS over the joints of
the posture the model chose minus the recorded end posture [deg]. Two checks are counted in the summary's
``from_hand.checks``: the hand lands on the target (to :data:`LANDING_TOLERANCE`) and no trial is refused (a
model raising ``ValueError`` on a trial, e.g. an unreachable target, refuses it).

``mvreach_human_cv``: per participant fold (:func:`~mvreach.evaluation.validation.participant_folds`), the posture
model (``fit_posture``, :func:`mvreach.human.posture_fit.fit_posture_model`), the preset
(:func:`mvreach.human.fit.fit_preset` from its fixed defaults, as ``mvreach_human_cv`` of the ordinary
validation) and, with ``natural_duration``, the duration model (:func:`~mvreach.human.duration_fit
.fit_duration_model`) are fitted on the trials of the other folds only, and the fold's trials are planned with
them. The participants every fit was given are recorded (``preset_cv[fold]["posture_fitted_on"]``, ...).

With ``natural_duration`` the untouched models take the preset's duration model (its ``duration``) when it has
one; otherwise every model takes the duration model fitted without the trial's fold (noted in the summary).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from mvreach._checks import count
from mvreach.evaluation.duration_cv import cross_validate_durations, duration_cases
from mvreach.evaluation.from_hand import (
    FromHandModel,
    FromHandMovement,
    HandTargetView,
    from_hand_models,
    model_posture,
    nearest_posture,
    posture_rule,
)
from mvreach.evaluation.from_hand_report import format_from_hand_report
from mvreach.evaluation.mvreach_models import PresetLaw
from mvreach.evaluation.trial_measures import TrialResult, compare_trial
from mvreach.evaluation.validation import participant_folds
from mvreach.evaluation.validation_summary import (
    DEFAULT_PRESET_FOLDS,
    FROM_HAND_MEASURES,
    HUMAN_CV,
    json_safe,
    summary_head,
)
from mvreach.human.duration_fit import fit_duration_model
from mvreach.human.fit import DEFAULT_EVALUATIONS, fit_preset, prepare_trial
from mvreach.human.posture_fit import fit_posture_model
from mvreach.human.recordings import Trial, open_recordings
from mvreach.human.usable import load_usable_trials
from mvreach.planning.natural_duration import DurationModel, natural_duration
from mvreach.planning.preset import Preset, load_preset

__all__ = ["LANDING_TOLERANCE", "run_from_hand_validation"]

#: Largest accepted distance [m] between the hand at the end of a plan and the target.
LANDING_TOLERANCE = 1e-6


def _duration_rule(model: DurationModel | None) -> Callable[[FromHandMovement], float] | None:
    """The time a from-hand model gets: the natural duration of ``model`` (None: the recorded time)."""
    if model is None:
        return None
    return lambda given: natural_duration(model, given.arm, given.start, None, given.hand_target)


def _run_models(trial: Trial, views: Sequence[HandTargetView], refused: list[dict[str, str]]) -> TrialResult | None:
    """The trial's result with every view that plans it, ``end_posture_rmse_deg`` added; refusals in ``refused``."""
    laws = {view.name: view for view in views}
    try:
        result, _ = compare_trial(trial, laws, baselines=False)
    except (ValueError, np.linalg.LinAlgError):
        result = None
        for view in views:  # one by one: which model refuses, and the others' results
            try:
                single, _ = compare_trial(trial, {view.name: view}, baselines=False)
            except (ValueError, np.linalg.LinAlgError) as error:
                refused.append({"trial": trial.id.name, "model": view.name, "reason": str(error)})
                continue
            result = single if result is None else replace(result, models={**result.models, **single.models})
    if result is None:
        return None
    models = dict(result.models)
    for view in views:
        if view.name in models:
            check = view.checks[trial.id.name]
            models[view.name] = {
                **models[view.name],
                "end_posture_rmse_deg": float(np.degrees(np.sqrt(np.mean((check.end - trial.q[-1]) ** 2)))),
                "landing_error_m": check.landing_error,
                **({"orientation_error_rad": check.orientation_error} if view.with_orientation else {}),
            }
    return replace(result, models=models)


def _merge(results: list[TrialResult], index: int, extra: TrialResult | None) -> None:
    if extra is not None:
        results[index] = replace(results[index], models={**results[index].models, **extra.models})


def run_from_hand_validation(
    data_dir: str | Path,
    out_dir: str | Path,
    progress: bool = True,
    limit: int | None = None,
    preset: str | Path | Preset = "human",
    preset_folds: int = DEFAULT_PRESET_FOLDS,
    fit_evaluations: int | None = None,
    natural_durations: bool = False,
    with_orientation: bool = False,
    command: str | None = None,
    fit_posture: Callable[[list[Trial]], Any] = fit_posture_model,
    fit_law: Callable[..., Any] = fit_preset,
) -> dict[str, Any]:
    """Run the from-hand validation (module docstring); write summary.json and report.md in ``out_dir``.

    Parameters
    ----------
    data_dir, out_dir, progress, limit, preset, preset_folds, fit_evaluations, command
        As in :func:`~mvreach.evaluation.validation.run_validation` (``preset`` is required here).
    natural_durations : bool
        Plan at the natural duration instead of the recorded time.
    with_orientation : bool
        Give the models the recorded end orientation of the hand too.
    fit_posture : callable
        trials -> the posture model of ``mvreach_human_cv`` (:func:`mvreach.human.posture_fit.fit_posture_model`;
        a result of None: the nearest IK posture).
    fit_law : callable
        The preset fit (:func:`mvreach.human.fit.fit_preset`; tests pass a cheap spy).

    Returns
    -------
    dict
        The summary: the keys of the ordinary validation's, and ``from_hand`` (settings, ``checks``: refused
        trials, landing errors per model; ``duration_cv``: the duration models' cross-validation).
    """
    started = time.perf_counter()
    if count("preset_folds", preset_folds) == 1:
        raise ValueError(f"preset_folds must be 0 (no cross-validation) or an integer >= 2, got {preset_folds!r}")
    chosen = load_preset(preset)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    recordings = open_recordings(data_dir)
    names = recordings.trials[:limit] if limit else recordings.trials
    loaded, unusable = load_usable_trials(recordings, tqdm(names, desc="load", unit="trial", disable=not progress))
    skipped = [*recordings.notes, *unusable]
    if not loaded:
        raise ValueError(f"{data_dir}: no trial could be compared: {skipped[:3]}")
    people = sorted({trial.id.participant for trial in loaded})
    notes: list[str] = []
    if preset_folds > len(people):
        notes.append(f"{HUMAN_CV} left out: {len(people)} participant(s), fewer than preset_folds = {preset_folds}")
        preset_folds = 0
    folds = participant_folds(people, preset_folds) if preset_folds else []
    fold_durations: dict[str, DurationModel] = {}
    if natural_durations and folds:
        for test in folds:
            fitted = fit_duration_model([t for t in loaded if t.id.participant not in test])
            fold_durations.update(dict.fromkeys(test, fitted))
    shipped_duration = chosen.duration if natural_durations else None
    if natural_durations and shipped_duration is None:
        if not fold_durations:
            raise ValueError("natural_durations: the preset has no duration model and there are no folds to fit one")
        notes.append("the preset has no duration model: every model takes the one fitted without the trial's fold")
    human_rule, posture_note = posture_rule(chosen.posture)
    if posture_note:
        notes.append(f"mvreach_human: {posture_note}")
    models = from_hand_models(chosen, human_rule)
    refused: list[dict[str, str]] = []
    results: list[TrialResult] = []
    kept: list[Trial] = []
    for trial in tqdm(loaded, desc="validate-human --from-hand", unit="trial", disable=not progress):
        duration = shipped_duration or fold_durations.get(trial.id.participant)
        views = [HandTargetView(m, with_orientation, _duration_rule(duration)) for m in models]
        result = _run_models(trial, views, refused)
        if result is not None:
            results.append(result)
            kept.append(trial)
    if not results:
        raise ValueError(f"{data_dir}: every model refused every trial: {refused[:3]}")
    names_order = tuple(m.name for m in models)
    preset_cv: dict[str, Any] = {}
    if folds:
        prepared = [prepare_trial(trial) for trial in kept]
        for k, test in enumerate(folds):
            train = [t for t in kept if t.id.participant not in test]
            train_people = sorted({t.id.participant for t in train})
            posture_model = fit_posture(train)
            law = fit_law(
                [p for p, t in zip(prepared, kept, strict=True) if t.id.participant not in test],
                max_evaluations=fit_evaluations or DEFAULT_EVALUATIONS,
                progress=progress,
                command=f"mvreach validate-human --from-hand (participant fold {k + 1} of {len(folds)})",
            )
            rule = nearest_posture if posture_model is None else model_posture(posture_model)
            model = FromHandModel(HUMAN_CV, rule, PresetLaw(law.preset, name=HUMAN_CV))
            duration = fold_durations.get(test[0]) if natural_durations else None
            for i, trial in enumerate(kept):
                if trial.id.participant in test:
                    view = HandTargetView(model, with_orientation, _duration_rule(duration))
                    _merge(results, i, _run_models(trial, [view], refused))
            parameters = law.preset.as_dict()
            preset_cv[f"fold{k + 1}"] = {
                "train": train_people,
                "test": list(test),
                "posture_fitted_on": train_people if posture_model is not None else [],
                "fitted_on": list(law.preset.provenance.get("participants", [])),
                "duration_fitted_on": sorted(fold_durations[test[0]].provenance["participants"])
                if natural_durations else [],
                "parameters": {key: parameters[key] for key in ("sigma", "velocity_weight", "acceleration_factor",
                                                                "lag", "settle_fraction")},
                "train_objective": law.objective,
                "start_objective": law.start_objective,
                "evaluations": law.evaluations,
                "runtime_s": law.runtime_s,
            }  # fmt: skip
        names_order = (*names_order, HUMAN_CV)
    landing = {name: [r.models[name]["landing_error_m"] for r in results if name in r.models] for name in names_order}
    checks = {
        "landing_tolerance_m": LANDING_TOLERANCE,
        "max_landing_error_m": {name: float(max(v)) if v else float("nan") for name, v in landing.items()},
        "max_orientation_error_rad": {
            name: float(
                max(
                    (r.models[name]["orientation_error_rad"] for r in results if name in r.models), default=float("nan")
                )
            )
            for name in names_order
        }
        if with_orientation
        else {},
        "trials_off_target": {name: int(sum(e > LANDING_TOLERANCE for e in v)) for name, v in landing.items()},
        "trials_planned": {name: len(v) for name, v in landing.items()},
        "refused": refused,
        "n_refused": len(refused),
        "n_trials_refused": len({r["trial"] for r in refused}),
    }
    duration_table: dict[str, Any] = {}
    if preset_folds:
        try:
            duration_table = cross_validate_durations(duration_cases(kept), preset_folds)
        except ValueError as error:  # too few trials to fit a fold
            notes.append(f"no duration cross-validation: {error}")
    summary: dict[str, Any] = {
        **summary_head(command, data_dir, results, people, names_order, FROM_HAND_MEASURES),
        "preset": {"source": str(preset) if not isinstance(preset, Preset) else "given", **chosen.as_dict()},
        "preset_cv": preset_cv,
        "from_hand": {
            "with_orientation": with_orientation,
            "natural_duration": natural_durations,
            "checks": checks,
            "duration_cv": duration_table,
        },
        "skipped": skipped,
        "notes": notes,
        "settings": {"limit": limit, "preset_folds": preset_folds, "fit_evaluations": fit_evaluations,
                     "from_hand": True, "natural_duration": natural_durations,
                     "with_orientation": with_orientation},
        "trials": [r.as_dict() for r in results],
    }  # fmt: skip
    summary["runtime_s"] = time.perf_counter() - started
    (out / "summary.json").write_text(json.dumps(json_safe(summary), indent=1))
    (out / "report.md").write_text(format_from_hand_report(summary))
    return summary
