"""A recorded UE-ADL trial as an evaluation :class:`~mvreach.evaluation.movement.Movement`: the one conversion.

The movement runs from the trial's first to its last recorded posture over its recorded time T
(:attr:`~mvreach.human.recordings.Trial.recorded_time`), on the arm sized to the participant
(:meth:`~mvreach.human.recordings.Trial.arm`), and carries the :class:`~mvreach.evaluation.movement.Recording`:
the recorded angles, the recorded hand path (:attr:`~mvreach.human.recordings.Trial.hand`) and their times.
"""

from __future__ import annotations

from mvreach.arms.protocols import Arm
from mvreach.evaluation.movement import Movement, Recording
from mvreach.human.recordings import Trial

__all__ = ["recorded_movement", "recording_of"]


def recording_of(trial: Trial) -> Recording:
    """The :class:`~mvreach.human.recordings.Recording` of ``trial`` (:attr:`Trial.recording`): times (N,) [s],
    angles (N, 7) [rad], hand path (N, 3) [m] and rate [Hz]."""
    return trial.recording


def recorded_movement(trial: Trial, arm: Arm | None, rate: float | None = None) -> Movement:
    """The movement of ``trial`` (see the module docstring), named after it.

    Parameters
    ----------
    trial : Trial
        A loaded trial (:meth:`mvreach.human.recordings.Recordings.load`).
    arm : Arm or None
        The arm the models plan on (``trial.arm()``), or None for a law run without a hand path
        (:meth:`~mvreach.evaluation.mvreach_models.LawSettings.run` without an arm).
    rate : float, optional
        The models' sampling rate [Hz]: the trial's own (``trial.rate``, the validation: models sampled like
        the recording) or None for :data:`~mvreach.evaluation.movement.DEFAULT_RATE` (the comparison).
    """
    recording = recording_of(trial)
    q = recording.q
    return Movement(trial.id.name, arm, q[0].copy(), q[-1].copy(), trial.recorded_time, recording, rate=rate)
