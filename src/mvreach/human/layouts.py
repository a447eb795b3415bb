"""Where the UE-ADL files are: the two folder layouts, the trial names and the participants sheets.

The same recordings come in two layouts, told apart by what is on disk (:func:`detect_layout`):

``"compressed"``, the development copy (``shared/data/ue-adl``)::

    participants.csv                        Participant, Height (m), LUA, LLA, RUA, RLA (mm), ...
    raw/<P><F|A><L|R><k>.csv[.xz]            Vicon Nexus "Trajectories" export (100 Hz, mm)
    angles/<P><F|A><L|R><k>angles.csv        joint angles [deg], trimmed to onset..offset
    static/<P>_static.csv[.xz]               calibration pose with anatomical landmarks

``"published"``, a plain ``git clone https://github.com/MiaH-kin/UE_ADLdatabase``::

    ADLinfo.xlsx                             the participants sheet (same columns as participants.csv)
    <P>/<P><T><L|R><k>.csv                   raw Vicon export of task T (F, A, C = comb hair, D = drinking)
    <P>/<P><T><L|R><k>angles.csv             joint angles of that trial
    <P>/<P>_static.csv                       static calibration trial

  Spellings met in the repository's history are accepted as well: ``<P>_<T><L|R><k>.csv`` (an underscore after
  the participant) and angle files in a sibling folder ``<P>_angles/``. Only the reaches (F, A) are trials here;
  the other tasks are counted in one note.

A folder is read as compressed if it holds ``participants.csv`` or ``raw/``, as published if it holds
``ADLinfo.xlsx`` or a sub-folder of CSV files. Missing files raise ``FileNotFoundError`` naming the file and the
layout the folder was read as. ADLinfo.xlsx is read with openpyxl, an optional dependency (the ``human`` extra);
without it :class:`mvreach._extras.MissingExtraError` (an ``ImportError``) says what to install.
"""

from __future__ import annotations

import csv
import io
import lzma
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal
from xml.etree.ElementTree import ParseError

import numpy as np

from mvreach._extras import require

#: Columns of the participants sheet the loader needs (header names are compared without surrounding spaces).
PARTICIPANT_COLUMNS: tuple[str, ...] = ("Participant", "Height", "LUA", "LLA", "RUA", "RLA")
#: Plausible ranges of the sheet's numbers: height [m] and segment lengths [mm] (catches a wrong unit).
HEIGHT_RANGE: tuple[float, float] = (0.5, 2.5)
LENGTH_RANGE: tuple[float, float] = (100.0, 1000.0)
#: The participants sheet of each layout.
PARTICIPANT_FILES: dict[str, str] = {"compressed": "participants.csv", "published": "ADLinfo.xlsx"}
#: Tasks that are reaches (loaded as trials); the published layout also holds C (comb hair) and D (drinking).
REACH_TASKS = "FA"
_TRIAL_NAME = re.compile(r"^(?P<participant>.+?)(?P<task>[FA])(?P<side>[LR])(?P<repetition>\d+)$")
_FILE_STEM = re.compile(r"^(?P<participant>.+?)_?(?P<task>[A-Z])(?P<side>[LR])(?P<repetition>\d+)$")
_DESCRIPTIONS = {
    "compressed": "the compressed layout (participants.csv, raw/, angles/, static/)",
    "published": "the published layout (ADLinfo.xlsx and one folder per participant, a clone of UE_ADLdatabase)",
}

_ONLY = {  # [kind][has a raw file]: what an unmatched trial lacks
    "compressed": {True: "only in raw/", False: "only in angles/"},
    "published": {True: "only a raw file, no angle file", False: "only an angle file, no raw file"},
}

LayoutKind = Literal["compressed", "published"]


def read_text(path: Path) -> str:
    """The text of a plain or ``.xz`` file (UTF-8, an optional BOM dropped).

    ``FileNotFoundError`` if there is no such file, ``ValueError`` naming it if it cannot be decoded.
    """
    if not path.is_file():
        raise FileNotFoundError(f"{path}: file not found")
    try:
        if path.suffix == ".xz":
            with lzma.open(path, "rt", encoding="utf-8-sig") as stream:
                return stream.read()
        return path.read_text(encoding="utf-8-sig")
    except (lzma.LZMAError, EOFError, UnicodeDecodeError) as error:
        raise ValueError(
            f"{path}: cannot be read as {'xz-compressed ' if path.suffix == '.xz' else ''}UTF-8 text ({error})"
        ) from error


