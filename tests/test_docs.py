"""README.md and docs/: every timing or size comes from docs/measured.json, and every extra and command is listed.

- A timing or size (a number with a unit of time or of memory, or a rate in motions per second) typed into a
  page outside a generated region drifts as the code and the machine change. The only ones allowed outside the
  regions are quantities of a motion (a movement time, a lag, a settling time, the motion a benchmark plans)
  and the few fixed limits of the code in ``ALLOWED``, each with its reason.
- The generated regions (``<!-- measured:begin NAME -->`` ... ``<!-- measured:end NAME -->``) hold exactly what
  ``benchmarks/measure_docs.py`` renders from docs/measured.json.
- Every extra of pyproject.toml is a row of the extras tables of README.md and docs/getting_started.md, and every
  subcommand of the ``mvreach`` click group is named there as ``mvreach NAME``.
"""

from __future__ import annotations

import importlib.util
import json
import re
import tomllib
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
FRONT_PAGES = [ROOT / "README.md", ROOT / "docs" / "getting_started.md"]
MEASURED = ROOT / "docs" / "measured.json"
SCRIPT = ROOT / "benchmarks" / "measure_docs.py"

REGION = re.compile(r"<!-- measured:begin (?P<name>[\w-]+) -->\n.*?<!-- measured:end (?P=name) -->", re.S)
NUMBER = r"\d[\d,]*(?:\.\d+)?(?:e[-+]?\d+)?"
UNIT = r"(?:s|ms|us|µs|μs|ns|min|minutes?|seconds?|hours?|h|[kKMGT]i?B|bytes?)"
# A number (or a range "a-b", "a / b", "a x b") with a unit of time or memory, or a rate of motions per second.
QUANTITY = re.compile(
    rf"(?<![\w.^\-]){NUMBER}(?:\s*(?:-|to|/|x)\s*{NUMBER})?\s?{UNIT}(?![\w/^])"
    rf"|(?<![\w.]){NUMBER}\s*(?:motions\s*(?:/\s?s\b|per\s+s(?:econd)?\b)|per\s+s(?:econd)?\b)"
)
TIME_UNIT = re.compile(r"\s?(?:s|ms|us|µs|μs|ns|min|minutes?|seconds?|hours?|h)$")
# Quantities of a motion, not of the machine: what precedes the number ...
MOTION_BEFORE = re.compile(
    r"(?:\bt_f|\bT_s|\bT|duration|\blag|\blam|settle|settl\w*(?:\s+phase)?|movement(?:\s+itself)?|horizon)"
    r"\W{0,3}(?:=|of|from|is)?\s*(?:about\s*)?\(?\s*$"
    r"|(?:motions?|reach(?:es)?|movements?|trials?)\s+of\s+$"  # "motions of 1.3 s"
    r"|\b(?:over|every|default)\s+$"  # "over 1.3 s" (the motion of a benchmark), "every 20-500 ms" (a period)
    r"|Hz,\s*$|\d\s?s\s*\+\s*$",  # "1 kHz, 0.8 s + 0.3 s": a motion's samples and phases
    re.I,
)
# ... or what follows it ("a 60 ms lag", "0.3 s settling", "a 0.6 s reach", "10 N for 50 ms" is a push).
MOTION_AFTER = re.compile(r"^\)?\s*(?:lag|settl\w*|movement|reach|motion|torque filter|delay)\b", re.I)
ALLOWED: dict[tuple[str, str], str] = {
    ("docs/robustness.md", "16 bytes"): "the scratch memory of one Runge-Kutta step: the code's data layout",
    ("docs/robustness.md", "8 GiB"): "the refusal threshold mvreach.core.sampling.MAX_OUTPUT_BYTES",
    ("docs/users/datasets.md", "8 GiB"): "the refusal threshold mvreach.core.sampling.MAX_OUTPUT_BYTES",
    ("docs/users/datasets.md", "2 GiB"): "the refusal threshold mvreach.dataset.probe.MAX_SHARD_BYTES",
    ("docs/robustness.md", "1e6 s"): "the longest movement time the limit search accepts (a refusal threshold)",
    ("docs/users/robotics.md", "10 N for 50 ms"): "the push of mr.sim.push_demo: a force and its duration",
    ("docs/users/research.md", "40 ms"): "the torque filter of the Li-Todorov arm model: a model parameter",
}


def blank(match: re.Match[str]) -> str:
    """``match`` replaced by as many spaces (and newlines) as it had characters, so that positions hold."""
    return re.sub(r"[^\n]", " ", match.group(0))


def prose(text: str) -> str:
    """``text`` without its generated regions, inline code spans and $math$ (formulas name sigma ``s``)."""
    text = REGION.sub(blank, text)
    text = re.sub(r"(?<!`)`[^`\n]+`(?!`)", blank, text)
    return re.sub(r"\$[^$\n]+\$", blank, text)


