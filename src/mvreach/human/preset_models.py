"""The two models a preset carries beside the law's parameters, fitted on recorded reaches: the human posture of a
hand target (:func:`mvreach.human.posture_fit.fit_posture_model`) and the natural duration of a movement
(:func:`mvreach.human.duration_fit.fit_duration_model`).

Both fits are closed-form least squares: deterministic, bit for bit, and quick (seconds on the 160 trials of the
development set), so ``mvreach fit-preset DATA --only posture,duration`` refits them onto the shipped preset and
writes the shipped file again, byte for byte: the models' provenance holds the data, the command and the package
version, no date.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from mvreach._version import __version__
from mvreach.human.duration_fit import fit_duration_model
from mvreach.human.posture_fit import fit_posture_model
from mvreach.human.recordings import Trial
from mvreach.planning.preset import Preset

__all__ = ["PRESET_MODELS", "fit_preset_models"]

#: The models of a preset that :func:`fit_preset_models` fits, by name.
PRESET_MODELS: tuple[str, ...] = ("posture", "duration")
#: Fewest trials a natural duration is fitted on (its three coefficients).
MIN_DURATION_TRIALS = 3


def fit_preset_models(
    trials: Sequence[Trial],
    preset: Preset,
    models: Sequence[str] = PRESET_MODELS,
    command: str | None = None,
    data: str | None = None,
) -> Preset:
    """``preset`` with its ``models`` fitted on ``trials`` (the others kept as they are).

    Parameters
    ----------
    trials : sequence of Trial
        Usable trials (:func:`mvreach.human.usable.load_usable_trials`) of at least two participants.
    preset : Preset
        The preset whose law parameters (sigma, weights, lag, settling share) are kept.
    models : sequence of {"posture", "duration"}
        Which models to fit.
    command, data : str, optional
        The command line and the recordings' folder, recorded in each model's provenance.

    Returns
    -------
    Preset
        A new preset; ``preset`` itself is not changed. Trials of one participant fit no posture model (its
        weights are cross-validated by participant), fewer than :data:`MIN_DURATION_TRIALS` no duration: the
        preset then has none, and a note in its provenance says why.
    """
    unknown = [name for name in models if name not in PRESET_MODELS]
    if unknown:
        raise ValueError(f"models: unknown model {unknown[0]!r} (known: {', '.join(PRESET_MODELS)})")
    posture, duration = preset.posture, preset.duration
    notes = list(preset.provenance.get("notes", []))
    if "posture" in models and len({trial.id.participant for trial in trials}) < 2:
        posture = None  # not another people's model under this fit's name
        notes.append("no posture model: its fit needs trials of at least 2 participants (cross-validated by them)")
    elif "posture" in models:
        fitted = fit_posture_model(trials, data=data or "")
        posture = replace(fitted, provenance={**fitted.provenance, "command": command, "package_version": __version__})
    if "duration" in models and len(trials) < MIN_DURATION_TRIALS:
        duration = None
        notes.append(f"no natural duration: its fit needs at least {MIN_DURATION_TRIALS} trials (3 coefficients)")
    elif "duration" in models:
        duration = fit_duration_model(trials, command=command, data=data)
    provenance = {**preset.provenance, "notes": notes} if notes else dict(preset.provenance)
    return replace(preset, posture=posture, duration=duration, provenance=provenance)