# ---------------------------------------------------------------- trial names
@dataclass(frozen=True)
class TrialId:
    """A trial name split into its parts: ``ADL003FR2`` -> participant ADL003, task F, side R, repetition 2."""

    name: str
    participant: str
    task: str
    side: str
    repetition: int


def parse_trial_name(name: str) -> TrialId:
    """Split ``<participant><F|A><L|R><repetition>``; ValueError if ``name`` does not have that form."""
    match = _TRIAL_NAME.match(name)
    if match is None:
        raise ValueError(f"trial name {name!r} must look like <participant><F|A><L|R><repetition>, e.g. ADL001FR1")
    return TrialId(name, match["participant"], match["task"], match["side"], int(match["repetition"]))


# ---------------------------------------------------------------- participants sheets
@dataclass(frozen=True)
class Participant:
    """A row of the participants sheet: ``id``, ``height`` [m], measured ``upper_arm`` and ``forearm`` lengths [m]
    per side (keys ``"L"``, ``"R"``) and ``info``, the other columns as text."""

    id: str
    height: float
    upper_arm: dict[str, float]
    forearm: dict[str, float]
    info: dict[str, str] = field(default_factory=dict, repr=False)


def _participant(where: str, pid: str, row: Mapping[str, str]) -> Participant:
    """One sheet row (``{column: text}``, columns already stripped) as a Participant; ValueError naming ``where``."""
    values = {}
    for column in PARTICIPANT_COLUMNS[1:]:
        cell = row.get(column, "").strip()
        try:
            values[column] = float(cell)
        except ValueError:
            raise ValueError(f"{where} ({pid}), column {column}: {cell!r} is not a number") from None
        if not np.isfinite(values[column]) or values[column] <= 0.0:
            raise ValueError(f"{where} ({pid}), column {column} must be > 0, got {cell}")
        low, high = HEIGHT_RANGE if column == "Height" else LENGTH_RANGE
        if not low <= values[column] <= high:
            unit = "m" if column == "Height" else "mm"
            raise ValueError(f"{where} ({pid}), column {column} must be in {low:g}..{high:g} {unit}, got {cell}")
    info = {key: value.strip() for key, value in row.items() if key and key not in PARTICIPANT_COLUMNS}
    return Participant(
        pid,
        values["Height"],
        {"L": values["LUA"] * 1e-3, "R": values["RUA"] * 1e-3},
        {"L": values["LLA"] * 1e-3, "R": values["RLA"] * 1e-3},
        info,
    )


def _collect(
    path: Path, header: list[str], rows: Iterable[tuple[str, list[str]]], skipped: dict[str, str] | None
) -> dict[str, Participant]:
    """Participants from a header and ``(location, cells)`` rows; see :func:`read_participants` for ``skipped``."""
    header = [name.strip() for name in header]
    for column in PARTICIPANT_COLUMNS:
        if column not in header:
            raise ValueError(f"{path}: missing column {column!r} in the header")
    people = {}
    for where, cells in rows:
        row = dict(zip(header, [*cells, *[""] * (len(header) - len(cells))], strict=False))
        pid = row["Participant"].strip()
        if not pid:
            continue
        try:
            people[pid] = _participant(where, pid, row)
        except ValueError as error:
            if skipped is None:
                raise
            skipped[pid] = str(error)
    if not people:
        reasons = f": {'; '.join(list((skipped or {}).values())[:3])}" if skipped else ""
        raise ValueError(f"{path}: no usable participant rows{reasons}")
    return people


def read_participants(path: str | Path, skipped: dict[str, str] | None = None) -> dict[str, Participant]:
    """Read participants.csv -> ``{id: Participant}``; lengths are converted from mm to m.

    Parameters
    ----------
    path : path
        The participants.csv file (columns :data:`PARTICIPANT_COLUMNS`; rows without an id are ignored).
    skipped : dict, optional
        Without it, a malformed row (a length that is not a number in :data:`LENGTH_RANGE` mm, a height outside
        :data:`HEIGHT_RANGE` m) raises ``ValueError`` naming the file, line and column. With a dict, such rows
        are left out instead and their messages stored in it as ``{participant id: message}``; ``ValueError``
        only if no row is usable (or a needed column is missing).
    """
    path = Path(path)
    lines = list(csv.reader(io.StringIO(read_text(path))))
    header = lines[0] if lines else []
    rows = ((f"{path}: line {number}", cells) for number, cells in enumerate(lines[1:], start=2))
    return _collect(path, header, rows, skipped)


