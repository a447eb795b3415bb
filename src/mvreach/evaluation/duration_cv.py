"""How well can the whole time T of a reach be predicted? Participant-fold cross-validation of duration models.

Every candidate is fitted on the trials of all participant folds but one (:func:`~mvreach.evaluation.validation
.participant_folds`, sorted ids, contiguous) and predicts the trials of the left-out participants; the measure is
the relative error ``|T_pred - T| / T``, its median (and mean) over all trials, each predicted exactly once by a
fit that never saw its participant. Inputs are only what a user has: the hand distance D [m] (forward kinematics
of the first and last recorded postures on the participant-sized arm), the arm length L [m], and for the
amplitude candidates the joint amplitudes to the goal posture, either the recorded one (an upper bound: a user
who gives the goal posture) or the nearest IK posture of the hand target (:func:`mvreach.arms.ik.solve_ik`
from the start). Candidates:

* ``constant``: the median T of the training trials;
* ``fitts``: ``T = a + b log2(1 + D / w)``, w = 2 cm; ``fitts_relative``: the same in D / L, w = 0.03;
* ``power_distance``: ``log T = c0 + c_D log D``; ``power_distance_arm`` (the shipped form,
  :func:`mvreach.human.duration_fit.fit_duration_model`): ``+ c_L log L``;
* ``power_distance_arm_max_amplitude`` / ``..._sum_amplitude``: ``+ c_A log A``, A the largest / summed absolute
  joint amplitude [rad], to the recorded goal posture or (``_ik``) to the nearest IK posture.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.ik import solve_ik
from mvreach.evaluation.validation import participant_folds
from mvreach.human.duration_fit import duration_samples, fit_duration_arrays
from mvreach.human.recordings import Trial

__all__ = ["CANDIDATES", "DurationCase", "cross_validate_durations", "duration_cases", "format_duration_table"]

#: Target width w [m] of the Fitts candidate (and w / L of the relative one).
FITTS_WIDTH = 0.02
FITTS_RELATIVE_WIDTH = 0.03


@dataclass(frozen=True)
class DurationCase:
    """The inputs of one trial: participant, D [m], L [m], T [s], and the joint amplitudes (7,) [rad] to the
    recorded and to the nearest-IK goal posture."""

    participant: str
    distance: float
    length: float
    total: float
    amplitude_recorded: FloatArray
    amplitude_ik: FloatArray


def duration_cases(trials: Sequence[Trial]) -> list[DurationCase]:
    """The :class:`DurationCase` of every trial (one IK solve each)."""
    distance, length, total = duration_samples(trials)
    cases = []
    for k, trial in enumerate(trials):
        arm = trial.arm()
        start = trial.q[0]
        ik_goal = solve_ik(arm, arm.fk(trial.q[-1]), start)
        cases.append(
            DurationCase(trial.id.participant, float(distance[k]), float(length[k]), float(total[k]),
                         np.abs(trial.q[-1] - start), np.abs(ik_goal - start))
        )  # fmt: skip
    return cases


def _least_squares(design: FloatArray, target: FloatArray) -> FloatArray:
    coefficients, *_ = np.linalg.lstsq(design, target, rcond=None)
    return np.asarray(coefficients)


def _log_linear(columns: Callable[[list[DurationCase]], list[FloatArray]]) -> Callable[..., FloatArray]:
    def predict(train: list[DurationCase], test: list[DurationCase]) -> FloatArray:
        design = np.column_stack([np.ones(len(train)), *[np.log(c) for c in columns(train)]])
        coefficients = _least_squares(design, np.log([c.total for c in train]))
        test_design = np.column_stack([np.ones(len(test)), *[np.log(c) for c in columns(test)]])
        return np.asarray(np.exp(test_design @ coefficients))

    return predict


def _fitts(relative: bool) -> Callable[..., FloatArray]:
    def index(cases: list[DurationCase]) -> FloatArray:
        d = np.array([c.distance / c.length if relative else c.distance for c in cases])
        return np.log2(1.0 + d / (FITTS_RELATIVE_WIDTH if relative else FITTS_WIDTH))

    def predict(train: list[DurationCase], test: list[DurationCase]) -> FloatArray:
        coefficients = _least_squares(
            np.column_stack([np.ones(len(train)), index(train)]), np.array([c.total for c in train])
        )
        return np.asarray(coefficients[0] + coefficients[1] * index(test))

    return predict


def _shipped(train: list[DurationCase], test: list[DurationCase]) -> FloatArray:
    """The shipped form through the library's own fit and :func:`natural_duration`'s formula."""
    distance, length, total = (np.array([getattr(c, k) for c in train]) for k in ("distance", "length", "total"))
    model = fit_duration_arrays(distance, length, total)
    return np.array([model.total_time(c.distance, c.length) for c in test])


def _array(name: str) -> Callable[[list[DurationCase]], FloatArray]:
    return lambda cases: np.array([getattr(c, name) for c in cases])


def _amplitude(kind: str, reduce: Callable[[FloatArray], float]) -> Callable[[list[DurationCase]], FloatArray]:
    return lambda cases: np.array([max(reduce(getattr(c, kind)), 1e-6) for c in cases])


CANDIDATES: dict[str, Callable[..., FloatArray]] = {
    "constant": lambda train, test: np.full(len(test), np.median([c.total for c in train])),
    "fitts": _fitts(False),
    "fitts_relative": _fitts(True),
    "power_distance": _log_linear(lambda cs: [_array("distance")(cs)]),
    "power_distance_arm": _shipped,
    "power_distance_arm_max_amplitude": _log_linear(
        lambda cs: [_array("distance")(cs), _array("length")(cs), _amplitude("amplitude_recorded", np.max)(cs)]),
    "power_distance_arm_sum_amplitude": _log_linear(
        lambda cs: [_array("distance")(cs), _array("length")(cs), _amplitude("amplitude_recorded", np.sum)(cs)]),
    "power_distance_arm_max_amplitude_ik": _log_linear(
        lambda cs: [_array("distance")(cs), _array("length")(cs), _amplitude("amplitude_ik", np.max)(cs)]),
    "power_distance_arm_sum_amplitude_ik": _log_linear(
        lambda cs: [_array("distance")(cs), _array("length")(cs), _amplitude("amplitude_ik", np.sum)(cs)]),
}  # fmt: skip


def cross_validate_durations(cases: Sequence[DurationCase], folds: int = 4) -> dict[str, dict[str, object]]:
    """Per candidate (module docstring): ``median_relative_error``, ``mean_relative_error`` over all trials, and
    ``fold_median_relative_error`` per fold, each trial predicted by the fit without its participant's fold."""
    cases = list(cases)
    people = sorted({c.participant for c in cases})
    groups = participant_folds(people, folds)
    total = np.array([c.total for c in cases])
    out: dict[str, dict[str, object]] = {}
    for name, predict in CANDIDATES.items():
        predicted = np.empty(len(cases))
        per_fold = []
        for test_people in groups:
            test = [k for k, c in enumerate(cases) if c.participant in test_people]
            train = [c for c in cases if c.participant not in test_people]
            predicted[test] = predict(train, [cases[k] for k in test])
            per_fold.append(float(np.median(np.abs(predicted[test] - total[test]) / total[test])))
        error = np.abs(predicted - total) / total
        out[name] = {
            "median_relative_error": float(np.median(error)),
            "mean_relative_error": float(np.mean(error)),
            "fold_median_relative_error": per_fold,
        }
    return out


def format_duration_table(table: dict[str, dict[str, object]]) -> str:
    """The cross-validation table as Markdown: one row per candidate."""
    lines = ["| candidate | median rel. error | mean rel. error | per fold (median) |", "|---|---|---|---|"]
    for name, row in table.items():
        per_fold = ", ".join(f"{v:.3f}" for v in row["fold_median_relative_error"])  # type: ignore[attr-defined]
        lines.append(f"| {name} | {row['median_relative_error']:.3f} | {row['mean_relative_error']:.3f} | {per_fold} |")
    return "\n".join(lines) + "\n"
