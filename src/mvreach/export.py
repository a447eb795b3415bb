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

import csv
import io
import json
import os
import stat
from fractions import Fraction
from pathlib import Path
from typing import IO, Any

import numpy as np
import numpy.typing as npt

from mvreach._checks import as_float_array, choice, file_path, real_scalar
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
#: Nanoseconds per second.
NANOSECONDS = 1_000_000_000
#: ``builtin_interfaces`` Time and Duration hold ``sec`` as int32: times [s] must lie in [-2**31, 2**31).
_INT32 = 2**31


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


def _motion(motion: object) -> Motion:
    """``motion`` itself if it is a :class:`Motion`, else a TypeError naming it."""
    if not isinstance(motion, Motion):
        raise TypeError(f"motion must be a mvreach.Motion (as reach() returns), got {type(motion).__name__}")
    return motion


def _single(motion: Motion) -> None:
    _motion(motion)
    if motion.is_batch:
        raise ValueError("motion must be a single motion (N, n) for this format; export batches as NPZ")


def to_dict(motion: Motion) -> dict[str, Any]:
    """Plain-dict form (lists of floats, no negative zeros) of a single motion, as written to JSON (jerk
    ``qddd`` included; ``hand`` when the motion has a hand path)."""
    _single(motion)
    data: dict[str, Any] = {
        "joint_names": list(joint_names_of(motion)),
        "duration": float(plain_zeros(motion.duration)),
        "settle": float(plain_zeros(motion.settle)),
    }
    for name in ("sigma", "target", "t", "q", "qd", "qdd", "qddd", "lag"):
        data[name] = plain_zeros(getattr(motion, name)).tolist()
    if motion.hand is not None:
        data["hand"] = plain_zeros(motion.hand).tolist()
    return data