def _cell_text(value: object) -> str:
    return "" if value is None else str(value)


def _sheet_cells(path: Path, sheet: Any) -> list[list[str]]:
    """The cells of a read-only openpyxl worksheet as text, rows first. Its XML is parsed only here, so a
    malformed sheet, or one whose DTD declares entities that Python's XML parser refuses to expand, raises
    ``ValueError`` naming the file and the sheet (not the parser's ``ParseError``, a ``SyntaxError``)."""
    try:
        return [[_cell_text(value) for value in row] for row in sheet.iter_rows(values_only=True)]
    except ParseError as error:
        raise ValueError(
            f"{path}: sheet {sheet.title!r} cannot be read: its XML is malformed or uses a DTD / entities, which "
            f"a workbook saved by Excel or LibreOffice does not ({error}); save it again from a spreadsheet program"
        ) from None


def read_participants_xlsx(path: str | Path, skipped: dict[str, str] | None = None) -> dict[str, Participant]:
    """Read the published participants sheet ADLinfo.xlsx -> ``{id: Participant}`` (needs openpyxl).

    The first worksheet with a ``Participant`` cell in one of its first 10 rows is used, that row being the
    header; the columns and the checks are those of :func:`read_participants` (same ``skipped``), messages name
    the sheet and row.

    Raises
    ------
    MissingExtraError
        openpyxl is not installed (``pip install 'mvreach[human]'``).
    FileNotFoundError, ValueError
        No such file; not a workbook, no header row, or a malformed row.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: file not found")
    openpyxl = require("openpyxl", "human", "reading ADLinfo.xlsx")
    try:
        book = openpyxl.load_workbook(path, read_only=True, data_only=True)
    except Exception as error:  # openpyxl raises zipfile, KeyError or its own errors for a bad file
        raise ValueError(f"{path}: cannot be read as an Excel workbook ({type(error).__name__}: {error})") from error
    try:
        for sheet in book.worksheets:
            table = _sheet_cells(path, sheet)
            top = next((k for k, row in enumerate(table[:10]) if "Participant" in [c.strip() for c in row]), None)
            if top is None:
                continue
            rows = ((f"{path}: sheet {sheet.title!r}, row {k + 1}", cells) for k, cells in enumerate(table) if k > top)
            return _collect(path, table[top], rows, skipped)
    finally:
        book.close()
    raise ValueError(f"{path}: no sheet has a header row with a 'Participant' column (sheets: {book.sheetnames})")


# ---------------------------------------------------------------- the two layouts
@dataclass(frozen=True)
class TrialFiles:
    """The files of one trial: ``raw`` (Vicon export), ``angles`` and ``static`` (None if there is none)."""

    raw: Path
    angles: Path
    static: Path | None


def _first(candidates: list[Path]) -> Path | None:
    return next((path for path in candidates if path.is_file()), None)


@dataclass(frozen=True)
class Layout:
    """A folder of recordings read as one of the two layouts (``kind``: ``"compressed"`` or ``"published"``)."""

    kind: LayoutKind
    root: Path

    @property
    def participants_file(self) -> Path:
        """participants.csv (compressed) or ADLinfo.xlsx (published)."""
        return self.root / PARTICIPANT_FILES[self.kind]

    def describe(self) -> str:
        """``"<root> read as the ... layout (...)"``, for error messages."""
        return f"{self.root} read as {_DESCRIPTIONS[self.kind]}"

    def missing(self, path: Path, what: str = "file") -> FileNotFoundError:
        """The error for a missing ``path``, naming it and this layout."""
        return FileNotFoundError(f"{path}: {what} not found ({self.describe()})")

    def read_participants(self, skipped: dict[str, str] | None = None) -> dict[str, Participant]:
        """The participants sheet of this layout (:func:`read_participants` or :func:`read_participants_xlsx`)."""
        path = self.participants_file
        if not path.is_file():
            raise self.missing(path)
        reader = read_participants if self.kind == "compressed" else read_participants_xlsx
        return reader(path, skipped=skipped)

    def _candidates(self, trial: TrialId) -> tuple[list[Path], list[Path], list[Path]]:
        """Accepted raw, angle and static paths of ``trial``, the preferred spelling first."""
        pid, rest = trial.participant, trial.name.removeprefix(trial.participant)
        if self.kind == "compressed":
            raw = [self.root / "raw" / f"{trial.name}{suffix}" for suffix in (".csv.xz", ".csv")]
            static = [self.root / "static" / f"{pid}_static{suffix}" for suffix in (".csv.xz", ".csv")]
            return raw, [self.root / "angles" / f"{trial.name}angles.csv"], static
        stems = [f"{pid}{rest}", f"{pid}_{rest}"]
        folder, angle_folder = self.root / pid, self.root / f"{pid}_angles"
        raw = [folder / f"{stem}.csv" for stem in stems]
        angles = [where / f"{stem}angles.csv" for where in (folder, angle_folder) for stem in stems]
        return raw, angles, [folder / f"{pid}_static.csv"]

    def files(self, trial: TrialId) -> TrialFiles:
        """The files of ``trial``; a missing raw or angle file is given by its preferred path (reading it fails)."""
        raw, angles, static = self._candidates(trial)
        return TrialFiles(_first(raw) or raw[0], _first(angles) or angles[0], _first(static))

    def discover(self) -> tuple[list[TrialId], list[str]]:
        """Reach trials with both a raw and an angle file, sorted by name, and notes on the files left out."""
        if self.kind == "compressed":
            for folder in ("raw", "angles"):
                if not (self.root / folder).is_dir():
                    raise self.missing(self.root / folder, "folder")
            raw = {p.name.removesuffix(".xz").removesuffix(".csv") for p in (self.root / "raw").glob("*.csv*")}
            angles = {p.name.removesuffix("angles.csv") for p in (self.root / "angles").glob("*angles.csv")}
            notes: list[str] = []
            other = 0
        else:
            raw, angles, notes, other = self._scan_published()
        trials = []
        for name in sorted(raw | angles):
            if name not in raw or name not in angles:
                notes.append(f"{name}: {_ONLY[self.kind][name in raw]}, skipped")
                continue
            try:
                trials.append(parse_trial_name(name))
            except ValueError as error:
                notes.append(f"{error}; skipped")
        if other:
            notes.append(f"{other} recordings of other tasks (C comb hair, D drinking) are not reaches: not used")
        return trials, notes

    def _scan_published(self) -> tuple[set[str], set[str], list[str], int]:
        """Trial names of the raw and angle files in the participant folders, notes, count of other-task files."""
        raw: set[str] = set()
        angles: set[str] = set()
        notes: list[str] = []
        other = 0
        folders = [p for p in sorted(self.root.iterdir()) if p.is_dir() and not p.name.startswith(".")]
        for path in (p for folder in folders for p in sorted(folder.glob("*.csv"))):
            stem = path.name.removesuffix(".csv")
            is_angles = stem.endswith("angles")
            match = _FILE_STEM.match(stem.removesuffix("angles"))
            if stem.endswith("_static"):
                continue
            if match is None:
                notes.append(f"{path}: not a trial file name (<participant><task><L|R><k>[angles].csv), skipped")
            elif match["task"] not in REACH_TASKS:
                other += 1
            elif path.parent.name not in _homes(match["participant"], is_angles):
                notes.append(f"{path}: not in the folder {match['participant']}/ of its participant, skipped")
            else:
                name = f"{match['participant']}{match['task']}{match['side']}{match['repetition']}"
                (angles if is_angles else raw).add(name)
        return raw, angles, notes, other


def _homes(participant: str, is_angles: bool) -> tuple[str, ...]:
    """Folders where the published layout keeps a participant's raw files, or angle files."""
    return (participant, f"{participant}_angles") if is_angles else (participant,)


def _has_published_folders(root: Path) -> bool:
    return any(p.is_dir() and not p.name.startswith(".") and any(p.glob("*.csv")) for p in root.iterdir())


def detect_layout(root: str | Path) -> Layout:
    """The layout of the recordings' folder ``root`` (see the module docstring for the rule).

    ``FileNotFoundError`` if ``root`` is not a folder or looks like neither layout (the message names the
    participants sheet of each).
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: dataset folder not found")
    if (root / "participants.csv").exists() or (root / "raw").is_dir():
        return Layout("compressed", root)
    if (root / "ADLinfo.xlsx").exists() or _has_published_folders(root):
        return Layout("published", root)
    raise FileNotFoundError(
        f"{root}: not a UE-ADL dataset folder: {root / 'participants.csv'}: file not found (for "
        f"{_DESCRIPTIONS['compressed']}) and {root / 'ADLinfo.xlsx'}: file not found (for "
        f"{_DESCRIPTIONS['published']})"
    )
