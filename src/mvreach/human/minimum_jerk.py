"""Minimum-jerk baselines over the same start, end and recorded time as a recorded reach.

* Joint space (:func:`minimum_jerk_joint`): every joint follows ``q0 + (q1 - q0) m(tau)``, with the quintic
  ``m = 10 tau^3 - 15 tau^4 + 6 tau^5`` (:func:`mvreach.core.settle.minimum_jerk`) and ``tau = t / T``, T the
  span of the sample times (Flash & Hogan 1985 applied per joint; equal to
  ``roboticstoolbox.jtraj`` with zero boundary velocities).
* Hand space (:func:`minimum_jerk_hand`): the hand moves on the straight line from ``fk(q0)`` to ``fk(q1)`` with
  the same timing ``m(tau)`` (Flash & Hogan's minimum-jerk hand trajectory). Its joint angles come from
  resolved-rate inverse kinematics along that line, started at ``q0``: at each sample
  ``dq = J^+ (x_next - fk(q)) + (I - J^+ J)(q_ref_next - q)``, with J the 3 x 7 position Jacobian, ``J^+`` its
  damped pseudo-inverse and ``q_ref`` the joint-space minimum-jerk posture. The first term tracks the line
  (closed loop, so errors do not accumulate); the second uses the four redundant degrees of freedom to stay
  as close as the line allows to the joint-space minimum-jerk posture, so the arm ends at (or very near) the
  recorded end posture ``q1`` instead of wherever minimum-norm IK would drift. Its joint metrics therefore
  measure the joint motion that a straight minimum-jerk hand path forces on the arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array, as_vector, count, increasing_times, positive_scalar
from mvreach.core.settle import minimum_jerk

__all__ = ["MinimumJerkMotion", "minimum_jerk_fraction", "minimum_jerk_hand", "minimum_jerk_joint"]


def minimum_jerk_fraction(tau: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Fraction of the way ``m``, and ``dm/dtau``, ``d2m/dtau2`` of the minimum-jerk profile at ``tau`` in [0, 1].

    Parameters
    ----------
    tau : array_like, shape (N,)
        Normalised time ``t / T``; values outside [0, 1] are clipped (the motion rests before and after).
    """
    fraction, slope, curvature, _ = minimum_jerk(np.clip(as_float_array("tau", tau), 0.0, 1.0))
    return fraction, slope, curvature


@dataclass(frozen=True)
class MinimumJerkMotion:
    """A minimum-jerk motion sampled at ``t``.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Times [s] from the start.
    q : ndarray, shape (N, n)
        Joint angles [rad].
    hand : ndarray, shape (N, 3) or None
        Hand positions [m] (the straight line for :func:`minimum_jerk_hand`; None for the joint-space motion
        until an arm's FK is applied).
    tracking_error : float
        Largest distance [m] between ``fk(q)`` and the straight line (0 for the joint-space motion).
    """

    t: FloatArray
    q: FloatArray
    hand: FloatArray | None
    tracking_error: float


def _times(t: ArrayLike) -> tuple[FloatArray, float]:
    times = increasing_times("t", t)
    return times - times[0], float(times[-1] - times[0])


def minimum_jerk_joint(q_start: ArrayLike, q_goal: ArrayLike, t: ArrayLike) -> MinimumJerkMotion:
    """Joint-space minimum jerk from ``q_start`` to ``q_goal`` (n,) [rad] over the span of ``t`` (N,) [s].

    Examples
    --------
    >>> motion = minimum_jerk_joint([0.0, 1.0], [1.0, 0.0], [0.0, 0.5, 1.0])
    >>> motion.q.tolist()
    [[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]]
    """
    start = as_vector("q_start", q_start)
    goal = as_vector("q_goal", q_goal, start.shape[0])
    times, span = _times(t)
    fraction, _, _ = minimum_jerk_fraction(times / span)
    return MinimumJerkMotion(times, start + np.outer(fraction, goal - start), None, 0.0)


def minimum_jerk_hand(
    arm: object, q_start: ArrayLike, q_goal: ArrayLike, t: ArrayLike, damping: float = 1e-3, substeps: int = 4
) -> MinimumJerkMotion:
    """Straight-line minimum-jerk hand motion from ``fk(q_start)`` to ``fk(q_goal)``, with its joint angles.

    Parameters
    ----------
    arm : Arm
        Provides ``fk(q) -> (3,)`` [m] and ``jacobian(q) -> (3, n)`` [m/rad].
    q_start, q_goal : array_like, shape (n,)
        Start and end postures [rad]; the hand path joins their hand positions.
    t : array_like, shape (N,)
        Sample times [s]; the motion spans ``t[-1] - t[0]``.
    damping : float
        Damping [m] of the pseudo-inverse ``J^T (J J^T + damping^2 I)^-1`` (keeps steps bounded near
        singular postures such as the straight arm).
    substeps : int
        Resolved-rate steps per sample interval.

    Returns
    -------
    MinimumJerkMotion
        ``hand`` is the exact straight line; ``q`` its inverse kinematics (see the module docstring).
    """
    fk, jacobian = getattr(arm, "fk", None), getattr(arm, "jacobian", None)
    if fk is None or jacobian is None:
        raise TypeError(f"arm must provide fk and jacobian, got {type(arm).__name__}")
    start = as_vector("q_start", q_start)
    goal = as_vector("q_goal", q_goal, start.shape[0])
    times, span = _times(t)
    lam = positive_scalar("damping", damping)
    steps = count("substeps", substeps, minimum=1)
    x0, x1 = np.asarray(fk(start)), np.asarray(fk(goal))
    fine = np.linspace(0.0, 1.0, steps * (times.shape[0] - 1) + 1)
    fine = np.interp(fine, np.linspace(0.0, 1.0, times.shape[0]), times / span)  # follow uneven t
    fraction, _, _ = minimum_jerk_fraction(fine)
    line = x0 + np.outer(fraction, x1 - x0)
    reference = start + np.outer(fraction, goal - start)
    q = np.empty((fine.shape[0], start.shape[0]))
    q[0] = start
    identity = np.eye(start.shape[0])
    for k in range(1, fine.shape[0]):
        jac = np.asarray(jacobian(q[k - 1]))
        pinv = jac.T @ np.linalg.inv(jac @ jac.T + lam**2 * np.eye(jac.shape[0]))
        error = line[k] - np.asarray(fk(q[k - 1]))
        q[k] = q[k - 1] + pinv @ error + (identity - pinv @ jac) @ (reference[k] - q[k - 1])
    q = q[::steps]
    hand = line[::steps]
    tracking = float(np.max(np.linalg.norm(np.asarray(fk(q)) - hand, axis=-1)))
    return MinimumJerkMotion(times, q, hand, tracking)
