"""Agreement of a model's motion with a recorded one: resampling, RMSE, rigid registration, R^2, peak time.

Everything here is plain array arithmetic on normalised time ``tau = t / T`` sampled on :data:`GRID_SIZE`
points. The measures built on it are those of :data:`mvreach.metrics.registry.AGREEMENT_MEASURES`, which
:mod:`mvreach.evaluation.trial_measures` (one trial, every measure) and :mod:`mvreach.human.fit` (many candidate
presets, the four fitted measures) both use, so the fit optimises what the validation reports.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray
from mvreach.metrics.paths import peak_fraction

__all__ = [
    "GRID_SIZE",
    "path_rmse",
    "peak_time",
    "r_squared",
    "refined_peak_time",
    "resample",
    "rigid_transform",
    "rmse",
]

#: Samples of the normalised-time grid.
GRID_SIZE = 101


def resample(t: ArrayLike, values: ArrayLike, size: int = GRID_SIZE) -> FloatArray:
    """Values (N, ...) at times t (N,) -> (size, ...) on normalised time ``tau = (t - t0) / span`` in [0, 1]."""
    times = np.asarray(t, dtype=float)
    data = np.asarray(values, dtype=float)
    tau = (times - times[0]) / (times[-1] - times[0])
    grid = np.linspace(0.0, 1.0, size)
    flat = data.reshape(data.shape[0], -1)
    return np.stack([np.interp(grid, tau, column) for column in flat.T], axis=-1).reshape((size, *data.shape[1:]))


def rmse(a: ArrayLike, b: ArrayLike) -> float:
    """Root mean square of ``a - b`` over all elements (same shape, any unit)."""
    return float(np.sqrt(np.mean((np.asarray(a, dtype=float) - np.asarray(b, dtype=float)) ** 2)))


def rigid_transform(source: ArrayLike, reference: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Rotation R (d, d) and translation t (d,) minimising ``sum |source_k R^T + t - reference_k|^2`` (Kabsch).

    ``source`` and ``reference`` are paths (M, d) sampled at the same times; ``source @ R.T + t`` is the fit.
    """
    p, r = np.asarray(source, dtype=float), np.asarray(reference, dtype=float)
    u, _, vt = np.linalg.svd((p - p.mean(axis=0)).T @ (r - r.mean(axis=0)))
    flip = np.diag([1.0] * (p.shape[1] - 1) + [float(np.sign(np.linalg.det(u @ vt)) or 1.0)])
    rotation = (u @ flip @ vt).T
    return rotation, r.mean(axis=0) - p.mean(axis=0) @ rotation.T


def path_rmse(path: ArrayLike, reference: ArrayLike, register: str = "start") -> float:
    """RMS distance between two paths (M, d) sampled at the same times.

    ``register="start"`` first translates ``path`` so that its first point is the reference's; ``"rigid"``
    applies the rotation and translation that best fit it to the reference (:func:`rigid_transform`);
    ``"none"`` compares as is.
    """
    p, r = np.asarray(path, dtype=float), np.asarray(reference, dtype=float)
    if register == "start":
        p = p - p[0] + r[0]
    elif register == "rigid":
        rotation, translation = rigid_transform(p, r)
        p = p @ rotation.T + translation
    elif register != "none":
        raise ValueError(f"register must be 'start', 'rigid' or 'none', got {register!r}")
    return float(np.sqrt(np.mean(np.sum((p - r) ** 2, axis=1))))


def r_squared(reference: ArrayLike, model: ArrayLike) -> float:
    """Coefficient of determination of ``model`` as a prediction of ``reference`` (1 = identical)."""
    ref, mod = np.asarray(reference, dtype=float), np.asarray(model, dtype=float)
    total = float(np.sum((ref - ref.mean()) ** 2))
    return 1.0 - float(np.sum((ref - mod) ** 2)) / total if total > 0.0 else float("nan")


def peak_time(profile: ArrayLike) -> float:
    """Normalised time in [0, 1] of the maximum of a profile (M,) sampled on the uniform grid
    (:func:`mvreach.metrics.peak_fraction` with ``tau_k = k / (M - 1)``)."""
    values = np.asarray(profile, dtype=float)
    return peak_fraction(np.arange(values.shape[0], dtype=float), values, values.shape[0] - 1.0)


def refined_peak_time(profile: ArrayLike) -> float:
    """:func:`peak_time` refined between grid samples by the vertex of the parabola through the three samples
    around the maximum (within half a sample of it), so that it changes continuously with the profile."""
    values = np.asarray(profile, dtype=float)
    k = int(np.argmax(values))
    shift = 0.0
    if 0 < k < values.shape[0] - 1:
        left, middle, right = values[k - 1], values[k], values[k + 1]
        curvature = left - 2.0 * middle + right
        if curvature < 0.0:
            shift = float(np.clip(0.5 * (left - right) / curvature, -0.5, 0.5))
    return float((k + shift) / (values.shape[0] - 1))
