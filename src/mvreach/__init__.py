"""mvreach: human-like arm motion from the minimum-variance kinematic feedback law.

Implements Kim, Jang & Park, "Kinematic feedback control laws for generating natural arm movements",
Bioinspir. Biomim. 9 (2014) 016002. See the README for the modeling choices.
"""

from mvreach import metrics, sigma
from mvreach.arms import Arm, HumanArm, PlanarArm, UrdfArm, limit_violations, load_arm, solve_ik
from mvreach.controller import ReachController
from mvreach.gains import Gains, solve_gains
from mvreach.law import FeedbackLaw
from mvreach.moments import Moments, endpoint_moments, state_moments
from mvreach.noise import Ensemble, simulate
from mvreach.preset import Preset, load_preset
from mvreach.rollout import DEFAULT_SIGMA, JointLimitWarning, Motion, reach
from mvreach.weights import DEFAULT_VELOCITY_WEIGHT, default_weights

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_SIGMA",
    "DEFAULT_VELOCITY_WEIGHT",
    "Arm",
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
    "UrdfArm",
    "default_weights",
    "endpoint_moments",
    "limit_violations",
    "load_arm",
    "load_preset",
    "metrics",
    "reach",
    "sigma",
    "simulate",
    "solve_ik",
    "solve_gains",
    "state_moments",
]
