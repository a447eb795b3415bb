"""ROS 2 messages from numpy arrays and back: ``JointTrajectory``, ``Float64MultiArray``, ``JointState``.

The builders fill rclpy's generated message classes directly (``array.array`` from the rows' bytes, the
slots of the generated classes, no per-element Python loop nor field check), which makes a 1,301-point,
7-joint trajectory about ten times faster to build than with the messages' public setters (``make bench``,
benchmarks/ros_messages.py). ``fast=False`` builds the same message through the public setters; the tests
check that both serialize to the same bytes. The message packages come with the ``ros2`` extra and are
imported on first use.
"""

from __future__ import annotations

import array
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray
from mvreach._extras import require

__all__ = [
    "commands_message",
    "joint_state_arrays",
    "joint_state_message",
    "motion_message",
    "stamp_message",
    "trajectory_message",
]

NANOSECONDS = 1_000_000_000


def message_module(package: str) -> ModuleType:
    """``<package>.msg`` (e.g. ``"trajectory_msgs"``), or the one-line error naming the ``ros2`` extra."""
    return require(f"{package}.msg", "ros2", "mvreach.ros (ROS 2 messages)")


def stamp_message(seconds: float) -> Any:
    """``builtin_interfaces/Time`` of ``seconds`` [s] >= 0 (rounded to the nanosecond)."""
    total = round(float(seconds) * NANOSECONDS)
    if total < 0:
        raise ValueError(f"seconds must be >= 0, got {seconds!r}")
    return message_module("builtin_interfaces").Time(sec=total // NANOSECONDS, nanosec=total % NANOSECONDS)


def _rows(values: ArrayLike, name: str, shape: tuple[int, int]) -> FloatArray:
    array_ = np.ascontiguousarray(values, dtype=np.float64)
    if array_.shape != shape:
        raise ValueError(f"{name} must have shape {shape} (samples, joints), got {array_.shape}")
    return array_


def trajectory_message(
    t: ArrayLike,
    q: ArrayLike,
    qd: ArrayLike | None = None,
    qdd: ArrayLike | None = None,
    joint_names: Sequence[str] = (),
    stamp: Any = None,
    frame_id: str = "",
    fast: bool = True,
) -> Any:
    """A ``trajectory_msgs/JointTrajectory``: one point per sample, ``time_from_start`` = t.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s] from the start of the motion, >= 0 and nondecreasing (rounded to the nanosecond).
    q, qd, qdd : array_like, shape (N, n)
        Joint positions [rad], velocities [rad/s] and accelerations [rad/s^2]; ``qd``/``qdd`` None leave those
        fields empty.
    joint_names : sequence of str, length n
        The joints, in the columns' order.
    stamp : builtin_interfaces.msg.Time, optional
        The header stamp (the motion's start); default zero (ROS: start now).
    frame_id : str
        The header's frame.
    fast : bool
        Build through the generated classes' slots (default) or through the public setters (the reference).

    Returns
    -------
    trajectory_msgs.msg.JointTrajectory
    """
    times = np.asarray(t, dtype=np.float64)
    if times.ndim != 1:
        raise ValueError(f"t must have shape (N,), got {times.shape}")
    if not np.all(np.isfinite(times)) or times.size and (times[0] < 0.0 or np.any(np.diff(times) < 0.0)):
        raise ValueError("t must be finite, >= 0 and nondecreasing")
    names = [str(name) for name in joint_names]
    shape = (times.shape[0], len(names))
    fields = [_rows(values, label, shape) if values is not None else None
              for values, label in ((q, "q"), (qd, "qd"), (qdd, "qdd"))]  # fmt: skip
    nanoseconds = np.round(times * NANOSECONDS).astype(np.int64)
    seconds, remainder = (nanoseconds // NANOSECONDS).tolist(), (nanoseconds % NANOSECONDS).tolist()
    msgs, durations = message_module("trajectory_msgs"), message_module("builtin_interfaces")
    message = msgs.JointTrajectory()
    message.joint_names = names
    if stamp is not None:
        message.header.stamp = stamp
    message.header.frame_id = frame_id
    point_class, duration_class = msgs.JointTrajectoryPoint, durations.Duration
    if not fast:
        points = []
        for k in range(shape[0]):
            point = point_class()
            for field, values in zip(("positions", "velocities", "accelerations"), fields, strict=True):
                if values is not None:
                    setattr(point, field, [float(value) for value in values[k]])
            point.time_from_start = duration_class(sec=seconds[k], nanosec=remainder[k])
            points.append(point)
        message.points = points
        return message
    row = 8 * shape[1]
    buffers = [values.tobytes() if values is not None else None for values in fields]
    new, make = object.__new__, array.array
    points = [new(point_class) for _ in range(shape[0])]
    for k, point in enumerate(points):
        point._check_fields = False
        for slot, buffer in zip(("_positions", "_velocities", "_accelerations"), buffers, strict=True):
            values_k = make("d")
            if buffer is not None:
                values_k.frombytes(buffer[k * row : (k + 1) * row])
            setattr(point, slot, values_k)
        point._effort = make("d")
        duration = new(duration_class)
        duration._check_fields = False
        duration._sec, duration._nanosec = seconds[k], remainder[k]
        point._time_from_start = duration
    message._points = points
    return message


def motion_message(motion: Any, joint_names: Sequence[str], stamp: Any = None, fast: bool = True) -> Any:
    """The ``JointTrajectory`` of a :class:`mvreach.Motion` (positions, velocities, accelerations; shape (N, n)).

    Examples
    --------
    >>> import mvreach as mr
    >>> from mvreach.ros.messages import motion_message
    >>> m = mr.reach([0.0, 1.5], [0.4, 1.0], 0.8, sigma=0.2, rate=100.0)
    >>> message = motion_message(m, ["shoulder", "elbow"])  # doctest: +SKIP
    >>> len(message.points), message.points[-1].time_from_start.nanosec  # doctest: +SKIP
    (111, 100000000)
    """
    if motion.q.ndim != 2:
        raise ValueError(f"motion must be one motion (q of shape (N, n)), got q of shape {motion.q.shape}")
    return trajectory_message(motion.t, motion.q, motion.qd, motion.qdd, joint_names, stamp=stamp, fast=fast)


def commands_message(values: ArrayLike) -> Any:
    """A ``std_msgs/Float64MultiArray`` holding ``values`` (n,) (forward_command_controller's command)."""
    data = np.ascontiguousarray(values, dtype=np.float64).ravel()
    message = message_module("std_msgs").Float64MultiArray()
    buffer = array.array("d")
    buffer.frombytes(data.tobytes())
    message.data = buffer
    return message


def joint_state_message(
    names: Sequence[str], positions: ArrayLike, velocities: ArrayLike | None = None, stamp: Any = None
) -> Any:
    """A ``sensor_msgs/JointState`` of ``positions`` [rad] (n,) and optionally ``velocities`` [rad/s] (n,)."""
    message = message_module("sensor_msgs").JointState()
    message.name = [str(name) for name in names]
    for field, values in (("position", positions), ("velocity", velocities)):
        if values is not None:
            buffer = array.array("d")
            buffer.frombytes(np.ascontiguousarray(values, dtype=np.float64).ravel().tobytes())
            setattr(message, field, buffer)
    if stamp is not None:
        message.header.stamp = stamp
    return message


def joint_state_arrays(message: Any) -> tuple[list[str], FloatArray, FloatArray]:
    """(names, positions (k,), velocities (k,) or empty) of a ``sensor_msgs/JointState``."""
    return (
        list(message.name),
        np.array(message.position, dtype=np.float64),
        np.array(message.velocity, dtype=np.float64),
    )
