"""The rules of a :class:`~mvreach.planning.problem.ReachProblem`: how its settling time, its goal posture and its
movement time are obtained. Each is a small frozen value that says what it is and why (its ``source``), so that
:meth:`~mvreach.planning.problem.ReachProblem.describe` can tell a reader where every number comes from.

- :class:`SettleRule`: the settling time T_s [s] after t_f, as seconds, as a share of t_f (``settle_share``) or
  as a share of the whole time T = t_f + T_s (a preset's ``settle_fraction``).
- :class:`PostureRule`: the goal posture, given, or solved by inverse kinematics from a hand goal.
- :class:`TimingRule`: the movement time t_f [s], fixed, or the shortest within velocity / acceleration / jerk
  limits: the reference motion's shape stretched in time (the default), or a search with sigma held fixed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mvreach._checks import FloatArray, choice

__all__ = ["TIMINGS", "PostureRule", "SettleRule", "TimingRule"]

#: The kinds of :class:`SettleRule`.
SETTLE_KINDS: tuple[str, ...] = ("seconds", "share_of_duration", "share_of_total_time")
#: The kinds of :class:`PostureRule`.
POSTURE_KINDS: tuple[str, ...] = ("given", "inverse_kinematics", "natural")


@dataclass(frozen=True)
class SettleRule:
    """The settling time T_s [s] after the movement time t_f, for any t_f.

    Attributes
    ----------
    kind : {"seconds", "share_of_duration", "share_of_total_time"}
        ``"seconds"``: T_s = ``value`` [s], whatever t_f. ``"share_of_duration"``: T_s = ``value`` x t_f (the
        ``settle_share``, e.g. the paper's 0.3 / 0.8 where t_f is searched). ``"share_of_total_time"``: T_s is
        the share ``value`` = f in [0, 1) of the whole time T = t_f + T_s, so T_s = t_f f / (1 - f) (a preset's
        ``settle_fraction``).
    value : float
        Seconds [s] >= 0, or the share (dimensionless) >= 0 (< 1 for a share of T).
    source : str
        Where the rule comes from, for :meth:`~mvreach.planning.problem.ReachProblem.describe` (e.g.
        ``"given"``, ``"default"``, ``"preset"``); not compared by ``==``.

    Examples
    --------
    >>> rule = SettleRule("share_of_total_time", 0.25)
    >>> round(rule.settle(0.9), 12), round(rule.settle_share, 12)
    (0.3, 0.333333333333)
    """

    kind: str
    value: float
    source: str = field(default="given", compare=False)

    def __post_init__(self) -> None:
        choice("kind", self.kind, SETTLE_KINDS)
        value = float(self.value)
        high = 1.0 if self.kind == "share_of_total_time" else math.inf
        if not 0.0 <= value < high:
            unit = "s" if self.kind == "seconds" else "(a share)"
            raise ValueError(
                f"value of a {self.kind!r} settle rule must be in [0, {high:g}) {unit}, got {self.value!r}"
            )
        object.__setattr__(self, "value", value)

    @property
    def settle_share(self) -> float:
        """T_s per second of t_f (dimensionless): 0 for a rule in seconds, f / (1 - f) for a share f of T."""
        if self.kind == "seconds":
            return 0.0
        if self.kind == "share_of_duration":
            return self.value
        return self.value / (1.0 - self.value)

    @property
    def seconds(self) -> float:
        """The part of T_s [s] that does not scale with t_f: ``value`` for a rule in seconds, else 0."""
        return self.value if self.kind == "seconds" else 0.0

    def settle(self, duration: float) -> float:
        """The settling time T_s [s] after a movement time ``duration`` = t_f [s]."""
        if self.kind == "seconds":
            return self.value
        return self.settle_share * duration

    def describe(self) -> str:
        """One line, e.g. ``"T_s = 0.375 x t_f (the paper's 0.3 s after 0.8 s, as t_f is not given)"``."""
        if self.kind == "seconds":
            text = f"T_s = {self.value:g} s"
        elif self.kind == "share_of_duration":
            text = f"T_s = {self.value:.6g} x t_f"
        else:
            text = f"T_s = {self.value:.6g} x the whole time T = t_f + T_s, so {self.settle_share:.6g} x t_f"
        return f"{text} ({self.source})"


@dataclass(frozen=True)
class PostureRule:
    """How the goal posture of a problem was obtained.

    Attributes
    ----------
    kind : {"given", "inverse_kinematics", "natural"}
        ``"given"``: the ``goal`` joint positions as given. ``"inverse_kinematics"``: solved from ``start``
        within the arm's joint limits to reach ``goal_hand``, the nearest solution the descent finds
        (:func:`mvreach.arms.ik.solve_ik`; ``reach(posture="nearest")``). ``"natural"``: the human posture model's
        posture for ``goal_hand`` (:func:`mvreach.natural_posture`; ``reach(posture="human")``).
    goal_hand : ndarray, shape (d,), or None
        The hand goal [m] (d = 2 planar, 3 spatial) of an ``"inverse_kinematics"`` or ``"natural"`` rule.
    goal_orientation : ndarray, shape (3, 3), or None
        The hand orientation (rotation matrix) solved for with ``goal_hand``, if any.
    source : str
        Where a ``"natural"`` rule's model comes from (e.g. ``"the preset's"``), for :meth:`describe`; not
        compared by ``==``.
    """

    kind: str = "given"
    goal_hand: FloatArray | None = None
    goal_orientation: FloatArray | None = None
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        choice("kind", self.kind, POSTURE_KINDS)
        if (self.kind != "given") != (self.goal_hand is not None):
            raise ValueError(
                "goal_hand is given with, and only with, an 'inverse_kinematics' or 'natural' posture rule"
            )
        for name in ("goal_hand", "goal_orientation"):
            value = getattr(self, name)
            if value is not None:
                frozen = np.array(value, dtype=np.float64)
                frozen.setflags(write=False)
                object.__setattr__(self, name, frozen)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PostureRule):
            return NotImplemented
        return self.kind == other.kind and all(
            _same_array(getattr(self, name), getattr(other, name)) for name in ("goal_hand", "goal_orientation")
        )

    __hash__ = None  # type: ignore[assignment]  # holds arrays

    def describe(self) -> str:
        """One line saying how the goal posture was obtained."""
        if self.kind == "given":
            return "goal posture as given"
        if self.kind == "natural":
            text = (
                f"goal posture by the human posture model{self.source} for the hand goal {_numbers(self.goal_hand)} m"
            )
        else:
            text = f"goal posture by inverse kinematics from start to the hand goal {_numbers(self.goal_hand)} m"
        return text + (" with the given hand orientation" if self.goal_orientation is not None else "")


#: The timings of ``reach(duration=None)`` under limits (:class:`TimingRule`).
TIMINGS: tuple[str, ...] = ("shape", "fixed-sigma")


@dataclass(frozen=True)
class TimingRule:
    """The movement time t_f [s]: fixed, or the shortest within the limits.

    Attributes
    ----------
    duration : float or None
        The fixed t_f [s] > 0, or None for the shortest motion that respects every limit: by ``method``.
    lower, upper : float or None
        The interval [s] the fixed-sigma search for the shortest t_f walks (``method="fixed-sigma"``):
        ``lower`` is the kinematic bound :func:`mvreach.planning.limits.duration_lower_bound` and ``upper`` the
        larger of :data:`~mvreach.planning.limits.MAX_DURATION_OVER_SIGMA` x the largest sigma and 2 x
        ``lower`` (the motions planned never last longer). Both None without that search. With a fixed duration
        the search runs only when that duration breaks a limit, to name the shortest one in the error.
        ``lower`` can be ``inf`` (limits as small as 5e-324): such a search is refused when it would run.
    source : str
        Where a fixed t_f comes from: ``"given"``, or ``"natural"`` (a preset's natural duration for this
        movement, :class:`~mvreach.planning.natural_duration.DurationModel`); not compared by ``==``.
    method : {"shape", "fixed-sigma"}
        How the shortest motion within limits is found. ``"shape"`` (the default): the motion at
        ``shape_duration`` with the arguments as given, stretched in time by the smallest k that meets every
        limit (:mod:`mvreach.planning.time_scaling`; sigma, lag, t_f and the settling time scale by k).
        ``"fixed-sigma"``: sigma, lag and weights as given, t_f searched in [lower, upper]
        (:func:`mvreach.planning.limits.shortest_duration`).
    shape_duration : float or None
        The reference movement time [s] whose shape ``method="shape"`` keeps, when t_f is not fixed.
    """

    duration: float | None = None
    lower: float | None = None
    upper: float | None = None
    source: str = field(default="given", compare=False)
    method: str = "shape"
    shape_duration: float | None = None

    def __post_init__(self) -> None:
        choice("method", self.method, TIMINGS)
        if self.duration is None and self.upper is None and self.shape_duration is None:
            raise ValueError("a timing rule needs a duration, a search interval (lower, upper) or a shape_duration")
        if (self.lower is None) != (self.upper is None):
            raise ValueError("lower and upper of a timing rule are given together or not at all")
        if self.duration is None and (self.method == "shape") != (self.shape_duration is not None):
            raise ValueError(
                "a timing rule without a duration has a shape_duration with, and only with, method 'shape'"
            )

    @property
    def searched(self) -> bool:
        """True when t_f is the shortest within the limits (no fixed duration)."""
        return self.duration is None

    def describe(self) -> str:
        """One line saying how t_f is obtained."""
        interval = "" if self.lower is None else f"searched in [{self.lower:.4g}, {self.upper:.4g}] s"
        if self.duration is None:
            if self.method == "shape":
                return (
                    f"t_f = k x {self.shape_duration:g} s: the motion at t_f = {self.shape_duration:g} s stretched in "
                    "time by the smallest k that meets every limit (sigma, lag and settling scaled by k)"
                )
            return f"t_f = the shortest within the limits with sigma held fixed, {interval}"
        natural = ", the preset's natural duration for this movement" if self.source == "natural" else ""
        text = f"t_f = {self.duration:g} s (fixed{natural})"
        if self.lower is not None:
            text += f", checked against the limits (a break names the shortest t_f, {interval})"
        return text


def _same_array(a: FloatArray | None, b: FloatArray | None) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and np.array_equal(a, b))


def _numbers(values: FloatArray | None) -> str:
    """``[0.3, 0.4]``: an array's values with 4 significant digits."""
    return np.array2string(np.asarray(values), precision=4, separator=", ", threshold=12, floatmode="maxprec")
