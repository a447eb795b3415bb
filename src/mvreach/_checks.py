"""Argument checks shared by the public functions.

Every public entry point validates its inputs here so that bad input fails with a ``ValueError`` or
``TypeError`` that names the argument and says what is accepted, instead of a traceback from deep inside
numpy, numba, Pinocchio, pathlib or json, or a silently wrong answer.

What counts as a number, everywhere:

* accepted: Python ``int`` and ``float`` (and other :class:`numbers.Real`), numpy integer and floating
  scalars, 0-d numpy arrays of those, and (for array arguments) lists, tuples and numpy arrays of them;
* refused with ``TypeError``: ``bool`` (also ``numpy.bool_`` and bool arrays, even inside a list: True is not
  a duration), complex numbers (their imaginary part would be dropped), ``datetime64`` / ``timedelta64``
  (give plain seconds), strings, bytes, ``None``, dicts, sets, generators and any other object;
* refused with ``ValueError``: NaN and inf (unless an argument takes inf for "no limit"), ragged nested
  sequences (rows of different lengths) and masked arrays with masked entries.

Messages start with the argument's name: ``"<name> must be ..., got ..."``.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Smallest nonzero settling time relative to the movement time, settle / duration. The settling blend
#: (:mod:`mvreach.core.settle`) brings the velocity v(t_f) to rest in T_s, so its accelerations scale like v / T_s
#: and its jerk like v / T_s^2, i.e. like duration / T_s and (duration / T_s)^2 times the movement's own; its
#: phase x = (t - t_f) / T_s is computed from times of size ~duration, rounded to ~2.2e-16 duration. At
#: T_s = 1e-6 duration the phase is still exact to ~2e-10, the end time t_f + T_s is 4.5e9 ulps past t_f, and
#: the settling peaks (~1e6 x the movement's acceleration, ~1e12 x its jerk) stay far from overflow even
#: squared. Below, t_f + T_s rounds towards t_f (for T_s < 1.1e-16 duration it *is* t_f: no settling at all)
#: and the "rest" at the end is an artefact of rounding. The floor is relative because every quantity above
#: scales with the duration (the law's motion is scale-free in time).
MIN_SETTLE_RATIO = 1e-6

_NUMBER_KINDS = "fiu"  # numpy dtype kinds accepted as numbers: float, signed and unsigned integer
_KIND_NAMES = {
    "b": "booleans (True / False are not numbers here)",
    "c": "complex numbers (the imaginary part would be lost)",
    "M": "datetime64 values (give plain numbers, e.g. seconds)",
    "m": "timedelta64 values (give plain numbers, e.g. seconds)",
    "U": "strings",
    "S": "bytes",
    "V": "a structured array",
}


def _describe(value: object) -> str:
    """A short description of a refused value, for messages."""
    if isinstance(value, bool | np.bool_):
        return f"a bool ({value!r})"
    if isinstance(value, str | bytes):
        text = repr(value)
        return f"a string {text if len(text) <= 40 else text[:37] + '...'}"
    if isinstance(value, complex | np.complexfloating):
        return f"a complex number ({value!r})"
    if value is None:
        return "None"
    return type(value).__name__


def _not_number(element: object) -> bool:
    """True for an element of an object array (or a nested list) that is not a real number."""
    return isinstance(element, bool | np.bool_ | np.timedelta64 | np.datetime64) or not isinstance(
        element, numbers.Real | np.floating | np.integer
    )


def _holds_bool(value: list[object] | tuple[object, ...]) -> bool:
    """True if a (nested) list or tuple holds a bool anywhere (numpy would silently make it 1.0 / 0.0)."""
    types = set(map(type, value))  # exact: bool and numpy.bool_ cannot be subclassed
    if bool in types or np.bool_ in types:
        return True
    if list not in types and tuple not in types:
        return False
    return any(_holds_bool(item) for item in value if isinstance(item, list | tuple))


def _check_finite(name: str, array: FloatArray, allow_inf: bool) -> None:
    if array.size <= 32:  # small arrays (joint vectors): Python's math is faster than a numpy reduction
        values = array.ravel().tolist()
        if (not any(map(math.isnan, values))) if allow_inf else all(map(math.isfinite, values)):
            return
    good = ~np.isnan(array) if allow_inf else np.isfinite(array)
    if not good.all():
        where = np.argwhere(~good)[0] if array.ndim else ()
        index = f" at index {tuple(int(i) for i in where)}" if array.ndim else ""
        accepted = "must not be NaN" if allow_inf else "must be finite (no NaN or inf)"
        raise ValueError(f"{name} {accepted}, got {array[tuple(where)]}{index}")


def as_float_array(name: str, value: ArrayLike, allow_inf: bool = False) -> FloatArray:
    """``value`` as a float64 array without NaN (and, unless ``allow_inf``, without inf), or raise naming it.

    Accepts numbers, lists, tuples and numpy arrays of real numbers (see the module docstring); refuses bools,
    complex, datetime64 / timedelta64, strings, None, other objects (``TypeError``) and ragged nested
    sequences (``ValueError``).
    """
    if type(value) is np.ndarray and value.dtype == np.float64:  # the common case, without conversions
        _check_finite(name, value, allow_inf)
        return value
    if type(value) is float:  # a scalar, e.g. sigma=0.2
        if not math.isfinite(value) and not (allow_inf and value == value):
            raise ValueError(f"{name} must be finite (no NaN or inf), got {value}")
        return np.array(value)
    if value is None or isinstance(value, str | bytes):
        raise TypeError(f"{name} must be an array of numbers, got {_describe(value)}")
    if isinstance(value, np.ma.MaskedArray) and np.ma.is_masked(value):  # np.asarray would unmask silently
        raise ValueError(f"{name} must not have masked entries (fill or drop them first)")
    try:
        array = np.asarray(value)
    except ValueError as error:  # numpy's "inhomogeneous shape"
        raise ValueError(
            f"{name} must be a rectangular array of numbers (nested sequences of equal lengths), got a ragged "
            f"{type(value).__name__}"
        ) from error
    except (TypeError, OverflowError, RecursionError) as error:
        raise TypeError(f"{name} must be an array of numbers, got {_describe(value)}") from error
    kind = array.dtype.kind
    if kind in _NUMBER_KINDS:
        if isinstance(value, list | tuple) and _holds_bool(value):
            raise TypeError(f"{name} must hold numbers, got a {type(value).__name__} with a bool in it")
        converted = array if array.dtype == np.float64 else array.astype(np.float64)
    elif kind == "O":  # a list mixing types, Python ints beyond 64 bits, or an object that is no number
        flat = array.ravel()
        for element in flat:
            if _not_number(element):
                where = " in it" if array.ndim else ""
                raise TypeError(f"{name} must be an array of numbers, got {_describe(element)}{where}")
        try:
            converted = np.array([float(element) for element in flat], dtype=np.float64).reshape(array.shape)
        except OverflowError as error:
            raise ValueError(f"{name} must be finite, got a number too large for a float") from error
    else:
        what = _KIND_NAMES.get(kind, f"an array of dtype {array.dtype}")
        raise TypeError(f"{name} must be an array of numbers, got {what}")
    _check_finite(name, converted, allow_inf)
    return converted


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


def increasing_times(name: str, value: ArrayLike, min_length: int = 2) -> FloatArray:
    """Sample times [s] of shape (N,), N >= ``min_length``, finite and strictly increasing."""
    times = as_vector(name, value)
    if times.shape[0] < min_length:
        raise ValueError(f"{name} must hold at least {min_length} sample times, got {times.shape[0]}")
    steps = np.diff(times)
    if (steps <= 0.0).any():
        k = int(np.argmax(steps <= 0.0))
        short = name.rsplit(" ", 1)[-1]  # "motion 'a': t" -> "t": the context is said once
        raise ValueError(
            f"{name} must be strictly increasing, got {short}[{k + 1}] = {times[k + 1]:g} after "
            f"{short}[{k}] = {times[k]:g}"
        )
    return times


def real_scalar(name: str, value: object) -> float:
    """A finite real number: int, float, numpy integer / floating scalar or 0-d array of one; else raise."""
    if type(value) is float:  # the common case
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value}")
        return value
    if isinstance(value, np.ndarray):
        if value.ndim != 0:
            raise TypeError(f"{name} must be a scalar (a real number), got an array of shape {value.shape}")
        value = value[()]  # the numpy scalar inside
    if _not_number(value):
        raise TypeError(f"{name} must be a real number, got {_describe(value)}")
    try:
        number = float(value)  # type: ignore[arg-type]
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {number}")
    return number


def positive_scalar(name: str, value: object, allow_zero: bool = False) -> float:
    """A finite real number > 0 (or >= 0 with ``allow_zero``)."""
    if type(value) is float and math.isfinite(value) and (value > 0.0 or allow_zero and value == 0.0):
        return value  # the common case, without the slower checks below
    number = real_scalar(name, value)
    if allow_zero and number < 0.0:
        raise ValueError(f"{name} must be >= 0, got {number}")
    if not allow_zero and number <= 0.0:
        raise ValueError(f"{name} must be > 0, got {number}")
    return number


def count(name: str, value: object, minimum: int = 0) -> int:
    """An integer >= ``minimum``: int, numpy integer or 0-d integer array (not bool, not a float)."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, bool | np.bool_ | np.timedelta64) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {_describe(value)}")
    if int(value) < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {int(value)}")
    return int(value)


