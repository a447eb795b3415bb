"""The ROS 2 ``trajectory_msgs/msg/JointTrajectory`` message as a dict: its header, its times in (sec,
nanosec) and its points, with optional joint torques (``effort``)."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np
import numpy.typing as npt

from mvreach._checks import as_float_array, real_scalar
from mvreach.core.motion import Motion
from mvreach.export.base import joint_names_of, plain_zeros, require_single

#: Nanoseconds per second.
NANOSECONDS = 1_000_000_000
#: ``builtin_interfaces`` Time and Duration hold ``sec`` as int32: times [s] must lie in [-2**31, 2**31).
_INT32 = 2**31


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
    require_single(motion)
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
