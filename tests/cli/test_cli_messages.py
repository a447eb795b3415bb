"""What the commands print (issue 23, "Messages"): validate-human's summary table, plan's help examples, the
refusals' advice, and warnings that point at the user's own line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from references.human import make_dataset

from mvreach.cli import main


# ---------------------------------------------------------------- validate-human: a table, not the JSON
def test_validate_human_prints_a_short_table_of_the_medians(tmp_path: Path) -> None:
    people = {"SUB01": (1.7, 320.0, 250.0), "SUB02": (1.6, 290.0, 240.0)}
    root = make_dataset(tmp_path / "data", people, ["SUB01FR1", "SUB02AL1"])
    out = tmp_path / "out"
    args = ["validate-human", str(root), "--out", str(out), "--preset-folds", "0", "--no-calibrate", "--no-figures"]
    result = CliRunner().invoke(main, [*args, "--quiet"])
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    lines = result.stdout.strip().splitlines()
    assert lines[0] == "medians over 2 trials (all measures: summary.json, report.md):"
    header, rows = lines[1].split(), [line.split() for line in lines[2:]]
    measures = header[1:]
    assert header[0] == "model" and measures == ["joint_rmse_deg", "speed_r2", "peak_time_error", "hand_path_rmse_mm"]
    assert [row[0] for row in rows] == summary["models"]
    assert len(lines) <= 12 and not result.stdout.lstrip().startswith("{")
    for row in rows:  # each cell is summary.json's median to 3 significant digits
        for measure, cell in zip(measures, row[1:], strict=True):
            assert float(cell) == pytest.approx(summary["aggregate"][row[0]][measure], rel=5e-3, abs=1e-9)
    assert set(summary["aggregate"]) >= set(summary["models"])  # summary.json keeps the whole aggregate
