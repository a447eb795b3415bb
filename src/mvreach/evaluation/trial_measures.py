"""One recorded trial against the models: every agreement measure, and the curves for the figures.

The models plan the trial's movement (:func:`~mvreach.evaluation.recorded.recorded_movement`): its whole recorded
time T from its first to its last recorded posture, on a HumanArm sized to the participant
(:meth:`~mvreach.human.recordings.Trial.arm`), sampled like the recording.

Comparison, on normalised time ``tau = t / T`` (101 samples, linear interpolation; :mod:`mvreach.metrics.agreement`),
with the functions of the registry (:data:`mvreach.metrics.registry.AGREEMENT_MEASURES`) where it has one:

* ``joint_rmse_deg``: RMS over the 7 joints and tau of model - recorded angles; ``shoulder_elbow_rmse_deg``
  over q1-q4 (the joints of the paper's Fig. 13); ``end_error_deg``: RMS over joints at tau = 1.
* ``speed_r2``: R^2 of the model's hand speed, divided by its peak, against the recorded one (human = reference).
* ``peak_time_ratio`` (the model's own) and ``peak_time_error`` = |model - human|.
* ``hand_path_rmse_mm``: RMS distance between the model's hand and the recorded fingertip (relative to the
  acromion cluster, lab axes). Registration: the model FK is relative to the shoulder centre in the frame of the
  recorded angles (which are relative to the moving acromion cluster), so one rigid transform per trial, the
  Kabsch fit of FK(recorded angles) onto the recorded fingertip path, maps every model's FK path into the
  recording; it is fitted on the human data only, the same for all models. Its residual
  ``human.fk_fingertip_rmse_mm`` is how well FK of the recorded angles reproduces the fingertip (also given
  with start points translated only: ``fk_fingertip_rmse_start_mm``): the error the idealised arm model alone
  adds. ``hand_path_rmse_fk_mm`` compares with FK of the recorded angles instead, which isolates the motion
  model from the arm model.
* ``max_deviation_ratio`` (own) and ``max_deviation_error`` = |model - human| (largest distance from the chord /
  chord, recorded fingertip path); ``shoulder_peak_time_ratio`` / ``elbow_peak_time_ratio``: when the shoulder
  (norm of q1-q3 velocities) and the elbow speed peak.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import mvreach.metrics.paths as path_measures
from mvreach._checks import FloatArray
from mvreach.arms.protocols import Arm
from mvreach.evaluation.model_set import validation_baselines, validation_laws
from mvreach.evaluation.movement import Model, Movement
from mvreach.evaluation.mvreach_models import TrialModel
from mvreach.evaluation.recorded import recorded_movement
from mvreach.evaluation.runner import plan_movement
from mvreach.human.recordings import Trial
from mvreach.metrics import registry
from mvreach.metrics.agreement import GRID_SIZE, path_rmse, peak_time, resample, rigid_transform
from mvreach.metrics.registry import GridMotion


@dataclass(frozen=True)
class TrialCurves:
    """Human and model curves of one trial on normalised time (for figures).

    ``q`` (M, 7) [rad], ``hand`` (M, 3) [m] (model paths rigidly registered, see the module docstring) and
    ``speed`` (M,) [m/s], keyed by ``"human"``, ``"human_fk"`` (FK of the recorded angles; hand and speed only)
    and model names.
    """

    name: str
    tau: FloatArray
    q: dict[str, FloatArray]
    hand: dict[str, FloatArray]
    speed: dict[str, FloatArray]


@dataclass(frozen=True)
class TrialResult:
    """Metrics of one trial: ``human`` (descriptive) and ``models[model][metric]``; ``sigma`` (7,) of mvreach."""

    name: str
    participant: str
    task: str
    side: str
    recorded_time: float
    human: dict[str, float]
    models: dict[str, dict[str, float]]
    sigma: tuple[float, ...] = ()
    notes: tuple[str, ...] = field(default=())

    def as_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        return {
            "name": self.name,
            "participant": self.participant,
            "task": self.task,
            "side": self.side,
            "recorded_time_s": self.recorded_time,
            "human": self.human,
            "models": self.models,
            "sigma": list(self.sigma),
            "notes": list(self.notes),
        }


def _joint_peaks(t: FloatArray, q: FloatArray) -> tuple[float, float]:
    """Peak times (fractions of T) of the shoulder speed (norm of the q1-q3 velocities) and the elbow's."""
    shoulder, elbow = path_measures.point_speed(q[:, :3], t), path_measures.point_speed(q[:, 3:4], t)
    return peak_time(resample(t, shoulder)), peak_time(resample(t, elbow))


