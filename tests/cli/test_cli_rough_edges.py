"""What a new user hit on the command line (issue 12), one test each.

Errors name options, not Python parameters; warnings and missing extras are one line; sigma-table never writes
into the package; CSV carries the hand path; no ``-0.0`` in text output; ``--format trajectory`` goes to standard
output; one refit time in every help text; ``sigma`` defaults to ``auto`` where the arm has it; validate-human
says which layouts it reads.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import mvreach as mr
import mvreach.cli.plan
import mvreach.experiments.sigma_table_fit
from mvreach.cli import main
from mvreach.cli.errors import OPTION_NAMES, option_message
from mvreach.cli.sigma_table import REFIT_TIME
from mvreach.export import to_dict
from mvreach.planning.problem import ReachProblem

PLANAR = ["plan", "--start", "0,1.5", "--goal", "0.4,1.0", "--lengths", "0.35,0.35", "--rate", "50"]
HUMAN_START, HUMAN_GOAL = [0, -1, 0, 1.5, 0, 0, 0], [0.3, 0, 0, 0.6, 0, 0, 0]
HUMAN = ["plan", "--arm", "human", "--start", "0,-1,0,1.5,0,0,0", "--goal", "0.3,0,0,0.6,0,0,0", "--rate", "50"]
#: A motion with a joint at rest from start to goal: its velocities and accelerations hold negative zeros.
RESTING_JOINT = ["plan", "--start", "0,0", "--goal", "0,0.5", "--duration", "0.2", "--settle", "0", "--rate", "10"]
MVREACH = Path(sys.executable).parent / "mvreach"
#: Python parameter names of mvreach.reach and the export as a user might see them in a message.
PYTHON_NAMES = re.compile(
    r"\b(goal_hand|max_jerk|max_velocity|name_or_path|target_position|fmt)\b|\b(arm|sigma|lag|goal|start)=(?!=)"
)


def run(args: list[str]):
    result = CliRunner().invoke(main, args)
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert "Traceback" not in result.output
    return result


# ---------------------------------------------------------------- errors name options
@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["plan", "--start", "0,1.5", "--goal-hand", "0.3,0.3"], "error: --goal-hand needs --arm/--lengths/--urdf"),
        (["plan", "--start", "0,1.5", "--goal", "0.4,1", "--sigma", "auto"], "error: --sigma auto needs --arm/"),
        (["plan", "--start", "0,1.5", "--goal", "0.4,1", "--weights", "1,1"], "error: --weights must be diag(D)"),
        (["plan", "--start", "0,1.5", "--goal", "0.4,1", "--max-jerk", "5"], "error: --max-jerk needs --lag > 0"),
        (["plan", "--start", "0,1.5", "--goal", "0.4,1", "--preset", "nope"], "error: --preset: unknown preset"),
        (["plan", "--start", "0,1.5", "--goal", "0.4,1,3"], "error: --goal must have 2 joints"),
        ([*PLANAR[:3], "--goal-hand", "5,5", "--lengths", "0.35,0.35"], "error: --goal-hand [5. 5.] is not reach"),
        (["plan", "--arm", "ur5", "--start", "0,-1,1,0,0.5,0", "--goal", "0.4,-0.8,1.2,0.1,0.4,0.2", "--sigma",
          "auto"], "Pass --sigma explicitly"),
    ],
)  # fmt: skip
def test_library_errors_name_the_options(args, expected):
    result = run(args)
    assert result.exit_code == 1 and expected in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not PYTHON_NAMES.search(result.stderr), result.stderr


@pytest.mark.parametrize(
    ("message", "expected"),
    [
        ("fmt must be one of 'json', 'csv'", "--format must be one of 'json', 'csv'"),
        ("goal_hand needs arm= to solve", "--goal-hand needs --arm/--lengths/--urdf to solve"),
        ("sigma='auto' needs arm= (a 7-DOF arm)", "--sigma auto needs --arm/--lengths/--urdf (a 7-DOF arm)"),
        ("start and goal must have the same shape", "--start and --goal must have the same shape"),
        ("the goal is far; max_velocity too low", "the goal is far; --max-velocity too low"),
        ("sigma table: 1 start(s) outside", "sigma table: 1 start(s) outside"),  # not the parameter
        ("weights_sum == 1 fails", "weights_sum == 1 fails"),  # not in the table
    ],
)
def test_option_message_rewrites_parameter_names_only(message, expected):
    assert option_message(message) == expected


def test_a_command_can_name_a_parameter_differently():
    assert option_message("path must be a file name") == "--output must be a file name"
    assert option_message("path must be a file name", {"path": "--out"}) == "--out must be a file name"
    assert all(option.startswith("--") for option in OPTION_NAMES.values())


def test_a_message_never_names_an_option_the_command_lacks():
    """A library message is rewritten with the options of the command that runs, and only those (issue 23,
    finding 16: compare, which has --out, said "--output starts and ends at the same point")."""
    import click

    from mvreach.cli.errors import library_errors

    @click.command()
    @click.option("--out")
    @click.option("--arm")
    @library_errors("no-such-command")
    def command(out: str | None, arm: str | None) -> None:
        raise ValueError("path starts and ends at the same point; arm= has no hand; sigma must be > 0")

    result = CliRunner().invoke(command, [])
    assert result.exit_code == 1
    assert (
        result.output.strip() == "error: path starts and ends at the same point; --arm has no hand; sigma must be > 0"
    )
    # the plan command has them all
    assert option_message("path starts; arm= has no hand") == "--output starts; --arm/--lengths/--urdf has no hand"


# ---------------------------------------------------------------- warnings and missing extras: one line
def test_a_real_sigma_range_warning_is_one_line_without_a_source_line():
    result = run(["plan", "--lengths", "0.35,0.35", "--start", "0,0.2", "--goal", "0.3,0.3", "--rate", "50"])
    assert result.exit_code == 0
    lines = result.stderr.strip().splitlines()
    assert lines == [
        "warning: SigmaRangeWarning: sigma table: 1 start(s) with |q2(0)| outside the fitted [0.6, 2.6] rad "
        "(the nearest row is used)"
    ], lines


@pytest.mark.skipif(not MVREACH.is_file(), reason="mvreach entry point not installed next to this Python")
def test_warnings_through_the_entry_point_show_no_stack_frame():
    environment = {k: v for k, v in os.environ.items() if k not in ("PYTHONWARNINGS", "MVREACH_TRACEBACK")}
    done = subprocess.run(
        [str(MVREACH), *HUMAN[:-2], "--rate", "10", "--goal", "0.3,0,0,0.5,0,0,0"],
        capture_output=True, text=True, env=environment, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: SigmaRangeWarning: sigma table: 1 motion(s)"), lines
    assert ".py:" not in done.stderr and "warnings.warn" not in done.stderr


def test_a_missing_extra_is_one_error_line_before_planning(tmp_path, monkeypatch):
    for name in [name for name in sys.modules if name == "mvreach.plotting" or name.startswith("mvreach.plotting.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now fails: as if not installed

    def fail(*args, **kwargs):
        raise AssertionError("planned before naming the missing extra")

    monkeypatch.setattr(ReachProblem, "sample", fail)
    result = run([*PLANAR, "-o", str(tmp_path / "m.csv"), "--plot", str(tmp_path / "m.png")])
    assert result.exit_code == 1
    assert result.stderr.strip().splitlines() == [
        "error: --plot needs matplotlib, which is not installed: pip install 'mvreach[plot]'"
    ]
    assert not list(tmp_path.iterdir())


# ---------------------------------------------------------------- nothing written into the package
def test_sigma_table_without_output_writes_into_the_current_folder(tmp_path, monkeypatch):
    written = []

    def fake_regenerate(path=None, progress=True):
        written.append(path)
        Path(path).write_text("{}")  # type: ignore[arg-type]

    monkeypatch.setattr(mvreach.experiments.sigma_table_fit, "regenerate_table", fake_regenerate)
    monkeypatch.chdir(tmp_path)
    result = run(["sigma-table", "--quiet"])
    assert result.exit_code == 0, result.output
    assert written == [Path("sigma_table.json")] and (tmp_path / "sigma_table.json").is_file()
    assert "wrote sigma_table.json" in result.stderr
    assert "sigma_table.json in the current folder" in run(["sigma-table", "--help"]).output


@pytest.mark.parametrize(
    "args",
    [
        ["sigma-table", "-o", "{package}/data/sigma_table.json"],
        ["reproduce", "--out", "{package}/report"],
        [*PLANAR, "-o", "{package}/m.csv"],
        [*PLANAR, "--plot", "{package}/m.png"],
        ["validate-human", "{data}", "--out", "{package}/human"],
        ["fit-preset", "{data}", "--out", "{package}/data/preset.json"],
    ],
)
def test_nothing_is_written_into_the_package(tmp_path, monkeypatch, args):
    import mvreach.experiments.reproduce
    import mvreach.human.fit
    import mvreach.human.validate

    def fail(*args, **kwargs):
        raise AssertionError("the work started: the path inside the package was not refused")

    for module, name in [(mvreach.experiments.sigma_table_fit, "regenerate_table"), (mvreach.human.fit, "fit_preset"),
                         (mvreach.human.validate, "run_validation"), (mvreach.experiments.reproduce, "reproduce"),
                         (ReachProblem, "sample")]:  # fmt: skip
        monkeypatch.setattr(module, name, fail)  # so that a broken refusal writes nothing either
    package = Path(mr.__file__).resolve().parent
    before = sorted(path for path in package.rglob("*") if "__pycache__" not in path.parts)
    (tmp_path / "data").mkdir()
    result = run([arg.format(package=package, data=tmp_path / "data") for arg in args])
    assert result.exit_code == 2 and "inside the installed mvreach package" in result.output, result.output
    assert sorted(path for path in package.rglob("*") if "__pycache__" not in path.parts) == before


# ---------------------------------------------------------------- CSV hand columns, negative zeros, stdout
def test_csv_has_the_hand_path(tmp_path):
    out = tmp_path / "m.csv"
    assert run([*PLANAR, "-o", str(out)]).exit_code == 0
    rows = list(csv.reader(out.open()))
    assert rows[0][-3:] == ["qdd_joint2", "hand_x", "hand_y"]
    motion = mr.reach([0, 1.5], [0.4, 1.0], 0.8, sigma="auto", arm=mr.PlanarArm([0.35, 0.35]), rate=50)
    np.testing.assert_allclose(np.array(rows[1:], dtype=float)[:, -2:], motion.hand, rtol=1e-15)
    spatial = run([*HUMAN, "--format", "csv"])
    assert spatial.exit_code == 0
    header = spatial.stdout.splitlines()[0].split(",")
    assert header[-3:] == ["hand_x", "hand_y", "hand_z"] and len(header) == 1 + 3 * 7 + 3
    without_arm = run(["plan", "--start", "0,1.5", "--goal", "0.4,1.0", "--rate", "50", "--format", "csv"])
    assert not any(name.startswith("hand") for name in without_arm.stdout.splitlines()[0].split(","))


@pytest.mark.parametrize("fmt", ["json", "csv", "trajectory"])
def test_text_formats_write_no_negative_zero(tmp_path, fmt):
    motion = mr.reach([0, 0], [0, 0.5], 0.2, settle=0.0, rate=10)
    assert (np.signbit(motion.qd) & (motion.qd == 0)).any()  # the case has negative zeros to write
    out = tmp_path / f"m.{fmt}.txt"
    assert run([*RESTING_JOINT, "--format", fmt, "-o", str(out)]).exit_code == 0
    for text in (out.read_text(), run([*RESTING_JOINT, "--format", fmt]).stdout):
        assert re.search(r"-0\.0(?![0-9])", text) is None and re.search(r"(?<![0-9.e])0\.0\b", text)
    values = np.array(to_dict(motion)["qd"])
    assert not (np.signbit(values) & (values == 0)).any()


def test_trajectory_without_output_goes_to_standard_output():
    result = run([*PLANAR, "--format", "trajectory"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["joint_names"] == ["joint1", "joint2"] and len(data["points"]) == 56
    result = run([*PLANAR, "--format", "npz"])
    assert result.exit_code == 2 and "--format npz needs --output FILE" in result.output
    table = np.loadtxt(io.StringIO(run([*PLANAR, "--format", "csv"]).stdout), delimiter=",", skiprows=1)
    assert table.shape == (56, 1 + 6 + 2)


# ---------------------------------------------------------------- help texts
def test_help_texts_give_the_refit_time_in_words_not_a_number_that_drifts():
    commands = ("sigma-table", "reproduce", "plan", "fit-preset", "validate-human", "compare", "dataset", "view")
    helps = {command: " ".join(run([command, "--help"]).output.split()) for command in commands}
    assert {command for command, text in helps.items() if REFIT_TIME in text} == {"sigma-table", "reproduce"}
    typed = {
        command: re.findall(r"\babout \d+(?:\.\d+)? ?(?:s|ms|min)\b|minute", text) for command, text in helps.items()
    }
    assert not any(typed.values()), typed


def test_sigma_defaults_to_auto_where_the_arm_has_it():
    sigma = np.array(json.loads(run(HUMAN).stdout)["sigma"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mr.sigma.SigmaRangeWarning)  # the CLI shows it; not checked here
        expected = mr.sigma.for_arm(mr.HumanArm(), HUMAN_START, HUMAN_GOAL)[0]
    np.testing.assert_allclose(sigma, expected, rtol=1e-15)
    assert not np.allclose(sigma, 0.2)
    planar = np.array(json.loads(run(PLANAR).stdout)["sigma"])
    np.testing.assert_allclose(planar, mr.sigma.planar([0, 1.5], [0.4, 1.0]), rtol=1e-15)
    plain = json.loads(run(["plan", "--start", "0,1.5", "--goal", "0.4,1.0", "--rate", "50"]).stdout)["sigma"]
    assert plain == [0.2, 0.2]  # no arm: no 'auto'
    preset = mr.reach(HUMAN_START, HUMAN_GOAL, 0.8, arm=mr.HumanArm(), preset="human", rate=50)
    with_preset = json.loads(run([*HUMAN, "--preset", "human"]).stdout)["sigma"]
    np.testing.assert_allclose(with_preset, preset.sigma, rtol=1e-15)  # a preset brings its own sigma
    help_text = " ".join(run(["plan", "--help"]).output.split())
    assert "else 'auto' with such an arm" in help_text and "--arm human" in help_text


def test_validate_human_help_names_both_layouts():
    text = " ".join(run(["validate-human", "--help"]).output.split())
    for needed in ("MiaH-kin/UE_ADLdatabase", "ADLinfo.xlsx", "participants.csv, raw/, angles/, static/"):
        assert needed in text
