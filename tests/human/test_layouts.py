"""The two UE-ADL layouts: detection, the published clone rebuilt from the shared copy, ADLinfo.xlsx, missing files.

The published layout is rebuilt in a temporary folder from ``shared/data/ue-adl`` (decompressed, one folder per
participant, ADLinfo.xlsx written with openpyxl from participants.csv); nothing is downloaded.
"""

from __future__ import annotations

import csv
import lzma
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from references.human import DATA

from mvreach._extras import MissingExtraError
from mvreach.arms.human import WINTER_LENGTH_RATIOS
from mvreach.human.layouts import (
    detect_layout,
    parse_trial_name,
    read_participants,
    read_participants_xlsx,
)
from mvreach.human.recordings import ANGLE_COLUMNS, open_dataset, read_angles

needs_data = pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
HEADER = ["Participant", "Age", "Height ", "LUA", "LLA", "RUA", "RLA", "Notes"]


# ---------------------------------------------------------------- builders
def _cell(text: str) -> object:
    """A CSV cell as Excel stores it: int, float, None for empty, else text."""
    if not text.strip():
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def write_sheet(path: Path, rows: list[list[object]], title: str = "ADLinfo", above: int = 0) -> None:
    """ADLinfo.xlsx with ``rows`` (header first) on sheet ``title`` after ``above`` title rows, behind a
    first sheet that has no participants header."""
    openpyxl = pytest.importorskip("openpyxl")
    book = openpyxl.Workbook()
    book.active.title = "Read me"
    book.active.append(["UE_ADLdatabase participants"])
    sheet = book.create_sheet(title)
    for k in range(above):
        sheet.append([f"title line {k + 1}"])
    for row in rows:
        sheet.append(row)
    book.save(path)


def publish(source: Path, dest: Path, participants: tuple[str, ...] | None = None) -> Path:
    """The compressed folder ``source`` rearranged as a clone of UE_ADLdatabase in ``dest``."""
    for path in sorted((source / "raw").glob("*.csv.xz")):
        trial = parse_trial_name(path.name.removesuffix(".csv.xz"))
        if participants is None or trial.participant in participants:
            folder = dest / trial.participant
            folder.mkdir(parents=True, exist_ok=True)
            (folder / f"{trial.name}.csv").write_bytes(lzma.decompress(path.read_bytes()))
            shutil.copyfile(source / "angles" / f"{trial.name}angles.csv", folder / f"{trial.name}angles.csv")
    for folder in (p for p in dest.iterdir() if p.is_dir()):
        static = source / "static" / f"{folder.name}_static.csv.xz"
        (folder / f"{folder.name}_static.csv").write_bytes(lzma.decompress(static.read_bytes()))
    with (source / "participants.csv").open(encoding="utf-8-sig", newline="") as stream:
        rows = list(csv.reader(stream))
    write_sheet(dest / "ADLinfo.xlsx", [rows[0], *[[_cell(c) for c in row] for row in rows[1:]]])
    return dest


def _participant_of(name: str) -> str:
    """``SUB01FR1`` -> ``SUB01`` (any task letter, unlike parse_trial_name)."""
    return name.rstrip("0123456789")[:-2]


def write_stub(root: Path, layout: str, names: list[str]) -> None:
    """A folder of the given layout whose trial files are empty (enough to discover trials, not to load them)."""
    people = sorted({_participant_of(name) for name in names})
    rows = [HEADER, *[[pid, 30, 1.7, 320, 250, 320, 250, None] for pid in people]]
    if layout == "compressed":
        (root / "raw").mkdir(parents=True)
        (root / "angles").mkdir()
        (root / "participants.csv").write_text("\n".join(",".join(map(str, r)).replace("None", "") for r in rows))
        for name in names:
            (root / "raw" / f"{name}.csv.xz").write_bytes(b"")
            (root / "angles" / f"{name}angles.csv").write_text("")
        return
    root.mkdir(parents=True, exist_ok=True)
    write_sheet(root / "ADLinfo.xlsx", rows)
    for name in names:
        folder = root / _participant_of(name)
        folder.mkdir(exist_ok=True)
        (folder / f"{name}.csv").write_text("")
        (folder / f"{name}angles.csv").write_text("")


