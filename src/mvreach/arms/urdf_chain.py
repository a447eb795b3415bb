"""The kinematic chain of a URDF in Pinocchio (for :class:`~mvreach.arms.urdf.UrdfArm`): the model built with
urdfdom's complaints quoted, frames looked up, the joints between base and tip, and the mimic joints on the
chain coupled to the joints they follow.

Pinocchio is the ``urdf`` extra, imported on first use.
"""

from __future__ import annotations

import os
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from mvreach._checks import FloatArray
from mvreach._extras import require
from mvreach.arms.urdf_checks import Mimic

__all__ = [
    "ONE_DOF_JOINTS",
    "build_model",
    "chain_joints",
    "couple_mimics",
    "frame_id",
    "mimic_followers",
    "pinocchio_module",
]

_PINOCCHIO: list[Any] = []  # the pinocchio module, imported on first use (an optional extra)


def pinocchio_module() -> Any:
    """The pinocchio module, imported on first use: ``pip install 'mvreach[urdf]'`` when it is missing."""
    if not _PINOCCHIO:
        _PINOCCHIO.append(require("pinocchio", "urdf", "UrdfArm (URDF kinematics)"))
    return _PINOCCHIO[0]


#: Pinocchio joint models of one coordinate (revolute and prismatic): the only ones a chain may keep.
ONE_DOF_JOINTS = {f"JointModel{kind}" for kind in ("RX", "RY", "RZ", "RevoluteUnaligned")} | {
    f"JointModel{kind}" for kind in ("PX", "PY", "PZ", "PrismaticUnaligned")
}
#: _captured_stderr swaps the process-wide file descriptor 2: one model is built at a time.
_BUILD_LOCK = threading.Lock()


@contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Collect what C++ code (urdfdom) prints on file descriptor 2, to quote it in our own error."""
    lines: list[str] = []
    with tempfile.TemporaryFile(mode="w+b") as sink:
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode(errors="replace")
            for line in text.splitlines():
                if line.strip().startswith("Error:"):
                    lines.append(line.strip().removeprefix("Error:").strip())


def build_model(text: str, origin: str) -> Any:
    with _BUILD_LOCK, _captured_stderr() as messages:
        try:
            pin = pinocchio_module()
            model = pin.buildModelFromXML(text)
        except (ValueError, RuntimeError) as error:
            model, failure = None, str(error)
    if model is None:
        detail = "; ".join(messages) or failure
        raise ValueError(f"urdf is not a valid URDF model ({origin}): {detail}")
    return model


def frame_id(model: Any, name: object, argument: str, origin: str) -> int:
    if not isinstance(name, str):
        raise TypeError(f"{argument} must be a frame name (str), got {type(name).__name__}")
    if not model.existFrame(name):
        pin = pinocchio_module()
        links = [frame.name for frame in model.frames if frame.type == pin.FrameType.BODY]
        raise ValueError(f"{argument} {name!r} is not a frame of this URDF ({origin}); its links are {links}")
    return int(model.getFrameId(name))


def chain_joints(model: Any, tip_joint: int, base_joint: int, tip: str, base: str, origin: str) -> list[int]:
    """Joint ids from just below ``base_joint`` down to ``tip_joint``, root first."""
    chain = []
    joint = tip_joint
    while joint != base_joint:
        if joint == 0:
            raise ValueError(f"base {base!r} is not on the path from the root of the URDF to tip {tip!r} ({origin})")
        chain.append(joint)
        joint = int(model.parents[joint])
    if model.njoints == 1:
        raise ValueError(f"urdf ({origin}) has no movable joint (revolute or prismatic): there is nothing to move")
    if not chain:
        raise ValueError(f"there is no joint between base {base!r} and tip {tip!r} ({origin})")
    return chain[::-1]


def mimic_followers(
    model: Any, chain: list[int], mimics: dict[str, Mimic], origin: str
) -> dict[int, tuple[int, float, float]]:
    """The chain's mimic joints: joint id -> (id of the joint it follows in the end, multiplier, offset).

    A mimic of a mimic composes: q = m1 (m2 q_primary + o2) + o1.
    """
    followers = {}
    for joint in chain:
        name = primary = model.names[joint]
        multiplier, offset, seen = 1.0, 0.0, [name]
        while primary in mimics:
            mimic = mimics[primary]
            multiplier, offset = multiplier * mimic.multiplier, multiplier * mimic.offset + offset
            primary = mimic.primary
            if primary in seen:
                raise ValueError(f"urdf ({origin}): the mimic joints {' -> '.join([*seen, primary])} form a cycle")
            seen.append(primary)
        if primary != name:
            followers[joint] = (int(model.getJointId(primary)), multiplier, offset)
    return followers


def couple_mimics(
    model: Any,
    kept: dict[int, int],
    joint_ids: list[int],
    followers: dict[int, tuple[int, float, float]],
    limits: FloatArray,
    speed: FloatArray,
    origin: str,
) -> tuple[tuple[FloatArray, FloatArray], FloatArray, FloatArray]:
    """The map ``q_model = A q + b`` from the arm's joints to the reduced model's (mimic joints included),
    and the arm's position limits (n, 2) and speed limits (n,), narrowed to keep the mimic joints within theirs.

    ``kept`` maps full-model joint ids to reduced ones; ``followers`` is keyed by full-model ids.
    """
    full_id = {reduced: full for full, reduced in kept.items()}
    index = {joint: k for k, joint in enumerate(joint_ids)}  # reduced joint id -> entry of q
    rows = [int(model.joints[j].idx_q) for j in joint_ids]
    matrix, shift = np.zeros((model.nq, len(joint_ids))), np.zeros(model.nq)
    own, own_speed = limits[rows].copy(), speed[rows].copy()
    for joint in range(1, model.njoints):
        row = int(model.joints[joint].idx_q)
        if joint in index:
            matrix[row, index[joint]] = 1.0
            continue
        primary, multiplier, offset = followers[full_id[joint]]
        k = index[kept[primary]]
        matrix[row, k], shift[row] = multiplier, offset
        if multiplier != 0.0:
            bounds = np.sort((limits[row] - offset) / multiplier)
            own[k] = max(own[k, 0], bounds[0]), min(own[k, 1], bounds[1])
            own_speed[k] = min(own_speed[k], speed[row] / abs(multiplier))
            if own[k, 0] > own[k, 1]:
                name, primary_name = model.names[joint], model.names[joint_ids[k]]
                raise ValueError(
                    f"urdf ({origin}), joint {name!r}: it mimics {primary_name!r} (q[{name!r}] = {multiplier:g} "
                    f"q[{primary_name!r}] + {offset:g}), but no position of {primary_name!r} within its limits keeps "
                    f"{name!r} within its own limits [{limits[row, 0]:g}, {limits[row, 1]:g}]"
                )
    return (matrix, shift), own, own_speed
