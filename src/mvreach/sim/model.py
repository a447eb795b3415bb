"""The MuJoCo model of an arm: :func:`build_model` -> :class:`SimModel`.

- :class:`~mvreach.arms.urdf.UrdfArm`: MuJoCo's own URDF import of the arm's file, rewritten by
  :func:`mvreach.sim.urdf_model.chain_urdf` (the chain's joints only, inertias kept, meshes dropped);
- :class:`~mvreach.arms.human.HumanArm`: Winter's segment masses and inertias (:mod:`mvreach.sim.mjcf`);
- :class:`~mvreach.arms.planar.PlanarArm`: uniform rods.

MuJoCo is imported here, on first use, as the ``sim`` extra (``pip install 'mvreach[sim]'``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mvreach._checks import FloatArray, has_attributes
from mvreach._extras import require
from mvreach.arms.human import HumanArm
from mvreach.arms.planar import PlanarArm
from mvreach.arms.protocols import Arm, UrdfModelArm
from mvreach.sim.anthropometry import DEFAULT_BODY_MASS, DEFAULT_ROD_DENSITY
from mvreach.sim.mjcf import HAND_BODY, human_mjcf, planar_mjcf
from mvreach.sim.urdf_model import chain_urdf, effort_limits, hand_link

_MUJOCO: list[Any] = []


def mujoco() -> Any:
    """The mujoco module, imported on first use: ``pip install 'mvreach[sim]'`` when it is missing."""
    if not _MUJOCO:
        _MUJOCO.append(require("mujoco", "sim", "mvreach.sim (MuJoCo physics)"))
    return _MUJOCO[0]


@dataclass(frozen=True, eq=False)
class SimModel:
    """A MuJoCo model of an arm's chain.

    Attributes
    ----------
    xml : str
        The model's text (MJCF, or URDF for MuJoCo's URDF import).
    joint_names : tuple of str
        The arm's joints, in the order of ``q``.
    qpos_index, dof_index : ndarray of int, shape (n,)
        Where each joint's position is in MuJoCo's ``qpos`` and its velocity in ``qvel``.
    effort_limit : ndarray, shape (n,)
        Torque [N m] (force [N] for prismatic joints) limits from the URDF, ``inf`` where none (always for the
        generated models).
    hand_body : str
        The body that carries the hand point (pushes act on it by default).
    """

    xml: str
    joint_names: tuple[str, ...]
    qpos_index: NDArray[np.intp]
    dof_index: NDArray[np.intp]
    effort_limit: FloatArray
    hand_body: str

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return len(self.joint_names)

    def compile(self) -> Any:
        """A fresh ``mujoco.MjModel`` of :attr:`xml` (each simulation gets its own; they are cheap)."""
        return mujoco().MjModel.from_xml_string(self.xml)


def build_model(arm: Arm, body_mass: float = DEFAULT_BODY_MASS, rod_density: float = DEFAULT_ROD_DENSITY) -> SimModel:
    """The MuJoCo model of ``arm`` (see the module docstring).

    Parameters
    ----------
    arm : UrdfArm, HumanArm or PlanarArm
        The arm.
    body_mass : float
        Body mass [kg] whose fractions are the human arm's segment masses (HumanArm only).
    rod_density : float
        Linear density [kg/m] of the planar arm's links (PlanarArm only).

    Returns
    -------
    SimModel

    Examples
    --------
    >>> import mvreach as mr
    >>> model = build_model(mr.PlanarArm([0.3, 0.33]))
    >>> model.joint_names, model.compile().nv
    (('joint1', 'joint2'), 2)
    """
    has_attributes("arm", arm, ("n_joints", "joint_names"), "an arm (UrdfArm, HumanArm or PlanarArm)")
    kind = type(arm).__name__
    if isinstance(arm, UrdfModelArm):
        xml, efforts, hand = chain_urdf(arm), effort_limits(arm), hand_link(arm)
    elif isinstance(arm, HumanArm):
        xml, efforts, hand = human_mjcf(arm, body_mass), np.full(arm.n_joints, np.inf), HAND_BODY
    elif isinstance(arm, PlanarArm):
        xml, efforts, hand = planar_mjcf(arm, rod_density), np.full(arm.n_joints, np.inf), HAND_BODY
    else:
        raise TypeError(f"arm must be a UrdfArm, HumanArm or PlanarArm, got {kind}")
    mj = mujoco()
    compiled = mj.MjModel.from_xml_string(xml)
    names = tuple(arm.joint_names)
    ids = [mj.mj_name2id(compiled, mj.mjtObj.mjOBJ_JOINT, name) for name in names]
    missing = [name for name, index in zip(names, ids, strict=True) if index < 0]
    if missing or compiled.nv != len(names):
        raise ValueError(f"the MuJoCo model of this arm has the joints of another chain (missing: {missing})")
    return SimModel(
        xml=xml,
        joint_names=names,
        qpos_index=np.array([compiled.jnt_qposadr[i] for i in ids], dtype=np.intp),
        dof_index=np.array([compiled.jnt_dofadr[i] for i in ids], dtype=np.intp),
        effort_limit=np.asarray(efforts, dtype=float),
        hand_body=hand,
    )
