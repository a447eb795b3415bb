"""A URDF arm's chain as a MuJoCo-loadable URDF: the rigid-body dynamics of :class:`~mvreach.arms.urdf.UrdfArm`.

MuJoCo reads URDF itself; this module rewrites the text first so that the model it builds matches the arm's
(Pinocchio's reduced) model:

- every movable joint that is not one of the arm's joints is made ``fixed`` at 0, which is where
  :class:`~mvreach.arms.urdf.UrdfArm` locks it (Pinocchio's neutral configuration), and loses its ``<mimic>``;
- ``<visual>`` and ``<collision>`` elements are dropped, so no ``package://`` mesh is needed and nothing
  collides; the ``<inertial>`` elements (all the dynamics needs) are kept;
- ``<dynamics>`` (damping, friction) and ``<transmission>`` / ``<gazebo>`` are dropped: the model is the rigid
  bodies only, the same as Pinocchio's RNEA;
- a ``<mujoco><compiler>`` element keeps MuJoCo from fusing bodies or rebalancing inertias;
- a massless link moved by a chain joint gets a negligible mass (:data:`BOUND_MASS`), which MuJoCo needs.

The joint limits stay (MuJoCo enforces them with soft constraints; a planned motion stays inside them).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.protocols import UrdfModelArm

#: Mass [kg] and principal inertia [kg m^2] given to a massless link that a chain joint moves: MuJoCo refuses
#: such bodies, which URDFs use between the hinges of a ball-like joint (the example-robot-data human's
#: shoulder). It changes the torques by about 1e-9 N m; links with a mass, and massless links fixed to another
#: link, are unchanged.
BOUND_MASS = 1e-9
BOUND_INERTIA = 1e-12
_DROPPED_JOINT_ELEMENTS = ("dynamics", "mimic", "safety_controller", "calibration")
_DROPPED_ROBOT_ELEMENTS = ("transmission", "gazebo", "mujoco")


def urdf_text(urdf: object) -> str:
    """The URDF XML of an arm's ``urdf`` field: a path, an XML string or UTF-8 bytes."""
    if isinstance(urdf, bytes):
        return urdf.decode("utf-8-sig")
    if isinstance(urdf, str) and urdf.lstrip("\ufeff \t\r\n").startswith("<"):
        return urdf.lstrip("\ufeff")
    if isinstance(urdf, str | os.PathLike):
        return Path(urdf).read_text(encoding="utf-8-sig")
    raise TypeError(f"arm.urdf must be a path or URDF XML, got {type(urdf).__name__}")


def chain_urdf(arm: UrdfModelArm) -> str:
    """URDF text of ``arm`` (an :class:`~mvreach.arms.urdf.UrdfArm`) for MuJoCo, rewritten as the module says.

    Raises
    ------
    ValueError
        If the arm has mimic joints on its chain (MuJoCo would need equality constraints for them).
    """
    if int(arm.model.nq) != arm.n_joints:
        raise ValueError(
            "mvreach.sim supports URDF arms without mimic joints on the chain; this arm's chain has "
            f"{int(arm.model.nq) - arm.n_joints} mimic joint(s)"
        )
    root = ElementTree.fromstring(urdf_text(arm.urdf))
    chain = set(arm.joint_names)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    for joint in root.findall("joint"):
        for tag in _DROPPED_JOINT_ELEMENTS:
            for element in joint.findall(tag):
                joint.remove(element)
        if joint.get("name") not in chain and joint.get("type") != "fixed":
            joint.set("type", "fixed")
    moved = {
        child.get("link")
        for joint in root.findall("joint")
        if joint.get("name") in chain
        for child in joint.findall("child")
    }
    for link in root.findall("link"):
        if link.get("name") in moved:
            _give_mass(link)
    for tag in _DROPPED_ROBOT_ELEMENTS:
        for element in root.findall(tag):
            root.remove(element)
    extension = ElementTree.SubElement(root, "mujoco")
    ElementTree.SubElement(
        extension,
        "compiler",
        {
            "fusestatic": "false",
            "balanceinertia": "false",
            "discardvisual": "true",
        },
    )
    return ElementTree.tostring(root, encoding="unicode")


def _give_mass(link: ElementTree.Element) -> None:
    """Give ``link`` the negligible :data:`BOUND_MASS` if it has no inertial or a zero mass."""
    inertial = link.find("inertial")
    mass = None if inertial is None else inertial.find("mass")
    if mass is not None and float(mass.get("value", "0")) > 0.0:
        return
    if inertial is not None:
        link.remove(inertial)
    inertial = ElementTree.SubElement(link, "inertial")
    ElementTree.SubElement(inertial, "mass", {"value": f"{BOUND_MASS:g}"})
    moments = {f"i{axis}": f"{BOUND_INERTIA:g}" for axis in ("xx", "yy", "zz")}
    ElementTree.SubElement(inertial, "inertia", {**moments, "ixy": "0", "ixz": "0", "iyz": "0"})


def effort_limits(arm: UrdfModelArm) -> FloatArray:
    """The URDF's ``<limit effort>`` of each of the arm's joints [N m or N], ``inf`` where it declares none."""
    root = ElementTree.fromstring(urdf_text(arm.urdf))
    efforts = {}
    for joint in root.findall("joint"):
        limit = joint.find("limit")
        value = None if limit is None else limit.get("effort")
        efforts[joint.get("name")] = float(value) if value is not None and float(value) > 0.0 else np.inf
    return np.array([efforts.get(name, np.inf) for name in arm.joint_names])


def hand_link(arm: UrdfModelArm) -> str:
    """The link that carries the arm's tip: ``arm.tip`` if it is a link, else the child of the last chain joint."""
    root = ElementTree.fromstring(urdf_text(arm.urdf))
    if any(link.get("name") == arm.tip for link in root.findall("link")):
        return str(arm.tip)
    for joint in root.findall("joint"):
        if joint.get("name") == arm.joint_names[-1]:
            child = joint.find("child")
            if child is not None and child.get("link"):
                return str(child.get("link"))
    raise ValueError(f"no link carries the tip {arm.tip!r} of this URDF arm")
