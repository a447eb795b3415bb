"""iLQG on the Li-Todorov arm: monotone cost, adjoint gradient, Todorov & Li's qualitative results."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest

from mvreach import metrics
from mvreach.evaluation.ilqg import IlqgModel, cost, cost_gradient, expected_cost, solve_ilqg
from mvreach.evaluation.movement import Model, Movement
from mvreach.evaluation.two_link import LI_TODOROV

RNG_SEED = 20050608
START = np.array([np.pi / 4, np.pi / 2])  # Li & Todorov's initial posture (shoulder 45 deg, elbow 90 deg)
DURATION = 0.35  # [s]
DISTANCE = 0.1  # [m], centre-out reach amplitude


def _centre_out() -> list[Movement]:
    """Eight 10 cm centre-out reaches from START, goals solved on the elbow-down branch."""
    arm = LI_TODOROV.arm()
    centre = LI_TODOROV.hand(START)
    movements = []
    for angle in range(0, 360, 45):
        target = centre + DISTANCE * np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle))])
        q = START.copy()
        for _ in range(50):  # Newton on the hand position
            q = q + np.linalg.solve(LI_TODOROV.hand_jacobian(q), target - LI_TODOROV.hand(q))
        movements.append(Movement(f"centre_out_{angle:03d}", arm, START.copy(), q, DURATION))
    return movements


MOVEMENTS = _centre_out()


@pytest.fixture(scope="module")
def plans() -> list[tuple[Movement, object]]:
    model = IlqgModel()
    return [(m, model.plan(m)) for m in MOVEMENTS]


def test_cost_decreases_monotonically_and_converges() -> None:
    for movement in MOVEMENTS[::3]:
        x0 = np.concatenate([movement.start, np.zeros(4)])
        result = solve_ilqg(x0, LI_TODOROV.hand(movement.goal), DURATION, tolerance=1e-10)
        assert result.converged
        assert result.iterations >= 3
        assert np.all(np.diff(result.costs) < 0.0)
        # converged well below the zero-command cost w_p |p* - p0|^2 = 0.01
        assert result.costs[-1] < 0.01 * result.costs[0]


def test_gradient_matches_central_differences() -> None:
    """Adjoint gradient vs central differences (h = 1e-5 N m: truncation ~h^2, rounding ~eps J / h ~ 1e-13)."""
    rng = np.random.default_rng(RNG_SEED)
    x0 = np.concatenate([START, rng.normal(0.0, 0.5, 2), rng.normal(0.0, 0.2, 2)])
    target = LI_TODOROV.hand(START) + np.array([0.05, 0.08])
    u = rng.normal(0.0, 1.0, (35, 2))
    grad = cost_gradient(u, x0, target, 0.01)
    h = 1e-5
    fd = np.zeros_like(u)
    for index in np.ndindex(*u.shape):
        step = np.zeros_like(u)
        step[index] = h
        fd[index] = (cost(u + step, x0, target, 0.01) - cost(u - step, x0, target, 0.01)) / (2 * h)
    assert np.linalg.norm(grad - fd) <= 1e-6 * np.linalg.norm(fd)


def test_straight_paths_and_bell_shaped_speed(plans: list[tuple[Movement, object]]) -> None:
    for movement, plan in plans:
        target = LI_TODOROV.hand(movement.goal)
        assert np.linalg.norm(plan.hand[-1] - target) < 2e-3  # [m], 2 % of the amplitude
        assert metrics.max_deviation_ratio(plan.hand) < 0.1
        v = metrics.speed(plan.t, plan.hand)
        peaks = np.flatnonzero((v[1:-1] > v[:-2]) & (v[1:-1] >= v[2:])) + 1
        assert peaks.size == 1, movement.name
        assert 0.4 <= metrics.peak_time_ratio(plan.t, v, DURATION) <= 0.65
        assert 1.5 <= metrics.peak_to_mean_speed(plan.t, v) <= 2.1
        assert v[-1] < 0.1 * v.max()


def test_plan_is_a_trajectory(plans: list[tuple[Movement, object]]) -> None:
    assert isinstance(IlqgModel(), Model)
    movement, plan = plans[0]
    n = round(DURATION / 0.01)
    assert plan.t.shape == (n + 1,) and plan.q.shape == (n + 1, 2) and plan.hand.shape == (n + 1, 2)
    assert plan.t[0] == 0.0 and plan.t[-1] == pytest.approx(DURATION)
    np.testing.assert_allclose(plan.q[0], movement.start)
    np.testing.assert_allclose(plan.hand, movement.arm.fk(plan.q), atol=1e-14)
    assert plan.endpoint_variance is not None and plan.endpoint_variance > 0.0


def test_endpoint_variance_matches_monte_carlo() -> None:
    """Closed-loop linearised covariance vs Monte Carlo of the nonlinear closed loop, within 4 standard errors."""
    movement = MOVEMENTS[1]
    model = IlqgModel()
    result = model.solve(movement)
    rng = np.random.default_rng(RNG_SEED)
    samples = 2000
    dt = result.t[1]
    x = np.tile(result.x[0], (samples, 1))
    gain_noise = LI_TODOROV.noise
    for k in range(result.u.shape[0]):
        u = result.u[k] + (x - result.x[k]) @ result.gains[k].T
        u = u * (1.0 + gain_noise * rng.normal(size=u.shape))
        x = np.array([LI_TODOROV.step(xi, ui, dt) for xi, ui in zip(x, u, strict=True)])
    hand = LI_TODOROV.hand(x[:, :2])
    squared = np.sum((hand - hand.mean(axis=0)) ** 2, axis=1)
    estimate, error = squared.mean(), squared.std(ddof=1) / np.sqrt(samples)
    assert abs(estimate - result.endpoint_variance) < 4.0 * error


def test_noise_aware_controller_beats_noise_blind_one() -> None:
    """The backward pass's noise terms pay: at noise 0.5 the iLQG controller's expected cost is lower than that
    of the controller optimised for the noise-free arm (by 6-19 % on these reaches; 3 % asserted)."""
    noisy, blind = replace(LI_TODOROV, noise=0.5), replace(LI_TODOROV, noise=0.0)
    for movement in MOVEMENTS[:3]:
        x0 = np.concatenate([movement.start, np.zeros(4)])
        target = LI_TODOROV.hand(movement.goal)
        aware = solve_ilqg(x0, target, DURATION, plant=noisy, tolerance=1e-10)
        naive = solve_ilqg(x0, target, DURATION, plant=blind, tolerance=1e-10)
        naive_cost, _ = expected_cost(naive.x, naive.u, naive.gains, target, aware.t[1], plant=noisy)
        assert aware.costs[-1] < 0.97 * naive_cost


def test_converged_controls_are_stationary_for_the_expected_cost() -> None:
    """With the noise terms of the backward pass, the converged controls make the expected cost (gains fixed)
    stationary: its central-difference gradient is < 5 % of the noise-free cost's (measured 0.7 %; 680 % if the
    noise term of g is dropped). The rest is the second-order dynamics that iLQG neglects."""
    noisy = replace(LI_TODOROV, noise=0.5)
    movement = MOVEMENTS[1]
    x0 = np.concatenate([movement.start, np.zeros(4)])
    target = LI_TODOROV.hand(movement.goal)
    result = solve_ilqg(x0, target, DURATION, plant=noisy, tolerance=1e-12)
    dt = result.t[1]

    def value(u: np.ndarray) -> float:
        x = np.empty((u.shape[0] + 1, 6))
        x[0] = x0
        for k in range(u.shape[0]):
            x[k + 1] = noisy.step(x[k], u[k], dt)
        return expected_cost(x, u, result.gains, target, dt, plant=noisy)[0]

    h = 1e-5
    grad = np.zeros_like(result.u)
    for index in np.ndindex(*result.u.shape):
        step = np.zeros_like(result.u)
        step[index] = h
        grad[index] = (value(result.u + step) - value(result.u - step)) / (2 * h)
    deterministic = cost_gradient(result.u, x0, target, dt, plant=noisy)
    assert np.linalg.norm(grad) < 0.05 * np.linalg.norm(deterministic)


def test_noise_raises_endpoint_variance() -> None:
    movement = MOVEMENTS[0]
    low = IlqgModel(plant=replace(LI_TODOROV, noise=0.1)).plan(movement).endpoint_variance
    high = IlqgModel(plant=replace(LI_TODOROV, noise=0.4)).plan(movement).endpoint_variance
    assert low is not None and high is not None
    assert high > 2.0 * low


def test_runtime_per_reach_is_reported(capsys: pytest.CaptureFixture[str]) -> None:
    """The bound is on this process's CPU time, which other work on a busy machine does not stretch (the wall
    time, printed, does stretch)."""
    model = IlqgModel()
    times, cpu_times = [], []
    for movement in MOVEMENTS[:3]:
        for _ in range(3):
            start, cpu_start = time.perf_counter(), time.process_time()
            model.plan(movement)
            times.append(time.perf_counter() - start)
            cpu_times.append(time.process_time() - cpu_start)
    median = float(np.median(times))
    with capsys.disabled():
        print(f"\niLQG runtime per reach (median of {len(times)}): {1e3 * median:.1f} ms")
    assert float(np.median(cpu_times)) < 5.0


def test_rejects_non_two_link_arm() -> None:
    from mvreach import PlanarArm

    movement = Movement("bad", PlanarArm([0.3, 0.3, 0.2]), np.zeros(3), np.ones(3), 0.3)
    with pytest.raises(ValueError, match="two-link"):
        IlqgModel().plan(movement)
