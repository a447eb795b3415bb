"""What every export format shares: the format names, the checks of a motion before it is written (a
:class:`~mvreach.core.motion.Motion`, single, finite), joint names and negative zeros."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mvreach._checks import choice
from mvreach.core.motion import Motion

FORMATS = ("json", "csv", "npz", "trajectory", "rosbag2")
#: The format of each file extension (lower case) that names one; "trajectory" files are .json, and a
#: rosbag2 bag is a folder, named by ``fmt="rosbag2"`` only.
SUFFIX_FORMATS = {".json": "json", ".csv": "csv", ".npz": "npz"}
#: The arrays of a motion that are written, in the order they are checked.
_ARRAYS = ("t", "q", "qd", "qdd", "qddd", "hand", "target", "sigma", "lag")
#: The formats :func:`motion_text` gives as text (NPZ is binary).
TEXT_FORMATS = ("json", "csv", "trajectory")
#: CSV column names of the hand coordinates, planar (x, y) or spatial (x, y, z).
HAND_COLUMNS = ("hand_x", "hand_y", "hand_z")
#: The formats that write a ROS ``JointTrajectory`` (header, effort): the JSON dict and the rosbag2 bag.
TRAJECTORY_FORMATS = ("trajectory", "rosbag2")


def plain_zeros(values: Any) -> Any:
    """``values`` (an array or a number) with every negative zero ``-0.0`` made ``0.0``; other values unchanged.

    Adding ``+0.0`` does it: in IEEE 754 ``-0.0 + 0.0 == +0.0`` and ``x + 0.0 == x`` for every other x.
    """
    return np.asarray(values, dtype=float) + 0.0


def joint_names_of(motion: Motion) -> tuple[str, ...]:
    """The motion's joint names, or ``joint1..jointn`` when it has none."""
    return motion.joint_names or tuple(f"joint{i + 1}" for i in range(motion.n_joints))


def format_for(path: str | Path, fmt: str | None = None) -> str:
    """The format to write ``path`` in: ``fmt`` if given (one of :data:`FORMATS`), else from its extension
    (:data:`SUFFIX_FORMATS`, any case); ``ValueError`` naming both when neither says."""
    if fmt is not None:
        return choice("fmt", fmt, FORMATS)
    suffix = Path(path).suffix.lower()
    if suffix not in SUFFIX_FORMATS:
        raise ValueError(
            f"fmt: cannot tell the format of {str(path)!r} from its extension {suffix or '(none)'}: name the file "
            f"{', '.join(SUFFIX_FORMATS)} or give the format, one of {', '.join(map(repr, FORMATS))}"
        )
    return SUFFIX_FORMATS[suffix]


def non_finite(motion: Motion) -> str | None:
    """Where the motion first holds NaN or inf, e.g. ``"qd[12, 1] = nan (t = 0.012 s)"``, or None if it is finite."""
    for name in _ARRAYS:
        values = getattr(motion, name)
        if values is None:
            continue
        bad = ~np.isfinite(np.asarray(values))
        if bad.any():
            index = tuple(int(i) for i in np.argwhere(bad)[0])
            where = f" (t = {motion.t[index[-2]]:g} s)" if name not in ("target", "sigma", "lag", "t") else ""
            return f"{name}[{', '.join(map(str, index))}] = {np.asarray(values)[index]}{where}"
    return None


def check_finite(motion: Motion) -> None:
    """``ValueError`` if any array of ``motion`` holds NaN or inf (:func:`non_finite` says where)."""
    problem = non_finite(motion)
    if problem is not None:
        raise ValueError(f"motion is not finite, {problem}: refusing to write NaN/inf")


def as_motion(motion: object) -> Motion:
    """``motion`` itself if it is a :class:`Motion`, else a TypeError naming it."""
    if not isinstance(motion, Motion):
        raise TypeError(f"motion must be a mvreach.Motion (as reach() returns), got {type(motion).__name__}")
    return motion


def require_single(motion: Motion) -> None:
    """A TypeError unless ``motion`` is a :class:`Motion`, a ValueError if it is a batch (B, N, n)."""
    as_motion(motion)
    if motion.is_batch:
        raise ValueError("motion must be a single motion (N, n) for this format; export batches as NPZ")


def check_trajectory_options(fmt: str, effort: Any, stamp: Any, frame_id: Any) -> None:
    """Refuse ``effort``, ``stamp`` or ``frame_id`` for a format that has no place for them."""
    if fmt in TRAJECTORY_FORMATS:
        return
    given = {
        "effort": effort is not None,
        "stamp": not (isinstance(stamp, int | float) and stamp == 0),
        "frame_id": not (isinstance(frame_id, str) and frame_id == ""),
    }
    if any(given.values()):
        names = ", ".join(name for name, present in given.items() if present)
        formats = " and ".join(map(repr, TRAJECTORY_FORMATS))
        raise ValueError(f"{names}: only the formats {formats} write a header and torques, not {fmt!r}")
