"""Fit a :class:`~mvreach.planning.preset.Preset` to recorded reaches: all four comparison measures at once.

Measures (the definitions of :mod:`mvreach.evaluation.trial_measures`, computed here without its per-trial overhead and
checked equal to them in the tests): joint RMSE [deg], R^2 of the peak-normalised hand speed, peak-time error
``|model - human|`` (fraction of T) and hand path RMSE [mm] against the recorded fingertip after the
per-trial rigid registration of FK(recorded angles). Fitting joint angles alone is what cost the
grid-calibrated model its speed profile (:mod:`mvreach.evaluation.calibration`), so the objective weighs all four.

Objective (:class:`Objective`; smaller is better), relative to minimum jerk in joint space on the same training
trials (:func:`~mvreach.human.minimum_jerk.minimum_jerk_joint`, computed on those trials, never a stored number).
Per measure the error is the value itself, except ``1 - R^2`` for the speed profile; the peak-time error uses
the peak refined between grid samples (:func:`~mvreach.metrics.agreement.refined_peak_time`), which changes
continuously with the parameters (the reported one moves in steps of 1/100 of T). With ``S`` the mean of the
central 40 % of the trials (30 % trimmed at each end: close to the median that validation reports, but
continuous in the parameters) and ``M`` the median, the ratios ``r_m = S(model_m) / S(minjerk_m)`` and::

    J = 0.5 mean_m r_m + 0.5 smoothmax_m r_m + 10 sum_m max(0, M(model_m) / M(minjerk_m) - 0.97)^2
        + 10 * (share of trials whose motion cannot be computed)

The mean balances the four measures; the smooth maximum (temperature 0.05) keeps the worst one - on these
data the joint RMSE - from being traded for large gains in the others; the median term charges any median
not at least 3 % better than minimum jerk, the acceptance test of the human validation.

Search: the parameters are mapped to an unbounded vector (logs of sigma, velocity weight, acceleration factor
and lag; logit of the settling fraction), clipped to :data:`BOUNDS`. The start :data:`DEFAULT_START` - fixed
numbers, never a shipped preset, so that a cross-validation fold knows nothing about its test participants -
and a deterministic Sobol screen of :data:`DEFAULT_SCREEN` points over the bounds (the objective has several
basins) are evaluated, then Nelder-Mead (adaptive simplex) runs from the best point, and restarts once from its
result with a smaller simplex. Deterministic. An evaluation needs one :func:`mvreach.reach` of three
unit-amplitude joints per distinct trial length (:func:`preset_motions`) plus array arithmetic on
precomputed human curves (:class:`PreparedTrial`), so the fit's time is proportional to the evaluations.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc
from tqdm import tqdm

from mvreach._checks import FloatArray, count
from mvreach._provenance import utc_now
from mvreach._version import __version__
from mvreach.human.fit_measures import (
    PreparedTrial,
    TrialTarget,
    measure_motion,
    measure_preset,
    prepare_target,
    prepare_trial,
    preset_motions,
    refusal,
    unit_motion,
)
from mvreach.human.recordings import Trial
from mvreach.metrics.registry import FITTED_MEASURES
from mvreach.planning.preset import Preset

__all__ = [
    "BOUNDS",
    "DEFAULT_EVALUATIONS",
    "DEFAULT_SCREEN",
    "DEFAULT_START",
    "MEASURES",
    "FitResult",
    "NoRunnablePreset",
    "Objective",
    "PreparedTrial",
    "TrialTarget",
    "fit_preset",
    "fixed_parameters",
    "measure_motion",
    "measure_preset",
    "medians",
    "prepare_target",
    "prepare_trial",
    "preset_motions",
    "refusal",
    "trimmed_mean",
    "unit_motion",
]

#: The four fitted measures (summary.json names).
MEASURES: tuple[str, ...] = FITTED_MEASURES
#: Fitted parameters in the order of the search vector, with their bounds. The lower bound of the lag and
#: the upper bounds of sigma keep every evaluation cheap: a lag much shorter than sigma makes the lagged law
#: stiff (a 5 ms lag with sigma 3 costs 40 times a 60 ms lag with sigma 0.2 per reach).
BOUNDS: dict[str, tuple[float, float]] = {
    "shoulder_sigma": (0.02, 2.0),
    "elbow_sigma": (0.02, 2.0),
    "distal_sigma": (0.02, 2.0),
    "velocity_weight": (1e-3, 10.0),
    "acceleration_factor": (1e-2, 100.0),
    "lag": (0.02, 0.3),
    "settle_fraction": (0.02, 0.5),
}
#: Where every fit starts (fixed numbers; see the module docstring).
DEFAULT_START = Preset(0.2, 0.3, 0.4, velocity_weight=0.05, acceleration_factor=1.0, lag=0.06, settle_fraction=0.2)
#: Objective evaluations of one fit (screen, Nelder-Mead and its restart).
DEFAULT_EVALUATIONS = 500
#: Sobol points screened before the local search.
DEFAULT_SCREEN = 32
#: Smallest error statistics a ratio is taken against (joint deg, 1 - R^2, peak error, hand mm): a perfect
#: baseline (synthetic data) would otherwise divide by zero.
_FLOORS = np.array([0.01, 1e-4, 0.005, 0.1])


def trimmed_mean(values: FloatArray, share: float = 0.1) -> FloatArray:
    """Mean over axis 0 of the values between the ``share`` and ``1 - share`` quantiles (per column)."""
    ordered = np.sort(values, axis=0)
    cut = min(int(math.floor(share * ordered.shape[0])), (ordered.shape[0] - 1) // 2)
    return np.asarray(ordered[cut : ordered.shape[0] - cut].mean(axis=0))


def _errors(values: FloatArray) -> FloatArray:
    """Measures (K, 5) -> the four fitted errors (K, 4): RMSE, 1 - R^2, refined peak error, hand RMSE."""
    return np.stack([values[:, 0], 1.0 - values[:, 1], values[:, 4], values[:, 3]], axis=1)


@dataclass(frozen=True)
class Objective:
    """The fit objective (see the module docstring); every field is a dimensionless setting.

    Attributes
    ----------
    trim : float
        Share of trials cut at each end of the trimmed mean S (0.3: the mean of the central 40 %).
    worst_weight : float
        Weight a in [0, 1] of the smooth maximum over measures against their mean: the ratio term is
        ``(1 - a) mean_m r_m + a T log sum_m exp(r_m / T)``; a > 0 keeps the worst measure in view.
    temperature : float
        T of the smooth maximum.
    margin : float
        Median ratios above ``margin`` are charged ``penalty * (ratio - margin)^2``.
    penalty : float
        Weight of the median and failed-trial terms.
    """

    trim: float = 0.3
    worst_weight: float = 0.5
    temperature: float = 0.05
    margin: float = 0.97
    penalty: float = 10.0

    def terms(self, values: FloatArray, failed: np.ndarray, reference: FloatArray) -> dict[str, Any]:
        """J and its parts for measures (K, 5) against the minimum-jerk reference (K, 5)."""
        model, base = _errors(values), _errors(reference)
        ratio = trimmed_mean(model, self.trim) / np.maximum(trimmed_mean(base, self.trim), _FLOORS)
        median_ratio = np.median(model, axis=0) / np.maximum(np.median(base, axis=0), _FLOORS)
        worst = self.temperature * float(np.log(np.sum(np.exp((ratio - ratio.max()) / self.temperature))))
        balance = (1.0 - self.worst_weight) * float(np.mean(ratio)) + self.worst_weight * (float(ratio.max()) + worst)
        penalty = self.penalty * float(np.sum(np.maximum(0.0, median_ratio - self.margin) ** 2))
        return {
            "value": balance + penalty + self.penalty * float(np.mean(failed)),
            "ratio": dict(zip(MEASURES, ratio.tolist(), strict=True)),
            "median_ratio": dict(zip(MEASURES, median_ratio.tolist(), strict=True)),
            "median_penalty": penalty,
            "failed_trials": int(np.sum(failed)),
        }


def medians(values: FloatArray) -> dict[str, float]:
    """Median of each of the four measures over trials, keyed as in summary.json."""
    return {name: float(np.median(values[:, k])) for k, name in enumerate(MEASURES)}


def _to_vector(preset: Preset, names: Sequence[str]) -> FloatArray:
    return np.array([_to_scalar(name, float(getattr(preset, name))) for name in names])


def _to_preset(vector: FloatArray, names: Sequence[str], base: Preset) -> Preset:
    values: dict[str, Any] = {}
    for name, x in zip(names, vector, strict=True):
        low, high = BOUNDS[name]
        value = 1.0 / (1.0 + math.exp(-float(x))) if name == "settle_fraction" else math.exp(float(x))
        values[name] = min(max(value, low), high)
    return replace(base, **values)


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_preset`.

    ``preset`` (with provenance), ``objective`` and ``start_objective`` (J at the start), ``terms`` (its parts,
    :meth:`Objective.terms`), ``evaluations``, the training-trial medians of the four measures for the preset
    (``medians``) and for minimum jerk (``reference_medians``), ``runtime_s`` and ``history``, the best J
    after each evaluation.
    """

    preset: Preset
    objective: float
    start_objective: float
    terms: dict[str, Any]
    evaluations: int
    medians: dict[str, float]
    reference_medians: dict[str, float]
    runtime_s: float
    history: tuple[float, ...] = ()