def _plan(
    law: Model | TrialModel, movement: Movement, trial: Trial, arm: Arm | None
) -> tuple[FloatArray, FloatArray, Any, list[str]]:
    """Times, angles, sigma and warnings of a model on the trial's movement (``plan``, by the one runner; or the
    older ``run(trial, arm)``)."""
    if isinstance(law, Model):
        planned = plan_movement(law, movement, record_warnings=True)
        return planned.trajectory.t, planned.trajectory.q, planned.trajectory.sigma, list(planned.notes)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        times, q, sigma = law.run(trial, arm)
    return times, q, sigma, sorted({f"{w.category.__name__}: {w.message}" for w in caught})


def compare_trial(
    trial: Trial, laws: dict[str, Any] | None = None, baselines: bool = True
) -> tuple[TrialResult, TrialCurves]:
    """Run the models on one trial and compute every metric (see the module docstring).

    Parameters
    ----------
    trial : Trial
        From :func:`mvreach.human.recordings.load_trial`.
    laws : dict of str to Model, optional
        Feedback-law models by name (a :class:`~mvreach.evaluation.movement.Model` such as
        :class:`~mvreach.evaluation.mvreach_models.LawSettings` or
        :class:`~mvreach.evaluation.mvreach_models.PresetLaw`, or anything with the older
        ``run(trial, arm) -> (t, q, sigma)``); default :func:`~mvreach.evaluation.model_set.validation_laws`
        (``mvreach``, sigma auto, and ``mvreach_paper``, aim paper).
    baselines : bool
        Add the two minimum-jerk baselines (:func:`~mvreach.evaluation.model_set.validation_baselines`).
    """
    if laws is None:
        laws = validation_laws()
    arm = trial.arm()
    movement = recorded_movement(trial, arm, rate=trial.rate)
    recording = movement.recording
    assert recording is not None and recording.hand is not None  # a trial's movement carries its recording
    t, recorded_hand, kinematic_hand = recording.t, recording.hand, recording.kinematic_hand(arm)
    grid_q = {"human": resample(t, trial.q)}
    recorded_fk = resample(t, kinematic_hand)
    hand = {"human": resample(t, recorded_hand)}
    rotation, translation = rigid_transform(recorded_fk, hand["human"])  # arm frame -> recorded fingertip
    hand["human_fk"] = recorded_fk @ rotation.T + translation
    speed = {
        "human": resample(t, path_measures.speed(t, recorded_hand)),
        "human_fk": resample(t, path_measures.speed(t, kinematic_hand)),
    }
    shoulder_peak, elbow_peak = _joint_peaks(t, trial.q)
    low, high = trial.arm(limits=None).limits.T  # HumanArm's anatomical ranges [rad]
    notes: list[str] = []
    sigma_used: tuple[float, ...] = ()
    runs: dict[str, tuple[FloatArray, FloatArray, FloatArray]] = {}
    for name, law in laws.items():
        times, q, sigma, raised = _plan(law, movement, trial, arm)
        notes += [f"{name}: {note}" for note in raised]
        if not sigma_used:
            sigma_used = tuple(float(s) for s in sigma)
        runs[name] = (times, q, np.asarray(arm.fk(q)))
    tracking = float("nan")
    if baselines:
        for reference_model in validation_baselines():
            baseline = reference_model.plan(movement)
            runs[reference_model.name] = (baseline.t, baseline.q, baseline.hand)
        line = runs["minimum_jerk_hand"]  # its hand path is the straight line: how far its joints' FK is from it
        tracking = float(np.max(np.linalg.norm(np.asarray(arm.fk(line[1])) - line[2], axis=-1)))
    human_motion = GridMotion(grid_q["human"], hand["human"], speed["human"], trial.q[-1])
    human_fk_motion = GridMotion(grid_q["human"], hand["human_fk"], speed["human_fk"], trial.q[-1])
    human_deviation = path_measures.max_deviation_ratio(recorded_hand)
    human_peak = peak_time(speed["human"])
    results: dict[str, dict[str, float]] = {}
    for name, (times, q, tip) in runs.items():
        grid_q[name] = resample(times, q)
        hand[name] = resample(times, tip) @ rotation.T + translation
        speed[name] = resample(times, path_measures.speed(times, tip))
        model = GridMotion(grid_q[name], hand[name], speed[name], q[-1])
        deviation = path_measures.max_deviation_ratio(tip)
        shoulder, elbow = _joint_peaks(times, q)
        peak = peak_time(speed[name])
        results[name] = {
            "joint_rmse_deg": registry.joint_rmse_deg(model, human_motion),
            "shoulder_elbow_rmse_deg": registry.shoulder_elbow_rmse_deg(model, human_motion),
            "end_error_deg": registry.end_error_deg(model, human_motion),
            "speed_r2": registry.speed_r2(model, human_motion),
            "peak_time_ratio": peak,
            "peak_time_error": registry.peak_time_error(model, human_motion),
            "hand_path_rmse_mm": registry.hand_path_rmse_mm(model, human_motion),
            "hand_path_rmse_fk_mm": registry.hand_path_rmse_mm(model, human_fk_motion),
            "max_deviation_ratio": deviation,
            "max_deviation_error": abs(deviation - human_deviation),
            "shoulder_peak_time_ratio": shoulder,
            "elbow_peak_time_ratio": elbow,
        }
        results[name] = {key: float(value) for key, value in results[name].items()}
    human = {
        "recorded_time_s": trial.recorded_time,
        "detected_movement_time_s": trial.window.movement_time(trial.rate),
        "alignment": trial.alignment,
        "chord_mm": 1e3 * float(np.linalg.norm(recorded_hand[-1] - recorded_hand[0])),
        "peak_speed_m_s": float(speed["human"].max()),
        "peak_time_ratio": human_peak,
        "max_deviation_ratio": human_deviation,
        "peak_time_ratio_fk": peak_time(speed["human_fk"]),
        "max_deviation_ratio_fk": path_measures.max_deviation_ratio(kinematic_hand),
        "fk_fingertip_rmse_mm": 1e3 * path_rmse(hand["human_fk"], hand["human"], register="none"),
        "fk_fingertip_rmse_start_mm": 1e3 * path_rmse(recorded_fk, hand["human"], register="start"),
        "fk_registration_angle_deg": float(np.degrees(np.arccos(np.clip((np.trace(rotation) - 1) / 2, -1, 1)))),
        "fk_chord_mm": 1e3 * float(np.linalg.norm(hand["human_fk"][-1] - hand["human_fk"][0])),
        "shoulder_peak_time_ratio": shoulder_peak,
        "elbow_peak_time_ratio": elbow_peak,
        "outside_limits_deg": float(np.degrees(np.max(np.maximum(low - trial.q, trial.q - high)))),
        "hand_length_m": trial.hand_length,
        "minimum_jerk_hand_tracking_mm": 1e3 * tracking,
    }
    if trial.window.starts_in_motion or trial.window.ends_in_motion:
        notes.append("the recording starts or ends in motion: the detected window is truncated")
    if trial.filled_samples:
        notes.append(f"{trial.filled_samples} gap-filled marker samples in the trial window")
    result = TrialResult(
        trial.id.name,
        trial.id.participant,
        trial.id.task,
        trial.id.side,
        trial.recorded_time,
        {k: float(v) for k, v in human.items()},
        results,
        sigma_used,
        tuple(notes),
    )
    return result, TrialCurves(trial.id.name, np.linspace(0.0, 1.0, GRID_SIZE), grid_q, hand, speed)
