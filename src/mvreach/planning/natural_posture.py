"""A human-like end posture for a hand target: the redundancy of a 7-DOF arm resolved as people resolve it.

A hand target leaves four of the seven joints of a human arm free (three with an orientation): the elbow can
swivel about the shoulder-hand axis, and the forearm and wrist can take many angles. :func:`natural_posture`
picks the posture in two steps:

1. **Prediction.** A per-joint linear (ridge) regression (:class:`PostureModel`) predicts the end posture ``qhat`` from
   what a user has: the start posture (7 angles [rad]) and the hand target relative to the shoulder in units of
   the arm's length (the straight-arm reach), mirrored to the right side for a left arm (the angles keep their
   anatomical meaning on both sides), with its quadratic terms and its distance, the hand's displacement from its
   start position (``arm.fk(start)``, same units) and its length, and the products of the start angles with the
   target: 42 features (:func:`posture_features`). The features are standardised and clipped to the range seen in
   the fit, so that a target far from the fitted ones does not extrapolate the quadratic terms.
2. **Projection.** The posture nearest ``qhat`` in the norm ``sum_j w_j (q_j - qhat_j)^2`` that puts the hand
   exactly on the target (and the orientation, when given), within the joint limits
   (:mod:`mvreach.planning.posture_ik`). The weights ``w_j`` are the inverse cross-validated mean squared
   errors of the prediction of joint j: the IK moves the joints the model predicts worst.

The model is fitted by :func:`mvreach.human.posture_fit.fit_posture_model` on the UE-ADL development set; the
one shipped with the human preset is :func:`shipped_posture_model`. What it was fitted on limits what it knows:
reaches towards the edge of the workspace (forward to the maximal reach, across to the other side), hands at
86-100 % of the arm's length from the shoulder, the last posture of a reach of healthy adults.
"""

from __future__ import annotations

import math
import weakref
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_vector
from mvreach.arms.base import check_within_limits
from mvreach.arms.human import HumanArm
from mvreach.arms.ik import _rotation_matrix, solve_ik
from mvreach.arms.protocols import Arm
from mvreach.planning.posture_ik import project_posture, zero_posture_chain
from mvreach.planning.posture_model import N_FEATURES, POSTURE_FORMAT, PostureModel, posture_features
from mvreach.planning.posture_transfer import body_layout, transferred_posture, transfers_to
from mvreach.planning.preset import load_preset

#: Landing tolerance of :func:`natural_posture` [m], and [rad] for the orientation.
TOLERANCE = 1e-6
#: Restarts of the last-resort inverse kinematics on the equivalent HumanArm of another arm: a target a person
#: cannot reach within the anatomical limits gets the nearest posture instead, soon.
_TRANSFER_RESTARTS = 1
#: Orientation error weight [m/rad] of the projection (as :func:`mvreach.arms.ik.solve_ik`).
ORIENTATION_WEIGHT = 0.1

_N_JOINTS = 7
__all__ = ["N_FEATURES", "POSTURE_FORMAT", "PostureModel", "knows_arm", "natural_posture", "posture_features",
           "shipped_posture_model"]  # fmt: skip


@lru_cache(maxsize=1)
def shipped_posture_model() -> PostureModel:
    """The posture model shipped with the human preset (``load_preset("human").posture``).

    Raises
    ------
    LookupError
        If the shipped preset has no ``"posture"`` entry (pass a :class:`PostureModel` as ``model`` instead).
    """
    model = load_preset("human").posture
    if model is None:
        raise LookupError(
            "the shipped human preset (mvreach/data/preset_human.json) has no 'posture' entry: pass a "
            "PostureModel as model= (mvreach.human.posture_fit.fit_posture_model fits one)"
        )
    return model


def _resolve_model(model: object) -> PostureModel:
    if isinstance(model, PostureModel):
        return model
    if isinstance(model, str):
        if model != "human":
            raise ValueError(f"model must be 'human' or a PostureModel, got {model!r}")
        return shipped_posture_model()
    raise TypeError(f"model must be 'human' or a PostureModel, got {type(model).__name__}")


def _orientation(value: ArrayLike) -> FloatArray:
    """``value`` as a rotation matrix (3, 3): the check of solve_ik's ``target_orientation``, named here."""
    try:
        return np.ascontiguousarray(_rotation_matrix(value))
    except (ValueError, TypeError) as error:
        raise type(error)(str(error).replace("target_orientation", "orientation")) from None


