"""The checks of D and the lag (mvreach.core.weights): their fast paths for one motion's float64 arrays decide
as the general paths do (the same values returned, the same errors)."""

from __future__ import annotations

import numpy as np
import pytest

import mvreach.core.gains
import mvreach.core.sampling
from mvreach.core.weights import (
    MAX_LAG_RATIO,
    MIN_LAG_RATIO,
    check_lag,
    check_lag_ratio,
    check_weights,
    dimensionless_weights,
)

N = 4


def _outcome(check, *arguments):  # type: ignore[no-untyped-def]
    """(returned values, or None) and (the error's type and text, or None)."""
    try:
        return np.array(check(*arguments)), None
    except (ValueError, TypeError) as error:
        return None, (type(error), str(error))


def _same(fast, slow) -> None:  # type: ignore[no-untyped-def]
    assert (fast[1] is None) == (slow[1] is None) and fast[1] == slow[1]
    if fast[0] is not None:
        np.testing.assert_array_equal(fast[0], slow[0])


def _draws(rng: np.random.Generator, shape: tuple[int, ...], special: list[float]) -> np.ndarray:
    values = rng.uniform(0.01, 2.0, shape)
    picks = rng.random(shape) < 0.2
    values[picks] = rng.choice(special, int(picks.sum()))
    return values


def test_check_lag_of_an_array_is_that_of_the_same_values_as_a_list() -> None:
    """A list takes the general path; a float64 array of one motion (or a small batch) the fast one."""
    rng = np.random.default_rng(3)
    for _ in range(600):
        batch = None if rng.random() < 0.5 else int(rng.integers(1, 4))
        shape = (N,) if batch is None else (batch, N)
        lag = _draws(rng, shape, [0.0, -0.1, np.nan, np.inf])
        if rng.random() < 0.3:
            lag[...] = 0.0 if rng.random() < 0.5 else lag
        _same(_outcome(check_lag, lag, N, batch), _outcome(check_lag, lag.tolist(), N, batch))


def test_check_weights_of_a_lagged_motion_is_that_of_the_same_values_as_a_list() -> None:
    rng = np.random.default_rng(4)
    for _ in range(600):
        weights = _draws(rng, (3 * N,), [0.0, -1.0, np.nan, np.inf])
        lag = np.full(N, 0.1) if rng.random() < 0.8 else np.zeros(N)
        _same(_outcome(check_weights, weights, N, None, lag), _outcome(check_weights, weights.tolist(), N, None, lag))


def test_check_lag_ratio_of_a_motion_is_that_of_a_large_array() -> None:
    """Above 64 values the general path runs: the same values tiled decide the same (the first bad joint is
    the same), also at the bounds MIN_LAG_RATIO sigma and MAX_LAG_RATIO sigma and one ulp either side."""
    rng = np.random.default_rng(5)
    for _ in range(600):
        sigma = rng.uniform(0.05, 1.0, N)
        edges = np.concatenate([MIN_LAG_RATIO * sigma, MAX_LAG_RATIO * sigma])
        close = np.concatenate([edges, np.nextafter(edges, 0.0), np.nextafter(edges, np.inf), [0.0]])
        lag = sigma * rng.uniform(0.01, 10.0, N)
        picks = rng.random(N) < 0.3
        lag[picks] = rng.choice(close, int(picks.sum()))
        small = _outcome(check_lag_ratio, lag, sigma)
        large = _outcome(check_lag_ratio, np.tile(lag, 20), np.tile(sigma, 20))
        assert small[1] == large[1]


@pytest.mark.parametrize("lag", [np.full(N, 0.1), np.zeros(N)])
def test_the_fast_paths_hand_back_the_callers_arrays(lag: np.ndarray) -> None:
    assert check_lag(lag, N) is lag
    weights = np.linspace(0.5, 1.0, 3 * N) if lag.any() else np.linspace(0.5, 1.0, 2 * N)
    if lag.any():
        assert check_weights(weights, N, lag=lag) is weights


@pytest.mark.parametrize("shape", [(3,), (1, 3), (4, 3)])
@pytest.mark.parametrize("acceleration", [False, True])
def test_dimensionless_weights_are_p0_and_c0_over_any_leading_axes(shape, acceleration):
    """P0 = sigma^2 a / b and C0 = c / (a sigma^4) per joint, for one joint set (n,) or a batch (B, n); C0 is 0
    without acceleration weights. The sampler and the gains take it from here (one place of the formulas)."""
    rng = np.random.default_rng(3)
    sigma = rng.uniform(0.05, 0.5, shape)
    a, b, c = (rng.uniform(0.1, 2.0, shape) for _ in range(3))
    weights = np.concatenate([a, b, c] if acceleration else [a, b], axis=-1)
    p0, c0 = dimensionless_weights(sigma, weights)
    np.testing.assert_allclose(p0, sigma * sigma * a / b, rtol=1e-15)
    np.testing.assert_allclose(c0, c / (a * sigma**4) if acceleration else 0.0 * sigma, rtol=1e-15)
    assert p0.shape == c0.shape == shape
    assert mvreach.core.sampling.dimensionless_weights is dimensionless_weights
    if len(shape) == 1:
        gains_p0, gains_c0 = mvreach.core.gains._dimensionless_weights(sigma, weights, acceleration)
        np.testing.assert_array_equal(gains_p0, p0)
        np.testing.assert_array_equal(gains_c0, c0)  # 0 without a lag: the paper's law has no acceleration state
