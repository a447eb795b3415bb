"""Figures of the model comparison: hand paths and hand-speed profiles side by side, one panel per model."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from mvreach.metrics import speed

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from mvreach.evaluation.movement import Movement, Trajectory


def plot_comparison(
    movements: Sequence[Movement], trajectories: Mapping[str, Sequence[Trajectory | None]], title: str | None = None
) -> Figure:
    """Two rows of panels, one column per model: hand paths [m] (top) and hand speed [m/s] over t / T (bottom).

    Parameters
    ----------
    movements : sequence of Movement
        The movements of one set (M of them).
    trajectories : mapping of str to sequence of Trajectory or None
        Per model name, the M trajectories in the order of ``movements`` (None: not planned, left out).
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib  # optional: the plot extra

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt  # optional: the plot extra

    names = list(trajectories)
    columns = max(len(names), 1)
    figure, axes = plt.subplots(2, columns, figsize=(2.6 * columns, 5.2), squeeze=False)
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, max(len(movements), 1)))
    for column, name in enumerate(names):
        path_axis, speed_axis = axes[0, column], axes[1, column]
        for movement, trajectory, colour in zip(movements, trajectories[name], colours, strict=False):
            if trajectory is None:
                continue
            hand = trajectory.hand
            path_axis.plot(hand[:, 0], hand[:, 1], color=colour, linewidth=1.0)
            speed_axis.plot(trajectory.t / movement.total_time, speed(trajectory.t, hand), color=colour, linewidth=1.0)
        path_axis.set_title(name, fontsize=8)
        path_axis.set_aspect("equal", adjustable="datalim")
        path_axis.tick_params(labelsize=6)
        speed_axis.tick_params(labelsize=6)
        speed_axis.axvline(1.0, color="0.6", linestyle=":", linewidth=0.8)
        speed_axis.set_xlabel("t / T", fontsize=7)
    axes[0, 0].set_ylabel("hand y [m]", fontsize=7)
    axes[1, 0].set_ylabel("hand speed [m/s]", fontsize=7)
    if title:
        figure.suptitle(title, fontsize=9)
    figure.tight_layout()
    return figure