def _screen_points(names: Sequence[str], count: int) -> FloatArray:
    """``count`` scrambled Sobol points (seed 0: deterministic) spread over the bounds of ``names`` (search
    coordinates, shape (count, len(names)))."""
    low = np.array([_to_scalar(name, BOUNDS[name][0]) for name in names])
    high = np.array([_to_scalar(name, BOUNDS[name][1]) for name in names])
    unit = qmc.Sobol(len(names), scramble=True, seed=0).random_base2(max(0, math.ceil(math.log2(count))))[:count]
    return np.asarray(low + unit * (high - low))


def _to_scalar(name: str, value: float) -> float:
    return math.log(value / (1.0 - value)) if name == "settle_fraction" else math.log(value)


def fixed_parameters(fixed: Mapping[str, float] | None, start: Preset = DEFAULT_START) -> dict[str, float]:
    """The parameters a fit holds (:func:`fit_preset`'s ``fixed``), checked before any work with the rules of
    :class:`~mvreach.planning.preset.Preset` (each field's range, finite weights) on ``start`` with them.

    ``lag`` 0 also holds ``acceleration_factor`` at 1 (no acceleration weights without a lag) unless given.
    Raises ``ValueError`` (``TypeError`` for a non-number) starting ``fixed:``, naming the parameter, the value
    and the accepted range. Rules of :func:`mvreach.reach` that depend on the other parameters (a lag against
    sigma, a duration long enough to land) are met or not during the fit: one whose evaluations all fail
    raises :class:`NoRunnablePreset`.
    """
    held: dict[str, Any] = dict(fixed or {})
    unknown = sorted(set(held) - set(BOUNDS))
    if unknown:
        raise ValueError(f"fixed: unknown parameter {unknown[0]!r} (known: {', '.join(BOUNDS)})")
    if held.get("lag", None) == 0.0:
        held.setdefault("acceleration_factor", 1.0)  # no acceleration weights without a lag
    try:
        replace(start, **held, provenance={})
    except (ValueError, TypeError) as error:
        raise type(error)(f"fixed: {error}") from None
    return held


