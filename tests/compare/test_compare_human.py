"""The UE-ADL set of the comparison: recorded humans as the reference row."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from references.human import DATA, Q_END, Q_START, make_dataset

from mvreach.evaluation.comparison_report import _grouped
from mvreach.evaluation.model_comparison import HUMAN_ROW, judged_measures, losses, run_comparison
from mvreach.evaluation.movement_sets import ue_adl
from mvreach.evaluation.mvreach_models import MvreachModel
from mvreach.evaluation.reference_models import MinimumJerkJointModel, RecordedHumanModel


def test_with_humans_the_shape_measures_are_judged_by_closeness_to_them() -> None:
    table = {
        HUMAN_ROW: {"straightness": 0.3, "peak_time_ratio": 0.35, "runtime": 0.0},
        "mvreach_a": {"straightness": 0.25, "peak_time_ratio": 0.36, "runtime": 0.02},
        "minimum_jerk_hand": {"straightness": 0.0, "peak_time_ratio": 0.5, "runtime": 0.01},
    }
    targets = {m.name: m.reference for m in judged_measures(table)}
    assert targets["straightness"] == 0.3 and targets["peak_time_ratio"] == 0.35
    # mvreach is closest to the humans on both shape measures (a straight line is not "best" here) and loses on
    # runtime only: the humans are the reference, not a competitor (their runtime 0 does not count)
    assert [loss.measure for loss in losses(table)] == ["runtime"]
    assert losses(table)[0].best_model == "minimum_jerk_hand"


def test_repeated_refusals_are_one_note() -> None:
    notes = [f"ilqg on T{k}: ValueError: needs a two-link arm" for k in range(3)] + ["hw on T9: TypeError: bad"]
    assert _grouped(notes) == [
        ("ilqg: ValueError: needs a two-link arm", ["T0", "T1", "T2"]),
        ("hw on T9: TypeError: bad", ["T9"]),
    ]


def test_a_recorded_folder_gives_movements_with_their_recording(tmp_path: Path) -> None:
    people = {"SUB01": (1.7, 320.0, 250.0)}
    root = make_dataset(tmp_path / "data", people, ["SUB01FR1", "SUB01AL1", "SUB01FR2"])
    movements = ue_adl(root)
    assert sorted(m.name for m in movements) == ["SUB01AL1", "SUB01FR1"]  # first repetitions only
    for movement in movements:
        recording = movement.recording
        assert recording is not None and recording.q.shape[1] == 7
        np.testing.assert_array_equal(movement.start, recording.q[0])
        np.testing.assert_array_equal(movement.goal, recording.q[-1])
        row = RecordedHumanModel().plan(movement)  # the human_recorded row: FK of the recorded angles
        np.testing.assert_allclose(row.hand, movement.arm.fk(recording.q))
        assert recording.hand is not None and recording.hand.shape == (recording.q.shape[0], 3)  # the marker path
        assert movement.total_time == pytest.approx(recording.t[-1])
    np.testing.assert_allclose(movements[0].start, Q_START, atol=0.05)
    np.testing.assert_allclose(movements[0].goal, Q_END, atol=0.05)
    models = (RecordedHumanModel(), MvreachModel("mvreach_paper", sigma=0.2), MinimumJerkJointModel())
    result = run_comparison(tmp_path / "out", models=models, sets={"ue_adl": movements}, repeats=1, progress=False,
                            figures=False)  # fmt: skip
    table = json.loads((tmp_path / "out" / "compare.json").read_text())["medians"]["ue_adl"]
    assert set(table) == {HUMAN_ROW, "mvreach_paper", "minimum_jerk_joint"}
    assert table[HUMAN_ROW]["endpoint_error"] == 0.0
    assert "human_recorded" not in [loss.best_model for loss in result.losses["ue_adl"]]


@pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
def test_the_development_set_has_every_participant_and_task() -> None:
    movements = ue_adl(DATA)
    names = {m.name for m in movements}
    assert len(movements) == 32 and all(name.endswith("1") for name in names)  # 8 people x F/A x L/R