def knows_arm(arm: object) -> bool:
    """True for an arm the posture model serves: a :class:`~mvreach.arms.human.HumanArm` (any lengths, side and
    limits), which it is fitted for, or an arm it is carried to through the elbow's swivel
    (:func:`~mvreach.planning.posture_transfer.transfers_to`: 7 joints with a shoulder, an elbow and body axes)."""
    return isinstance(arm, HumanArm) or transfers_to(arm)


def natural_posture(
    arm: Arm,
    start: ArrayLike,
    hand_target: ArrayLike,
    orientation: ArrayLike | None = None,
    model: PostureModel | str = "human",
) -> FloatArray:
    """A human-like end posture that puts the hand exactly on ``hand_target``, within the arm's limits.

    The posture model predicts the end posture from the start posture and the target, and the nearest posture
    to that prediction on the target is returned (see the module docstring). Deterministic.

    Parameters
    ----------
    arm : Arm
        A :class:`~mvreach.arms.human.HumanArm` (any segment lengths, side and limits), which the model is fitted
        for; or a 7-joint arm that declares ``shoulder_joints``, ``elbow_joint`` and ``body_axes`` (a
        :class:`~mvreach.arms.urdf.UrdfArm` such as ``load_arm("human_urdf")`` or ``load_arm("panda")``), which
        gets the human elbow swivel (:mod:`mvreach.planning.posture_transfer`). Other arms raise ``ValueError``.
    start : array_like, shape (7,)
        Start posture [rad], within the limits.
    hand_target : array_like, shape (3,)
        Hand point target [m] in the arm's base frame (for a HumanArm: the fingertip, relative to the
        shoulder).
    orientation : array_like, shape (3, 3), optional
        Hand rotation in the base frame (the frame of :meth:`HumanArm.fk_pose`); reached to 1e-6 rad.
    model : PostureModel or "human"
        The fitted model; ``"human"``: the one shipped with the human preset (:func:`shipped_posture_model`).

    Returns
    -------
    ndarray, shape (7,)
        End posture [rad] within ``arm.limits`` with ``|arm.fk(q) - hand_target| <= 1e-6`` m.

    Raises
    ------
    ValueError
        For an arm that is no HumanArm, a start of the wrong shape, NaN or outside the limits, a target of the
        wrong shape or NaN, or a target the arm cannot reach within its limits (naming it).
    TypeError
        For a model that is neither a PostureModel nor ``"human"``, or an arm that is no arm.
    """
    if not knows_arm(arm):
        raise ValueError(
            f"natural_posture supports mvreach.HumanArm and arms with 7 joints that declare shoulder_joints, "
            f"elbow_joint and body_axes (UrdfArm: the human URDF, the Panda), got {type(arm).__name__}: for other "
            "arms use mvreach.arms.ik.solve_ik (the nearest posture)"
        )
    fitted = _resolve_model(model)
    q0 = as_vector("start", start, arm.n_joints)
    check_within_limits(arm, "start", q0)
    target = as_vector("hand_target", hand_target, 3)
    rotation = None if orientation is None else _orientation(orientation)
    if isinstance(arm, HumanArm):
        _check_reach(target, arm.reach)
        return _human_posture(arm, fitted, q0, target, rotation)
    layout = body_layout(arm)

    def human_start(human: HumanArm, hand: FloatArray) -> FloatArray:
        try:
            return _nearest_on_target(human, fitted, mean_start, mean_start, hand, None, _TRANSFER_RESTARTS)
        except ValueError:  # a start hand the equivalent arm cannot reach within its limits
            return mean_start

    def human_posture(human: HumanArm, begun: FloatArray, human_target: FloatArray) -> FloatArray:
        return _human_posture(human, fitted, begun, human_target, None, _TRANSFER_RESTARTS)

    limits = layout.human.limits
    mean_start: FloatArray = np.clip(np.asarray(fitted.feature_mean[:_N_JOINTS]), limits[:, 0], limits[:, 1])
    try:
        return transferred_posture(arm, q0, target, rotation, human_start, human_posture, TOLERANCE)
    except ValueError as error:
        raise ValueError(f"natural_posture: hand_target {target.tolist()}: {error}") from None


