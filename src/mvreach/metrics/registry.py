"""The one registry of measures: every measure's name, unit, sense (which way is better) and function.

Two families, each a mapping of name -> :class:`Measure`, so that a name means one computation:

* :data:`MOTION_MEASURES`, the shape of one planned motion (``mvreach compare``, ``compare.json``): functions of
  ``(t (N,) [s], hand (N, d) [m], duration T [s], goal_hand (d,) [m])``; the speed measures are taken over the
  movement time ``0 <= t <= T`` (:func:`movement_window`), the path and endpoint measures over the whole motion.
  ``endpoint_variance`` (the model's own) and ``runtime`` (the runner's wall time) are listed without a function.
* :data:`AGREEMENT_MEASURES`, a model against a recording on normalised time (``mvreach validate-human``,
  ``summary.json``, and the preset fit): functions of two :class:`GridMotion` values, ``(model, human)``, sampled
  on the same grid of :data:`~mvreach.metrics.agreement.GRID_SIZE` points. The four fitted ones
  (:data:`FITTED_MEASURES`) work on batches too, ``(..., M, n)`` arrays giving ``(...)`` values, which is how
  :mod:`mvreach.human.fit` evaluates a candidate preset.

:func:`score` reads every measure the same way: lower is better, higher is better, or closer to a reference.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from mvreach._checks import FloatArray
from mvreach.metrics.agreement import peak_time, rmse
from mvreach.metrics.paths import (
    integrated_squared_jerk,
    max_deviation_ratio,
    peak_time_ratio,
    peak_to_mean_speed,
    speed,
)

__all__ = [
    "AGREEMENT_MEASURES",
    "ERROR_METRICS",
    "FITTED_MEASURES",
    "MOTION_MEASURES",
    "GridMotion",
    "Measure",
    "movement_window",
    "score",
]


@dataclass(frozen=True)
class Measure:
    """One measure of the registry.

    Attributes
    ----------
    name : str
        Key in ``compare.json`` / ``summary.json``.
    unit : str
        Unit ("" for a ratio).
    better : {"lower", "higher", "closer"}
        Which way is better; ``"closer"`` means closer to ``reference``.
    reference : float or None
        The reference value of a ``"closer"`` measure (None: the recorded humans' value, known per data set);
        ``compare.json`` calls it ``"target"``.
    function : callable or None
        The computation (arguments: the family's, see the module docstring); None for a value that a model or
        the runner supplies (``endpoint_variance``, ``runtime``).
    """

    name: str
    unit: str
    better: Literal["lower", "higher", "closer"] = "lower"
    reference: float | None = None
    function: Callable[..., Any] | None = None


def score(measure: Measure, value: float, reference: float | None = None) -> float:
    """The badness of ``value`` on ``measure``: lower is better (``>= 0`` for a ``"closer"`` measure).

    ``reference`` overrides the measure's reference value of a ``"closer"`` measure (e.g. the humans' median).
    """
    reference = measure.reference if reference is None else reference
    if measure.better == "closer" and reference is not None:
        return abs(value - reference)
    return -value if measure.better == "higher" else value


# ------------------------------------------------------------------ the shape of one motion (compare.json)
def movement_window(t: FloatArray, hand: FloatArray, duration: float) -> tuple[FloatArray, FloatArray]:
    """The samples ``t`` (M,) [s] and hand positions (M, d) [m] with ``t <= duration`` (plus rounding)."""
    keep = t <= duration * (1.0 + 1e-9) + 1e-12
    return t[keep], hand[keep]


def _straightness(t: FloatArray, hand: FloatArray, duration: float, goal_hand: FloatArray) -> float:
    return max_deviation_ratio(hand)


def _peak_time_ratio(t: FloatArray, hand: FloatArray, duration: float, goal_hand: FloatArray) -> float:
    times, path = movement_window(t, hand, duration)
    return peak_time_ratio(times, speed(times, path), duration)


def _peak_to_mean_speed(t: FloatArray, hand: FloatArray, duration: float, goal_hand: FloatArray) -> float:
    times, path = movement_window(t, hand, duration)
    return peak_to_mean_speed(times, speed(times, path))


def _squared_jerk(t: FloatArray, hand: FloatArray, duration: float, goal_hand: FloatArray) -> float:
    return integrated_squared_jerk(*movement_window(t, hand, duration))


def _endpoint_error(t: FloatArray, hand: FloatArray, duration: float, goal_hand: FloatArray) -> float:
    return float(np.linalg.norm(hand[-1] - goal_hand))


#: The shape measures of one motion, in table order (``compare.json``). Peak time / T: closer to 0.5, the
#: symmetric bell of human reaches; peak / mean speed: closer to 1.875, Flash & Hogan's minimum-jerk bell.
MOTION_MEASURES: Mapping[str, Measure] = {
    m.name: m
    for m in (
        Measure("straightness", "", function=_straightness),
        Measure("peak_time_ratio", "", "closer", 0.5, _peak_time_ratio),
        Measure("peak_to_mean_speed", "", "closer", 1.875, _peak_to_mean_speed),
        Measure("squared_jerk", "m^2/s^5", function=_squared_jerk),
        Measure("endpoint_error", "m", function=_endpoint_error),
        Measure("endpoint_variance", "m^2"),
        Measure("runtime", "s"),
    )
}


# ------------------------------------------------------------------ a model against a recording (summary.json)
@dataclass(frozen=True)
class GridMotion:
    """A motion on the normalised-time grid ``tau = t / T`` (M points), as the agreement measures read it.

    Attributes
    ----------
    q : FloatArray, shape (..., M, n)
        Joint angles [rad].
    hand : FloatArray, shape (..., M, d)
        Hand positions [m], in the frame of the recording (registered).
    speed : FloatArray, shape (..., M)
        Hand speed [m/s].
    end_q : FloatArray, shape (..., n)
        The last sampled posture [rad] (not interpolated).
    """

    q: FloatArray
    hand: FloatArray
    speed: FloatArray
    end_q: FloatArray


def joint_rmse_deg(model: GridMotion, human: GridMotion) -> Any:
    """RMS over joints and the grid of model - recorded angles [deg]; ``(...)`` for batched motions."""
    if model.q.ndim == 2:
        return float(np.degrees(rmse(model.q, human.q)))
    return np.degrees(np.sqrt(np.mean((model.q - human.q) ** 2, axis=(-2, -1))))


def speed_r2(model: GridMotion, human: GridMotion) -> Any:
    """R^2 of the model's peak-normalised hand speed as a prediction of the recorded one (1 = identical)."""
    reference = human.speed / human.speed.max(axis=-1, keepdims=True)
    profile = model.speed / model.speed.max(axis=-1, keepdims=True)
    total = np.sum((reference - reference.mean(axis=-1, keepdims=True)) ** 2, axis=-1)
    residual = np.sum((reference - profile) ** 2, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.where(total > 0.0, 1.0 - residual / total, np.nan)
    return float(value) if value.ndim == 0 else value


def _peak_times(profiles: FloatArray) -> Any:
    if profiles.ndim == 1:
        return peak_time(profiles)
    return np.argmax(profiles, axis=-1) / (profiles.shape[-1] - 1.0)


def peak_time_error(model: GridMotion, human: GridMotion) -> Any:
    """``|peak time of the model's hand speed - the recording's|``, fractions of T."""
    return abs(_peak_times(model.speed) - _peak_times(human.speed))


def hand_path_rmse_mm(model: GridMotion, human: GridMotion) -> Any:
    """RMS distance [mm] between the model's (registered) hand path and the recorded one."""
    value = 1e3 * np.sqrt(np.mean(np.sum((model.hand - human.hand) ** 2, axis=-1), axis=-1))
    return float(value) if np.ndim(value) == 0 else value


def shoulder_elbow_rmse_deg(model: GridMotion, human: GridMotion) -> float:
    """:func:`joint_rmse_deg` over q1-q4, the joints of the paper's Fig. 13 [deg]."""
    return float(np.degrees(rmse(model.q[..., :4], human.q[..., :4])))


def end_error_deg(model: GridMotion, human: GridMotion) -> float:
    """RMS over joints of the last model posture - the last recorded posture [deg]."""
    return float(np.degrees(rmse(model.end_q, human.end_q)))


#: The agreement measures with a function of two grid motions; the validation adds those that need more than
#: the grid (the paths' own deviations, the joints' peaks, the FK reference), each defined in
#: :mod:`mvreach.evaluation.trial_measures` and listed here with its sense.
AGREEMENT_MEASURES: Mapping[str, Measure] = {
    m.name: m
    for m in (
        Measure("joint_rmse_deg", "deg", function=joint_rmse_deg),
        Measure("shoulder_elbow_rmse_deg", "deg", function=shoulder_elbow_rmse_deg),
        Measure("end_error_deg", "deg", function=end_error_deg),
        Measure("speed_r2", "", "higher", function=speed_r2),
        Measure("peak_time_ratio", "", "closer"),
        Measure("peak_time_error", "", function=peak_time_error),
        Measure("hand_path_rmse_mm", "mm", function=hand_path_rmse_mm),
        Measure("hand_path_rmse_fk_mm", "mm", function=hand_path_rmse_mm),
        Measure("max_deviation_ratio", "", "closer"),
        Measure("max_deviation_error", ""),
        Measure("shoulder_peak_time_ratio", "", "closer"),
        Measure("elbow_peak_time_ratio", "", "closer"),
    )
}
#: The agreement measures where smaller is closer to the humans (``speed_r2``: larger is closer).
ERROR_METRICS: tuple[str, ...] = tuple(name for name, m in AGREEMENT_MEASURES.items() if m.better == "lower")
#: The four measures of the preset fit and of its acceptance test against minimum jerk (summary.json names).
FITTED_MEASURES: tuple[str, ...] = ("joint_rmse_deg", "speed_r2", "peak_time_error", "hand_path_rmse_mm")
