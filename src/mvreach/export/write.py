"""Writing a motion to a file in any format (:func:`write_motion`): the text formats, NPZ and the rosbag2 bag
(:mod:`mvreach.export.rosbag`, the ``ros`` extra)."""

from __future__ import annotations

import io
import os
import stat
from pathlib import Path
from typing import IO, Any

import numpy as np

from mvreach._checks import file_path
from mvreach.core.motion import Motion
from mvreach.export.base import as_motion, check_finite, check_trajectory_options, format_for, joint_names_of
from mvreach.export.rosbag import write_rosbag
from mvreach.export.text import motion_text


def _is_regular(handle: IO[bytes]) -> bool:
    """True if ``handle`` is open on a regular file, whose positions :mod:`zipfile` may seek back to."""
    return stat.S_ISREG(os.fstat(handle.fileno()).st_mode)


class _ForwardOnly(io.RawIOBase):
    """A file that can only be written forwards: :mod:`zipfile` then streams each member with a data descriptor
    and never seeks or asks the position (``tell`` and ``seek`` raise :class:`io.UnsupportedOperation`).

    A character device such as ``/dev/null`` claims to seek but always reports position 0, and a zip archive
    written to it the usual way computes a negative central-directory size (``struct.error``); a FIFO or pipe
    cannot seek at all.
    """

    def __init__(self, handle: IO[bytes]) -> None:
        super().__init__()
        self._handle = handle

    def writable(self) -> bool:
        """True."""
        return True

    def write(self, data: Any) -> int:
        """Write ``data`` (bytes-like) to the underlying file; return the number of bytes written."""
        return self._handle.write(data)

    def flush(self) -> None:
        """Flush the underlying file."""
        self._handle.flush()


def write_motion(
    motion: Motion,
    path: str | Path,
    fmt: str | None = None,
    *,
    effort: Any = None,
    stamp: float = 0.0,
    frame_id: str = "",
) -> Path:
    """Write ``motion`` to ``path`` as JSON, CSV, NPZ, ``"trajectory"`` (a ROS JointTrajectory-shaped JSON,
    :func:`to_joint_trajectory`) or ``"rosbag2"`` (a bag folder holding that message,
    :func:`mvreach.rosbag.write_rosbag`; needs the ``ros`` extra); ``fmt`` defaults to the file extension
    (:func:`format_for`; a bag is a folder and needs ``fmt="rosbag2"``).

    The file written is ``path`` itself in every format (no extension is added, also not for NPZ); a rosbag2
    bag is the new folder ``path``, which must not exist yet. A motion holding NaN or inf raises
    ``ValueError`` (:func:`check_finite`) and nothing is written.

    ``effort`` (N, n) joint torques [N m], ``stamp`` [s] and ``frame_id`` fill the trajectory's points'
    ``effort`` and its header (:func:`to_joint_trajectory`); the other formats refuse them.

    Returns the path written.
    """
    target = file_path("path", path)
    fmt = format_for(target, fmt)
    check_finite(as_motion(motion))
    check_trajectory_options(fmt, effort, stamp, frame_id)
    if fmt == "rosbag2":
        return write_rosbag(motion, target, effort, stamp=stamp, frame_id=frame_id)
    if fmt == "npz":
        arrays = {"t": motion.t, "q": motion.q, "qd": motion.qd, "qdd": motion.qdd, "qddd": motion.qddd}
        arrays.update(
            target=motion.target,
            sigma=motion.sigma,
            lag=motion.lag,
            time_scale=np.asarray(motion.time_scale, dtype=np.float64),
        )
        if motion.hand is not None:
            arrays["hand"] = motion.hand
        arrays["joint_names"] = np.array(joint_names_of(motion))
        with target.open("wb") as handle:  # a file object: numpy appends no ".npz" to the name
            np.savez(handle if _is_regular(handle) else _ForwardOnly(handle), **arrays)  # type: ignore[arg-type]
    else:
        text = motion_text(motion, fmt, effort=effort, stamp=stamp, frame_id=frame_id)
        with target.open("w", newline="") as handle:
            handle.write(text)
    return target
