"""The meshes of a URDF arm, posed by Pinocchio: each link's ``<visual>`` (or ``<collision>``) geometry.

Mesh files are found from their ``filename``: ``package://PKG/rest`` is looked up as ``ROOT/PKG/rest`` for
every ROOT among the folders of ``ROS_PACKAGE_PATH``, the ``share`` folders of the installed
example-robot-data (where its ``package://example-robot-data/robots/...`` paths point) and the URDF file's
own folder and its parents (a folder named PKG among them stands for the package); ``file://`` paths and
relative paths (to the URDF's folder) are read as they are. Meshes are read with trimesh (``.stl``,
``.obj``, ``.dae`` with pycollada, ...), scaled by the element's ``scale``; ``box``, ``cylinder`` and
``sphere`` geometry is built. A link whose preferred geometry cannot be read falls back to the other kind;
if no link of the arm yields a mesh, :func:`urdf_parts` returns None (the caller draws capsules).

Poses are those of the link frames of ``arm.model`` (the reduced model: the locked joints' links are drawn
at their locked positions, e.g. the rest of the human body) in the URDF's world frame, times each element's
``<origin>``.
"""

from __future__ import annotations

import os
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._checks import FloatArray
from mvreach._extras import require
from mvreach._warn import warn
from mvreach.arms.protocols import UrdfModelArm
from mvreach.arms.urdf_chain import pinocchio_module
from mvreach.viewer.part_types import ArmParts, Part

#: Display up direction and camera of URDF robots whose Pinocchio model name starts with a key (default: z
#: up, ROS REP 103). The example-robot-data human (``human_36dof_ISB_model``) stands along +y and faces +x.
_VIEWS = {"human": ("+y", (1.0, 0.35, 0.6))}
_DEFAULT_VIEW = ("+z", (1.0, 0.6, 0.5))


def _urdf_source(arm: UrdfModelArm) -> tuple[str, Path | None]:
    """The URDF text and the file it came from (None for XML given as a string or bytes)."""
    urdf = arm.urdf
    if isinstance(urdf, bytes):
        return urdf.decode("utf-8-sig"), None
    if isinstance(urdf, str) and urdf.lstrip("\ufeff \t\r\n").startswith("<"):
        return urdf.lstrip("\ufeff"), None
    path = Path(urdf).resolve()
    return path.read_text(encoding="utf-8-sig"), path


def package_roots(urdf_path: Path | None) -> list[Path]:
    """Folders that may hold ``package://`` packages, most specific first."""
    roots = [Path(entry) for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if entry]
    roots += [Path(entry) / "cmeel.prefix" / "share" for entry in sys.path if entry]
    roots += [Path(sys.prefix) / "share"]
    if urdf_path is not None:
        roots += list(urdf_path.parents)
    return [root for root in roots if root.is_dir()]


def resolve_mesh(filename: str, urdf_path: Path | None, roots: list[Path]) -> Path | None:
    """The file a URDF ``filename`` refers to (see the module docstring), or None if none is found."""
    if filename.startswith("package://"):
        package, _, rest = filename.removeprefix("package://").partition("/")
        candidates = [root / package / rest for root in roots]
        if urdf_path is not None:
            candidates += [folder / rest for folder in urdf_path.parents if folder.name == package]
    elif filename.startswith("file://"):
        candidates = [Path(filename.removeprefix("file://"))]
    else:
        base = urdf_path.parent if urdf_path is not None else Path.cwd()
        candidates = [base / filename]
    return next((candidate for candidate in candidates if candidate.is_file()), None)


def _numbers(element: ElementTree.Element | None, attribute: str, default: tuple[float, ...]) -> FloatArray:
    text = None if element is None else element.get(attribute)
    return np.asarray(default if not text else [float(part) for part in text.split()], dtype=float)


