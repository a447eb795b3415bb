"""Preset fitting: fast measures equal the validation's, the objective's parts, a fit that lowers J, the CLI."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from references.human import DATA, joint_minimum_jerk, make_dataset, synthetic_trial
from scipy import special

from mvreach.cli import main
from mvreach.evaluation.mvreach_models import PresetLaw, preset_motion
from mvreach.evaluation.trial_measures import compare_trial
from mvreach.human import fit
from mvreach.human.fit import (
    BOUNDS,
    DEFAULT_START,
    MEASURES,
    Objective,
    fit_preset,
    measure_motion,
    measure_preset,
    prepare_trial,
    trimmed_mean,
)
from mvreach.human.recordings import open_dataset
from mvreach.planning.preset import Preset, load_preset

PRESET = Preset(0.15, 0.25, 0.35, velocity_weight=0.1, lag=0.05, settle_fraction=0.2)


@pytest.fixture(scope="module")
def real_trials() -> list:
    """Two participants x three trials of the development set."""
    dataset = open_dataset(DATA)
    picked = [t for t in dataset.trials if t.participant in ("ADL001", "ADL005")]
    return [dataset.load(t) for t in picked[:3] + picked[-3:]]


def recorded_like_trial(preset: Preset, duration: float = 1.0):  # type: ignore[no-untyped-def]
    """A synthetic trial whose recorded angles are the preset's own motion (hand = FK of them + offset)."""
    q = joint_minimum_jerk(duration)
    trial = synthetic_trial(q)
    motion = preset_motion(preset, trial)
    return synthetic_trial(motion.q)


# ---------------------------------------------------------------- the fast measures are the validation's
def test_fast_measures_equal_compare_trial_on_a_synthetic_trial() -> None:
    trial = synthetic_trial(joint_minimum_jerk(1.1))
    prepared = prepare_trial(trial)
    result, _ = compare_trial(trial, {"preset": PresetLaw(PRESET)})
    values, failed = measure_preset(PRESET, [prepared])
    assert not failed.any()
    for k, name in enumerate(MEASURES):
        assert values[0, k] == pytest.approx(result.models["preset"][name], rel=1e-12, abs=1e-12)
        assert prepared.reference[k] == pytest.approx(result.models["minimum_jerk_joint"][name], abs=1e-9)


@pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
def test_fast_measures_equal_compare_trial_on_real_trials(real_trials: list) -> None:
    prepared_trials = [prepare_trial(trial) for trial in real_trials[:2]]
    values, _ = measure_preset(PRESET, prepared_trials)
    for trial, row in zip(real_trials[:2], values, strict=True):
        result, _ = compare_trial(trial, {"preset": PresetLaw(PRESET)}, baselines=False)
        assert row[:4] == pytest.approx([result.models["preset"][name] for name in MEASURES], rel=1e-10)


def test_measure_motion_of_the_recording_itself_is_perfect() -> None:
    trial = recorded_like_trial(PRESET)
    prepared = prepare_trial(trial)
    values = measure_motion(prepared, trial.t, trial.q)
    assert values[0] == pytest.approx(0.0, abs=1e-12) and values[1] == pytest.approx(1.0)
    assert values[2] == 0.0 and values[4] == pytest.approx(0.0, abs=1e-12)


# ---------------------------------------------------------------- objective
def test_trimmed_mean_known_values() -> None:
    values = np.array([[1.0], [2.0], [3.0], [4.0], [100.0]])
    assert trimmed_mean(values, 0.0)[0] == pytest.approx(22.0)
    assert trimmed_mean(values, 0.2)[0] == pytest.approx(3.0)  # drops 1 and 100
    assert trimmed_mean(values, 0.49)[0] == pytest.approx(3.0)  # the median, never empty


def test_objective_of_the_reference_itself() -> None:
    reference = np.random.default_rng(0).uniform(0.1, 1.0, size=(30, 5))
    reference[:, 1] = 1.0 - reference[:, 1]  # R^2 in (0, 0.9]
    none_failed = np.zeros(30, dtype=bool)
    terms = Objective(worst_weight=0.0, margin=1.0).terms(reference, none_failed, reference)
    assert terms["value"] == pytest.approx(1.0) and terms["median_penalty"] == 0.0
    assert all(r == pytest.approx(1.0) for r in terms["ratio"].values())
    charged = Objective(margin=0.9).terms(reference, none_failed, reference)
    assert charged["median_penalty"] == pytest.approx(10.0 * 4 * 0.1**2)
    better = reference.copy()
    better[:, [0, 3, 4]] *= 0.5
    assert Objective().terms(better, none_failed, reference)["value"] < charged["value"]
    failing = Objective().terms(reference, np.r_[np.ones(3, dtype=bool), np.zeros(27, dtype=bool)], reference)
    assert failing["value"] > charged["value"]


# ---------------------------------------------------------------- fitting
def test_fit_recovers_a_lower_objective_on_synthetic_trials() -> None:
    truth = replace(PRESET, lag=0.08)
    trials = [recorded_like_trial(truth, duration) for duration in (0.8, 1.0, 1.3)]
    result = fit_preset(trials, max_evaluations=60, screen=8)
    assert result.objective < result.start_objective
    assert result.evaluations >= 60 and result.preset.provenance["n_trials"] == 3
    assert result.preset.provenance["participants"] == ["P01"]


@pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
def test_fit_lowers_the_objective_on_real_trials(real_trials: list) -> None:
    prepared_trials = [prepare_trial(trial) for trial in real_trials]
    result = fit_preset(prepared_trials, max_evaluations=50, screen=10)
    assert result.objective < 0.95 * result.start_objective
    again = fit_preset(prepared_trials, max_evaluations=50, screen=10)
    assert again.preset == result.preset  # deterministic
    provenance = result.preset.provenance
    assert provenance["participants"] == ["ADL001", "ADL005"] and provenance["objective"]["value"] == result.objective
    assert set(result.medians) == set(MEASURES) == set(result.reference_medians)


def test_fixed_parameters_are_held() -> None:
    trials = [recorded_like_trial(PRESET)]
    result = fit_preset(trials, max_evaluations=25, screen=0, fixed={"lag": 0.0, "settle_fraction": 0.25})
    assert result.preset.lag == 0.0 and result.preset.settle_fraction == 0.25
    assert result.preset.acceleration_factor == DEFAULT_START.acceleration_factor
    assert result.preset.provenance["fixed"]["lag"] == 0.0


def _search_coordinate(name: str, value: float) -> float:
    """The search coordinate of a parameter value, written independently of the fit: logit of the settling
    share, log of every other parameter (scipy's ``logit``, numpy's ``log``)."""
    return float(special.logit(value) if name == "settle_fraction" else np.log(value))


@pytest.mark.parametrize("name", list(BOUNDS))
def test_search_coordinates_map_onto_the_bounds(name: str) -> None:
    """The fit's parameter map (``_to_preset``) against the independent one: inside the bounds it is the inverse
    of log / logit (and ``_to_vector`` its inverse), beyond them the value is the bound itself, and the
    parameters not searched keep the base preset's values."""
    low, high = BOUNDS[name]
    inside = np.linspace(low, high, 7)[1:-1] if name == "settle_fraction" else np.geomspace(low, high, 7)[1:-1]
    for value in inside:
        x = _search_coordinate(name, value)
        preset = fit._to_preset(np.array([x]), [name], DEFAULT_START)
        assert getattr(preset, name) == pytest.approx(value, rel=1e-12)
        assert fit._to_vector(preset, [name])[0] == pytest.approx(x, rel=1e-12, abs=1e-12)
        for other in BOUNDS:
            if other != name:
                assert getattr(preset, other) == getattr(DEFAULT_START, other)
    below = fit._to_preset(np.array([_search_coordinate(name, 0.5 * low)]), [name], DEFAULT_START)
    above_value = 0.5 * (1.0 + high) if name == "settle_fraction" else 2.0 * high
    above = fit._to_preset(np.array([_search_coordinate(name, above_value)]), [name], DEFAULT_START)
    assert getattr(below, name) == low and getattr(above, name) == high


def test_screen_spans_the_bounds() -> None:
    """The Sobol screen's points lie within the bounds in search coordinates and reach both halves of each."""
    names = list(BOUNDS)
    points = fit._screen_points(names, 32)
    low = np.array([_search_coordinate(name, BOUNDS[name][0]) for name in names])
    high = np.array([_search_coordinate(name, BOUNDS[name][1]) for name in names])
    assert points.shape == (32, len(names))
    assert np.all(points >= low) and np.all(points <= high)
    middle = 0.5 * (low + high)
    assert np.all((points < middle).any(axis=0)) and np.all((points > middle).any(axis=0))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"max_evaluations": 5}, "max_evaluations"),
        ({"fixed": {"sigma": 0.2}}, "unknown parameter 'sigma'"),
        ({"screen": -1}, "screen"),
    ],
)
def test_fit_errors_name_the_argument(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        fit_preset([synthetic_trial(joint_minimum_jerk())], **kwargs)


def test_fit_needs_trials() -> None:
    with pytest.raises(ValueError, match="at least one trial"):
        fit_preset([])


# ---------------------------------------------------------------- command line
@pytest.fixture(scope="module")
def small_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    people = {"SUB01": (1.7, 320.0, 250.0), "SUB02": (1.6, 290.0, 240.0)}
    root = tmp_path_factory.mktemp("fit") / "data"
    return make_dataset(root, people, ["SUB01FR1", "SUB01AL1", "SUB02FR1", "SUB02AR1"])


def test_cli_fit_preset_writes_a_loadable_file(small_folder: Path, tmp_path: Path) -> None:
    out = tmp_path / "preset.json"
    args = ["fit-preset", str(small_folder), "--out", str(out), "--participants", "SUB01", "--evaluations", "24"]
    result = CliRunner().invoke(main, [*args, "--fix", "lag=0.05", "--quiet"])
    assert result.exit_code == 0, result.output
    preset = load_preset(out)
    assert preset.lag == 0.05 and preset.provenance["participants"] == ["SUB01"]
    assert "--participants SUB01" in preset.provenance["command"] and preset.provenance["n_trials"] == 2
    assert json.loads(out.read_text())["format"] == "mvreach-preset"


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--participants", "SUB09"], "SUB09: not among the participants"),
        (["--fix", "lag"], "NAME=VALUE"),
        (["--fix", "speed=1"], "unknown parameter 'speed'"),
        (["--evaluations", "3"], "--evaluations"),
    ],
)
def test_cli_fit_preset_bad_inputs(small_folder: Path, tmp_path: Path, extra: list[str], message: str) -> None:
    result = CliRunner().invoke(main, ["fit-preset", str(small_folder), "--out", str(tmp_path / "p.json"), *extra])
    assert result.exit_code != 0 and message in result.output