class NoRunnablePreset(ValueError):
    """A fit none of whose presets runs on any trial: :func:`mvreach.reach` refuses them all (or their measures
    are not finite), so nothing can be fitted.

    Attributes: ``fixed`` (the held parameters as given), ``reason`` (:func:`refusal` at the last preset
    tried), ``evaluations`` (tried) and ``n_trials``.
    """

    def __init__(self, fixed: Mapping[str, float], reason: str, evaluations: int, n_trials: int) -> None:
        self.fixed, self.reason, self.evaluations, self.n_trials = dict(fixed), reason, evaluations, n_trials
        super().__init__(f"{'fixed' if self.fixed else 'trials'}: {self.explanation()}")

    def explanation(self) -> str:
        """The message without the argument it names: what was held, tried and refused, and the search ranges."""
        held = f" with {', '.join(f'{name} {value!r}' for name, value in self.fixed.items())}" if self.fixed else ""
        ranges = "; ".join(f"{name} in [{BOUNDS[name][0]:g}, {BOUNDS[name][1]:g}]" for name in self.fixed)
        zero_lag = " (and lag 0 may be held)" if "lag" in self.fixed else ""
        searched = f". The fit searches {ranges}{zero_lag}" if ranges else ""
        return (
            f"no preset{held} runs on any of the {self.n_trials} trials in {self.evaluations} evaluations; "
            f"{self.reason}; nothing was fitted{searched}"
        )


