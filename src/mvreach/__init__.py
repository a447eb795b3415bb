"""mvreach: human-like arm motion from the minimum-variance kinematic feedback law.

Implements Kim, Jang & Park, "Kinematic feedback control laws for generating natural arm movements",
Bioinspir. Biomim. 9 (2014) 016002. The package layout (docs: architecture):

- :mod:`mvreach.core`: the method in joint space (weights, gains, law, settle, rollout, :class:`Motion`);
- :mod:`mvreach.planning`: :func:`reach` with arms, hand goals, ``sigma="auto"``, presets and limits, the problem
  it plans as a value (:class:`ReachProblem`), and the online :class:`ReachController`;
- :mod:`mvreach.stochastic`: exact moments and Monte Carlo of the noisy law;
- :mod:`mvreach.sim`: MuJoCo computed-torque tracking of a motion (the ``sim`` extra); :func:`view`: the 3-D
  viewer (the ``view`` extra);
- :mod:`mvreach.sigma`: sigma selection (the table, its lookup, its fit);
- :mod:`mvreach.arms`: planar, human-like and URDF arms; :mod:`mvreach.metrics`, :mod:`mvreach.export`;
- :mod:`mvreach.human`, :mod:`mvreach.experiments`, :mod:`mvreach.plotting`, :mod:`mvreach.cli`: the periphery.

Names are loaded on first use (PEP 562), so ``import mvreach`` is fast and imports no optional dependency.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from mvreach._version import __version__
from mvreach.core import adapters as _adapters


def _plot_motion(motion: Any, title: str | None = None) -> Any:
    """Motion.plot's adapter (mvreach.core.adapters): the plotting layer draws the motion."""
    from mvreach.plotting.motion import plot_motion  # optional: the plot extra (matplotlib)

    return plot_motion(motion, title=title)


_adapters.register_plot(_plot_motion)

#: Public name -> the module that defines it (``mvreach.<name>`` itself for the public submodules).
_EXPORTS = {
    "DEFAULT_SIGMA": "mvreach.core.rollout",
    "DEFAULT_VELOCITY_WEIGHT": "mvreach.core.weights",
    "Arm": "mvreach.arms.base",
    "Ensemble": "mvreach.stochastic.simulate",
    "FeedbackLaw": "mvreach.core.law",
    "Gains": "mvreach.core.gains",
    "HumanArm": "mvreach.arms.human",
    "JointLimitWarning": "mvreach.planning.problem",
    "Moments": "mvreach.stochastic.moments",
    "Motion": "mvreach.core.motion",
    "PlanarArm": "mvreach.arms.planar",
    "Preset": "mvreach.planning.preset",
    "ReachController": "mvreach.planning.controller",
    "ReachProblem": "mvreach.planning.problem",
    "UrdfArm": "mvreach.arms.urdf",
    "compare": "mvreach.compare",
    "dataset": "mvreach.dataset",
    "default_weights": "mvreach.core.weights",
    "endpoint_moments": "mvreach.stochastic.moments",
    "export": "mvreach.export",
    "limit_violations": "mvreach.arms.ik",
    "load_arm": "mvreach.arms.robots",
    "load_preset": "mvreach.planning.preset",
    "metrics": "mvreach.metrics",
    "natural_duration": "mvreach.planning.natural_duration",
    "natural_posture": "mvreach.planning.natural_posture",
    "reach": "mvreach.planning.reach",
    "rollout": "mvreach.core.rollout",
    "ros": "mvreach.ros",
    "sigma": "mvreach.sigma",
    "sim": "mvreach.sim",
    "simulate": "mvreach.stochastic.simulate",
    "solve_ik": "mvreach.arms.ik",
    "solve_gains": "mvreach.core.gains",
    "state_moments": "mvreach.stochastic.moments",
    "tune_heap": "mvreach.core.heap",
    "view": "mvreach.viewer",
}

__all__ = [
    "__version__",
    "Arm",
    "DEFAULT_SIGMA",
    "DEFAULT_VELOCITY_WEIGHT",
    "Ensemble",
    "FeedbackLaw",
    "Gains",
    "HumanArm",
    "JointLimitWarning",
    "Moments",
    "Motion",
    "PlanarArm",
    "Preset",
    "ReachController",
    "ReachProblem",
    "UrdfArm",
    "compare",
    "dataset",
    "default_weights",
    "endpoint_moments",
    "export",
    "limit_violations",
    "load_arm",
    "load_preset",
    "metrics",
    "natural_duration",
    "natural_posture",
    "reach",
    "rollout",
    "ros",
    "sigma",
    "sim",
    "simulate",
    "solve_gains",
    "solve_ik",
    "state_moments",
    "tune_heap",
    "view",
]


def __getattr__(name: str) -> Any:
    """Load a public name on first use (PEP 562)."""
    module_name = _EXPORTS.get(name)
    if module_name is None:
        raise AttributeError(f"module 'mvreach' has no attribute {name!r}")
    module = importlib.import_module(module_name)
    value = module if module_name == f"mvreach.{name}" else getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The public names only (:data:`__all__`), not the module's own imports and helpers."""
    return sorted(__all__)


if TYPE_CHECKING:  # the names for type checkers and IDEs
    from mvreach import compare, dataset, export, metrics, sigma, sim
    from mvreach.arms.base import Arm
    from mvreach.arms.human import HumanArm
    from mvreach.arms.ik import limit_violations, solve_ik
    from mvreach.arms.planar import PlanarArm
    from mvreach.arms.robots import load_arm
    from mvreach.arms.urdf import UrdfArm
    from mvreach.core.gains import Gains, solve_gains
    from mvreach.core.heap import tune_heap
    from mvreach.core.law import FeedbackLaw
    from mvreach.core.motion import Motion
    from mvreach.core.rollout import DEFAULT_SIGMA, rollout
    from mvreach.core.weights import DEFAULT_VELOCITY_WEIGHT, default_weights
    from mvreach.planning.controller import ReachController
    from mvreach.planning.natural_duration import natural_duration
    from mvreach.planning.natural_posture import natural_posture
    from mvreach.planning.preset import Preset, load_preset
    from mvreach.planning.problem import JointLimitWarning, ReachProblem
    from mvreach.planning.reach import reach
    from mvreach.stochastic.moments import Moments, endpoint_moments, state_moments
    from mvreach.stochastic.simulate import Ensemble, simulate
    from mvreach.viewer import view
