"""The comparison framework: runner output, measures against mvreach.metrics, the "mvreach loses" lines."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest
from click.testing import CliRunner

from mvreach import metrics
from mvreach.arms import PlanarArm
from mvreach.evaluation.model_comparison import losses, run_comparison
from mvreach.evaluation.movement import Movement, Trajectory
from mvreach.evaluation.movement_sets import RADIUS, centre_out, paper_planar
from mvreach.evaluation.mvreach_models import MvreachModel
from mvreach.evaluation.reference_models import MinimumJerkJointModel, RuckigModel, ruckig_rest_to_rest
from mvreach.evaluation.scoring import MEASURES, measure_trajectory


def _small_set() -> dict[str, tuple[Movement, ...]]:
    return {"tiny": centre_out()[:2]}


def test_runner_writes_every_measure(tmp_path: object) -> None:
    models = (MvreachModel("mvreach_paper", sigma=0.2), MinimumJerkJointModel(), RuckigModel())
    result = run_comparison(tmp_path, models=models, sets=_small_set(), repeats=2, progress=False)  # type: ignore[arg-type]
    names = {path.name for path in result.files}
    assert names == {"compare.json", "compare.md", "compare_tiny.png"}
    data = json.loads((tmp_path / "compare.json").read_text())  # type: ignore[operator]
    assert data["models"] == ["mvreach_paper", "minimum_jerk_joint", "ruckig"]
    assert len(data["rows"]) == 6
    for row in data["rows"]:
        assert row["error"] is None
        assert set(row["measures"]) == {m.name for m in MEASURES}
        defined = {k for k, v in row["measures"].items() if v is not None}
        expected = {m.name for m in MEASURES} - ({"endpoint_variance"} if row["model"] != "mvreach_paper" else set())
        assert defined == expected
        assert row["measures"]["runtime"] > 0.0
    text = (tmp_path / "compare.md").read_text()  # type: ignore[operator]
    assert "## tiny" in text and "| mvreach_paper |" in text and "mvreach loses on" in text
    png = (tmp_path / "compare_tiny.png").read_bytes()  # type: ignore[operator]
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_measures_agree_with_metrics_on_minimum_jerk() -> None:
    """Minimum jerk per joint: every measure equals mvreach.metrics on the same samples, and the closed forms."""
    movement = paper_planar()[0]
    trajectory = MinimumJerkJointModel().plan(movement)
    values = measure_trajectory(movement, trajectory)
    profile = metrics.speed(trajectory.t, trajectory.hand)
    assert values["straightness"] == metrics.max_deviation_ratio(trajectory.hand)
    assert values["peak_time_ratio"] == metrics.peak_time_ratio(trajectory.t, profile, movement.total_time)
    assert values["peak_to_mean_speed"] == metrics.peak_to_mean_speed(trajectory.t, profile)
    assert values["squared_jerk"] == metrics.integrated_squared_jerk(trajectory.t, trajectory.hand)
    assert values["endpoint_error"] == pytest.approx(0.0, abs=1e-12)
    assert values["endpoint_variance"] is None


def test_straight_line_closed_forms() -> None:
    """A straight minimum-jerk hand line of length L over T: ratios 0, 0.5, 1.875 and jerk 720 L^2 / T^5."""
    arm = PlanarArm(np.array([0.3, 0.33]))
    duration, length = 0.5, 0.2
    t = np.linspace(0.0, duration, 2001)
    tau = t / duration
    s = length * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    hand = np.column_stack([s, np.full_like(s, 0.4)])
    trajectory = Trajectory(t, np.zeros((t.size, 2)), hand, 1e-6)
    movement = Movement("line", arm, np.zeros(2), np.zeros(2), duration)
    values = measure_trajectory(movement, trajectory)
    assert values["straightness"] == pytest.approx(0.0, abs=1e-12)
    assert values["peak_time_ratio"] == pytest.approx(0.5, abs=1.0 / 2000)
    assert values["peak_to_mean_speed"] == pytest.approx(1.875, rel=1e-5)
    # three passes of differences, one-sided at the ends: 0.6 % low at 2000 steps
    assert values["squared_jerk"] == pytest.approx(720 * length**2 / duration**5, rel=1e-2)
    assert values["endpoint_variance"] == 1e-6


def test_integrated_squared_jerk_cubic() -> None:
    """x = c t^3 / 6 has jerk c: the measure is c^2 (t_N - t_1), smoothly uneven samples too."""
    u = np.linspace(0.0, 1.0, 401)
    t = u + 0.1 * np.sin(2 * np.pi * u) / (2 * np.pi)  # monotone warp, spacing 0.9-1.1 x
    c = 2.5
    path = np.column_stack([c * t**3 / 6, np.zeros_like(t)])
    assert metrics.integrated_squared_jerk(t, path) == pytest.approx(c**2, rel=1e-2)
    with pytest.raises(ValueError, match="N >= 4"):
        metrics.integrated_squared_jerk(t[:3], path[:3])


@dataclass(frozen=True)
class _Wobbly:
    """A deliberately bad model: minimum jerk per joint plus a sideways bump of the hand (not straight)."""

    name: str = "wobbly"
    bump: float = 0.05

    def plan(self, movement: Movement) -> Trajectory:
        base = MinimumJerkJointModel().plan(movement)
        tau = base.t / movement.total_time
        hand = base.hand.copy()
        hand[:, 1] += self.bump * np.sin(np.pi * np.clip(tau, 0.0, 1.0))
        return Trajectory(base.t, base.q, hand, None)


def test_losses_named_when_worse(tmp_path: object) -> None:
    """mvreach beside a model that is worse on straightness and better on runtime: only the latter is a loss."""
    table = {
        "mvreach_paper": {"straightness": 0.05, "runtime": 0.01, "peak_time_ratio": 0.52},
        "other": {"straightness": 0.10, "runtime": 0.001, "peak_time_ratio": 0.45},
    }
    found = {loss.measure: loss for loss in losses(table)}  # type: ignore[arg-type]
    assert set(found) == {"runtime"}
    assert found["runtime"].best_model == "other"
    # the wobbly model is worse than mvreach on straightness (no loss there); minimum jerk has a bell (a loss)
    models = (MvreachModel("mvreach_auto", sigma="auto"), _Wobbly(), _Wobbly("smooth", bump=0.0))
    result = run_comparison(tmp_path, models=models, sets=_small_set(), repeats=1, progress=False, figures=False)  # type: ignore[arg-type]
    text = (tmp_path / "compare.md").read_text()  # type: ignore[operator]
    line = next(item for item in text.splitlines() if item.startswith("mvreach loses on"))
    assert "runtime (best " in line
    medians = result.medians["tiny"]
    assert medians["wobbly"]["straightness"] > medians["mvreach_auto"]["straightness"]  # type: ignore[operator]
    assert "straightness" not in line
    assert "peak_to_mean_speed (best smooth" in line


def test_ruckig_time_optimal_equals_duration() -> None:
    """The time-scaled limits make Ruckig's time-optimal duration T itself (no minimum_duration needed)."""
    ruckig = pytest.importorskip("ruckig")
    movement = centre_out()[3]
    model = RuckigModel()
    velocity, acceleration, jerk = model.limits(movement)
    optimum = ruckig_rest_to_rest(ruckig, movement, velocity, acceleration, jerk, None)
    assert optimum.duration == pytest.approx(movement.total_time, rel=1e-9)
    trajectory = model.plan(movement)
    assert np.all(np.abs(np.gradient(trajectory.q, trajectory.t, axis=0)) <= velocity * (1 + 1e-2))


def test_centre_out_geometry() -> None:
    movements = centre_out()
    assert len(movements) == 8
    hands = np.array([m.arm.fk(m.goal) for m in movements])
    centre = movements[0].arm.fk(movements[0].start)
    np.testing.assert_allclose(centre, [0.0, 0.45], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(hands - centre, axis=1), RADIUS, atol=1e-12)


def test_cli_compare_help() -> None:
    from mvreach.cli import main

    result = CliRunner().invoke(main, ["compare", "--help"])
    assert result.exit_code == 0 and "--out" in result.output
