"""The peers under the same limits: mvreach's natural motion and Ruckig's time-optimal one, side by side.

Every other row of ``mvreach compare`` fills the movement's given total time T. Here no time is given: each model
plans from the movement's start to its goal, at rest at both ends, under the same per-joint velocity,
acceleration and jerk limits (:class:`Limits`), and takes the time it needs.

* :class:`LimitedMvreach` (``mvreach_limits``: sigma 0.2 s, lag 0.05 s; ``mvreach_human_limits``: the human
  preset): :func:`mvreach.reach` with ``duration=None`` and the limits, which keeps the shape of the motion at
  the shape duration (1 s) and stretches its time by the closed-form factor k (``Motion.time_scale``,
  :mod:`mvreach.planning.time_scaling`). Its whole duration is the movement plus the settling, t_f + T_s. A jerk
  limit needs a lag, hence the lag of ``mvreach_limits``.
* :class:`TimeOptimalRuckig` (``ruckig_time_optimal``, the ``compare`` extra): Ruckig's time-optimal
  jerk-limited rest-to-rest trajectory under the limits (Berscheid & Kroeger 2021), no ``minimum_duration``.
  Its whole duration is Ruckig's duration; since it is time-optimal it is at most mvreach's whole duration.

Both are sampled at the movement's rate (:attr:`~mvreach.evaluation.movement.Movement.sample_rate`); the hand is
the arm's forward kinematics of the joint angles. The columns (:data:`LIMIT_COLUMNS`), all computed from the
sampled motion:

* ``whole_duration`` [s]: the last sample time (mvreach t_f + T_s, Ruckig's duration);
* ``movement_time`` [s]: mvreach's t_f (Ruckig: its duration, it has no settling phase);
* ``velocity_use``, ``acceleration_use``, ``jerk_use``: the largest peak / limit over the joints, on the samples
  (mvreach: the motion's own qd, qdd, qddd; Ruckig: its velocity and acceleration at the samples, the jerk as the
  acceleration's differences over the sample steps, each the mean of Ruckig's piecewise-constant jerk over a
  step);
* the shape measures of the main table (:data:`SHAPE_MEASURES`, :func:`mvreach.evaluation.scoring.measure_trajectory`)
  with the model's own whole duration as the window T: straightness, peak time / T, peak / mean speed, squared
  jerk, endpoint error.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from mvreach._checks import FloatArray
from mvreach._extras import require
from mvreach.evaluation.movement import Movement, Trajectory
from mvreach.evaluation.reference_models import ruckig_rest_to_rest
from mvreach.evaluation.scoring import measure_trajectory
from mvreach.planning.reach import reach

__all__ = [
    "DEFAULT_LIMITS",
    "LIMIT_COLUMNS",
    "SHAPE_MEASURES",
    "LimitedModel",
    "LimitedMvreach",
    "LimitedPlan",
    "LimitedRow",
    "Limits",
    "TimeOptimalRuckig",
    "duration_ratios",
    "limited_medians",
    "limited_models",
    "run_limited",
]

#: The row every other model's whole duration is divided by (:func:`duration_ratios`).
TIME_OPTIMAL = "ruckig_time_optimal"
#: The shape measures of the main table that the limits table repeats (endpoint variance and runtime are left out).
SHAPE_MEASURES = ("straightness", "peak_time_ratio", "peak_to_mean_speed", "squared_jerk", "endpoint_error")
#: The columns of the limits table, in order: name -> unit.
LIMIT_COLUMNS: dict[str, str] = {
    "whole_duration": "s",
    "movement_time": "s",
    "velocity_use": "",
    "acceleration_use": "",
    "jerk_use": "",
    "straightness": "",
    "peak_time_ratio": "",
    "peak_to_mean_speed": "",
    "squared_jerk": "m^2/s^5",
    "endpoint_error": "m",
}
_KINDS = ("velocity", "acceleration", "jerk")


@dataclass(frozen=True)
class Limits:
    """Per-joint limits shared by every model of the limits table.

    Attributes
    ----------
    velocity : float or tuple of float
        Joint speed limit(s) [rad/s]: one for every joint, or one per joint.
    acceleration : float or tuple of float
        Joint acceleration limit(s) [rad/s^2].
    jerk : float or tuple of float
        Joint jerk limit(s) [rad/s^3].
    """

    velocity: float | tuple[float, ...] = 1.5
    acceleration: float | tuple[float, ...] = 10.0
    jerk: float | tuple[float, ...] = 400.0

    def __post_init__(self) -> None:
        for kind in _KINDS:
            values = np.atleast_1d(np.asarray(getattr(self, kind), dtype=float))
            if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)) or np.any(values <= 0.0):
                raise ValueError(f"max_{kind} must be finite positive numbers, got {getattr(self, kind)!r}")

    def per_joint(self, n: int) -> FloatArray:
        """The limits (3, n): velocity [rad/s], acceleration [rad/s^2], jerk [rad/s^3] of each of ``n`` joints.

        ``ValueError`` naming the limit when it gives neither one value nor ``n``.
        """
        rows = []
        for kind in _KINDS:
            values = np.atleast_1d(np.asarray(getattr(self, kind), dtype=float))
            if values.size not in (1, n):
                raise ValueError(f"max_{kind} gives {values.size} limits for a movement of {n} joints")
            rows.append(np.broadcast_to(values, (n,)).copy())
        return np.stack(rows)

    def describe(self) -> str:
        """``"velocity 1.5 rad/s, acceleration 10 rad/s^2, jerk 400 rad/s^3"`` (per-joint values comma-separated)."""

        def text(value: float | tuple[float, ...]) -> str:
            return ", ".join(f"{v:g}" for v in np.atleast_1d(np.asarray(value, dtype=float)))

        return (
            f"velocity {text(self.velocity)} rad/s, acceleration {text(self.acceleration)} rad/s^2, "
            f"jerk {text(self.jerk)} rad/s^3"
        )


#: The limits of ``mvreach compare`` unless ``--max-velocity`` / ``--max-acceleration`` / ``--max-jerk`` say others.
DEFAULT_LIMITS = Limits()


@dataclass(frozen=True)
class LimitedPlan:
    """A model's motion under the limits.

    Attributes
    ----------
    trajectory : Trajectory
        The sampled motion, from 0 to its whole duration.
    movement_time : float
        mvreach's t_f [s]; Ruckig's duration.
    use : FloatArray, shape (3, n)
        Peak / limit of velocity, acceleration and jerk of each joint, on the samples.
    """

    trajectory: Trajectory
    movement_time: float
    use: FloatArray

    @property
    def whole_duration(self) -> float:
        """The last sample time [s]: the whole motion (mvreach: t_f + T_s)."""
        return float(self.trajectory.t[-1])


class LimitedModel(Protocol):
    """A model of the limits table: a name and a planner under :class:`Limits` that picks its own duration."""

    @property
    def name(self) -> str:
        """The row's name, e.g. ``"ruckig_time_optimal"``."""
        ...

    def plan_limited(self, movement: Movement, limits: Limits) -> LimitedPlan:
        """Plan from ``movement.start`` to ``movement.goal`` at rest under ``limits`` (``total_time`` unused)."""
        ...


