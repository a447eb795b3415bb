"""The terminal weights D of the cost (12) and their documented defaults, and the lag of the smooth-onset law."""

from __future__ import annotations

import functools
import math
from typing import TypeGuard

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array, count, per_joint

#: Default velocity weight d_{n+i} relative to the position weight d_i = 1. The paper calls D arbitrary;
#: this value is chosen in README "Modeling choices": with sigma in (0, 0.5] and t_f around 0.5-1.5 s it
#: gives single-peaked, bell-shaped joint speeds that peak near mid-movement instead of early.
DEFAULT_VELOCITY_WEIGHT = 0.1


def default_weights(n_joints: int) -> FloatArray:
    """``diag(D)`` of shape (2n,): position weights 1, velocity weights :data:`DEFAULT_VELOCITY_WEIGHT`.

    ``n_joints`` is an integer n >= 1 (``TypeError`` / ``ValueError`` naming it otherwise).
    """
    n_joints = count("n_joints", n_joints, minimum=1)
    return np.concatenate([np.ones(n_joints), np.full(n_joints, DEFAULT_VELOCITY_WEIGHT)])


@functools.lru_cache(maxsize=64)
def shared_default_weights(n_joints: int) -> FloatArray:
    """:func:`default_weights`, one read-only array per joint count (check_weights hands it out)."""
    values = default_weights(n_joints)
    values.flags.writeable = False
    return values


def check_weights(
    weights: ArrayLike | None, n_joints: int, batch: int | None = None, lag: FloatArray | None = None
) -> FloatArray:
    """``diag(D)`` as (2n,) or, with ``batch``, broadcast to (B, 2n); positions first, all > 0.

    With a positive ``lag`` [s] ((n,) or (B, n), from :func:`check_lag`) the state has accelerations too and D
    is returned as (3n,) / (B, 3n): position weights, velocity weights, acceleration weights. With a lag the
    velocity weight d_{n+i} applies to ``qd + lag qdd``, the velocity the joint keeps once the lag has passed,
    and the acceleration weight d_{2n+i} >= 0 to ``qdd`` itself (docs/lag_law.md, section 2). Given as (2n,),
    the acceleration weights are 0: the cost is then the paper's in the limit lag -> 0, with no boundary
    layer at t_f.
    """
    if weights is None and batch is None and (lag is None or lag.size <= 64 and max(lag.ravel().tolist()) <= 0.0):
        return shared_default_weights(n_joints)  # the common case (a single motion, no lag), at once
    if batch is None and lag is not None and lag.size <= 64 and plain_vector(weights, (3 * n_joints,)):
        # all 3n weights of one lagged motion (a preset's, a controller's): the checks below in floats
        values = weights.tolist()
        if min(values[: 2 * n_joints]) > 0.0 and min(values) >= 0.0 and all(map(math.isfinite, values)):
            if min(lag.ravel().tolist()) > 0.0:
                return weights
    lagged = lag is not None and bool((lag > 0.0).any())
    sizes = (2 * n_joints, 3 * n_joints) if lagged else (2 * n_joints,)
    if weights is None:
        values = shared_default_weights(n_joints)
    else:
        values = as_float_array("weights", weights)
        if values.shape[-1:] not in [(size,) for size in sizes] or values.ndim > (1 if batch is None else 2):
            shapes = " or ".join(f"({size},)" + ("" if batch is None else f" / (B, {size})") for size in sizes)
            what = "positions, velocities, then accelerations (lag > 0)" if lagged else "positions first"
            extra = "" if lagged else "; acceleration weights (3n) need lag > 0"
            raise ValueError(f"weights must be diag(D) with shape {shapes}, {what}, got shape {values.shape}{extra}")
        if np.any(values[..., : 2 * n_joints] <= 0.0) or np.any(values < 0.0):
            raise ValueError(
                f"weights must be > 0 for positions and velocities (and >= 0 for accelerations), got {values}"
            )
    if lagged and values.shape[-1] == 2 * n_joints:
        assert lag is not None
        acceleration = np.zeros(np.broadcast_shapes(values[..., :n_joints].shape, lag.shape))
        leading = np.broadcast_shapes(values.shape[:-1], acceleration.shape[:-1])
        values = np.concatenate(
            [np.broadcast_to(values, (*leading, 2 * n_joints)), np.broadcast_to(acceleration, (*leading, n_joints))],
            axis=-1,
        )
    size = values.shape[-1]
    if batch is not None:
        values = values[None] if batch == 1 and values.ndim == 1 else np.broadcast_to(values, (batch, size))
    return np.ascontiguousarray(values)


