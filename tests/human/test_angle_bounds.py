"""The UE-ADL loader refuses angles no human arm reaches (|angle| > 180 deg), naming the file, line and column,
so that such a trial is left out of validate-human and compare (fuzzing finding 15 of issue 23)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from references.human import DATA, make_dataset

from mvreach.evaluation.movement_sets import ue_adl
from mvreach.human.recordings import ANGLE_COLUMNS, RECORDED_LIMITS, open_dataset, read_angles

PEOPLE = {"SUB01": (1.7, 320.0, 250.0), "SUB02": (1.6, 290.0, 240.0)}
NAMES = ["SUB01FR1", "SUB01AL1", "SUB02FR1"]
BAD = "SUB02FR1"
ELBOW = ANGLE_COLUMNS.index("elbow flexion-extension")  # 0-based column of the file


def with_cell(path: Path, line: int, column: int, text: str) -> None:
    """Replace the cell at 1-based ``line`` and 0-based ``column`` of a CSV file with ``text``."""
    lines = path.read_text().splitlines()
    cells = lines[line - 1].split(",")
    cells[column] = text
    lines[line - 1] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def folders(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The same reaches twice; in the first folder trial BAD has a 1e308 deg elbow angle mid-movement."""
    base = tmp_path_factory.mktemp("angles")
    good = make_dataset(base / "good", PEOPLE, NAMES)
    corrupt = base / "corrupt"
    shutil.copytree(good, corrupt)
    with_cell(corrupt / "angles" / f"{BAD}angles.csv", 40, ELBOW, "1e308")
    return corrupt, good


def test_an_impossible_angle_is_refused_naming_file_line_and_column(folders: tuple[Path, Path]) -> None:
    path = folders[0] / "angles" / f"{BAD}angles.csv"
    expected = (
        f"{path}: line 40, column {ELBOW + 1} (elbow flexion-extension): 1e+308 deg is not a human joint angle; "
        "accepted |angle| <= 180 deg"
    )
    with pytest.raises(ValueError, match="^" + re.escape(expected)):
        read_angles(path)
    with pytest.raises(ValueError, match="is not a human joint angle"):
        open_dataset(folders[0]).load(BAD)


@pytest.mark.parametrize(("text", "refused"), [("180", False), ("-180", False), ("180.001", True), ("-200", True)])
def test_the_bound_is_180_degrees_either_way(tmp_path: Path, folders: tuple[Path, Path], text: str, refused: bool):
    path = tmp_path / "a.csv"
    shutil.copyfile(folders[1] / "angles" / f"{BAD}angles.csv", path)
    with_cell(path, 10, ANGLE_COLUMNS.index("Scap_Y"), text)  # the scapula columns are angles too
    if refused:
        with pytest.raises(ValueError, match=rf"line 10, column 3 \(Scap_Y\): {text} deg is not a human joint"):
            read_angles(path)
    else:
        assert read_angles(path).scapula[8, 1] == float(text)
    assert np.degrees(RECORDED_LIMITS[0][1]) == 180.0  # the arms built for trials accept every loaded posture


def test_compare_leaves_the_trial_out_and_keeps_the_others_unchanged(folders: tuple[Path, Path]) -> None:
    corrupt, good = folders
    kept = {m.name: m for m in ue_adl(corrupt)}
    reference = {m.name: m for m in ue_adl(good) if m.name != BAD}
    assert sorted(kept) == sorted(reference) == ["SUB01AL1", "SUB01FR1"]
    for name, movement in kept.items():
        assert movement.recording is not None and reference[name].recording is not None
        np.testing.assert_array_equal(movement.recording.hand, reference[name].recording.hand)


@pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
def test_the_bound_refuses_no_angle_of_the_development_set() -> None:
    files = sorted((DATA / "angles").glob("*angles.csv"))
    assert len(files) == 160
    largest = max(float(np.abs(np.hstack([(a := read_angles(f)).scapula, a.arm])).max()) for f in files)
    assert 80.0 < largest < 90.0  # 89.2 deg (an elbow flexion): the evidence quoted in mvreach.human.recordings
