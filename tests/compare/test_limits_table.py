"""The limits table of ``mvreach compare``: mvreach's natural motion (duration=None) beside Ruckig's time-optimal
one under the same velocity / acceleration / jerk limits."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from mvreach.evaluation.comparison_report import write_markdown
from mvreach.evaluation.limits_comparison import (
    DEFAULT_LIMITS,
    LIMIT_COLUMNS,
    LimitedMvreach,
    Limits,
    TimeOptimalRuckig,
    duration_ratios,
    limited_medians,
    run_limited,
)
from mvreach.evaluation.model_comparison import run_comparison
from mvreach.evaluation.model_set import default_models, missing_default_models
from mvreach.evaluation.movement import Movement
from mvreach.evaluation.movement_sets import centre_out, paper_planar
from mvreach.evaluation.reference_models import MinimumJerkJointModel
from mvreach.evaluation.scoring import measure_trajectory

MOVEMENTS = (*centre_out()[:3:2], *paper_planar()[:2])


def _derivative_means(t: np.ndarray, q: np.ndarray, order: int) -> np.ndarray:
    """order! times the divided differences of q on t (uneven steps too): each a weighted mean of the order-th
    derivative over its samples' span (Hermite-Genocchi), so its magnitude is at most the derivative's peak."""
    values = q
    for k in range(1, order + 1):
        values = (values[1:] - values[:-1]) / (t[k:] - t[:-k])[:, None]
    return values * math.factorial(order)


def _check_limits(t: np.ndarray, q: np.ndarray, bound: np.ndarray) -> np.ndarray:
    """Largest |derivative mean| / limit per kind (3,), independent of the models' own derivatives."""
    return np.array([(np.abs(_derivative_means(t, q, k)).max(axis=0) / bound[k - 1]).max() for k in (1, 2, 3)])


def test_rows_exist_in_the_report(tmp_path: Path) -> None:
    """run_comparison writes the limits table: the mvreach rows and Ruckig's, in compare.md and compare.json."""
    pytest.importorskip("ruckig")
    sets = {"tiny": MOVEMENTS[:2]}
    result = run_comparison(tmp_path, models=[MinimumJerkJointModel()], sets=sets, repeats=1, progress=False,
                            figures=False)  # fmt: skip
    models = {row.model for row in result.limited}
    assert models == {"mvreach_limits", "mvreach_human_limits", "ruckig_time_optimal"}
    assert all(row.error is None for row in result.limited)
    text = (tmp_path / "compare.md").read_text()
    section = text[text.index("### tiny: the same limits") :]
    assert DEFAULT_LIMITS.describe() in section
    for model in models:
        line = next(item for item in section.splitlines() if item.startswith(f"| {model} |"))
        cells = [cell.strip() for cell in line.strip("|").split("|")][1:]
        assert len(cells) == len(LIMIT_COLUMNS)
        median = result.limited_medians["tiny"][model]
        assert cells[0] == f"{median['whole_duration']:.4g}"  # the number shown is the rows' median
    data = json.loads((tmp_path / "compare.json").read_text())
    assert data["limits"]["limits"] == {"velocity": 1.5, "acceleration": 10.0, "jerk": 400.0}
    assert len(data["limits"]["rows"]) == 3 * 2
    assert (
        data["limits"]["medians"]["tiny"]["ruckig_time_optimal"]
        == result.limited_medians["tiny"]["ruckig_time_optimal"]
    )
    # the ratio line: median over the movements of whole / Ruckig's, from the rows
    rows = {(row.model, row.movement): row.values["whole_duration"] for row in result.limited}
    expected = np.median([rows["mvreach_limits", m.name] / rows["ruckig_time_optimal", m.name] for m in sets["tiny"]])  # type: ignore[operator]
    assert duration_ratios(result.limited)["tiny"]["mvreach_limits"] == pytest.approx(expected, rel=1e-12)
    assert f"mvreach_limits {expected:.3g}" in section and expected > 1.0
    assert data["limits"]["duration_ratios"]["tiny"]["mvreach_limits"] == pytest.approx(expected, rel=1e-12)
    # without limits, no table
    plain = run_comparison(tmp_path / "plain", models=[MinimumJerkJointModel()], sets=sets, repeats=1,
                           progress=False, figures=False, limits=None)  # fmt: skip
    assert plain.limited == () and "the same limits" not in (tmp_path / "plain" / "compare.md").read_text()


