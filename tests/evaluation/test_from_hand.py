"""validate-human --from-hand: the models see no recorded end posture, the checks, and the folds' fits."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from references.human import make_dataset

from mvreach.arms.human import HumanArm
from mvreach.arms.ik import solve_ik
from mvreach.evaluation.from_hand import (
    FromHandModel,
    FromHandMovement,
    HandTargetView,
    from_hand_models,
    from_hand_movement,
    nearest_posture,
)
from mvreach.evaluation.from_hand_validation import run_from_hand_validation
from mvreach.evaluation.movement import Movement, Trajectory
from mvreach.evaluation.reference_models import MinimumJerkJointModel
from mvreach.evaluation.validation_summary import FROM_HAND_MEASURES, HUMAN_CV
from mvreach.human.fit import fit_preset
from mvreach.planning.preset import load_preset

ARM = HumanArm(0.3, 0.25, 0.18, limits=np.radians(np.tile([-180.0, 180.0], (7, 1))))
START = np.radians([-20.0, -30.0, -20.0, 70.0, -10.0, -20.0, 5.0])
GOAL = np.radians([0.0, 10.0, -5.0, 20.0, -10.0, -25.0, 15.0])


def _recorded(goal: np.ndarray = GOAL) -> Movement:
    return Movement("trial", ARM, START.copy(), goal, 1.0, rate=100.0)


def test_the_from_hand_movement_has_no_goal_nor_recording() -> None:
    names = {f.name for f in dataclasses.fields(FromHandMovement)}
    assert not names & {"goal", "recording", "q"}
    given = from_hand_movement(_recorded(), with_orientation=True)
    np.testing.assert_allclose(given.hand_target, ARM.fk(GOAL), atol=1e-15)
    np.testing.assert_allclose(given.orientation, ARM.fk_pose(GOAL)[:3, :3], atol=1e-15)
    model = from_hand_models(load_preset("human"))[0]
    with pytest.raises(TypeError, match="FromHandMovement"):
        model.goal(_recorded())  # type: ignore[arg-type]


class _Spy:
    """A motion model that records the movements it is given."""

    name = "spy"

    def __init__(self) -> None:
        self.seen: list[Movement] = []

    def plan(self, movement: Movement) -> Trajectory:
        self.seen.append(movement)
        return MinimumJerkJointModel().plan(movement)


def test_the_model_sees_only_start_target_and_time() -> None:
    given: list[tuple[Any, ...]] = []

    def posture(arm: Any, start: np.ndarray, target: np.ndarray, orientation: Any) -> np.ndarray:
        given.append((start.copy(), target.copy(), orientation))
        return nearest_posture(arm, start, target, orientation)

    spy = _Spy()
    view = HandTargetView(FromHandModel("spy", posture, spy))
    first = view.plan(_recorded())
    # another recorded end posture with the same hand position: the model cannot tell them apart
    other = solve_ik(ARM, ARM.fk(GOAL), np.radians([10.0, 40.0, 30.0, 40.0, 20.0, 0.0, -10.0]))
    assert np.degrees(np.max(np.abs(other - GOAL))) > 5.0
    second = view.plan(_recorded(other))
    np.testing.assert_allclose(first.q, second.q, atol=1e-4)  # the targets agree to the IK tolerance (1e-6 m)
    assert all(orientation is None for *_, orientation in given)
    np.testing.assert_allclose(given[0][1], given[1][1], atol=1e-6)
    assert len(spy.seen) == 2 and all(seen.recording is None for seen in spy.seen)
    # the motion model is handed the posture the rule chose (the last plan's), never the recorded one
    np.testing.assert_array_equal(spy.seen[-1].goal, view.checks["trial"].goal)
    assert view.checks["trial"].landing_error <= 1e-6


def test_a_model_that_ignores_the_target_is_off_target() -> None:
    def stay(arm: Any, start: np.ndarray, target: np.ndarray, orientation: Any) -> np.ndarray:
        return start.copy()

    view = HandTargetView(FromHandModel("stay", stay, MinimumJerkJointModel()))
    view.plan(_recorded())
    assert view.checks["trial"].landing_error > 0.1


def _dataset(tmp_path: Path) -> Path:
    people = {f"SUB0{k}": (1.6 + 0.05 * k, 280.0 + 10 * k, 240.0 + 5 * k) for k in range(1, 5)}
    names = [f"SUB0{k}{task}" for k in range(1, 5) for task in ("FR1", "AR1")]
    return make_dataset(tmp_path / "data", people, names)


def test_no_fold_sees_its_test_participants(tmp_path: Path) -> None:
    root = _dataset(tmp_path)
    posture_given: list[set[str]] = []
    preset_given: list[set[str]] = []

    def fit_posture(trials: list[Any]) -> None:
        posture_given.append({t.id.participant for t in trials})
        return None  # the nearest IK posture

    def fit_law(prepared: list[Any], **options: Any) -> Any:
        preset_given.append({p.participant for p in prepared})
        return fit_preset(prepared, **options)

    summary = run_from_hand_validation(
        root, tmp_path / "out", progress=False, preset_folds=2, fit_evaluations=20, natural_durations=True,
        fit_posture=fit_posture, fit_law=fit_law,
    )  # fmt: skip
    folds = summary["preset_cv"]
    assert len(posture_given) == len(preset_given) == len(folds) == 2
    for given_posture, given_preset, fold in zip(posture_given, preset_given, folds.values(), strict=True):
        test = set(fold["test"])
        assert test and not given_posture & test and not given_preset & test
        assert not set(fold["fitted_on"]) & test and not set(fold["duration_fitted_on"]) & test
        assert given_posture | test == set(summary["participants"])
    assert summary["models"][-1] == HUMAN_CV and summary["n_trials"] == 8
    checks = summary["from_hand"]["checks"]
    assert checks["n_trials_refused"] == 0 and not any(checks["trials_off_target"].values())
    for model in summary["models"]:
        assert set(FROM_HAND_MEASURES) <= set(summary["aggregate"][model])
    # the end posture RMSE by hand, one trial: the nearest IK posture against the recorded end
    row = summary["trials"][0]
    assert row["models"]["minimum_jerk_joint"]["end_posture_rmse_deg"] == pytest.approx(
        row["models"]["minimum_jerk_joint"]["end_error_deg"], abs=1e-9
    )
    assert (tmp_path / "out" / "report.md").read_text().count("five measures") == 1


def test_a_tie_to_rounding_is_no_win() -> None:
    from mvreach.evaluation.validation_summary import beats_minimum_jerk

    reference = {"end_posture_rmse_deg": 13.9, "joint_rmse_deg": 9.0, "speed_r2": 0.6, "peak_time_error": 0.1,
                 "hand_path_rmse_mm": 60.0}  # fmt: skip
    tied = {**reference, "end_posture_rmse_deg": 13.9 - 1e-12, "joint_rmse_deg": 8.0}
    flags = beats_minimum_jerk({"minimum_jerk_joint": reference, "m": tied}, FROM_HAND_MEASURES)["m"]
    assert flags["joint_rmse_deg"] and not flags["end_posture_rmse_deg"] and not flags["all"]


def test_the_preset_decides_the_posture_rule() -> None:
    from dataclasses import replace

    from mvreach.evaluation.from_hand import posture_rule

    shipped = load_preset("human")
    assert shipped.posture is not None
    rule, note = posture_rule(shipped.posture)
    target = ARM.fk(GOAL)
    chosen = rule(ARM, START, target, None)
    nearest = nearest_posture(ARM, START, target, None)
    assert np.linalg.norm(ARM.fk(chosen) - target) <= 1e-6 and note is None
    assert np.degrees(np.max(np.abs(chosen - nearest))) > 1.0  # the posture model, not the nearest IK posture
    rule, note = posture_rule(replace(shipped, posture=None).posture)
    assert rule is nearest_posture and note is not None and "no posture model" in note
