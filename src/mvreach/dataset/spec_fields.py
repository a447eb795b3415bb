"""The checks of a spec's fields, each raising a :class:`~mvreach.dataset.spec_types.SpecError` whose message
starts with the field's dotted name (``motion.sigma: ...``); :func:`mvreach.dataset.spec.parse_spec` runs them."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from mvreach._checks import FloatArray, positive_limits
from mvreach.arms.protocols import Arm
from mvreach.dataset.spec_types import LIMIT_FIELDS, MAX_DURATION_STEPS, Durations, SpecError
from mvreach.planning.limits import UNITS
from mvreach.planning.rules import TIMINGS

__all__ = [
    "box",
    "fail",
    "integer",
    "parse_durations",
    "parse_limits",
    "parse_noise",
    "parse_timing",
    "parse_sigma",
    "positive",
    "table",
    "vector",
    "within_limits",
]


def fail(field: str, message: str) -> SpecError:
    """The :class:`SpecError` ``"field: message"``."""
    return SpecError(f"{field}: {message}")


def table(data: Mapping[str, Any], field: str, required: bool = True) -> Mapping[str, Any]:
    value = data.get(field)
    if value is None:
        if required:
            raise fail(field, "missing table")
        return {}
    if not isinstance(value, Mapping):
        raise fail(field, f"must be a table, got {type(value).__name__}")
    return value


def integer(data: Mapping[str, Any], key: str, minimum: int, default: int | None = None, field: str = "") -> int:
    """``data[key]``, an integer >= ``minimum``; errors name ``field`` (default: ``key``)."""
    field = field or key
    value = data.get(key, default)
    if value is None:
        raise fail(field, "missing")
    if isinstance(value, bool) or not isinstance(value, int):
        raise fail(field, f"must be an integer, got {value!r}")
    if value < minimum:
        raise fail(field, f"must be >= {minimum}, got {value}")
    return value


def positive(value: Any, field: str, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise fail(field, f"must be a number, got {value!r}")
    number = float(value)
    if not np.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        raise fail(field, f"must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return number


def vector(value: Any, field: str, size: int) -> FloatArray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise fail(field, f"must be a list of {size} numbers, got {value!r}") from None
    if array.shape != (size,):
        raise fail(field, f"must be a list of {size} numbers, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise fail(field, "must be finite")
    return array


def box(table: Mapping[str, Any], prefix: str, keys: tuple[str, str], size: int) -> tuple[FloatArray, FloatArray]:
    low_key, high_key = keys
    for key in keys:
        if key not in table:
            raise fail(f"{prefix}.{key}", "missing")
    low = vector(table[low_key], f"{prefix}.{low_key}", size)
    high = vector(table[high_key], f"{prefix}.{high_key}", size)
    if np.any(low > high):
        joint = int(np.argmax(low > high))
        raise fail(
            f"{prefix}.{low_key}", f"must be <= {prefix}.{high_key}, entry {joint}: {low[joint]} > {high[joint]}"
        )
    return low, high


def within_limits(arm: Arm, low: FloatArray, high: FloatArray, prefix: str) -> None:
    lower, upper = arm.limits[:, 0], arm.limits[:, 1]
    for key, values in (("low", low), ("high", high)):
        bad = (values < lower - 1e-12) | (values > upper + 1e-12)
        if np.any(bad):
            joint = int(np.argmax(bad))
            raise fail(
                f"{prefix}.{key}",
                f"outside the joint limits: joint {arm.joint_names[joint]!r} accepts "
                f"[{lower[joint]:.4g}, {upper[joint]:.4g}] rad, got {values[joint]:.4g}",
            )


def parse_sigma(value: Any, size: int) -> float | FloatArray | str | tuple[FloatArray, FloatArray]:
    if isinstance(value, str):
        if value != "auto":
            raise fail("motion.sigma", f"the only name accepted is 'auto', got {value!r}")
        return value
    if isinstance(value, Mapping):
        low, high = (
            box(value, "motion.sigma", ("low", "high"), size) if not _scalar_box(value) else _scalar(value, size)
        )
        if np.any(low <= 0):
            raise fail("motion.sigma.low", f"sigma must be > 0, got {low.min():.4g}")
        return low, high
    if isinstance(value, list):
        array = vector(value, "motion.sigma", size)
        if np.any(array <= 0):
            raise fail("motion.sigma", f"sigma must be > 0, got {array.min():.4g}")
        return array
    return positive(value, "motion.sigma")


def _scalar_box(value: Mapping[str, Any]) -> bool:
    return all(
        isinstance(value.get(key), int | float) and not isinstance(value.get(key), bool) for key in ("low", "high")
    )


def _scalar(value: Mapping[str, Any], size: int) -> tuple[FloatArray, FloatArray]:
    low, high = float(value["low"]), float(value["high"])
    if low > high:
        raise fail("motion.sigma.low", f"must be <= motion.sigma.high, got {low} > {high}")
    return np.full(size, low), np.full(size, high)


def parse_limits(motion: Mapping[str, Any], size: int) -> dict[str, FloatArray]:
    """The rate limits ``motion.max_velocity`` / ``max_acceleration`` / ``max_jerk`` that are given, by field
    name: each a number or a list of ``size`` numbers > 0 [rad/s, rad/s^2, rad/s^3] (``inf`` for none), as (n,),
    by :func:`mvreach.planning.reach`'s own rule (:func:`mvreach._checks.positive_limits`)."""
    limits = {}
    for name in LIMIT_FIELDS:
        if name not in motion:
            continue
        value, field = motion[name], f"motion.{name}"
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float | list)
            or (
                isinstance(value, list)
                and not all(isinstance(x, int | float) and not isinstance(x, bool) for x in value)
            )
        ):
            raise fail(field, f"must be a number or a list of {size} numbers [{UNITS[name[4:]]}], got {value!r}")
        try:
            limits[name] = positive_limits(name, value, size, UNITS[name[4:]])
        except (ValueError, TypeError) as error:
            raise fail(field, str(error)) from None
    return limits


