"""A core-only install (no extra): every command that needs an extra says so before its work (issue 23).

Each command runs in a subprocess whose imports cannot find the extras' modules (a meta-path finder installed
first, :data:`CORE_ONLY`), as in a plain ``pip install mvreach``. A command whose arguments need an extra stops
with one line naming the smallest extra, having spent less than :data:`CPU_BUDGET` seconds of CPU and written
nothing; a command that can leave an output out (figures, the Ruckig row) says so in one line before its work.
CPU time (not wall time) is compared with the budget, so a busy machine does not fail the test; the wall time
is checked in the real core-only venv by ``.ci/core_install``.
"""

from __future__ import annotations

import json
import queue
import resource
import subprocess
import sys
import textwrap
import threading
from dataclasses import dataclass
from pathlib import Path

import pytest
from references.human import make_dataset

#: Top-level modules of every extra (pyproject.toml's optional dependencies and what they pull in).
BLOCKED = (
    "matplotlib", "pinocchio", "example_robot_data", "openpyxl", "ruckig", "mujoco", "viser", "trimesh", "collada",
    "rosbags", "dask", "distributed", "pyarrow", "zarr", "pandas",
)  # fmt: skip
#: CPU seconds a command may spend before naming the missing extra (the issue's 5 s).
CPU_BUDGET = 5.0
#: Generous wall-clock deadline [s] for a line to appear (a hang fails the test instead of blocking it).
DEADLINE = 300.0
#: Run as ``python -c``: hide the extras, then run the code after it (``sys.argv[1:]`` are its arguments).
CORE_ONLY = textwrap.dedent(
    f"""
    import sys

    BLOCKED = frozenset({BLOCKED!r})


    class CoreOnly:
        def find_spec(self, name, path=None, target=None):
            if name.partition(".")[0] in BLOCKED:
                raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
            return None


    already = sorted(name for name in sys.modules if name.partition(".")[0] in BLOCKED)
    if already:
        sys.exit(f"imported at start-up, cannot be hidden: {{already}}")
    sys.meta_path.insert(0, CoreOnly())
    """
)
CLI = CORE_ONLY + "from mvreach.cli import main\nmain(sys.argv[1:], prog_name='mvreach')\n"

HUMAN_POSTURES = ["--start", "0,-1,0,1.5,0,0,0", "--goal", "0.3,0,0,0.6,0,0,0"]
PANDA_POSTURES = ["--start", "0,-0.5,0,-2,0,1.6,0.8", "--goal-hand", "0.5,0.2,0.4"]
PLANAR = ["--start", "0,1.5", "--goal", "0.4,1.0", "--lengths", "0.35,0.35"]
TWO_LINK_URDF = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="hand"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="10"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0.35 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="10"/></joint>
  <joint name="wrist" type="fixed"><parent link="fore"/><child link="hand"/><origin xyz="0.35 0 0"/></joint>
</robot>
"""


@dataclass
class Run:
    returncode: int
    stdout: str
    stderr: str
    cpu_seconds: float


def run_core_only(code: str, args: list[str], cwd: Path) -> Run:
    """Run ``code`` (after :data:`CORE_ONLY`) with ``args`` to its end; its CPU time from the children's usage."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run(
        [sys.executable, "-c", code, *args], cwd=cwd, capture_output=True, text=True, timeout=DEADLINE
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return Run(done.returncode, done.stdout, done.stderr, cpu)


