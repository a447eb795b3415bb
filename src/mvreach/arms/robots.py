"""Ready-made arms: the human-like :class:`HumanArm` and robots of the ``example-robot-data`` package.

The URDF files ship with the installed ``example-robot-data`` wheel (under
``<prefix>/share/example-robot-data/robots``), so the loaders work offline. Only kinematics is built: no mesh
is read.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from mvreach._checks import choice
from mvreach._extras import MissingExtraError, missing_message, missing_module, require
from mvreach.arms.human import HumanArm
from mvreach.arms.names import ARM_NAMES
from mvreach.arms.urdf import UrdfArm

#: Hand point of the example-robot-data human's right hand, in its ``right_hand`` frame [m]: the fingertip,
#: where its hand mesh ends (mesh y extent -27.49 units x scale 0.0061).
HUMAN_URDF_FINGERTIP = (0.0, -0.168, 0.0)


def robot_data_path(subpath: str) -> Path:
    """Absolute path of a file of the installed ``example-robot-data`` models.

    Parameters
    ----------
    subpath : str
        Path below the ``robots`` folder, e.g. ``"panda_description/urdf/panda.urdf"``.

    Raises
    ------
    MissingExtraError
        If the file is not found and the ``example-robot-data`` package is not installed (``pip install
        'mvreach[robots]'``).
    FileNotFoundError
        If the package is installed but holds no such file.
    """
    roots = []
    try:
        from example_robot_data import getModelPath  # optional: the robots extra

        roots.append(Path(getModelPath(subpath)))
    except (ImportError, OSError):
        pass
    # where the cmeel wheel installs the data: <site-packages>/cmeel.prefix/share/example-robot-data/robots
    roots += [Path(entry) / "cmeel.prefix/share/example-robot-data/robots" for entry in sys.path]
    roots += [Path(entry) / "../../../share/example-robot-data/robots" for entry in sys.path]
    for root in roots:
        candidate = root / subpath
        if candidate.is_file():
            return candidate.resolve()
    if missing_module(["example_robot_data"]) is not None:
        purpose = f"the robot model {subpath!r}"
        raise MissingExtraError(missing_message(purpose, "example_robot_data", "robots"), name="example_robot_data")
    raise FileNotFoundError(
        f"example-robot-data model {subpath!r} not found: the robot models are an optional extra, "
        "pip install 'mvreach[robots]'"
    )


def _robot_arm(name: str, subpath: str, **options: Any) -> UrdfArm:
    """The :class:`UrdfArm` of the example-robot-data model ``subpath``; ``MissingExtraError`` naming the
    ``robots`` extra (which installs both the models and Pinocchio) if either is missing."""
    path = robot_data_path(subpath)
    require("pinocchio", "robots", f"the {name} arm")
    return UrdfArm(path, **options)


def load_panda(tip: str = "panda_hand_tcp") -> UrdfArm:
    """Franka Emika Panda, 7 joints from ``panda_link0``; the two finger joints are locked (closed).

    Its first four joints (base yaw, shoulder pitch, upper-arm roll, elbow) are declared as
    ``shoulder_joints=(0, 1, 2)`` and ``elbow_joint=3`` for the 7-DOF sigma mapping. Its body axes are REP 103's
    (x forward, z up), taken as a right arm.

    Parameters
    ----------
    tip : str
        Hand frame; default the tool centre point between the fingers.
    """
    return _robot_arm("Panda", "panda_description/urdf/panda.urdf", tip=tip, shoulder_joints=(0, 1, 2), elbow_joint=3)


def load_ur5(tip: str = "tool0") -> UrdfArm:
    """Universal Robots UR5, 6 joints from ``base_link`` to the tool flange ``tool0``.

    It has two shoulder joints, so it declares no ``shoulder_joints`` for the 7-DOF sigma mapping.
    """
    return _robot_arm("UR5", "ur_description/urdf/ur5_robot.urdf", tip=tip)


def load_human_right_arm(tip_offset: tuple[float, float, float] = HUMAN_URDF_FINGERTIP) -> UrdfArm:
    """Right arm of the example-robot-data ``human`` model: 7 joints from the clavicle to the hand.

    Joints: ``right_shoulder_Z/X/Y`` (``shoulder_joints=(0, 1, 2)``), ``right_elbow_Z`` (``elbow_joint=3``),
    ``right_elbow_Y``, ``right_wrist_Z/X`` (the clavicle, trunk, head
    and legs are locked at zero, the model's neutral configuration, arms hanging). Positions are in the
    ``right_clavicle`` frame: x forward, y up, z to the right (``body_axes=("z", "x", "y")``).

    Parameters
    ----------
    tip_offset : tuple of 3 float
        Hand point in the ``right_hand`` frame [m]; default the fingertip, :data:`HUMAN_URDF_FINGERTIP`.
    """
    return _robot_arm(
        "human_urdf",
        "human_description/robots/human.urdf",
        tip="right_hand",
        base="right_clavicle",
        tip_offset=tip_offset,
        shoulder_joints=(0, 1, 2),
        elbow_joint=3,
        body_axes=("z", "x", "y"),
    )


def load_arm(name: str, **options: Any) -> HumanArm | UrdfArm:
    """An arm by name: ``"human"`` (:class:`HumanArm`), ``"panda"``, ``"ur5"`` or ``"human_urdf"``
    (:data:`~mvreach.arms.names.ARM_NAMES`).

    Keyword ``options`` go to :class:`HumanArm` or to the loader (:func:`load_panda`, :func:`load_ur5`,
    :func:`load_human_right_arm`).

    Raises
    ------
    MissingExtraError
        For ``"panda"``, ``"ur5"`` and ``"human_urdf"`` without the ``robots`` extra (its robot models or
        Pinocchio missing): ``pip install 'mvreach[robots]'``.
    """
    name = choice("name", name, ARM_NAMES)
    if name == "human":
        return HumanArm(**options)
    if name == "panda":
        return load_panda(**options)
    if name == "ur5":
        return load_ur5(**options)
    return load_human_right_arm(**options)
