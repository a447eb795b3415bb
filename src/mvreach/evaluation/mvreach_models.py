"""mvreach's models of the evaluation: the feedback law with fixed settings, a preset, and the comparison's variants.

Every one is a :class:`~mvreach.evaluation.movement.Model`: it plans a
:class:`~mvreach.evaluation.movement.Movement` by :func:`mvreach.reach` with its whole motion, movement and
settling phase, spanning the movement's total time T: movement time ``t_f = (1 - f) T`` and settling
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
from mvreach.core.motion import Motion
from mvreach.evaluation.movement import PAPER_SETTLE_SHARE_OF_TOTAL, Movement, Trajectory
from mvreach.evaluation.recorded import recorded_movement
from mvreach.human.recordings import Trial
from mvreach.planning.preset import Preset, load_preset
from mvreach.planning.reach import reach
from mvreach.stochastic.moments import endpoint_moments

__all__ = [
    "DEFAULT_SETTLE_FRACTION",
    "LawSettings",
    "MvreachModel",
    "PresetLaw",
    "TrialModel",
    "preset_motion",
]

#: Settling share of the recorded time T: the paper's 0.3 s of 0.8 + 0.3 s.
DEFAULT_SETTLE_FRACTION = PAPER_SETTLE_SHARE_OF_TOTAL


class TrialModel(Protocol):
    """A model that :func:`mvreach.evaluation.trial_measures.compare_trial` can run on a trial (the older form)."""

    def run(self, trial: Trial, arm: Any = None) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Times (N,) [s], joint angles (N, 7) [rad] and sigma (7,) of the model's motion over the trial."""
        ...


def _trajectory(motion: Motion, endpoint_variance: float | None = None) -> Trajectory:
    """A motion of :func:`mvreach.reach` as a trajectory; hand (N, 0) when planned without an arm."""
    hand = np.empty((motion.t.shape[0], 0)) if motion.hand is None else motion.hand
    return Trajectory(motion.t, motion.q, hand, endpoint_variance, np.asarray(motion.sigma))


def _run(model: Any, trial: Trial, arm: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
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

    def plan(self, movement: Movement) -> Trajectory:
        """The law's motion over ``movement`` (sigma in ``Trajectory.sigma``)."""
        total = movement.total_time
        n = movement.start.shape[0]
        weights = None if self.velocity_weight is None else np.r_[np.ones(n), np.full(n, self.velocity_weight)]
        sigma: Any = self.sigma if isinstance(self.sigma, str) else np.asarray(self.sigma)
        motion = reach(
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
        return _trajectory(motion)

    def run(self, trial: Trial, arm: Any = None) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Times (N,) [s], joint angles (N, 7) [rad] and sigma (7,) of the law's motion over the trial."""
        return _run(self, trial, arm)


def preset_motion(preset: Preset, trial: Trial | Movement, arm: Any = None) -> Motion:
    """The motion of :func:`mvreach.reach` with ``preset`` over a trial or a movement (aim "goal").

    A trial is sampled at its rate, on ``arm`` (optional, fills the hand path); a movement at its
    :attr:`~mvreach.evaluation.movement.Movement.sample_rate`, on its arm. The groups are those of the
    7-joint HumanArm.
    """
    movement = recorded_movement(trial, arm, rate=trial.rate) if isinstance(trial, Trial) else trial
    arguments = preset.reach_kwargs(movement.start.shape[0], movement.total_time)
    return reach(movement.start, movement.goal, arm=movement.arm, rate=movement.sample_rate, aim="goal", **arguments)


@dataclass(frozen=True)
class PresetLaw:
    """A :class:`~mvreach.planning.preset.Preset` as a model (see the module docstring)."""

    preset: Preset
    name: str = "mvreach_human"

    def plan(self, movement: Movement) -> Trajectory:
        """The preset's motion over ``movement`` (sigma in ``Trajectory.sigma``)."""
        return _trajectory(preset_motion(self.preset, movement))

    def run(self, trial: Trial, arm: Any = None) -> tuple[FloatArray, FloatArray, FloatArray]:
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

    def plan(self, movement: Movement) -> Trajectory:
        """Plan ``movement`` with :func:`mvreach.reach`; ``ValueError`` when the arm does not support the variant."""
        # the whole motion (t_f + T_s) spans T, like the other models' rest-to-rest motions
        share = load_preset(self.preset).settle_fraction if self.preset else DEFAULT_SETTLE_FRACTION
        total = movement.total_time
        motion = reach(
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
        _, cov = endpoint_moments(
            movement.start, motion.target, motion.duration, motion.sigma, motion.weights, motion.lag
        )
        n = movement.start.shape[0]
        jac = np.asarray(movement.arm.jacobian(movement.goal), dtype=float)
        variance = float(np.trace(jac @ cov[:n, :n] @ jac.T))
        assert motion.hand is not None  # an arm was given
        return _trajectory(motion, variance)
