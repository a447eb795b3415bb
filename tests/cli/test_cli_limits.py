"""``mvreach plan`` under limits (issue 26): the messages name options as typed, and what they suggest plans
exactly what they say, the settling time included.

On the old code the refusal read "... is 0.602839 s (--durationNone, or no --duration on the command line, plans
at it)"; leaving out --duration then planned 0.6139 s (the settling time changed from 0.3 s to a share of t_f),
and a value just above its limit read as equal to it ("reaches 1 rad/s, above its velocity limit 1 rad/s").
"""

from __future__ import annotations

import json
import re
import shlex

import numpy as np
import pytest
from click.testing import CliRunner

import mvreach as mr
from mvreach.cli import main

BASE = ["plan", "--start", "0,1.5", "--goal", "0.4,1.0"]


def _plan(arguments: list[str]) -> tuple[int, str]:
    result = CliRunner().invoke(main, arguments)
    return result.exit_code, result.output


def _suggestion(output: str) -> tuple[float, float, list[str]]:
    """(t_f, settling time, the options it says to type instead of --duration) of a limit break's message."""
    found = re.search(
        r"t_f = ([\d.e+-]+) s \(\+ ([\d.e+-]+) s settling\).*plan it with no --duration, (--shape-duration \S+), "
        r"(--settle \S+)$",
        " ".join(output.split()),
    )
    assert found is not None, output
    return float(found.group(1)), float(found.group(2)), shlex.split(f"{found.group(3)} {found.group(4)}")


def _without_duration(arguments: list[str]) -> list[str]:
    index = arguments.index("--duration")
    return arguments[:index] + arguments[index + 2 :]


@pytest.mark.parametrize("settle", [None, "0.2"])
def test_a_breaking_duration_names_options_and_its_suggestion_plans_exactly_that(settle, tmp_path):
    arguments = [*BASE, "--duration", "0.3", "--max-velocity", "0.5", "--lag", "0.05", "--max-jerk", "200"]
    arguments += [] if settle is None else ["--settle", settle]
    code, output = _plan(arguments)
    assert code != 0 and "Traceback" not in output
    assert "None" not in output and "--durationNone" not in output
    assert re.search(r"joint 'joint\d' reaches [\d.]+ rad/s(\^3)?, [\d.e+-]+ % above its (velocity|jerk) limit", output)
    t_f, t_s, options = _suggestion(output)
    assert options[-1] == ("0.3" if settle is None else settle)  # the settling time the failed plan had
    out = tmp_path / "m.json"
    retry = [*_without_duration(arguments), *options, "-o", str(out)]
    if settle is not None:
        retry = retry[: retry.index("--settle")] + retry[retry.index("--settle") + 2 :] + options[-2:]
    code, output = _plan(retry)
    assert code == 0, output
    data = json.loads(out.read_text())
    assert t_f >= data["duration"] > t_f * (1 - 1e-5)  # the stated t_f, rounded up at its 6th digit
    assert data["settle"] == pytest.approx(t_s, rel=1e-3)
    assert np.abs(np.array(data["qd"])).max() == pytest.approx(0.5, rel=1e-4) or np.abs(
        np.array(data["qddd"])
    ).max() == pytest.approx(200.0, rel=1e-3)


def test_the_arms_own_limits_suggest_a_call_that_plans():
    """The panda's URDF velocity limits against the default 0.8 s: the suggested options keep the limits' timing
    (without --duration and --max-* the command line would fall back on 0.8 s again)."""
    arguments = ["plan", "--arm", "panda", "--start", "0,0,0,-2,0,1.6,0", "--goal", "2,1.5,2,-0.3,2,3.5,2", "--sigma",
                 "0.2"]  # fmt: skip
    code, output = _plan(arguments)
    assert code != 0 and "above its velocity limit 2.175 rad/s" in output
    t_f, _, options = _suggestion(output)
    assert options[:2] == ["--shape-duration", "0.8"]
    code, output = _plan([*arguments, *options])
    assert code == 0, output
    assert t_f >= json.loads(output)["duration"] > t_f * (1 - 1e-5)


def test_no_duration_under_limits_is_the_shape_stretched_and_tight():
    code, output = _plan([*BASE, "--max-velocity", "0.5"])
    assert code == 0, output
    data = json.loads(output)
    reference = mr.reach([0, 1.5], [0.4, 1.0], None, max_velocity=0.5)
    assert data["duration"] == reference.duration and data["settle"] == pytest.approx(0.375 * data["duration"])
    assert np.abs(np.array(data["qd"])).max() == pytest.approx(0.5, rel=1e-5)


def test_the_fixed_sigma_refusal_names_the_shape_timing():
    code, output = _plan(
        [*BASE, "--sigma", "0.02", "--settle", "0", "--max-velocity", "0.01", "--timing", "fixed-sigma"]
    )
    assert code != 0 and "no duration up to" in output and "--timing shape" in output and "Traceback" not in output
    code, output = _plan([*BASE, "--sigma", "0.02", "--settle", "0", "--max-velocity", "0.01"])
    assert code == 0, output
    assert np.abs(np.array(json.loads(output)["qd"])).max() == pytest.approx(0.01, rel=1e-4)


def test_shape_duration_with_a_duration_is_refused_naming_both():
    code, output = _plan([*BASE, "--duration", "0.8", "--shape-duration", "0.5", "--max-velocity", "1"])
    assert code != 0 and "--shape-duration is the movement time [s] of the shape kept" in output
    assert "give it without a duration" in output


def test_view_passes_every_motion_option_of_plan_on():
    """mvreach view shares plan's motion options: every one must reach the planner (its _MOTION_FLAGS), or view
    takes it and ignores it (--shape-duration and --timing were missed once). The arm options go their own way."""
    from mvreach.cli import main
    from mvreach.cli.view import _MOTION_FLAGS

    options = {name: {o for p in main.commands[name].params for o in p.opts} for name in ("plan", "view")}
    arm_options = {"--arm", "--lengths", "--tip", "--urdf"}
    assert (options["plan"] & options["view"]) - arm_options == set(_MOTION_FLAGS)
