"""Figures of the paper's experiments, drawn from the data functions of :mod:`mvreach.experiments`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from mvreach.metrics import speed

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from mvreach.experiments.fitts import FittsExperiment
    from mvreach.experiments.gain_profiles import GainProfile
    from mvreach.experiments.planar_reaches import PlanarReach


def plot_gain_profiles(profiles: Sequence[GainProfile], names: Sequence[str], title: str) -> Figure:
    """One panel per profile with the named gains of eq. 20 against time (Figs. 1 and 7)."""
    import matplotlib.pyplot as plt  # optional: the plot extra

    fig, axes = plt.subplots(1, len(profiles), figsize=(5.5 * len(profiles), 4), squeeze=False)
    for ax, profile in zip(axes[0], profiles, strict=True):
        for name in names:
            ax.plot(profile.t, profile.gains[name], label=name)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("gain")
        ax.set_title(f"t_f = {profile.duration:g} s (Prop. 1 residual {profile.proposition1_residual:.1e})")
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_reaches(reaches: Sequence[PlanarReach], variants: Sequence[str], title: str) -> Figure:
    """Hand paths (top row, with the straight chord) and speed profiles (bottom row), one column per
    variant, every movement overlaid (Figs. 6, 8 and 12, 14a)."""
    import matplotlib.pyplot as plt  # optional: the plot extra

    fig, axes = plt.subplots(2, len(variants), figsize=(4.6 * len(variants), 8), squeeze=False)
    names = sorted({r.name for r in reaches}, key=[r.name for r in reaches].index)
    for column, variant in enumerate(variants):
        path_ax, speed_ax = axes[0, column], axes[1, column]
        for index, name in enumerate(names):
            record = next(r for r in reaches if r.name == name and r.variant == variant)
            hand = record.motion.hand
            assert hand is not None
            color = f"C{index}"
            path_ax.plot(hand[:, 0], hand[:, 1], color=color, label=name)
            path_ax.plot(hand[[0, -1], 0], hand[[0, -1], 1], color=color, ls=":", lw=1)
            speed_ax.plot(record.motion.t, speed(record.motion.t, hand), color=color, label=name)
        path_ax.set_aspect("equal", adjustable="datalim")
        path_ax.set_title(f"{variant}: hand paths (dotted: chord)")
        path_ax.set_xlabel("x [m]")
        path_ax.set_ylabel("y [m]")
        speed_ax.axvline(reaches[0].motion.duration, color="gray", ls=":", lw=1)
        speed_ax.set_title(f"{variant}: hand speed (dotted: t_f)")
        speed_ax.set_xlabel("t [s]")
        speed_ax.set_ylabel("speed [m/s]")
        path_ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_fitts(experiments: dict[str, FittsExperiment], title: str) -> Figure:
    """Duration against log2(2A/W): exact W (line fit) and Monte Carlo W beside it (Figs. 9 and 14b)."""
    import matplotlib.pyplot as plt  # optional: the plot extra

    fig, axes = plt.subplots(1, len(experiments), figsize=(5.5 * len(experiments), 4), squeeze=False)
    for ax, (label, experiment) in zip(axes[0], experiments.items(), strict=True):
        fit = experiment.fit
        difficulty = fit.index_of_difficulty
        ax.plot(difficulty, experiment.durations, "o", color="C0", label="exact moments")
        line = np.linspace(difficulty.min(), difficulty.max(), 2)
        ax.plot(line, fit.intercept + fit.slope * line, color="C0", label=f"fit, R^2 = {fit.r_squared:.3f}")
        mc = experiment.monte_carlo_fit
        ax.plot(mc.index_of_difficulty, experiment.durations, "x", color="C1",
                label=f"Monte Carlo, R^2 = {mc.r_squared:.3f}")  # fmt: skip
        ax.set_xlabel("log2(2A / W) [bits]")
        ax.set_ylabel("movement time t_f [s]")
        ax.set_title(label)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