def fit_preset(
    trials: Sequence[Trial] | Sequence[PreparedTrial],
    max_evaluations: int = DEFAULT_EVALUATIONS,
    fixed: Mapping[str, float] | None = None,
    start: Preset = DEFAULT_START,
    progress: bool = False,
    command: str = "mvreach.human.fit.fit_preset",
    objective: Objective = Objective(),
    screen: int = DEFAULT_SCREEN,
) -> FitResult:
    """Fit every :class:`~mvreach.planning.preset.Preset` parameter on ``trials`` (see the module docstring).

    Parameters
    ----------
    trials : sequence of Trial or PreparedTrial
        Training trials (:func:`prepare_trial` is applied to Trials).
    max_evaluations : int
        Objective evaluations in all (>= 20); each is one reach per trial.
    fixed : dict of str to float, optional
        Parameters held at the given values (names of :data:`BOUNDS`). If :func:`mvreach.reach` has no
        ``lag`` keyword, ``lag`` is fixed at 0 (and ``acceleration_factor`` at 1), and the provenance says so.
    start : Preset
        Starting point (default :data:`DEFAULT_START`; never the shipped preset inside a cross-validation).
    progress : bool
        Show a tqdm progress bar of the evaluations.
    command : str
        Recorded in the provenance (the CLI passes its command line).
    objective : Objective
        The objective's settings.
    screen : int
        Points of the deterministic Sobol screen evaluated before the local search (0: none; at most half
        of ``max_evaluations`` are used).

    Returns
    -------
    FitResult

    Raises
    ------
    ValueError
        Bad ``fixed`` values (:func:`fixed_parameters`), before any work; :class:`NoRunnablePreset` if no
        preset runs on any trial at the start and the screen (before the local search), or at the end.
    """
    started = time.perf_counter()
    max_evaluations = count("max_evaluations", max_evaluations, minimum=20)
    screen = min(count("screen", screen), max_evaluations // 2)
    if len(trials) == 0:
        raise ValueError("trials must hold at least one trial")
    held: dict[str, Any] = fixed_parameters(fixed, start)
    prepared_trials = [t if isinstance(t, PreparedTrial) else prepare_trial(t) for t in trials]
    base = replace(start, **held, provenance={})
    names = [name for name in BOUNDS if name not in held]
    reference = np.array([prepared.reference for prepared in prepared_trials])
    bar = tqdm(total=max_evaluations, desc="fit-preset", unit="eval", disable=not progress, leave=False)
    best: dict[str, Any] = {"value": math.inf, "vector": None, "count": 0, "ran": False}
    history: list[float] = []

    def score(vector: FloatArray) -> float:
        values, failed = measure_preset(_to_preset(vector, names, base), prepared_trials)
        best["ran"] = best["ran"] or not failed.all()
        value = objective.terms(values, failed, reference)["value"]
        best["count"] += 1
        if value < best["value"]:
            best.update(value=value, vector=np.array(vector))
        history.append(best["value"])
        bar.update(1)
        bar.set_postfix(J=f"{best['value']:.4f}", refresh=False)
        return float(value)

    start_value = score(_to_vector(base, names))
    if names:
        for point in _screen_points(names, screen) if screen else []:
            score(point)
        if not best["ran"]:  # not one trial ran at the start or the screen: say why before searching on
            bar.close()
            reason = refusal(base, prepared_trials)
            raise NoRunnablePreset(dict(fixed or {}), reason, best["count"], len(prepared_trials))
        for share, scale in ((0.7, 0.4), (1.0, 0.15)):  # a wide simplex, then a restart from the best point
            remaining = int(round(share * max_evaluations)) - best["count"]
            if remaining < len(names) + 2:
                continue
            x0 = best["vector"]
            options = {"maxfev": remaining, "adaptive": True, "xatol": 1e-3, "fatol": 1e-5}
            options["initial_simplex"] = np.vstack([x0, x0 + scale * np.eye(len(names))])
            minimize(score, x0, method="Nelder-Mead", options=options)
    bar.close()
    fitted = _to_preset(best["vector"], names, base)
    values, failed = measure_preset(fitted, prepared_trials)
    if failed.all():
        raise NoRunnablePreset(dict(fixed or {}), refusal(fitted, prepared_trials), best["count"], len(prepared_trials))
    terms = objective.terms(values, failed, reference)
    provenance = {
        "participants": sorted({prepared.participant for prepared in prepared_trials}),
        "n_trials": len(prepared_trials),
        "command": command,
        "package_version": __version__,
        "objective": {
            "name": "balance of trimmed-mean(model) / trimmed-mean(minimum_jerk_joint) over joint RMSE, 1 - speed "
            "R^2, peak-time error and hand path RMSE, plus a median penalty (mvreach.human.fit.Objective)",
            "settings": asdict(objective),
            "value": terms["value"],
            "start_value": start_value,
            "evaluations": best["count"],
            "ratio": terms["ratio"],
            "median_ratio": terms["median_ratio"],
        },
        "train_medians": medians(values),
        "train_medians_minimum_jerk_joint": medians(reference),
        "fixed": held,
        "notes": [],
        "date": utc_now(),
    }
    return FitResult(
        replace(fitted, provenance=provenance),
        terms["value"],
        start_value,
        terms,
        best["count"],
        medians(values),
        medians(reference),
        time.perf_counter() - started,
        tuple(history),
    )
