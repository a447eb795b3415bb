"""The reference models beside mvreach's (:mod:`mvreach.evaluation.mvreach_models`): minimum jerk, Ruckig and the
recorded human, behind :class:`~mvreach.evaluation.movement.Model`.

* :class:`MinimumJerkJointModel` / :class:`MinimumJerkHandModel`: Flash & Hogan (1985) minimum jerk,
  ``x(t) = x0 + (x1 - x0)(10 tau^3 - 15 tau^4 + 6 tau^5)``, ``tau = t / T``, per joint or on the straight hand
  line with resolved-rate IK (:mod:`mvreach.human.minimum_jerk`).
* :class:`RuckigModel`: Ruckig's time-optimal jerk-limited rest-to-rest trajectory (Berscheid & Kroeger 2021;
  the ``compare`` extra). Ruckig is given the movement time T as ``minimum_duration`` and limits chosen so that
  its time-optimal duration equals T: per joint i with amplitude D_i, base limits from the peaks of minimum
  jerk, ``v_i = 1.875 D_i / T``, ``a_i = 5.774 D_i / T^2``, ``j_i = 60 D_i / T^3``; Ruckig's time-optimal
  duration T0 under them is computed, and the limits are rescaled by time scaling, ``v c, a c^2, j c^3`` with
  ``c = T0 / T`` (a trajectory feasible for the base limits, replayed ``c`` times faster, is feasible for the
  scaled ones), so the time-optimal duration becomes T exactly; ``minimum_duration = T`` guards it.
* :class:`RecordedHumanModel`: the movement's recording itself (``human_recorded``), its hand by the forward
  kinematics of the recorded angles (:meth:`~mvreach.evaluation.movement.Recording.kinematic_hand`).

Every model samples at the movement's times (:meth:`~mvreach.evaluation.movement.Movement.sample_times`: 1 kHz,
or the recording's samples) and returns the hand by the arm's forward kinematics of its joint angles (the
straight line itself for :class:`MinimumJerkHandModel` with ``hand_path="line"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from mvreach._checks import FloatArray
from mvreach._extras import require
from mvreach.arms.protocols import Arm
from mvreach.evaluation.movement import Movement, Trajectory
from mvreach.human.minimum_jerk import minimum_jerk_hand, minimum_jerk_joint

__all__ = ["MinimumJerkHandModel", "MinimumJerkJointModel", "RecordedHumanModel", "RuckigModel"]

#: Peaks of the minimum-jerk profile per unit amplitude and time: velocity, acceleration, jerk.
_MINIMUM_JERK_PEAKS = (1.875, 10.0 / np.sqrt(3.0), 60.0)


def _hand(arm: Arm, q: FloatArray) -> FloatArray:
    return np.asarray(arm.fk(q), dtype=float)


@dataclass(frozen=True)
class MinimumJerkJointModel:
    """Minimum jerk per joint over the movement time (:func:`mvreach.human.minimum_jerk.minimum_jerk_joint`)."""

    name: str = "minimum_jerk_joint"

    def plan(self, movement: Movement) -> Trajectory:
        """Plan ``movement``: the quintic per joint, hand by forward kinematics."""
        motion = minimum_jerk_joint(movement.start, movement.goal, movement.sample_times())
        return Trajectory(motion.t, motion.q, _hand(movement.arm, motion.q), None)


@dataclass(frozen=True)
class MinimumJerkHandModel:
    """Minimum jerk on the straight hand line with IK (:func:`mvreach.human.minimum_jerk.minimum_jerk_hand`).

    ``hand_path``: ``"kinematic"`` (the forward kinematics of the IK joint angles, like every model's hand;
    ``mvreach compare``) or ``"line"`` (the exact straight line; ``mvreach validate-human``).
    """

    name: str = "minimum_jerk_hand"
    hand_path: Literal["kinematic", "line"] = "kinematic"

    def plan(self, movement: Movement) -> Trajectory:
        """Plan ``movement``: the straight minimum-jerk hand line, joints by resolved-rate IK."""
        motion = minimum_jerk_hand(movement.arm, movement.start, movement.goal, movement.sample_times())
        if self.hand_path == "line" and motion.hand is not None:
            return Trajectory(motion.t, motion.q, np.asarray(motion.hand), None)
        return Trajectory(motion.t, motion.q, _hand(movement.arm, motion.q), None)


def ruckig_rest_to_rest(
    ruckig: Any,
    movement: Movement,
    velocity: FloatArray,
    acceleration: FloatArray,
    jerk: FloatArray,
    minimum: float | None,
) -> Any:
    """Ruckig's trajectory (a ``ruckig.Trajectory``) from the movement's start to its goal, at rest at both ends,
    under the per-joint limits (n,) [rad/s, rad/s^2, rad/s^3]: time-optimal, or lasting ``minimum`` [s] when given;
    ``ValueError`` naming the movement if Ruckig fails. ``ruckig`` is the imported module."""
    n = movement.start.shape[0]
    inp = ruckig.InputParameter(n)
    inp.current_position = movement.start.tolist()
    inp.current_velocity = [0.0] * n
    inp.current_acceleration = [0.0] * n
    inp.target_position = movement.goal.tolist()
    inp.target_velocity = [0.0] * n
    inp.target_acceleration = [0.0] * n
    inp.max_velocity = np.asarray(velocity, dtype=float).tolist()
    inp.max_acceleration = np.asarray(acceleration, dtype=float).tolist()
    inp.max_jerk = np.asarray(jerk, dtype=float).tolist()
    if minimum is not None:
        inp.minimum_duration = minimum
    trajectory = ruckig.Trajectory(n)
    result = ruckig.Ruckig(n).calculate(inp, trajectory)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise ValueError(f"Ruckig failed on movement {movement.name!r}: {result}")
    return trajectory


@dataclass(frozen=True)
class RuckigModel:
    """Ruckig's time-optimal jerk-limited trajectory, time-scaled to the movement time (module docstring)."""

    name: str = "ruckig"

    def limits(self, movement: Movement) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Velocity [rad/s], acceleration [rad/s^2] and jerk [rad/s^3] limits (n,) whose optimum lasts T."""
        ruckig = require("ruckig", "compare", "the Ruckig comparison model")
        amplitude = np.abs(movement.goal - movement.start)
        amplitude = np.maximum(amplitude, 1e-6 * max(float(amplitude.max()), 1e-9))
        period = movement.total_time
        velocity, acceleration, jerk = (peak * amplitude / period**k for k, peak in enumerate(_MINIMUM_JERK_PEAKS, 1))
        optimum = ruckig_rest_to_rest(ruckig, movement, velocity, acceleration, jerk, None).duration
        c = optimum / period
        return velocity * c, acceleration * c**2, jerk * c**3

    def plan(self, movement: Movement) -> Trajectory:
        """Plan ``movement`` with Ruckig (``MissingExtraError`` without the ``compare`` extra)."""
        ruckig = require("ruckig", "compare", "the Ruckig comparison model")
        velocity, acceleration, jerk = self.limits(movement)
        trajectory = ruckig_rest_to_rest(ruckig, movement, velocity, acceleration, jerk, movement.total_time)
        total = max(float(trajectory.duration), movement.total_time)
        t = np.linspace(0.0, total, int(round(total * movement.sample_rate)) + 1)
        q = np.array([trajectory.at_time(float(time))[0] for time in t])
        return Trajectory(t, q, _hand(movement.arm, q), None)


@dataclass(frozen=True)
class RecordedHumanModel:
    """The recorded human motion of a movement (``Movement.recording``, the UE-ADL set) as a row of the tables."""

    name: str = "human_recorded"

    def plan(self, movement: Movement) -> Trajectory:
        """The recording of ``movement``; ``ValueError`` for a movement without one."""
        recording = movement.recording
        if recording is None:
            raise ValueError("no recording: only the UE-ADL movements have one")
        return Trajectory(recording.t, recording.q, recording.kinematic_hand(movement.arm), None)
