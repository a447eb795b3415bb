"""What the viewer draws of an arm: rigid parts (triangle meshes) and their poses along a motion.

An :class:`ArmParts` holds each part's mesh in its own frame and a function giving every part's pose, and
the hand point, at a batch of postures, all in one display frame (the URDF's world frame for meshed URDF
arms, else the arm's base frame); the types live in :mod:`mvreach.viewer.part_types` and are re-exported here.
:func:`arm_parts` picks the geometry: the URDF's meshes (:mod:`mvreach.viewer.urdf_meshes`) when they can be
found, else capsules between the joints (:mod:`mvreach.viewer.capsules`).
"""

from __future__ import annotations

from mvreach.arms.protocols import UrdfModelArm
from mvreach.viewer import capsules, urdf_meshes
from mvreach.viewer.part_types import UP_DIRECTIONS, ArmParts, Part, up_vector

__all__ = ["UP_DIRECTIONS", "ArmParts", "Part", "arm_parts", "up_vector"]


def arm_parts(arm: object, detail: str = "visual") -> ArmParts:
    """The parts of ``arm`` to draw: its URDF meshes where it has them, else capsules from its kinematics.

    Parameters
    ----------
    arm : Arm
        A :class:`~mvreach.arms.PlanarArm`, :class:`~mvreach.arms.HumanArm`, :class:`~mvreach.arms.UrdfArm`, or
        any arm with ``fk`` (and ``joint_frames`` for more than the hand point).
    detail : {"visual", "collision"}
        For URDF arms, which meshes to prefer (the other is the fall-back for a link whose meshes cannot be
        read); ``collision`` meshes are coarser and make smaller HTML files.

    Raises
    ------
    ValueError
        If ``detail`` is not one of the two.
    """
    if detail not in ("visual", "collision"):
        raise ValueError(f"detail must be 'visual' or 'collision', got {detail!r}")
    if isinstance(arm, UrdfModelArm):
        meshed = urdf_meshes.urdf_parts(arm, detail)
        if meshed is not None:
            return meshed
    return capsules.capsule_parts(arm)
