"""mvreach validate-human --from-hand: its options and its printed table."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from references.human import make_dataset

from mvreach.cli import main


def _root(tmp_path: Path) -> Path:
    people = {f"SUB0{k}": (1.6 + 0.05 * k, 280.0 + 10 * k, 240.0 + 5 * k) for k in range(1, 5)}
    return make_dataset(tmp_path / "data", people, [f"SUB0{k}{t}" for k in range(1, 5) for t in ("FR1", "AR1")])


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--natural-duration"], "--natural-duration"),
        (["--with-orientation"], "--with-orientation"),
        (["--from-hand", "--preset", "none"], "--from-hand needs a preset"),
    ],
)
def test_bad_options(tmp_path: Path, extra: list[str], message: str) -> None:
    args = ["validate-human", str(_root(tmp_path)), "--out", str(tmp_path / "out"), *extra]
    result = CliRunner().invoke(main, args)
    assert result.exit_code != 0 and message in result.output


def test_from_hand_run_prints_the_five_measures(tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = ["validate-human", str(_root(tmp_path)), "--out", str(out), "--from-hand", "--with-orientation",
            "--preset-folds", "2", "--fit-evaluations", "20", "--quiet"]  # fmt: skip
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    header = next(line for line in result.output.splitlines() if line.startswith("model"))
    assert header.split() == ["model", "end_posture_rmse_deg", "joint_rmse_deg", "speed_r2", "peak_time_error",
                              "hand_path_rmse_mm"]  # fmt: skip
    assert "refused trials: 0; hand off the target (> 1e-06 m): none" in result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["with_orientation"] is True and summary["from_hand"]["with_orientation"] is True
    assert summary["models"] == ["mvreach_human", "mvreach_human_nearest", "minimum_jerk_joint",
                                 "minimum_jerk_hand", "mvreach_human_cv"]  # fmt: skip
    assert "natural duration, median relative error" in result.output
    turns = summary["from_hand"]["checks"]["max_orientation_error_rad"]
    assert set(turns) == set(summary["models"]) and all(0.0 <= turn <= 1e-6 for turn in turns.values())
