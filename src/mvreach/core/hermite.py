"""The one cubic Hermite evaluator of the core: a value and its slope between two nodes.

Given values ``y0``, ``y1`` and slopes ``d0``, ``d1`` (per unit of the variable) at two nodes ``h`` apart, the
cubic Hermite polynomial at the fraction ``x`` in [0, 1] of the interval is

    y(x) = h00 y0 + h10 h d0 + h01 y1 + h11 h d1,
    h00 = (1 + 2x)(1 - x)^2,  h10 = x (1 - x)^2,  h01 = x^2 (3 - 2x),  h11 = x^2 (x - 1),

accurate to O(h^4) for a smooth function (O(h^3) for its slope). The gains between grid times
(:mod:`mvreach.core.law`), the banked curves between rows (:mod:`mvreach.core.universal`) and the Riccati
coefficients at the midpoint of a motion's Runge-Kutta step (:mod:`mvreach.core.profile`) all use it. The
functions take floats or numpy arrays (broadcast); the ``_kernel`` versions are the same functions compiled
for the numba kernels.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numba as nb

from mvreach._checks import FloatArray

Value = TypeVar("Value", float, FloatArray)


def cubic_hermite(y0: Value, d0: Value, y1: Value, d1: Value, h: Value, x: Value) -> Value:
    """The cubic Hermite interpolant at the fraction ``x`` of an interval of length ``h`` (module docstring)."""
    h00, h10 = (1.0 + 2.0 * x) * (1.0 - x) ** 2, x * (1.0 - x) ** 2
    h01, h11 = x * x * (3.0 - 2.0 * x), x * x * (x - 1.0)
    return h00 * y0 + h10 * h * d0 + h01 * y1 + h11 * h * d1


def cubic_hermite_slope(y0: Value, d0: Value, y1: Value, d1: Value, h: Value, x: Value) -> Value:
    """The slope (per unit of the variable) of :func:`cubic_hermite` at ``x``."""
    g00, g10 = 6.0 * x * (x - 1.0) / h, (1.0 - x) * (1.0 - 3.0 * x)
    g01, g11 = -6.0 * x * (x - 1.0) / h, x * (3.0 * x - 2.0)
    return g00 * y0 + g10 * d0 + g01 * y1 + g11 * d1


def cubic_hermite_weights(h: float, x: float) -> tuple[float, float, float, float]:
    """The weights (h00, h10 h, h01, h11 h) of :func:`cubic_hermite` at ``x``, for several quantities
    interpolated at one point: y(x) = w0 y0 + w1 d0 + w2 y1 + w3 d1."""
    return (1.0 + 2.0 * x) * (1.0 - x) ** 2, x * (1.0 - x) ** 2 * h, x * x * (3.0 - 2.0 * x), x * x * (x - 1.0) * h


def quintic_hermite_weights(h: float, x: float) -> tuple[float, float, float, float, float, float]:
    """The weights of the quintic Hermite interpolant at the fraction ``x`` of an interval of length ``h``, from the
    values, slopes and second derivatives at both nodes: y(x) = w0 y0 + w1 d0 + w2 dd0 + w3 y1 + w4 d1 + w5 dd1,
    accurate to O(h^6) for a smooth function."""
    x2 = x * x
    x3 = x2 * x
    h0 = 1.0 - x3 * (10.0 - x * (15.0 - 6.0 * x))
    h1 = x - x3 * (6.0 - x * (8.0 - 3.0 * x))
    h2 = 0.5 * x2 * (1.0 - x) ** 3
    h4 = -x3 * (4.0 - x * (7.0 - 3.0 * x))
    h5 = 0.5 * x3 * (1.0 - x) ** 2
    return h0, h1 * h, h2 * h * h, 1.0 - h0, h4 * h, h5 * h * h


#: :func:`quintic_hermite_weights` compiled for the numba kernels.
quintic_hermite_weights_kernel: Callable[..., tuple[float, float, float, float, float, float]] = nb.njit(
    cache=True, inline="always"
)(quintic_hermite_weights)
#: :func:`cubic_hermite_weights` compiled for the numba kernels.
cubic_hermite_weights_kernel: Callable[..., tuple[float, float, float, float]] = nb.njit(cache=True, inline="always")(
    cubic_hermite_weights
)
#: :func:`cubic_hermite` compiled for the numba kernels (floats).
cubic_hermite_kernel: Callable[..., float] = nb.njit(cache=True, inline="always")(cubic_hermite)
#: :func:`cubic_hermite_slope` compiled for the numba kernels (floats).
cubic_hermite_slope_kernel: Callable[..., float] = nb.njit(cache=True, inline="always")(cubic_hermite_slope)
