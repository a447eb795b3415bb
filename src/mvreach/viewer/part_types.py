"""The types of what the viewer draws of an arm: rigid parts (:class:`Part`, triangle meshes in their own frame)
and an arm's parts with the function that poses them (:class:`ArmParts`), below the modules that make them
(:mod:`mvreach.viewer.capsules`, :mod:`mvreach.viewer.urdf_meshes`) and those that draw them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mvreach._checks import FloatArray

__all__ = ["UP_DIRECTIONS", "ArmParts", "Part", "up_vector"]

#: Up directions the viewer accepts (the display frame's axis that points up on screen).
UP_DIRECTIONS = ("+x", "+y", "+z", "-x", "-y", "-z")


@dataclass(frozen=True)
class Part:
    """One rigid piece of an arm.

    Attributes
    ----------
    name : str
        A short name (a URDF link, or ``"upper_arm"``, ...), used in the scene tree.
    vertices : ndarray, shape (V, 3)
        Vertex positions [m] in the part's own frame.
    faces : ndarray of int, shape (F, 3)
        Triangles, indices into ``vertices``.
    """

    name: str
    vertices: FloatArray
    faces: np.ndarray


@dataclass(frozen=True)
class ArmParts:
    """An arm's parts and how they move.

    Attributes
    ----------
    parts : tuple of Part
        The rigid parts, P of them.
    pose : callable
        ``pose(q)`` for ``q`` of shape (N, n) [rad] returns ``(poses, hand)``: the parts' poses, shape
        (N, P, 4, 4) (rotation; position [m]), and the hand point, shape (N, 3) [m], in the display frame.
    up : str
        The display frame's up direction, one of :data:`UP_DIRECTIONS`.
    camera : ndarray, shape (3,)
        Unit vector of the display frame from the scene's centre towards the camera's initial position (a
        view from the front, slightly above).
    source : str
        Where the geometry came from: ``"meshes"`` (the URDF's) or ``"capsules"`` (from the kinematics).
    """

    parts: tuple[Part, ...]
    pose: Callable[[FloatArray], tuple[FloatArray, FloatArray]]
    up: str
    camera: FloatArray
    source: str


def up_vector(up: str) -> FloatArray:
    """The unit vector (3,) of an up direction such as ``"+z"``."""
    if up not in UP_DIRECTIONS:
        raise ValueError(f"up must be one of {', '.join(UP_DIRECTIONS)}, got {up!r}")
    vector = np.zeros(3)
    vector["xyz".index(up[1])] = 1.0 if up[0] == "+" else -1.0
    return vector
