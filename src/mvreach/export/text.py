"""A single motion as text: JSON (:func:`to_dict`), CSV (:func:`to_csv`) or the JointTrajectory JSON
(:func:`mvreach.export.trajectory.to_joint_trajectory`), negative zeros written as ``0.0``."""

from __future__ import annotations

import csv
import io
import json
from typing import Any

import numpy as np

from mvreach._checks import choice
from mvreach.core.motion import Motion
from mvreach.export.base import (
    HAND_COLUMNS,
    TEXT_FORMATS,
    as_motion,
    check_finite,
    check_trajectory_options,
    joint_names_of,
    plain_zeros,
    require_single,
)
from mvreach.export.trajectory import to_joint_trajectory


def to_dict(motion: Motion) -> dict[str, Any]:
    """Plain-dict form (lists of floats, no negative zeros) of a single motion, as written to JSON (jerk
    ``qddd`` included; ``hand`` when the motion has a hand path; ``time_scale``: the stretch of a motion kept
    within limits, 1 otherwise)."""
    require_single(motion)
    data: dict[str, Any] = {
        "joint_names": list(joint_names_of(motion)),
        "duration": float(plain_zeros(motion.duration)),
        "settle": float(plain_zeros(motion.settle)),
        "time_scale": float(motion.time_scale),
    }
    for name in ("sigma", "target", "t", "q", "qd", "qdd", "qddd", "lag"):
        data[name] = plain_zeros(getattr(motion, name)).tolist()
    if motion.hand is not None:
        data["hand"] = plain_zeros(motion.hand).tolist()
    return data


def csv_header(motion: Motion) -> list[str]:
    """Columns ``t, q_<joint>..., qd_<joint>..., qdd_<joint>...``, then ``hand_x, hand_y[, hand_z]`` [m] when
    the motion has a hand path."""
    names = joint_names_of(motion)
    header = ["t"] + [f"{prefix}_{name}" for prefix in ("q", "qd", "qdd") for name in names]
    if motion.hand is not None:
        header += list(HAND_COLUMNS[: motion.hand.shape[-1]])
    return header


def to_csv(motion: Motion) -> str:
    """The CSV text of a single motion: :func:`csv_header`, then one row per sample (no negative zeros)."""
    require_single(motion)
    columns = [motion.t, motion.q, motion.qd, motion.qdd]
    if motion.hand is not None:
        columns.append(motion.hand)
    buffer = io.StringIO(newline="")
    writer = csv.writer(buffer)
    writer.writerow(csv_header(motion))
    writer.writerows(plain_zeros(np.column_stack(columns)).tolist())
    return buffer.getvalue()


def motion_text(motion: Motion, fmt: str, *, effort: Any = None, stamp: float = 0.0, frame_id: str = "") -> str:
    """A single motion as text in ``fmt``, one of :data:`TEXT_FORMATS`: JSON (:func:`to_dict`), CSV
    (:func:`to_csv`) or a ROS JointTrajectory-shaped JSON (:func:`to_joint_trajectory`, which alone takes
    ``effort``, ``stamp`` and ``frame_id``).

    A motion holding NaN or inf raises ``ValueError`` (:func:`check_finite`).
    """
    choice("fmt", fmt, TEXT_FORMATS)
    check_finite(as_motion(motion))
    check_trajectory_options(fmt, effort, stamp, frame_id)
    if fmt == "csv":
        return to_csv(motion)
    if fmt == "trajectory":
        data = to_joint_trajectory(motion, effort, stamp=stamp, frame_id=frame_id)
    else:
        data = to_dict(motion)
    return json.dumps(data, allow_nan=False)
