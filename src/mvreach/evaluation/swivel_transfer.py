"""How human the posture model is on another arm: the elbow swivel of recorded reaches, carried to that arm.

A recorded reach gives, on the participant's :class:`~mvreach.arms.human.HumanArm`, the hand and the elbow
offset (:func:`~mvreach.planning.posture_transfer.elbow_offset`) at the start and at the end. Scaled by the arm
lengths and turned into the other arm's body axes (:mod:`mvreach.arms.body_frame`), they give that arm a start
posture with the recorded start's hand and elbow, and a hand target. :func:`swivel_errors` then compares the
elbow offset of two end postures with the recorded end's:

- ``natural``: :func:`~mvreach.planning.natural_posture.natural_posture` (the human posture model carried over);
- ``nearest``: :func:`~mvreach.arms.ik.solve_ik` from the start (the nearest posture).

The error is the swivel angle [deg] between the two offsets about the shoulder-hand line. On a robot that cannot
put its elbow where the person did (joint limits, another elbow), neither can match; the comparison says whether
the model brings it closer.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.ik import solve_ik
from mvreach.arms.protocols import Arm
from mvreach.human.recordings import Trial
from mvreach.planning.natural_posture import PostureModel, natural_posture
from mvreach.planning.posture_transfer import body_layout, elbow_offset, landmark_posture


@dataclass(frozen=True)
class SwivelErrors:
    """Swivel errors [deg] per trial, shape (T,), of the two end postures; ``skipped`` names the trials left out
    (a start or target the arm cannot take) with the reason."""

    natural: FloatArray
    nearest: FloatArray
    skipped: tuple[str, ...]


def swivel_angle(offset: FloatArray, wanted: FloatArray, axis: FloatArray) -> float:
    """The angle [deg] about the unit ``axis`` (3,) between two elbow offsets (3,) normal to it."""
    return float(np.degrees(np.arctan2(axis @ np.cross(wanted, offset), wanted @ offset)) % 360.0)


def _signed(angle: float) -> float:
    return angle - 360.0 if angle > 180.0 else angle


def _landmarks(arm: Arm, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Hand (3,) [m] and elbow offset (3,) of posture ``q`` of a HumanArm, in its body axes."""
    elbow, hand = arm.segment_points(q)[1], arm.fk(q)  # type: ignore[attr-defined]
    mirror = np.diag([-1.0, 1.0, 1.0]) if arm.side == "left" else np.eye(3)  # type: ignore[attr-defined]
    return mirror @ hand, mirror @ elbow_offset(elbow, np.zeros(3), hand)


def carried_reach(arm: Arm, trial: Trial) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The recorded reach carried to ``arm``: its start posture (7,) [rad] (the recorded start's hand and elbow
    offset), hand target (3,) [m] and the recorded end's elbow offset (3,), in the arm's base frame.

    Raises
    ------
    ValueError
        If the arm cannot put its hand where the scaled recording starts (:func:`~mvreach.arms.ik.solve_ik`).
    """
    layout = body_layout(arm)
    body = layout.rotation
    person = trial.arm()
    scale = layout.human.reach / person.reach
    start_hand, start_offset = _landmarks(person, trial.q[0])
    end_hand, end_offset = _landmarks(person, trial.q[-1])
    start_target = layout.shoulder + body.T @ (scale * start_hand)
    first = landmark_posture(arm, layout, start_target, body.T @ start_offset, np.zeros(arm.n_joints))
    start = solve_ik(arm, start_target, first)
    return start, layout.shoulder + body.T @ (scale * end_hand), body.T @ end_offset


def swivel_errors(
    trials: Sequence[Trial], arm: Arm, model_of: Callable[[Trial], PostureModel | str] = lambda trial: "human"
) -> SwivelErrors:
    """The :class:`SwivelErrors` of ``trials`` carried to ``arm`` (:func:`carried_reach`; module docstring).

    ``model_of(trial)`` is the posture model for the trial (a model fitted without its participant, for an honest
    number; default the shipped ``"human"``).
    """
    layout = body_layout(arm)
    natural, nearest, skipped = [], [], []
    for trial in trials:
        try:
            start, target, wanted = carried_reach(arm, trial)
            ends = (natural_posture(arm, start, target, model=model_of(trial)), solve_ik(arm, target, start))
        except ValueError as error:
            skipped.append(f"{trial.id.name}: {error}")
            continue
        axis = (target - layout.shoulder) / np.linalg.norm(target - layout.shoulder)
        errors = []
        for q in ends:
            points, _ = arm.joint_frames(q)  # type: ignore[attr-defined]
            offset = elbow_offset(points[layout.elbow_joint], layout.shoulder, target)
            errors.append(abs(_signed(swivel_angle(offset, wanted, axis))))
        natural.append(errors[0])
        nearest.append(errors[1])
    return SwivelErrors(np.array(natural), np.array(nearest), tuple(skipped))