def stray_quantities(page: Path, root: Path = ROOT) -> list[str]:
    """The timings and sizes typed into ``page`` outside its generated regions, ``ALLOWED`` left out."""
    raw = page.read_text()
    text = prose(raw)
    name = page.relative_to(root).as_posix()
    found = []
    for match in QUANTITY.finditer(text):
        before = " ".join(raw[max(0, match.start() - 40) : match.start()].split()) + " "  # context: the raw text
        after = " ".join(raw[match.end() : match.end() + 25].split())
        if TIME_UNIT.search(match.group(0)) and (MOTION_BEFORE.search(before) or MOTION_AFTER.search(after)):
            continue
        window = raw[max(0, match.start() - 20) : match.end() + 20]
        if any(page_name == name and phrase in window for page_name, phrase in ALLOWED):
            continue
        line = text.count("\n", 0, match.start()) + 1
        found.append(f"{name}:{line}: ...{before}[{match.group(0)}] {after}")
    return found


def test_no_timing_or_size_is_typed_outside_the_generated_regions():
    stray = [entry for page in PAGES for entry in stray_quantities(page)]
    assert not stray, (
        "timings or sizes typed by hand (put them in a generated region of benchmarks/measure_docs.py, phrase them "
        "without a number, or add them to ALLOWED with a reason):\n" + "\n".join(stray)
    )


def test_every_allowed_quantity_is_still_in_its_page():
    """No stale entries: ALLOWED names only phrases the pages hold."""
    for page_name, phrase in ALLOWED:
        assert phrase in (ROOT / page_name).read_text(), f"ALLOWED: {phrase!r} is no longer in {page_name}"


@pytest.mark.parametrize(
    ("sentence", "flagged"),
    [
        ("mvreach reproduce runs in 39 s on this machine", True),
        ("the `all` venv is 1.5 GB", True),
        ("the first motion compiles the kernels once (8-9 s measured)", True),
        ("the call above takes about 0.8 s on 2 cores", True),
        ("3,282 motions/s with 1 worker", True),
        ("a step in about 1 us", True),
        ("a 60 ms lag between the command and the acceleration", False),
        ("in t_f = 0.8 s, then 0.3 s settling", False),
        ("motions of 1 s at 100 Hz", False),
        ("a velocity of 0.66 rad/s x lag", False),
        ("the gain `g = k5 / (2 s k2)` and $1/s$", False),
    ],
)
def test_the_rule_tells_costs_from_motion_quantities(tmp_path, sentence, flagged):
    """The rule itself, on sentences of both kinds (the stale numbers of issue 23 among them)."""
    page = tmp_path / "page.md"
    page.write_text(sentence + "\n")
    found = stray_quantities(page, root=tmp_path)
    assert bool(found) is flagged, found


def measure_docs() -> ModuleType:
    spec = importlib.util.spec_from_file_location("measure_docs", SCRIPT)
    assert spec is not None and spec.loader is not None, f"no {SCRIPT}"
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_generated_regions_match_measured_json():
    assert MEASURED.is_file(), "docs/measured.json is missing: run `make measured`"
    measured = json.loads(MEASURED.read_text())
    assert measured["meta"]["date"] and measured["meta"]["machine"], "measured.json: meta must say when and where"
    script = measure_docs()
    names = set()
    for page in PAGES:
        text = page.read_text()
        names |= {match.group("name") for match in REGION.finditer(text)}
        assert script.render(text, measured) == text, (
            f"{page.relative_to(ROOT)}: a generated region differs from docs/measured.json; run "
            "`.venv/bin/python benchmarks/measure_docs.py --render`"
        )
    assert names == set(script.RENDERERS), f"regions in the pages {sorted(names)}, renderers {sorted(script.RENDERERS)}"


def test_a_region_edited_by_hand_is_caught():
    """The check above can fail: a number typed into a region no longer matches the rendering."""
    measured = json.loads(MEASURED.read_text())
    script = measure_docs()
    text = (ROOT / "docs" / "getting_started.md").read_text()
    edited = re.sub(r"(<!-- measured:begin timings -->\n.*?)\d+(\.\d)? s", r"\g<1>1 s", text, count=1, flags=re.S)
    assert edited != text and script.render(edited, measured) == text


def extras() -> list[str]:
    return list(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])


def commands() -> list[str]:
    from mvreach.cli import main

    return sorted(main.commands)


def table_rows(text: str) -> set[str]:
    """The first cells of the Markdown table rows of ``text``, without their backticks."""
    return {match.group(1) for match in re.finditer(r"^\|\s*`([^`|]+)`\s*\|", text, re.M)}


@pytest.mark.parametrize("page", FRONT_PAGES, ids=lambda p: p.name)
def test_every_extra_is_a_row_of_the_extras_table(page):
    missing = [extra for extra in extras() if extra not in table_rows(page.read_text())]
    assert not missing, f"{page.name}: extras without a row in its extras table: {missing}"


@pytest.mark.parametrize("page", FRONT_PAGES, ids=lambda p: p.name)
def test_every_command_is_named(page):
    assert len(commands()) >= 8  # plan, view, compare, reproduce, sigma-table, fit-preset, validate-human, dataset
    text = page.read_text()
    missing = [name for name in commands() if not re.search(rf"`mvreach {re.escape(name)}[` ]", text)]
    assert not missing, f"{page.name}: commands of `mvreach --help` it does not name as `mvreach NAME`: {missing}"
