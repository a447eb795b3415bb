"""``fit-preset --fix``: held values checked before the work with the preset's rules, and a fit none of whose
evaluations runs exits non-zero without writing a preset (fuzzing finding 14 of issue 23)."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner
from references.human import joint_minimum_jerk, make_dataset, synthetic_trial

from mvreach.cli import main
from mvreach.human import fit
from mvreach.human.fit import DEFAULT_START, fit_preset
from mvreach.planning.preset import Preset
from mvreach.planning.reach import reach


@pytest.fixture(scope="module")
def small_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    people = {"SUB01": (1.7, 320.0, 250.0), "SUB02": (1.6, 290.0, 240.0)}
    root = tmp_path_factory.mktemp("fix") / "data"
    return make_dataset(root, people, ["SUB01FR1", "SUB01AL1", "SUB02FR1"])


def preset_refusal(**held: float) -> str:
    """The message :class:`Preset` itself gives for the start preset with ``held`` (the reference)."""
    with pytest.raises(ValueError) as refused:
        replace(DEFAULT_START, **held)
    return str(refused.value)


def fit_options() -> set[str]:
    """The long options of ``mvreach fit-preset``."""
    command = main.commands["fit-preset"]  # type: ignore[attr-defined]
    return {name for param in command.params for name in param.opts if name.startswith("--")} | {"--help"}


@pytest.mark.parametrize(
    ("item", "held"),
    [
        ("lag=1e308", {"lag": 1e308}),  # was an OverflowError ("internal error")
        ("lag=-1", {"lag": -1.0}),
        ("settle_fraction=1", {"settle_fraction": 1.0}),
        ("shoulder_sigma=0", {"shoulder_sigma": 0.0}),
    ],
)
def test_a_held_value_the_preset_refuses_is_named_before_any_work(
    small_folder: Path, tmp_path: Path, item: str, held: dict[str, float]
) -> None:
    out = tmp_path / "p.json"
    result = CliRunner().invoke(main, ["fit-preset", str(small_folder), "--out", str(out), "--fix", item, "--quiet"])
    assert result.exit_code == 2, result.output
    assert f"Invalid value for --fix: {item}: {preset_refusal(**held)}" in result.output
    assert "internal error" not in result.output and not out.exists()


def test_the_preset_refuses_acceleration_weights_that_overflow_instead_of_raising_overflow_error() -> None:
    with pytest.raises(ValueError, match=r"acceleration_factor x velocity_weight x lag\^2 .* must be finite"):
        Preset(0.2, 0.3, 0.4, velocity_weight=0.05, lag=1e308)
    huge = Preset(0.2, 0.3, 0.4, velocity_weight=0.05, lag=1e150)  # finite weights: reach's own rule decides
    with pytest.raises(ValueError, match="lag must be at most"):
        reach([0.0] * 7, [0.3] * 7, 0.8, preset=huge)


def test_fixed_parameters_is_checked_before_the_trials_are_prepared() -> None:
    with pytest.raises(ValueError, match=r"^fixed: acceleration_factor x velocity_weight"):
        fit_preset(["not a trial"], fixed={"lag": 1e308})  # type: ignore[list-item]
    assert fit.fixed_parameters({"lag": 0.0}) == {"lag": 0.0, "acceleration_factor": 1.0}


def test_a_fit_whose_evaluations_all_fail_exits_non_zero_and_writes_nothing(small_folder: Path, tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    args = ["fit-preset", str(small_folder), "--out", str(out), "--evaluations", "24", "--quiet"]
    result = CliRunner().invoke(main, [*args, "--fix", "velocity_weight=1e300"])
    assert result.exit_code == 1, result.output
    line = result.output.strip()
    assert line.startswith("error: --fix velocity_weight=1e300: no preset with velocity_weight 1e+300 runs on any")
    assert "velocity_weight in [0.001, 10]" in line and f"{out} was not written" in line
    assert "\n" not in line and not out.exists()
    named = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", line))
    assert named <= fit_options(), f"names options fit-preset lacks: {named - fit_options()}"


def test_the_library_fit_raises_when_no_preset_runs() -> None:
    trial = synthetic_trial(joint_minimum_jerk(0.9))
    held = {name: getattr(DEFAULT_START, name) for name in ("shoulder_sigma", "elbow_sigma", "distal_sigma")}
    held |= {"velocity_weight": 1e300, "acceleration_factor": 1.0, "lag": 0.06, "settle_fraction": 0.2}
    with pytest.raises(fit.NoRunnablePreset, match="mvreach.reach refuses it on trial P01FR1: duration") as refused:
        fit_preset([trial], max_evaluations=20, fixed=held)
    assert refused.value.evaluations == 1 and refused.value.n_trials == 1
