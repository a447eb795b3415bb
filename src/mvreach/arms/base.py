"""The checks every arm applies to its inputs; :class:`Arm` (the contract) lives in :mod:`mvreach.arms.protocols`
and is re-exported here, its import path of old."""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array, has_attributes
from mvreach.arms.protocols import Arm

__all__ = ["Arm", "check_joint_limits", "check_joint_positions", "check_within_limits", "float_limits"]


def check_joint_positions(arm: Arm, name: str, q: ArrayLike) -> FloatArray:
    """``q`` as a finite float array whose last axis has ``arm.n_joints`` entries.

    ``TypeError`` naming ``arm`` if it has no ``n_joints`` or ``limits`` (it is no :class:`Arm`).
    """
    has_attributes("arm", arm, ("n_joints", "limits"), "an Arm")
    array = as_float_array(name, q)
    if array.ndim == 0 or array.shape[-1] != arm.n_joints:
        raise ValueError(
            f"{name} must have shape (..., {arm.n_joints}) for this {arm.n_joints}-joint arm, got shape {array.shape}"
        )
    return array


def check_joint_limits(limits: ArrayLike, n_joints: int) -> FloatArray:
    """Joint limits [rad] of shape (n, 2), rows (lower, upper) with lower < upper; ``-inf``/``inf`` for none.

    Refuses NaN, non-numbers (``TypeError``), other shapes and rows with lower >= upper (``ValueError``), each
    naming ``limits``. Returns a copy, so the arm does not share the caller's array.
    """
    array = as_float_array("limits", limits, allow_inf=True)
    if array.shape != (n_joints, 2):
        raise ValueError(
            f"limits must have shape ({n_joints}, 2) [rad], one (lower, upper) row per joint, got shape {array.shape}"
        )
    crossed = array[:, 0] >= array[:, 1]
    if crossed.any():
        joint = int(np.argmax(crossed))
        raise ValueError(
            f"limits must have lower < upper in every row [rad], got limits[{joint}] = {array[joint].tolist()}"
        )
    return np.array(array)


def float_limits(arm: Arm) -> FloatArray:
    """``arm.limits`` (n, 2) as float64 (the array itself when it is one), for the compiled checks."""
    return np.asarray(arm.limits, dtype=np.float64)


@nb.njit(cache=True, nogil=True)
def _first_outside(q, limits, tolerance):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The first joint j with a row of ``q`` (rows, n) below ``limits[j, 0] - tolerance`` or above ``limits[j, 1] +
    tolerance``, or -1 (NaN is outside nothing)."""
    worst = q.shape[1]
    for i in range(q.shape[0]):
        for j in range(min(worst, q.shape[1])):
            if q[i, j] < limits[j, 0] - tolerance or q[i, j] > limits[j, 1] + tolerance:
                worst = j
                break
    return worst if worst < q.shape[1] else -1


def check_within_limits(arm: Arm, name: str, q: FloatArray, tolerance: float = 1e-9) -> None:
    """Raise ``ValueError`` if any posture in ``q`` (..., n) breaks the arm's joint limits."""
    joint = _first_outside(np.ascontiguousarray(q).reshape(-1, arm.n_joints), float_limits(arm), tolerance)
    if joint >= 0:
        lower, upper = arm.limits[:, 0], arm.limits[:, 1]
        values = q.reshape(-1, arm.n_joints)[:, joint]
        low, high = f"{values.min():.4g}", f"{values.max():.4g}"
        got = f"{low} rad" if low == high else f"values from {low} to {high} rad"
        raise ValueError(
            f"{name} breaks the limits of joint {arm.joint_names[joint]!r}: accepted "
            f"[{lower[joint]:.4g}, {upper[joint]:.4g}] rad, got {got}"
        )
