"""The viewer's 3-D scene on a viser server: the arms side by side, hand trails, labels and a speed plot.

Layout, in the display frame of :class:`~mvreach.viewer.parts.ArmParts`: ``up`` points up; the camera looks
from ``camera`` (front, slightly above); "across" is the screen's right, ``up x camera``. The motions' arms
stand side by side along "across", spaced by the arm's width, each with its label above it. Above them all
floats the hand-speed plot in the across-up plane (facing the camera): one curve per motion, time to the
right, speed up, and a cursor at the current time. A ground grid lies under the arms.

:class:`Stage` holds the scene's handles and shows frame ``k`` (:meth:`Stage.show`): every part's pose, the
hand marker, the trail up to the hand (grown by one segment per frame when recording, redrawn when
scrubbing live), the cursor and each label's current hand speed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mvreach._checks import FloatArray
from mvreach.viewer.part_types import ArmParts, up_vector
from mvreach.viewer.tracks import Track

#: Grid plane of each up axis (viser's grid planes are named by the two axes they span).
_GRID_PLANES = {"x": "yz", "y": "zx", "z": "xy"}
#: Field of view of the initial camera [rad] (viser's default, 75 degrees).
_FOV = np.deg2rad(75.0)


def _unit(vector: FloatArray) -> FloatArray:
    return np.asarray(vector / np.linalg.norm(vector), dtype=float)


def _corners(parts: ArmParts, poses: FloatArray) -> FloatArray:
    """The corners (M, 3) of every part's bounding box, posed, over the postures of ``poses`` (N, P, 4, 4)."""
    points = []
    for j, part in enumerate(parts.parts):
        low, high = part.vertices.min(axis=0), part.vertices.max(axis=0)
        box = np.array(
            [[x, y, z, 1.0] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])]
        )
        points.append(np.einsum("nij,kj->nki", poses[:, j], box)[..., :3].reshape(-1, 3))
    return np.concatenate(points)


@dataclass
class Stage:
    """The scene's handles and the per-frame data (see the module docstring)."""

    server: Any
    tracks: list[Track]
    times: FloatArray
    positions: list[FloatArray]  # per track: (F, P, 3) part positions [m]
    rotations: list[FloatArray]  # per track: (F, P, 4) part orientations, quaternions w, x, y, z
    hands: list[FloatArray]  # per track: (F, 3) hand points [m]
    speeds: list[FloatArray]  # per track: (F,) hand speeds [m/s]
    plot_origin: FloatArray  # (3,) the speed plot's lower-left corner [m]
    plot_across: FloatArray  # (3,) scene vector of the plot's time axis from 0 to the last frame's time
    part_handles: list[list[Any]] = field(default_factory=list)
    markers: list[Any] = field(default_factory=list)
    labels: list[Any] = field(default_factory=list)
    cursor: Any = None
    shown: int = -1

    def show(self, k: int, grow_trail: bool = False) -> None:
        """Show frame ``k``: with ``grow_trail`` add the trail's segment from frame k - 1 (for recordings,
        whose player replays the segments up to the time shown), else redraw each trail up to frame k."""
        scene = self.server.scene
        for i, track in enumerate(self.tracks):
            for j, handle in enumerate(self.part_handles[i]):
                if self.shown < 0 or not np.array_equal(self.positions[i][k, j], self.positions[i][self.shown, j]):
                    handle.position = self.positions[i][k, j]
                if self.shown < 0 or not np.array_equal(self.rotations[i][k, j], self.rotations[i][self.shown, j]):
                    handle.wxyz = self.rotations[i][k, j]
            self.markers[i].position = self.hands[i][k]
            self.labels[i].text = f"{track.label}: {self.speeds[i][k]:.2f} m/s"
            trail = self.hands[i][: k + 1]
            if grow_trail and k > 0:
                scene.add_line_segments(
                    f"/arms/{i}/trail/{k}", trail[-2:][None], track.colour, thickness=0.006, thickness_units="world"
                )
            elif not grow_trail:
                segments = np.stack([trail[:-1], trail[1:]], axis=1) if k > 0 else np.zeros((1, 2, 3))
                scene.add_line_segments(f"/arms/{i}/trail", segments, track.colour, thickness=0.006)
        fraction = self.times[k] / self.times[-1] if self.times[-1] > 0 else 0.0
        self.cursor.position = self.plot_origin + fraction * self.plot_across
        self.shown = k