def sec_nanosec(times: Any) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Times [s] as ROS ``builtin_interfaces`` (``sec``, ``nanosec``): the nearest whole nanosecond, carried.

    ``sec * 10**9 + nanosec`` is the exact value of each float ``t`` rounded to the nearest nanosecond (half
    to even), with ``0 <= nanosec < 10**9`` always: a fraction that rounds up to a whole second is carried
    into ``sec`` (0.9999999999 s is 1 s 0 ns, not 0 s 1000000000 ns). For ``t >= 0`` the fraction
    ``t - floor(t)`` is exact in floating point and its product with 1e9 errs by under 1.2e-7 ns, so the
    products within 1e-6 ns of a half nanosecond are rounded again, in exact rational arithmetic.

    Parameters
    ----------
    times : array_like of float, shape (...)
        Times [s], finite, in [-2**31, 2**31) (``sec`` is an int32).

    Returns
    -------
    sec, nanosec : ndarray of int64, shape (...)
        Whole seconds (floor) and nanoseconds in [0, 10**9).

    Examples
    --------
    >>> sec_nanosec([0.0, 0.25, 0.9999999999, 1.1])
    (array([0, 0, 1, 1]), array([        0, 250000000,         0, 100000000]))
    """
    t = as_float_array("times", times)
    if t.size and not (-_INT32 <= t.min() and t.max() < _INT32):
        raise ValueError(f"times must lie in [-2**31, 2**31) s (sec is an int32), got {t.min():g} .. {t.max():g}")
    flat = t.reshape(-1)
    whole = np.floor(flat)
    product = (flat - whole) * 1e9  # t - floor(t) is exact; the product errs by < 1.2e-7 ns
    nanosec = np.rint(product)
    for i in np.flatnonzero(np.abs(product - np.trunc(product) - 0.5) < 1e-6):  # near-ties, decided exactly
        nanosec[i] = round((Fraction(float(flat[i])) - int(whole[i])) * NANOSECONDS)
    carry = nanosec >= NANOSECONDS
    sec = (whole + carry).astype(np.int64).reshape(t.shape)
    return sec, (nanosec - carry * NANOSECONDS).astype(np.int64).reshape(t.shape)


def times_from_start(motion: Motion) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """``time_from_start`` (sec, nanosec) of every sample of ``motion`` (:func:`sec_nanosec`), strictly increasing.

    ROS controllers reject a trajectory whose points do not advance in time, so two samples within the same
    nanosecond (a rate above 1e9 Hz, or a hand-made ``Motion.t``) raise ``ValueError`` naming them.
    """
    secs, nanosecs = sec_nanosec(motion.t)
    steps = np.diff(secs * NANOSECONDS + nanosecs)
    if steps.size and not np.all(steps > 0):
        k = int(np.argmin(steps > 0))
        raise ValueError(
            f"motion.t has samples at {float(motion.t[k])!r} s and {float(motion.t[k + 1])!r} s, which round to "
            f"{'the same' if steps[k] == 0 else 'a decreasing'} time_from_start in nanoseconds; ROS controllers "
            "reject such a trajectory: sample at a rate of at most 1e9 Hz"
        )
    return secs, nanosecs


def header_of(stamp: float = 0.0, frame_id: str = "") -> dict[str, Any]:
    """A ``std_msgs/msg/Header`` dict: ``{"stamp": {"sec", "nanosec"}, "frame_id"}``.

    Parameters
    ----------
    stamp : float, optional
        Header time [s] since the epoch, >= 0 [default 0]. ROS controllers (``joint_trajectory_controller``)
        start a trajectory stamped 0 on arrival. A float holds today's epoch times to about 0.24 us.
    frame_id : str, optional
        Frame of the header [default "": joint trajectories need none].
    """
    value = real_scalar("stamp", stamp)
    if value < 0.0:
        raise ValueError(f"stamp must be >= 0 s (a time since the epoch), got {value:g}")
    if not isinstance(frame_id, str):
        raise TypeError(f"frame_id must be a str, got {type(frame_id).__name__}")
    sec, nanosec = sec_nanosec(value)
    return {"stamp": {"sec": int(sec), "nanosec": int(nanosec)}, "frame_id": frame_id}


def effort_of(motion: Motion, effort: Any) -> npt.NDArray[np.float64] | None:
    """``effort`` checked as joint torques [N m] of shape ``motion.q.shape`` (N, n), finite; None stays None."""
    if effort is None:
        return None
    values = as_float_array("effort", effort)
    if values.shape != motion.q.shape:
        raise ValueError(
            f"effort must have the shape of motion.q {motion.q.shape} (one torque per sample and joint), got "
            f"shape {values.shape}"
        )
    return values


def to_joint_trajectory(
    motion: Motion, effort: Any = None, *, stamp: float = 0.0, frame_id: str = ""
) -> dict[str, Any]:
    """A dict with the fields of ROS 2 ``trajectory_msgs/msg/JointTrajectory``, in the message's order.

    Parameters
    ----------
    motion : Motion
        A single motion (N, n).
    effort : array_like, shape (N, n), optional
        Joint torques [N m] at the motion's samples, e.g. ``mvreach.sim.track(motion, arm).torque``; without
        it every point's ``effort`` is an empty list (the message's "not given").
    stamp, frame_id
        The header (:func:`header_of`): time [s] since the epoch [0: start on arrival] and frame [""].

    Returns
    -------
    dict
        ``header`` {``stamp`` {``sec``, ``nanosec``}, ``frame_id``}, ``joint_names`` and ``points``: one per
        sample with ``positions`` [rad], ``velocities`` [rad/s], ``accelerations`` [rad/s^2], ``effort``
        [N m] and ``time_from_start`` {``sec``, ``nanosec``} (:func:`times_from_start`: strictly increasing).
        Lists of floats, no negative zeros.
    """
    _single(motion)
    torques = effort_of(motion, effort)
    header = header_of(stamp, frame_id)
    secs, nanosecs = times_from_start(motion)
    columns = [plain_zeros(values).tolist() for values in (motion.q, motion.qd, motion.qdd)]
    efforts = plain_zeros(torques).tolist() if torques is not None else [[] for _ in range(motion.t.shape[0])]
    points = [
        {
            "positions": positions,
            "velocities": velocities,
            "accelerations": accelerations,
            "effort": torque,
            "time_from_start": {"sec": sec, "nanosec": nanosec},
        }
        for positions, velocities, accelerations, torque, sec, nanosec in zip(
            *columns, efforts, secs.tolist(), nanosecs.tolist(), strict=True
        )
    ]
    return {"header": header, "joint_names": list(joint_names_of(motion)), "points": points}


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
    _single(motion)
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
    check_finite(_motion(motion))
    _trajectory_options(fmt, effort, stamp, frame_id)
    if fmt == "csv":
        return to_csv(motion)
    if fmt == "trajectory":
        data = to_joint_trajectory(motion, effort, stamp=stamp, frame_id=frame_id)
    else:
        data = to_dict(motion)
    return json.dumps(data, allow_nan=False)


def _trajectory_options(fmt: str, effort: Any, stamp: Any, frame_id: Any) -> None:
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
    check_finite(_motion(motion))
    _trajectory_options(fmt, effort, stamp, frame_id)
    if fmt == "rosbag2":
        from mvreach.rosbag import write_rosbag

        return write_rosbag(motion, target, effort, stamp=stamp, frame_id=frame_id)
    if fmt == "npz":
        arrays = {"t": motion.t, "q": motion.q, "qd": motion.qd, "qdd": motion.qdd, "qddd": motion.qddd}
        arrays.update(target=motion.target, sigma=motion.sigma, lag=motion.lag)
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
