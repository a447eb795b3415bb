"""A motion as a ROS 2 bag: one ``trajectory_msgs/msg/JointTrajectory`` message, written without ROS (the
``ros`` extra).

The documented path of :mod:`mvreach.export.rosbag`, which holds the code (inside the export package, so that
:func:`mvreach.export.write_motion` can write a bag without an import cycle); see there for the bag's storage
and metadata version.
"""

from __future__ import annotations

from mvreach.export.rosbag import (
    MESSAGE_TYPE,
    STORAGE,
    TOPIC,
    VERSION,
    joint_trajectory_message,
    write_rosbag,
)

__all__ = ["MESSAGE_TYPE", "STORAGE", "TOPIC", "VERSION", "joint_trajectory_message", "write_rosbag"]
