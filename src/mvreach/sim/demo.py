"""The push demo: :class:`~mvreach.ReachController` closed around the simulated arm against an open-loop replay.

Both runs start at the plan's first state and get the same :class:`~mvreach.sim.Push`, with computed torque
from the same model (:func:`mvreach.sim.track`):

- **closed loop**: the joint acceleration is the controller's, ``controller(t, q, qd)`` from the simulated
  state: the minimum-variance feedback law during the movement, then a settling plan re-planned from the
  measured state at every step, then a hold at the goal;
- **open loop**: the plan's acceleration replayed, with a PD of bandwidth ``bandwidth`` on the deviation from
  the plan. The default, :data:`COMPLIANT_BANDWIDTH`, is the soft servo of an arm meant to be safe around
  people; a stiff servo (tens of rad/s) drags the replay back onto the plan too, given the time.

The landing error is measured at the plan's end, ``t_f + T_s``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mvreach._checks import has_attributes
from mvreach.arms.protocols import Arm
from mvreach.planning.controller import ReachController
from mvreach.sim.model import SimModel, build_model
from mvreach.sim.push import Push
from mvreach.sim.track import DEFAULT_TIMESTEP, TrackResult, track

#: PD bandwidth [rad/s] of the open-loop replay in the demo: a compliant servo.
COMPLIANT_BANDWIDTH = 5.0


@dataclass(frozen=True)
class PushResult:
    """The two runs of :func:`push_demo` and the push they got.

    Attributes
    ----------
    closed_loop, open_loop : TrackResult
        ReachController closed around the simulation; the plan replayed with a PD.
    push : Push
        The push.
    """

    closed_loop: TrackResult
    open_loop: TrackResult
    push: Push

    @property
    def landing_errors(self) -> tuple[float, float]:
        """Largest joint distance [rad] from the goal at the plan's end: (closed loop, open loop)."""
        return self.closed_loop.final_error, self.open_loop.final_error


def controller_for(motion: Any) -> Any:
    """A :class:`~mvreach.ReachController` that runs ``motion``'s plan (same sigma, D, settling time)."""
    if np.any(np.asarray(motion.lag) > 0.0):
        raise ValueError("push_demo runs motions without a lag (lag=0): the lagged controller needs the lag's state")
    return ReachController(
        motion.q[0], motion.q[-1], motion.duration, sigma=motion.sigma, weights=motion.weights, settle=motion.settle
    )


def push_demo(
    motion: Any,
    arm: Arm | None = None,
    push: Push | None = None,
    *,
    model: SimModel | None = None,
    bandwidth: float = COMPLIANT_BANDWIDTH,
    timestep: float = DEFAULT_TIMESTEP,
) -> PushResult:
    """Push the simulated arm mid-motion, once under :class:`~mvreach.ReachController`, once replaying the plan.

    Parameters
    ----------
    motion : Motion
        A single plan from rest to rest (``lag = 0``), landing at its goal (``aim="goal"``, the default): the
        controller's goal is its last posture.
    arm, model
        As in :func:`mvreach.sim.track`.
    push : Push, optional
        Default: 10 N along world +y on the hand body for 50 ms from half the movement time.
    bandwidth : float
        PD bandwidth [rad/s] of the open-loop replay.
    timestep : float
        Longest simulation step [s].

    Returns
    -------
    PushResult
    """
    has_attributes("motion", motion, ("t", "q", "duration", "settle", "sigma", "weights", "lag"), "a Motion")
    if model is None:
        if arm is None:
            raise TypeError("push_demo needs the arm (or a model from mvreach.sim.build_model)")
        model = build_model(arm)
    if push is None:
        push = Push(force=np.array([0.0, 10.0, 0.0]), start=0.5 * motion.duration, duration=0.05)
    closed = track(motion, model=model, controller=controller_for(motion), push=push, timestep=timestep)
    replay = track(motion, model=model, bandwidth=bandwidth, push=push, timestep=timestep)
    return PushResult(closed, replay, push)
