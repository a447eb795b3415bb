"""Generated MuJoCo models (MJCF text) of the arms that have no URDF: :class:`~mvreach.arms.human.HumanArm`
and :class:`~mvreach.arms.planar.PlanarArm`.

Both are chains of nested bodies at the arm's zero posture (every body frame parallel to the base frame, so the
joint axes and positions are those the arm reports at ``q = 0``), one body per segment with the hinges at its
proximal end. The masses come from :mod:`mvreach.sim.anthropometry`: Winter's upper arm, forearm and hand for
the human arm, uniform rods for the planar arm. Gravity is -9.81 m/s^2 along -z, the vertical of both arms
(the planar arm moves in the horizontal x-y plane, so gravity does no work on it). A site ``hand`` marks the hand
point. No joint has damping, friction, armature or limits: the rigid-body dynamics only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.human import HumanArm
from mvreach.arms.planar import PlanarArm
from mvreach.sim.anthropometry import (
    DEFAULT_BODY_MASS,
    DEFAULT_ROD_DENSITY,
    DEFAULT_ROD_RADIUS,
    SegmentInertia,
    human_segment,
    uniform_rod,
)

#: Name of the site at the hand point, and of the body that carries it, in the generated models.
HAND_SITE = "hand"
HAND_BODY = "hand_body"

_HEADER = (
    '<mujoco model="{name}">\n'
    '  <compiler angle="radian" autolimits="true" balanceinertia="false"/>\n'
    '  <option gravity="0 0 -9.81"/>\n'
    "  <worldbody>\n"
)


def _vector(values: Any) -> str:
    return " ".join(f"{float(value):.17g}" for value in np.asarray(values, dtype=float).ravel())


def _inertial(segment: SegmentInertia, direction: FloatArray) -> str:
    """``<inertial>`` of a segment whose long axis is the unit ``direction`` (a base axis, here +x or +y)."""
    axis = int(np.argmax(np.abs(direction)))
    moments = np.full(3, segment.transverse)
    moments[axis] = segment.axial
    return (
        f'<inertial pos="{_vector(segment.com * direction)}" mass="{segment.mass:.17g}" '
        f'diaginertia="{_vector(moments)}"/>'
    )


def _chain(name: str, bodies: list[tuple[str, FloatArray, list[tuple[str, FloatArray]], str]], hand: FloatArray) -> str:
    """MJCF of nested bodies, each ``(body name, position in the parent, [(joint name, axis), ...], inertial)``;
    the hand site at ``hand`` in the last body's frame.

    Several hinges in one body turn it in their order, each about its axis in the frame the earlier ones turned
    (MuJoCo's rule), which is the intrinsic sequence of :class:`~mvreach.arms.human.HumanArm`'s joints.
    """
    lines = [_HEADER.format(name=name)]
    depth = 2
    for body, position, joints, inertial in bodies:
        pad = "  " * depth
        lines.append(f'{pad}<body name="{body}" pos="{_vector(position)}">\n')
        for joint, axis in joints:
            lines.append(f'{pad}  <joint name="{joint}" type="hinge" axis="{_vector(axis)}"/>\n')
        lines.append(f"{pad}  {inertial}\n")
        depth += 1
    lines.append(f'{"  " * depth}<site name="{HAND_SITE}" pos="{_vector(hand)}"/>\n')
    for level in range(depth - 1, 1, -1):
        lines.append(f"{'  ' * level}</body>\n")
    lines.append("  </worldbody>\n</mujoco>\n")
    return "".join(lines)


def human_mjcf(arm: HumanArm, body_mass: float = DEFAULT_BODY_MASS) -> str:
    """MJCF of a :class:`~mvreach.arms.human.HumanArm` with Winter's segments for a body of ``body_mass`` [kg].

    Three bodies: the upper arm (the three shoulder hinges), the forearm (elbow flexion and supination, at the
    elbow) and the hand (the two wrist hinges, at the wrist).
    """
    zero = np.zeros(arm.n_joints)
    points, axes = (np.asarray(value, dtype=float) for value in arm.joint_frames(zero))
    hand_point = np.asarray(arm.fk(zero), dtype=float)
    along = np.array([0.0, 1.0, 0.0])  # every segment lies along +y at the zero posture
    segments = (  # (Winter's segment, its length, its joints, the body's name)
        ("upper_arm", arm.upper_arm, (0, 1, 2), "upper_arm"),
        ("forearm", arm.forearm, (3, 4), "forearm"),
        ("hand", arm.hand_length, (5, 6), HAND_BODY),
    )
    bodies = []
    previous = np.zeros(3)
    for segment, length, joints, body in segments:
        inertial = _inertial(human_segment(segment, length, body_mass), along)
        point = points[joints[0]]
        bodies.append((body, point - previous, [(arm.joint_names[k], axes[k]) for k in joints], inertial))
        previous = point
    return _chain(f"mvreach_human_{arm.side}", bodies, hand_point - previous)


def planar_mjcf(arm: PlanarArm, density: float = DEFAULT_ROD_DENSITY, radius: float = DEFAULT_ROD_RADIUS) -> str:
    """MJCF of a :class:`~mvreach.arms.planar.PlanarArm`: one body per link, uniform rods of linear ``density``
    [kg/m] and ``radius`` [m], hinges about +z."""
    along, up = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    bodies = []
    previous_length = 0.0
    names = arm.joint_names
    for k, (joint, length) in enumerate(zip(names, np.asarray(arm.lengths, dtype=float), strict=True)):
        rod = _inertial(uniform_rod(float(length), density, radius), along)
        body = HAND_BODY if k == len(names) - 1 else f"link{k + 1}"
        bodies.append((body, previous_length * along, [(joint, up)], rod))
        previous_length = float(length)
    return _chain("mvreach_planar", bodies, previous_length * along)