def _check_reach(target: FloatArray, reach: float) -> None:
    distance = float(np.linalg.norm(target))
    if distance > reach + TOLERANCE:
        raise ValueError(
            f"hand_target {target.tolist()} is beyond the reach of this arm: it is {distance:.4g} m from the "
            f"shoulder, the straight arm reaches {reach:.4g} m"
        )


def _human_posture(
    arm: HumanArm,
    fitted: PostureModel,
    q0: FloatArray,
    target: FloatArray,
    rotation: FloatArray | None,
    restarts: int = 10,
) -> FloatArray:
    """The two steps of the module docstring on a HumanArm, for checked inputs."""
    mirror = -1.0 if arm.side == "left" else 1.0
    preferred = fitted.predict(posture_features(q0, target, arm.reach, mirror, arm.fk(q0)))
    return _nearest_on_target(arm, fitted, np.ascontiguousarray(preferred), q0, target, rotation, restarts)


def _nearest_on_target(
    arm: HumanArm,
    fitted: PostureModel,
    preferred: FloatArray,
    q0: FloatArray,
    target: FloatArray,
    rotation: FloatArray | None,
    restarts: int = 10,
) -> FloatArray:
    """Step 2 of the module docstring: the posture nearest ``preferred`` in the model's weights with the hand on
    ``target`` (and ``rotation``), within the limits; ``q0`` is the second first guess, ``restarts`` those of the
    damped least squares that is the last resort."""
    lower, upper = np.ascontiguousarray(arm.limits[:, 0]), np.ascontiguousarray(arm.limits[:, 1])
    chain = _chain_of(arm)
    winv = 1.0 / np.asarray(fitted.weights)
    wanted = rotation if rotation is not None else np.eye(3)

    def project(initial: FloatArray) -> FloatArray:
        q, _, _, _ = project_posture(preferred, initial, winv, lower, upper, *chain, target, wanted,
                                  rotation is not None, ORIENTATION_WEIGHT)  # fmt: skip
        return np.asarray(q)

    centre = np.where(np.isfinite(lower) & np.isfinite(upper), 0.5 * (lower + upper), 0.0)
    for initial in (preferred, q0, centre):  # from the prediction, then (a target far from it) from the start
        q = project(initial)
        if _lands(arm, q, target, rotation):
            return q
    # neither landed (a target near the limits, far from the prediction): damped least squares, then the
    # projection from there
    seed = np.clip(preferred, lower, upper)
    try:
        landed = solve_ik(arm, target, seed, rotation, tolerance=TOLERANCE, orientation_tolerance=TOLERANCE,
                          restarts=restarts)  # fmt: skip
    except ValueError as error:
        raise ValueError(f"natural_posture: hand_target {target.tolist()}: {error}") from None
    q = project(landed)
    return q if _lands(arm, q, target, rotation) else np.clip(landed, lower, upper)


def _lands(arm: HumanArm, q: FloatArray, target: FloatArray, rotation: FloatArray | None) -> bool:
    """Whether ``q`` is within the limits and puts the hand on ``target`` (and ``rotation``) to the tolerance."""
    if not np.all(np.isfinite(q)) or np.any(q < arm.limits[:, 0]) or np.any(q > arm.limits[:, 1]):
        return False
    if rotation is None:
        return float(np.linalg.norm(arm.fk(q) - target)) <= TOLERANCE
    pose = arm.fk_pose(q)
    cos = 0.5 * (np.trace(rotation @ pose[:3, :3].T) - 1.0)
    angle = math.acos(min(1.0, max(-1.0, float(cos))))
    return float(np.linalg.norm(pose[:3, 3] - target)) <= TOLERANCE and angle <= TOLERANCE


_CHAINS: weakref.WeakKeyDictionary[HumanArm, tuple[FloatArray, FloatArray, FloatArray]] = weakref.WeakKeyDictionary()


def _chain_of(arm: HumanArm) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`zero_posture_chain` of ``arm``, cached per arm (HumanArms are immutable and hash by identity)."""
    chain = _CHAINS.get(arm)
    if chain is None:
        chain = _CHAINS[arm] = zero_posture_chain(arm)
    return chain