@pytest.fixture(scope="module")
def published(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not DATA.is_dir():
        pytest.skip("ue-adl dataset not present")
    pytest.importorskip("openpyxl")
    return publish(DATA, tmp_path_factory.mktemp("UE_ADLdatabase"))


# ---------------------------------------------------------------- both layouts give the same trials
@needs_data
def test_published_clone_gives_the_same_trials_as_the_compressed_copy(published: Path) -> None:
    compressed, clone = open_dataset(DATA), open_dataset(published)
    assert compressed.layout is not None and clone.layout is not None
    assert (compressed.layout.kind, clone.layout.kind) == ("compressed", "published")
    assert len(clone.trials) == 160 and clone.trials == compressed.trials
    assert clone.participants == compressed.participants and len(clone.participants) == 8
    assert clone.notes == compressed.notes == ()
    for trial_id in compressed.trials[::3]:
        a, b = compressed.load(trial_id), clone.load(trial_id)
        assert np.array_equal(a.q, b.q) and np.array_equal(a.hand, b.hand)
        assert (a.lag_rows, a.alignment, a.window, a.rate) == (b.lag_rows, b.alignment, b.window, b.rate)
        assert (a.upper_arm, a.forearm, a.hand_length) == (b.upper_arm, b.forearm, b.hand_length)
        assert a.hand_length_source == b.hand_length_source == "static"


@needs_data
def test_spellings_from_the_repository_history(tmp_path: Path) -> None:
    """``<P>_<T><S><k>.csv``, angle files in ``<P>_angles/`` without a header: the same trial."""
    pytest.importorskip("openpyxl")
    clone = publish(DATA, tmp_path, participants=("ADL003",))
    folder, angles = clone / "ADL003", clone / "ADL003_angles"
    angles.mkdir()
    for path in sorted(folder.glob("ADL003[FA]*.csv")):
        name = path.name.removeprefix("ADL003")
        if name.endswith("angles.csv"):
            (angles / f"ADL003_{name}").write_text("".join(path.read_text().splitlines(keepends=True)[1:]))
            path.unlink()
        else:
            path.rename(folder / f"ADL003_{name}")
    dataset = open_dataset(clone)
    assert dataset.layout is not None and len(dataset.trials) == 20 and dataset.notes == ()
    reference = open_dataset(DATA)
    for name in ("ADL003AR2", "ADL003FL5"):
        files = dataset.layout.files(parse_trial_name(name))
        assert files.raw.name == f"ADL003_{name[6:]}.csv" and files.angles.parent == angles
        a, b = reference.load(name), dataset.load(name)
        assert np.array_equal(a.q, b.q) and np.array_equal(a.hand, b.hand) and a.lag_rows == b.lag_rows


def test_headerless_angle_file_reads_like_one_with_a_header(tmp_path: Path) -> None:
    rows = [",".join(f"{k + 0.5 * j:g}" for j in range(len(ANGLE_COLUMNS))) for k in range(5)]
    (tmp_path / "withangles.csv").write_text("\n".join([",".join(ANGLE_COLUMNS), *rows]) + "\n")
    (tmp_path / "bareangles.csv").write_text("\n".join(rows) + "\n")
    a, b = read_angles(tmp_path / "withangles.csv"), read_angles(tmp_path / "bareangles.csv")
    assert np.array_equal(a.arm, b.arm) and np.array_equal(a.finger_velocity, b.finger_velocity)
    assert b.finger_velocity.tolist() == [0.0, 1.0, 2.0, 3.0, 4.0]
    (tmp_path / "shortangles.csv").write_text("\n".join(row.rsplit(",", 1)[0] for row in rows) + "\n")
    with pytest.raises(ValueError, match="missing column"):
        read_angles(tmp_path / "shortangles.csv")


def test_other_tasks_and_stray_files_are_noted_not_loaded(tmp_path: Path) -> None:
    write_stub(tmp_path, "published", ["ADL001FR1", "ADL001AL2", "ADL001CL1", "ADL001DR3"])
    (tmp_path / "ADL001" / "ADL001_static.csv").write_text("")
    (tmp_path / "ADL001" / "summary.csv").write_text("")
    (tmp_path / "ADL001" / "ADL001FR2.csv").write_text("")
    (tmp_path / "ADL001" / "ADL002FR1.csv").write_text("")  # another participant's file: not found by load
    (tmp_path / "ADL001" / "ADL002FR1angles.csv").write_text("")
    trials, notes = detect_layout(tmp_path).discover()
    assert [t.name for t in trials] == ["ADL001AL2", "ADL001FR1"]
    assert any(note.startswith("4 recordings of other tasks") for note in notes)
    assert any("summary.csv: not a trial file name" in note for note in notes)
    assert "ADL001FR2: only a raw file, no angle file, skipped" in notes
    assert sum("ADL002FR1" in note and "not in the folder ADL002/" in note for note in notes) == 2
    assert len(notes) == 5


# ---------------------------------------------------------------- telling the layouts apart, missing files
def test_layout_is_told_from_what_is_on_disk(tmp_path: Path) -> None:
    write_stub(tmp_path / "a", "compressed", ["SUB01FR1"])
    write_stub(tmp_path / "b", "published", ["SUB01FR1"])
    assert detect_layout(tmp_path / "a").kind == "compressed"
    assert detect_layout(tmp_path / "b").kind == "published"
    (tmp_path / "b" / "ADLinfo.xlsx").unlink()  # participant folders alone still say "published"
    assert detect_layout(tmp_path / "b").kind == "published"
    (tmp_path / "c").mkdir()
    with pytest.raises(FileNotFoundError, match=r"participants\.csv: file not found.*ADLinfo\.xlsx: file not found"):
        detect_layout(tmp_path / "c")
    with pytest.raises(FileNotFoundError, match="dataset folder not found"):
        detect_layout(tmp_path / "nothere")


@pytest.mark.parametrize(
    ("layout", "remove", "message"),
    [
        ("compressed", "participants.csv", r"participants\.csv: file not found \(.* compressed layout"),
        ("compressed", "raw", r"raw: folder not found \(.* compressed layout"),
        ("compressed", "angles", r"angles: folder not found \(.* compressed layout"),
        ("published", "ADLinfo.xlsx", r"ADLinfo\.xlsx: file not found \(.* published layout"),
    ],
)
def test_missing_sheet_or_folder_is_named_with_the_layout(
    tmp_path: Path, layout: str, remove: str, message: str
) -> None:
    write_stub(tmp_path, layout, ["SUB01FR1"])
    if remove == "participants.csv":  # keep raw/ so that the folder is still recognised as compressed
        (tmp_path / remove).unlink()
    elif remove == "ADLinfo.xlsx":
        (tmp_path / remove).unlink()
    else:
        shutil.rmtree(tmp_path / remove)
    with pytest.raises(FileNotFoundError, match=message):
        open_dataset(tmp_path)


@pytest.mark.parametrize("layout", ["compressed", "published"])
@pytest.mark.parametrize("kind", ["raw", "angles"])
def test_trial_file_removed_after_opening_is_named(tmp_path: Path, layout: str, kind: str) -> None:
    write_stub(tmp_path, layout, ["SUB01FR1", "SUB01AL1"])
    dataset = open_dataset(tmp_path)
    assert dataset.layout is not None and dataset.layout.kind == layout
    files = dataset.layout.files(parse_trial_name("SUB01FR1"))
    path = files.raw if kind == "raw" else files.angles
    path.unlink()
    with pytest.raises(FileNotFoundError, match=rf"{path.name}: file not found \(.* {layout} layout"):
        dataset.load("SUB01FR1")
    assert any("SUB01FR1" in note and "only" in note for note in open_dataset(tmp_path).notes)


def test_trial_of_a_participant_missing_from_the_sheet_names_the_sheet(tmp_path: Path) -> None:
    write_stub(tmp_path, "published", ["SUB01FR1"])
    (tmp_path / "SUB02").mkdir()
    for name in ("SUB02FR1.csv", "SUB02FR1angles.csv"):
        (tmp_path / "SUB02" / name).write_text("")
    dataset = open_dataset(tmp_path)
    with pytest.raises(ValueError, match=r"ADLinfo\.xlsx: no row for participant 'SUB02'"):
        dataset.load("SUB02FR1")


@needs_data
def test_missing_static_trial_falls_back_to_winter(tmp_path: Path) -> None:
    pytest.importorskip("openpyxl")
    clone = publish(DATA, tmp_path, participants=("ADL002",))
    (clone / "ADL002" / "ADL002_static.csv").unlink()
    trial = open_dataset(clone).load("ADL002FR1")
    assert trial.hand_length_source == "winter"
    assert trial.hand_length == pytest.approx(WINTER_LENGTH_RATIOS[2] * 1.56)  # ADL002 is 1.56 m tall


# ---------------------------------------------------------------- ADLinfo.xlsx
def test_xlsx_sheet_maps_to_the_participant_fields_of_the_csv(tmp_path: Path) -> None:
    rows: list[list[object]] = [HEADER, ["P1", 23, 1.702, 325, 235, 330, 255, None], [None] * 8, ["P2", 40, 1.8]]
    rows[3] += [310, 260, 315, 250, "left-handed"]
    write_sheet(tmp_path / "ADLinfo.xlsx", rows, above=2)
    text = "\n".join(",".join("" if c is None else str(c) for c in row) for row in rows)
    (tmp_path / "participants.csv").write_text(text + "\n")
    sheet, table = read_participants_xlsx(tmp_path / "ADLinfo.xlsx"), read_participants(tmp_path / "participants.csv")
    assert sheet == table and list(sheet) == ["P1", "P2"]
    assert sheet["P1"].height == 1.702 and sheet["P1"].upper_arm == {"L": 0.325, "R": 0.33}
    assert sheet["P2"].forearm == {"L": 0.26, "R": 0.25} and sheet["P2"].info == {"Age": "40", "Notes": "left-handed"}


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        (2, "tall", r"sheet 'ADLinfo', row 3 \(P1\), column Height: 'tall' is not a number"),
        (2, 170.2, r"row 3 \(P1\), column Height must be in 0.5..2.5 m, got 170.2"),
        (3, 32.5, r"row 3 \(P1\), column LUA must be in 100..1000 mm, got 32.5"),
        (6, None, r"row 3 \(P1\), column RLA: '' is not a number"),
    ],
)
def test_xlsx_malformed_row_names_sheet_row_and_column(
    tmp_path: Path, column: int, value: object, message: str
) -> None:
    row: list[object] = ["P1", 23, 1.702, 325, 235, 330, 255, None]
    row[column] = value
    write_sheet(tmp_path / "ADLinfo.xlsx", [HEADER, row, ["P2", 40, 1.8, 310, 260, 315, 250, None]], above=1)
    with pytest.raises(ValueError, match=message):
        read_participants_xlsx(tmp_path / "ADLinfo.xlsx")
    skipped: dict[str, str] = {}
    assert list(read_participants_xlsx(tmp_path / "ADLinfo.xlsx", skipped=skipped)) == ["P2"]
    assert list(skipped) == ["P1"]