def _origin(element: ElementTree.Element) -> FloatArray:
    """The 4 x 4 transform of an element's ``<origin xyz rpy>`` (rpy: fixed-axis roll, pitch, yaw)."""
    origin = element.find("origin")
    xyz, (roll, pitch, yaw) = _numbers(origin, "xyz", (0.0, 0.0, 0.0)), _numbers(origin, "rpy", (0.0, 0.0, 0.0))
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    transform = np.eye(4)
    transform[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    transform[:3, 3] = xyz
    return transform


def _geometry(element: ElementTree.Element, urdf_path: Path | None, roots: list[Path]) -> Any:
    """A trimesh.Trimesh of an element's ``<geometry>`` in the element's frame, or None if unreadable."""
    trimesh = require("trimesh", "view", "the 3-D viewer's URDF meshes")
    geometry = element.find("geometry")
    if geometry is None or len(geometry) == 0:
        return None
    shape = geometry[0]
    if shape.tag == "box":
        return trimesh.creation.box(extents=_numbers(shape, "size", (0.0, 0.0, 0.0)))
    if shape.tag == "cylinder":
        radius, length = float(shape.get("radius", 0.0)), float(shape.get("length", 0.0))
        return trimesh.creation.cylinder(radius=radius, height=length)
    if shape.tag == "sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=float(shape.get("radius", 0.0)))
    if shape.tag != "mesh":
        return None
    path = resolve_mesh(shape.get("filename", ""), urdf_path, roots)
    if path is None:
        return None
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception:  # an unreadable file or a format that needs a missing reader (.dae: pycollada)
        return None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        return None
    mesh.apply_scale(_numbers(shape, "scale", (1.0, 1.0, 1.0)))
    mesh.merge_vertices()
    return mesh


def _link_meshes(link: ElementTree.Element, detail: str, urdf_path: Path | None, roots: list[Path]) -> list[Any]:
    """The link's meshes of kind ``detail``, else of the other kind, each moved by its ``<origin>``."""
    trimesh = require("trimesh", "view", "the 3-D viewer's URDF meshes")
    for kind in (detail, "collision" if detail == "visual" else "visual"):
        elements = link.findall(kind)
        meshes = [(_geometry(element, urdf_path, roots), _origin(element)) for element in elements]
        found = [mesh.copy().apply_transform(origin) for mesh, origin in meshes if mesh is not None]
        if elements and len(found) == len(elements):
            return [trimesh.util.concatenate(found)]
    return []


def model_configuration(arm: UrdfModelArm, q: FloatArray) -> FloatArray:
    """The reduced model's configurations (N, model.nq) for the arm's joint angles ``q`` (N, n): mimic joints
    follow their joints (the arm's coupling ``q_model = A q + b``)."""
    coupling = getattr(arm, "_coupling", None)
    return q if coupling is None else q @ coupling[0].T + coupling[1]


def urdf_parts(arm: UrdfModelArm, detail: str = "visual") -> ArmParts | None:
    """The meshed parts of a :class:`~mvreach.arms.UrdfArm`, posed in the URDF's world frame, or None if no
    link has a mesh that can be read (see the module docstring)."""
    pin = pinocchio_module()
    text, urdf_path = _urdf_source(arm)
    roots = package_roots(urdf_path)
    model = arm.model
    parts, frames, missing = [], [], []
    for link in ElementTree.fromstring(text).findall("link"):
        name = link.get("name", "")
        if not (link.findall("visual") or link.findall("collision")):
            continue
        if not model.existFrame(name, pin.FrameType.BODY):
            continue
        meshes = _link_meshes(link, detail, urdf_path, roots)
        if not meshes:
            missing.append(name)
            continue
        parts.append(Part(name, np.asarray(meshes[0].vertices, dtype=float), np.asarray(meshes[0].faces)))
        frames.append(int(model.getFrameId(name, pin.FrameType.BODY)))
    if not parts:
        return None
    if missing:
        warn(f"the viewer found no readable mesh for links {missing} of the URDF; they are not drawn")
    tip = int(model.getFrameId("mvreach_tip"))
    data = model.createData()

    def pose(q: FloatArray) -> tuple[FloatArray, FloatArray]:
        configurations = model_configuration(arm, np.asarray(q, dtype=float))
        poses = np.empty((configurations.shape[0], len(frames), 4, 4))
        hand = np.empty((configurations.shape[0], 3))
        for k, configuration in enumerate(configurations):
            pin.framesForwardKinematics(model, data, configuration)
            for j, frame in enumerate(frames):
                poses[k, j] = data.oMf[frame].homogeneous
            hand[k] = data.oMf[tip].translation
        return poses, hand

    up, camera = next((view for key, view in _VIEWS.items() if str(model.name).startswith(key)), _DEFAULT_VIEW)
    direction = np.asarray(camera, dtype=float)
    return ArmParts(tuple(parts), pose, up, direction / np.linalg.norm(direction), "meshes")
