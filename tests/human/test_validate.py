"""Baselines, comparison metrics with known answers, and run_validation end to end."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from references.human import ARM, DATA, Q_END, Q_START, RATE, joint_minimum_jerk, make_dataset, synthetic_trial

import mvreach
from mvreach.cli import main
from mvreach.evaluation.mvreach_models import LawSettings
from mvreach.evaluation.trial_measures import compare_trial
from mvreach.evaluation.validation import participant_folds, run_validation
from mvreach.evaluation.validation_summary import CALIBRATED, HUMAN, HUMAN_CV, MODELS
from mvreach.human.minimum_jerk import minimum_jerk_fraction, minimum_jerk_hand
from mvreach.metrics.agreement import path_rmse, peak_time, r_squared, resample, rigid_transform, rmse
from mvreach.planning.preset import Preset

NUMERIC = {"mvreach": LawSettings(sigma=0.2), "mvreach_paper": LawSettings(sigma=0.2, aim="paper")}


# ---------------------------------------------------------------- metrics with known answers
def test_rmse_and_path_rmse_known_values() -> None:
    a = np.random.default_rng(0).normal(size=(50, 7))
    assert rmse(a, a) == 0.0 and rmse(a, a + 0.3) == pytest.approx(0.3)
    path = np.cumsum(np.random.default_rng(1).normal(size=(40, 3)), axis=0)
    offset = np.array([0.3, 0.0, 0.4])
    assert path_rmse(path + offset, path) == pytest.approx(0.0, abs=1e-12)  # start registration removes it
    assert path_rmse(path + offset, path, register="none") == pytest.approx(0.5)
    with pytest.raises(ValueError, match="register"):
        path_rmse(path, path, register="scale")


def test_rigid_registration_removes_a_rotation() -> None:
    path = np.cumsum(np.random.default_rng(2).normal(size=(30, 3)), axis=0)
    angle = 0.7
    rotation = np.array([[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0], [0, 0, 1]])
    moved = path @ rotation.T + [1.0, 2.0, 3.0]
    fitted, translation = rigid_transform(path, moved)
    assert np.allclose(fitted, rotation) and np.allclose(translation, [1.0, 2.0, 3.0])
    assert path_rmse(path, moved, register="rigid") == pytest.approx(0.0, abs=1e-9)
    assert path_rmse(path, moved, register="start") > 1.0


def test_r_squared_and_peak_time() -> None:
    x = np.sin(np.linspace(0, np.pi, 101))
    assert r_squared(x, x) == 1.0
    assert r_squared(x, np.full_like(x, x.mean())) == pytest.approx(0.0)
    assert np.isnan(r_squared(np.ones(5), np.ones(5)))
    assert peak_time(x) == 0.5 and peak_time(np.r_[0.0, 2.0, np.zeros(9)]) == pytest.approx(0.1)


def test_resample_is_exact_for_linear_signals() -> None:
    t = np.r_[0.0, 0.013, 0.4, 0.41, 1.3]
    values = np.stack([2 * t, 1 - t], axis=1)
    grid = resample(t, values, size=11)
    tau = np.linspace(0, 1, 11)
    assert np.allclose(grid, np.stack([2.6 * tau, 1 - 1.3 * tau], axis=1))


# ---------------------------------------------------------------- minimum-jerk baselines
def test_minimum_jerk_fraction_closed_form_and_derivatives() -> None:
    tau = np.linspace(0, 1, 2001)
    s, ds, dds = minimum_jerk_fraction(tau)
    assert s[0] == 0 and s[-1] == 1 and s[1000] == pytest.approx(0.5) and s[500] == pytest.approx(0.103515625)
    inner = slice(1, -1)  # central differences
    assert np.allclose(np.gradient(s, tau)[inner], ds[inner], atol=1e-5)
    assert np.allclose(np.gradient(ds, tau)[inner], dds[inner], atol=1e-3)
    assert ds[[0, -1]].tolist() == [0, 0] and dds[[0, -1]].tolist() == [0, 0] and ds.max() == pytest.approx(1.875)


def test_minimum_jerk_hand_follows_the_line_and_ends_at_the_goal_posture() -> None:
    t = np.arange(91) / RATE
    motion = minimum_jerk_hand(ARM, Q_START, Q_END, t)
    x0, x1 = ARM.fk(Q_START), ARM.fk(Q_END)
    hand = motion.hand
    assert hand is not None and np.allclose(hand[[0, -1]], [x0, x1]) and motion.tracking_error < 1e-4
    direction = (x1 - x0) / np.linalg.norm(x1 - x0)
    off_line = (hand - x0) - np.outer((hand - x0) @ direction, direction)
    assert np.abs(off_line).max() < 1e-12
    assert np.degrees(np.abs(motion.q[-1] - Q_END)).max() < 0.5
    speed = np.linalg.norm(np.gradient(hand, t, axis=0), axis=1)
    assert peak_time(speed) == pytest.approx(0.5, abs=0.02)
    with pytest.raises(TypeError, match="fk and jacobian"):
        minimum_jerk_hand(object(), Q_START, Q_END, t)


# ---------------------------------------------------------------- per-trial comparison
def test_identical_motion_scores_perfectly() -> None:
    q = joint_minimum_jerk()
    result, curves = compare_trial(synthetic_trial(q), NUMERIC)
    assert set(result.models) == set(MODELS)
    same = result.models["minimum_jerk_joint"]
    assert same["joint_rmse_deg"] == pytest.approx(0.0, abs=1e-9)
    assert same["speed_r2"] == pytest.approx(1.0) and same["peak_time_error"] == 0.0
    assert same["hand_path_rmse_mm"] == pytest.approx(0.0, abs=1e-6)
    assert same["max_deviation_error"] == pytest.approx(0.0, abs=1e-9)
    assert result.human["fk_fingertip_rmse_mm"] == pytest.approx(0.0, abs=1e-6)
    assert result.human["fk_registration_angle_deg"] == pytest.approx(0.0, abs=1e-4)
    assert result.models["mvreach"]["end_error_deg"] < 1e-9  # lands on the recorded end posture
    assert result.models["mvreach_paper"]["end_error_deg"] > 0.1  # aims at it and stops short
    assert curves.q["human"].shape == (101, 7) and curves.hand["mvreach"].shape == (101, 3)


def test_known_joint_deviation_gives_known_rmse() -> None:
    q = joint_minimum_jerk()
    tau = np.linspace(0, 1, q.shape[0])
    bump = np.radians(3.0) * np.sin(np.pi * tau)  # zero at both ends: same start and end postures
    human = q.copy()
    human[:, 1] += bump
    result, _ = compare_trial(synthetic_trial(human), NUMERIC)
    grid = np.linspace(0, 1, 101)
    expected = 3.0 * np.sqrt(np.mean(np.sin(np.pi * grid) ** 2) / 7)
    assert result.models["minimum_jerk_joint"]["joint_rmse_deg"] == pytest.approx(expected, rel=1e-3)
    assert result.models["minimum_jerk_joint"]["shoulder_elbow_rmse_deg"] == pytest.approx(
        expected * np.sqrt(7 / 4), rel=1e-3
    )


def test_sigma_auto_runs_on_a_trial() -> None:
    result, _ = compare_trial(synthetic_trial(joint_minimum_jerk()))
    assert len(result.sigma) == 7 and all(s > 0 for s in result.sigma)
    assert np.isfinite(result.models["mvreach"]["joint_rmse_deg"])


def test_law_settings_split_the_duration() -> None:
    trial = synthetic_trial(joint_minimum_jerk(1.1))
    times, q, _ = LawSettings(sigma=0.2, settle_fraction=0.3 / 1.1).run(trial)
    assert times[-1] == pytest.approx(1.1) and np.allclose(q[-1], Q_END)


# ---------------------------------------------------------------- run_validation end to end
def test_run_validation_on_a_synthetic_folder(tmp_path: Path) -> None:
    people = {"SUB01": (1.7, 320.0, 250.0), "SUB02": (1.6, 290.0, 240.0)}
    names = ["SUB01FR1", "SUB01AL1", "SUB02FR1", "SUB02AR1"]
    root = make_dataset(tmp_path / "data", people, names)
    (root / "angles" / "SUB02AR1angles.csv").write_text("garbage\n")
    summary = run_validation(root, tmp_path / "out", progress=False, preset_folds=2, fit_evaluations=24)
    assert summary["n_trials"] == 3 and any("SUB02AR1" in note for note in summary["skipped"])
    assert set(summary["aggregate"]) == {*MODELS, CALIBRATED, HUMAN, HUMAN_CV}
    assert summary["aggregate"]["minimum_jerk_joint"]["joint_rmse_deg"] == pytest.approx(0.0, abs=1e-6)
    assert set(summary["calibration"]) == {"fold1", "fold2"} and set(summary["preset_cv"]) == {"fold1", "fold2"}
    for fold, test in (("fold1", "SUB01"), ("fold2", "SUB02")):  # fitted without the participant it tests
        assert summary["preset_cv"][fold]["test"] == [test]
        assert summary["preset_cv"][fold]["train"] == [p for p in ("SUB01", "SUB02") if p != test]
        assert summary["preset_cv"][fold]["fitted_on"] == summary["preset_cv"][fold]["train"]
    assert summary["preset"]["source"] == "human"
    assert summary["closest"]["joint_rmse_deg"].startswith("minimum_jerk_joint")
    assert summary["beats_minimum_jerk"][HUMAN]["all"] is False  # nothing beats an exact minimum-jerk recording
    written = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert set(written) >= {"trials", "aggregate", "human", "closest"} and len(written["trials"]) == 3
    for figure in summary["figures"]:
        assert (tmp_path / "out" / figure).stat().st_size > 10_000
    report = (tmp_path / "out" / "report.md").read_text()
    assert "minimum_jerk_joint" in report and "Calibration" in report
    assert f"| {HUMAN} |" in report and f"| {HUMAN_CV} |" in report and "Closest to the humans in" in report
    made = summary["provenance"]  # the version, the date and the command, in the summary and the report
    assert made["mvreach_version"] == mvreach.__version__ and re.fullmatch(
        r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", made["date"]
    )
    assert f"Made by mvreach {mvreach.__version__} on {made['date']}: `{made['command']}`." in report
    assert written["provenance"] == made and not re.search(r":(data|func|mod|class|meth):`", report)


def test_participant_folds_cover_everyone_once() -> None:
    people = [f"P{k}" for k in (3, 1, 5, 2, 4)]
    folds = participant_folds(people, 2)
    assert folds == [["P1", "P2"], ["P3", "P4", "P5"]] or folds == [["P1", "P2", "P3"], ["P4", "P5"]]
    assert sorted(sum(participant_folds(people, 5), [])) == sorted(people)
    assert all(len(fold) == 1 for fold in participant_folds(people, 5))


def test_validate_human_cli_with_a_preset_file(tmp_path: Path) -> None:
    people = {"SUB01": (1.7, 320.0, 250.0), "SUB02": (1.6, 290.0, 240.0)}
    root = make_dataset(tmp_path / "data", people, ["SUB01FR1", "SUB02AL1"])
    preset = Preset(
        0.12, 0.2, 0.3, velocity_weight=0.2, lag=0.05, settle_fraction=0.2, provenance={"participants": ["X"]}
    )
    path = preset.save(tmp_path / "mine.json")
    args = ["validate-human", str(root), "--out", str(tmp_path / "out"), "--preset", str(path)]
    result = CliRunner().invoke(
        main, [*args, "--preset-folds", "2", "--fit-evaluations", "20", "--no-figures", "--no-calibrate", "--quiet"]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert {HUMAN, HUMAN_CV} <= set(summary["aggregate"])
    assert set(summary["aggregate"][HUMAN]) == set(summary["aggregate"]["minimum_jerk_joint"])
    assert summary["preset"]["lag"] == 0.05 and summary["preset"]["source"] == str(path)
    report = (tmp_path / "out" / "report.md").read_text()
    assert "0 of the 2 participants validated here were used to fit it" in report


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--preset", "nonsense"], "unknown preset 'nonsense'"),
        (["--preset-folds", "1"], "--preset-folds"),
        (["--preset", "missing.json"], "not found"),
    ],
)
def test_validate_human_cli_bad_inputs(tmp_path: Path, extra: list[str], message: str) -> None:
    root = make_dataset(tmp_path / "data", {"SUB01": (1.7, 320.0, 250.0)}, ["SUB01FR1"])
    result = CliRunner().invoke(main, ["validate-human", str(root), "--out", str(tmp_path / "out"), *extra])
    assert result.exit_code != 0 and message in result.output


def test_run_validation_bad_preset_folds(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="preset_folds"):
        run_validation(tmp_path, tmp_path / "out", preset_folds=-1)


@pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
def test_run_validation_on_real_trials(tmp_path: Path) -> None:
    summary = run_validation(DATA, tmp_path, progress=False, calibrated=False, figures=False, limit=6)
    assert summary["n_trials"] == 6 and not summary["skipped"]
    assert 0.0 < summary["aggregate"]["mvreach"]["joint_rmse_deg"] < 20.0
    assert 0.1 < summary["human"]["peak_time_ratio"] < 0.7
    assert HUMAN in summary["aggregate"] and HUMAN_CV not in summary["aggregate"]  # one participant: no folds
    assert any(HUMAN_CV in note for note in summary["notes"])
