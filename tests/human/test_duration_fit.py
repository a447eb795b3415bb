"""The duration fit: least squares recovers known coefficients, is deterministic, and distance matters."""

from __future__ import annotations

import numpy as np
import pytest

from mvreach.human.duration_fit import fit_duration_arrays


def _synthetic(noise: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    distance = rng.uniform(0.1, 0.6, 200)
    length = rng.uniform(0.6, 0.8, 200)
    total = np.exp(0.4) * distance**0.3 * length**1.5 * np.exp(noise * rng.standard_normal(200))
    return distance, length, total


def test_recovers_known_coefficients() -> None:
    model = fit_duration_arrays(*_synthetic())
    assert model.intercept == pytest.approx(0.4, abs=1e-10)
    assert model.distance_exponent == pytest.approx(0.3, abs=1e-10)
    assert model.arm_length_exponent == pytest.approx(1.5, abs=1e-10)
    assert model.provenance["objective"]["train_median_relative_error"] < 1e-10


def test_against_normal_equations_with_noise() -> None:
    d, arm, t = _synthetic(noise=0.1)
    design = np.column_stack([np.ones_like(t), np.log(d), np.log(arm)])
    reference = np.linalg.solve(design.T @ design, design.T @ np.log(t))  # independent: the normal equations
    model = fit_duration_arrays(d, arm, t)
    fitted = [model.intercept, model.distance_exponent, model.arm_length_exponent]
    np.testing.assert_allclose(fitted, reference, rtol=1e-9)
    assert model.distance_range == (d.min(), d.max()) and model.reference_arm_length == np.median(arm)


def test_deterministic() -> None:
    first, second = fit_duration_arrays(*_synthetic(0.1)), fit_duration_arrays(*_synthetic(0.1))
    assert first.as_dict() == second.as_dict()


def test_a_model_that_ignores_distance_fails() -> None:
    d, arm, t = _synthetic()
    with_distance = fit_duration_arrays(d, arm, t)
    without = fit_duration_arrays(d, arm, t, features=("arm_length",))
    assert without.distance_exponent == 0.0
    error = [np.median([abs(m.total_time(di, li) - ti) / ti for di, li, ti in zip(d, arm, t, strict=True)])
             for m in (with_distance, without)]  # fmt: skip
    assert error[0] < 1e-10 < 0.05 < error[1]


def test_bad_input() -> None:
    d, arm, t = _synthetic()
    with pytest.raises(ValueError, match="unknown feature 'speed'"):
        fit_duration_arrays(d, arm, t, features=("speed",))
    with pytest.raises(ValueError, match="one length >= 3"):
        fit_duration_arrays(d[:2], arm[:2], t[:2])
    with pytest.raises(ValueError, match="finite and > 0"):
        fit_duration_arrays(np.r_[0.0, d[1:]], arm, t)
