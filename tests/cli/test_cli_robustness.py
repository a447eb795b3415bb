"""The CLI's refusals and error reports: sample bound, huge inputs, NaN, output paths, formats, bad rows.

Each test pins one fix found by the CLI fuzzing campaign (tests/test_cli_fuzz.py); the last ones run the real
``mvreach`` entry point in a subprocess to show what a user sees.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from references.human import make_dataset

import mvreach as mr
import mvreach.cli.plan
import mvreach.core.rollout
import mvreach.planning.resolve
from mvreach.cli import main
from mvreach.core.sampling import sample_times
from mvreach.export import write_motion
from mvreach.human.dataset import open_dataset, read_participants
from mvreach.planning.problem import ReachProblem

BASE = ["plan", "--start", "0,1.5", "--goal", "0.4,1.0"]
MVREACH = Path(sys.executable).parent / "mvreach"


def run(args: list[str]):
    result = CliRunner().invoke(main, args)
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return result


@pytest.fixture
def no_planning(monkeypatch):
    """mvreach.reach replaced by a function that fails the test: a refusal must come before any planning."""

    def fail(*args, **kwargs):
        raise AssertionError("mvreach.reach was called")

    monkeypatch.setattr(ReachProblem, "sample", fail)


# ---------------------------------------------------------------- the sample bound, before planning
@pytest.mark.parametrize(
    ("extra", "named"),
    [
        (["--duration", "1e308"], "--duration"),
        (["--duration", "1e6", "--settle", "2"], "--duration / --settle"),
        (["--rate", "1e9"], "--rate"),
        (["--duration", "900", "--rate", "1200"], "--duration / --rate"),
        (["--max-velocity", "1e-9"], "--max-velocity"),  # the duration search would start at 4e8 s
        # the fixed-sigma search: its bound is inf; it walks up to 30 sigma
        (["--duration", "0.87", "--max-velocity", "5e-324", "--timing", "fixed-sigma"], "--max-velocity"),
        (["--max-acceleration", "1", "--sigma", "50", "--timing", "fixed-sigma"], "--max-acceleration / --sigma"),
    ],
)
def test_too_many_samples_are_refused_before_planning(no_planning, extra, named):
    result = run([*BASE, *extra])
    assert result.exit_code == 2
    assert f"Invalid value for {named}: " in result.output and "1,000,000 samples per motion" in result.output


def test_the_sample_bound_is_the_number_of_samples_planned(monkeypatch):
    """Under the bound the motion is planned and has at most MAX_SAMPLES samples; just over it, refused. The
    count is the length of the sample times (mvreach.core.sampling.sample_times), not (duration + settle) x rate."""
    monkeypatch.setattr(mvreach.cli.plan, "MAX_SAMPLES", 500)
    rng = np.random.default_rng(3)
    outcomes = set()
    for _ in range(12):
        duration, settle, rate = (
            float(x) for x in (rng.uniform(0.05, 1), rng.choice([0, rng.uniform(0, 0.5)]), rng.uniform(50, 900))
        )
        samples = sample_times(duration, settle, rate).shape[0]
        args = [*BASE, "--duration", f"{duration!r}", "--settle", f"{settle!r}", "--rate", f"{rate!r}"]
        result = run(args)
        outcomes.add(samples > 500)
        if samples > 500:
            assert result.exit_code == 2 and "500 samples per motion" in result.output
        else:
            assert result.exit_code == 0, result.output
            assert len(json.loads(result.stdout)["t"]) == samples <= 500
    assert outcomes == {True, False}
    for duration, count in ((4.693, 500), (4.6951, 501)):  # (duration + 0.3 s) x 100 Hz + 1 = 500.3, 500.51
        assert sample_times(duration, 0.3, 100.0).shape[0] == count
        result = run([*BASE, "--duration", str(duration), "--settle", "0.3", "--rate", "100"])
        assert (result.exit_code == 0) == (count <= 500), result.output
    # the duration search within limits: every motion it plans stays under the bound it was given
    planned = []
    sample_motion = mvreach.core.rollout.sample_motion

    def counting(*args, **kwargs):
        motion = sample_motion(*args, **kwargs)
        planned.append(motion.t.shape[0])
        return motion

    monkeypatch.setattr(mvreach.core.rollout, "sample_motion", counting)
    monkeypatch.setattr(mvreach.cli.plan, "MAX_SAMPLES", 20_000)
    result = run([*BASE, "--max-velocity", "0.04", "--rate", "1000", "--timing", "fixed-sigma"])
    assert result.exit_code == 2 and not planned  # a search up to 2 x 9.1 s: refused before planning
    result = run([*BASE, "--max-velocity", "0.004", "--rate", "1000"])  # stretched to 156 s: refused
    assert result.exit_code == 2 and "the motion stretched in time" in result.output
    assert planned and max(planned) <= 500  # only the reference at 1 s, on its check grid
    planned.clear()
    result = run([*BASE, "--max-velocity", "0.5", "--rate", "1000"])
    assert result.exit_code == 0 and planned and max(planned) <= 20_000


# ---------------------------------------------------------------- huge inputs, NaN and unexpected errors
@pytest.mark.parametrize(
    ("extra", "named"),
    [
        (["--start", "1e308,1"], "--start"),
        (["--goal", "-1e308,0.4"], "--goal"),
        (["--goal", "1e5,0"], "--goal"),
        (["--start", "nan,1"], "--start"),
        (["--sigma", "inf"], "--sigma"),
        (["--duration", "nan"], "'--duration'"),
        (["--rate", "inf"], "'--rate'"),
    ],
)
def test_huge_or_non_finite_inputs_are_refused(no_planning, extra, named):
    args = dict(zip(BASE[1::2], BASE[2::2], strict=True)) | dict(zip(extra[::2], extra[1::2], strict=True))
    result = run(["plan", *[x for item in args.items() for x in item]])
    assert result.exit_code == 2 and f"Invalid value for {named}" in result.output


def test_a_non_finite_motion_is_never_written_and_its_cause_is_named(tmp_path, monkeypatch):
    """A library that returns NaN for some accepted input (here: any lag) is caught and the option named."""
    sample = ReachProblem.sample

    def nan_with_lag(problem, *args, **kwargs):
        motion = sample(problem, *args, **kwargs)
        if not np.any(problem.lag > 0.0):
            return motion
        qd = motion.qd.copy()
        qd[5, 1] = np.nan
        return replace(motion, qd=qd)

    monkeypatch.setattr(ReachProblem, "sample", nan_with_lag)
    out = tmp_path / "m.json"
    result = run([*BASE, "--rate", "100", "--lag", "0.05", "-o", str(out)])
    assert result.exit_code == 1 and not out.exists()
    assert "qd[5, 1] = nan (t = 0.05 s)" in result.output and "it comes from --lag 0.05" in result.output
    result = run([*BASE, "--rate", "100", "--lag", "0.05"])  # standard output too
    assert result.exit_code == 1 and result.stdout == ""
    assert run([*BASE, "--rate", "100"]).exit_code == 0


@pytest.mark.parametrize(
    ("error", "shown"),
    [(ZeroDivisionError("division by zero"), "internal error, ZeroDivisionError: division by zero"),
     (MemoryError("Unable to allocate 8 GiB"), "out of memory: MemoryError: Unable to allocate 8 GiB"),
     (OverflowError("cannot convert float infinity to integer"), "OverflowError: cannot convert")],
)  # fmt: skip
def test_unexpected_errors_are_one_line_with_their_type(monkeypatch, error, shown):
    def broken(*args, **kwargs):
        raise error

    monkeypatch.setattr(ReachProblem, "sample", broken)
    result = run(BASE)
    assert result.exit_code == 1 and shown in result.output and len(result.output.strip().splitlines()) == 1
    monkeypatch.setenv("MVREACH_TRACEBACK", "1")
    assert CliRunner().invoke(main, BASE).exception is error  # not hidden when asked for


def test_warnings_are_one_line(monkeypatch):
    sample = ReachProblem.sample

    def warning(problem, *args, **kwargs):
        warnings.warn("joint 'elbow' leaves its limits by 0.1 rad", mr.JointLimitWarning, stacklevel=2)
        return sample(problem, *args, **kwargs)

    monkeypatch.setattr(ReachProblem, "sample", warning)
    result = run([*BASE, "--rate", "50"])
    assert result.exit_code == 0
    assert "warning: JointLimitWarning: joint 'elbow' leaves its limits by 0.1 rad\n" in result.stderr
    assert "warnings.warn" not in result.stderr


# ---------------------------------------------------------------- output files and formats
def test_the_path_written_is_the_path_given_in_the_format_given(tmp_path):
    out = tmp_path / "m.csv"
    result = run([*BASE, "--rate", "100", "-o", str(out), "--format", "npz"])
    assert result.exit_code == 0 and f"wrote {out} (npz, 111 samples, 2 joints)" in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.csv"]
    with np.load(out) as archive:
        assert archive["q"].shape == (111, 2)
    upper = tmp_path / "m.CSV"  # the extension says the format in any case
    assert run([*BASE, "--rate", "100", "-o", str(upper)]).exit_code == 0
    assert upper.read_text().startswith("t,q_joint1")
    motion = mr.reach([0.0], [1.0], 0.5, rate=100)
    assert write_motion(motion, tmp_path / "bare", "npz") == tmp_path / "bare" and (tmp_path / "bare").is_file()


def test_an_unknown_extension_is_refused_before_planning(tmp_path, no_planning):
    result = run([*BASE, "-o", str(tmp_path / "m.txt")])
    assert result.exit_code == 2 and "--output / --format" in result.output and ".json, .csv, .npz" in result.output
    assert not list(tmp_path.iterdir())


def test_write_motion_refuses_nan(tmp_path):
    motion = mr.reach([0.0], [1.0], 0.5, rate=100)
    broken = replace(motion, q=np.where(motion.t[:, None] > 0.3, np.inf, motion.q))
    for fmt in ("json", "csv", "npz", "trajectory"):
        with pytest.raises(ValueError, match=r"q\[31, 0\] = inf"):
            write_motion(broken, tmp_path / f"m.{fmt}", fmt)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("bad", ["missing/m.csv", "file.txt/m.csv"])
def test_plan_checks_output_paths_before_planning(tmp_path, no_planning, bad):
    (tmp_path / "file.txt").write_text("a file")
    for flag in ("-o", "--plot"):
        result = run([*BASE, flag, str(tmp_path / bad)])
        assert result.exit_code == 2 and "Traceback" not in result.output
        assert any(why in result.output for why in ("does not exist", "is not a folder", "is a directory"))


def test_long_commands_check_output_paths_first(tmp_path, monkeypatch):
    """sigma-table, fit-preset, validate-human and reproduce refuse bad outputs before their long work."""
    import mvreach.experiments.reproduce
    import mvreach.experiments.sigma_table_fit
    import mvreach.human.fit
    import mvreach.human.validate

    def fail(*args, **kwargs):
        raise AssertionError("the long work started")

    for module, name in [
        (mvreach.experiments.sigma_table_fit, "regenerate_table"),
        (mvreach.human.fit, "fit_preset"),
        (mvreach.human.validate, "run_validation"),
        (mvreach.experiments.reproduce, "reproduce"),
    ]:
        monkeypatch.setattr(module, name, fail)  # fmt: skip
    data = make_dataset(tmp_path / "data", {"SUB01": (1.7, 320.0, 250.0)}, ["SUB01FR1"])
    (tmp_path / "file.txt").write_text("a file")
    missing, under_file = str(tmp_path / "missing" / "t.json"), str(tmp_path / "file.txt" / "out")
    for args in (
        ["sigma-table", "-o", missing],
        ["sigma-table", "-o", str(tmp_path / "t.json"), "--plot", missing],
        ["fit-preset", str(data), "--out", missing],
        ["fit-preset", str(data), "--out", str(tmp_path / "p.json"), "--fix", "unknown=1"],
        ["validate-human", str(data), "--out", under_file],
        ["validate-human", str(data), "--out", str(tmp_path / "out"), "--sigma", "0.1,0.2"],
        ["reproduce", "--out", under_file],
    ):
        result = run(args)
        assert result.exit_code == 2, (args, result.output)
        assert "does not exist" in result.output or "is a file" in result.output or "expected one" in result.output \
            or "unknown parameter 'unknown'" in result.output, result.output  # fmt: skip


# ---------------------------------------------------------------- validate-human: a bad participant row
def _bad_row_dataset(root: Path) -> Path:
    people = {"SUB01": (1.7, 320.0, 250.0), "SUB02": (1.6, 290.0, 240.0)}
    make_dataset(root, people, ["SUB01FR1", "SUB01AL1", "SUB02FR1"])
    lines = (root / "participants.csv").read_text().splitlines()
    lines[2] = lines[2].replace(",1.6,", ",tall,")  # SUB02's height, line 3
    (root / "participants.csv").write_text("\n".join(lines) + "\n")
    return root


def test_a_bad_participant_row_is_skipped_with_file_and_line(tmp_path):
    root = _bad_row_dataset(tmp_path / "data")
    with pytest.raises(ValueError, match=r"line 3 \(SUB02\), column Height: 'tall' is not a number"):
        read_participants(root / "participants.csv")  # strict without a dict to collect the skipped rows
    dataset = open_dataset(root)
    assert set(dataset.participants) == {"SUB01"} and "SUB02" in dataset.skipped_participants
    assert dataset.notes[0].startswith(f"{root / 'participants.csv'}: line 3 (SUB02), column Height")
    with pytest.raises(ValueError, match=r"participant 'SUB02' has no usable row \(.*line 3"):
        dataset.load("SUB02FR1")
    out = tmp_path / "out"
    result = run(["validate-human", str(root), "--out", str(out), "--preset", "none", "--preset-folds", "0",
                  "--no-calibrate", "--no-figures", "--quiet"])  # fmt: skip
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_trials"] == 2 and summary["participants"] == ["SUB01"]
    assert any("line 3 (SUB02)" in note and "participant row skipped" in note for note in summary["skipped"])
    assert any(note.startswith("SUB02FR1: participant 'SUB02'") for note in summary["skipped"])
    assert "skipped 2" in result.stderr


def test_no_usable_participant_row_is_an_error(tmp_path):
    path = tmp_path / "participants.csv"
    path.write_text("Participant,Height,LUA,LLA,RUA,RLA\nP1,tall,300,250,300,250\nP2,1.7,0,250,300,250\n")
    skipped: dict[str, str] = {}
    with pytest.raises(ValueError, match=r"no usable participant rows: .*line 2 \(P1\).*line 3 \(P2\)"):
        read_participants(path, skipped=skipped)
    assert set(skipped) == {"P1", "P2"}


# ---------------------------------------------------------------- what a user sees (the real entry point)
@pytest.mark.skipif(not MVREACH.is_file(), reason="mvreach entry point not installed next to this Python")
def test_reproducers_through_the_entry_point(tmp_path):
    environment = {**os.environ, "MPLBACKEND": "Agg"}
    environment.pop("MVREACH_TRACEBACK", None)
    cases = [
        (["--duration", "1e308"], 2, "Invalid value for --duration"),
        (["--duration", "1e6", "--settle", "2"], 2, "1,000,000 samples per motion"),
        (["--rate", "1e9"], 2, "Invalid value for --rate"),
        (["--start", "1e308,1"], 2, "Invalid value for --start"),
        (["-o", str(tmp_path / "m.csv"), "--format", "npz", "--rate", "50"], 0, f"wrote {tmp_path / 'm.csv'} (npz"),
    ]
    for extra, code, message in cases:
        done = subprocess.run([str(MVREACH), *BASE, *extra], capture_output=True, text=True, env=environment)
        assert done.returncode == code and message in done.stderr, (extra, done.stderr)
        assert "Traceback" not in done.stderr and (code == 0 or done.stdout == "")
    done = subprocess.run([str(MVREACH), "sigma-table", "-o", str(tmp_path / "dir" / "t.json")],
                          capture_output=True, text=True, env=environment, timeout=60)  # fmt: skip
    assert done.returncode == 2 and "folder" in done.stderr and "does not exist" in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.csv"]


def test_a_hand_goal_is_solved_once(tmp_path, monkeypatch):
    """``mvreach plan`` resolves the problem once, for its sample bound and its motion: one inverse kinematics."""
    solve_ik = mvreach.planning.resolve.solve_ik
    calls = []

    def counted(*args, **kwargs):
        calls.append(args)
        return solve_ik(*args, **kwargs)

    monkeypatch.setattr(mvreach.planning.resolve, "solve_ik", counted)
    out = tmp_path / "m.json"
    result = run(["plan", "--lengths", "0.35,0.35", "--start", "0,1.5", "--goal-hand", "0.3,0.3", "--rate", "100",
                  "-o", str(out)])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert len(calls) == 1 and out.exists()
