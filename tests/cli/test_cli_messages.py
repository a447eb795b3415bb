"""What the commands print (issue 23, "Messages"): validate-human's summary table, plan's help examples, the
refusals' advice, and warnings that point at the user's own line."""

from __future__ import annotations

import json
import re
import shlex
import sys
import warnings
from collections.abc import Callable
from pathlib import Path

import click
import numpy as np
import pytest
from click.testing import CliRunner
from references.human import make_dataset

import mvreach
import mvreach as mr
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


# ---------------------------------------------------------------- help: every example is one command line
def examples(command: click.Command) -> list[list[str]]:
    """The example command lines of ``command``'s help (continuation lines joined), as argument lists."""
    text = command.get_help(click.Context(command, info_name=command.name)).split("\nOptions:")[0]
    lines, found = text.splitlines(), []
    for k, line in enumerate(lines):
        if line.strip().startswith("mvreach "):
            joined = line.strip()
            while joined.endswith("\\"):
                k += 1
                joined = joined[:-1] + lines[k].strip()
            found.append(shlex.split(joined))
    return found


@pytest.mark.parametrize("name", sorted(main.commands))
def test_help_examples_are_commands_the_cli_parses(name: str) -> None:
    command = main.commands[name]
    text = command.get_help(click.Context(command, info_name=name)).split("\nOptions:")[0]
    assert not re.search(r"\S {4,}\S", text), "a help line runs two lines together"
    for args in examples(command):
        assert args[:2] == ["mvreach", name], args
        command.make_context(name, args[2:])  # raises click.UsageError for an unknown option or an extra argument


def test_plan_help_shows_the_limits_example_on_lines_of_its_own() -> None:
    found = [args for args in examples(main.commands["plan"]) if "--max-jerk" in args]
    assert found == [["mvreach", "plan", "--arm", "panda", "--start", "0,-0.5,0,-2,0,1.6,0.8", "--goal",
                      "0.3,0,0,-1.5,0,1.8,0.8", "--lag", "0.05", "--max-acceleration", "10", "--max-jerk", "200",
                      "-o", "fastest.csv"]]  # fmt: skip


# ---------------------------------------------------------------- refusals advise what the command line can do
def test_a_preset_on_an_arm_without_joint_groups_advises_sigma_which_then_works() -> None:
    pytest.importorskip("pinocchio")
    pytest.importorskip("example_robot_data")
    ur5 = ["plan", "--arm", "ur5", "--start", "0,-1,1,0,0,0", "--goal", "0.2,-1,1,0,0,0", "--rate", "20"]
    refused = CliRunner().invoke(main, [*ur5, "--preset", "human"])
    assert refused.exit_code == 1
    message = refused.stderr.strip()
    assert message.startswith("error: --preset: ") and message.endswith(
        "pass --sigma (one number or one per joint), which overrides the preset's"
    )
    assert "attribute" not in message and "shoulder_joints" not in message  # nothing the command line can set
    advised = CliRunner().invoke(main, [*ur5, "--preset", "human", "--sigma", "0.2"])
    assert advised.exit_code == 0, advised.output
    motion = json.loads(advised.stdout)
    preset = mr.load_preset("human")
    assert motion["sigma"] == [0.2] * 6 and motion["lag"][0] == pytest.approx(preset.lag)
    ur5_arm, start, goal = mr.load_arm("ur5"), [0, -1, 1, 0, 0, 0], [0.2, -1, 1, 0, 0, 0]
    t_f, t_s = preset.split(mr.natural_duration(preset.duration, ur5_arm, start, goal))  # no --duration: the preset's
    expected = mr.reach(start, goal, t_f, arm=ur5_arm, sigma=0.2, weights=preset.weights(6), lag=preset.lag, rate=20,
                        settle=t_s)  # fmt: skip
    np.testing.assert_allclose(motion["q"], expected.q, rtol=0, atol=1e-12)


def test_a_posture_outside_the_limits_names_one_value_once() -> None:
    arm = mr.HumanArm()
    elbow = arm.joint_names.index("elbow_flexion")
    start, goal = np.radians([0, -60, 0, 90, 0, 0, 0]), np.radians([10, -30, 0, 60, 0, 0, 0])
    start[elbow] = 3.5
    with pytest.raises(ValueError, match=r"accepted \[-0\.1745, 2\.618\] rad, got 3\.5 rad$"):
        mr.reach(start, goal, 0.8, arm=arm)
    starts = np.stack([start, start])
    starts[1, elbow] = 3.6
    with pytest.raises(ValueError, match=r"got values from 3\.5 to 3\.6 rad$"):
        mr.reach(starts, np.stack([goal, goal]), 0.8, arm=arm)


# ---------------------------------------------------------------- warnings point at the caller's line
def caught(call: Callable[[], object]) -> list[warnings.WarningMessage]:
    with warnings.catch_warnings(record=True) as found:
        warnings.simplefilter("always")
        call()
    return found


def test_warnings_point_at_the_users_line_not_the_librarys() -> None:
    human = mr.HumanArm()
    rest = np.radians([0, -60, 0, 90, 0, 0, 0])
    cases = {  # the README's 7-DOF example (sigma="auto" beyond the table's amplitudes), one and batched
        "reach": lambda: mr.reach(rest, np.radians([10, 0, 0, 20, 0, 0, 0]), 1.0, sigma="auto", arm=human),
        "batch": lambda: mr.reach(
            np.stack([rest, rest]), np.radians([[10, 0, 0, 20, 0, 0, 0]] * 2), 1.0, sigma="auto", arm=human
        ),
        "planar": lambda: mr.reach([0.0, 1.5], [1.3, 1.5], 0.8, sigma="auto", arm=mr.PlanarArm([0.35, 0.35])),
        "lookup": lambda: mr.sigma.for_arm(human, rest, np.radians([10, 0, 0, 20, 0, 0, 0])),
    }
    for name, call in cases.items():
        found = [w for w in caught(call) if issubclass(w.category, mr.sigma.SigmaRangeWarning)]
        assert found, name
        assert {(w.filename, w.lineno) for w in found} == {(__file__, call.__code__.co_firstlineno)}, name


def test_every_warning_of_the_library_goes_through_the_one_helper() -> None:
    source = Path(mvreach.__file__).parent
    direct = [str(path.relative_to(source)) for path in source.rglob("*.py")
              if "warnings.warn(" in path.read_text() and path.name != "_warn.py"]  # fmt: skip
    assert direct == []
    from mvreach.planning.problem import _warn_limit_violations

    arm = mr.PlanarArm([0.3, 0.3], limits=[[-1.0, 1.0], [0.1, 2.0]])
    line = sys._getframe().f_lineno + 1
    found = caught(lambda: _warn_limit_violations(arm, np.array([[0.0, 1.0], [1.2, 1.0]])))
    assert [(w.category, w.filename, w.lineno) for w in found] == [(mr.JointLimitWarning, __file__, line)]
