"""Fig. 3 of the paper: the fitted variance scale factors as polar plots over the joint-space heading."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from mvreach._checks import count

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from mvreach.sigma import SigmaTable

#: Initial elbow angles [rad] drawn by default, one polar panel each.
DEFAULT_Q2_PANELS: tuple[float, ...] = (0.6, 1.1, 1.6, 2.1, 2.6)


def plot_sigma_table(table: SigmaTable, q2_start: Sequence[float] | None = None, columns: int = 5) -> Figure:
    """Polar plots of sigma_1 (black) and sigma_2 (gray) against the heading, one panel per q2(0).

    In each panel the origin is the initial posture (q1(0) = 0, q2(0) as titled), the angle is the heading
    theta = atan2(dq2, dq1) of the goal in joint space and the radius is the fitted sigma (0 to 0.5). The
    jumps at theta = 0, pi/2, pi and 3 pi/2 are where one joint does not move (see :mod:`mvreach.sigma`).

    Parameters
    ----------
    table : SigmaTable
        E.g. :func:`mvreach.sigma.shipped_table`.
    q2_start : sequence of float, optional
        Initial elbow angles [rad] to draw; each panel shows the nearest table row. Default
        :data:`DEFAULT_Q2_PANELS`.
    columns : int
        Panels per figure row.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt  # optional: the plot extra

    wanted = DEFAULT_Q2_PANELS if q2_start is None else tuple(q2_start)
    if len(wanted) == 0:
        raise ValueError("q2_start must name at least one initial elbow angle")
    columns = count("columns", columns, minimum=1)
    rows = [int(np.argmin(np.abs(table.q2_start - value))) for value in wanted]
    n_cols = min(columns, len(rows))
    n_rows = -(-len(rows) // n_cols)
    figure = plt.figure(figsize=(3.0 * n_cols, 3.2 * n_rows))
    theta = np.append(table.heading, table.heading[0] + 2.0 * np.pi)
    rmax = max(0.5, float(max(table.sigma1.max(), table.sigma2.max())))
    for panel, row in enumerate(rows):
        axes = figure.add_subplot(n_rows, n_cols, panel + 1, projection="polar")
        for values, color, label, alpha in (
            (table.sigma2[row], "0.6", r"$\sigma_2$", 0.55),
            (table.sigma1[row], "black", r"$\sigma_1$", 0.45),
        ):
            radius = np.append(values, values[0])
            axes.fill(theta, radius, color=color, alpha=alpha, linewidth=0)
            axes.plot(theta, radius, color=color, linewidth=1.2, label=label)
        axes.set_ylim(0.0, rmax)
        axes.set_yticks([0.25, 0.5])
        axes.tick_params(labelsize=7)
        axes.set_title(rf"$q_2(0) = {table.q2_start[row]:.2f}$ rad", fontsize=9)
        if panel == 0:
            axes.legend(loc="upper left", bbox_to_anchor=(-0.25, 1.15), fontsize=8, frameon=False)
    figure.suptitle("Variance scale factors against the joint-space heading (cf. Fig. 3)", fontsize=10)
    figure.tight_layout()
    return figure