def flag(name: str, value: object) -> bool:
    """A bool (Python or numpy); anything else is refused rather than read by truthiness."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {_describe(value)}")
    return bool(value)


def settling_time(value: object, duration: float, name: str = "settle") -> float:
    """Settling time T_s [s]: 0 (no settling phase) or at least :data:`MIN_SETTLE_RATIO` x ``duration``.

    ``duration`` is the (checked) movement time t_f [s]; the reason for the floor is given at
    :data:`MIN_SETTLE_RATIO`.
    """
    t_s = positive_scalar(name, value, allow_zero=True)
    minimum = MIN_SETTLE_RATIO * duration
    if 0.0 < t_s < minimum:
        raise ValueError(
            f"{name} must be 0 or at least {MIN_SETTLE_RATIO:g} x duration = {minimum:.3g} s, got {t_s:.3g} s: "
            "the settling phase stops the joints in that time, so its accelerations grow like 1 / settle and its "
            "jerk like 1 / settle^2, and duration + settle rounds towards duration; use settle=0 to end at t_f"
        )
    return t_s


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
    shape = (n_joints,) if batch is None else (batch, n_joints)
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == shape and value.size <= 64:
        # the common case (one value per joint of one or a few motions, already an array: sigma="auto"'s),
        # without the broadcasting below; what it returns for that shape, the array itself
        _check_finite(name, value, False)
        if value.flags.c_contiguous and min(value.ravel().tolist()) > 0.0:
            return value
    array = per_joint(name, value, n_joints, batch)
    if (array <= 0.0).any():
        raise ValueError(f"{name} must be > 0 for every joint, got {array}")
    return np.ascontiguousarray(array, dtype=np.float64)


def positive_limits(name: str, value: ArrayLike, n_joints: int, unit: str = "") -> FloatArray:
    """Per-joint limits > 0 given as a scalar or (n,), ``inf`` for none; returned as (n,)."""
    limit = as_float_array(name, value, allow_inf=True)
    if limit.ndim > 1 or (limit.ndim == 1 and limit.shape[0] != n_joints):
        raise ValueError(f"{name} must be a scalar or one value per joint ({n_joints},), got shape {limit.shape}")
    if (limit <= 0.0).any():
        units = f" [{unit}]" if unit else ""
        raise ValueError(f"{name} must be > 0{units} for every joint (inf for none), got {limit}")
    return np.array(np.broadcast_to(limit, (n_joints,)))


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


def has_attributes(name: str, value: object, attributes: Sequence[str], what: str) -> None:
    """``TypeError`` naming ``name`` unless ``value`` has every one of ``attributes`` (duck typing, e.g. an arm)."""
    missing = [attribute for attribute in attributes if not hasattr(value, attribute)]
    if missing:
        raise TypeError(f"{name} must be {what}, got {_describe(value)} without {', '.join(missing)}")


def file_path(name: str, value: object) -> Path:
    """A file system path given as ``str`` or :class:`os.PathLike` (of ``str``): non-empty, no NUL byte."""
    if not isinstance(value, str | os.PathLike):
        raise TypeError(f"{name} must be a path (str or os.PathLike), got {_describe(value)}")
    try:
        text = os.fspath(value)
    except TypeError as error:  # __fspath__ returned something else than str or bytes
        raise TypeError(f"{name} must be a path (str or os.PathLike), got {_describe(value)}") from error
    if not isinstance(text, str):
        raise TypeError(f"{name} must be a path of str, got a path of {type(text).__name__}")
    if not text or "\x00" in text:
        raise ValueError(f"{name} must be a non-empty path without NUL bytes, got {text!r}")
    return Path(text)
