"""``compare --ue-adl`` with a trial whose posture never changes: left out by the rule validate-human applies
(mvreach.human.usable), counted and said, and no message names an option compare lacks (fuzzing finding 16 of
issue 23)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from references.human import Q_END, Q_START, RATE, make_dataset, write_angles

import mvreach.evaluation.model_comparison as model_comparison
from mvreach.arms.human import HumanArm
from mvreach.cli import main
from mvreach.evaluation.movement_sets import ue_adl
from mvreach.evaluation.mvreach_models import MvreachModel
from mvreach.evaluation.reference_models import MinimumJerkJointModel, RecordedHumanModel
from mvreach.evaluation.validation import run_validation
from mvreach.human.minimum_jerk import minimum_jerk_joint
from mvreach.human.onset import tangential_speed

PEOPLE = {"SUB01": (1.7, 320.0, 250.0), "SUB02": (1.6, 290.0, 240.0)}
STILL = "SUB02FR1"


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two reaches; in STILL the raw recording moves but the angle file holds the start posture throughout."""
    root = make_dataset(tmp_path_factory.mktemp("still") / "data", PEOPLE, ["SUB01FR1", STILL])
    q = minimum_jerk_joint(Q_START, Q_END, np.arange(round(0.9 * RATE) + 1) / RATE).q
    speed = tangential_speed(HumanArm(0.29, 0.24, 0.18).fk(q), RATE)  # keeps the alignment with the raw file
    write_angles(root / "angles" / f"{STILL}angles.csv", 20.0 * speed, np.repeat(q[:1], q.shape[0], axis=0))
    return root


def compare_options() -> set[str]:
    command = main.commands["compare"]  # type: ignore[attr-defined]
    return {name for param in command.params for name in param.opts if name.startswith("--")} | {"--help"}


def test_compare_and_validate_human_leave_out_the_same_trial_for_the_same_reason(folder: Path, tmp_path: Path) -> None:
    assert [m.name for m in ue_adl(folder)] == ["SUB01FR1"]
    from mvreach.evaluation.movement_sets import load_ue_adl

    recorded = load_ue_adl(folder)
    assert [m.name for m in recorded.movements] == ["SUB01FR1"]
    summary = run_validation(
        folder, tmp_path / "v", progress=False, calibrated=False, figures=False, preset=None, preset_folds=0
    )
    assert [t["name"] for t in summary["trials"]] == ["SUB01FR1"]
    assert list(recorded.skipped) == [note for note in summary["skipped"] if note.startswith(STILL)]
    assert recorded.skipped[0].startswith(f"{STILL}: not a reach: the hand ends within 0.01 m of where it started")


def test_compare_cli_finishes_and_says_how_many_were_skipped(
    folder: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    light = (RecordedHumanModel(), MvreachModel("mvreach_paper", sigma=0.2), MinimumJerkJointModel())
    monkeypatch.setattr(model_comparison, "default_models", lambda: light)  # the run, not iLQG's cost, is under test
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["compare", "--ue-adl", str(folder), "--out", str(out), "--repeats", "1",
                                       "--quiet"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert f"skipped 1 ue_adl trial(s), not usable (see compare.md): {STILL}: not a reach" in result.output
    named = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", result.output))
    assert named <= compare_options(), f"names options compare lacks: {named - compare_options()}"
    data = json.loads((out / "compare.json").read_text())
    assert data["sets"]["ue_adl"] == ["SUB01FR1"] and len(data["skipped"]["ue_adl"]) == 1
    assert "1 recorded trial(s) left out as not usable" in (out / "compare.md").read_text()


def test_a_movement_that_cannot_be_measured_is_a_row_with_its_error_not_the_end_of_the_run(tmp_path: Path) -> None:
    from mvreach.evaluation.model_comparison import run_comparison
    from mvreach.evaluation.movement import Movement

    arm = HumanArm(0.3, 0.25, 0.18)
    still = Movement("still", arm, Q_START.copy(), Q_START.copy(), 0.8)  # no chord: straightness is undefined
    moving = Movement("moving", arm, Q_START.copy(), Q_END.copy(), 0.8)
    result = run_comparison(tmp_path, models=[MinimumJerkJointModel()], sets={"s": [still, moving]}, repeats=1,
                            progress=False, figures=False)  # fmt: skip
    errors = {row.movement: row.error for row in result.rows}
    assert errors["moving"] is None and "starts and ends at the same point" in str(errors["still"])


def test_fit_preset_leaves_it_out_by_the_same_rule(folder: Path, tmp_path: Path) -> None:
    out = tmp_path / "preset.json"
    result = CliRunner().invoke(main, ["fit-preset", str(folder), "--out", str(out), "--evaluations", "20", "--quiet"])
    assert result.exit_code == 0, result.output
    skipped = json.loads(out.read_text())["provenance"]["skipped"]
    assert len(skipped) == 1 and skipped[0].startswith(f"{STILL}: not a reach: the hand ends within 0.01 m")
    assert f"skipped 1 trial(s), not usable (see the preset's provenance): {STILL}" in result.output
