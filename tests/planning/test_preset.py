"""Preset: values per joint, reach arguments, file round trip, the shipped preset, and errors naming the field."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import mvreach
from mvreach.arms import PlanarArm
from mvreach.arms.human import HumanArm
from mvreach.planning.preset import GROUPS, Preset, load_preset, preset_from_dict

PRESET = Preset(0.1, 0.2, 0.3, velocity_weight=0.05, acceleration_factor=2.0, lag=0.04, settle_fraction=0.25)


def test_sigma_and_weights_per_joint() -> None:
    assert PRESET.sigma(7).tolist() == [0.1, 0.1, 0.1, 0.2, 0.3, 0.3, 0.3]
    weights = PRESET.weights(7)
    assert weights.shape == (21,)
    assert np.allclose(weights[:7], 1.0) and np.allclose(weights[7:14], 0.05)
    assert np.allclose(weights[14:], 2.0 * 0.05 * 0.04**2)  # factor * velocity weight * lag^2
    assert replace(PRESET, lag=0.0).weights(7).shape == (14,)  # no acceleration state without a lag
    assert PRESET.sigma(2, shoulder_joints=(0,), elbow_joint=1).tolist() == [0.1, 0.2]
    assert PRESET.groups(7) == {"shoulder": (0, 1, 2), "elbow": (3,), "distal": (4, 5, 6)}


def test_reach_arguments_split_the_duration() -> None:
    arguments = PRESET.reach_arguments(7, 0.9)
    assert set(arguments) == {"sigma", "weights", "lag", "settle"}
    assert arguments["settle"] == pytest.approx(0.9 * 0.25 / 0.75) and arguments["lag"] == 0.04
    total = PRESET.reach_kwargs(HumanArm(), 1.2)
    assert total["duration"] == pytest.approx(0.9) and total["settle"] == pytest.approx(0.3)
    assert np.array_equal(total["sigma"], arguments["sigma"])
    planar = PRESET.reach_kwargs(PlanarArm([0.3, 0.3]), 1.0)  # declares shoulder_joints / elbow_joint
    assert planar["sigma"].tolist() == [0.1, 0.2]


def test_reach_runs_with_the_arguments() -> None:
    start, goal = np.zeros(7), np.radians([20.0, 10.0, -5.0, 30.0, 5.0, -10.0, 3.0])
    motion = mvreach.reach(start, goal, rate=200.0, **PRESET.reach_kwargs(7, 1.0))
    assert motion.t[-1] == pytest.approx(1.0) and np.allclose(motion.q[-1], goal, atol=1e-9)


def test_other_joint_counts_need_declared_groups() -> None:
    with pytest.raises(ValueError, match="shoulder_joints and elbow_joint"):
        PRESET.sigma(6)
    with pytest.raises(ValueError, match="distinct joint indices"):
        PRESET.sigma(3, shoulder_joints=(0, 1), elbow_joint=1)
    with pytest.raises(ValueError, match="n_joints"):
        PRESET.weights(0)
    with pytest.raises(ValueError, match="duration"):
        PRESET.reach_arguments(7, -1.0)
    with pytest.raises(TypeError, match="arm"):
        PRESET.reach_kwargs("seven", 1.0)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"shoulder_sigma": 0.0}, "shoulder_sigma"),
        ({"velocity_weight": -1.0}, "velocity_weight"),
        ({"lag": -0.01}, "lag"),
        ({"settle_fraction": 1.0}, "settle_fraction"),
        ({"acceleration_factor": float("nan")}, "acceleration_factor"),
        ({"distal_sigma": True}, "distal_sigma"),
    ],
)
def test_invalid_values_name_the_field(change: dict[str, object], message: str) -> None:
    with pytest.raises((ValueError, TypeError), match=message):  # a bool is a TypeError
        replace(PRESET, **change)  # type: ignore[arg-type]


def test_file_round_trip(tmp_path: Path) -> None:
    preset = replace(PRESET, provenance={"participants": ["P1"], "note": "test"})
    path = preset.save(tmp_path / "sub" / "p.json")
    loaded = load_preset(path)
    assert loaded == preset and loaded.provenance == preset.provenance
    assert load_preset(str(path)) == preset
    data = json.loads(preset.to_json())
    assert data["format"] == "mvreach-preset" and set(data["sigma"]) == set(GROUPS)
    assert preset_from_dict(data) == preset


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("lag"), "missing field 'lag'"),
        (lambda d: d.update(lags=0.1), "unknown field 'lags'"),
        (lambda d: d.update(sigma={"shoulder": 0.1}), "field 'sigma'"),
        (lambda d: d["sigma"].update(elbow="fast"), "sigma.elbow"),
        (lambda d: d.update(settle_fraction=2.0), "settle_fraction"),
        (lambda d: d.update(format="other"), "field 'format'"),
    ],
)
def test_malformed_files_name_the_field(tmp_path: Path, edit, message: str) -> None:  # type: ignore[no-untyped-def]
    data = json.loads(PRESET.to_json())
    edit(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=message) as caught:
        load_preset(path)
    assert str(path) in str(caught.value)


def test_unknown_names_and_missing_files(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown preset 'robot'.*human"):
        load_preset("robot")
    with pytest.raises(FileNotFoundError, match="not found"):
        load_preset(tmp_path / "absent.json")
    (tmp_path / "broken.json").write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        load_preset(tmp_path / "broken.json")
    with pytest.raises(TypeError, match="name_or_path"):
        load_preset(3)  # type: ignore[arg-type]


def test_shipped_human_preset() -> None:
    preset = load_preset("human")
    assert preset.provenance["participants"] == [f"ADL00{k}" for k in range(1, 9)]
    assert preset.provenance["package_version"] and preset.provenance["command"].startswith("mvreach fit-preset")
    assert preset.provenance["objective"]["value"] < preset.provenance["objective"]["start_value"]
    assert preset.lag > 0.0  # fitted with the smooth-onset law
    assert preset.sigma(7).shape == (7,) and preset.weights(7).shape == (21,)


def test_the_presets_own_part_is_made_once_per_layout_and_cannot_be_changed():
    """problem_part without overrides is remembered per preset and arm layout: the same arrays as made afresh
    (read-only, so no problem can change another's), a new layout or an override made anew."""
    preset = load_preset("human")
    first = preset.problem_part(7)
    assert preset.problem_part(7) is first
    np.testing.assert_array_equal(first.sigma, preset.sigma(7))
    np.testing.assert_array_equal(first.weights, preset.weights(7))
    with pytest.raises(ValueError, match="read-only"):
        first.sigma[0] = 1.0
    other = preset.problem_part(5, shoulder_joints=(0, 1), elbow_joint=2)
    assert other is not first and other.sigma.shape == (5,)
    overridden = preset.problem_part(7, lag=0.0)
    assert overridden is not first and overridden.weights.shape == (14,)
    changed = replace(preset, shoulder_sigma=0.3)  # another preset: its own part
    assert changed.problem_part(7).sigma[0] == 0.3
