"""Writing motions in formats other tools read: JSON, CSV, NPZ, a ROS JointTrajectory-shaped dict and a
rosbag2 bag (:mod:`mvreach.rosbag`, the ``ros`` extra).

The JointTrajectory dict (:func:`to_joint_trajectory`, format ``"trajectory"``) has the fields of the ROS 2
message ``trajectory_msgs/msg/JointTrajectory`` in its order: ``header`` {``stamp`` {``sec``, ``nanosec``},
``frame_id``}, ``joint_names`` and ``points``, each with ``positions``, ``velocities``, ``accelerations``,
``effort`` (torques [N m] when given, else empty) and ``time_from_start`` {``sec``, ``nanosec``}
(:func:`sec_nanosec`). The rosbag2 format writes the same message (:func:`mvreach.rosbag.write_rosbag`).

The text formats (JSON, CSV, trajectory) write ``0.0`` for a negative zero (:func:`plain_zeros`): ``-0.0``
equals 0.0, and printed it only puzzles readers and diffs.
"""

from __future__ import annotations

from mvreach.export.base import (
    FORMATS,
    HAND_COLUMNS,
    SUFFIX_FORMATS,
    TEXT_FORMATS,
    TRAJECTORY_FORMATS,
    check_finite,
    format_for,
    joint_names_of,
    non_finite,
    plain_zeros,
)
from mvreach.export.text import csv_header, motion_text, to_csv, to_dict
from mvreach.export.trajectory import (
    NANOSECONDS,
    effort_of,
    header_of,
    sec_nanosec,
    times_from_start,
    to_joint_trajectory,
)
from mvreach.export.write import write_motion

__all__ = [
    "FORMATS",
    "HAND_COLUMNS",
    "NANOSECONDS",
    "SUFFIX_FORMATS",
    "TEXT_FORMATS",
    "TRAJECTORY_FORMATS",
    "check_finite",
    "csv_header",
    "effort_of",
    "format_for",
    "header_of",
    "joint_names_of",
    "motion_text",
    "non_finite",
    "plain_zeros",
    "sec_nanosec",
    "times_from_start",
    "to_csv",
    "to_dict",
    "to_joint_trajectory",
    "write_motion",
]
