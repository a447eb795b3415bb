"""The random parameters of a shard's motions, drawn from the shard's own seed.

Shard k draws from ``np.random.SeedSequence(spec.seed).spawn(spec.n_shards)[k]`` only, so what it holds depends
on the spec alone, not on the workers nor on the order shards finish in.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.ik import solve_ik
from mvreach.arms.protocols import Arm
from mvreach.dataset.spec_types import IK_DRAWS, DatasetSpec, SpecError
from mvreach.planning.natural_posture import PostureModel, natural_posture
from mvreach.planning.resolve import posture_model, resolve_preset

__all__ = ["draw_hand_goal", "draw_motions", "draw_parameters", "hand_goal_model"]


def hand_goal_model(spec: DatasetSpec, arm: Arm) -> PostureModel | None:
    """The posture model of the spec's hand-box goals (``goal.posture``, by reach's rule
    :func:`mvreach.planning.resolve.posture_model`), or None for the nearest inverse kinematics."""
    return posture_model(spec.posture, resolve_preset(spec.preset), arm)[0]


def draw_hand_goal(
    arm: Arm,
    spec: DatasetSpec,
    start: FloatArray,
    rng: np.random.Generator,
    draws: int = IK_DRAWS,
    model: PostureModel | None = None,
) -> FloatArray:
    """Goal posture [rad] for a hand target [m] drawn from the spec's hand box: the posture ``model``'s
    (:func:`hand_goal_model`), or without one the inverse kinematics from ``start``.

    Up to ``draws`` targets are drawn; ``SpecError`` naming ``goal.hand_low`` / ``goal.hand_high`` if none is
    reachable within the joint limits.
    """
    assert spec.hand_low is not None and spec.hand_high is not None
    target = spec.hand_low
    for _ in range(draws):
        target = rng.uniform(spec.hand_low, spec.hand_high)
        try:
            if model is not None:
                return natural_posture(arm, start, target, model=model)
            return solve_ik(arm, target, start, restarts=3)
        except ValueError:
            continue
    raise SpecError(
        f"goal.hand_low / goal.hand_high: hand target {np.round(target, 4).tolist()} m is unreachable by the arm "
        "within its joint limits; shrink the hand box to the workspace"
    )


def draw_parameters(spec: DatasetSpec, arm: Arm, k: int) -> dict[str, Any]:
    """Start, goal, duration and sigma of every motion of shard ``k``, from the shard's own seed, plus the
    generator (its later draws are the shard's noise). The duration is None (nothing drawn) when the spec plans
    its motions within limits without a duration."""
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed).spawn(spec.n_shards)[k])
    return draw_motions(spec, arm, rng, spec.shard_count(k))


def draw_motions(spec: DatasetSpec, arm: Arm, rng: np.random.Generator, size: int) -> dict[str, Any]:
    """The parameters of ``size`` motions drawn from ``rng`` (:func:`draw_parameters`, whose shard generator it
    is; the spec's probes draw from a generator of their own)."""
    n = int(arm.n_joints)
    start = rng.uniform(spec.start_low, spec.start_high, size=(size, n))
    if spec.goal_low is not None and spec.goal_high is not None:
        goal = rng.uniform(spec.goal_low, spec.goal_high, size=(size, n))
    else:
        model = hand_goal_model(spec, arm)
        goal = np.stack([draw_hand_goal(arm, spec, start[i], rng, model=model) for i in range(size)])
    duration = None if spec.durations is None else spec.durations.draw(rng, size)  # None: within the limits
    sigma: Any = spec.sigma
    if isinstance(spec.sigma, tuple):
        sigma = rng.uniform(spec.sigma[0], spec.sigma[1], size=(size, n))
    elif isinstance(spec.sigma, np.ndarray | float):
        sigma = np.broadcast_to(spec.sigma, (size, n)).copy()
    return {"start": start, "goal": goal, "duration": duration, "sigma": sigma, "rng": rng}
