"""Fit the posture model of :func:`mvreach.planning.natural_posture.natural_posture` on recorded reaches.

Each trial gives one example: the features of :func:`~mvreach.planning.posture_model.posture_features` (its
start posture ``q[0]`` and the hand target ``arm.fk(q[-1])`` on the participant-sized arm ``trial.arm()``) and
the recorded end posture ``q[-1]``. The task label and the participant are no inputs.

Per joint j, a ridge regression on the standardised features, with five penalties: on joint j's own start
angle (``own``), on the other start angles (``start``), on the target features (``target``), and, as multiples
of ``target``, on the hand's displacement from its start position (``displacement``) and on the start-angle x
target products (``cross``). Rather than choose one set (with 8 participants the choice follows noise: picked by
an inner cross-validation it did worse on held-out participants), the model averages the fits over the grid
:data:`OWN_GRID` x :data:`START_GRID` x :data:`TARGET_GRID` x :data:`DISPLACEMENT_GRID` x :data:`CROSS_GRID`.
The projection weight of joint j is ``1 / MSE_j``, the leave-one-participant-out mean squared error of the
averaged prediction of joint j, normalised to mean 1. So the whole fit sees only the trials it is given (fold
isolation) and is deterministic: trials are sorted by name, and the rest is linear algebra.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.human import HumanArm
from mvreach.human.recordings import Trial, open_recordings
from mvreach.human.usable import load_usable_trials
from mvreach.planning.posture_model import N_FEATURES, PostureModel, posture_features

#: Ridge penalties (on standardised features): on each joint's own start angle, on the other start angles,
#: and on the target features; on the displacement and on the products, as multiples of the target penalty.
#: The model is the average of the fits over all 243 combinations.
OWN_GRID: tuple[float, ...] = (1.0, 10.0, 100.0)
START_GRID: tuple[float, ...] = (100.0, 300.0, 1000.0)
TARGET_GRID: tuple[float, ...] = (3.0, 10.0, 30.0)
DISPLACEMENT_GRID: tuple[float, ...] = (3.0, 10.0, 30.0)
CROSS_GRID: tuple[float, ...] = (10.0, 30.0, 100.0)
#: Feature columns of :func:`~mvreach.planning.posture_model.posture_features`: the displacement and its
#: length, then the start-angle x target products.
_DISPLACEMENT, _CROSS = slice(17, 21), slice(21, 42)
#: What the fit minimises, for the provenance.
OBJECTIVE = (
    "ridge: squared error [rad^2] of the end posture plus the penalties, per joint, averaged over the penalty "
    "grid; projection weights 1 / leave-one-participant-out mean squared error of each joint's prediction"
)


@dataclass(frozen=True)
class Examples:
    """What the fit reads of the trials, sorted by trial name: features (N, 42), start and end postures (N, 7)
    [rad], hand targets (N, 3) [m], the participant-sized arms and the participant ids."""

    features: FloatArray
    starts: FloatArray
    ends: FloatArray
    targets: FloatArray
    arms: tuple[HumanArm, ...]
    people: tuple[str, ...]


def trial_examples(trials: Sequence[Trial]) -> Examples:
    """The :class:`Examples` of ``trials`` (sorted by name; ``ValueError`` if a name repeats)."""
    ordered = sorted(trials, key=lambda trial: trial.id.name)
    if len({trial.id.name for trial in ordered}) != len(ordered):
        raise ValueError("trials must not repeat a trial (two trials with the same name)")
    if not ordered:
        raise ValueError("trials must not be empty")
    arms = tuple(trial.arm() for trial in ordered)
    starts = np.array([trial.q[0] for trial in ordered], dtype=float)
    ends = np.array([trial.q[-1] for trial in ordered], dtype=float)
    targets = np.array([arm.fk(end) for arm, end in zip(arms, ends, strict=True)], dtype=float)
    lengths = np.array([arm.reach for arm in arms])
    mirrors = np.array([-1.0 if arm.side == "left" else 1.0 for arm in arms])
    hands = np.array([arm.fk(start) for arm, start in zip(arms, starts, strict=True)], dtype=float)
    features = posture_features(starts, targets, lengths, mirrors, hands)
    return Examples(features, starts, ends, targets, arms, tuple(trial.id.participant for trial in ordered))


def _standardise(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    mean = x.mean(axis=0)
    scale = x.std(axis=0)
    return mean, np.where(scale > 1e-12, scale, 1.0)


Penalty = tuple[float, float, float, float, float]


def _penalties(penalty: Penalty, n_features: int, n_joints: int) -> FloatArray:
    """Diagonal ridge penalties (J, F): ``own`` on joint j's own start angle, ``start`` on the other start
    angles, ``target`` on the target features, ``displacement * target`` on the displacement features and
    ``cross * target`` on the start x target products."""
    own, start, target, displacement, cross = penalty
    pens = np.full((n_joints, n_features), target)
    pens[:, _DISPLACEMENT] = displacement * target
    pens[:, _CROSS] = cross * target
    pens[:, :n_joints] = start
    pens[np.arange(n_joints), np.arange(n_joints)] = own
    return pens


def _ridge(x: FloatArray, y: FloatArray, penalty: Penalty) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Per-joint ridge on standardised ``x``: (mean, scale, coefficients (F, J), intercept (J,))."""
    mean, scale = _standardise(x)
    z = (x - mean) / scale
    intercept = y.mean(axis=0)
    gram, moment = z.T @ z, z.T @ (y - intercept)
    pens = _penalties(penalty, x.shape[1], y.shape[1])
    coefficients = np.empty((x.shape[1], y.shape[1]))
    for j in range(y.shape[1]):
        coefficients[:, j] = np.linalg.solve(gram + np.diag(pens[j]), moment[:, j])
    return mean, scale, coefficients, intercept


