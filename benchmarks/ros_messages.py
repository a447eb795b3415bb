"""The ``ros`` rows of ``benchmarks/run.py``: a motion to a ROS 2 ``JointTrajectory`` (:mod:`mvreach.ros.messages`).

The fast builder (rows' bytes into ``array.array``, the generated classes' slots) against the naive build, one
``JointTrajectoryPoint`` per sample through the public setters with Python floats, the way a ROS tutorial
writes it (``fast=False``: the same message, byte for byte); and the serialization rclpy does on publish. A
7-joint, 1.3 s motion at 1 kHz (1,301 points) and at 100 Hz (131 points). Left out without the ``ros2`` extra.

Run alone: python benchmarks/ros_messages.py
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable

import numpy as np

Timings = Callable[[Callable[[], object], int, float], tuple[float, float]]


def ros_rows(timings: Timings) -> dict[str, tuple[float, float]]:
    """name -> (p50, p99) [s] of the message rows; empty without rclpy."""
    if importlib.util.find_spec("rclpy") is None:
        return {}
    from rclpy.serialization import serialize_message

    import mvreach as mr
    from mvreach.ros.messages import motion_message

    rng = np.random.default_rng(0)
    start, goal, sigma = rng.uniform(-0.8, 0.8, 7), rng.uniform(-0.8, 0.8, 7), rng.uniform(0.1, 0.4, 7)
    names = [f"joint{i + 1}" for i in range(7)]
    rows: dict[str, tuple[float, float]] = {}
    for rate in (1000.0, 100.0):
        motion = mr.reach(start, goal, 1.0, sigma=sigma, settle=0.3, rate=rate)
        label = f"{motion.t.size:,} points"
        rows[f"ROS JointTrajectory, 7 joints, {label}: mvreach.ros builder"] = timings(
            lambda m=motion: motion_message(m, names), 200, 3.0
        )
        rows[f"ROS JointTrajectory, 7 joints, {label}: naive per-point build"] = timings(
            lambda m=motion: motion_message(m, names, fast=False), 200, 3.0
        )
        message = motion_message(motion, names)
        rows[f"ROS JointTrajectory, 7 joints, {label}: rclpy serialize"] = timings(
            lambda m=message: serialize_message(m), 200, 3.0
        )
    return rows


if __name__ == "__main__":
    from run import timings  # benchmarks/run.py, beside this file

    for name, (p50, p99) in ros_rows(timings).items():
        print(f"{name:<80} p50 {p50 * 1e3:8.3f} ms   p99 {p99 * 1e3:8.3f} ms")
