"""The fit's fast measures: a recorded trial prepared once (:class:`PreparedTrial`), a candidate preset's motions
on many trials from a few reaches (:func:`preset_motions`), and their measures (:func:`measure_preset`).

The measures are the registry's (:data:`mvreach.metrics.registry.FITTED_MEASURES`: joint RMSE [deg], speed R^2,
peak-time error, hand path RMSE [mm]), the functions that :mod:`mvreach.evaluation.trial_measures` reports,
applied to curves gridded by a precomputed interpolation (the validation interpolates with
:func:`mvreach.metrics.agreement.resample`; the values agree to rounding, checked in the tests), plus the
peak-time error refined between grid samples (:func:`~mvreach.metrics.agreement.refined_peak_time`).
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.human import HumanArm
from mvreach.core.motion import Motion
from mvreach.human.minimum_jerk import minimum_jerk_joint
from mvreach.human.recordings import RECORDED_LIMITS, Trial
from mvreach.metrics import registry
from mvreach.metrics.agreement import GRID_SIZE, peak_time, refined_peak_time, resample, rigid_transform
from mvreach.metrics.paths import point_speed, speed
from mvreach.metrics.registry import GridMotion
from mvreach.planning.preset import Preset
from mvreach.planning.problem import ReachProblem

__all__ = [
    "PreparedTrial",
    "TrialTarget",
    "measure_motion",
    "measure_preset",
    "prepare_target",
    "prepare_trial",
    "preset_motions",
    "refusal",
    "unit_motion",
]

#: Measures charged to a trial whose motion cannot be computed (joint RMSE deg, R^2, peak error, hand mm).
_FAILED = (90.0, -1.0, 1.0, 500.0)
#: What :func:`mvreach.reach` raises for settings it cannot run (a preset evaluation then fails its trials).
_REFUSALS = (ValueError, FloatingPointError, ZeroDivisionError)


@dataclass(frozen=True)
class PreparedTrial:
    """One trial prepared for fast evaluation: what the measures compare with, on normalised time.

    Attributes: ``name``, ``participant``; the trial itself (``trial``, for :func:`preset_motion`); its arm;
    ``index`` / ``weight`` (M,) linear interpolation from the N samples onto the M-point grid; the human
    ``q`` (M, 7) [rad], ``hand`` (M, 3) [m], peak-normalised ``speed`` (M,), ``peak`` and ``refined_peak``
    (fractions of T); the registration ``rotation`` (3, 3) and ``translation`` (3,) of FK paths into the
    recording; ``reference`` (5,), the measures of minimum jerk in joint space (:func:`measure_motion`).
    """

    name: str
    participant: str
    trial: Trial
    arm: HumanArm
    index: np.ndarray
    weight: FloatArray
    q: FloatArray
    hand: FloatArray
    speed: FloatArray
    peak: float
    refined_peak: float
    rotation: FloatArray
    translation: FloatArray
    reference: FloatArray = field(default_factory=lambda: np.zeros(5))


def _on_grid(prepared: PreparedTrial, values: FloatArray) -> FloatArray:
    """Samples (N, ...) at the trial's times -> (M, ...) on the normalised grid."""
    w = prepared.weight.reshape((-1,) + (1,) * (values.ndim - 1))
    on_grid: FloatArray = values[prepared.index] * (1.0 - w) + values[prepared.index + 1] * w
    return on_grid


@functools.lru_cache(maxsize=256)
def _arm(upper_arm: float, forearm: float, hand_length: float, side: str) -> HumanArm:
    """The recording arm (:meth:`Trial.arm`), one instance per size, so that FK can batch its trials."""
    limits = np.asarray(RECORDED_LIMITS, dtype=float)
    return HumanArm(upper_arm, forearm, hand_length, side="right" if side == "R" else "left", limits=limits)


def prepare_trial(trial: Trial) -> PreparedTrial:
    """Precompute the human curves, the rigid registration and the minimum-jerk reference of a trial."""
    t = trial.t
    arm = _arm(trial.upper_arm, trial.forearm, trial.hand_length, trial.id.side)
    position = np.linspace(0.0, 1.0, GRID_SIZE) * (t.shape[0] - 1)
    index = np.minimum(np.floor(position).astype(np.int64), t.shape[0] - 2)
    recording = trial.recording
    assert recording.hand is not None  # a loaded trial has its hand path
    recorded_fk = resample(t, recording.kinematic_hand(arm))
    hand = resample(t, recording.hand)
    rotation, translation = rigid_transform(recorded_fk, hand)
    human_speed = resample(t, speed(t, recording.hand))
    prepared = PreparedTrial(
        trial.id.name,
        trial.id.participant,
        trial,
        arm,
        index,
        position - index,
        resample(t, trial.q),
        hand,
        human_speed / human_speed.max(),
        peak_time(human_speed),
        refined_peak_time(human_speed),
        rotation,
        translation,
    )
    baseline = minimum_jerk_joint(trial.q[0], trial.q[-1], t).q
    return replace(prepared, reference=measure_motion(prepared, t, baseline))


