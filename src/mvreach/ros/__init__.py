"""ROS 2 for mvreach (the ``ros2`` extra): message builders, the node of ``mvreach ros serve``, its environment.

``import mvreach.ros`` works without ROS: rclpy and the message packages are imported on first use, and a
missing extra raises the one-line :class:`~mvreach._extras.MissingExtraError` naming ``mvreach[ros2]``.

- :mod:`mvreach.ros.messages`: ``JointTrajectory`` from a motion (fast for long ones), ``Float64MultiArray``
  commands, ``JointState`` both ways.
- :mod:`mvreach.ros.planning`: the planner the node calls (:class:`ReachPlanner`: :func:`mvreach.reach` with
  fixed options), goals matched by joint name, the streamed controller of a plan. No ROS needed.
- :mod:`mvreach.ros.node`: :class:`ReachNode` (topics in its docstring) and :func:`spin`, to embed the node in
  a program of your own.
- :mod:`mvreach.ros.environment`: loopback-only discovery and a node's own folders.

Examples
--------
>>> import mvreach as mr
>>> from mvreach.ros import ReachNode, ReachPlanner, spin  # doctest: +SKIP
>>> arm = mr.HumanArm()
>>> planner = ReachPlanner(arm, {"duration": 1.0, "rate": 100.0})
>>> spin(lambda: ReachNode(planner, arm.joint_names))  # doctest: +SKIP
"""

from __future__ import annotations

from typing import Any

from mvreach._extras import require
from mvreach.ros.environment import local_environment, prepare_environment
from mvreach.ros.messages import commands_message, joint_state_message, motion_message, trajectory_message
from mvreach.ros.planning import ReachPlanner, goal_by_name, joints_by_name

__all__ = [
    "ReachNode",
    "ReachPlanner",
    "commands_message",
    "goal_by_name",
    "joint_state_message",
    "joints_by_name",
    "local_environment",
    "motion_message",
    "prepare_environment",
    "spin",
    "trajectory_message",
]

_NODE_NAMES = ("ReachNode", "spin", "INTERFACES")


def __getattr__(name: str) -> Any:
    """``ReachNode`` and ``spin`` import rclpy (the ``ros2`` extra), so they load on first use."""
    if name in _NODE_NAMES:
        require("rclpy", "ros2", "mvreach.ros.node (a ROS 2 node)")
        return getattr(require("mvreach.ros.node", "ros2", "mvreach.ros.node (a ROS 2 node)"), name)
    raise AttributeError(f"module 'mvreach.ros' has no attribute {name!r}")
