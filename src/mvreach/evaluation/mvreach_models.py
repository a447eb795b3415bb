"""mvreach's models of the evaluation: the feedback law with fixed settings, a preset, and the comparison's variants.

Every one is a :class:`~mvreach.evaluation.movement.Model`: it states a
:class:`~mvreach.evaluation.movement.Movement` as a :class:`~mvreach.planning.problem.ReachProblem`
(``problem(movement)``, the problem :func:`mvreach.reach` would plan) and samples it, with its whole motion,
movement and settling phase, spanning the movement's total time T: movement time ``t_f = (1 - f) T`` and settling
``T_s = f T`` (f the settling share of T: the paper's 0.3 / 1.1, 0.3 s after 0.8 s, or a preset's own
``settle_fraction``), from the start to the goal posture, sampled at the movement's rate.

* :class:`LawSettings` (``mvreach``, ``mvreach_paper``, ``mvreach_calibrated`` of ``validate-human``): sigma,
  aim, settling share and velocity weight given.
* :class:`PresetLaw` (``mvreach_human`` and ``mvreach_human_cv``): a :class:`~mvreach.planning.preset.Preset`
  (:func:`preset_motion`).
* :class:`MvreachModel` (``mvreach compare``): the law of Kim, Jang & Park (2014), eq. 44, with ``aim="goal"``
  (the arm ends at rest exactly at the goal): the paper's law with ``sigma = 0.2`` (``"mvreach_paper"``),
  ``sigma="auto"`` (the paper's table, ``"mvreach_auto"``), and the shipped human preset with its lag
  (``"mvreach_human"``), with the endpoint variance: the trace of ``J P_q J^T`` at t_f, with ``P_q`` the exact
  joint-position covariance of the noisy law (:func:`mvreach.endpoint_moments`) and J the arm's Jacobian at the
  goal (linearised FK).

``run(trial, arm)``, the older form of the validation's models (:class:`TrialModel`), plans the trial's movement
(:func:`~mvreach.evaluation.recorded.recorded_movement`) and returns times, angles and sigma.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.protocols import Arm
from mvreach.core.motion import Motion
from mvreach.evaluation.movement import PAPER_SETTLE_SHARE_OF_TOTAL, Movement, Trajectory
from mvreach.evaluation.recorded import recorded_movement
from mvreach.human.recordings import Trial
from mvreach.planning.preset import Preset, load_preset
from mvreach.planning.problem import ReachProblem
from mvreach.stochastic.moments import endpoint_moments

__all__ = [
    "DEFAULT_SETTLE_FRACTION",
    "LawSettings",
    "MvreachModel",
    "PresetLaw",
    "TrialModel",
    "preset_motion",
    "preset_problem",
]

#: Settling share of the recorded time T: the paper's 0.3 s of 0.8 + 0.3 s.
DEFAULT_SETTLE_FRACTION = PAPER_SETTLE_SHARE_OF_TOTAL


class TrialModel(Protocol):
    """A model that :func:`mvreach.evaluation.trial_measures.compare_trial` can run on a trial (the older form)."""

    def run(self, trial: Trial, arm: Arm | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Times (N,) [s], joint angles (N, 7) [rad] and sigma (7,) of the model's motion over the trial."""
        ...


def _trajectory(motion: Motion, endpoint_variance: float | None = None) -> Trajectory:
    """A motion of :func:`mvreach.reach` as a trajectory; hand (N, 0) when planned without an arm."""
    hand = np.empty((motion.t.shape[0], 0)) if motion.hand is None else motion.hand
    return Trajectory(motion.t, motion.q, hand, endpoint_variance, np.asarray(motion.sigma))


def _run(model: Any, trial: Trial, arm: Arm | None) -> tuple[FloatArray, FloatArray, FloatArray]:
    trajectory = model.plan(recorded_movement(trial, arm, rate=trial.rate))
    assert trajectory.sigma is not None  # every mvreach model reports its sigma
    return trajectory.t, trajectory.q, trajectory.sigma