def parse_timing(motion: Mapping[str, Any], durations: Durations | None) -> tuple[str, float | None]:
    """``motion.timing`` (``"shape"`` by default, or ``"fixed-sigma"``) and ``motion.shape_duration`` [s] (None:
    reach's default), which only apply without a duration (``durations`` None)."""
    for name in ("timing", "shape_duration"):
        if name in motion and durations is not None:
            raise fail(
                f"motion.{name}",
                "applies to motions planned within the limits without a duration: leave out motion.duration / "
                f"motion.durations, or leave out motion.{name}",
            )
    timing = motion.get("timing", "shape")
    if timing not in TIMINGS:
        raise fail("motion.timing", f"must be one of {', '.join(TIMINGS)}, got {timing!r}")
    shape = None if "shape_duration" not in motion else positive(motion["shape_duration"], "motion.shape_duration")
    return str(timing), shape


def parse_durations(motion: Mapping[str, Any], limited: bool = False) -> Durations | None:
    """The ``motion.duration`` / ``motion.durations`` field as a :class:`Durations`; None when both are absent
    and the motions are planned within limits (``limited``: the spec gives limits, a timing or a shape
    duration), else 1 s when both are absent."""
    raw = motion.get("durations")
    if raw is None and "duration" not in motion and limited:
        return None
    if raw is None:
        return Durations(values=(positive(motion.get("duration", 1.0), "motion.duration"),))
    if isinstance(raw, list) and raw:
        return Durations(values=tuple(positive(value, "motion.durations") for value in raw))
    if not isinstance(raw, Mapping):
        raise fail("motion.durations", f"must be a non-empty list of durations [s] or {{low, high}}, got {raw!r}")
    unknown = set(raw) - {"low", "high", "step"}
    if unknown:
        raise fail(f"motion.durations.{sorted(unknown)[0]}", "unknown field: accepted low, high, step")
    for key in ("low", "high"):
        if key not in raw:
            raise fail(f"motion.durations.{key}", "missing")
    low, high = positive(raw["low"], "motion.durations.low"), positive(raw["high"], "motion.durations.high")
    if low > high:
        raise fail("motion.durations.low", f"must be <= motion.durations.high, got {low} > {high}")
    step = None if "step" not in raw else positive(raw["step"], "motion.durations.step")
    if step is not None and (high - low) / step > MAX_DURATION_STEPS:
        raise fail(
            "motion.durations.step",
            f"{step!r} s makes {(high - low) / step:.3g} grid steps from {low:g} to {high:g} s, more than "
            f"{MAX_DURATION_STEPS:,}: give a larger step, or no step for the continuous range",
        )
    return Durations(low=low, high=high, step=step)


def parse_noise(data: Mapping[str, Any]) -> int:
    """The ``[noise]`` table's sample count (0 without the table)."""
    noise = table(data, "noise", required=False)
    unknown = set(noise) - {"samples"}
    if unknown:
        raise fail(f"noise.{sorted(unknown)[0]}", "unknown field: accepted samples")
    return integer(noise, "samples", 1, field="noise.samples") if noise else 0
