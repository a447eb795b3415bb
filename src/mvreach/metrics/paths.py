"""Measures of one hand path: straightness, speed profile shape, jerk, and Fitts' law over many motions.

All path measures take the hand path as an array of shape (N, d), d = 2 or 3, sampled densely enough that
straight segments between samples are a good approximation (1 kHz sampling is far more than enough).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array, as_vector, increasing_times, positive_scalar


def _check_path(path: ArrayLike, name: str = "path") -> FloatArray:
    array = as_float_array(name, path)
    if array.ndim != 2 or array.shape[1] not in (2, 3) or array.shape[0] < 2:
        raise ValueError(f"{name} must have shape (N, 2) or (N, 3) with N >= 2, got shape {array.shape}")
    return array


def _check_paths(paths: ArrayLike) -> FloatArray:
    array = as_float_array("paths", paths)
    if array.ndim != 3 or array.shape[2] not in (2, 3) or array.shape[1] < 2:
        raise ValueError(f"paths must have shape (B, N, 2) or (B, N, 3) with N >= 2, got shape {array.shape}")
    return array


def _chord_frame(path: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Projection along the start-goal chord and perpendicular distance from it, per sample, of paths (..., N, d);
    with the chord lengths (...)."""
    chord = path[..., -1, :] - path[..., 0, :]
    length = np.linalg.norm(chord, axis=-1)
    if np.any(length == 0.0):
        where = "" if length.ndim == 0 else f" (path {int(np.argmin(length))})"
        raise ValueError(f"path starts and ends at the same point{where}: the chord has zero length")
    flat = np.ascontiguousarray(path, dtype=np.float64).reshape(-1, *path.shape[-2:])
    along, perpendicular = np.empty(flat.shape[:2]), np.empty(flat.shape[:2])
    _chord_kernel(flat, np.reshape(length, -1), along, perpendicular)
    return along.reshape(path.shape[:-1]), perpendicular.reshape(path.shape[:-1]), length