def first_lines(args: list[str], cwd: Path, count: int) -> list[str]:
    """The first ``count`` lines the command writes on standard error; the command is then stopped."""
    process = subprocess.Popen(
        [sys.executable, "-c", CLI, *args], cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    lines: queue.Queue[str] = queue.Queue()
    assert process.stderr is not None
    stream = process.stderr
    reader = threading.Thread(target=lambda: [lines.put(line) for line in stream], daemon=True)
    reader.start()
    try:
        return [lines.get(timeout=DEADLINE).rstrip("\n") for _ in range(count)]
    finally:
        process.kill()
        process.wait()


@pytest.fixture(scope="module")
def folders(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Inputs: a URDF, a dataset spec, a compressed and a published UE-ADL folder (the latter a stub)."""
    root = tmp_path_factory.mktemp("core_only")
    (root / "arm.urdf").write_text(TWO_LINK_URDF)
    template = run_core_only(CLI, ["dataset", "--template"], root)
    assert template.returncode == 0, template.stderr  # the template needs no extra
    (root / "spec.toml").write_text(template.stdout)
    people = {"SUB01": (1.7, 320.0, 250.0), "SUB02": (1.6, 290.0, 240.0)}
    make_dataset(root / "compressed", people, ["SUB01FR1", "SUB02FR1"])
    published = root / "published"
    (published / "SUB01").mkdir(parents=True)
    (published / "ADLinfo.xlsx").write_bytes(b"PK\x03\x04 a workbook")
    (published / "SUB01" / "SUB01FR1.csv").write_text("")
    return {"root": root, "urdf": root / "arm.urdf", "spec": root / "spec.toml", "compressed": root / "compressed",
            "published": published}  # fmt: skip


#: (command line with {placeholders}, the extras its one line must name): each stops before any work.
STOPS = {
    "plan --arm panda": (["plan", "--arm", "panda", *PANDA_POSTURES, "-o", "{out}/m.json"], "robots"),
    "plan --arm ur5": (["plan", "--arm", "ur5", "--start", "0,-1,1,0,0,0", "--goal", "0.2,-1,1,0,0,0"], "robots"),
    "plan --arm human_urdf": (["plan", "--arm", "human_urdf", *HUMAN_POSTURES], "robots"),
    "plan --urdf": (["plan", "--urdf", "{urdf}", "--tip", "hand", "--start", "0,1", "--goal", "0.4,1"], "urdf"),
    "plan --format rosbag2": (["plan", *PLANAR, "--format", "rosbag2", "-o", "{out}/bag"], "ros"),
    "plan --plot": (["plan", *PLANAR, "-o", "{out}/m.json", "--plot", "{out}/m.png"], "plot"),
    "plan --arm panda --plot": (["plan", "--arm", "panda", *PANDA_POSTURES, "--plot", "{out}/m.png"], "robots,plot"),
    "view": (["view", "--arm", "human", *HUMAN_POSTURES, "--html", "{out}/v.html"], "view"),
    "view --arm panda": (["view", "--arm", "panda", *PANDA_POSTURES, "--html", "{out}/v.html"], "view,robots"),
    "view --urdf": (
        ["view", "--urdf", "{urdf}", "--tip", "hand", "--start", "0,1", "--goal", "0.4,1", "--serve"],
        "view,urdf",
    ),  # fmt: skip
    "sigma-table --plot": (["sigma-table", "-o", "{out}/t.json", "--plot", "{out}/t.png", "--quiet"], "plot"),
    "reproduce": (["reproduce", "--out", "{out}/report", "--quiet"], "plot"),
    "validate-human published": (["validate-human", "{published}", "--out", "{out}/v", "--quiet"], "human"),
    "fit-preset published": (["fit-preset", "{published}", "--out", "{out}/p.json", "--quiet"], "human"),
    "compare --ue-adl published": (["compare", "--ue-adl", "{published}", "--out", "{out}/c", "--quiet"], "human"),
    "dataset": (["dataset", "{spec}", "--out", "{out}/d", "--no-progress"], "dataset"),
}


@pytest.mark.parametrize("name", STOPS)
def test_a_missing_extra_stops_the_command_before_its_work(name: str, folders: dict[str, Path], tmp_path: Path):
    template, extras = STOPS[name]
    args = [arg.format(out=tmp_path, **{k: str(v) for k, v in folders.items()}) for arg in template]
    done = run_core_only(CLI, args, tmp_path)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 1 and len(lines) == 1, done.stderr
    assert lines[0].startswith("error: ") and lines[0].endswith(f"pip install 'mvreach[{extras}]'"), lines[0]
    assert "Traceback" not in done.stderr and done.stdout == ""
    assert done.cpu_seconds < CPU_BUDGET, f"{name}: {done.cpu_seconds:.1f} s of CPU before naming the extra"
    assert not list(tmp_path.iterdir()), "nothing is written"


def test_validate_human_skips_the_figures_in_one_line_and_writes_the_rest(folders: dict[str, Path], tmp_path: Path):
    args = ["validate-human", str(folders["compressed"]), "--out", str(tmp_path / "v"), "--quiet", "--limit", "2",
            "--preset-folds", "0", "--no-calibrate"]  # fmt: skip
    done = run_core_only(CLI, args, tmp_path)
    assert done.returncode == 0, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines[0] == "skipped the PNG figures (matplotlib is not installed: pip install 'mvreach[plot]')"
    assert not [line for line in lines[1:] if "matplotlib" in line or "plot" in line]
    summary = json.loads((tmp_path / "v" / "summary.json").read_text())
    assert summary["n_trials"] == 2 and not list((tmp_path / "v").glob("*.png"))
    assert (tmp_path / "v" / "report.md").is_file()
    silent = run_core_only(CLI, [*args[:3], str(tmp_path / "w"), *args[4:], "--no-figures"], tmp_path)
    assert silent.returncode == 0 and "skipped the PNG figures" not in silent.stderr


def test_compare_says_first_what_it_leaves_out(folders: dict[str, Path], tmp_path: Path):
    lines = first_lines(["compare", "--out", str(tmp_path / "c"), "--quiet", "--repeats", "1"], tmp_path, 2)
    assert lines == [
        "skipped the PNG figures (matplotlib is not installed: pip install 'mvreach[plot]')",
        "skipped the Ruckig model of the comparison (ruckig is not installed: pip install 'mvreach[compare]')",
    ]


def test_load_arm_names_the_robots_extra(tmp_path: Path):
    code = CORE_ONLY + textwrap.dedent(
        """
        import mvreach as mr
        from mvreach._extras import MissingExtraError

        for name in ("panda", "ur5", "human_urdf"):
            try:
                mr.load_arm(name)
            except MissingExtraError as error:
                print(error)
        """
    )
    done = run_core_only(code, [], tmp_path)
    lines = done.stdout.strip().splitlines()
    assert done.returncode == 0 and len(lines) == 3, done.stderr
    assert all(line.endswith("pip install 'mvreach[robots]'") for line in lines), lines


def test_an_unforeseen_missing_module_names_its_smallest_extra():
    import click

    from mvreach.cli.errors import CommandError, library_errors

    def importing(module: str):
        @library_errors()
        def command() -> None:
            raise ModuleNotFoundError(f"No module named {module!r}", name=module)

        with pytest.raises(CommandError) as error:
            command()
        assert isinstance(error.value, click.ClickException)
        return error.value.format_message()

    assert importing("matplotlib.pyplot").endswith("pip install 'mvreach[plot]')")
    assert importing("pinocchio").endswith("pip install 'mvreach[urdf]')")  # not robots, which adds the models
    assert importing("zarr").endswith("pip install 'mvreach[dataset]')")
    assert importing("somewhere_else").endswith("pip install 'mvreach[all]' installs all)")


def test_the_extras_table_of_the_checks_is_pyproject_s() -> None:
    """mvreach._extras.EXTRA_MODULES names every extra of pyproject.toml that adds modules (not the bundles
    ``all``, the tools ``docs`` / ``dev``), and no other: the preflight checks cannot drift from the package."""
    import tomllib

    from mvreach._extras import EXTRA_MODULES

    root = Path(__file__).resolve().parents[2]
    extras = tomllib.loads((root / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert set(EXTRA_MODULES) == set(extras) - {"all", "docs", "dev"}
