"""Fit the natural duration (:class:`mvreach.planning.natural_duration.DurationModel`) to recorded reaches.

Per trial: the whole recorded time T (:attr:`~mvreach.human.recordings.Trial.recorded_time`), the hand distance D
between the forward kinematics of the first and last recorded postures on the participant-sized arm
(:meth:`~mvreach.human.recordings.Trial.arm`; the hand target a user would give) and the arm length L (its
``reach``). No task label and no participant id enter. The fit is ordinary least squares of
``log T = c0 + c_D log D + c_L log L`` (:func:`numpy.linalg.lstsq`): closed form, deterministic. Which features
enter was chosen by participant-fold cross-validation (:mod:`mvreach.evaluation.duration_cv`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mvreach._checks import FloatArray
from mvreach._version import __version__
from mvreach.human.recordings import Trial
from mvreach.planning.natural_duration import DurationModel, arm_length, hand_distance

__all__ = ["DURATION_FEATURES", "duration_samples", "fit_duration_arrays", "fit_duration_model"]

#: The features a duration model may use: the hand distance D and the arm length L.
DURATION_FEATURES: tuple[str, ...] = ("distance", "arm_length")


def duration_samples(trials: Sequence[Trial]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Hand distances D (M,) [m], arm lengths L (M,) [m] and recorded whole times T (M,) [s] of ``trials``."""
    rows = []
    for trial in trials:
        arm = trial.arm()
        reach = arm_length(arm)
        assert reach is not None  # a HumanArm knows its reach
        rows.append((hand_distance(arm, trial.q[0], trial.q[-1]), reach, trial.recorded_time))
    if not rows:
        raise ValueError("trials is empty: a duration model needs at least 3 trials")
    distance, length, total = (np.array(column, dtype=float) for column in zip(*rows, strict=True))
    return distance, length, total


def fit_duration_arrays(
    distance: FloatArray,
    length: FloatArray,
    total: FloatArray,
    features: Sequence[str] = DURATION_FEATURES,
    provenance: dict[str, object] | None = None,
) -> DurationModel:
    """The least-squares :class:`DurationModel` of log ``total`` on the logs of the chosen ``features``.

    Parameters
    ----------
    distance, length, total : ndarray, shape (M,)
        Hand distances [m] > 0, arm lengths [m] > 0 and whole times [s] > 0 of M >= 3 reaches.
    features : sequence of str
        A subset of :data:`DURATION_FEATURES`; a feature left out gets exponent 0 (``()``: the geometric mean
        of the times, a constant).
    provenance : dict, optional
        Stored in the model; the objective (its training median relative error) is added.
    """
    unknown = [name for name in features if name not in DURATION_FEATURES]
    if unknown:
        raise ValueError(f"features: unknown feature {unknown[0]!r} (known: {', '.join(DURATION_FEATURES)})")
    d, arm, t = (np.asarray(a, dtype=float) for a in (distance, length, total))
    if not (d.ndim == arm.ndim == t.ndim == 1 and d.shape == arm.shape == t.shape) or t.shape[0] < 3:
        raise ValueError(f"distance, length and total must be three arrays of one length >= 3, got {d.shape}, "
                         f"{arm.shape} and {t.shape}")  # fmt: skip
    if not (np.all(np.isfinite(d) & (d > 0)) and np.all(np.isfinite(arm) & (arm > 0)) and np.all(t > 0)):
        raise ValueError("distance, length and total must all be finite and > 0")
    columns = {"distance": np.log(d), "arm_length": np.log(arm)}
    design = np.column_stack([np.ones_like(t)] + [columns[name] for name in DURATION_FEATURES if name in features])
    coefficients, *_ = np.linalg.lstsq(design, np.log(t), rcond=None)
    exponents = dict(zip([name for name in DURATION_FEATURES if name in features], coefficients[1:], strict=True))
    predicted = np.exp(design @ coefficients)
    relative = np.abs(predicted - t) / t
    record = dict(provenance or {})
    record["features"] = [name for name in DURATION_FEATURES if name in features]
    record["objective"] = {
        "name": "least squares of log T on log D (hand distance [m]) and log L (arm length [m])",
        "train_median_relative_error": float(np.median(relative)),
    }
    return DurationModel(
        intercept=float(coefficients[0]),
        distance_exponent=float(exponents.get("distance", 0.0)),
        arm_length_exponent=float(exponents.get("arm_length", 0.0)),
        distance_range=(float(d.min()), float(d.max())),
        arm_length_range=(float(arm.min()), float(arm.max())),
        reference_distance=float(np.median(d)),
        reference_arm_length=float(np.median(arm)),
        provenance=record,
    )


def fit_duration_model(
    trials: Sequence[Trial],
    features: Sequence[str] = DURATION_FEATURES,
    command: str | None = None,
    data: str | None = None,
) -> DurationModel:
    """Fit the natural duration to ``trials`` (see the module docstring); deterministic.

    Parameters
    ----------
    trials : sequence of Trial
        Usable trials (:func:`mvreach.human.usable.load_usable_trials`), at least 3.
    features : sequence of str
        The model's features (:data:`DURATION_FEATURES`, the default: both).
    command : str, optional
        The command that ran the fit, recorded in the provenance.
    data : str, optional
        The recordings' folder, recorded in the provenance.

    Returns
    -------
    DurationModel
        With provenance: participants, trial count, data, command, package version, features and objective.
    """
    distance, length, total = duration_samples(trials)
    provenance: dict[str, object] = {
        "participants": sorted({trial.id.participant for trial in trials}),
        "n_trials": len(trials),
        "data": data,
        "command": command,
        "package_version": __version__,
    }
    return fit_duration_arrays(distance, length, total, features, provenance)
