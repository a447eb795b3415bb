"""The settling phase against finite differences and quadrature of its own velocity."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from mvreach.core.settle import (
    minimum_jerk,
    minimum_jerk_kernel,
    settle_order,
    settle_peaks,
    settle_state,
    settle_travel,
)


@pytest.mark.parametrize("v0,a0", [(1.0, -2.0), (0.5, 3.0), (1.0, -30.0), (0.0, 1.0), (-0.7, 4.0)])
def test_state_is_consistent(v0, a0):
    settle = 0.3
    order = settle_order(v0, a0, settle)
    assert order >= 2.0
    # starts with (v0, a0), ends at rest with zero acceleration
    d0, v_start, a_start = settle_state(v0, a0, settle, order, 0.0)
    d1, v_end, a_end = settle_state(v0, a0, settle, order, 1.0)
    assert d0 == 0.0 and v_start == pytest.approx(v0) and a_start == pytest.approx(a0)
    assert v_end == pytest.approx(0.0, abs=1e-15) and a_end == pytest.approx(0.0, abs=1e-12)
    # displacement is the integral of velocity; acceleration is its derivative
    for x in (0.2, 0.55, 0.9):
        expected, _ = quad(lambda y: settle_state(v0, a0, settle, order, y)[1], 0.0, x, epsabs=1e-14)
        displacement, _, acceleration = settle_state(v0, a0, settle, order, x)
        assert displacement == pytest.approx(settle * expected, rel=1e-10, abs=1e-14)
        h = 1e-6
        slope = (settle_state(v0, a0, settle, order, x + h)[1] - settle_state(v0, a0, settle, order, x - h)[1]) / (
            2 * h * settle
        )
        assert acceleration == pytest.approx(slope, rel=1e-6, abs=1e-8)
    assert settle_travel(v0, a0, settle, order) == pytest.approx(d1, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("a0", [-1.0, -10.0, -100.0])
def test_velocity_never_reverses(a0):
    v0, settle = 1.0, 0.3
    order = settle_order(v0, a0, settle)
    velocities = [settle_state(v0, a0, settle, order, x)[1] for x in np.linspace(0, 1, 1001)]
    assert min(velocities) >= 0.0


def test_hermite_case_is_the_cubic_blend():
    """Order 2 is the cubic Hermite blend: travel T (v0/2 + a0 T / 12)."""
    assert settle_order(1.0, -2.0, 0.3) == 2.0
    assert settle_travel(1.0, -2.0, 0.3, 2.0) == pytest.approx(0.3 * (0.5 - 2.0 * 0.3 / 12))
    assert settle_travel(1.0, -2.0, 0.0, 2.0) == 0.0


def test_minimum_jerk_is_the_rest_to_rest_quintic():
    """minimum_jerk is the one quintic with m(0) = 0, m(1) = 1 and zero velocity and acceleration at both ends:
    its coefficients solved here from those six conditions, its derivatives from numpy's polynomial algebra;
    the compiled kernel and the array form give the same numbers as the scalar one."""
    conditions = ((0.0, 0), (1.0, 0), (0.0, 1), (1.0, 1), (0.0, 2), (1.0, 2))  # (x, derivative order)
    rows = [[np.polynomial.Polynomial.basis(k).deriv(order)(x) for k in range(6)] for x, order in conditions]
    quintic = np.polynomial.Polynomial(np.linalg.solve(np.array(rows), [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]))
    x = np.linspace(0.0, 1.0, 37)
    values = minimum_jerk(x)
    for order, value in enumerate(values):
        np.testing.assert_allclose(value, quintic.deriv(order)(x), rtol=0, atol=1e-12)
    for point in (0.0, 0.3, 0.5, 0.91, 1.0):
        assert minimum_jerk(point) == pytest.approx(tuple(v[0] for v in minimum_jerk(np.array([point]))), abs=0)
        assert minimum_jerk_kernel(point) == minimum_jerk(point)


def test_settle_peaks_are_the_largest_values_of_the_documented_blend():
    """settle_peaks against the blend qd = (v0 (1 + c x) + a0 T x)(1 - x)^c (module docstring) on 20,001 points,
    its acceleration and jerk by central differences of that velocity (step 1e-4): equal to the sampled peaks up
    to the grid's miss of a smooth peak and the differences' error, both below 1e-6 c^2 relative (seeded random
    states, hard braking with large c included)."""
    rng = np.random.default_rng(23)
    x = np.linspace(0.0, 1.0, 20_001)
    for _ in range(40):
        v0 = float(rng.choice([0.0, 1.0, -1.0])) * rng.uniform(0.1, 2.0)
        a0 = rng.normal() * float(rng.choice([0.1, 1.0, 10.0, 100.0]))
        settle = rng.uniform(0.01, 1.0)
        c = 2.0 if v0 == 0.0 else max(2.0, 1.0 - a0 * settle / v0)

        def velocity(y, v0=v0, a0=a0, settle=settle, c=c):
            return (v0 * (1.0 + c * y) + a0 * settle * y) * np.clip(1.0 - y, 0.0, None) ** c

        h = 1e-4  # before x = 0 the formula continues smoothly (the blend's own one-sided values at t_f)
        y = x[x <= 1.0 - h]
        acceleration = (velocity(y + h) - velocity(y - h)) / (2.0 * h * settle)
        jerk = (velocity(y + h) - 2.0 * velocity(y) + velocity(y - h)) / (h * h * settle**2)
        # at x = 1: at rest, no acceleration, jerk (v0 + S x)'' (1 - x)^c = 2 (v0 + S) / T^2 for c = 2, else 0
        jerk_end = 2.0 * (3.0 * v0 + a0 * settle) / settle**2 if c == 2.0 else 0.0
        peaks = settle_peaks(v0, a0, settle)
        sampled = np.array(
            [np.abs(velocity(x)).max(), np.abs(acceleration).max(), max(np.abs(jerk).max(), abs(jerk_end))]
        )
        assert np.all(peaks >= sampled * (1.0 - 1e-6 * c * c))
        assert np.all(peaks <= sampled * (1.0 + 1e-6 * c * c))
