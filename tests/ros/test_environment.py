"""Where nodes start, and what ``mvreach ros`` does without ROS: no DDS traffic here (nothing starts a node)."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import mvreach as mr
from mvreach.cli import main
from mvreach.ros import ReachPlanner, goal_by_name, joints_by_name, local_environment, prepare_environment

ROOT = Path(__file__).resolve().parents[2]
#: What counts as setting the variable: directly, or through mvreach.ros.environment or loopback_only below.
SETS_IT = re.compile(r"ROS_AUTOMATIC_DISCOVERY_RANGE|local_environment\(|prepare_environment\(|loopback_only\(")
#: In a page's code block or a Makefile target: a command line or code that starts a node.
STARTS_A_NODE = re.compile(r"mvreach ros serve|rclpy\.init\(|launch_ros|ReachNode\(|ros2 (?:topic|launch|run|bag play)")


def starts_in_python(tree: ast.AST) -> list[ast.AST]:
    """The functions (or the module) of ``tree`` that start a node: call ``rclpy.init`` (nothing talks DDS
    before it) or run ``mvreach ros serve`` (an argument list holding "ros", "serve")."""
    found = []
    scopes = [tree, *(node for node in ast.walk(tree) if isinstance(node, ast.FunctionDef))]
    for scope in scopes:
        inner = scope.body if isinstance(scope, ast.FunctionDef) else [
            node for node in scope.body if not isinstance(node, ast.FunctionDef | ast.ClassDef)
        ]  # fmt: skip
        for node in (child for statement in inner for child in ast.walk(statement)):
            init = (
                isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "init"
                and isinstance(node.func.value, ast.Name) and node.func.value.id == "rclpy"
            )  # fmt: skip
            words = [e.value for e in node.elts if isinstance(e, ast.Constant)] if isinstance(node, ast.List) else []
            serve = any(a == "ros" and b == "serve" for a, b in zip(words, words[1:], strict=False))
            if init or serve:
                found.append(scope)
                break
    return found


def starting_units(path: Path) -> list[tuple[str, str]]:
    """(where, source) of each unit of ``path`` that starts a node: a Python function (or the module's top
    level), a page's fenced code block, a Makefile target."""
    text = path.read_text()
    if path.suffix == ".py":
        tree = ast.parse(text)
        return [(f"{path.name}:{getattr(scope, 'name', '<module>')}", ast.get_source_segment(text, scope) or text)
                for scope in starts_in_python(tree)]  # fmt: skip
    units = re.findall(r"```[^\n]*\n(.*?)```", text, re.S) if path.suffix == ".md" else re.split(r"\n(?=\S)", text)
    return [(f"{path.name} block {i}", unit) for i, unit in enumerate(units) if STARTS_A_NODE.search(unit)]


def places() -> list[Path]:
    found = [ROOT / "Makefile", ROOT / "README.md"]
    for folder in ("tests", "examples", "benchmarks", "docs", "src"):
        found += [path for path in (ROOT / folder).rglob("*") if path.suffix in (".py", ".md")]
    return [path for path in found if "_build" not in path.parts and path.is_file()]


def test_every_place_that_starts_a_node_sets_loopback_discovery():
    """ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST wherever a node starts: no DDS multicast off this machine.

    Wherever means: every function that calls ``rclpy.init`` or runs ``mvreach ros serve`` (tests, examples,
    benchmarks, the package), every code block of a page and every Makefile target that starts one."""
    units = [unit for path in places() for unit in starting_units(path)]
    where = {name for name, _ in units}
    assert {"node.py:spin", "conftest.py:__init__"} <= where, where  # the check sees the node and the tests'
    unset = [name for name, source in units if not SETS_IT.search(source)]
    assert unset == [], f"these start a ROS 2 node without ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: {unset}"