def plain_vector(value: object, shape: tuple[int, ...]) -> TypeGuard[FloatArray]:
    """Whether ``value`` is a C-contiguous float64 array of ``shape`` with at most 64 values: the one test of the
    fast paths that take one motion's (or a controller's) settings as they are."""
    return (
        type(value) is np.ndarray
        and value.dtype == np.float64
        and value.shape == shape
        and value.size <= 64
        and value.flags.c_contiguous
    )


def check_lag(lag: ArrayLike, n_joints: int, batch: int | None = None) -> FloatArray:
    """Lag [s] of the smooth-onset law as (n,) or, with ``batch``, (B, n).

    A scalar or one value per joint, each >= 0; either every joint has lag 0 (the paper's law) or every joint
    has lag > 0 (the lagged law of docs/lag_law.md): a motion does not mix the two.
    """
    shape = (n_joints,) if batch is None else (batch, n_joints)
    if isinstance(lag, float | int) and lag == 0 and not isinstance(lag, bool):  # the paper's law, fast
        return np.zeros(shape)
    if plain_vector(lag, shape):  # one checked motion's lags, e.g. a controller's: the rules below in floats
        values = lag.ravel().tolist()
        if all(map(math.isfinite, values)) and (min(values) > 0.0 or max(values) == 0.0 == min(values)):
            return lag
    array = per_joint("lag", lag, n_joints, batch)
    if (array < 0.0).any():
        raise ValueError(f"lag must be >= 0 [s] for every joint, got {array}")
    zero = array == 0.0
    if (zero.any(axis=-1) & ~zero.all(axis=-1)).any():
        raise ValueError(f"lag must be 0 for every joint or > 0 for every joint of a motion, got {array}")
    return np.ascontiguousarray(array, dtype=np.float64)


#: Smallest accepted lag relative to sigma. Below it the lag law's integration step (which shrinks with
#: lag / sigma) makes it needlessly slow, and it is within about 1e-4 of the amplitude of the paper's law
#: (first-order convergence, docs/lag_law.md section 6): use lag = 0 there.
MIN_LAG_RATIO = 1e-3
#: Largest accepted lag / sigma.
MAX_LAG_RATIO = 1e4


def check_lag_ratio(lag: FloatArray, sigma: FloatArray) -> None:
    """ValueError naming ``lag`` where ``0 < lag < MIN_LAG_RATIO * sigma`` or ``lag > MAX_LAG_RATIO * sigma``
    (arrays of one shape)."""
    if lag.size <= 64:  # a motion's few joints: the usual all-clear in floats
        pairs = zip(lag.ravel().tolist(), sigma.ravel().tolist(), strict=True)
        if all(
            lag_j == 0.0 or lag_j <= MAX_LAG_RATIO * s_j and not lag_j < MIN_LAG_RATIO * s_j for lag_j, s_j in pairs
        ):
            return
    positive = lag > 0.0
    if not positive.any():
        return
    long = positive & ~(lag <= MAX_LAG_RATIO * sigma)
    if long.any():
        raise ValueError(
            f"lag must be at most {MAX_LAG_RATIO:g} x sigma, got lag {lag[long].max():g} s for sigma "
            f"{sigma[long][np.argmax(lag[long])]:g}: beyond it the lag law's Riccati states are not reliable "
            "(see README, Failure modes) and the joint barely moves before t_f"
        )
    short = positive & (lag < MIN_LAG_RATIO * sigma)
    if short.any():
        raise ValueError(
            f"lag must be 0 or at least {MIN_LAG_RATIO:g} x sigma, got lag {lag[short].min():g} s for sigma "
            f"{sigma[short][np.argmin(lag[short])]:g}: so short a lag is the paper's law to within about 1e-4 of "
            "the amplitude; use lag=0"
        )


def dimensionless_weights(sigma: FloatArray, weights: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The dimensionless weights of every joint: P0 = sigma^2 a / b and C0 = c / (a sigma^4), shape (..., n), from
    sigma (..., n) and ``diag(D)`` (..., 2n | 3n) with position weights a, velocity weights b and acceleration
    weights c (the lag law's); C0 is 0 without acceleration weights. The one place of these formulas (compiled
    kernels that need P0 repeat its operations in its order, so they get its bits)."""
    n_joints = sigma.shape[-1]
    p0 = sigma**2 * weights[..., :n_joints] / weights[..., n_joints : 2 * n_joints]
    c0 = p0 * 0.0
    if weights.shape[-1] == 3 * n_joints:
        c0 = weights[..., 2 * n_joints :] / (weights[..., :n_joints] * sigma**4)
    return p0, c0
