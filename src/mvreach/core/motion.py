"""The result of every planner: :class:`Motion`, a sampled motion of the law (one, or a batch)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array
from mvreach.core import adapters

if TYPE_CHECKING:
    from matplotlib.figure import Figure


class DeferredHand:
    """A hand path not computed yet: the forward kinematics ``fk`` of the joint path ``q`` (..., N, n), run when
    :attr:`Motion.hand` is first read (:class:`_HandPath`)."""

    __slots__ = ("fk", "q")

    def __init__(self, fk: Callable[[FloatArray], Any], q: FloatArray) -> None:
        self.fk, self.q = fk, q

    def compute(self) -> FloatArray:
        """The hand path, shape (..., N, d) [m]."""
        return np.asarray(self.fk(self.q))

    def first(self) -> DeferredHand:
        """The hand path of the first motion of a batch, still deferred."""
        return DeferredHand(self.fk, self.q[0])


class _HandPath:
    """The data descriptor behind :attr:`Motion.hand`: the value is kept in the instance's ``_hand`` entry, and a
    :class:`DeferredHand` there is computed at the first read and replaced by its result, so that planning pays
    no forward kinematics for a hand path nobody reads. Reading, ``==``, ``repr``, ``dataclasses.replace`` and
    pickling see the computed path (:meth:`Motion.__getstate__`)."""

    def __get__(self, motion: Motion | None, owner: type | None = None) -> FloatArray | None:
        if motion is None:  # the class attribute: the field's default
            return None
        value = motion.__dict__.get("_hand")
        if isinstance(value, DeferredHand):
            value = value.compute()
            motion.__dict__["_hand"] = value
        return value

    def __set__(self, motion: Motion, value: FloatArray | DeferredHand | None) -> None:
        motion.__dict__["_hand"] = value


@dataclass(frozen=True)
class Motion:
    """A sampled motion. Time-major; a batch of B motions has a leading batch axis.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times [s]: ``k / rate`` up to the end, whose exact time ``duration + settle`` is the last; the
        last interval is 0.5 to 1.5 sample periods long (:func:`mvreach.core.sampling.sample_times`). Read-only
        for single motions, which share it with the other motions of their timing (``t + offset`` shifts a copy).
    q, qd, qdd, qddd : ndarray, shape (N, n) or (B, N, n)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2] and jerks [rad/s^3]. With
        ``lag > 0`` the acceleration starts at 0 and is continuous everywhere, and the jerk is finite. With
        ``lag = 0`` (the paper's law) the acceleration steps from 0 to ``qdd[0]`` at t = 0 (an impulse of
        jerk that ``qddd`` does not hold: ``qddd[0]`` is the right-sided jerk).
    target : ndarray, shape (n,) or (B, n)
        The law's target qbar [rad], placed by the ``aim`` rule: beyond the goal for exact landing
        (``aim="goal"``), the goal itself with ``aim="paper"``.
    sigma : ndarray, shape (n,) or (B, n)
        Variance scale factors used.
    duration : float
        Movement time t_f [s] of the optimal law; the settling phase follows it.
    settle : float
        Settling time T_s [s].
    lag : ndarray, shape (n,) or (B, n)
        Lag [s] of the smooth-onset law (0: the paper's law).
    weights : ndarray, shape (2n,) / (3n,), or (B, 2n) / (B, 3n)
        ``diag(D)`` used (with a lag: position, velocity and acceleration weights).
    hand : ndarray, shape (N, d) or (B, N, d), or None
        Hand positions [m] (d = 2 planar, 3 spatial) when an arm was given: the arm's forward kinematics of
        ``q``, computed when first read (a planner passes a :class:`DeferredHand`), so a motion whose hand path
        is never read costs none.
    joint_names : tuple of str, or None
        The arm's joint names when an arm was given.
    time_scale : float
        The scale k > 0 of time when the motion is a shape stretched in time to meet velocity / acceleration /
        jerk limits (``reach(duration=None, max_...=...)``, :mod:`mvreach.planning.time_scaling`): it is the
        motion planned at the shape duration ``duration / k`` with the same arguments, in time stretched by k,
        ``q(t) = q_ref(t / k)``; ``sigma``, ``lag``, ``weights``, ``duration`` and ``settle`` above are the
        scaled ones actually used. 1.0 for every other motion.
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    qddd: FloatArray
    target: FloatArray
    sigma: FloatArray
    duration: float
    settle: float
    lag: FloatArray
    weights: FloatArray
    hand: FloatArray | None = _HandPath()  # type: ignore[assignment]  # a descriptor-typed field, default None
    joint_names: tuple[str, ...] | None = None
    time_scale: float = 1.0

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return int(self.q.shape[-1])

    @property
    def is_batch(self) -> bool:
        """True when the motion holds a batch (B, N, n)."""
        return self.q.ndim == 3

    def __getstate__(self) -> dict[str, Any]:
        """The instance's entries with the hand path computed (a deferred one holds the arm's FK)."""
        state = dict(self.__dict__)
        state["_hand"] = self.hand
        return state

    def first(self) -> Motion:
        """The first motion of a batch as a single motion (N, n)."""
        if not self.is_batch:
            raise ValueError("first() takes a batch (B, N, n); this motion is a single one")
        kept = self.__dict__.get("_hand")
        hand = kept.first() if isinstance(kept, DeferredHand) else None if kept is None else kept[0]
        return motion_of(
            self.t, self.q[0], self.qd[0], self.qdd[0], self.qddd[0], self.target[0], self.sigma[0], self.duration,
            self.settle, self.lag[0], self.weights[0], hand, self.joint_names, self.time_scale,
        )  # fmt: skip

    def at(self, t: ArrayLike) -> MotionState:
        """The motion's state at any time(s) ``t`` [s], between the samples too.

        At a sample time the sampled values are returned as they are (exact). Between two samples the state is the
        quintic Hermite interpolant through the exact q, qd and qdd at both ends. During the movement its error is
        of sixth order in the sample period; in the settling phase, whose velocity ends like ``(1 - x)^c`` with a
        non-integer order c >= 2 when the joint brakes hard (:mod:`mvreach.core.settle`), the order drops near
        the end. Measured on a 0.8 s two-link reach against an 8 kHz plan (tests): at 40 Hz the position error is
        4.6e-11 rad during the movement; at 100 Hz it is below the plans' own integration error (2e-11 rad) during
        the movement and 5.7e-10 rad in the settling phase. Before 0 the arm is at rest at the start, after the end
        at rest at the goal.

        Parameters
        ----------
        t : float or array_like, shape (M,)
            Times [s], finite, in any order.

        Returns
        -------
        MotionState
            ``q``, ``qd``, ``qdd`` of shape (n,) for a scalar ``t`` and (M, n) for an array, with a leading batch
            axis (B, ...) for a batch.

        Examples
        --------
        >>> import mvreach as mr
        >>> motion = mr.reach([0.0, 1.0], [0.5, 1.4], duration=0.8, sigma=0.2, rate=100.0)
        >>> state = motion.at(0.4)
        >>> state.q.shape, bool(abs(motion.at(motion.t[40]).q - motion.q[40]).max() == 0.0)
        ((2,), True)
        """
        times = as_float_array("t", t)
        if times.ndim > 1:
            raise ValueError(f"t must be a time or a 1-d array of times, got shape {times.shape}")
        flat = np.atleast_1d(times)
        q, qd, qdd = hermite_states(self.t, self.q, self.qd, self.qdd, flat)
        if times.ndim == 0:
            q, qd, qdd = q[..., 0, :], qd[..., 0, :], qdd[..., 0, :]
        return MotionState(times if times.ndim else times[()], q, qd, qdd)

    def plot(self, title: str | None = None) -> Figure:
        """Hand path (a 3-D axis for spatial arms), hand speed and joint angles: see
        :func:`mvreach.plotting.motion.plot_motion` (needs the ``plot`` extra, matplotlib).

        The plotting layer provides it (:mod:`mvreach.core.adapters`, registered by ``import mvreach``); without
        matplotlib it raises an ImportError (``MissingExtraError``) that names the extra."""
        if adapters.plot_motion is None:
            raise RuntimeError(
                "Motion.plot has no plotting adapter registered (mvreach/__init__.py registers "
                "mvreach.plotting.motion.plot_motion at import); call mvreach.plotting.motion.plot_motion(motion)"
            )
        figure: Figure = adapters.plot_motion(self, title=title)
        return figure


def motion_of(*values: Any) -> Motion:
    """``Motion(*values)``, the fields in their order (the first 13, or all 14 with ``time_scale``), for the
    sampler's own checked arrays: the same value without the frozen ``__init__``'s one ``object.__setattr__`` per
    field (2 us of a 50 us replan)."""
    if len(values) not in (len(_MOTION_FIELDS) - 1, len(_MOTION_FIELDS)):
        raise TypeError(f"motion_of takes {len(_MOTION_FIELDS) - 1} or {len(_MOTION_FIELDS)} values, got {len(values)}")
    motion = object.__new__(Motion)
    motion.__dict__["time_scale"] = 1.0
    motion.__dict__.update(zip(_MOTION_FIELDS, values, strict=False))
    motion.__dict__["_hand"] = motion.__dict__.pop("hand")  # where the descriptor of hand keeps it
    return motion


def with_position_range(motion: Motion, q_range: FloatArray) -> Motion:
    """``motion`` (the sampler's own, just made) with the smallest and largest position of each joint over it,
    ``q_range`` (n, 2) or (B, n, 2) in q's dtype, which the sampler found while it wrote q; returns ``motion``.
    :func:`recorded_position_range` gives it back while ``motion.q`` is the array it was recorded for."""
    motion.__dict__["_position_range"] = (motion.q, q_range)
    return motion


def recorded_position_range(motion: Motion) -> FloatArray | None:
    """The range of :func:`with_position_range`, or None when ``motion`` has none or its ``q`` is no longer the
    array the range was recorded for (a copy that changed q: ask q itself then)."""
    recorded = motion.__dict__.get("_position_range")
    if recorded is None or recorded[0] is not motion.q:
        return None
    q_range: FloatArray = recorded[1]
    return q_range


def with_hand(motion: Motion, hand: FloatArray | DeferredHand | None) -> Motion:
    """``dataclasses.replace(motion, hand=hand)`` without the frozen ``__init__`` (a copy of its entries: 1 us
    instead of 10-20), for planners attaching a hand path to a motion they made."""
    copy = object.__new__(Motion)
    copy.__dict__.update(motion.__dict__)
    copy.__dict__["_hand"] = hand
    return copy


@dataclass(frozen=True)
class MotionState:
    """The state of a motion at given times (:meth:`Motion.at`).

    Attributes
    ----------
    t : float or ndarray, shape (M,)
        Times [s].
    q, qd, qdd : ndarray, shape (n,) / (M, n), or (B, n) / (B, M, n) for a batch
        Joint positions [rad], velocities [rad/s] and accelerations [rad/s^2].
    """

    t: Any
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


def hermite_states(
    times: FloatArray, q: FloatArray, qd: FloatArray, qdd: FloatArray, at: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Quintic Hermite interpolation of sampled (q, qd, qdd) at the times ``at`` (see :meth:`Motion.at`).

    Parameters
    ----------
    times : ndarray, shape (N,)
        Increasing sample times [s].
    q, qd, qdd : ndarray, shape (..., N, n)
        Positions, velocities and accelerations at ``times``.
    at : ndarray, shape (M,)
        Query times [s]; before ``times[0]`` the first sample at rest, after ``times[-1]`` the last one at rest.

    Returns
    -------
    q, qd, qdd : ndarray, shape (..., M, n)
    """
    index = np.clip(np.searchsorted(times, at, side="right") - 1, 0, max(times.shape[0] - 2, 0))
    if times.shape[0] == 1:
        shape = (*q.shape[:-2], at.shape[0], q.shape[-1])
        return np.broadcast_to(q, shape).copy(), np.zeros(shape), np.zeros(shape)
    h = (times[index + 1] - times[index])[:, None]
    s = ((np.clip(at, times[0], times[-1]) - times[index]) / (times[index + 1] - times[index]))[:, None]
    p0, v0, a0 = q[..., index, :], h * qd[..., index, :], h * h * qdd[..., index, :]
    p1, v1, a1 = q[..., index + 1, :], h * qd[..., index + 1, :], h * h * qdd[..., index + 1, :]
    # p(s) = p0 + v0 s + a0 s^2 / 2 + c3 s^3 + c4 s^4 + c5 s^5, matching p1, v1, a1 at s = 1
    gap_p, gap_v, gap_a = p1 - p0 - v0 - 0.5 * a0, v1 - v0 - a0, a1 - a0
    c3 = 10.0 * gap_p - 4.0 * gap_v + 0.5 * gap_a
    c4 = -15.0 * gap_p + 7.0 * gap_v - gap_a
    c5 = 6.0 * gap_p - 3.0 * gap_v + 0.5 * gap_a
    position = p0 + s * (v0 + s * (0.5 * a0 + s * (c3 + s * (c4 + s * c5))))
    velocity = (v0 + s * (a0 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)))) / h
    acceleration = (a0 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5))) / (h * h)
    # at a sample time, the sample itself (the polynomial reproduces it only to rounding)
    on_left, on_right = (at == times[index])[:, None], (at == times[index + 1])[:, None]
    states = []
    for value, sampled in ((position, q), (velocity, qd), (acceleration, qdd)):
        value = np.where(on_left, sampled[..., index, :], value)
        states.append(np.where(on_right, sampled[..., index + 1, :], value))
    outside = ((at < times[0]) | (at > times[-1]))[:, None]
    return states[0], np.where(outside, 0.0, states[1]), np.where(outside, 0.0, states[2])


_MOTION_FIELDS: tuple[str, ...] = tuple(field.name for field in fields(Motion))