@dataclass(frozen=True)
class LawSettings:
    """The feedback law with fixed settings (see the module docstring).

    ``sigma`` is ``"auto"`` or numbers (scalar or (n,)); ``velocity_weight`` None keeps the package's D;
    ``settle_fraction`` is the settling share f of the total time T; ``name`` names the model in tables.
    """

    sigma: float | str | tuple[float, ...] = "auto"
    aim: str = "goal"
    settle_fraction: float = DEFAULT_SETTLE_FRACTION
    velocity_weight: float | None = None
    name: str = "mvreach"

    def problem(self, movement: Movement) -> ReachProblem:
        """The reach problem of the law over ``movement``: t_f = (1 - f) T, T_s = f T."""
        total = movement.total_time
        n = movement.start.shape[0]
        weights = None if self.velocity_weight is None else np.r_[np.ones(n), np.full(n, self.velocity_weight)]
        sigma: Any = self.sigma if isinstance(self.sigma, str) else np.asarray(self.sigma)
        return ReachProblem.resolve(
            movement.start,
            movement.goal,
            (1.0 - self.settle_fraction) * total,
            sigma=sigma,
            weights=weights,
            arm=movement.arm,
            settle=self.settle_fraction * total,
            rate=movement.sample_rate,
            aim=self.aim,
        )

    def plan(self, movement: Movement) -> Trajectory:
        """The law's motion over ``movement`` (sigma in ``Trajectory.sigma``)."""
        return _trajectory(self.problem(movement).sample())

    def run(self, trial: Trial, arm: Arm | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Times (N,) [s], joint angles (N, 7) [rad] and sigma (7,) of the law's motion over the trial."""
        return _run(self, trial, arm)


def preset_problem(preset: Preset, movement: Movement) -> ReachProblem:
    """The reach problem of ``preset`` over ``movement`` (aim "goal"): t_f and T_s split the total time T by the
    preset's settling share (:meth:`~mvreach.planning.preset.Preset.split`), sigma, weights and lag are the
    preset's part for the movement's joints (:meth:`~mvreach.planning.preset.Preset.problem_part`; the groups of
    the 7-joint HumanArm), sampled at the movement's rate on its arm."""
    duration, settle = preset.split(movement.total_time)
    part = preset.problem_part(movement.start.shape[0])
    return ReachProblem.resolve(
        movement.start,
        movement.goal,
        duration,
        sigma=part.sigma,
        weights=part.weights,
        lag=part.lag,
        settle=settle,
        arm=movement.arm,
        rate=movement.sample_rate,
        aim="goal",
    )


def preset_motion(preset: Preset, trial: Trial | Movement, arm: Arm | None = None) -> Motion:
    """The motion of ``preset`` over a trial or a movement (:func:`preset_problem`, sampled).

    A trial is sampled at its rate, on ``arm`` (optional, fills the hand path); a movement at its
    :attr:`~mvreach.evaluation.movement.Movement.sample_rate`, on its arm.
    """
    movement = recorded_movement(trial, arm, rate=trial.rate) if isinstance(trial, Trial) else trial
    return preset_problem(preset, movement).sample()


@dataclass(frozen=True)
class PresetLaw:
    """A :class:`~mvreach.planning.preset.Preset` as a model (see the module docstring)."""

    preset: Preset
    name: str = "mvreach_human"

    def problem(self, movement: Movement) -> ReachProblem:
        """The reach problem of the preset over ``movement`` (:func:`preset_problem`)."""
        return preset_problem(self.preset, movement)

    def plan(self, movement: Movement) -> Trajectory:
        """The preset's motion over ``movement`` (sigma in ``Trajectory.sigma``)."""
        return _trajectory(self.problem(movement).sample())

    def run(self, trial: Trial, arm: Arm | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Times (N,) [s], joint angles (N, 7) [rad] and sigma (7,) of the preset's motion over the trial."""
        return _run(self, trial, arm)


@dataclass(frozen=True)
class MvreachModel:
    """mvreach's law through :func:`mvreach.reach` with its endpoint variance (see the module docstring).

    Attributes
    ----------
    name : str
        Model name.
    sigma : float, str or None
        ``sigma`` of :func:`mvreach.reach` (0.2, ``"auto"``; None with a preset).
    preset : str or None
        ``preset`` of :func:`mvreach.reach` (``"human"``).
    """

    name: str = "mvreach_paper"
    sigma: float | str | None = 0.2
    preset: str | None = None

    def problem(self, movement: Movement) -> ReachProblem:
        """The reach problem of the variant over ``movement``; ``ValueError`` when the arm does not support it."""
        # the whole motion (t_f + T_s) spans T, like the other models' rest-to-rest motions
        share = load_preset(self.preset).settle_fraction if self.preset else DEFAULT_SETTLE_FRACTION
        total = movement.total_time
        return ReachProblem.resolve(
            movement.start,
            movement.goal,
            duration=(1.0 - share) * total,
            sigma=self.sigma,
            arm=movement.arm,
            aim="goal",
            preset=self.preset,
            settle=None if self.preset else share * total,  # a preset sets f T itself
            rate=movement.sample_rate,
        )

    def plan(self, movement: Movement) -> Trajectory:
        """Plan ``movement`` (:meth:`problem`, sampled) with the endpoint variance of the noisy law."""
        motion = self.problem(movement).sample()
        _, cov = endpoint_moments(
            movement.start, motion.target, motion.duration, motion.sigma, motion.weights, motion.lag
        )
        n = movement.start.shape[0]
        jac = np.asarray(movement.arm.jacobian(movement.goal), dtype=float)
        variance = float(np.trace(jac @ cov[:n, :n] @ jac.T))
        assert motion.hand is not None  # an arm was given
        return _trajectory(motion, variance)