def measure_motion(prepared: PreparedTrial, t: FloatArray, q: FloatArray, tip: FloatArray | None = None) -> FloatArray:
    """Measures (5,) of a motion q (N, 7) [rad] at times t (N,) against the trial (see the module docstring).

    Order: joint RMSE [deg], speed R^2, peak-time error, hand path RMSE [mm], refined peak-time error.
    ``tip`` (N, 3) [m] is FK(q) on the trial's arm if already computed.
    """
    tip = np.asarray(prepared.arm.fk(q)) if tip is None else tip
    tip_speed = point_speed(tip, t)
    if t.shape[0] == prepared.trial.q.shape[0]:  # sampled like the recording: precomputed interpolation
        grid_q, grid_tip, grid_speed = _on_grid(prepared, q), _on_grid(prepared, tip), _on_grid(prepared, tip_speed)
    else:
        grid_q, grid_tip, grid_speed = resample(t, q), resample(t, tip), resample(t, tip_speed)
    hand = grid_tip @ prepared.rotation.T + prepared.translation
    model = GridMotion(grid_q, hand, grid_speed, q[-1])
    human = GridMotion(prepared.q, prepared.hand, prepared.speed, prepared.trial.q[-1])
    return np.array(
        [
            registry.joint_rmse_deg(model, human),
            registry.speed_r2(model, human),
            registry.peak_time_error(model, human),
            registry.hand_path_rmse_mm(model, human),
            abs(refined_peak_time(grid_speed) - prepared.refined_peak),
        ]
    )


def preset_motions(preset: Preset, trials: Sequence[PreparedTrial]) -> dict[int, tuple[FloatArray, FloatArray]]:
    """Times (N,) and joint angles (N, 7) of ``preset`` on each trial that it can run, keyed by position.

    The same motions as :func:`~mvreach.evaluation.mvreach_models.preset_motion` trial by trial, computed with far fewer
    reaches: the noise-free motion of a joint is linear in its amplitude (:mod:`mvreach.planning.reach`), ``q_j(t) =
    goal_j + (start_j - goal_j) u_g(t)``, where the unit motion ``u_g`` depends only on the joint's group g (its
    sigma and weights), the lag, the movement and settling times and the rate. So one :func:`mvreach.reach` of
    one unit-amplitude joint per group serves every trial of the same length and rate. Trials it cannot run are
    left out.
    """
    groups = preset.groups(7)
    column = np.empty(7, dtype=np.int64)
    for g, joints in enumerate(groups.values()):
        column[list(joints)] = g
    by_length: dict[tuple[int, float], list[int]] = {}
    for k, prepared in enumerate(trials):
        by_length.setdefault((prepared.trial.q.shape[0], prepared.trial.rate), []).append(k)
    motions: dict[int, tuple[FloatArray, FloatArray]] = {}
    for (_, rate), members in by_length.items():
        try:
            unit = unit_motion(preset, trials[members[0]].trial.recorded_time, rate)
        except _REFUSALS:
            continue
        shape = unit.q[:, column]  # (N, 7): 1 at the start, 0 at the goal
        for k in members:
            q = trials[k].trial.q
            motions[k] = (unit.t, q[-1] + (q[0] - q[-1]) * shape)
    return motions


def unit_motion(preset: Preset, total: float, rate: float) -> Motion:
    """The motion (N, G) of one unit-amplitude joint (1 -> 0) per sigma group of ``preset`` (G = 3, in the order
    of :attr:`Preset.group_sigma`) with its weights, lag and settling share, over a recorded time ``total`` [s]
    sampled at ``rate`` [Hz] (:func:`preset_motions`); raises what :func:`mvreach.reach` raises for them."""
    sigma = np.array(list(preset.group_sigma.values()))
    duration = (1.0 - preset.settle_fraction) * total
    groups = sigma.shape[0]
    problem = ReachProblem.resolve(
        np.ones(groups), np.zeros(groups), duration, settle=total - duration, rate=rate, sigma=sigma,
        weights=preset.weights(groups), lag=preset.lag,
    )  # fmt: skip
    return problem.sample()


def refusal(preset: Preset, trials: Sequence[PreparedTrial]) -> str:
    """Why :func:`measure_preset` fails ``preset`` on the first of ``trials``: what :func:`mvreach.reach` says
    (its rule and the accepted range), or that the measures are not finite."""
    trial = trials[0].trial
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            unit_motion(preset, trial.recorded_time, trial.rate)
    except _REFUSALS as error:
        return f"mvreach.reach refuses it on trial {trials[0].name}: {error}"
    return f"its measures on trial {trials[0].name} are not finite"


def measure_preset(preset: Preset, trials: Sequence[PreparedTrial]) -> tuple[FloatArray, np.ndarray]:
    """Measures (K, 5) of ``preset`` on K trials (:func:`measure_motion`) and which trials failed (K,) bool.

    A trial fails when :func:`mvreach.reach` refuses the settings (e.g. too short to land) or its measures are
    not finite; it is charged the poor values of ``_FAILED``. FK runs once per arm on all its trials' motions.
    """
    values = np.array([(*_FAILED, _FAILED[2])] * len(trials))
    failed = np.ones(len(trials), dtype=bool)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        motions = preset_motions(preset, trials)
        by_arm: dict[int, list[int]] = {}
        for k in motions:
            by_arm.setdefault(id(trials[k].arm), []).append(k)
        for members in by_arm.values():
            tips = np.asarray(trials[members[0]].arm.fk(np.concatenate([motions[k][1] for k in members])))
            ends = np.cumsum([motions[k][1].shape[0] for k in members])[:-1]
            for k, tip in zip(members, np.split(tips, ends), strict=True):
                measured = measure_motion(trials[k], *motions[k], tip=tip)
                if np.all(np.isfinite(measured)):
                    values[k], failed[k] = measured, False
    return values, failed


#: The older names of :class:`PreparedTrial` and :func:`prepare_trial`.
TrialTarget = PreparedTrial
prepare_target = prepare_trial
