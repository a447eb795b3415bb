"""The one interface of the evaluation: a :class:`Movement`, a :class:`Recording`, a :class:`Trajectory`, a
:class:`Model`.

The :class:`Recording` (:mod:`mvreach.human.recordings`, re-exported here) is the one definition of a recorded
motion's hand paths. Every model of :mod:`mvreach.evaluation` (the mvreach laws and presets, minimum jerk, Ruckig, iLQG,
Harris-Wolpert, the recorded human) takes one :class:`Movement` (a reach between two joint configurations of an
arm in a given time, optionally carrying the :class:`Recording` it was taken from) and returns one
:class:`Trajectory` (sampled joint angles and hand positions, the endpoint variance and sigma where the model
defines them). The measures (:mod:`mvreach.metrics.registry`) are computed from trajectories only, so every
model is measured by the same code, in ``mvreach compare`` and in ``mvreach validate-human``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from mvreach._checks import FloatArray
from mvreach.core.rollout import PAPER_SETTLE_FRACTION
from mvreach.human.recordings import Recording

__all__ = ["DEFAULT_RATE", "PAPER_SETTLE_SHARE_OF_TOTAL", "Model", "Movement", "Recording", "Trajectory"]

#: The paper's settling share of the whole time T = t_f + T_s (:data:`mvreach.core.rollout.PAPER_SETTLE_FRACTION`).
PAPER_SETTLE_SHARE_OF_TOTAL = PAPER_SETTLE_FRACTION
#: The models' sampling rate [Hz] where a movement names none.
DEFAULT_RATE = 1000.0


@dataclass(frozen=True)
class Movement:
    """One reach on an arm (a planar two-link arm, or a 7-DOF arm for the UE-ADL rows).

    Attributes
    ----------
    name : str
        Identifier of the movement inside its set (e.g. ``"out_045"``).
    arm : Any
        The arm (an :class:`mvreach.Arm`: ``fk(q)`` gives the hand position, ``jacobian(q)`` its Jacobian).
    start : FloatArray, shape (n,)
        Start joint angles [rad].
    goal : FloatArray, shape (n,)
        Goal joint angles [rad].
    total_time : float
        The whole time T = t_f + T_s [s] that every model's rest-to-rest motion fills (a recording's length).
    recording : Recording or None
        The recorded human motion of this movement (the UE-ADL set), shown as the row ``human_recorded``.
    settle : float or None
        The settling time T_s [s] of a law with a settling phase; None: the paper's share of T
        (:data:`PAPER_SETTLE_SHARE_OF_TOTAL`). A preset brings its own (its ``settle_fraction``).
    rate : float or None
        The rate [Hz] at which the models sample (:meth:`sample_times`); None: :data:`DEFAULT_RATE`.
    """

    name: str
    arm: Any
    start: FloatArray
    goal: FloatArray
    total_time: float
    recording: Recording | None = None
    settle: float | None = None
    rate: float | None = None

    @property
    def settle_time(self) -> float:
        """The settling time T_s [s]: :attr:`settle`, or the paper's share of :attr:`total_time`."""
        return PAPER_SETTLE_SHARE_OF_TOTAL * self.total_time if self.settle is None else float(self.settle)

    @property
    def duration(self) -> float:
        """The movement time t_f [s] = :attr:`total_time` - :attr:`settle_time` (the law's duration)."""
        return self.total_time - self.settle_time

    @property
    def sample_rate(self) -> float:
        """The models' sampling rate [Hz]: :attr:`rate`, or :data:`DEFAULT_RATE`."""
        return DEFAULT_RATE if self.rate is None else float(self.rate)

    def sample_times(self) -> FloatArray:
        """The times (N,) [s] at which a model samples its motion, from 0 to :attr:`total_time`.

        The recording's own times when the movement samples at the recording's rate (the validation measures
        models on the recording's samples), else :attr:`sample_rate` from 0 to T.
        """
        if self.recording is not None and self.rate is not None and self.rate == self.recording.rate:
            return self.recording.t
        return np.linspace(0.0, self.total_time, int(round(self.total_time * self.sample_rate)) + 1)


@dataclass(frozen=True)
class Trajectory:
    """A model's answer to one :class:`Movement`.

    Attributes
    ----------
    t : FloatArray, shape (N,)
        Sample times [s], strictly increasing, from 0 to at least the movement's total time T.
    q : FloatArray, shape (N, n)
        Joint angles [rad] at the sample times.
    hand : FloatArray, shape (N, d)
        Hand positions [m] at the sample times (d = 2 for a planar arm, 3 in space).
    endpoint_variance : float or None
        Trace of the hand-position covariance at the end [m^2], where the model defines one, else ``None``.
    sigma : FloatArray or None, shape (n,)
        The variance scale factors of an mvreach law, else ``None``.
    """

    t: FloatArray
    q: FloatArray
    hand: FloatArray
    endpoint_variance: float | None = None
    sigma: FloatArray | None = None


@runtime_checkable
class Model(Protocol):
    """A movement model: a name and a planner from a :class:`Movement` to a :class:`Trajectory`.

    ``name`` is read-only in the protocol, so that a plain attribute, a frozen dataclass field and a property
    all satisfy it.
    """

    @property
    def name(self) -> str:
        """The model's name in tables and ``compare.json``, e.g. ``"minimum_jerk_joint"``."""
        ...

    def plan(self, movement: Movement) -> Trajectory:
        """Plan one movement.

        Parameters
        ----------
        movement : Movement
            The reach to plan.

        Returns
        -------
        Trajectory
            The sampled trajectory from ``movement.start`` to (close to) ``movement.goal`` in ``movement.total_time``.
        """
        ...
