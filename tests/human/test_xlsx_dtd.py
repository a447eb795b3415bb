"""ADLinfo.xlsx whose sheet XML carries a DTD: Python's parser refuses its entities, and the loader says so naming
the file and the sheet, not as an internal error (fuzzing finding 17 of issue 23)."""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest
from click.testing import CliRunner

from mvreach.cli import main
from mvreach.human.layouts import read_participants_xlsx
from mvreach.human.recordings import open_dataset

HEADER = ["Participant", "Age", "Height ", "LUA", "LLA", "RUA", "RLA", "Notes"]
SHEET = "xl/worksheets/sheet1.xml"
#: A billion-laughs DTD (expat refuses it: "limit on input amplification factor") and an external entity
#: (undefined for Python's parser, which never fetches it).
LAUGHS = (
    b'<!DOCTYPE worksheet [<!ENTITY a "aaaaaaaaaa">'
    + b"".join(b'<!ENTITY %s "%s">' % (bytes([98 + i]), b"&%s;" % bytes([97 + i]) * 10) for i in range(8))
    + b"]>"
)
EXTERNAL = b'<!DOCTYPE worksheet [<!ENTITY e SYSTEM "file:///etc/hostname">]>'
DOCTYPES = {"billion_laughs": (LAUGHS, b"&i;"), "external_entity": (EXTERNAL, b"&e;")}


def workbook_with_doctype(path: Path, doctype: bytes, reference: bytes) -> Path:
    """An ADLinfo.xlsx (openpyxl) of one participant whose sheet XML starts with ``doctype`` and whose Notes
    cell holds ``reference`` (an entity reference)."""
    openpyxl = pytest.importorskip("openpyxl")
    book = openpyxl.Workbook()
    book.active.title = "ADLinfo"
    book.active.append(HEADER)
    book.active.append(["P1", 30, 1.7, 320, 250, 320, 250, "NOTE"])
    book.save(path)
    with zipfile.ZipFile(path) as source:
        members = {name: source.read(name) for name in source.namelist()}
    assert members[SHEET].startswith(b"<worksheet")  # no XML declaration: the DOCTYPE goes first
    members[SHEET] = doctype + members[SHEET].replace(b"NOTE", reference)
    with zipfile.ZipFile(path, "w") as target:
        for name, data in members.items():
            target.writestr(name, data)
    return path


@pytest.mark.parametrize("kind", sorted(DOCTYPES))
def test_a_refused_dtd_is_a_value_error_naming_the_file_and_the_sheet(tmp_path: Path, kind: str) -> None:
    path = workbook_with_doctype(tmp_path / "ADLinfo.xlsx", *DOCTYPES[kind])
    with pytest.raises(ValueError, match=rf"^{path}: sheet 'ADLinfo' cannot be read: .*DTD / entities") as refused:
        read_participants_xlsx(path)
    assert isinstance(refused.value.__context__, SyntaxError)  # what Python's parser raised (a ParseError)


def test_an_internal_entity_is_read_as_its_text(tmp_path: Path) -> None:
    path = workbook_with_doctype(tmp_path / "ADLinfo.xlsx", b'<!DOCTYPE worksheet [<!ENTITY e "5 cm">]>', b"&e;")
    assert list(read_participants_xlsx(path)) == ["P1"]  # Python's parser expands it: nothing to refuse


@pytest.mark.parametrize("kind", sorted(DOCTYPES))
def test_validate_human_reports_it_as_one_line_not_an_internal_error(tmp_path: Path, kind: str) -> None:
    root = tmp_path / "published"
    (root / "P1").mkdir(parents=True)
    workbook_with_doctype(root / "ADLinfo.xlsx", *DOCTYPES[kind])
    with pytest.raises(ValueError, match="cannot be read"):
        open_dataset(root)
    result = CliRunner().invoke(main, ["validate-human", str(root), "--out", str(tmp_path / "out"), "--quiet"])
    assert result.exit_code == 1
    assert result.output.startswith(f"error: {root / 'ADLinfo.xlsx'}: sheet 'ADLinfo' cannot be read: ")
    assert "internal error" not in result.output and result.output.count("\n") == 1