@pytest.mark.parametrize("movement", MOVEMENTS, ids=lambda m: m.name)
def test_both_respect_the_limits_and_ruckig_is_faster(movement: Movement) -> None:
    """Both motions respect the limits on the samples (their own derivatives and independent divided differences);
    Ruckig, time-optimal, takes no longer than mvreach's whole motion; both end at the goal at rest."""
    pytest.importorskip("ruckig")
    limits = Limits(velocity=(1.2, 1.8), acceleration=8.0, jerk=(300.0, 500.0))
    bound = limits.per_joint(2)
    plans = {model.name: model.plan_limited(movement, limits) for model in (LimitedMvreach(), TimeOptimalRuckig())}
    for name, plan in plans.items():
        assert plan.use.max() <= 1.0 + 1e-9, name
        # rounding of third differences at 1 kHz: ~1e-16 rad * 8 / 1e-9 s^3, against a few hundred rad/s^3
        assert _check_limits(plan.trajectory.t, plan.trajectory.q, bound).max() <= 1.0 + 1e-6, name
        np.testing.assert_allclose(plan.trajectory.q[-1], movement.goal, atol=1e-9)
        np.testing.assert_allclose(plan.trajectory.q[-2], movement.goal, atol=1e-6)  # at rest
    mvreach, ruckig = plans["mvreach_limits"], plans["ruckig_time_optimal"]
    assert ruckig.whole_duration <= mvreach.whole_duration
    assert mvreach.whole_duration > mvreach.movement_time  # the settling phase is counted
    assert ruckig.use.max() == pytest.approx(1.0, abs=2e-3)  # time-optimal: some limit binds
    # tight: k comes from the continuous peaks, so the samples at 1 kHz reach the binding limit to within 1e-4
    assert mvreach.use.max() == pytest.approx(1.0, abs=1e-4)


def test_values_are_computed_from_the_motions() -> None:
    """Changing a limit changes the row: a jerk limit 8x lower stretches mvreach's jerk-bound motion by exactly 2
    (jerk scales as 1 / k^3), and a lower velocity limit lengthens Ruckig's motion; the shape columns are the
    main table's measures on the plan with the model's own whole duration as T."""
    pytest.importorskip("ruckig")
    movement = paper_planar()[0]
    sets = {"one": (movement,)}
    models = (LimitedMvreach(), TimeOptimalRuckig())
    fast = limited_medians(run_limited(sets, Limits(1e3, 1e3, 400.0), models))["one"]
    slow = limited_medians(run_limited(sets, Limits(1e3, 1e3, 50.0), models))["one"]
    for column in ("whole_duration", "movement_time"):
        assert slow["mvreach_limits"][column] / fast["mvreach_limits"][column] == pytest.approx(2.0, rel=1e-3)  # type: ignore[operator]
        # Ruckig under the jerk limit alone: T = c (D / j)^(1/3), also 2x
        assert slow["ruckig_time_optimal"][column] / fast["ruckig_time_optimal"][column] == pytest.approx(2.0, rel=1e-6)  # type: ignore[operator]
    mvreach = LimitedMvreach().plan_limited(movement, Limits(1e3, 1e3, 400.0))
    assert fast["mvreach_limits"]["whole_duration"] == mvreach.trajectory.t[-1]  # t_f + T_s, the settling counted
    assert fast["mvreach_limits"]["whole_duration"] > 1.2 * fast["mvreach_limits"]["movement_time"]  # type: ignore[operator]
    assert slow["mvreach_limits"]["straightness"] == pytest.approx(fast["mvreach_limits"]["straightness"], rel=1e-3)
    base = limited_medians(run_limited(sets, DEFAULT_LIMITS, models))["one"]["ruckig_time_optimal"]
    slower = limited_medians(run_limited(sets, Limits(0.75, 10.0, 400.0), models))["one"]["ruckig_time_optimal"]
    assert slower["whole_duration"] > base["whole_duration"] * 1.2  # type: ignore[operator]
    plan = TimeOptimalRuckig().plan_limited(movement, DEFAULT_LIMITS)
    shape = measure_trajectory(
        Movement(movement.name, movement.arm, movement.start, movement.goal, plan.whole_duration), plan.trajectory
    )
    for name in ("straightness", "peak_time_ratio", "peak_to_mean_speed", "squared_jerk"):
        assert base[name] == shape[name]
    assert base["whole_duration"] == plan.trajectory.t[-1]