@nb.njit(cache=True, nogil=True)
def _chord_kernel(paths, lengths, along, perpendicular):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Per path m and sample i: the projection ``along[m, i]`` of ``paths[m, i] - paths[m, 0]`` on the unit chord
    (``lengths[m]`` > 0 its length) and its distance ``perpendicular[m, i]`` from it, in one pass."""
    n_paths, n_samples, width = paths.shape
    direction = np.empty(width)
    for m in range(n_paths):
        for k in range(width):
            direction[k] = (paths[m, n_samples - 1, k] - paths[m, 0, k]) / lengths[m]
        for i in range(n_samples):
            projection = 0.0
            for k in range(width):
                projection += (paths[m, i, k] - paths[m, 0, k]) * direction[k]
            squared = 0.0
            for k in range(width):
                off = (paths[m, i, k] - paths[m, 0, k]) - projection * direction[k]
                squared += off * off
            along[m, i] = projection
            perpendicular[m, i] = np.sqrt(squared)


def _area(along: FloatArray, distance: FloatArray) -> FloatArray:
    """Trapezoid sum of ``|d| |dp|`` along the last axis (see :func:`path_area`)."""
    return np.asarray(np.sum(0.5 * (distance[..., 1:] + distance[..., :-1]) * np.abs(np.diff(along, axis=-1)), axis=-1))


def path_area(path: ArrayLike) -> float:
    """J_traj [m^2]: area between the hand path and the straight chord from its start to its end.

    Computed as ``integral |d| |dp|`` with p the projection on the chord and d the distance from it
    (trapezoids between samples), so the lobes of an S-shaped path add up instead of cancelling and a path
    that doubles back counts every pass. For a path that crosses the chord between samples the trapezoid
    slightly overestimates; the error vanishes with the sampling step.
    """
    along, distance, _ = _chord_frame(_check_path(path))
    return float(_area(along, distance))


def max_deviation_ratio(path: ArrayLike) -> float:
    """Largest distance of the path from its chord divided by the chord length (dimensionless)."""
    _, distance, length = _chord_frame(_check_path(path))
    return float(distance.max() / length)


def point_speed(points: FloatArray, spacing: float | FloatArray) -> FloatArray:
    """Speed of a point, the norm of its finite-difference velocity: the one implementation in mvreach.

    Parameters
    ----------
    points : ndarray, shape (..., N, d)
        Positions (any unit), N >= 2, time along the second last axis; not checked.
    spacing : float or ndarray, shape (N,)
        The sampling step [s] (uniform samples), or the sample times [s], strictly increasing.

    Returns
    -------
    ndarray, shape (..., N)
        Speed [unit/s], float64: second-order central differences inside, first-order one-sided ones at the
        two ends, the formulas and the order of operations of :func:`numpy.gradient` (so the same numbers), in
        one compiled pass that builds no velocity array. A path that moves uniformly gives its exact speed
        everywhere.
    """
    array = np.asarray(points, dtype=np.float64)
    if array.ndim < 2 or array.shape[-2] < 2:
        raise ValueError(f"points must have shape (..., N, d) with N >= 2, got shape {array.shape}")
    n_samples, width = array.shape[-2:]
    if np.ndim(spacing) == 0:
        steps, uniform = np.full(n_samples - 1, float(spacing)), True
    else:
        steps = np.diff(np.asarray(spacing, dtype=np.float64))
        uniform = bool(np.all(steps == steps[0]))  # numpy.gradient's own test for a uniform grid
    flat = np.ascontiguousarray(array).reshape(-1, n_samples, width)
    out = np.empty(flat.shape[:2])
    _speed_kernel(flat, steps, uniform, out)
    return out.reshape(array.shape[:-1])


@nb.njit(cache=True, nogil=True)
def _speed_kernel(points, steps, uniform, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """``out[m, i]`` = norm over the last axis of numpy.gradient(points[m], axis=0) at sample i (edge_order 1;
    ``steps`` (N - 1,) the time steps, ``uniform`` when they are all equal)."""
    n_paths, n_samples, width = points.shape
    last = n_samples - 1
    for m in range(n_paths):
        for i in range(n_samples):
            total = 0.0
            if 0 < i < last and not uniform:
                dx1, dx2 = steps[i - 1], steps[i]
                a = -dx2 / (dx1 * (dx1 + dx2))
                b = (dx2 - dx1) / (dx1 * dx2)
                c = dx1 / (dx2 * (dx1 + dx2))
            for k in range(width):
                if i == 0:
                    v = (points[m, 1, k] - points[m, 0, k]) / steps[0]
                elif i == last:
                    v = (points[m, last, k] - points[m, last - 1, k]) / steps[last - 1]
                elif uniform:
                    v = (points[m, i + 1, k] - points[m, i - 1, k]) / (2.0 * steps[0])
                else:
                    v = a * points[m, i - 1, k] + b * points[m, i, k] + c * points[m, i + 1, k]
                total += v * v
            out[m, i] = np.sqrt(total)


def speed(t: ArrayLike, path: ArrayLike) -> FloatArray:
    """Tangential speed [m/s] along a path (N, d) sampled at strictly increasing times ``t`` (N,), by
    second-order differences (:func:`point_speed`)."""
    times = increasing_times("t", t)
    points = _check_path(path)
    if points.shape[0] != times.shape[0]:
        raise ValueError(f"t and path must have the same length, got {times.shape[0]} and {points.shape[0]}")
    return point_speed(points, times)


def peak_fraction(times: FloatArray, profile: FloatArray, span: float) -> float:
    """Time of the largest sample of ``profile`` (N,) at ``times`` (N,) [s], from the first sample, divided by
    ``span`` [s] > 0: the one implementation of the peak time in mvreach (unchecked; the first maximum wins)."""
    return float(_peak_fractions(times, profile, span))


def _peak_fractions(times: FloatArray, profiles: FloatArray, span: float) -> FloatArray:
    """:func:`peak_fraction` of profiles (..., N) at common ``times`` (N,)."""
    return np.asarray((times[np.argmax(profiles, axis=-1)] - times[0]) / span)


def _peak_to_mean(times: FloatArray, profiles: FloatArray) -> FloatArray:
    """:func:`peak_to_mean_speed` of profiles (..., N) at common ``times`` (N,), unchecked."""
    mean = np.trapezoid(profiles, times, axis=-1) / (times[-1] - times[0])
    if np.any(mean <= 0.0):
        raise ValueError("speed_profile is zero everywhere: the motion does not move")
    return np.asarray(profiles.max(axis=-1) / mean)


def peak_time_ratio(t: ArrayLike, speed_profile: ArrayLike, duration: float | None = None) -> float:
    """Time of peak speed, from the first sample, divided by ``duration`` (default: the whole span of t).

    The paper's J_vel (section 2.4) compares t_peak with t_f / 2: pass the movement time t_f as duration.
    ``t`` (N,), N >= 2, must be strictly increasing; ``speed_profile`` has shape (N,).
    """
    times = increasing_times("t", t)
    values = as_vector("speed_profile", speed_profile, size=times.shape[0])
    span = float(times[-1] - times[0]) if duration is None else positive_scalar("duration", duration)
    return peak_fraction(times, values, span)


def peak_to_mean_speed(t: ArrayLike, speed_profile: ArrayLike) -> float:
    """Peak speed over mean speed (1.875 for a minimum-jerk profile, 1.5 for a parabola).

    ``t`` (N,), N >= 2, must be strictly increasing; ``speed_profile`` has shape (N,).
    """
    times = increasing_times("t", t)
    values = as_vector("speed_profile", speed_profile, size=times.shape[0])
    return float(_peak_to_mean(times, values))


def integrated_squared_jerk(t: ArrayLike, path: ArrayLike) -> float:
    """Integrated squared jerk ``integral |d^3 x / dt^3|^2 dt`` [m^2/s^5] of a path (N, d) sampled at ``t`` (N,).

    The jerk is the third derivative by three passes of second-order differences (:func:`numpy.gradient`,
    second-order one-sided ones at the two ends, ``edge_order=2``; smoothly uneven ``t`` allowed), the integral
    by trapezoids; N >= 4. For ``x = c t^3 / 6`` the jerk is ``c``, so the measure is ``|c|^2 (t_N - t_1)``
    (to 1 % at 400 samples). A jump of the acceleration (mvreach's paper law at t = 0) shows as a spike of
    height ~ jump / dt over a few samples: the measure then grows as the sampling gets finer. Multiply by
    ``T^5 / L^2`` (T the duration, L the path length) for the dimensionless form (720 for minimum jerk).
    """
    times = increasing_times("t", t)
    points = _check_path(path)
    if points.shape[0] != times.shape[0] or times.shape[0] < 4:
        raise ValueError(f"t and path must have the same length N >= 4, got {times.shape[0]} and {points.shape[0]}")
    jerk = points
    for _ in range(3):
        jerk = np.gradient(jerk, times, axis=0, edge_order=2)
    return float(np.trapezoid(np.sum(jerk * jerk, axis=1), times))


@dataclass(frozen=True)
class PathMetrics:
    """Human-likeness of one hand path. See the functions of the same names for definitions."""

    path_area: float
    max_deviation_ratio: float
    peak_time_ratio: float
    peak_to_mean_speed: float

    def as_dict(self) -> dict[str, float]:
        """Plain dict for JSON output."""
        return {
            "path_area": self.path_area,
            "max_deviation_ratio": self.max_deviation_ratio,
            "peak_time_ratio": self.peak_time_ratio,
            "peak_to_mean_speed": self.peak_to_mean_speed,
        }


def path_metrics(t: ArrayLike, path: ArrayLike, duration: float | None = None) -> PathMetrics:
    """All path measures of a hand path (N, d) sampled at ``t`` (N,).

    ``duration`` is the denominator of the peak-time ratio (the movement time t_f for mvreach motions);
    peak/mean speed is taken over the whole span of ``t``.
    """
    times = increasing_times("t", t)
    points = _check_path(path)
    if points.shape[0] != times.shape[0]:
        raise ValueError(f"t and path must have the same length, got {times.shape[0]} and {points.shape[0]}")
    values = batch_path_metrics(times, points[None], duration)
    return PathMetrics(**{name: float(value[0]) for name, value in values.items()})


def batch_path_metrics(t: ArrayLike, paths: ArrayLike, duration: float | None = None) -> dict[str, FloatArray]:
    """The measures of :class:`PathMetrics` for B hand paths sampled at common times, in one vectorized pass.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing sample times [s], N >= 2.
    paths : array_like, shape (B, N, d)
        Hand paths [m], d = 2 or 3.
    duration : float, optional
        Denominator [s] of the peak-time ratio (default: the span of ``t``).

    Returns
    -------
    dict of str to ndarray, shape (B,)
        ``path_area`` [m^2], ``max_deviation_ratio``, ``peak_time_ratio`` and ``peak_to_mean_speed``, equal to
        :func:`path_metrics` path by path.
    """
    times = increasing_times("t", t)
    points = _check_paths(paths)
    if points.shape[1] != times.shape[0]:
        raise ValueError(f"t and paths must have the same samples, got {times.shape[0]} and {points.shape[1]}")
    span = float(times[-1] - times[0]) if duration is None else positive_scalar("duration", duration)
    along, distance, length = _chord_frame(points)
    profiles = point_speed(points, times)
    return {
        "path_area": _area(along, distance),
        "max_deviation_ratio": distance.max(axis=-1) / length,
        "peak_time_ratio": _peak_fractions(times, profiles, span),
        "peak_to_mean_speed": _peak_to_mean(times, profiles),
    }


#: Smallest spread of the indices of difficulty, relative to their size, that fitts_fit fits a line through:
#: below it the least-squares slope is a ratio of rounding errors (the design matrix is singular to within
#: ~1e-16 relative).
_MIN_DIFFICULTY_SPREAD = 1e-9


@dataclass(frozen=True)
class FittsFit:
    """Least-squares line ``duration = intercept + slope * index_of_difficulty``.

    Attributes
    ----------
    slope : float
        Seconds per bit.
    intercept : float
        Seconds.
    r_squared : float
        Coefficient of determination of the line.
    index_of_difficulty : ndarray, shape (K,)
        ``log2(2 A / W)`` [bits] of each movement.
    """

    slope: float
    intercept: float
    r_squared: float
    index_of_difficulty: FloatArray


def fitts_fit(durations: ArrayLike, amplitudes: ArrayLike, widths: ArrayLike) -> FittsFit:
    """Fit Fitts' law (eq. 1), ``T = intercept + slope log2(2A / W)``.

    Parameters
    ----------
    durations : array_like, shape (K,)
        Movement times T [s] > 0, K >= 3.
    amplitudes : float or array_like, shape (K,)
        Movement amplitudes A (any unit, > 0).
    widths : array_like, shape (K,)
        Target widths W (same unit as A, > 0), e.g. the RMS endpoint error. The indices of difficulty
        ``log2(2A / W)`` must not all be equal (a line through one point is not defined): ``ValueError``.
    """
    times = as_vector("durations", durations)
    count = times.shape[0]
    if count < 3:
        raise ValueError(f"durations must hold at least 3 movements to fit a line, got {count}")
    if np.any(times <= 0.0):
        raise ValueError(f"durations must be > 0 [s], got {times.tolist()}")
    amplitude = as_float_array("amplitudes", amplitudes)
    if amplitude.shape not in ((), (count,)):
        raise ValueError(
            f"amplitudes must be a scalar or have the length of durations ({count}), got shape {amplitude.shape}"
        )
    amplitude = np.broadcast_to(amplitude, (count,))
    width = as_vector("widths", widths, size=count)
    for name, values in (("amplitudes", amplitude), ("widths", width)):
        if np.any(values <= 0.0):
            raise ValueError(f"{name} must be > 0, got {values.tolist()}")
    with np.errstate(over="ignore", under="ignore"):
        difficulty = np.log2(2.0 * amplitude / width)
    if not np.isfinite(difficulty).all():
        raise ValueError("widths and amplitudes must have finite ratios 2 A / W (within the float range)")
    spread = float(difficulty.max() - difficulty.min())
    if not spread > _MIN_DIFFICULTY_SPREAD * max(1.0, float(np.abs(difficulty).max())):
        raise ValueError(
            "widths and amplitudes must give at least two different indices of difficulty log2(2 A / W) to fit "
            f"a line, got {difficulty.min():.6g} to {difficulty.max():.6g} bits (vary the widths or the amplitudes)"
        )
    slope, intercept = np.polyfit(difficulty, times, 1)
    residual = times - (intercept + slope * difficulty)
    total = np.sum((times - times.mean()) ** 2)
    r_squared = 1.0 - float(np.sum(residual**2) / total) if total > 0.0 else float("nan")
    return FittsFit(float(slope), float(intercept), r_squared, difficulty)
