"""Harris & Wolpert (1998) minimum variance on the Li-Todorov arm: Monte Carlo, speed profile, endpoint."""

from __future__ import annotations

import numpy as np
import pytest

from mvreach import metrics
from mvreach.arms import PlanarArm
from mvreach.evaluation.harris_wolpert import HarrisWolpertModel, minimum_variance_reach
from mvreach.evaluation.movement import Model, Movement
from mvreach.evaluation.movement_sets import centre_out
from mvreach.evaluation.two_link import LI_TODOROV, TwoLinkArm

SAMPLES = 2000  # Monte Carlo reaches: the standard error of the variance is ~sqrt(2 / SAMPLES) = 3 % of it


def _monte_carlo_hand(plant: TwoLinkArm, x0: np.ndarray, u: np.ndarray, dt: float, seed: int) -> np.ndarray:
    """Final hand positions (SAMPLES, 2) [m] of the nonlinear plant under u_k (1 + c xi_k), xi_k ~ N(0, I)."""
    rng = np.random.default_rng(seed)
    finals = np.empty((SAMPLES, 2))
    for sample in range(SAMPLES):
        x = x0.copy()
        for k in range(u.shape[0]):
            x = plant.step(x, u[k] * (1.0 + plant.noise * rng.standard_normal(2)), dt)
        finals[sample] = plant.hand(x[:2])
    return finals


@pytest.mark.parametrize("index", [0, 3])
def test_linearised_endpoint_variance_matches_monte_carlo(index: int) -> None:
    # noise 2 % of the command: hand SD ~0.5 mm, where the linearisation's error (relative ~c^2) is far below
    # the 3 % sampling error
    plant = TwoLinkArm(noise=0.02)
    movement = centre_out()[index]
    reach = minimum_variance_reach(plant, movement.start, movement.goal, movement.total_time)
    dt = float(reach.t[1] - reach.t[0])
    finals = _monte_carlo_hand(plant, reach.x[0], reach.u, dt, seed=1400 + index)
    squared = np.sum((finals - finals.mean(axis=0)) ** 2, axis=1)
    sample_trace = float(squared.mean() * SAMPLES / (SAMPLES - 1))  # unbiased trace of the sample covariance
    standard_error = float(squared.std(ddof=1) / np.sqrt(SAMPLES))
    print(
        f"{movement.name}: linearised {reach.endpoint_variance:.4e} m^2, Monte Carlo {sample_trace:.4e}"
        f" +- {standard_error:.1e} m^2 ({(sample_trace - reach.endpoint_variance) / standard_error:+.2f} SE)"
    )
    assert abs(sample_trace - reach.endpoint_variance) < 4.0 * standard_error
    # the covariance matrix too, entry by entry, within 4 SE of each sample moment
    centred = finals - finals.mean(axis=0)
    products = centred[:, :, None] * centred[:, None, :]
    se_matrix = products.std(axis=0, ddof=1) / np.sqrt(SAMPLES)
    assert np.all(np.abs(products.mean(axis=0) - reach.hand_covariance) < 4.0 * se_matrix)


def test_speed_profile_is_bell_shaped_and_paths_straight() -> None:
    model = HarrisWolpertModel()
    for movement in centre_out():
        trajectory = model.plan(movement)
        profile = metrics.speed(trajectory.t, trajectory.hand)
        rises = np.diff(profile) > 0.0
        peaks = int(np.sum(rises[:-1] & ~rises[1:]))
        ratio = metrics.peak_time_ratio(trajectory.t, profile, movement.total_time)
        print(
            f"{movement.name}: peak time / T {ratio:.3f}, peak / mean"
            f" {metrics.peak_to_mean_speed(trajectory.t, profile):.3f},"
            f" max deviation / chord {metrics.max_deviation_ratio(trajectory.hand):.3f}"
        )
        assert peaks == 1
        assert 0.3 < ratio < 0.7
        assert metrics.max_deviation_ratio(trajectory.hand) < 0.05


def test_mean_reaches_the_target_at_rest() -> None:
    for movement in centre_out()[::2]:
        reach = minimum_variance_reach(LI_TODOROV, movement.start, movement.goal, movement.total_time)
        hand_error = float(np.linalg.norm(reach.hand[-1] - movement.arm.fk(movement.goal)))
        print(f"{movement.name}: hand error {hand_error:.1e} m, state error {reach.endpoint_error:.1e}")
        assert hand_error < 1e-9
        assert np.all(np.abs(reach.x[-1, 2:]) < 1e-9)  # velocity and torque
        assert reach.t[-1] == pytest.approx(movement.total_time, rel=1e-12)


