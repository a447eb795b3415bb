"""The measures of one planned motion, as ``mvreach compare`` reports them: the registry's
:data:`~mvreach.metrics.registry.MOTION_MEASURES` applied to a :class:`~mvreach.evaluation.movement.Trajectory`.

For a trajectory of a :class:`~mvreach.evaluation.movement.Movement` with total time T:

* ``straightness``: :func:`mvreach.metrics.max_deviation_ratio` of the hand path (max distance from the
  chord / chord length, dimensionless);
* ``peak_time_ratio``: :func:`mvreach.metrics.peak_time_ratio`, time of peak hand speed / T;
* ``peak_to_mean_speed``: :func:`mvreach.metrics.peak_to_mean_speed` (1.875 for minimum jerk);
* ``squared_jerk``: :func:`mvreach.metrics.integrated_squared_jerk` of the hand path [m^2/s^5];
* ``endpoint_error``: distance of the last hand sample from ``fk(goal)`` [m];
* ``endpoint_variance``: the model's own endpoint variance [m^2] (None where it defines none);
* ``runtime``: wall time of one ``plan`` call [s], median of repeats (filled by the runner).

The speed measures (peak time, peak / mean, squared jerk) are taken over ``0 <= t <= T``; every model's
rest-to-rest motion spans T (mvreach's movement and settling phase together, see
:mod:`mvreach.evaluation.mvreach_models`), so the window holds whole motions. The path and endpoint measures use
the whole trajectory. The hand speed is :func:`mvreach.metrics.speed`.

Each measure has a sense (:attr:`~mvreach.metrics.registry.Measure.better`): lower is better, or closer to a
reference value is better (peak time / T: 0.5, the symmetric bell of human reaches; peak / mean speed: 1.875,
Flash & Hogan's minimum-jerk bell that human reaches match).
"""

from __future__ import annotations

import numpy as np

from mvreach._checks import FloatArray
from mvreach.evaluation.movement import Movement, Trajectory
from mvreach.metrics import registry
from mvreach.metrics.registry import MOTION_MEASURES, Measure, score

__all__ = ["MEASURES", "Measure", "measure_trajectory", "movement_window", "score"]

#: Every measure of ``compare.json``, in table order (:data:`mvreach.metrics.registry.MOTION_MEASURES`).
MEASURES: tuple[Measure, ...] = tuple(MOTION_MEASURES.values())


def movement_window(trajectory: Trajectory, total_time: float) -> tuple[FloatArray, FloatArray]:
    """The samples ``t`` (M,) [s] and hand positions (M, d) [m] with ``t <= total_time`` (plus rounding)."""
    return registry.movement_window(trajectory.t, trajectory.hand, total_time)


def measure_trajectory(movement: Movement, trajectory: Trajectory) -> dict[str, float | None]:
    """Every measure but the runtime of one trajectory (see the module docstring).

    Parameters
    ----------
    movement : Movement
        The movement planned.
    trajectory : Trajectory
        The model's trajectory.

    Returns
    -------
    dict
        ``{name: value}`` for the measures of :data:`MEASURES` except ``runtime``; ``endpoint_variance`` is None
        when the model defines none.
    """
    goal_hand = np.asarray(movement.arm.fk(movement.goal), dtype=float)
    values: dict[str, float | None] = {
        m.name: m.function(trajectory.t, trajectory.hand, movement.total_time, goal_hand)
        for m in MEASURES
        if m.function is not None
    }
    variance = trajectory.endpoint_variance
    values["endpoint_variance"] = None if variance is None else float(variance)
    return values
