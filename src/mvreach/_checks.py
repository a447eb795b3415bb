"""Argument checks shared by the public functions.

Every public entry point validates its inputs here so that bad input fails with a ``ValueError`` or
``TypeError`` that names the argument and says what is accepted, instead of a traceback from deep inside
numpy, numba or Pinocchio.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def as_float_array(name: str, value: ArrayLike) -> FloatArray:
    """Convert ``value`` to a finite float64 array, or raise naming ``name``."""
    if type(value) is np.ndarray and value.dtype == np.float64:  # the common case, without conversions
        if not np.isfinite(value).all():
            raise ValueError(f"{name} must be finite (no NaN or inf), got {value}")
        return value
    if value is None:
        raise TypeError(f"{name} must be an array of numbers, got None")
    if isinstance(value, str | bytes):
        raise TypeError(f"{name} must be an array of numbers, got a string {value!r}")
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be an array of numbers, got {type(value).__name__}") from error
    if not np.isfinite(array).all():
        raise ValueError(f"{name} must be finite (no NaN or inf), got {array}")
    return array


def as_vector(name: str, value: ArrayLike, size: int | None = None) -> FloatArray:
    """A finite 1-D float array, optionally of length ``size``."""
    array = as_float_array(name, value)
    if array.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array, got shape {array.shape}")
    if size is not None and array.shape[0] != size:
        raise ValueError(f"{name} must have length {size}, got length {array.shape[0]}")
    if array.shape[0] == 0:
        raise ValueError(f"{name} must not be empty")
    return array


def as_positions(name: str, value: ArrayLike, n_joints: int | None = None) -> FloatArray:
    """Joint positions of shape ``(n,)`` or a batch ``(B, n)``."""
    array = as_float_array(name, value)
    if array.ndim not in (1, 2) or array.shape[-1] == 0 or (array.ndim == 2 and array.shape[0] == 0):
        raise ValueError(f"{name} must have shape (n,) or (B, n), got shape {array.shape}")
    if n_joints is not None and array.shape[-1] != n_joints:
        raise ValueError(f"{name} must have {n_joints} joints in its last axis, got shape {array.shape}")
    return array


def positive_scalar(name: str, value: object, allow_zero: bool = False) -> float:
    """A finite real number > 0 (or >= 0 with ``allow_zero``)."""
    if type(value) is float and math.isfinite(value) and (value > 0.0 or allow_zero and value == 0.0):
        return value  # the common case, without the slower checks below
    if isinstance(value, bool) or not isinstance(value, numbers.Real | np.floating | np.integer):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    number = float(value)
    if not np.isfinite(number):
        raise ValueError(f"{name} must be finite, got {number}")
    if allow_zero and number < 0.0:
        raise ValueError(f"{name} must be >= 0, got {number}")
    if not allow_zero and number <= 0.0:
        raise ValueError(f"{name} must be > 0, got {number}")
    return number


def per_joint(name: str, value: ArrayLike, n_joints: int, batch: int | None = None) -> FloatArray:
    """A finite parameter given as a scalar, ``(n,)`` or, with ``batch``, ``(B, n)``, broadcast to that shape
    (read-only view)."""
    array = as_float_array(name, value)
    shape = (n_joints,) if batch is None else (batch, n_joints)
    if array.shape == shape:
        return array
    if array.ndim == 0:  # a scalar shared by every joint
        return np.full(shape, float(array))
    accepted = "a scalar or shape (n,)" + ("" if batch is None else " or (B, n)")
    if array.ndim > len(shape):
        raise ValueError(f"{name} must be {accepted} with n = {n_joints}, got shape {array.shape}")
    try:
        return np.broadcast_to(array, shape)
    except ValueError as error:
        raise ValueError(f"{name} must be {accepted} with n = {n_joints}, got shape {array.shape}") from error


def positive_per_joint(name: str, value: ArrayLike, n_joints: int, batch: int | None = None) -> FloatArray:
    """A positive parameter given as a scalar, ``(n,)`` or, with ``batch``, ``(B, n)``.

    Returns an array broadcast to ``(n,)`` or ``(B, n)``.
    """
    array = per_joint(name, value, n_joints, batch)
    if (array <= 0.0).any():
        raise ValueError(f"{name} must be > 0 for every joint, got {array}")
    return np.ascontiguousarray(array, dtype=np.float64)


def single_movement(
    start: ArrayLike, goal: ArrayLike, duration: object, sigma: ArrayLike
) -> tuple[FloatArray, FloatArray, float, FloatArray]:
    """Checked (start (n,), goal (n,), duration t_f > 0, sigma (n,) > 0) of one movement from rest."""
    q0 = as_vector("start", start)
    qbar = as_vector("goal", goal, size=q0.shape[0])
    return q0, qbar, positive_scalar("duration", duration), positive_per_joint("sigma", sigma, q0.shape[0])


def choice(name: str, value: object, accepted: Sequence[str]) -> str:
    """One of a few strings."""
    if not isinstance(value, str) or value not in accepted:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, accepted))}, got {value!r}")
    return value
