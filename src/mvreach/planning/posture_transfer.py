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
4. The **arm's end**: the nearest posture (:func:`~mvreach.arms.ik.solve_ik` from the arm's start), turned about
   the shoulder-hand line until its elbow lies in the direction of the human end's (:func:`swivelled_posture`).

Step 4 keeps the joints the elbow does not decide (the wrist, for a position target) near the nearest posture. A target
that the equivalent arm cannot reach within the anatomical limits (behind the back, say) has no human posture:
it gets the nearest posture (:func:`~mvreach.arms.ik.solve_ik` from the start).
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.body_frame import arm_length, body_rotation, shoulder_centre
from mvreach.arms.human import WINTER_LENGTH_RATIOS, HumanArm
from mvreach.arms.ik import solve_ik
from mvreach.arms.protocols import Arm, JointFramedArm, anatomical_layout
from mvreach.arms.urdf import UrdfArm

#: Weights of the least squares of :func:`swivelled_posture`: hand and elbow point errors per arm length, the
#: orientation error [per rad], and the distance from the nearest posture [per rad] (which only settles the joints
#: the two points leave free).
HAND_WEIGHT, ELBOW_WEIGHT, ORIENTATION_WEIGHT, REFERENCE_WEIGHT = 10.0, 1.0, 1.0, 1e-2
#: Swivel error [rad] at which the turn from the nearest posture is kept without trying from the start.
CLOSE_ENOUGH = math.radians(1.0)
#: Largest hand error [per arm length] that counts as reached by the least squares (then landed exactly by the
#: inverse kinematics).
REACHED = 1e-3
#: First damping of the least squares (Levenberg's, as a share of the normal matrix's largest diagonal entry), the
#: step [rad] and the relative decrease of the cost below which it stops, and its most steps.
_FIRST_DAMPING, _STEP_TOLERANCE, _COST_TOLERANCE, _MAX_ITERATIONS = 1e-3, 1e-5, 1e-5, 30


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


Pieces = Callable[[FloatArray], tuple[FloatArray, FloatArray]]


def rotation_about(axis: FloatArray, angle: float) -> FloatArray:
    """The rotation matrix (3, 3) by ``angle`` [rad] about the unit ``axis`` (3,) (Rodrigues)."""
    x, y, z = axis
    cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.asarray(np.eye(3) + np.sin(angle) * cross + (1.0 - np.cos(angle)) * (cross @ cross))


def swivel_angle(offset: FloatArray, wanted: FloatArray, axis: FloatArray) -> float:
    """The signed angle [rad] about the unit ``axis`` (3,) from ``offset`` to ``wanted`` (3,), both taken normal to
    it."""
    return float(np.arctan2(axis @ np.cross(offset, wanted), offset @ wanted - (offset @ axis) * (wanted @ axis)))


def elbow_of(arm: Arm, layout: BodyLayout, q: FloatArray) -> FloatArray:
    """The elbow joint's point of posture ``q`` relative to the shoulder centre [m] (3,)."""
    points, _ = arm.joint_frames(q)  # type: ignore[attr-defined]
    return np.asarray(points[layout.elbow_joint] - layout.shoulder)


def swivel_error(arm: Arm, layout: BodyLayout, q: FloatArray, wanted: FloatArray, axis: FloatArray) -> float:
    """How far [rad] the elbow of posture ``q`` is turned about the unit shoulder-hand ``axis`` from ``wanted``."""
    return abs(swivel_angle(elbow_of(arm, layout, q), wanted, axis))


def turned_elbow(layout: BodyLayout, elbow: FloatArray, wanted: FloatArray, axis: FloatArray) -> FloatArray:
    """The point [m] (3,) of ``elbow`` (relative to the shoulder) turned about the unit ``axis`` through the
    shoulder centre until it lies in the direction ``wanted``: the arm turned as a whole keeps its hand."""
    return np.asarray(layout.shoulder + rotation_about(axis, swivel_angle(elbow, wanted, axis)) @ elbow)


