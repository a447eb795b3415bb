"""The Python examples of the README and the docs pages, and every script in examples/, run as documented (without
warnings) and print what they claim.

Each script asserts its own claims (a failed ``assert`` fails the test); the test also reads the printed
numbers back and checks them, so a script that printed something else than it checked would fail too.
"""

from __future__ import annotations

import contextlib
import re
import runpy
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NUMBER = r"[-+]?\d+(?:\.\d*)?(?:e[-+]?\d+)?"


def python_blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)


@contextlib.contextmanager
def warnings_are_errors():
    """An example that warns is a bad example: any warning but a third-party deprecation fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("default", category=DeprecationWarning)
        warnings.filterwarnings("default", category=PendingDeprecationWarning)
        yield


def test_readme_python_example_runs():
    blocks = python_blocks(ROOT / "README.md")
    assert blocks, "README has no python example"
    for block in blocks:
        with warnings_are_errors():
            exec(compile(block, "README.md", "exec"), {"__name__": "__main__"})  # as a script run on its own


# The Python blocks of each docs page, run in order in one namespace (a page builds on its earlier blocks), with
# the modules its examples need; blocks that read what a shell command on the page wrote are not run.
DOC_PAGES = {
    "getting_started.md": [],
    "users/robotics.md": ["pinocchio", "example_robot_data"],
    "users/research.md": [],
    "users/datasets.md": ["dask.distributed", "pyarrow", "pandas"],
}
NOT_RUN = {
    ("users/datasets.md", 'frame = mr.dataset.open_dataset("motions")'): "reads what `mvreach dataset` wrote above",
}


@pytest.mark.parametrize("name", sorted(DOC_PAGES))
def test_docs_python_examples_run_without_warnings(name, tmp_path, monkeypatch):
    for module in DOC_PAGES[name]:
        pytest.importorskip(module)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    blocks = python_blocks(ROOT / "docs" / name)
    assert blocks, f"docs/{name} has no python example"
    namespace = {"__name__": "__main__"}
    for block in blocks:
        if any(page == name and line in block for page, line in NOT_RUN):
            continue
        with warnings_are_errors():
            exec(compile(block, f"docs/{name}", "exec"), namespace)


def test_every_not_run_block_is_still_there():
    for page, line in NOT_RUN:
        blocks = python_blocks(ROOT / "docs" / page)
        assert any(line in block for block in blocks), f"NOT_RUN: {line!r} is no longer in docs/{page}"


def run_example(name: str, out: Path, monkeypatch, capsys) -> str:
    """Run examples/``name`` as ``python examples/name OUT`` and return what it printed."""
    script = EXAMPLES / name
    monkeypatch.setattr(sys, "argv", [str(script), str(out)])
    monkeypatch.setenv("MPLBACKEND", "Agg")
    runpy.run_path(str(script), run_name="__main__")
    return capsys.readouterr().out


def printed(pattern: str, text: str) -> list[float]:
    """The numbers captured by ``pattern`` (one group per number) in the printed ``text``."""
    match = re.search(pattern, text)
    assert match, f"{pattern!r} not in the output:\n{text}"
    return [float(g) for g in match.groups()]


def is_png(path: Path) -> bool:
    return path.is_file() and path.read_bytes()[:4] == b"\x89PNG"


def test_every_example_is_checked():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(CHECKS)


def check_planar_reach(out: str, folder: Path) -> None:
    (error,) = printed(rf"final posture error \[rad\]: ({NUMBER})", out)
    assert error <= 1e-9
    deviation, peak = printed(rf"max_deviation_ratio=({NUMBER}).*peak_time_ratio=({NUMBER})", out)
    assert 0.0 < deviation < 0.1 and 0.4 <= peak <= 0.6
    assert is_png(folder / "planar_reach.png")


def check_online_feedback_law(out: str, folder: Path) -> None:
    q1, q2, g1, g2, v1, v2 = printed(
        rf"final posture: \[\s*({NUMBER})\s+({NUMBER})\s*\] goal: \[\s*({NUMBER})\s+({NUMBER})\s*\] "
        rf"final velocity: \[\s*({NUMBER})\s+({NUMBER})\s*\]",
        out,
    )
    assert (g1, g2) == (0.4, 1.0)
    np.testing.assert_allclose([q1, q2], [g1, g2], atol=1e-3)
    assert max(abs(v1), abs(v2)) < 1e-2


def check_noise_statistics(out: str, folder: Path) -> None:
    exact, sampled = printed(rf"exact mean ({NUMBER}), Monte Carlo mean ({NUMBER})", out)
    assert 0.5 < exact < 1.0  # stops short of the goal 1.0 (the minimum-variance bias)
    assert abs(exact - sampled) < 0.015  # 4 standard errors of 4000 samples of variance 0.05
    variance, sample_variance = printed(rf"exact variance ({NUMBER}), Monte Carlo variance ({NUMBER})", out)
    assert variance > 0.0 and abs(sample_variance - variance) < 0.3 * variance
    _, slope, r_squared = printed(rf"T = ({NUMBER}) \+ ({NUMBER}) log2\(2A/W\), R\^2 = ({NUMBER})", out)
    assert slope > 0.0 and r_squared > 0.95


def check_smooth_onset(out: str, folder: Path) -> None:
    pattern = rf"qdd\(0\) =\s*({NUMBER}) rad/s\^2, max \|jerk\| =\s*({NUMBER}) rad/s\^3, end error = ({NUMBER}) rad"
    paper = printed(r"paper \(lag 0\)\s+" + pattern, out)
    smooth = printed(r"lag 60 ms\s+" + pattern, out)
    assert paper[0] > 1.0 and smooth[0] == 0.0  # the lag law starts from zero acceleration
    assert 0.0 < paper[1] < np.inf and 0.0 < smooth[1] < np.inf
    assert paper[2] <= 1e-9 and smooth[2] <= 1e-9
    assert is_png(folder / "smooth_onset.png")


def check_mujoco_push(out: str, folder: Path) -> None:
    (rms,) = printed(rf"tracking RMS error: ({NUMBER}) rad", out)
    assert rms <= 1e-3
    closed, replay = printed(rf"landing error: controller ({NUMBER}) rad, open-loop replay ({NUMBER}) rad", out)
    assert closed <= 1e-3 and replay > 10 * closed
    (speed,) = printed(rf"controller final speed: ({NUMBER}) rad/s", out)
    assert speed <= 1e-2


CHECKS = {
    "01_plan_planar_reach.py": check_planar_reach,
    "02_online_feedback_law.py": check_online_feedback_law,
    "03_noise_statistics.py": check_noise_statistics,
    "04_smooth_onset.py": check_smooth_onset,
    "05_mujoco_push.py": check_mujoco_push,
}


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_example_prints_what_it_claims(name, tmp_path, monkeypatch, capsys):
    out = run_example(name, tmp_path, monkeypatch, capsys)
    CHECKS[name](out, tmp_path)
