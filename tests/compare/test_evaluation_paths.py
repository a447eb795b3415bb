"""The evaluation package's one interface, and the old import paths of its names (mvreach.compare.*,
mvreach.human.*, mvreach.experiments.layout), which name the same objects as the new ones."""

from __future__ import annotations

import importlib
import warnings

import numpy as np
import pytest
from references.human import ARM, synthetic_trial

from mvreach.arms import PlanarArm
from mvreach.evaluation.movement import PAPER_SETTLE_SHARE_OF_TOTAL, Movement
from mvreach.evaluation.movement_sets import centre_out
from mvreach.evaluation.recorded import recorded_movement
from mvreach.human.minimum_jerk import minimum_jerk_joint

#: old module -> (new module, names that must be the same objects there)
MOVED = {
    "mvreach.compare": ("mvreach.evaluation", ["Movement", "Trajectory", "Model", "run_comparison", "default_models"]),
    "mvreach.compare.base": ("mvreach.evaluation.movement", ["Movement", "Trajectory", "Model"]),
    "mvreach.compare.baselines": ("mvreach.evaluation.mvreach_models", ["MvreachModel"]),
    "mvreach.compare.movements": ("mvreach.evaluation.movement_sets", ["centre_out", "paper_planar", "ue_adl"]),
    "mvreach.compare.measures": ("mvreach.evaluation.scoring", ["MEASURES", "measure_trajectory", "score"]),
    "mvreach.compare.run": ("mvreach.evaluation.model_comparison", ["run_comparison", "losses", "HUMAN_ROW"]),
    "mvreach.compare.ilqg": ("mvreach.evaluation.ilqg", ["IlqgModel", "solve_ilqg"]),
    "mvreach.compare.harris_wolpert": ("mvreach.evaluation.harris_wolpert", ["HarrisWolpertModel"]),
    "mvreach.compare.two_link": ("mvreach.evaluation.two_link", ["LI_TODOROV", "TwoLinkArm"]),
    "mvreach.experiments.layout": ("mvreach.evaluation.paper_layout", ["TARGETS", "MOVEMENTS", "planar_arm"]),
    "mvreach.human.dataset": ("mvreach.human.recordings", ["Trial", "open_dataset", "Dataset", "load_trial"]),
    "mvreach.human.baselines": ("mvreach.human.minimum_jerk", ["minimum_jerk_joint", "minimum_jerk_hand"]),
    "mvreach.human.measures": ("mvreach.metrics.agreement", ["resample", "rmse", "rigid_transform", "GRID_SIZE"]),
    "mvreach.human.models": ("mvreach.evaluation.mvreach_models", ["LawSettings", "PresetLaw", "preset_motion"]),
    "mvreach.human.compare": ("mvreach.evaluation.trial_measures", ["compare_trial", "TrialResult"]),
    "mvreach.human.validate": ("mvreach.evaluation.validation", ["run_validation", "participant_folds"]),
    "mvreach.human.results": ("mvreach.evaluation.validation_summary", ["MODELS", "HUMAN", "aggregate"]),
    "mvreach.human.report": ("mvreach.evaluation.validation_report", ["format_report", "summary_table"]),
    "mvreach.human.calibration": ("mvreach.evaluation.calibration", ["calibrate", "CALIBRATION_GRID"]),
}


@pytest.mark.parametrize("old", list(MOVED))
def test_old_paths_name_the_moved_objects(old: str) -> None:
    new, names = MOVED[old]
    before, after = importlib.import_module(old), importlib.import_module(new)
    for name in names:
        assert getattr(before, name) is getattr(after, name), f"{old}.{name}"
    with pytest.raises(AttributeError, match="no attribute"):
        _ = before.not_a_name  # type: ignore[attr-defined]


def test_the_open_dataset_alias_is_open_recordings() -> None:
    from mvreach.human.recordings import Dataset, Recordings, open_dataset, open_recordings

    assert open_dataset is open_recordings and Dataset is Recordings


def test_movement_duration_is_the_law_movement_time() -> None:
    """``total_time`` is T = t_f + T_s; ``duration`` is t_f, by the paper's share of T or the given settle."""
    arm = PlanarArm([0.3, 0.3])
    paper = Movement("m", arm, np.zeros(2), np.ones(2), 1.1)
    assert paper.total_time == 1.1
    assert paper.duration == pytest.approx(0.8, rel=1e-12) and paper.settle_time == pytest.approx(0.3, rel=1e-12)
    assert PAPER_SETTLE_SHARE_OF_TOTAL == pytest.approx(0.3 / 1.1, rel=1e-15)
    given = Movement("m", arm, np.zeros(2), np.ones(2), 1.0, settle=0.25)
    assert (given.duration, given.settle_time) == (0.75, 0.25)
    assert all(m.total_time == 0.45 for m in centre_out())


def test_sample_times_follow_the_recording_at_its_rate() -> None:
    trial = synthetic_trial(minimum_jerk_joint([0.0] * 7, [0.3] * 7, np.arange(61) / 100.0).q)
    measured = recorded_movement(trial, ARM, rate=trial.rate)
    assert measured.sample_times() is measured.recording.t  # type: ignore[union-attr]
    compared = recorded_movement(trial, ARM)  # the comparison's 1 kHz
    times = compared.sample_times()
    assert times.shape == (601,) and times[-1] == trial.recorded_time and times[1] == pytest.approx(1e-3)


def test_trial_lag_is_a_deprecated_name_of_lag_rows() -> None:
    trial = synthetic_trial(minimum_jerk_joint([0.0] * 7, [0.3] * 7, np.arange(61) / 100.0).q)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert trial.lag_rows == 0
    with pytest.warns(DeprecationWarning, match="lag_rows"):
        assert trial.lag == trial.lag_rows
