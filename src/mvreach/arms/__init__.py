"""Arms: planar chains, a human-like 7-DOF arm and serial robots from URDF.

- :mod:`mvreach.arms.protocols`: the :class:`Arm` contract and the capabilities some arms add (posed,
  rate-limited, anatomical layout, joint frames, bounded reach);
- :mod:`mvreach.arms.planar`, :mod:`mvreach.arms.human`, :mod:`mvreach.arms.urdf`: the arms;
  :mod:`mvreach.arms.robots`: ready-made ones by name;
- :mod:`mvreach.arms.names`, :mod:`mvreach.arms.factory`: the arm names, listed once, and the one factory of the
  command line and the dataset spec;
- :mod:`mvreach.arms.ik`: hand goals (inverse kinematics) and joint-limit reports.

Names are loaded on first use (PEP 562): listing the arm names does not load the arms' code.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: Public name -> the module that defines it.
_EXPORTS = {
    "ARM_NAMES": "mvreach.arms.names",
    "AnatomicalArm": "mvreach.arms.protocols",
    "Arm": "mvreach.arms.protocols",
    "ArmFieldError": "mvreach.arms.factory",
    "BoundedReachArm": "mvreach.arms.protocols",
    "HumanArm": "mvreach.arms.human",
    "JointFramedArm": "mvreach.arms.protocols",
    "LimitViolations": "mvreach.arms.ik",
    "PlanarArm": "mvreach.arms.planar",
    "PosedArm": "mvreach.arms.protocols",
    "RateLimitedArm": "mvreach.arms.protocols",
    "SpatialLayoutArm": "mvreach.arms.protocols",
    "UrdfArm": "mvreach.arms.urdf",
    "UrdfModelArm": "mvreach.arms.protocols",
    "anatomical_layout": "mvreach.arms.protocols",
    "build_arm": "mvreach.arms.factory",
    "limit_violations": "mvreach.arms.ik",
    "load_arm": "mvreach.arms.robots",
    "load_human_right_arm": "mvreach.arms.robots",
    "load_panda": "mvreach.arms.robots",
    "load_ur5": "mvreach.arms.robots",
    "require_within_limits": "mvreach.arms.ik",
    "solve_ik": "mvreach.arms.ik",
}

__all__ = [
    "ARM_NAMES",
    "AnatomicalArm",
    "Arm",
    "ArmFieldError",
    "BoundedReachArm",
    "HumanArm",
    "JointFramedArm",
    "LimitViolations",
    "PlanarArm",
    "PosedArm",
    "RateLimitedArm",
    "SpatialLayoutArm",
    "UrdfArm",
    "UrdfModelArm",
    "anatomical_layout",
    "build_arm",
    "limit_violations",
    "load_arm",
    "load_human_right_arm",
    "load_panda",
    "load_ur5",
    "require_within_limits",
    "solve_ik",
]


def __getattr__(name: str) -> Any:
    """Load a public name on first use (PEP 562)."""
    module_name = _EXPORTS.get(name)
    if module_name is None:
        raise AttributeError(f"module 'mvreach.arms' has no attribute {name!r}")
    value = getattr(importlib.import_module(module_name), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


if TYPE_CHECKING:  # the names for type checkers and IDEs
    from mvreach.arms.factory import ArmFieldError, build_arm
    from mvreach.arms.human import HumanArm
    from mvreach.arms.ik import LimitViolations, limit_violations, require_within_limits, solve_ik
    from mvreach.arms.names import ARM_NAMES
    from mvreach.arms.planar import PlanarArm
    from mvreach.arms.protocols import (
        AnatomicalArm,
        Arm,
        BoundedReachArm,
        JointFramedArm,
        PosedArm,
        RateLimitedArm,
        SpatialLayoutArm,
        UrdfModelArm,
        anatomical_layout,
    )
    from mvreach.arms.robots import load_arm, load_human_right_arm, load_panda, load_ur5
    from mvreach.arms.urdf import UrdfArm
