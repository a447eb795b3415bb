"""Figures of the human validation (:mod:`mvreach.evaluation.validation`): per-trial overlays and per-metric
distributions. The written report is :mod:`mvreach.evaluation.validation_report`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from mvreach.evaluation.trial_measures import TrialCurves, TrialResult

_STYLE = {
    "human": dict(color="black", lw=2.2, label="human"),
    "human_fk": dict(color="gray", lw=1.2, ls=":", label="human (FK of recorded angles)"),
    "mvreach": dict(color="C0", lw=1.4, label="mvreach"),
    "mvreach_paper": dict(color="C1", lw=1.2, ls="--", label="mvreach (aim paper)"),
    "minimum_jerk_joint": dict(color="C2", lw=1.2, label="minimum jerk (joint)"),
    "minimum_jerk_hand": dict(color="C3", lw=1.2, ls="-.", label="minimum jerk (hand)"),
    "mvreach_calibrated": dict(color="C4", lw=1.2, label="mvreach calibrated"),
    "mvreach_human": dict(color="C0", lw=1.8, label="mvreach preset 'human'"),
    "mvreach_human_cv": dict(color="C5", lw=1.2, ls="--", label="mvreach preset, fitted on other participants"),
}
_JOINTS = (
    "horizontal adduction",
    "flexion",
    "external rotation",
    "elbow flexion",
    "supination",
    "wrist flexion",
    "radial deviation",
)
#: Metrics shown in the distribution figure, with axis labels.
DISTRIBUTION_METRICS: dict[str, str] = {
    "joint_rmse_deg": "joint RMSE [deg]",
    "shoulder_elbow_rmse_deg": "joint RMSE q1-q4 [deg]",
    "speed_r2": "R$^2$ normalised speed",
    "peak_time_ratio": "time to peak speed / T",
    "hand_path_rmse_mm": "hand path RMSE [mm]",
    "hand_path_rmse_fk_mm": "hand RMSE vs FK(q) [mm]",
    "max_deviation_ratio": "max deviation / chord",
    "end_error_deg": "end posture error [deg]",
}


def _style(name: str) -> dict[str, Any]:
    return dict(_STYLE.get(name, dict(lw=1.0, label=name)))


def representative_trials(
    results: Sequence[TrialResult], model: str = "mvreach", metric: str = "joint_rmse_deg"
) -> list[str]:
    """Names of the trials whose ``metric`` of ``model`` is the median of their task (one per task)."""
    names = []
    for task in sorted({r.task for r in results}):
        rows = sorted(
            (r for r in results if r.task == task and model in r.models), key=lambda r: r.models[model][metric]
        )
        if rows:
            names.append(rows[len(rows) // 2].name)
    return names


def plot_trial_overlay(
    curves: TrialCurves, result: TrialResult, path: str | Path | None = None, models: Sequence[str] | None = None
) -> Figure:
    """Joint angles, hand path (top and side views) and hand speed of the human and the models for one trial.

    Parameters
    ----------
    curves : TrialCurves
        Curves on normalised time from :func:`mvreach.evaluation.trial_measures.compare_trial`.
    result : TrialResult
        Its metrics (the joint RMSE of each model goes into the legend).
    path : path, optional
        Where to save the figure as PNG; it is closed after saving.
    models : sequence of str, optional
        Models to draw (those of ``curves`` among them), e.g. ``("mvreach_human", "minimum_jerk_joint")``;
        default every model of ``curves``.
    """
    import matplotlib.pyplot as plt  # optional: the plot extra

    fig, axes = plt.subplots(2, 5, figsize=(19, 7.5))
    flat = list(axes.ravel())
    available = [name for name in curves.q if name != "human"]
    models = available if models is None else [name for name in models if name in available]
    tau = curves.tau
    for joint in range(7):
        ax = flat[joint]
        for name in ["human", *models]:
            ax.plot(tau, np.degrees(curves.q[name][:, joint]), **_style(name))
        ax.set_title(f"q{joint + 1} {_JOINTS[joint]}", fontsize=9)
        ax.set_xlabel("t / T")
        ax.set_ylabel("deg")
    top, side, speed_ax = flat[7], flat[8], flat[9]
    for name in ["human", "human_fk", *models]:
        if name not in curves.hand:
            continue
        hand = 1e3 * curves.hand[name]
        top.plot(hand[:, 0], hand[:, 1], **_style(name))
        side.plot(hand[:, 1], hand[:, 2], **_style(name))
        style = _style(name)
        if name in result.models:
            style["label"] += f" (joint RMSE {result.models[name]['joint_rmse_deg']:.1f} deg)"
        speed_ax.plot(tau, curves.speed[name], **style)
    for ax, (x, y) in [(top, ("x (right) [mm]", "y (forward) [mm]")), (side, ("y (forward) [mm]", "z (up) [mm]"))]:
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
    top.set_title("hand path, top view", fontsize=9)
    side.set_title("hand path, side view", fontsize=9)
    speed_ax.set_title("hand speed", fontsize=9)
    speed_ax.set_xlabel("t / T")
    speed_ax.set_ylabel("m/s")
    handles, labels = speed_ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(
        f"{result.name}: participant {result.participant}, task {result.task}, side {result.side}, "
        f"T = {result.recorded_time:.2f} s (fingertip relative to the acromion; model paths rigidly registered)"
    )
    fig.tight_layout(rect=(0.0, 0.07, 1.0, 1.0))
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


def plot_metric_distributions(
    results: Sequence[TrialResult],
    models: Sequence[str],
    path: str | Path | None = None,
    metrics: dict[str, str] | None = None,
) -> Figure:
    """Box plots of each metric over trials, one box per model (and the human value where it has one).

    Parameters
    ----------
    results : sequence of TrialResult
    models : sequence of str
        Models to show, in order.
    path : path, optional
        Where to save the figure as PNG; it is closed after saving.
    metrics : dict, optional
        Metric name -> axis label; default :data:`DISTRIBUTION_METRICS`.
    """
    import matplotlib.pyplot as plt  # optional: the plot extra

    shown = metrics or DISTRIBUTION_METRICS
    columns = 4
    rows = -(-len(shown) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(4.6 * columns, 4.0 * rows), squeeze=False)
    for ax, (metric, label) in zip(axes.ravel(), shown.items(), strict=False):
        groups, names = [], []
        if metric in results[0].human:
            groups.append([r.human[metric] for r in results])
            names.append("human")
        for model in models:
            values = [r.models[model][metric] for r in results if model in r.models]
            if values:
                groups.append(values)
                names.append(model)
        ax.boxplot([np.asarray(g, dtype=float)[np.isfinite(g)] for g in groups], showfliers=True)
        ax.set_xticks(range(1, len(names) + 1), [n.replace("_", "\n") for n in names], fontsize=7)
        ax.set_title(label, fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    for ax in axes.ravel()[len(shown) :]:
        ax.set_visible(False)
    fig.suptitle(f"Per-trial metrics over {len(results)} trials (box: quartiles, line: median)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
