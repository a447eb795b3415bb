"""Capsule drawings of arms without meshes: one capsule per segment between consecutive joints.

* :class:`~mvreach.arms.HumanArm`: upper arm, forearm and hand, between the shoulder, elbow, wrist and hand
  point of ``segment_points``; base frame x right, y forward, z up.
* :class:`~mvreach.arms.PlanarArm`: one capsule per link in the x-y plane (z = 0), seen from above.
* any other arm with ``joint_frames`` (a URDF without meshes): from the base origin through each joint's
  point to the hand point (coincident points merged); only ``fk``: one capsule from the base to the hand.

Each capsule's pose follows from its two end points at every posture (its length is the segments' at the
first posture: the segments are rigid, except after a prismatic joint, which the drawing does not stretch).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.human import HumanArm
from mvreach.arms.planar import PlanarArm
from mvreach.arms.protocols import JointFramedArm
from mvreach.viewer.part_types import ArmParts, Part

#: Rings per hemisphere and points per ring of a capsule mesh.
_RINGS, _SEGMENTS = 6, 20
#: Capsule radius as a share of the arm's reach, and its bounds [m].
_RADIUS_SHARE, _MIN_RADIUS, _MAX_RADIUS = 0.06, 0.008, 0.05
#: Joints closer than this [m] at the first posture are one point of the drawing.
_COINCIDENT = 1e-3


def capsule_mesh(length: float, radius: float) -> tuple[FloatArray, np.ndarray]:
    """A capsule from z = 0 to z = ``length`` [m] (the centres of its end spheres) of ``radius`` [m].

    Returns
    -------
    vertices : ndarray, shape (V, 3)
    faces : ndarray of int, shape (F, 3)
        Counter-clockwise seen from outside (outward normals).
    """
    bottom = np.linspace(-np.pi / 2, 0.0, _RINGS + 1)
    top = np.linspace(0.0, np.pi / 2, _RINGS + 1)
    latitudes = np.concatenate([bottom, top])
    heights = np.concatenate([np.zeros(_RINGS + 1), np.full(_RINGS + 1, length)])
    around = np.linspace(0.0, 2.0 * np.pi, _SEGMENTS, endpoint=False)
    ring_radius = radius * np.cos(latitudes)[:, None] * np.ones(_SEGMENTS)  # (rings, segments)
    ring_height = (radius * np.sin(latitudes) + heights)[:, None] * np.ones(_SEGMENTS)
    vertices = np.stack([ring_radius * np.cos(around), ring_radius * np.sin(around), ring_height], axis=-1)
    vertices = vertices.reshape(-1, 3)
    rings = latitudes.shape[0]
    faces = []
    for ring in range(rings - 1):
        for k in range(_SEGMENTS):
            a, b = ring * _SEGMENTS + k, ring * _SEGMENTS + (k + 1) % _SEGMENTS
            c, d = a + _SEGMENTS, b + _SEGMENTS
            faces += [(a, b, d), (a, d, c)]
    return vertices, np.asarray(faces, dtype=np.int32)


def segment_poses(start: FloatArray, end: FloatArray) -> FloatArray:
    """Poses (N, 4, 4) whose z axis runs from ``start`` to ``end`` (both (N, 3) [m]), origin at ``start``."""
    axis = end - start
    length = np.linalg.norm(axis, axis=-1, keepdims=True)
    z = np.where(length > 0.0, axis / np.where(length > 0.0, length, 1.0), np.array([0.0, 0.0, 1.0]))
    helper = np.where(np.abs(z[:, :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    x = np.cross(helper, z)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(z, x)
    poses = np.zeros((start.shape[0], 4, 4))
    poses[:, :3, 0], poses[:, :3, 1], poses[:, :3, 2], poses[:, :3, 3] = x, y, z, start
    poses[:, 3, 3] = 1.0
    return poses


def _chain_points(arm: object) -> tuple[Callable[[FloatArray], FloatArray], tuple[str, ...], str, FloatArray]:
    """``points(q) -> (N, K, 3)`` along the arm, the K - 1 segment names, the up direction and the camera."""
    if isinstance(arm, HumanArm):
        return arm.segment_points, ("upper_arm", "forearm", "hand"), "+z", np.array([0.55, 1.0, 0.45])
    if isinstance(arm, PlanarArm):
        names = tuple(f"link{k + 1}" for k in range(arm.n_joints))
        return _planar_points(arm.lengths), names, "+z", np.array([0.0, -0.45, 1.0])
    fk: Callable[[FloatArray], FloatArray] = arm.fk  # type: ignore[attr-defined]
    frames = arm.joint_frames if isinstance(arm, JointFramedArm) else None

    def chain(q: FloatArray) -> FloatArray:
        hand = np.asarray(fk(q), dtype=float)
        if hand.shape[-1] == 2:
            hand = np.concatenate([hand, np.zeros((*hand.shape[:-1], 1))], axis=-1)
        joints = frames(q)[0] if frames is not None else np.zeros((q.shape[0], 0, 3))
        return np.concatenate([np.zeros((q.shape[0], 1, 3)), joints, hand[:, None, :]], axis=1)

    names = tuple(getattr(arm, "joint_names", ())) + ("hand",)
    return chain, names, "+z", np.array([1.0, 0.6, 0.5])


def _planar_points(lengths: FloatArray) -> Callable[[FloatArray], FloatArray]:
    def points(q: FloatArray) -> FloatArray:
        angles = np.cumsum(q, axis=-1)  # (N, n) absolute link angles
        steps = lengths[:, None] * np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=-1)
        joints = np.cumsum(steps, axis=1)
        return np.concatenate([np.zeros((q.shape[0], 1, 3)), joints], axis=1)

    return points


def capsule_parts(arm: object) -> ArmParts:
    """Capsules along ``arm``'s joints (see the module docstring), posed in its base frame."""
    points, names, up, camera = _chain_points(arm)
    n = int(getattr(arm, "n_joints", 1))
    first = points(np.zeros((1, n)))[0]
    keep = [0] + [k for k in range(1, first.shape[0]) if np.linalg.norm(first[k] - first[k - 1]) > _COINCIDENT]
    if len(keep) < 2:
        keep = [0, first.shape[0] - 1]
    reach = float(np.sum(np.linalg.norm(np.diff(first[keep], axis=0), axis=-1)))
    radius = float(np.clip(_RADIUS_SHARE * reach, _MIN_RADIUS, _MAX_RADIUS))
    parts: list[Part] = []
    segments: list[tuple[int, int]] = []
    for a, b in zip(keep[:-1], keep[1:], strict=True):
        vertices, faces = capsule_mesh(float(np.linalg.norm(first[b] - first[a])), radius)
        label = names[b - 1] if b - 1 < len(names) else f"segment{len(parts) + 1}"
        parts.append(Part(label, vertices, faces))
        segments.append((a, b))

    def pose(q: FloatArray) -> tuple[FloatArray, FloatArray]:
        chain = points(q)
        poses = np.stack([segment_poses(chain[:, a], chain[:, b]) for a, b in segments], axis=1)
        return poses, chain[:, -1]

    return ArmParts(tuple(parts), pose, up, camera / np.linalg.norm(camera), "capsules")