def test_xlsx_without_header_or_not_a_workbook(tmp_path: Path) -> None:
    write_sheet(tmp_path / "ADLinfo.xlsx", [["Name", "Height"], ["P1", 1.7]])
    with pytest.raises(ValueError, match="no sheet has a header row with a 'Participant' column"):
        read_participants_xlsx(tmp_path / "ADLinfo.xlsx")
    write_sheet(tmp_path / "ADLinfo.xlsx", [["Participant", "Height", "LUA"], ["P1", 1.7, 300]])
    with pytest.raises(ValueError, match="missing column 'LLA'"):
        read_participants_xlsx(tmp_path / "ADLinfo.xlsx")
    (tmp_path / "ADLinfo.xlsx").write_text("Participant,Height\n")
    with pytest.raises(ValueError, match=r"ADLinfo\.xlsx: cannot be read as an Excel workbook"):
        read_participants_xlsx(tmp_path / "ADLinfo.xlsx")
    with pytest.raises(FileNotFoundError, match=r"nothere\.xlsx: file not found"):
        read_participants_xlsx(tmp_path / "nothere.xlsx")


def test_xlsx_without_openpyxl_says_which_extra_to_install(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "ADLinfo.xlsx").write_bytes(b"PK")
    (tmp_path / "SUB01").mkdir()
    monkeypatch.setitem(sys.modules, "openpyxl", None)  # import openpyxl now raises ImportError
    with pytest.raises(MissingExtraError) as error:
        open_dataset(tmp_path)
    assert (
        str(error.value) == "reading ADLinfo.xlsx needs openpyxl, which is not installed: pip install 'mvreach[human]'"
    )
    assert isinstance(error.value, ImportError) and error.value.name == "openpyxl"