def _ensemble(x: FloatArray, y: FloatArray, grid: Sequence[Penalty]) -> tuple[FloatArray, ...]:
    """The average of the ridge fits over the penalty ``grid``: (mean, scale, coefficients (F, J), intercept).

    Every fit standardises ``x`` the same way and has the same intercept, so the average of the predictions
    is the prediction of the averaged coefficients."""
    fits = [_ridge(x, y, penalty) for penalty in grid]
    mean, scale, _, intercept = fits[0]
    coefficients = np.mean(np.array([fit[2] for fit in fits]), axis=0)
    return mean, scale, coefficients, intercept


def held_out_residuals(examples: Examples, grid: Sequence[Penalty]) -> FloatArray:
    """Predicted minus recorded end postures (N, 7) [rad], each trial predicted by the ensemble fitted without
    its participant (leave-one-participant-out)."""
    x, y = examples.features, examples.ends
    groups = np.array(examples.people)
    residuals = np.zeros_like(y)
    for person in sorted(set(examples.people)):
        test = groups == person
        mean, scale, coefficients, intercept = _ensemble(x[~test], y[~test], grid)
        residuals[test] = intercept + ((x[test] - mean) / scale) @ coefficients - y[test]
    return residuals


def fit_posture_model(
    trials: Sequence[Trial],
    own: Sequence[float] = OWN_GRID,
    start: Sequence[float] = START_GRID,
    target: Sequence[float] = TARGET_GRID,
    displacement: Sequence[float] = DISPLACEMENT_GRID,
    cross: Sequence[float] = CROSS_GRID,
    data: str = "shared/data/ue-adl",
) -> PostureModel:
    """The :class:`~mvreach.planning.posture_model.PostureModel` fitted on ``trials`` (see the module docstring).

    Parameters
    ----------
    trials : sequence of Trial
        Loaded trials of at least two participants (:func:`mvreach.human.usable.load_usable_trials`).
    own, start, target : sequence of float
        Ridge penalties (> 0) on each joint's own start angle, on the other start angles and on the target
        features; the model averages the fits over all their combinations (with ``displacement`` and ``cross``).
    displacement, cross : sequence of float
        Penalties (> 0) on the displacement features and on the start x target products, as multiples of the
        target penalty.
    data : str
        What the trials are, for the provenance.

    Returns
    -------
    PostureModel
        Bit-identical for the same trials (in any order).
    """
    named = (("own", own), ("start", start), ("target", target), ("displacement", displacement), ("cross", cross))
    grids = [_grid(name, values) for name, values in named]
    grid: list[Penalty] = list(itertools.product(*grids))  # type: ignore[arg-type]
    examples = trial_examples(list(trials))
    participants = sorted(set(examples.people))
    if len(participants) < 2:
        raise ValueError(
            f"trials must come from at least 2 participants (for the cross-validation), got {participants}"
        )
    x, y = examples.features, examples.ends
    squared = np.mean(held_out_residuals(examples, grid) ** 2, axis=0)
    inverse = 1.0 / np.maximum(squared, 1e-12)
    mean, scale, coefficients, intercept = _ensemble(x, y, grid)
    z = (x - mean) / scale
    provenance: dict[str, Any] = {
        "data": data,
        "participants": participants,
        "n_trials": int(x.shape[0]),
        "objective": OBJECTIVE,
        "held_out_prediction_rmse_deg": [float(np.degrees(np.sqrt(value))) for value in squared],
        "settings": {
            "penalty_grids": {name: values for (name, _), values in zip(named, grids, strict=True)},
            "weights_cross_validation": "leave-one-participant-out",
            "features": f"{N_FEATURES}: start posture, target / arm length (mirrored to the right side), its "
            "quadratic terms and distance, the hand's displacement from its start and its length, start x target",
            "penalties_of_displacement_and_cross": "multiples of the target penalty",
        },
    }
    return PostureModel(
        feature_mean=tuple(mean),
        feature_scale=tuple(scale),
        feature_low=tuple(z.min(axis=0)),
        feature_high=tuple(z.max(axis=0)),
        coefficients=tuple(tuple(row) for row in coefficients),
        intercept=tuple(intercept),
        weights=tuple(inverse / inverse.mean()),
        provenance=provenance,
    )


def _grid(name: str, values: Sequence[float]) -> list[float]:
    grid = [float(value) for value in values]
    if not grid or not all(math.isfinite(value) and value > 0.0 for value in grid):
        raise ValueError(f"{name} must be a non-empty sequence of finite numbers > 0, got {list(values)}")
    return grid


def fit_posture_folder(folder: str | os.PathLike[str]) -> PostureModel:
    """The posture model fitted on the usable trials of a UE-ADL folder (the shipped one: ``shared/data/ue-adl``).

    Loads them as ``validate-human`` does (:func:`mvreach.human.usable.load_usable_trials`) and records the folder's
    name and the trials left out in the provenance.
    """
    path = Path(folder)
    recordings = open_recordings(path)
    trials, skipped = load_usable_trials(recordings, recordings.trials)
    model = fit_posture_model(trials, data=path.name)
    provenance = {**model.provenance, "trials_left_out": list(skipped)}
    return replace(model, provenance=provenance)
