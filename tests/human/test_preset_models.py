"""``mvreach fit-preset --only posture,duration``: the shipped human preset's posture model and natural duration
refitted from the development set, byte for byte, and only the parts named."""

from __future__ import annotations

import json
import os
from importlib import resources
from pathlib import Path

import pytest
from click.testing import CliRunner
from references.human import DATA

from mvreach.cli import main

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = resources.files("mvreach").joinpath("data", "preset_human.json")


@pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
def test_fit_preset_refits_the_shipped_posture_and_duration_byte_for_byte(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)  # the data path as the shipped provenance names it, relative to the repository
    data = os.path.relpath(DATA, ROOT)
    out = tmp_path / "preset.json"
    result = CliRunner().invoke(main, ["fit-preset", data, "--only", "posture,duration", "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    assert out.read_bytes() == SHIPPED.read_bytes()
    fitted = json.loads(out.read_text())
    assert fitted["posture"]["provenance"]["command"] == f"mvreach fit-preset {data} --only posture,duration"


@pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
def test_fit_preset_only_keeps_the_other_parts_of_the_base(tmp_path) -> None:
    shipped = json.loads(SHIPPED.read_text())
    base = dict(shipped, lag=0.05)  # another law: --only duration must keep it, and the posture model
    base_path = tmp_path / "base.json"
    base_path.write_text(json.dumps(base))
    out = tmp_path / "preset.json"
    args = ["fit-preset", str(DATA), "--only", "duration", "--base", str(base_path), "--out", str(out), "--quiet"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    fitted = json.loads(out.read_text())
    assert fitted["lag"] == 0.05 and fitted["posture"] == shipped["posture"]
    assert fitted["duration"]["intercept"] == shipped["duration"]["intercept"]  # the same fit: the same numbers


def test_fit_preset_only_names_the_parts_it_knows(tmp_path) -> None:
    result = CliRunner().invoke(main, ["fit-preset", str(tmp_path), "--only", "elbow", "--out", str(tmp_path / "p")])
    assert result.exit_code == 2 and "elbow: not a part of a preset (known: law, posture, duration)" in result.output


@pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
def test_fit_preset_refits_a_posture_entry_of_an_older_form(tmp_path, monkeypatch) -> None:
    """The base's posture entry is not read when the posture is refitted: one of another form refits alike."""
    shipped = json.loads(SHIPPED.read_text())
    base_path = tmp_path / "base.json"
    base_path.write_text(json.dumps(dict(shipped, posture={"form": "ridge-start-target-quadratic/1"})))
    monkeypatch.chdir(ROOT)
    out = tmp_path / "preset.json"
    data = os.path.relpath(DATA, ROOT)
    args = ["fit-preset", data, "--only", "posture,duration", "--base", str(base_path), "--out", str(out), "--quiet"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    assert out.read_bytes() == SHIPPED.read_bytes()
