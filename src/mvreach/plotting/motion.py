"""Hand path, speed profile and joint trajectories of a motion."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from mvreach.metrics import speed

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from mvreach.core.motion import Motion


def plot_motion(motion: Motion, title: str | None = None) -> Figure:
    """Three panels: hand path with its straight chord (if the motion has one), hand speed, joint angles.

    A spatial hand path (3-D) is drawn on a 3-D axis with equal scales. The movement phase ends at the dotted
    line; the settling phase follows it.

    Parameters
    ----------
    motion : Motion
        A single motion (N, n), e.g. from :func:`mvreach.reach`; with ``hand`` for the path and speed panels.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt  # optional: the plot extra

    if motion.is_batch:
        raise ValueError("motion must be a single motion (N, n), not a batch")
    has_hand = motion.hand is not None
    fig = plt.figure(figsize=(13 if has_hand else 5, 4))
    columns = 3 if has_hand else 1
    if has_hand:
        hand = motion.hand
        assert hand is not None
        spatial = hand.shape[-1] == 3
        path_ax = fig.add_subplot(1, columns, 1, **({"projection": "3d"} if spatial else {}))
        speed_ax = fig.add_subplot(1, columns, 2)
        ends = hand[[0, -1]]
        path_ax.plot(*hand.T, color="C0", label="hand path")
        path_ax.plot(*ends.T, "k--", lw=1, label="straight chord")
        path_ax.plot(*hand[0], "o", color="C2", label="start")
        path_ax.plot(*hand[-1], "s", color="C3", label="goal")
        if spatial:
            centre, half = hand.mean(axis=0), 0.6 * max(float(np.ptp(hand, axis=0).max()), 1e-3)
            path_ax.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half))
            axis_3d: Any = path_ax  # an Axes3D (matplotlib's stubs type add_subplot as Axes)
            axis_3d.set_zlim(centre[2] - half, centre[2] + half)
            axis_3d.set_box_aspect((1.0, 1.0, 1.0))  # equal scales: the path's curvature is seen as it is
            axis_3d.set_zlabel("z [m]")
        else:
            path_ax.set_aspect("equal", adjustable="datalim")
        path_ax.set_xlabel("x [m]")
        path_ax.set_ylabel("y [m]")
        path_ax.legend(fontsize=8)
        speed_ax.plot(motion.t, speed(motion.t, hand), color="C0")
        speed_ax.axvline(motion.duration, color="gray", ls=":", lw=1)
        speed_ax.set_xlabel("t [s]")
        speed_ax.set_ylabel("hand speed [m/s]")
    joints_ax = fig.add_subplot(1, columns, columns)
    for i in range(motion.n_joints):
        name = motion.joint_names[i] if motion.joint_names else f"joint{i + 1}"
        joints_ax.plot(motion.t, np.degrees(motion.q[:, i]), label=name)
    joints_ax.axvline(motion.duration, color="gray", ls=":", lw=1)
    joints_ax.set_xlabel("t [s]")
    joints_ax.set_ylabel("joint angle [deg]")
    joints_ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
