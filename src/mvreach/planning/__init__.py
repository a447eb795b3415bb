"""Planning layer over the core: arms (forward and inverse kinematics, joint limits), hand goals (``goal_hand``),
``sigma="auto"``, presets fitted to people, velocity / acceleration / jerk limits, and the online controller.

- :mod:`mvreach.planning.problem`: :class:`ReachProblem`, what :func:`mvreach.reach` plans, as a frozen value;
- :mod:`mvreach.planning.resolve`: the one resolver of reach's arguments into a problem (its rules, in order);
- :mod:`mvreach.planning.rules`: the settle, posture and timing rules a problem holds;
- :mod:`mvreach.planning.reach`: :func:`mvreach.reach`, resolve + sample;
- :mod:`mvreach.planning.limits`: rate limits, the continuous peaks and the shortest duration within limits;
- :mod:`mvreach.planning.preset`: presets fitted to people;
- :mod:`mvreach.planning.controller`: :class:`mvreach.ReachController`.

``ReachProblem`` is loaded on first use (PEP 562), so importing a submodule stays cheap.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__all__ = ["ReachProblem"]


def __getattr__(name: str) -> Any:
    """Load :class:`ReachProblem` on first use (PEP 562)."""
    if name != "ReachProblem":
        raise AttributeError(f"module 'mvreach.planning' has no attribute {name!r}")
    value = importlib.import_module("mvreach.planning.problem").ReachProblem
    globals()[name] = value
    return value


if TYPE_CHECKING:
    from mvreach.planning.problem import ReachProblem