@dataclass(frozen=True)
class LimitedMvreach:
    """mvreach's natural motion under the limits: :func:`mvreach.reach` with ``duration=None`` (shape kept, time
    scaled), ``aim="goal"``, on the movement's arm.

    ``sigma`` [s] and ``lag`` [s] as in :func:`mvreach.reach`, or ``preset`` (e.g. ``"human"``, with its own).
    """

    name: str = "mvreach_limits"
    sigma: float | None = 0.2
    lag: float | None = 0.05
    preset: str | None = None

    def plan_limited(self, movement: Movement, limits: Limits) -> LimitedPlan:
        """The motion of ``reach(start, goal, None, ..., max_velocity=..., max_acceleration=..., max_jerk=...)``."""
        bound = limits.per_joint(movement.start.shape[0])
        motion = reach(
            movement.start,
            movement.goal,
            None,
            sigma=self.sigma,
            lag=self.lag,
            preset=self.preset,
            arm=movement.arm,
            aim="goal",
            rate=movement.sample_rate,
            max_velocity=bound[0],
            max_acceleration=bound[1],
            max_jerk=bound[2],
        )
        peaks = np.stack([np.abs(x).max(axis=0) for x in (motion.qd, motion.qdd, motion.qddd)])
        hand = np.asarray(movement.arm.fk(motion.q), dtype=float) if motion.hand is None else motion.hand
        trajectory = Trajectory(motion.t, motion.q, hand, None, np.asarray(motion.sigma))
        return LimitedPlan(trajectory, float(motion.duration), peaks / bound)


@dataclass(frozen=True)
class TimeOptimalRuckig:
    """Ruckig's time-optimal rest-to-rest trajectory under the limits (the ``compare`` extra)."""

    name: str = TIME_OPTIMAL

    def plan_limited(self, movement: Movement, limits: Limits) -> LimitedPlan:
        """Ruckig's time-optimal motion, sampled at the movement's rate from 0 to its duration
        (``MissingExtraError`` without the ``compare`` extra)."""
        ruckig = require("ruckig", "compare", "the Ruckig time-optimal row of the limits table")
        bound = limits.per_joint(movement.start.shape[0])
        solved = ruckig_rest_to_rest(ruckig, movement, bound[0], bound[1], bound[2], None)
        duration = float(solved.duration)
        t = np.linspace(0.0, duration, max(int(round(duration * movement.sample_rate)), 3) + 1)
        states = [solved.at_time(float(time)) for time in t]
        q, qd, qdd = (np.array([state[i] for state in states], dtype=float) for i in range(3))
        steps = np.diff(t)[:, None]  # all 0 for a movement that stays put (Ruckig's duration 0): no jerk then
        # the mean of the piecewise-constant jerk over each step
        qddd = np.divide(np.diff(qdd, axis=0), steps, out=np.zeros((steps.shape[0], q.shape[1])), where=steps > 0.0)
        peaks = np.stack([np.abs(x).max(axis=0) for x in (qd, qdd, qddd)])
        trajectory = Trajectory(t, q, np.asarray(movement.arm.fk(q), dtype=float), None)
        return LimitedPlan(trajectory, duration, peaks / bound)


