"""A natural duration: how long a human takes for a reach, from what a user has (the arm, the start, the goal).

:class:`DurationModel` is a power law in the hand distance D [m] (start hand to target hand) and the arm length
L [m] (the straight arm's reach, shoulder to fingertip),

    T = exp(c0) * D**c_D * L**c_L,

fitted by least squares on log T (:func:`mvreach.human.duration_fit.fit_duration_model`). T is the *whole* time
[s] of a recorded reach (onset to offset, :attr:`mvreach.human.recordings.Trial.recorded_time`): the time the
models run over, movement plus settling. A preset splits it with its settling share f,
``t_f, T_s = preset.split(T)`` (``t_f = (1 - f) T``; :meth:`mvreach.planning.preset.Preset.split`).

D and L are clipped to the ranges seen in the fit, so an arm or a reach unlike the fitted ones gets the duration
of the nearest fitted one instead of an extrapolation. An arm without a known reach (no ``reach`` attribute:
:class:`~mvreach.arms.protocols.BoundedReachArm`) is given the fit's median arm length, and a reach without an
arm (joint space only) the fit's median hand distance too.

What it gets wrong (UE-ADL development set, 8 participants, 160 trials, participant-fold cross-validation: see
:mod:`mvreach.evaluation.duration_cv`): people differ in speed far more than reaches do. The hand distance
alone barely beats a constant duration; the arm length carries most of the gain (the taller participants of the
set reached more slowly), an effect learnt from 8 people, with an exponent (about 2) larger than the dynamic
similarity of pendulums (0.5) would give.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_vector, real_scalar
from mvreach.arms.protocols import Arm, BoundedReachArm
from mvreach.planning.fitted_model import model_from_dict

__all__ = ["DURATION_FORMAT", "DurationModel", "arm_length", "hand_distance", "natural_duration"]

#: Value of the ``form`` field of a duration model's dict.
DURATION_FORMAT = "power_law_distance_arm_length"
_RANGE_FIELDS = ("distance_range", "arm_length_range")


def _positive(name: str, value: object) -> float:
    number = real_scalar(name, value)
    if not number > 0.0:
        raise ValueError(f"{name} must be a number > 0, got {value!r}")
    return number


def _range(name: str, value: object) -> tuple[float, float]:
    if isinstance(value, str | bytes) or not isinstance(value, list | tuple | np.ndarray) or len(value) != 2:
        raise TypeError(f"{name} must be a pair (low, high) [m], got {value!r}")
    low, high = (_positive(f"{name}[{k}]", v) for k, v in enumerate(value))
    if low > high:
        raise ValueError(f"{name} must have low <= high, got {value!r}")
    return low, high


@dataclass(frozen=True)
class DurationModel:
    """``T = exp(intercept) * D**distance_exponent * L**arm_length_exponent`` (see the module docstring).

    Attributes
    ----------
    intercept : float
        c0, the log of the whole time [log s] of a reach of D = 1 m on an arm of L = 1 m (before clipping).
    distance_exponent : float
        c_D, the exponent of the hand distance D [m].
    arm_length_exponent : float
        c_L, the exponent of the arm length L [m].
    distance_range : tuple of float
        (low, high) [m]: D is clipped to it (the fit's range).
    arm_length_range : tuple of float
        (low, high) [m]: L is clipped to it (the fit's range).
    reference_distance : float
        D [m] used when there is no arm (the fit's median).
    reference_arm_length : float
        L [m] used when the arm's reach is unknown (the fit's median).
    provenance : dict
        Where the values come from (not compared by ``==``).
    """

    intercept: float
    distance_exponent: float
    arm_length_exponent: float
    distance_range: tuple[float, float]
    arm_length_range: tuple[float, float]
    reference_distance: float
    reference_arm_length: float
    provenance: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        for name in ("intercept", "distance_exponent", "arm_length_exponent"):
            object.__setattr__(self, name, real_scalar(name, getattr(self, name)))
        for name in _RANGE_FIELDS:
            object.__setattr__(self, name, _range(name, getattr(self, name)))
        for name in ("reference_distance", "reference_arm_length"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        if not isinstance(self.provenance, Mapping):
            raise TypeError(f"provenance must be a dict, got {type(self.provenance).__name__}")
        object.__setattr__(self, "provenance", dict(self.provenance))

    def total_time(self, distance: float, length: float) -> float:
        """The whole time T [s] of a reach of hand distance ``distance`` [m] on an arm of length ``length`` [m]
        (each clipped to the fit's range)."""
        d, arm = real_scalar("distance", distance), real_scalar("length", length)
        if d < 0.0 or arm < 0.0:
            raise ValueError(f"distance and length must be >= 0 [m], got {distance!r} and {length!r}")
        return self._time(float(d), float(arm))

    def _time(self, distance: float, length: float) -> float:
        """:meth:`total_time` of checked floats D, L >= 0 [m]."""
        (d_low, d_high), (arm_low, arm_high) = self.distance_range, self.arm_length_range
        d, arm = min(max(distance, d_low), d_high), min(max(length, arm_low), arm_high)  # np.clip, for floats
        return math.exp(
            self.intercept + self.distance_exponent * math.log(d) + self.arm_length_exponent * math.log(arm)
        )

    def as_dict(self) -> dict[str, Any]:
        """A plain dict for JSON (the ``"duration"`` entry of a preset file; :meth:`from_dict` reads it back)."""
        return {
            "form": DURATION_FORMAT,
            "intercept": self.intercept,
            "distance_exponent": self.distance_exponent,
            "arm_length_exponent": self.arm_length_exponent,
            "distance_range": list(self.distance_range),
            "arm_length_range": list(self.arm_length_range),
            "reference_distance": self.reference_distance,
            "reference_arm_length": self.reference_arm_length,
            "provenance": dict(self.provenance),
        }

    @classmethod
    def from_dict(cls, data: object, source: str = "duration") -> DurationModel:
        """The model of an :meth:`as_dict` dict; ``ValueError`` naming ``source`` and the field if malformed."""
        required = ("intercept", "distance_exponent", "arm_length_exponent", *_RANGE_FIELDS,
                    "reference_distance", "reference_arm_length")  # fmt: skip
        return model_from_dict(cls, data, source, "duration model", DURATION_FORMAT, required)


def arm_length(arm: Arm) -> float | None:
    """The arm's length L [m]: its ``reach`` (a :class:`~mvreach.arms.protocols.BoundedReachArm`), else None."""
    return float(arm.reach) if isinstance(arm, BoundedReachArm) else None


def hand_distance(arm: Arm, start: ArrayLike, goal: ArrayLike | None, hand_target: ArrayLike | None = None) -> float:
    """Distance D [m] from the hand at ``start`` to ``hand_target`` (if given) or to the hand at ``goal``."""
    n = arm.n_joints
    begin = as_vector("start", start, n)
    if hand_target is not None:
        return _checked_hand_distance(arm, begin, None, as_vector("hand_target", hand_target, arm.hand_dim))
    if goal is None:
        raise ValueError("goal and hand_target are both None: give the goal posture or the hand target")
    return _checked_hand_distance(arm, begin, as_vector("goal", goal, n), None)


def _checked_hand_distance(
    arm: Arm, start: FloatArray, goal: FloatArray | None, hand_target: FloatArray | None
) -> float:
    """:func:`hand_distance` of checked float64 vectors: ``start`` (n,), and ``hand_target`` (hand_dim,) or else
    ``goal`` (n,)."""
    if hand_target is None:  # both hands in one forward-kinematics call, unchecked where the arm has one
        # np.array of the two vectors, not np.stack (5 us of a 20 us call)
        begin, end = np.asarray(getattr(arm, "fk_unchecked", arm.fk)(np.array([start, goal])), float)
    else:
        begin, end = np.asarray(arm.fk(start), dtype=float), hand_target
    difference = end - begin
    # np.linalg.norm's own sum and root (the fitted duration models used this rounding; not math.dist), 3 us less
    return math.sqrt(float(difference.dot(difference)))


def natural_duration(
    model: DurationModel,
    arm: Arm | None,
    start: ArrayLike,
    goal: ArrayLike | None,
    hand_target: ArrayLike | None = None,
) -> float:
    """The natural whole time T [s] of a reach: movement plus settling, ``t_f, T_s = preset.split(T)``.

    Parameters
    ----------
    model : DurationModel
        The fitted model (a preset's ``duration``).
    arm : Arm or None
        The arm (its forward kinematics gives D, its ``reach`` L); None: the model's reference D and L.
    start : array_like, shape (n,)
        Start posture [rad].
    goal : array_like, shape (n,), or None
        Goal posture [rad]; may be None when ``hand_target`` is given.
    hand_target : array_like, shape (hand_dim,), optional
        Hand target [m] in the arm's base frame; D is measured to it instead of to the hand at ``goal``.

    Returns
    -------
    float
        T [s] > 0, the whole time (the recorded time of a human reach): not the movement time t_f.
    """
    if not isinstance(model, DurationModel):
        raise TypeError(f"model must be a DurationModel, got {type(model).__name__}")
    return _total_time(model, arm, None if arm is None else hand_distance(arm, start, goal, hand_target))


def checked_natural_duration(
    model: DurationModel, arm: Arm | None, start: FloatArray, goal: FloatArray, hand_target: FloatArray | None
) -> float:
    """:func:`natural_duration` of postures the resolver checked against the arm (float64 (n,) each; the checked
    ``hand_target`` (hand_dim,) or None), without checking them again: the same number."""
    distance = None if arm is None else _checked_hand_distance(arm, start, goal, hand_target)
    return _total_time(model, arm, distance)


def _total_time(model: DurationModel, arm: Arm | None, distance: float | None) -> float:
    """T [s] of the hand distance D [m] >= 0 on the arm's length L (the model's reference L for an arm without a
    reach); the model's reference D and L without an arm (``distance`` None)."""
    if arm is None or distance is None:
        return model.total_time(model.reference_distance, model.reference_arm_length)
    length = arm_length(arm)
    return model._time(distance, model.reference_arm_length if length is None else length)
