"""The human posture model carried to another arm (a human URDF, a Panda) through the elbow's swivel.

The model of :mod:`mvreach.planning.natural_posture` is fitted in the joint angles of
:class:`~mvreach.arms.human.HumanArm`. Another arm has other joints, axes and zero posture, so its angles
cannot be read as a person's. What carries over is where the elbow is. A hand target fixes the
shoulder-hand line; the elbow can still swivel about it (the redundancy people resolve, Kim et al., IEEE TBME
59(6), 2012). Its direction off that line, ``(e - (e . a) a) / |e|`` for the shoulder-elbow vector ``e`` and the
shoulder-hand direction ``a`` (:func:`elbow_offset`), is the same fact on any arm with a shoulder and an elbow,
once both are seen in body axes (:mod:`mvreach.arms.body_frame`). Its length is the sine of the elbow's angle
off the line, so a nearly straight arm, whose swivel hardly matters, weighs little.

:func:`transferred_posture` makes four steps:

1. The arm's **equivalent HumanArm**: a right arm with the arm's upper-arm length and its reach
   (:func:`~mvreach.arms.body_frame.arm_length`; the rest split as Winter's forearm and hand).
2. The **human start**: the equivalent arm's posture with the hand where the arm's start puts it (in body
   axes, from the shoulder centre), nearest the model's mean start posture.
3. The **human end**: :func:`~mvreach.planning.natural_posture.natural_posture` on the equivalent arm, from the
   human start to the target in body axes.
4. The **arm's end**: the posture nearest the arm's start that puts the hand on the target (and the
   orientation, when given) with the elbow offset of the human end (:func:`landmark_posture`), landed exactly by
   :func:`~mvreach.arms.ik.solve_ik`.

Step 4 keeps the joints the elbow does not decide (the wrist, for a position target) near the start. A target
that the equivalent arm cannot reach within the anatomical limits (behind the back, say) has no human posture:
it gets the nearest posture (:func:`~mvreach.arms.ik.solve_ik` from the start).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.body_frame import arm_length, body_rotation, shoulder_centre
from mvreach.arms.human import WINTER_LENGTH_RATIOS, HumanArm
from mvreach.arms.ik import solve_ik
from mvreach.arms.protocols import Arm, JointFramedArm, anatomical_layout

#: Weights of the least squares of :func:`landmark_posture`: hand error per arm length, orientation error
#: [per rad], elbow offset, and distance from the reference posture [per rad]. The hand and orientation are
#: landed exactly afterwards; the small last weight only settles the joints the elbow leaves free.
HAND_WEIGHT, ORIENTATION_WEIGHT, ELBOW_WEIGHT, REFERENCE_WEIGHT = 100.0, 10.0, 1.0, 0.03
#: Margin [rad] that keeps the least squares' first posture strictly inside the limits.
_INSIDE = 1e-9
#: Step size [rad] and relative cost decrease at which the least squares stops, and its most steps.
_STEP_TOLERANCE, _COST_TOLERANCE, _MAX_ITERATIONS = 1e-6, 1e-6, 30


@dataclass(frozen=True, eq=False)
class BodyLayout:
    """The facts of an arm that the transfer reads, computed once per arm (:func:`body_layout`).

    Attributes
    ----------
    rotation : ndarray, shape (3, 3)
        Body axes: ``rotation @ v`` is a base-frame vector ``v`` in lateral, forward, up coordinates.
    shoulder : ndarray, shape (3,)
        Shoulder centre [m] in the base frame.
    elbow_joint : int
        Index of the elbow joint, whose joint point is the elbow.
    shoulder_joints : tuple of int
        Indices of the shoulder joints.
    human : HumanArm
        The equivalent right HumanArm.
    """

    rotation: FloatArray
    shoulder: FloatArray
    elbow_joint: int
    shoulder_joints: tuple[int, ...]
    human: HumanArm


def transfers_to(arm: object) -> bool:
    """True for an arm the posture model can be carried to: 7 joints giving a 3-D hand, two or more shoulder joints
    and an elbow declared, joint frames, and body axes (``body_axes``)."""
    shoulder, elbow = anatomical_layout(arm)
    return (
        isinstance(arm, JointFramedArm)
        and len(shoulder) >= 2
        and elbow is not None
        and getattr(arm, "n_joints", None) == 7
        and getattr(arm, "hand_dim", None) == 3
        and getattr(arm, "body_axes", None) is not None
    )


_LAYOUTS: weakref.WeakKeyDictionary[object, BodyLayout] = weakref.WeakKeyDictionary()


def body_layout(arm: Arm) -> BodyLayout:
    """The :class:`BodyLayout` of ``arm``, cached per arm (arms are immutable and hash by identity)."""
    layout = _LAYOUTS.get(arm)
    if layout is None:
        shoulder_joints, elbow = anatomical_layout(arm)
        assert elbow is not None  # transfers_to(arm)
        upper, reach = arm_length(arm)
        forearm_share = WINTER_LENGTH_RATIOS[1] / (WINTER_LENGTH_RATIOS[1] + WINTER_LENGTH_RATIOS[2])
        rest = max(reach - upper, 0.1 * upper)
        human = HumanArm(upper, forearm_share * rest, (1.0 - forearm_share) * rest)
        layout = BodyLayout(body_rotation(arm), shoulder_centre(arm), elbow, shoulder_joints, human)
        _LAYOUTS[arm] = layout
    return layout


def elbow_offset(elbow: FloatArray, shoulder: FloatArray, hand: FloatArray) -> FloatArray:
    """The elbow's direction off the shoulder-hand line, ``(e - (e . a) a) / |e|`` (3,), for the elbow, shoulder and
    hand points [m] (3,): ``e`` runs from the shoulder to the elbow, ``a`` is the unit shoulder-hand direction."""
    e = elbow - shoulder
    axis = (hand - shoulder) / np.linalg.norm(hand - shoulder)
    return np.asarray((e - (e @ axis) * axis) / np.linalg.norm(e))


def landmark_posture(
    arm: Arm,
    layout: BodyLayout,
    target: FloatArray,
    offset: FloatArray,
    reference: FloatArray,
    rotation: FloatArray | None = None,
) -> FloatArray:
    """The posture within the limits, nearest ``reference``, with the hand on ``target`` [m] (and the hand
    frame at ``rotation``) and the elbow offset :func:`elbow_offset` in the direction of ``offset`` (3,) (its
    length, the sine of the elbow's angle off the shoulder-hand line, is the arm's own), as far as the arm allows:
    the residual ``o - |o| u`` for the offset ``o`` and the unit direction ``u`` of ``offset``, which vanishes
    when the directions agree and fades as the arm straightens. The weighted least squares of
    :data:`HAND_WEIGHT` ... :data:`REFERENCE_WEIGHT` (Levenberg-Marquardt with the analytic Jacobian, each step
    projected onto the limits). Not landed exactly: :func:`transferred_posture` lands it."""
    lower, upper = arm.limits[:, 0], arm.limits[:, 1]
    length = layout.human.reach
    axis = (target - layout.shoulder) / np.linalg.norm(target - layout.shoulder)
    across = np.eye(3) - np.outer(axis, axis)
    wanted = across @ offset
    direction = wanted / max(float(np.linalg.norm(wanted)), 1e-12)
    n = arm.n_joints
    before_elbow = np.arange(n) < layout.elbow_joint

    def pieces(q: FloatArray) -> tuple[FloatArray, FloatArray]:
        points, axes = arm.joint_frames(q)  # type: ignore[attr-defined]
        elbow = points[layout.elbow_joint]
        e = elbow - layout.shoulder
        size = np.linalg.norm(e)
        moved = np.where(before_elbow[:, None], np.cross(axes, elbow - points), 0.0)  # d elbow / d q_j (n, 3)
        off = across @ e / size  # this posture's elbow offset; its length is set by the hand's distance
        sine = np.linalg.norm(off)
        towards = np.eye(3) - np.outer(direction, off / max(sine, 1e-12))  # d(off - |off| direction) / d off
        parts = [HAND_WEIGHT / length * (arm.fk(q) - target), ELBOW_WEIGHT * (off - sine * direction)]
        rows = [HAND_WEIGHT / length * arm.jacobian(q), ELBOW_WEIGHT * towards @ (across @ moved.T) / size]
        if rotation is not None:
            pose = arm.fk_pose(q)  # type: ignore[attr-defined]
            residual = rotation @ pose[:3, :3].T
            error = 0.5 * np.array([residual[2, 1] - residual[1, 2], residual[0, 2] - residual[2, 0],
                                    residual[1, 0] - residual[0, 1]])  # fmt: skip
            parts.append(-ORIENTATION_WEIGHT * error)
            rows.append(ORIENTATION_WEIGHT * arm.pose_jacobian(q)[3:])  # type: ignore[attr-defined]
        parts.append(REFERENCE_WEIGHT * (q - reference))
        rows.append(REFERENCE_WEIGHT * np.eye(n))
        return np.concatenate(parts), np.concatenate(rows)

    inside_lower = np.where(np.isfinite(lower), lower + _INSIDE, -np.inf)
    inside_upper = np.where(np.isfinite(upper), upper - _INSIDE, np.inf)
    return _bounded_least_squares(pieces, np.clip(reference, inside_lower, inside_upper), lower, upper)


def _bounded_least_squares(
    pieces: Callable[[FloatArray], tuple[FloatArray, FloatArray]], q: FloatArray, lower: FloatArray, upper: FloatArray
) -> FloatArray:
    """Levenberg-Marquardt on ``pieces(q) = (residuals, Jacobian)`` from ``q`` within the box ``[lower, upper]``:
    joints pressed against a bound that the descent pushes further are held there, and each step is projected
    onto the box. Stops when a step moves no joint by more than :data:`_STEP_TOLERANCE` [rad] or lowers the cost
    by less than :data:`_COST_TOLERANCE` of it, or after :data:`_MAX_ITERATIONS` steps."""
    residual, jacobian = pieces(q)
    cost = float(residual @ residual)
    damping, growth = 1e-3, 2.0
    for _ in range(_MAX_ITERATIONS):
        gradient = jacobian.T @ residual
        held = ((q <= lower) & (gradient > 0.0)) | ((q >= upper) & (gradient < 0.0))
        free = np.where(held, 0.0, 1.0)
        normal = (jacobian.T @ jacobian) * np.outer(free, free)
        scale = np.diag(normal) + 1e-12
        step = np.linalg.solve(normal + damping * np.diag(scale) + np.diag(1.0 - free), free * gradient)
        trial = np.clip(q - step, lower, upper)
        taken = q - trial
        predicted = cost - float(np.sum((residual - jacobian @ taken) ** 2))
        trial_residual, trial_jacobian = pieces(trial)
        trial_cost = float(trial_residual @ trial_residual)
        gain = cost - trial_cost
        if gain >= 0.0 and predicted > 0.0:
            ratio = gain / predicted
            q, residual, jacobian, cost = trial, trial_residual, trial_jacobian, trial_cost
            damping *= max(1.0 / 3.0, 1.0 - (2.0 * ratio - 1.0) ** 3)  # Nielsen's update
            growth = 2.0
            if float(np.max(np.abs(taken))) < _STEP_TOLERANCE or gain <= _COST_TOLERANCE * cost:
                break
        else:
            damping *= growth
            growth *= 2.0
            if damping > 1e10:
                break
    return q


def _within(human: HumanArm, hand: FloatArray) -> FloatArray:
    """``hand`` [m] (3,), drawn in to the equivalent arm's reach if beyond it (its reach is the farthest hand
    point found among sampled postures, so a reachable target may lie a little beyond)."""
    distance = float(np.linalg.norm(hand))
    return hand if distance <= human.reach else hand * (human.reach * (1.0 - 1e-9) / distance)


def transferred_posture(
    arm: Arm,
    start: FloatArray,
    target: FloatArray,
    rotation: FloatArray | None,
    human_start: Callable[[HumanArm, FloatArray], FloatArray],
    human_posture: Callable[[HumanArm, FloatArray, FloatArray], FloatArray],
    tolerance: float,
) -> FloatArray:
    """The end posture of ``arm`` (7,) [rad] for the checked ``start`` (7,), ``target`` (3,) [m] and optional hand
    ``rotation`` (3, 3), by the four steps of the module docstring.

    ``human_start(human, hand)`` is a start posture of the equivalent arm with its hand at ``hand`` (3,) [m],
    ``human_posture(human, human_start, human_target)`` the model on it (both from
    :func:`~mvreach.planning.natural_posture.natural_posture`). The hand lands on ``target`` to ``tolerance`` [m]
    (and [rad]), by :func:`~mvreach.arms.ik.solve_ik` from the least-squares posture.
    """
    layout = body_layout(arm)
    human = layout.human
    body = layout.rotation
    begun = human_start(human, _within(human, body @ (np.asarray(arm.fk(start), dtype=float) - layout.shoulder)))
    try:
        human_end = human_posture(human, begun, _within(human, body @ (target - layout.shoulder)))
    except ValueError:  # a target no person reaches within the anatomical limits (behind the back): the nearest
        return solve_ik(arm, target, start, rotation, tolerance=tolerance, orientation_tolerance=tolerance)
    elbow, hand = human.segment_points(human_end)[1], human.fk(human_end)
    wanted = body.T @ elbow_offset(elbow, np.zeros(3), hand)
    q = landmark_posture(arm, layout, target, wanted, start, rotation)
    return solve_ik(arm, target, q, rotation, tolerance=tolerance, orientation_tolerance=tolerance)
