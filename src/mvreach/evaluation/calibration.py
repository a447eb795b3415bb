"""The ``mvreach_calibrated`` model: a grid search of law settings that minimises the joint RMSE.

One sigma for the three shoulder joints, one for the elbow, forearm and wrist, the velocity weight of D and
the settling fraction, chosen on a fixed grid (:data:`CALIBRATION_GRID`) by the mean joint RMSE of training
trials. It fits joint angles only (compare :mod:`mvreach.human.fit`, whose objective weighs all four measures).
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
from tqdm import tqdm

from mvreach.evaluation.mvreach_models import DEFAULT_SETTLE_FRACTION, LawSettings
from mvreach.human.recordings import Trial
from mvreach.metrics.agreement import resample, rmse

#: Joint RMSE [deg] charged to calibration settings whose motion cannot be computed (too short to land).
_FAILED_RMSE_DEG = 90.0
#: Calibration grid: sigma of the shoulder joints and of the other joints, velocity weight d_{n+i} / d_i,
#: settling fraction. The distal sigma may exceed the paper's (0, 0.5]: the data ask for slower distal joints.
CALIBRATION_GRID: dict[str, tuple[float, ...]] = {
    "shoulder_sigma": (0.1, 0.15, 0.2, 0.25),
    "distal_sigma": (0.3, 0.45, 0.6, 0.8, 1.0),
    "velocity_weight": (0.01, 0.03, 0.1),
    "settle_fraction": (0.15, DEFAULT_SETTLE_FRACTION, 0.35),
}


def grouped_sigma(shoulder: float, distal: float, shoulder_joints: tuple[int, ...] = (0, 1, 2)) -> tuple[float, ...]:
    """Sigma (7,) with ``shoulder`` on the shoulder joints and ``distal`` on the others."""
    return tuple(shoulder if joint in shoulder_joints else distal for joint in range(7))


def calibrate(trials: list[Trial], progress: bool = False) -> tuple[LawSettings, float]:
    """Grid search of :data:`CALIBRATION_GRID` minimising the mean joint RMSE [deg] over ``trials``.

    The mean (not the median) is minimised because it changes smoothly with the parameters. Returns the best
    settings and their mean joint RMSE on ``trials``.
    """
    grid = CALIBRATION_GRID
    human = [resample(trial.t, trial.q) for trial in trials]
    best: tuple[float, LawSettings] = (np.inf, LawSettings())
    combos = list(itertools.product(*(grid[key] for key in CALIBRATION_GRID)))
    for shoulder, distal, weight, fraction in tqdm(
        combos, desc="calibrate", unit="setting", disable=not progress, leave=False
    ):
        law = LawSettings(sigma=grouped_sigma(shoulder, distal), settle_fraction=fraction, velocity_weight=weight)
        errors = []
        for trial, reference in zip(trials, human, strict=True):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    times, q, _ = law.run(trial)
                errors.append(np.degrees(rmse(resample(times, q), reference)))
            except ValueError:  # too short to land for these settings
                errors.append(_FAILED_RMSE_DEG)
        score = float(np.mean(errors))
        if score < best[0]:
            best = (score, law)
    return best[1], best[0]
