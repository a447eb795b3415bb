"""A URDF's text, read and checked before Pinocchio sees it (for :class:`~mvreach.arms.urdf.UrdfArm`).

urdfdom and Pinocchio refuse a bad file with messages that name neither the file nor the field, or accept it
(NaN origins, zero axes). Here every ``<joint>`` is checked first: finite numbers, a non-zero axis on movable
joints, ``lower <= upper``, a ``<mimic>`` that names an existing joint; a bad one is a ``ValueError`` naming
the file, the joint and the field.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Mimic", "check_joints", "read_urdf"]

_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
_AXIS_JOINTS = ("revolute", "continuous", "prismatic", "planar")  # their <axis> must not be the zero vector
_MIMIC_JOINTS = ("revolute", "continuous", "prismatic")  # joints with one coordinate to follow
#: The numeric attributes of a <joint>'s elements and how many numbers each holds.
_NUMBERS = {
    "origin": {"xyz": 3, "rpy": 3},
    "axis": {"xyz": 3},
    "limit": {"lower": 1, "upper": 1, "effort": 1, "velocity": 1},
    "mimic": {"multiplier": 1, "offset": 1},
    "dynamics": {"damping": 1, "friction": 1},
    "safety_controller": {"soft_lower_limit": 1, "soft_upper_limit": 1, "k_position": 1, "k_velocity": 1},
    "calibration": {"rising": 1, "falling": 1},
}


@dataclass(frozen=True)
class Mimic:
    """``<mimic joint=primary multiplier=... offset=...>``: this joint's q = multiplier * q_primary + offset."""

    primary: str
    multiplier: float
    offset: float


def read_urdf(urdf: object) -> tuple[str, ElementTree.Element, str]:
    """The URDF text, its parsed root element and a short description of where it came from."""
    raw: bytes | None = None
    if isinstance(urdf, bytes):
        raw, origin = urdf, "XML bytes"
    elif isinstance(urdf, str) and urdf.lstrip("\ufeff \t\r\n").startswith("<"):
        text, origin = urdf.lstrip("\ufeff"), "XML string"
    elif isinstance(urdf, str | os.PathLike):
        path = Path(urdf)
        if not path.is_file():
            raise ValueError(f"urdf must be a URDF file path or an XML string; no file at {str(path)!r}")
        origin = f"file {str(path)!r}"
        try:
            raw = path.read_bytes()
        except OSError as error:
            raise ValueError(f"urdf ({origin}) cannot be read: {error.strerror or error}") from None
    else:
        raise TypeError(f"urdf must be a file path or a URDF XML string, got {type(urdf).__name__}")
    if raw is not None:
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError as error:
            raise ValueError(
                f"urdf ({origin}) is not valid UTF-8 XML: byte 0x{raw[error.start]:02x} at offset {error.start} "
                "is not UTF-8 (save the file as UTF-8)"
            ) from None
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as error:
        raise ValueError(f"urdf is not well-formed XML ({origin}): {error}") from None
    if root.tag != "robot":
        raise ValueError(f"urdf must have a <robot> root element ({origin}), got <{root.tag}>")
    return text, root, origin


def _numbers(element: ElementTree.Element, attribute: str, count: int, where: str) -> tuple[float, ...] | None:
    """The ``count`` finite numbers of ``element``'s ``attribute``; None if it is absent."""
    value = element.get(attribute)
    if value is None:
        return None
    try:
        numbers = tuple(float(part) for part in value.split())
    except ValueError:
        numbers = ()
    if len(numbers) != count or not all(math.isfinite(number) for number in numbers):
        what = "a finite number" if count == 1 else f"{count} finite numbers"
        raise ValueError(f"{where}: <{element.tag} {attribute}> must be {what}, got {value!r}")
    return numbers


def check_joints(root: ElementTree.Element, origin: str) -> dict[str, Mimic]:
    """Check every ``<joint>`` of the URDF (before urdfdom and Pinocchio, whose errors name neither the file nor
    the field); return the mimic joints by name."""
    types: dict[str, str] = {}
    mimics: dict[str, Mimic] = {}
    for number, element in enumerate(root.findall("joint"), start=1):
        name, kind = element.get("name"), element.get("type")
        if not name:
            raise ValueError(f"urdf ({origin}): <joint> number {number} has no name attribute")
        where = f"urdf ({origin}), joint {name!r}"
        if kind not in _JOINT_TYPES:
            raise ValueError(f"{where}: type must be one of {', '.join(_JOINT_TYPES)}, got {kind!r}")
        values = {
            (tag, attribute): _numbers(child, attribute, count, where)
            for tag, attributes in _NUMBERS.items()
            for child in element.findall(tag)
            for attribute, count in attributes.items()
        }
        axis = values.get(("axis", "xyz"))
        if kind in _AXIS_JOINTS and axis is not None and not any(axis):
            raise ValueError(f"{where}: <axis xyz> is the zero vector; a {kind} joint needs a non-zero axis")
        (lower,), (upper,) = values.get(("limit", "lower")) or (0.0,), values.get(("limit", "upper")) or (0.0,)
        if kind in ("revolute", "prismatic") and lower > upper:
            raise ValueError(
                f"{where}: <limit lower> = {lower:g} is greater than <limit upper> = {upper:g}; lower must be <= upper"
            )
        (velocity,) = values.get(("limit", "velocity")) or (0.0,)
        if velocity < 0.0:
            raise ValueError(f"{where}: <limit velocity> must be >= 0 (0 for no limit), got {velocity:g}")
        mimic = element.find("mimic")
        if mimic is not None:
            (multiplier,), (offset,) = (
                values.get(("mimic", "multiplier")) or (1.0,),
                values.get(("mimic", "offset")) or (0.0,),
            )
            mimics[name] = Mimic(mimic.get("joint", ""), multiplier, offset)
        types[name] = kind
    for name, follower in mimics.items():
        kind = types.get(follower.primary)
        if follower.primary == name or kind not in _MIMIC_JOINTS:
            found = "itself" if follower.primary == name else f"a {kind} joint" if kind else "no joint of the URDF"
            raise ValueError(
                f"urdf ({origin}), joint {name!r}: <mimic joint> must name another joint of type "
                f"{', '.join(_MIMIC_JOINTS)}; {follower.primary!r} is {found}"
            )
    return mimics
