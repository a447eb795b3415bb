"""The planar workspace of the paper's section 4.1 (after Flash & Hogan 1985, Fig. 5 of the paper).

Flash and Hogan's target coordinates are not in the paper's text and no public copy gives them, so this is a
documented approximation: seven targets in the workspace of a seated subject's right arm, shoulder at the
origin, x to the right, y forward, 25-45 cm from the shoulder, spread like the sketch of the paper's Fig. 5
(two far targets left and right, two near, one right, one left, one central), on a two-link arm with the
fitting experiment's links (L1 = L2 = 0.35 m):

    T1 (-0.15, 0.42)  T2 (0.15, 0.42)   T3 (0.25, 0.30)   T4 (-0.05, 0.25)
    T5 (0.10, 0.25)   T6 (-0.25, 0.30)  T7 (0.00, 0.35)                        [m]

The paper's five movements are T2->T5, T5->T3, T3->T1, T1->T4 and T4->T5. Postures use the elbow-flexed
solution (q2 > 0), as a right arm seen from above.

The layout matters: every joint of the law moves monotonically from start to goal, so a movement that needs
one joint almost alone (a heading near 0, pi/2, pi or 3 pi/2 in joint space) follows a circular arc of the
hand whatever sigma is. :data:`ALTERNATIVE_TARGETS`, a first layout with targets on two arcs about the
shoulder, has several such movements; the report shows both.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array
from mvreach.arms import PlanarArm
from mvreach.core.rollout import DEFAULT_SETTLE

__all__ = [
    "ALTERNATIVE_TARGETS",
    "DURATION",
    "LINK_LENGTHS",
    "MOVEMENTS",
    "SETTLE",
    "TARGETS",
    "movement_postures",
    "planar_arm",
    "two_link_posture",
]

TARGETS: dict[str, tuple[float, float]] = {
    "T1": (-0.15, 0.42),
    "T2": (0.15, 0.42),
    "T3": (0.25, 0.30),
    "T4": (-0.05, 0.25),
    "T5": (0.10, 0.25),
    "T6": (-0.25, 0.30),
    "T7": (0.00, 0.35),
}
#: The first layout tried, targets on arcs about the shoulder; kept as a sensitivity check in the report.
ALTERNATIVE_TARGETS: dict[str, tuple[float, float]] = {
    "T1": (0.00, 0.45),
    "T2": (-0.20, 0.40),
    "T3": (0.20, 0.40),
    "T4": (0.00, 0.30),
    "T5": (-0.20, 0.25),
    "T6": (0.20, 0.25),
    "T7": (0.00, 0.20),
}
MOVEMENTS: tuple[tuple[str, str], ...] = (
    ("T2", "T5"),
    ("T5", "T3"),
    ("T3", "T1"),
    ("T1", "T4"),
    ("T4", "T5"),
)
LINK_LENGTHS = (0.35, 0.35)
#: Movement time t_f [s] and settling time [s] of the paper's planar experiments (section 4.1).
DURATION = 0.8
SETTLE = DEFAULT_SETTLE


def planar_arm() -> PlanarArm:
    """The two-link arm of the experiments (L1 = L2 = 0.35 m)."""
    return PlanarArm(np.array(LINK_LENGTHS))


def two_link_posture(arm: PlanarArm, point: ArrayLike) -> FloatArray:
    """Closed-form inverse kinematics of a two-link arm, elbow flexed (q2 in (0, pi)), shape (2,) [rad]."""
    if arm.n_joints != 2:
        raise ValueError(f"arm must have two links, got {arm.n_joints}")
    x, y = as_float_array("point", point)
    l1, l2 = arm.lengths
    cos_elbow = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 < cos_elbow < 1.0:
        raise ValueError(f"point {x, y} is out of reach of links {l1, l2} m")
    elbow = float(np.arccos(cos_elbow))
    shoulder = float(np.arctan2(y, x) - np.arctan2(l2 * np.sin(elbow), l1 + l2 * np.cos(elbow)))
    return np.array([shoulder, elbow])


def movement_postures(
    arm: PlanarArm, start: str, goal: str, targets: dict[str, tuple[float, float]] = TARGETS
) -> tuple[FloatArray, FloatArray]:
    """Start and goal postures (2,) of a movement between two named targets of ``targets``."""
    for name in (start, goal):
        if name not in targets:
            raise ValueError(f"unknown target {name!r}; targets are {', '.join(targets)}")
    return two_link_posture(arm, targets[start]), two_link_posture(arm, targets[goal])