def test_plan_does_not_depend_on_the_noise_scale() -> None:
    # the cost is c^2 times a quadratic form with c-free weights: same commands, variance ~ c^2
    movement = centre_out()[1]
    small = minimum_variance_reach(TwoLinkArm(noise=0.05), movement.start, movement.goal, movement.total_time)
    large = minimum_variance_reach(TwoLinkArm(noise=0.2), movement.start, movement.goal, movement.total_time)
    np.testing.assert_allclose(small.u, large.u, rtol=1e-9, atol=1e-12)
    assert large.endpoint_variance == pytest.approx(16.0 * small.endpoint_variance, rel=1e-9)
    assert large.post_variance == pytest.approx(16.0 * small.post_variance, rel=1e-9)


def test_commands_are_optimal_for_the_frozen_linearisation() -> None:
    # any change of the commands that keeps the linearised endpoint fixed (null space of C) raises the variance
    from mvreach.evaluation.harris_wolpert import _weights_and_constraint

    movement = centre_out()[2]
    reach = minimum_variance_reach(LI_TODOROV, movement.start, movement.goal, movement.total_time)
    dt = float(reach.t[1] - reach.t[0])
    post_steps = round(0.5 * reach.u.shape[0])
    weights, constraint = _weights_and_constraint(LI_TODOROV, reach.x, reach.u, dt, post_steps)
    _, _, vt = np.linalg.svd(constraint)
    null = vt[6:].T
    rng = np.random.default_rng(14)
    base = float(np.sum(weights * reach.u**2))
    for _ in range(20):
        delta = (null @ rng.standard_normal(null.shape[1])).reshape(reach.u.shape)
        delta *= 0.1 * np.abs(reach.u).max() / np.abs(delta).max()
        assert float(np.sum(weights * (reach.u + delta) ** 2)) > base


def test_model_protocol_and_trajectory() -> None:
    model = HarrisWolpertModel()
    assert isinstance(model, Model)
    movement = centre_out()[0]
    trajectory = model.plan(movement)
    n = trajectory.t.shape[0]
    assert trajectory.q.shape == (n, 2) and trajectory.hand.shape == (n, 2)
    np.testing.assert_allclose(trajectory.hand, movement.arm.fk(trajectory.q), atol=1e-12)
    assert trajectory.endpoint_variance is not None and trajectory.endpoint_variance > 0.0


def test_other_lengths_and_bad_inputs() -> None:
    arm = PlanarArm([0.35, 0.35])
    start, goal = np.array([0.3, 1.6]), np.array([0.8, 1.2])
    trajectory = HarrisWolpertModel().plan(Movement("long", arm, start, goal, 0.5))
    assert np.linalg.norm(trajectory.hand[-1] - arm.fk(goal)) < 1e-9
    with pytest.raises(ValueError, match="two-link"):
        HarrisWolpertModel().plan(Movement("three", PlanarArm([0.3, 0.3, 0.2]), np.zeros(3), np.ones(3), 0.5))
    with pytest.raises(ValueError, match="post_fraction"):
        minimum_variance_reach(LI_TODOROV, start, goal, 0.5, post_fraction=0.01)


def test_minimised_cost_equals_the_forward_covariance_over_the_post_period() -> None:
    # the backward weights w (the optimiser's cost) against the forward recursion of state_covariances, run on
    # the trajectory continued at rest with zero command over the post-movement period
    from mvreach.evaluation.harris_wolpert import hand_covariances, state_covariances

    plant = LI_TODOROV
    movement = centre_out()[5]
    reach = minimum_variance_reach(plant, movement.start, movement.goal, movement.total_time)
    steps = reach.u.shape[0]
    post_steps = round(0.5 * steps)
    dt = float(reach.t[1] - reach.t[0])
    u = np.vstack([reach.u, np.zeros((post_steps, 2))])
    x = np.vstack([reach.x, np.repeat(reach.x[-1:], post_steps, axis=0)])
    traces = np.trace(hand_covariances(plant, x, state_covariances(plant, x, u, dt)), axis1=1, axis2=2)
    assert reach.post_variance == pytest.approx(float(traces[steps:].mean()), rel=1e-10)
    assert reach.endpoint_variance == pytest.approx(float(traces[steps]), rel=1e-12)