def limited_models() -> tuple[LimitedModel, ...]:
    """The rows of the limits table: mvreach (sigma 0.2 s, lag 0.05 s), mvreach's human preset, Ruckig.

    Ruckig's row is there without the ``compare`` extra too: it then fails with the message naming the extra,
    which the report shows.
    """
    return (
        LimitedMvreach(),
        LimitedMvreach("mvreach_human_limits", sigma=None, lag=None, preset="human"),
        TimeOptimalRuckig(),
    )


@dataclass(frozen=True)
class LimitedRow:
    """One model of the limits table on one movement.

    Attributes
    ----------
    set_name, movement, model : str
        Names of the set, the movement and the model.
    values : Mapping[str, float or None]
        Every column of :data:`LIMIT_COLUMNS` (None: failed or undefined).
    error : str or None
        Why the model could not plan the movement.
    """

    set_name: str
    movement: str
    model: str
    values: Mapping[str, float | None]
    error: str | None = None


def limited_values(movement: Movement, plan: LimitedPlan) -> dict[str, float | None]:
    """The columns of :data:`LIMIT_COLUMNS` of one plan (the module docstring)."""
    whole = plan.whole_duration
    shape = measure_trajectory(replace(movement, total_time=whole), plan.trajectory)
    values: dict[str, float | None] = {"whole_duration": whole, "movement_time": plan.movement_time}
    for kind, use in zip(_KINDS, plan.use, strict=True):
        values[f"{kind}_use"] = float(use.max())
    values.update({name: shape[name] for name in SHAPE_MEASURES})
    return values


def run_limited(
    sets: Mapping[str, Sequence[Movement]], limits: Limits, models: Sequence[LimitedModel] | None = None
) -> tuple[LimitedRow, ...]:
    """Plan every movement of every set with every model of the limits table (default :func:`limited_models`).

    A model that cannot plan a movement (``ValueError``, ``TypeError``, a missing extra) gets a row with its
    error and no values.
    """
    chosen = limited_models() if models is None else tuple(models)
    rows = []
    for set_name, movements in sets.items():
        for model in chosen:
            for movement in movements:
                try:
                    values = limited_values(movement, model.plan_limited(movement, limits))
                except (ValueError, TypeError, ImportError) as error:
                    message = f"{model.name} on {movement.name}: {type(error).__name__}: {error}"
                    rows.append(LimitedRow(set_name, movement.name, model.name, dict.fromkeys(LIMIT_COLUMNS), message))
                else:
                    rows.append(LimitedRow(set_name, movement.name, model.name, values))
    return tuple(rows)


def limited_medians(rows: Sequence[LimitedRow]) -> dict[str, dict[str, dict[str, float | None]]]:
    """``{set: {model: {column: median over the movements or None}}}`` of the limits table."""
    values: dict[str, dict[str, dict[str, list[float]]]] = {}
    for row in rows:
        per_model = values.setdefault(row.set_name, {}).setdefault(row.model, {name: [] for name in LIMIT_COLUMNS})
        for name, value in row.values.items():
            if value is not None and math.isfinite(value):
                per_model[name].append(value)
    return {
        set_name: {
            model: {name: (float(np.median(v)) if v else None) for name, v in columns.items()}
            for model, columns in per_set.items()
        }
        for set_name, per_set in values.items()
    }


def duration_ratios(rows: Sequence[LimitedRow]) -> dict[str, dict[str, float]]:
    """``{set: {model: median over the movements of whole duration / Ruckig's time-optimal duration}}``.

    Only movements that both the model and :data:`TIME_OPTIMAL` planned count; a set without Ruckig's row (the
    ``compare`` extra missing) has none.
    """
    optimum = {(r.set_name, r.movement): r.values["whole_duration"] for r in rows if r.model == TIME_OPTIMAL}
    found: dict[str, dict[str, list[float]]] = {}
    for row in rows:
        whole, best = row.values["whole_duration"], optimum.get((row.set_name, row.movement))
        if row.model == TIME_OPTIMAL or whole is None or best is None or best <= 0.0:
            continue
        found.setdefault(row.set_name, {}).setdefault(row.model, []).append(whole / best)
    return {name: {model: float(np.median(v)) for model, v in per.items()} for name, per in found.items()}
