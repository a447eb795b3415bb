"""How human the posture model is on another arm: the elbow swivel of recorded reaches, carried to that arm.

A recorded reach gives, on the participant's :class:`~mvreach.arms.human.HumanArm`, the hand and the elbow
offset (:func:`~mvreach.planning.posture_transfer.elbow_offset`) at the start and at the end. Scaled by the arm
lengths and turned into the other arm's body axes (:mod:`mvreach.arms.body_frame`), they give that arm a start
posture with the recorded start's hand and elbow swivel (found by scipy's least squares, apart from the planner's
solver), and a hand target. :func:`swivel_errors` then compares the elbow offset of two end postures with the
recorded end's:

- ``natural``: :func:`~mvreach.planning.natural_posture.natural_posture` (the human posture model carried over);
- ``nearest``: :func:`~mvreach.arms.ik.solve_ik` from the start (the nearest posture).

The error is the swivel angle [deg] between the two offsets about the shoulder-hand line. On a robot that cannot
put its elbow where the person did (joint limits, another elbow), neither can match; the comparison says whether
the model brings it closer.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from mvreach._checks import FloatArray
from mvreach.arms.body_frame import reference_posture
from mvreach.arms.ik import solve_ik
from mvreach.arms.protocols import Arm
from mvreach.human.recordings import Trial
from mvreach.planning.natural_posture import PostureModel, natural_posture
from mvreach.planning.posture_transfer import (
    body_layout,
    elbow_of,
    elbow_offset,
    point_residuals,
    swivel_angle,
    swivel_error,
    turned_elbow,
)


@dataclass(frozen=True)
class SwivelErrors:
    """Swivel errors [deg] per trial, shape (T,), of the two end postures; ``skipped`` names the trials left out
    (a start or target the arm cannot take) with the reason."""

    natural: FloatArray
    nearest: FloatArray
    skipped: tuple[str, ...]


def _landmarks(arm: Arm, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Hand (3,) [m] and elbow offset (3,) of posture ``q`` of a HumanArm, in its body axes."""
    elbow, hand = arm.segment_points(q)[1], arm.fk(q)  # type: ignore[attr-defined]
    mirror = np.diag([-1.0, 1.0, 1.0]) if arm.side == "left" else np.eye(3)  # type: ignore[attr-defined]
    return mirror @ hand, mirror @ elbow_offset(elbow, np.zeros(3), hand)


def _swivelled_exactly(arm: Arm, target: FloatArray, wanted: FloatArray) -> FloatArray:
    """The posture with the hand on ``target`` and the elbow swivel nearest ``wanted``, found apart from the
    planner's own solver (:func:`~mvreach.planning.posture_transfer.swivelled_posture`), so that the evaluation's
    starts do not move with it: scipy's bounded least squares to tight tolerances on the same residuals, from the
    nearest posture of the reference posture and from the reference posture, each landed by solve_ik."""
    layout = body_layout(arm)
    nearest = solve_ik(arm, target, reference_posture(arm))
    elbow = elbow_of(arm, layout, nearest)
    axis = (target - layout.shoulder) / np.linalg.norm(target - layout.shoulder)
    turned = turned_elbow(layout, elbow, wanted, axis)
    pieces = point_residuals(arm, layout, target, turned, nearest, None)
    lower, upper = arm.limits[:, 0], arm.limits[:, 1]
    best, best_angle = nearest, abs(swivel_angle(elbow, wanted, axis))
    for seed in (nearest, reference_posture(arm)):
        first = np.clip(seed, np.nextafter(lower, upper), np.nextafter(upper, lower))
        found = least_squares(lambda q: pieces(q)[0], first, jac=lambda q: pieces(q)[1], bounds=(lower, upper),
                              xtol=1e-12, ftol=1e-12, gtol=1e-12)  # fmt: skip
        try:
            landed = solve_ik(arm, target, np.clip(found.x, lower, upper))
        except ValueError:
            continue
        angle = swivel_error(arm, layout, landed, wanted, axis)
        if angle < best_angle:
            best, best_angle = landed, angle
    return best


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
    start = _swivelled_exactly(arm, start_target, body.T @ start_offset)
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
        natural_error, nearest_error = (math.degrees(swivel_error(arm, layout, q, wanted, axis)) for q in ends)
        natural.append(natural_error)
        nearest.append(nearest_error)
    return SwivelErrors(np.array(natural), np.array(nearest), tuple(skipped))
