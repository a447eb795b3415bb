"""From the hand target: models that get only what a user has (``mvreach validate-human --from-hand``).

A user of a humanoid or a collaborative arm has no recorded end posture: only the start posture, a hand target
(and perhaps the hand's orientation) and a time. A :class:`FromHandMovement` holds exactly that and nothing
else: it has no goal posture and no recording, so a model planning one cannot read the recorded end posture.
A :class:`FromHandModel` chooses its own end posture (:attr:`FromHandModel.posture`, a :data:`PostureRule`) and
plans a rest-to-rest motion to it with an ordinary :class:`~mvreach.evaluation.movement.Model`
(:attr:`FromHandModel.motion`), on a :class:`~mvreach.evaluation.movement.Movement` built from the posture it
chose. :class:`HandTargetView` puts a from-hand model behind the evaluation's ``Model`` interface: it turns the
recorded movement into its :class:`FromHandMovement` (:func:`from_hand_movement`: the hand target is the
forward kinematics of the recorded end posture, the orientation its ``fk_pose`` rotation) and hands the model
that alone; it keeps what the checks need (the chosen posture, where the hand lands) in
:attr:`HandTargetView.checks`.

The models of ``--from-hand`` (:func:`from_hand_models`):

* ``mvreach_human``: the human preset with its posture model (:func:`model_posture`), planned like
  :class:`~mvreach.evaluation.mvreach_models.PresetLaw`;
* ``mvreach_human_nearest``: the same preset to the nearest IK posture (:func:`nearest_posture`, damped least
  squares from the start: :func:`mvreach.arms.ik.solve_ik`);
* ``minimum_jerk_joint``: minimum jerk per joint to the nearest IK posture;
* ``minimum_jerk_hand``: the straight minimum-jerk hand line to the target
  (:class:`~mvreach.evaluation.reference_models.MinimumJerkHandModel`; its joints by resolved-rate IK, with the
  nearest IK posture as the null-space reference);
* ``mvreach_human_cv`` joins fold by fold (:mod:`mvreach.evaluation.from_hand_validation`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.ik import solve_ik
from mvreach.arms.protocols import Arm, PosedArm
from mvreach.evaluation.movement import Model, Movement, Trajectory
from mvreach.evaluation.mvreach_models import PresetLaw
from mvreach.evaluation.reference_models import MinimumJerkHandModel, MinimumJerkJointModel
from mvreach.planning.natural_posture import natural_posture, shipped_posture_model
from mvreach.planning.preset import Preset

__all__ = [
    "FromHandModel",
    "FromHandMovement",
    "HandTargetView",
    "PostureRule",
    "from_hand_models",
    "from_hand_movement",
    "model_posture",
    "nearest_posture",
    "posture_rule",
]

#: A posture rule: (arm, start (n,) [rad], hand target (d,) [m], orientation (3, 3) or None) -> end posture (n,).
PostureRule = Callable[[Arm, FloatArray, FloatArray, FloatArray | None], FloatArray]


@dataclass(frozen=True)
class FromHandMovement:
    """What a user has for one reach: no goal posture, no recording.

    Attributes
    ----------
    name : str
        Identifier of the movement (the trial's name).
    arm : Arm
        The arm (a HumanArm sized to the participant for the UE-ADL trials).
    start : FloatArray, shape (n,)
        Start posture [rad].
    hand_target : FloatArray, shape (d,)
        Hand target [m] in the arm's base frame.
    total_time : float
        The whole time T [s] the motion fills (the recorded time, or the natural duration).
    orientation : FloatArray, shape (3, 3), or None
        The hand's target orientation (rotation matrix in the base frame), if given.
    rate : float
        Sampling rate [Hz] of the models.
    """

    name: str
    arm: Any
    start: FloatArray
    hand_target: FloatArray
    total_time: float
    orientation: FloatArray | None = None
    rate: float | None = None

    def movement_to(self, goal: FloatArray) -> Movement:
        """The evaluation :class:`Movement` from the start to the posture ``goal`` a model chose (no recording)."""
        return Movement(self.name, self.arm, self.start, np.asarray(goal, dtype=float), self.total_time, rate=self.rate)


def from_hand_movement(
    movement: Movement, with_orientation: bool = False, total_time: float | None = None
) -> FromHandMovement:
    """The :class:`FromHandMovement` of a recorded movement: its start, the hand at its goal posture (and with
    ``with_orientation`` the hand's rotation there: ``fk_pose``), its total time or ``total_time`` [s]."""
    arm = movement.arm
    target = np.asarray(arm.fk(movement.goal), dtype=float)
    orientation = None
    if with_orientation:
        if not isinstance(arm, PosedArm):
            raise TypeError(f"with_orientation needs an arm with fk_pose; {type(arm).__name__} has none")
        orientation = np.asarray(arm.fk_pose(movement.goal), dtype=float)[:3, :3]
    total = movement.total_time if total_time is None else float(total_time)
    return FromHandMovement(movement.name, arm, movement.start.copy(), target, total, orientation, movement.rate)


def nearest_posture(arm: Arm, start: FloatArray, target: FloatArray, orientation: FloatArray | None) -> FloatArray:
    """The nearest IK posture: damped least squares from the start (:func:`mvreach.arms.ik.solve_ik`)."""
    return solve_ik(arm, target, start, orientation)


def model_posture(model: Any = "human") -> PostureRule:
    """The posture rule of a posture model (``"human"`` or a fitted
    :class:`~mvreach.planning.posture_model.PostureModel`):
    :func:`mvreach.planning.natural_posture.natural_posture`."""

    def posture(arm: Arm, start: FloatArray, target: FloatArray, orientation: FloatArray | None) -> FloatArray:
        return natural_posture(arm, start, target, orientation, model=model)  # a ValueError for arms it lacks

    return posture


def posture_rule(model: Any = "human") -> tuple[PostureRule, str | None]:
    """The posture rule of ``model`` (:func:`model_posture`) and None, or, when there is no posture model (None,
    or ``"human"`` and the shipped preset has no posture entry), :func:`nearest_posture` and a note saying so."""
    if model is None:
        return nearest_posture, "the preset has no posture model: the nearest IK posture"
    if isinstance(model, str):
        try:
            shipped_posture_model()
        except LookupError as error:
            return nearest_posture, f"the nearest IK posture instead of the posture model: {error}"
    return model_posture(model), None


@dataclass(frozen=True)
class FromHandModel:
    """A posture rule and a motion model: the posture chosen from the hand target, then the motion to it.

    Attributes
    ----------
    name : str
        The model's name in the tables.
    posture : PostureRule
        Chooses the end posture from the start, the hand target and the orientation.
    motion : Model
        Plans the motion from the start to that posture over the movement's total time.
    """

    name: str
    posture: PostureRule
    motion: Model

    def goal(self, movement: FromHandMovement) -> FloatArray:
        """The end posture (n,) [rad] the model chooses for ``movement``."""
        if not isinstance(movement, FromHandMovement):
            raise TypeError(f"movement must be a FromHandMovement (no goal posture), got {type(movement).__name__}")
        chosen = self.posture(movement.arm, movement.start, movement.hand_target, movement.orientation)
        return np.asarray(chosen, dtype=float)

    def plan_to(self, movement: FromHandMovement, goal: FloatArray) -> Trajectory:
        """The motion to the posture ``goal`` (from :meth:`goal`)."""
        return self.motion.plan(movement.movement_to(goal))

    def plan(self, movement: FromHandMovement) -> Trajectory:
        """Choose the posture and plan the motion to it."""
        return self.plan_to(movement, self.goal(movement))


@dataclass(frozen=True)
class HandCheck:
    """What :class:`HandTargetView` keeps of one plan: the posture chosen (n,) [rad], the last planned posture
    (n,) [rad], the distance [m] from the hand there to the target and, when an orientation was given, the angle
    [rad] of the rotation from the hand's orientation there to it (else NaN)."""

    goal: FloatArray
    end: FloatArray
    landing_error: float
    orientation_error: float = float("nan")


@dataclass(frozen=True)
class HandTargetView:
    """A :class:`FromHandModel` as an evaluation ``Model``: it is handed the :class:`FromHandMovement` of the
    recorded movement only (:func:`from_hand_movement`), and records a :class:`HandCheck` per movement name.

    ``total_time`` maps the recorded movement to the time the model gets (None: the recorded time).
    """

    model: FromHandModel
    with_orientation: bool = False
    total_time: Callable[[FromHandMovement], float] | None = None
    checks: dict[str, HandCheck] = field(default_factory=dict, compare=False)

    @property
    def name(self) -> str:
        """The from-hand model's name."""
        return self.model.name

    def plan(self, movement: Movement) -> Trajectory:
        """The from-hand model's plan of the hand target of ``movement`` (see the class docstring)."""
        given = from_hand_movement(movement, self.with_orientation)
        if self.total_time is not None:
            given = replace(given, total_time=self.total_time(given))
        goal = self.model.goal(given)
        trajectory = self.model.plan_to(given, goal)
        end = np.asarray(trajectory.q[-1], dtype=float)
        landing = float(np.linalg.norm(np.asarray(given.arm.fk(end), dtype=float) - given.hand_target))
        turn = float("nan")
        if given.orientation is not None:
            rotation = np.asarray(given.arm.fk_pose(end), dtype=float)[:3, :3]
            turn = float(np.arccos(np.clip((np.trace(rotation.T @ given.orientation) - 1.0) / 2.0, -1.0, 1.0)))
        self.checks[movement.name] = HandCheck(goal, end, landing, turn)
        return trajectory


def from_hand_models(preset: Preset | None, posture: PostureRule | None = None) -> tuple[FromHandModel, ...]:
    """The from-hand models (module docstring), in table order; without a preset only the two minimum-jerk ones.

    ``posture`` is the rule of ``mvreach_human`` (default: :func:`posture_rule` of the preset's posture model).
    """
    models: list[FromHandModel] = []
    if preset is not None:
        human = posture if posture is not None else posture_rule(preset.posture)[0]
        models += [
            FromHandModel("mvreach_human", human, PresetLaw(preset)),
            FromHandModel("mvreach_human_nearest", nearest_posture, PresetLaw(preset, name="mvreach_human_nearest")),
        ]
    models += [
        FromHandModel("minimum_jerk_joint", nearest_posture, MinimumJerkJointModel()),
        FromHandModel("minimum_jerk_hand", nearest_posture, MinimumJerkHandModel(hand_path="line")),
    ]
    return tuple(models)
