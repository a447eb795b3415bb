"""A motion as a ROS 2 bag: one ``trajectory_msgs/msg/JointTrajectory`` message, written without ROS.

:func:`write_rosbag` writes a rosbag2 bag, the folder with ``metadata.yaml`` that ``ros2 bag play`` and the
``rosbags`` library (``rosbags.highlevel.AnyReader``) open. It holds one message on the topic :data:`TOPIC`
(``/joint_trajectory``, the topic ``joint_trajectory_controller`` listens on below its node name: remap it with
``ros2 bag play BAG --remap /joint_trajectory:=/arm_controller/joint_trajectory``). The message has the
fields of :func:`mvreach.export.to_joint_trajectory`, value for value. It needs the pure-Python ``rosbags``
package (``pip install 'mvreach[ros]'``), not a ROS installation.

Storage: **sqlite3**, metadata version **8**. ``ros2 bag record`` on Humble writes sqlite3 by default, and
Humble's ``ros2 bag play`` reads MCAP only when ``ros-humble-rosbag2-storage-mcap`` is installed as well. From
Iron on (Jazzy, Kilted) MCAP is the recording default, yet the default storage plugins still include sqlite3,
and ``ros2 bag play`` takes the storage from ``metadata.yaml``. So sqlite3 plays on Humble and Jazzy alike.
rosbags writes both storages in metadata version 8 or 9. Version 9 writes the QoS profiles as a YAML list,
which Humble's parser refuses. Version 8 writes them as a string, as Humble does, and Jazzy reads older
versions. No QoS profile is stored, so ``ros2 bag play`` offers its default QoS (reliable, volatile).

The bag's one message is recorded at the header stamp (nanoseconds since the epoch; 0 by default, which
controllers read as "start on arrival").
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Final

import numpy as np

from mvreach._checks import file_path
from mvreach._extras import require
from mvreach.core.motion import Motion
from mvreach.export.base import check_finite, joint_names_of, plain_zeros, require_single
from mvreach.export.trajectory import NANOSECONDS, effort_of, header_of, times_from_start

__all__ = ["MESSAGE_TYPE", "STORAGE", "TOPIC", "VERSION", "joint_trajectory_message", "write_rosbag"]

#: The topic the message is written on.
TOPIC = "/joint_trajectory"
#: The ROS 2 type of the message.
MESSAGE_TYPE = "trajectory_msgs/msg/JointTrajectory"
#: The rosbag2 storage plugin and metadata version written (the module docstring says why).
STORAGE: Final = "sqlite3"
VERSION: Final = 8


def _rosbags(purpose: str = "--format rosbag2") -> Any:
    """The ``rosbags`` package, or one line naming the ``ros`` extra."""
    return require("rosbags", "ros", purpose)


def _typestore() -> Any:
    """rosbags' message types of ROS 2 Humble (``JointTrajectory`` is the same message in Jazzy, same hash)."""
    _rosbags()
    from rosbags.typesys import Stores, get_typestore  # optional: the ros extra

    return get_typestore(Stores.ROS2_HUMBLE)


def joint_trajectory_message(
    motion: Motion, effort: Any = None, *, stamp: float = 0.0, frame_id: str = "", typestore: Any = None
) -> Any:
    """The motion as a rosbags ``trajectory_msgs/msg/JointTrajectory`` message object.

    Parameters
    ----------
    motion : Motion
        A single, finite motion (N, n).
    effort : array_like, shape (N, n), optional
        Joint torques [N m] at the motion's samples; without it each point's ``effort`` is empty.
    stamp : float, optional
        Header time [s] since the epoch [default 0: controllers start on arrival].
    frame_id : str, optional
        Header frame [default ""].
    typestore : rosbags Typestore, optional
        The message types to build from [default: ROS 2 Humble's].

    Returns
    -------
    rosbags message
        ``header``, ``joint_names`` and one point per sample, with the float64 arrays of the motion
        (``positions`` = q [rad], ``velocities`` = qd [rad/s], ``accelerations`` = qdd [rad/s^2], negative
        zeros made 0.0) and ``time_from_start`` from :func:`mvreach.export.times_from_start` (strictly increasing).
    """
    require_single(motion)
    check_finite(motion)
    torques = effort_of(motion, effort)
    header = header_of(stamp, frame_id)
    types = (typestore if typestore is not None else _typestore()).types
    time, duration = types["builtin_interfaces/msg/Time"], types["builtin_interfaces/msg/Duration"]
    point_type = types["trajectory_msgs/msg/JointTrajectoryPoint"]
    q, qd, qdd = (plain_zeros(values) for values in (motion.q, motion.qd, motion.qdd))
    tau = plain_zeros(torques) if torques is not None else np.zeros((motion.t.shape[0], 0))
    secs, nanosecs = times_from_start(motion)
    points = [
        point_type(
            positions=q[k], velocities=qd[k], accelerations=qdd[k], effort=tau[k],
            time_from_start=duration(sec=sec, nanosec=nanosec),
        )
        for k, (sec, nanosec) in enumerate(zip(secs.tolist(), nanosecs.tolist(), strict=True))
    ]  # fmt: skip
    stamped = types["std_msgs/msg/Header"](stamp=time(**header["stamp"]), frame_id=header["frame_id"])
    return types[MESSAGE_TYPE](header=stamped, joint_names=list(joint_names_of(motion)), points=points)


def write_rosbag(
    motion: Motion,
    path: str | Path,
    effort: Any = None,
    *,
    stamp: float = 0.0,
    frame_id: str = "",
    topic: str = TOPIC,
) -> Path:
    """Write a rosbag2 bag (sqlite3, metadata version 8) holding the motion as one ``JointTrajectory`` message.

    Parameters
    ----------
    motion : Motion
        A single, finite motion (N, n).
    path : str or os.PathLike
        The bag folder to create. It must not exist yet, and its parent folder must exist.
    effort : array_like, shape (N, n), optional
        Joint torques [N m] for the points' ``effort`` [default: empty].
    stamp, frame_id
        The message header (:func:`mvreach.export.header_of`); the message is recorded at ``stamp``.
    topic : str, optional
        Topic of the message [default :data:`TOPIC`].

    Returns
    -------
    Path
        The bag folder, holding ``metadata.yaml`` and ``<name>.db3``.
    """
    target = file_path("path", path)
    if target.exists() or target.is_symlink():
        raise ValueError(f"path: {target} exists already; a rosbag2 bag is a new folder: remove it or name another")
    if not target.parent.is_dir():
        raise ValueError(f"path: cannot create the bag {target}: its folder {target.parent} does not exist")
    if not isinstance(topic, str) or not topic.startswith("/") or len(topic) < 2:
        raise ValueError(f"topic must be an absolute ROS topic name such as {TOPIC!r}, got {topic!r}")
    _rosbags()
    from rosbags.rosbag2 import StoragePlugin, Writer  # optional: the ros extra

    typestore = _typestore()
    message = joint_trajectory_message(motion, effort, stamp=stamp, frame_id=frame_id, typestore=typestore)
    data = typestore.serialize_cdr(message, MESSAGE_TYPE)
    recorded = message.header.stamp.sec * NANOSECONDS + message.header.stamp.nanosec
    with Writer(target, version=VERSION, storage_plugin=StoragePlugin.SQLITE3) as writer:
        connection = writer.add_connection(topic, MESSAGE_TYPE, typestore=typestore)
        writer.write(connection, recorded, data)
    return target
