"""Where an arm's body is: its body axes (lateral, forward, up), its shoulder centre and its length.

A model fitted on people (the human posture model, :mod:`mvreach.planning.natural_posture`) speaks of a hand
"in front of the shoulder" or an elbow "below the shoulder-hand line". To carry it to a robot, the robot must
say which of its base axes point forward and up, and where its shoulder is. Three facts make that transfer:

- **Body axes** (:func:`body_rotation`): the base-frame axes that point *lateral* (away from the body's
  midline on the arm's side: right for a right arm), *forward* and *up*. A :class:`~mvreach.arms.human.HumanArm`
  has them by construction (x right, y forward, z up; x mirrored for a left arm). A
  :class:`~mvreach.arms.urdf.UrdfArm` declares them with ``body_axes``; the default is ROS's REP 103 body
  convention (x forward, y left, z up) for a right arm: lateral ``-y``.
- **Shoulder centre** (:func:`shoulder_centre`): the point nearest to the axes of the shoulder joints (least
  squares over the lines), where they meet for a spherical shoulder.
- **Arm length** (:func:`arm_length`): shoulder to elbow, and the farthest the hand gets from the shoulder.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.protocols import anatomical_layout

#: The signed axis names ``body_axes`` accepts.
AXIS_NAMES: tuple[str, ...] = ("x", "y", "z", "-x", "-y", "-z")
#: ROS REP 103 body axes (x forward, y left, z up) for a right arm: lateral -y, forward x, up z.
REP103_BODY_AXES: tuple[str, str, str] = ("-y", "x", "z")
_UNIT = {"x": 0, "y": 1, "z": 2}
#: Postures :func:`arm_length` draws to find the reach.
REACH_SAMPLES = 4096


def check_body_axes(value: object) -> tuple[str, str, str]:
    """``value`` as three signed axis names (lateral, forward, up) spanning the three axes.

    Raises
    ------
    TypeError
        If ``value`` is not a sequence of three strings.
    ValueError
        If a name is not one of :data:`AXIS_NAMES` or two name the same axis.
    """
    if isinstance(value, str | bytes) or not isinstance(value, Sequence) or len(value) != 3:
        raise TypeError(
            f"body_axes must be three axis names (lateral, forward, up) such as {REP103_BODY_AXES}, got {value!r}"
        )
    names = tuple(value)
    for name in names:
        if name not in AXIS_NAMES:
            raise ValueError(f"body_axes entries must be one of {AXIS_NAMES}, got {name!r} in {names!r}")
    if len({name.lstrip("-") for name in names}) != 3:
        raise ValueError(f"body_axes must name three different axes (lateral, forward, up), got {names!r}")
    return names


def rotation_of_axes(names: Sequence[str]) -> FloatArray:
    """The (3, 3) matrix whose rows are the base-frame unit vectors of ``names`` (lateral, forward, up):
    ``rotation @ v_base`` is ``v`` in body coordinates (a rotation, or a reflection for a left-handed set)."""
    rows = np.zeros((3, 3))
    for row, name in enumerate(check_body_axes(names)):
        rows[row, _UNIT[name.lstrip("-")]] = -1.0 if name.startswith("-") else 1.0
    return rows


def body_rotation(arm: object) -> FloatArray:
    """The arm's body axes as the (3, 3) matrix of :func:`rotation_of_axes` (rows: lateral, forward, up).

    Raises
    ------
    ValueError
        If ``arm`` declares no ``body_axes``.
    """
    names = getattr(arm, "body_axes", None)
    if names is None:
        raise ValueError(
            f"{type(arm).__name__} declares no body_axes (its lateral, forward and up axes, e.g. "
            f"{REP103_BODY_AXES} for REP 103): a model fitted on people needs them"
        )
    return rotation_of_axes(names)


def reference_posture(arm: Any) -> FloatArray:
    """Zero, clipped to the arm's limits: the posture at which the fixed facts of this module are read."""
    limits = np.asarray(arm.limits, dtype=np.float64)
    return np.clip(np.zeros(len(limits)), limits[:, 0], limits[:, 1])


def shoulder_centre(arm: Any) -> FloatArray:
    """The point [m] (3,) in the base frame nearest (least squares) to the axes of the shoulder joints.

    Raises
    ------
    ValueError
        If the arm declares fewer than two shoulder joints, or their axes are parallel (no single centre).
    """
    shoulder, _ = anatomical_layout(arm)
    if len(shoulder) < 2:
        raise ValueError(f"{type(arm).__name__} declares {len(shoulder)} shoulder joints: a shoulder centre needs two")
    points, axes = arm.joint_frames(reference_posture(arm))
    normal = np.zeros((3, 3))
    right = np.zeros(3)
    for j in shoulder:
        away = np.eye(3) - np.outer(axes[j], axes[j])  # projects onto the plane normal to axis j
        normal += away
        right += away @ points[j]
    if np.linalg.cond(normal) > 1e8:
        raise ValueError(f"the shoulder joints {shoulder} of {type(arm).__name__} have parallel axes: no centre")
    return np.asarray(np.linalg.solve(normal, right))


def arm_length(arm: Any) -> tuple[float, float]:
    """``(upper_arm, reach)`` [m]: the shoulder centre to the elbow joint's point, and the largest distance from
    the shoulder centre to the hand point found over :data:`REACH_SAMPLES` postures drawn within the limits
    (seeded; angles beyond +-pi are not drawn)."""
    _, elbow = anatomical_layout(arm)
    if elbow is None:
        raise ValueError(f"{type(arm).__name__} declares no elbow_joint")
    shoulder = shoulder_centre(arm)
    points, _ = arm.joint_frames(reference_posture(arm))
    limits = np.clip(np.asarray(arm.limits, dtype=np.float64), -np.pi, np.pi)
    postures = np.random.default_rng(0).uniform(limits[:, 0], limits[:, 1], (REACH_SAMPLES, len(limits)))
    hands = np.asarray(arm.fk(postures), dtype=np.float64)
    reach = float(np.max(np.linalg.norm(hands - shoulder, axis=-1)))
    return float(np.linalg.norm(points[elbow] - shoulder)), reach