def test_limits_are_checked() -> None:
    with pytest.raises(ValueError, match="max_velocity must be finite positive"):
        Limits(velocity=0.0)
    with pytest.raises(ValueError, match="max_jerk must be finite positive"):
        Limits(jerk=float("inf"))
    with pytest.raises(ValueError, match="max_acceleration gives 3 limits for a movement of 2 joints"):
        Limits(acceleration=(1.0, 2.0, 3.0)).per_joint(2)
    rows = run_limited({"one": MOVEMENTS[:1]}, Limits(acceleration=(1.0, 2.0, 3.0)), (LimitedMvreach(),))
    assert rows[0].error is not None and "3 limits for a movement of 2 joints" in rows[0].error
    assert all(value is None for value in rows[0].values.values())


def test_missing_ruckig_is_said(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the compare extra: the default models leave Ruckig out and the report says so; the limits table
    keeps the mvreach rows and names the missing extra on Ruckig's."""
    monkeypatch.setitem(sys.modules, "ruckig", None)  # import ruckig raises ImportError
    assert "ruckig" not in {model.name for model in default_models()}
    (note,) = missing_default_models()
    assert note.startswith("ruckig on every movement:") and "pip install 'mvreach[compare]'" in note
    rows = run_limited({"one": MOVEMENTS[:1]}, DEFAULT_LIMITS)
    errors = {row.model: row.error for row in rows}
    assert errors["mvreach_limits"] is None and errors["mvreach_human_limits"] is None
    assert errors["ruckig_time_optimal"] is not None and "mvreach[compare]" in errors["ruckig_time_optimal"]
    path = write_markdown(tmp_path / "compare.md", {"one": {}}, {"one": [note]}, None, DEFAULT_LIMITS, rows,
                          limited_medians(rows))  # fmt: skip
    text = path.read_text()
    assert "- not planned: ruckig on every movement: left out: " in text
    assert "- not planned: ruckig_time_optimal on out_000: MissingExtraError: " in text
    assert "| mvreach_limits |" in text


def test_run_comparison_names_a_missing_default_model(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """run_comparison with the default models writes the note of a left-out model into compare.md."""
    import mvreach.evaluation.model_comparison as runner

    monkeypatch.setattr(runner, "default_models", lambda: (MinimumJerkJointModel(),))
    monkeypatch.setattr(runner, "missing_default_models", lambda: ["ruckig on every movement: left out: because"])
    run_comparison(tmp_path, sets={"one": MOVEMENTS[:1]}, repeats=1, progress=False, figures=False, limits=None)
    assert "- not planned: ruckig on every movement: left out: because" in (tmp_path / "compare.md").read_text()


def test_a_movement_that_stays_put_is_an_error_row_without_a_numpy_warning():
    """start == goal: Ruckig's duration is 0, its samples all at t = 0 (no jerk between them, not 0 / 0); the row
    then carries the shape measures' error, as the other models' rows do."""
    import warnings

    movement = MOVEMENTS[0]
    still = Movement("still", movement.arm, movement.start.copy(), movement.start.copy(), 0.8)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        plan = TimeOptimalRuckig().plan_limited(still, DEFAULT_LIMITS)
        (row,) = run_limited({"s": [still]}, DEFAULT_LIMITS, [TimeOptimalRuckig()])
    assert plan.movement_time == 0.0 and np.all(plan.use == 0.0)
    assert row.error is not None and "still" in row.error