def swivelled_posture(
    arm: Arm,
    layout: BodyLayout,
    start: FloatArray,
    target: FloatArray,
    wanted: FloatArray,
    rotation: FloatArray | None,
    tolerance: float,
) -> FloatArray:
    """The posture (7,) [rad] with the hand on ``target`` [m] (and the hand frame at ``rotation``) whose elbow lies
    in the direction ``wanted`` (3,) off the shoulder-hand line, within the limits.

    From the nearest posture ``n`` (:func:`~mvreach.arms.ik.solve_ik` from ``start``), the elbow point is turned
    about the shoulder-hand line by the swivel angle from its direction to ``wanted``: the arm turned as a whole
    about that line keeps its hand, so the turned elbow and the hand are both reachable without limits, and the
    least squares of the two points (and the orientation) from ``n`` (:data:`HAND_WEIGHT` ..., Levenberg-Marquardt
    projected onto the limits) vanishes at a posture that has them. Where the limits stop the turn, it ends with
    the hand on the target (the heavier weight) and the elbow as near the turned point as they allow. That
    posture is landed exactly by :func:`~mvreach.arms.ik.solve_ik` to ``tolerance`` [m] (and [rad]). Unless its
    swivel is within :data:`CLOSE_ENOUGH` of ``wanted``, the same is tried from ``start`` (the turn from ``n``
    can run into a limit that another branch of the shoulder angles avoids). The landed posture whose elbow is
    nearest ``wanted`` is returned, ``n`` if neither comes nearer.
    """
    nearest = solve_ik(arm, target, start, rotation, tolerance=tolerance, orientation_tolerance=tolerance)
    elbow = elbow_of(arm, layout, nearest)
    axis = (target - layout.shoulder) / np.linalg.norm(target - layout.shoulder)
    across = np.eye(3) - np.outer(axis, axis)
    length = layout.human.reach
    if min(np.linalg.norm(across @ elbow), np.linalg.norm(across @ wanted)) < 1e-6 * length:
        return nearest  # a straight arm, or no wanted direction: no swivel to choose
    pieces = point_residuals(arm, layout, target, turned_elbow(layout, elbow, wanted, axis), nearest, rotation)
    best, best_angle = nearest, abs(swivel_angle(elbow, wanted, axis))
    for seed in (nearest, start):
        q = _bounded_least_squares(pieces, seed, arm.limits[:, 0], arm.limits[:, 1])
        if np.linalg.norm(arm.fk(q) - target) > REACHED * length:
            continue
        try:
            landed = solve_ik(arm, target, q, rotation, tolerance=tolerance, orientation_tolerance=tolerance)
        except ValueError:
            continue
        angle = swivel_error(arm, layout, landed, wanted, axis)
        if angle < best_angle:
            best, best_angle = landed, angle
        if best_angle <= CLOSE_ENOUGH:
            break
    return best


def hand_and_elbow(
    arm: Arm, layout: BodyLayout, q: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The hand point (3,) [m] and its Jacobian (3, n), and the elbow joint's point (3,) [m] and its Jacobian (3, n),
    at posture ``q`` (n,): in one pass where the arm offers it (``UrdfArm.hand_and_joint_point``), else from
    ``fk``, ``jacobian`` and ``joint_frames`` (the elbow moves with the joints before it, about their axes)."""
    if isinstance(arm, UrdfArm):
        return arm.hand_and_joint_point(q, layout.elbow_joint)
    points, axes = arm.joint_frames(q)  # type: ignore[attr-defined]
    elbow = points[layout.elbow_joint]
    before = (np.arange(arm.n_joints) < layout.elbow_joint)[:, None]
    moved = np.where(before, np.cross(axes, elbow - points), 0.0)  # d elbow / d q_j, (n, 3)
    return np.asarray(arm.fk(q)), np.asarray(arm.jacobian(q)), elbow, moved.T


def point_residuals(
    arm: Arm,
    layout: BodyLayout,
    target: FloatArray,
    elbow_target: FloatArray,
    reference: FloatArray,
    rotation: FloatArray | None,
) -> Pieces:
    """``q -> (residuals, Jacobian)`` of :func:`swivelled_posture`: the hand and elbow point errors per arm length,
    the orientation error (with ``rotation``) and ``q - reference``, weighted."""
    length = layout.human.reach
    identity = np.eye(arm.n_joints)

    def pieces(q: FloatArray) -> tuple[FloatArray, FloatArray]:
        hand, hand_jacobian, elbow, elbow_jacobian = hand_and_elbow(arm, layout, q)
        parts = [HAND_WEIGHT / length * (hand - target), ELBOW_WEIGHT / length * (elbow - elbow_target)]
        rows = [HAND_WEIGHT / length * hand_jacobian, ELBOW_WEIGHT / length * elbow_jacobian]
        if rotation is not None:
            pose = arm.fk_pose(q)  # type: ignore[attr-defined]
            turn = rotation @ pose[:3, :3].T
            error = 0.5 * np.array([turn[2, 1] - turn[1, 2], turn[0, 2] - turn[2, 0], turn[1, 0] - turn[0, 1]])
            parts.append(-ORIENTATION_WEIGHT * error)
            rows.append(ORIENTATION_WEIGHT * arm.pose_jacobian(q)[3:])  # type: ignore[attr-defined]
        parts.append(REFERENCE_WEIGHT * (q - reference))
        rows.append(REFERENCE_WEIGHT * identity)
        return np.concatenate(parts), np.concatenate(rows)

    return pieces


def _bounded_least_squares(pieces: Pieces, q: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """Levenberg-Marquardt on ``pieces(q) = (residuals, Jacobian)`` from ``q`` within the box ``[lower, upper]``:
    joints pressed against a bound that the descent pushes further are held there, and each step is projected
    onto the box. Stops when a step moves no joint by more than :data:`_STEP_TOLERANCE` [rad] or lowers the cost
    by less than :data:`_COST_TOLERANCE` of it, or after :data:`_MAX_ITERATIONS` steps."""
    residual, jacobian = pieces(q)
    cost = float(residual @ residual)
    damping, growth = _FIRST_DAMPING * float(np.max(np.sum(jacobian * jacobian, axis=0))), 2.0
    for _ in range(_MAX_ITERATIONS):
        gradient = jacobian.T @ residual
        held = ((q <= lower) & (gradient > 0.0)) | ((q >= upper) & (gradient < 0.0))
        free = np.where(held, 0.0, 1.0)
        normal = (jacobian.T @ jacobian) * np.outer(free, free)
        step = np.linalg.solve(normal + np.diag(damping * free + (1.0 - free)), free * gradient)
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
    return swivelled_posture(arm, layout, start, target, wanted, rotation, tolerance)
