"""What the node plans with, without ROS: a planner (start, goal -> Motion), goals matched by joint name.

:class:`ReachPlanner` plans as :func:`mvreach.reach` does, with fixed keyword arguments; ``mvreach ros serve``
gives the node a planner built from the options of ``mvreach plan`` instead (the same parsing and defaults).
Every check here raises ``ValueError`` naming what is wrong; the node logs that line and publishes nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray
from mvreach.arms.protocols import Arm
from mvreach.planning.controller import ReachController
from mvreach.planning.problem import ReachProblem

__all__ = ["Planner", "ReachPlanner", "goal_by_name", "joints_by_name", "stream_controller"]

#: A planner: ``plan(start, goal, goal_hand)`` -> :class:`mvreach.Motion` from rest at ``start`` (n,) [rad] to
#: ``goal`` (n,) [rad] or to the hand point ``goal_hand`` (2,) or (3,) [m] (the other one None).
Planner = Callable[[FloatArray, FloatArray | None, FloatArray | None], Any]


@dataclass(frozen=True)
class ReachPlanner:
    """``planner(start, goal, goal_hand)``: :func:`mvreach.reach` with the keyword arguments ``options``.

    Parameters
    ----------
    arm : Arm, optional
        The arm (joint limits, ``sigma="auto"``, ``goal_hand``).
    options : mapping of str to object
        Keyword arguments of :func:`mvreach.reach` other than ``start``, ``goal``, ``goal_hand`` and ``arm``,
        e.g. ``{"duration": 1.0, "rate": 100.0}``.

    Examples
    --------
    >>> import numpy as np
    >>> planner = ReachPlanner(options={"duration": 0.8, "sigma": 0.2, "rate": 100.0})
    >>> planner(np.array([0.0, 1.5]), np.array([0.4, 1.0]), None).q.shape
    (111, 2)
    """

    arm: Arm | None = None
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        taken = sorted({"start", "goal", "goal_hand", "arm"} & set(self.options))
        if taken:
            raise ValueError(f"options must not hold {', '.join(taken)}: the node gives them")

    @property
    def aim(self) -> str:
        """The aim of the motions, ``options["aim"]`` (default ``"goal"``): the streamed law's too."""
        return str(self.options.get("aim", "goal"))

    def __call__(self, start: FloatArray, goal: FloatArray | None, goal_hand: FloatArray | None) -> Any:
        problem = ReachProblem.resolve(start, goal, goal_hand=goal_hand, arm=self.arm, **self.options)
        return problem.sample()


def joints_by_name(names: Sequence[str], values: ArrayLike, joint_names: Sequence[str], what: str) -> FloatArray:
    """``values`` of the joints ``names`` reordered to ``joint_names`` (n,); other joints are ignored.

    Raises ``ValueError`` naming ``what`` (e.g. ``"joint_states"``) for a missing joint, a repeated one, a
    length mismatch or a value that is not finite.

    Examples
    --------
    >>> joints_by_name(["b", "x", "a"], [2.0, 9.0, 1.0], ["a", "b"], "joint_states")
    array([1., 2.])
    """
    numbers = np.asarray(values, dtype=np.float64)
    if numbers.shape != (len(names),):
        raise ValueError(f"{what}: {len(names)} names but {numbers.size} positions")
    index: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in index:
            raise ValueError(f"{what}: joint {name!r} appears twice")
        index[name] = i
    missing = [name for name in joint_names if name not in index]
    if missing:
        raise ValueError(f"{what}: no position for joint(s) {', '.join(missing)} (got {', '.join(names) or 'none'})")
    chosen = numbers[[index[name] for name in joint_names]]
    if not np.all(np.isfinite(chosen)):
        bad = [name for name, value in zip(joint_names, chosen, strict=True) if not np.isfinite(value)]
        raise ValueError(f"{what}: joint(s) {', '.join(bad)} not finite")
    return chosen


def goal_by_name(names: Sequence[str], values: ArrayLike, joint_names: Sequence[str]) -> FloatArray:
    """A goal posture (n,) [rad] from a goal message's names and positions: every joint of the arm, and only those.

    Unlike :func:`joints_by_name` (joint states carry other joints too), a name the arm does not have is refused.

    Examples
    --------
    >>> goal_by_name(["b", "a"], [2.0, 1.0], ["a", "b"])
    array([1., 2.])
    >>> goal_by_name(["a", "c"], [1.0, 2.0], ["a", "b"])
    Traceback (most recent call last):
    ...
    ValueError: goal: unknown joint(s) c (the arm's joints: a, b)
    """
    unknown = [name for name in names if name not in joint_names]
    if unknown:
        raise ValueError(f"goal: unknown joint(s) {', '.join(unknown)} (the arm's joints: {', '.join(joint_names)})")
    return joints_by_name(names, values, joint_names, "goal")


def stream_controller(plan: Any, start: FloatArray, goal: FloatArray | None, aim: str = "goal") -> ReachController:
    """The :class:`~mvreach.ReachController` of a planned motion: its law, settling and hold, closed loop.

    Parameters
    ----------
    plan : Motion
        The motion the planner returned for ``start`` and ``goal`` (its resolved duration, sigma, weights,
        settling time and lag: with limits those of the stretched motion, so no limit rule runs twice).
    start : ndarray, shape (n,)
        Start posture [rad].
    goal : ndarray, shape (n,) or None
        Goal posture [rad]; None (a hand goal): the plan's final posture, the posture the planner solved.
    aim : {"goal", "paper"}
        As in :func:`mvreach.reach`.

    Returns
    -------
    ReachController
        Called once in each phase already (so compiled), and reset.
    """
    target = np.array(plan.q[-1], dtype=np.float64) if goal is None else goal
    controller = ReachController(
        start, target, plan.duration, sigma=plan.sigma, weights=plan.weights, settle=plan.settle, aim=aim,
        lag=plan.lag,
    )  # fmt: skip
    # every phase once (compiled on a first call where numba's cache is cold: up to a second, which must not
    # fall inside the motion), then forget the settling reference that latched
    rest = np.zeros_like(start)
    for t in (0.0, plan.duration, plan.duration + plan.settle):
        controller.step(t, start.copy(), rest.copy())
    controller.reset()
    return controller