def test_the_node_fills_in_loopback_discovery_and_keeps_what_the_user_set():
    environ = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    assert prepare_environment(environ) == {"AMENT_PREFIX_PATH": sys.prefix}
    assert environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    environ = {}
    prepare_environment(environ)
    assert environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    env = local_environment(7, "/tmp/x", base={"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and env["ROS_HOME"] == "/tmp/x"
    with pytest.raises(ValueError, match="domain_id must lie in 0..101"):
        local_environment(200, "/tmp/x")
    with pytest.raises(TypeError, match="domain_id must be an int"):
        local_environment("7", "/tmp/x")  # type: ignore[arg-type]


def test_goals_by_name():
    assert joints_by_name(["x", "b", "a"], [9.0, 2.0, 1.0], ["a", "b"], "joint_states").tolist() == [1.0, 2.0]
    with pytest.raises(ValueError, match="joint_states: joint 'a' appears twice"):
        joints_by_name(["a", "a"], [1.0, 2.0], ["a"], "joint_states")
    with pytest.raises(ValueError, match="goal: 2 names but 1 positions"):
        goal_by_name(["a", "b"], [1.0], ["a", "b"])
    with pytest.raises(ValueError, match=r"goal: joint\(s\) b not finite"):
        goal_by_name(["a", "b"], [1.0, np.nan], ["a", "b"])
    with pytest.raises(ValueError, match="options must not hold arm, goal"):
        ReachPlanner(options={"goal": 1.0, "arm": None})


def test_without_rclpy_the_library_and_the_command_say_which_extra_in_one_line(tmp_path):
    """rclpy hidden (sys.modules['rclpy'] = None) in a fresh interpreter: mvreach.ros imports, its node does not."""
    code = (
        "import sys; sys.modules['rclpy'] = None\n"
        "import mvreach.ros\n"
        "try:\n    mvreach.ros.ReachNode\nexcept ImportError as error:\n    print(error)\n"
        "from mvreach.ros import node\n"  # the module imports (doctests, the API page); a node does not
        "for build in (lambda: node.ReachNode(print, ['a']), lambda: node.spin(print)):\n"
        "    try:\n        build()\n    except ImportError as error:\n        print(error)\n"
        "from click.testing import CliRunner\nfrom mvreach.cli import main\n"
        "result = CliRunner().invoke(main, ['ros', 'serve', '--arm', 'human'])\n"
        "print(result.exit_code, result.output.strip())\n"
    )
    env = local_environment(3, tmp_path)  # rclpy is hidden, so nothing can start; were it to: loopback only
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True, env=env)
    lines = out.stdout.strip().splitlines()
    assert lines[0].endswith("needs rclpy, which is not installed: pip install 'mvreach[ros2]'"), out
    assert (
        lines[1] == lines[2] == "mvreach.ros.node (a ROS 2 node) needs rclpy, which is not installed: pip install "
        "'mvreach[ros2]'"
    ), out
    assert lines[3].startswith("1 error: mvreach ros serve needs rclpy") and len(lines) == 4, out


def loopback_only(monkeypatch: pytest.MonkeyPatch, folder: Path) -> None:
    """Set this process's ROS environment (rcl reads the real one: setenv, not a dict) for one test."""
    for name, value in local_environment(3, folder, base={}).items():
        monkeypatch.setenv(name, value)


@pytest.mark.parametrize(
    "arguments, says",
    [
        pytest.param(["--duration", "1"], "give --joint-names", marks=pytest.mark.dds),  # after the extra's check
        (["--arm", "human", "stray"], "ROS arguments follow --ros-args"),
        pytest.param(
            ["--arm", "human", "--joint-names", "a,b"], "2 names for an arm of 7 joints", marks=pytest.mark.dds
        ),
        (["--arm", "human", "--duration", "-1"], "--duration"),
    ],
)
def test_the_command_refuses_bad_options_before_starting_a_node(arguments, says, monkeypatch, tmp_path):
    loopback_only(monkeypatch, tmp_path)  # nothing starts; were a node to start, on loopback only
    result = CliRunner().invoke(main, ["ros", "serve", *arguments])
    assert result.exit_code == 2 and says in result.output, result.output


def test_the_command_takes_the_plan_options(monkeypatch, tmp_path):
    loopback_only(monkeypatch, tmp_path)  # --help starts nothing; were it to, on loopback only
    text = CliRunner().invoke(main, ["ros", "serve", "--help"]).output
    for option in ("--arm", "--urdf", "--tip", "--sigma", "--preset", "--lag", "--duration", "--max-velocity",
                   "--rate", "--stream", "--interface"):  # fmt: skip
        assert option in text


def test_the_check_catches_a_node_started_without_the_variable(tmp_path):
    """The check above can fail: a script and a page that start a node without the variable are caught."""
    script = tmp_path / "start.py"
    script.write_text("import subprocess\n\ndef run():\n    subprocess.run(['mvreach', 'ros', 'serve'])\n")
    page = tmp_path / "page.md"
    page.write_text("Run\n\n```bash\nmvreach ros serve --arm panda\n```\n")
    units = starting_units(script) + starting_units(page)
    assert [name for name, source in units if not SETS_IT.search(source)] == ["start.py:run", "page.md block 0"]


def test_ros_parameters_are_read_as_their_plan_options():
    """``-p duration:=1`` (an integer), ``-p sigma:=[0.1, 0.2]`` (a list), ``-p aim:=paper``: the option's value,
    validated by the option's own type."""
    import click

    from mvreach.cli.ros import OptionPlanner, parameter_option

    assert parameter_option("duration", 1) == 1.0 and parameter_option("rate", 200) == 200.0
    assert parameter_option("sigma", [0.1, 0.2]) == "0.1,0.2" and parameter_option("sigma", 0.25) == "0.25"
    assert parameter_option("aim", "paper") == "paper" and parameter_option("max_velocity", "inf") == "inf"
    with pytest.raises(click.BadParameter, match="not in the range x>0.0"):
        parameter_option("duration", -1.0)
    with pytest.raises(click.BadParameter):
        parameter_option("aim", "sideways")
    from mvreach.cli.ros import MOTION_OPTIONS

    options = {"--" + name.replace("_", "-"): None for name in MOTION_OPTIONS}
    planner = OptionPlanner({**options, "--duration": 0.8, "--sigma": "0.2", "--rate": 100.0, "--aim": "goal"}, None)
    motion = planner(np.array([0.0, 1.5]), np.array([0.4, 1.0]), None)
    expected = mr.reach([0.0, 1.5], [0.4, 1.0], 0.8, sigma=0.2, rate=100.0)
    assert np.array_equal(motion.q, expected.q)
    with pytest.raises(ValueError, match="--goal"):
        planner(np.array([0.0, 1.5]), np.array([0.4, 2e4]), None)
