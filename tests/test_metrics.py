"""Metrics on paths and profiles with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from mvreach import metrics


def semicircle(radius=0.2, samples=20001):
    angle = np.linspace(np.pi, 0.0, samples)
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])


def test_semicircle_area_and_deviation():
    path = semicircle()
    assert metrics.path_area(path) == pytest.approx(np.pi * 0.2**2 / 2, rel=1e-6)
    assert metrics.max_deviation_ratio(path) == pytest.approx(0.5, rel=1e-6)


def test_straight_line_has_no_area_in_3d():
    s = np.linspace(0, 1, 101)[:, None]
    path = np.array([0.1, 0.2, 0.3]) + s * np.array([0.3, -0.1, 0.2])
    assert metrics.path_area(path) == pytest.approx(0.0, abs=1e-15)
    assert metrics.max_deviation_ratio(path) == pytest.approx(0.0, abs=1e-15)


def test_s_shaped_path_lobes_add_up():
    """Two opposite half-sine lobes: area 2 * (2 A L / pi) for amplitude A over length L per lobe."""
    x = np.linspace(0.0, 2.0, 40001)
    path = np.column_stack([x, 0.1 * np.sin(np.pi * x)])
    assert metrics.path_area(path) == pytest.approx(2 * 2 * 0.1 / np.pi, rel=1e-6)


def minimum_jerk(samples=2001):
    t = np.linspace(0.0, 1.0, samples)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    return t, np.column_stack([s, 0 * s])


def test_minimum_jerk_speed_profile():
    t, path = minimum_jerk()
    speed = metrics.speed(t, path)
    assert metrics.peak_time_ratio(t, speed) == pytest.approx(0.5, abs=1e-3)
    assert metrics.peak_to_mean_speed(t, speed) == pytest.approx(1.875, rel=1e-4)
    assert metrics.peak_time_ratio(t, speed, duration=2.0) == pytest.approx(0.25, abs=1e-3)
    summary = metrics.path_metrics(t, path)
    assert summary.as_dict()["peak_to_mean_speed"] == pytest.approx(1.875, rel=1e-4)


def test_fitts_fit_recovers_a_line():
    widths = np.array([0.1, 0.05, 0.02, 0.01])
    difficulty = np.log2(2 * 0.3 / widths)
    durations = 0.2 + 0.15 * difficulty
    fit = metrics.fitts_fit(durations, 0.3, widths)
    assert fit.slope == pytest.approx(0.15)
    assert fit.intercept == pytest.approx(0.2)
    assert fit.r_squared == pytest.approx(1.0)
    noisy = durations + np.array([0.01, -0.01, 0.01, -0.01])
    assert metrics.fitts_fit(noisy, 0.3, widths).r_squared < 1.0


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: metrics.path_area(np.zeros((5, 4))), "path"),
        (lambda: metrics.path_area(np.zeros((5, 2))), "chord"),
        (lambda: metrics.speed([0, 1, 1], np.zeros((3, 2))), "increasing"),
        (lambda: metrics.speed([0, 1], np.zeros((3, 2))), "same length"),
        (lambda: metrics.fitts_fit([1, 2], 1, [0.1, 0.2]), "at least 3"),
        (lambda: metrics.fitts_fit([1, 2, 3], 1, [0.1, 0.0, 0.2]), "widths"),
        (lambda: metrics.fitts_fit([1, 2, 3], [1, 2], [0.1, 0.1, 0.2]), "amplitudes"),
        (lambda: metrics.max_deviation_ratio([[0, np.nan], [1, 1]]), "path"),
    ],
)
def test_metrics_reject_bad_input(call, match):
    with pytest.raises((ValueError, TypeError), match=match):
        call()


def test_point_speed_is_exact_on_a_uniform_and_on_a_parabolic_motion():
    """Second-order differences are exact for a quadratic path inside, first-order at the ends: p = a t^2 + v t
    gives |2 a t + v| inside, and the one-sided slopes at the two ends; uneven sample times too."""
    t = np.array([0.0, 0.1, 0.25, 0.3, 0.5, 0.55, 0.8])
    velocity, acceleration = np.array([0.3, -0.4]), np.array([0.5, 0.2])
    path = np.outer(t**2, acceleration) + np.outer(t, velocity)
    expected = np.linalg.norm(np.outer(2 * t, acceleration) + velocity, axis=1)
    ends = np.linalg.norm([(path[1] - path[0]) / t[1], (path[-1] - path[-2]) / (t[-1] - t[-2])], axis=1)
    speed = metrics.point_speed(path, t)
    np.testing.assert_allclose(speed[1:-1], expected[1:-1], rtol=1e-12)
    np.testing.assert_allclose(speed[[0, -1]], ends, rtol=1e-12)
    np.testing.assert_array_equal(metrics.speed(t, path), speed)
    uniform = np.outer(np.arange(5) * 0.01, velocity)
    np.testing.assert_allclose(metrics.point_speed(uniform, 0.01), 0.5, rtol=1e-12)


def test_peak_fraction_counts_from_the_first_sample_and_takes_the_first_maximum():
    times = np.array([2.0, 2.5, 3.0, 4.0])
    assert metrics.peak_fraction(times, np.array([0.0, 1.0, 3.0, 3.0]), 4.0) == 0.25
    assert metrics.peak_time_ratio(times, [0.0, 3.0, 1.0, 3.0]) == 0.25
    assert metrics.peak_time_ratio(times, [0.0, 1.0, 2.0, 3.0], duration=1.0) == 2.0


def test_batch_path_metrics_equal_the_single_path_measures() -> None:
    """The vectorized pass against the scalar functions, path by path (curved, S-shaped, planar and spatial)."""
    t = np.linspace(0.0, 1.2, 121)
    s = np.clip(t / 1.0, 0.0, 1.0)
    bell = 10 * s**3 - 15 * s**4 + 6 * s**5
    paths = []
    for bend, dims in ((0.0, 3), (0.05, 3), (-0.1, 3), (0.2, 3)):
        path = np.zeros((t.size, dims))
        path[:, 0] = 0.3 * bell
        path[:, 1] = bend * np.sin(np.pi * bell) + 0.02 * np.sin(2 * np.pi * bell)
        path[:, 2] = 0.1 * bell**2
        paths.append(path)
    batch = metrics.batch_path_metrics(t, np.stack(paths), duration=1.0)
    for i, path in enumerate(paths):
        speed = metrics.speed(t, path)
        expected = {
            "path_area": metrics.path_area(path),
            "max_deviation_ratio": metrics.max_deviation_ratio(path),
            "peak_time_ratio": metrics.peak_time_ratio(t, speed, 1.0),
            "peak_to_mean_speed": metrics.peak_to_mean_speed(t, speed),
        }
        for name, value in expected.items():
            assert batch[name][i] == pytest.approx(value, rel=1e-12, abs=1e-15), name
    planar = metrics.batch_path_metrics(t, np.stack(paths)[:, :, :2])
    assert planar["path_area"][2] == pytest.approx(metrics.path_area(paths[2][:, :2]), rel=1e-12)
    with pytest.raises(ValueError, match=r"paths must have shape \(B, N, 2\)"):
        metrics.batch_path_metrics(t, paths[0])
    with pytest.raises(ValueError, match="path 1"):
        metrics.batch_path_metrics(t, np.stack([paths[0], np.zeros_like(paths[0])]))


@pytest.mark.parametrize(
    "shape", [(2, 3), (131, 3), (5, 131, 2), (3, 4, 50, 1)], ids=["N=2", "one path", "batch", "two batch axes"]
)
@pytest.mark.parametrize("grid", ["step", "uniform times", "uneven times"])
def test_point_speed_is_numpy_gradient_exactly(shape: tuple[int, ...], grid: str) -> None:
    """The compiled pass uses numpy.gradient's formulas in its order of operations: the same numbers, bit for bit,
    on a scalar step, on uniform sample times (numpy's own uniformity test) and on uneven ones."""
    rng = np.random.default_rng(3)
    points = rng.standard_normal(shape)
    n = shape[-2]
    spacing = {"step": 0.01, "uniform times": np.arange(n) * 0.25, "uneven times": np.cumsum(rng.uniform(0.5, 1.5, n))}
    reference = np.linalg.norm(np.gradient(points, spacing[grid], axis=-2), axis=-1)
    np.testing.assert_array_equal(metrics.point_speed(points, spacing[grid]), reference)


def test_point_speed_needs_two_samples() -> None:
    with pytest.raises(ValueError, match=r"N >= 2"):
        metrics.point_speed(np.zeros((1, 3)), 0.01)


def test_chord_frame_is_the_projection_on_the_chord() -> None:
    """Against the same frame computed with numpy: projection and distance agree to rounding (1e-15 m on unit
    paths), and along**2 + distance**2 is the squared distance from the start (Pythagoras)."""
    rng = np.random.default_rng(4)
    paths = rng.standard_normal((7, 131, 3))
    along, distance, length = metrics.paths._chord_frame(paths)
    chord = paths[:, -1] - paths[:, 0]
    direction = chord / np.linalg.norm(chord, axis=-1)[:, None]
    relative = paths - paths[:, :1]
    expected = np.einsum("bnd,bd->bn", relative, direction)
    np.testing.assert_allclose(along, expected, rtol=0, atol=1e-14)
    np.testing.assert_allclose(along**2 + distance**2, np.sum(relative**2, axis=-1), rtol=0, atol=1e-13)
    np.testing.assert_allclose(length, np.linalg.norm(chord, axis=-1), rtol=0, atol=0)
    single = metrics.paths._chord_frame(paths[2])
    for got, batch in zip(single, (along[2], distance[2], length[2]), strict=True):
        np.testing.assert_array_equal(got, batch)


@pytest.mark.parametrize("settle", [0.0, 0.3])
@pytest.mark.parametrize("past", [3e-12, 1e-10, 7e-10])
def test_integrated_squared_jerk_of_a_motion_ending_just_past_a_sample(settle, past):
    """Issue 23, fuzzing finding 3: a duration just past a grid time left a last sample interval of ``past`` s, and
    the measure of the hand path went from about 10 to 1e9-1e11. The reference is the same reach ending on the
    grid (t_f = 0.8 s): the motions differ by ``past`` in time, so the measures agree to far better than 1e-6."""
    import mvreach as mr

    arm = mr.PlanarArm([0.35, 0.35])
    on_grid = mr.reach([0.3, 1.2], [0.9, 0.6], 0.8, sigma=0.2, settle=settle, arm=arm, rate=500.0)
    past_grid = mr.reach([0.3, 1.2], [0.9, 0.6], 0.8 + past, sigma=0.2, settle=settle, arm=arm, rate=500.0)
    expected = metrics.integrated_squared_jerk(on_grid.t, on_grid.hand)
    assert 1.0 < expected < 1e3
    assert metrics.integrated_squared_jerk(past_grid.t, past_grid.hand) == pytest.approx(expected, rel=1e-6)


# ---------------------------------------------------------------- the measures registry
def test_agreement_measures_batched_equal_one_by_one_and_the_formulas() -> None:
    """The fitted agreement measures on a batch (K, M, ...) equal each row's value and the textbook formulas."""
    from mvreach.metrics import registry

    rng = np.random.default_rng(7)
    k, m = 4, 101
    tau = np.linspace(0.0, 1.0, m)
    model = registry.GridMotion(
        rng.normal(size=(k, m, 7)),
        rng.normal(size=(k, m, 3)),
        np.sin(np.pi * tau) ** 2 + 0.1 * rng.random((k, m)),
        rng.normal(size=(k, 7)),
    )
    human = registry.GridMotion(
        rng.normal(size=(k, m, 7)),
        rng.normal(size=(k, m, 3)),
        np.sin(np.pi * tau**0.8) ** 2 + 0.0 * tau,
        rng.normal(size=(k, 7)),
    )
    human = registry.GridMotion(human.q, human.hand, np.broadcast_to(human.speed, (k, m)).copy(), human.end_q)
    batched = {name: registry.AGREEMENT_MEASURES[name].function(model, human) for name in registry.FITTED_MEASURES}
    for row in range(k):
        one_model = registry.GridMotion(model.q[row], model.hand[row], model.speed[row], model.end_q[row])
        one_human = registry.GridMotion(human.q[row], human.hand[row], human.speed[row], human.end_q[row])
        ref_speed, mod_speed = human.speed[row] / human.speed[row].max(), model.speed[row] / model.speed[row].max()
        expected = {
            "joint_rmse_deg": np.sqrt(np.mean((model.q[row] - human.q[row]) ** 2)) * 180.0 / np.pi,
            "speed_r2": 1.0 - np.sum((ref_speed - mod_speed) ** 2) / np.sum((ref_speed - ref_speed.mean()) ** 2),
            "peak_time_error": abs(tau[np.argmax(model.speed[row])] - tau[np.argmax(human.speed[row])]),
            "hand_path_rmse_mm": 1e3 * np.sqrt(np.mean(np.linalg.norm(model.hand[row] - human.hand[row], axis=1) ** 2)),
        }
        for name in registry.FITTED_MEASURES:
            single = registry.AGREEMENT_MEASURES[name].function(one_model, one_human)
            assert isinstance(single, float), name
            assert batched[name][row] == pytest.approx(single, rel=1e-12, abs=1e-12), name
            assert single == pytest.approx(expected[name], rel=1e-10, abs=1e-12), name


def test_every_measure_is_read_the_same_way() -> None:
    from mvreach.metrics.registry import AGREEMENT_MEASURES, ERROR_METRICS, MOTION_MEASURES, score

    peak = MOTION_MEASURES["peak_time_ratio"]
    assert score(peak, 0.4) == pytest.approx(0.1) and score(peak, 0.6, reference=0.7) == pytest.approx(0.1)
    assert score(AGREEMENT_MEASURES["speed_r2"], 0.9) < score(AGREEMENT_MEASURES["speed_r2"], 0.8)
    assert score(MOTION_MEASURES["squared_jerk"], 2.0) > score(MOTION_MEASURES["squared_jerk"], 1.0)
    assert "speed_r2" not in ERROR_METRICS and "joint_rmse_deg" in ERROR_METRICS
    assert [m for m, v in AGREEMENT_MEASURES.items() if v.better == "lower"] == list(ERROR_METRICS)
