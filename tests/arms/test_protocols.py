"""The Arm contract, its capability protocols, the one arm factory and the arm names listed once."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any, Protocol

import click
import numpy as np
import pytest
from references.arms import PLANAR_URDF, all_arms

from mvreach.arms import (
    ARM_NAMES,
    AnatomicalArm,
    Arm,
    ArmFieldError,
    BoundedReachArm,
    HumanArm,
    JointFramedArm,
    PlanarArm,
    PosedArm,
    RateLimitedArm,
    UrdfArm,
    UrdfModelArm,
    anatomical_layout,
    build_arm,
    load_arm,
)
from mvreach.arms.names import BUILDABLE_ARM_NAMES, PLANAR_ARM_NAME, ROBOT_ARM_NAMES
from mvreach.arms.protocols import ARM_MEMBERS

CAPABILITIES = (PosedArm, RateLimitedArm, AnatomicalArm, JointFramedArm, BoundedReachArm, UrdfModelArm)
#: What each shipped arm offers (the table of mvreach.arms.protocols' docstring).
OFFERS = {
    "planar": {AnatomicalArm},
    "human": {PosedArm, AnatomicalArm, JointFramedArm, BoundedReachArm},
    "human_left": {PosedArm, AnatomicalArm, JointFramedArm, BoundedReachArm},
    "panda": {PosedArm, RateLimitedArm, AnatomicalArm, JointFramedArm, UrdfModelArm},
    "ur5": {PosedArm, RateLimitedArm, AnatomicalArm, JointFramedArm, UrdfModelArm},
    "human_urdf": {PosedArm, RateLimitedArm, AnatomicalArm, JointFramedArm, UrdfModelArm},
}


@pytest.fixture(scope="module")
def arms() -> dict[str, Arm]:
    return all_arms()


@pytest.mark.parametrize("kind", list(OFFERS))
def test_every_shipped_arm_is_an_arm_with_exactly_its_capabilities(kind: str, arms: dict[str, Arm]) -> None:
    arm = arms[kind]
    assert isinstance(arm, Arm)
    assert {protocol for protocol in CAPABILITIES if isinstance(arm, protocol)} == OFFERS[kind]


def _object_with(members: tuple[str, ...]) -> object:
    return type("Partial", (), {name: staticmethod(lambda q: q) for name in members})()


@pytest.mark.parametrize("missing", ARM_MEMBERS)
def test_arm_members_are_exactly_the_protocols(missing: str) -> None:
    """ARM_MEMBERS, which the checks name, is the protocol's member list: without any one of them an object is no
    Arm, with all of them it is."""
    assert isinstance(_object_with(ARM_MEMBERS), Arm)
    assert not isinstance(_object_with(tuple(name for name in ARM_MEMBERS if name != missing)), Arm)


def test_anatomical_layout_reads_what_the_arm_declares(arms: dict[str, Arm]) -> None:
    assert anatomical_layout(arms["planar"]) == ((0,), 1)
    assert anatomical_layout(arms["human"]) == ((0, 1, 2), 3)
    assert anatomical_layout(arms["panda"]) == ((0, 1, 2), 3)
    assert anatomical_layout(arms["ur5"]) == ((), None)  # declares none (two shoulder joints)
    assert anatomical_layout(object()) == ((), None)
    bad = type("Bad", (), {"n_joints": 2, "shoulder_joints": 3, "elbow_joint": 1})()
    with pytest.raises(TypeError, match=r"^arm\.shoulder_joints must be a sequence of joint indices"):
        anatomical_layout(bad)


def test_the_factory_builds_each_named_arm() -> None:
    planar = build_arm(PLANAR_ARM_NAME, lengths=[0.25, 0.5])
    assert isinstance(planar, PlanarArm)
    np.testing.assert_array_equal(planar.lengths, [0.25, 0.5])
    assert isinstance(build_arm("human"), HumanArm)
    for name in ROBOT_ARM_NAMES:
        arm = build_arm(name)
        assert isinstance(arm, UrdfArm)
        assert arm.fk(np.zeros(arm.n_joints)).tolist() == load_arm(name).fk(np.zeros(arm.n_joints)).tolist()


def test_the_factory_builds_a_urdf_arm_and_prefers_the_urdf(tmp_path: Path) -> None:
    path = tmp_path / "planar.urdf"
    path.write_text(PLANAR_URDF)
    arm = build_arm("human", urdf=path, tip="hand")  # urdf wins, as in the dataset spec
    assert isinstance(arm, UrdfArm) and arm.n_joints == 2


@pytest.mark.parametrize(
    ("arguments", "field", "error", "message"),
    [
        ({"name": "octopus"}, "name", ValueError, r"^unknown arm 'octopus': choose one of human, planar, panda, "),
        ({"name": "planar"}, "lengths", ValueError, r"^lengths must be finite"),
        ({"name": "planar", "lengths": [0.25, -1.0]}, "lengths", ValueError, r"^lengths must all be > 0"),
        ({"urdf": "no/such.urdf", "tip": "hand"}, "urdf", ValueError, r"^no such file 'no/such.urdf'"),
        ({"urdf": "PLANAR", "tip": None}, "tip", ValueError, r"^a URDF arm needs its tip frame"),
        ({"urdf": "PLANAR", "tip": "nose"}, "urdf", ValueError, r"^tip 'nose' is not a frame of this URDF"),
    ],
)
def test_the_factory_names_the_field_at_fault(
    arguments: dict[str, Any], field: str, error: type, message: str, tmp_path: Path
) -> None:
    if arguments.get("urdf") == "PLANAR":
        arguments = {**arguments, "urdf": tmp_path / "planar.urdf"}
        arguments["urdf"].write_text(PLANAR_URDF)
    with pytest.raises(ArmFieldError) as caught:
        build_arm(**arguments)
    assert caught.value.field == field and type(caught.value.error) is error
    assert str(caught.value) == str(caught.value.error)
    assert __import__("re").match(message, str(caught.value)), str(caught.value)


def test_the_arm_names_are_written_once() -> None:
    """load_arm takes ARM_NAMES, the factory those and "planar", the command line's --arm offers ARM_NAMES and
    its robots-extra check names ROBOT_ARM_NAMES (the example-robot-data ones, each a UrdfArm)."""
    from mvreach.cli.plan import plan_command
    from mvreach.cli.preflight import ROBOT_ARMS
    from mvreach.cli.view import view_command

    assert BUILDABLE_ARM_NAMES == ("human", "planar", "panda", "ur5", "human_urdf")
    assert set(BUILDABLE_ARM_NAMES) == {*ARM_NAMES, PLANAR_ARM_NAME}
    for command in (plan_command, view_command):
        (option,) = [p for p in command.params if p.name == "arm_name"]
        assert isinstance(option.type, click.Choice) and tuple(option.type.choices) == ARM_NAMES
    assert ROBOT_ARMS == ROBOT_ARM_NAMES
    assert {name for name in ARM_NAMES if isinstance(load_arm(name), UrdfArm)} == set(ROBOT_ARM_NAMES)
    with pytest.raises(ValueError, match=r"^name must be one of 'human', 'panda', 'ur5', 'human_urdf'"):
        load_arm("planar")


def test_listing_the_arm_names_loads_no_arm() -> None:
    """mvreach.arms loads its names on first use: the names module alone pulls in neither numba nor an arm."""
    script = (
        "import sys, mvreach.arms.names\n"
        "print(sorted(m for m in sys.modules if m == 'numba' or m.startswith('mvreach.arms.') and m != "
        "'mvreach.arms.names'))\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]", result.stdout


@pytest.mark.parametrize("protocol", (Arm, *CAPABILITIES), ids=lambda protocol: protocol.__name__)
def test_the_fast_isinstance_agrees_with_typings(protocol: type, arms: dict[str, Arm]) -> None:
    """The protocols' isinstance (members listed once) answers as typing's own check does, for the shipped arms,
    objects with some members, a method that is None, and the protocols' own members."""
    typing_check = type(Protocol).__instancecheck__  # typing._ProtocolMeta's, which lists the members every time
    members = ("n_joints", "joint_names", "limits", "hand_dim", "fk", "jacobian", "shoulder_joints", "elbow_joint")
    objects: list[object] = [*arms.values(), object(), None, 3, _object_with(ARM_MEMBERS), _object_with(members)]
    objects.append(type("NoneMethod", (), {**{name: 1 for name in ARM_MEMBERS}, "fk": None})())
    for value in objects:
        assert isinstance(value, protocol) == typing_check(protocol, value), (protocol, value)