def build_stage(server: Any, parts: ArmParts, tracks: Sequence[Track], times: FloatArray) -> Stage:
    """Add the scene of ``tracks`` drawn with ``parts`` to ``server`` (a viser.ViserServer), at frame 0."""
    from viser import transforms  # optional: the view extra

    scene = server.scene
    up = up_vector(parts.up)
    level = parts.camera - np.dot(parts.camera, up) * up
    across = _unit(np.cross(up, level if np.linalg.norm(level) > 1e-6 else np.cross(up, [1.0, 0.0, 0.0])))
    frames = [parts.pose(track.at(times)) for track in tracks]
    corners = np.concatenate([_corners(parts, poses[[0, -1]]) for poses, _ in frames])
    corners = np.concatenate([corners, *(hand for _, hand in frames)])
    size = float(np.max(np.ptp(corners, axis=0)))
    width = float(np.ptp(corners @ across))
    spacing = width + 0.25 * size
    offsets = [(i - (len(tracks) - 1) / 2.0) * spacing * across for i in range(len(tracks))]
    low, top = float(np.min(corners @ up)), float(np.max(corners @ up))
    middle = (
        corners.mean(axis=0) - np.dot(corners.mean(axis=0), up) * up - np.dot(corners.mean(axis=0), across) * across
    )

    scene.set_up_direction(parts.up)
    axis = parts.up[1]
    scene.add_grid(
        "/ground", width=len(tracks) * spacing + 0.5 * size, height=len(tracks) * spacing + 0.5 * size,
        plane=_GRID_PLANES[axis], cell_size=0.1, section_size=0.5, position=middle + low * up,
    )  # fmt: skip
    stage = Stage(server, list(tracks), times, [], [], [], [], np.zeros(3), np.zeros(3))
    for i, ((poses, hand), track) in enumerate(zip(frames, tracks, strict=True)):
        scene.add_frame(f"/arms/{i}", show_axes=False, position=offsets[i])
        stage.positions.append(poses[..., :3, 3])
        stage.rotations.append(np.asarray(transforms.SO3.from_matrix(poses[..., :3, :3]).wxyz, dtype=float))
        stage.hands.append(hand)
        stage.speeds.append(np.interp(times, track.t, track.speed))
        stage.part_handles.append(
            [
                scene.add_mesh_simple(f"/arms/{i}/{j}_{part.name}", part.vertices, part.faces, color=track.colour)
                for j, part in enumerate(parts.parts)
            ]
        )
        stage.markers.append(scene.add_icosphere(f"/arms/{i}/hand", radius=0.012 * size, color=(20, 20, 20)))
        stage.labels.append(
            scene.add_label(
                f"/arms/{i}/label", track.label, position=middle + (top + 0.08 * size) * up, anchor="bottom-center"
            )
        )
    _speed_plot(stage, scene, tracks, times, offsets, across, up, middle, top, size, spacing)
    plot_top = stage.plot_origin + stage.plot_across + 0.5 * size * up  # the plot's upper right, with its title
    span = np.concatenate([corners + offset for offset in offsets] + [stage.plot_origin[None], plot_top[None]])
    centre = (span.max(axis=0) + span.min(axis=0)) / 2.0
    extent = float(np.max(np.ptp(span, axis=0)))
    distance = 0.62 * extent / np.tan(_FOV / 2.0)
    server.initial_camera.look_at = centre
    server.initial_camera.position = centre + distance * parts.camera
    server.initial_camera.up = up
    stage.show(0)
    return stage


def _speed_plot(
    stage: Stage,
    scene: Any,
    tracks: Sequence[Track],
    times: FloatArray,
    offsets: list[FloatArray],
    across: FloatArray,
    up: FloatArray,
    middle: FloatArray,
    top: float,
    size: float,
    spacing: float,
) -> None:
    """The hand-speed plot above the arms: axes, one curve per track, a time cursor and axis labels."""
    width = max(spacing * (len(tracks) - 1) + 0.6 * spacing, 0.8 * size)
    height = 0.35 * size
    origin = middle + offsets[0] - 0.3 * spacing * across + (top + 0.35 * size) * up
    peak = max(float(track.speed.max()) for track in tracks) or 1.0
    end = float(times[-1]) or 1.0
    axes = np.array([[origin, origin + width * across], [origin, origin + height * up]])
    scene.add_line_segments("/speed/axes", axes, (60, 60, 60), thickness=0.004)
    for i, track in enumerate(tracks):
        samples = np.linspace(0.0, track.end, 200)
        curve = np.interp(samples, track.t, track.speed)
        points = origin + np.outer(samples / end * width, across) + np.outer(curve / peak * height, up)
        scene.add_line_segments(f"/speed/{i}", np.stack([points[:-1], points[1:]], 1), track.colour, thickness=0.006)
    stage.cursor = scene.add_line_segments(
        "/speed/cursor", np.array([[np.zeros(3), height * up]]), (120, 120, 120), thickness=0.003, position=origin
    )
    stage.plot_origin, stage.plot_across = origin, width * across
    scene.add_label("/speed/title", "hand speed [m/s]", position=origin + 1.08 * height * up, anchor="bottom-left")
    scene.add_label("/speed/peak", f"{peak:.2f}", position=origin + height * up, anchor="center-right")
    scene.add_label("/speed/zero", "0", position=origin, anchor="center-right")
    scene.add_label("/speed/end", f"{end:.2f} s", position=origin + width * across, anchor="top-center")
