"""Figs. 6 and 8: two-link reaches between the workspace targets, three ways side by side.

Variants:

- ``"auto"``: sigma from the paper's table (``sigma="auto"``), landing exactly at the goal (``aim="goal"``);
- ``"paper"``: the same sigma, the law aimed at the goal itself as in the paper (``aim="paper"``);
- ``"shared"``: one sigma for both joints, :data:`SHARED_SIGMA`, landing at the goal.

Metrics are taken over the whole sampled motion, movement and settling phase; the time-to-peak ratio is
the time of peak hand speed divided by the movement time t_f (the paper's J_vel compares t_peak with t_f/2).
"""

from __future__ import annotations

from dataclasses import dataclass

from mvreach.core.motion import Motion
from mvreach.core.rollout import DEFAULT_RATE, DEFAULT_SIGMA
from mvreach.evaluation.paper_layout import DURATION, MOVEMENTS, SETTLE, TARGETS, movement_postures, planar_arm
from mvreach.metrics import PathMetrics, path_metrics
from mvreach.planning.reach import reach

VARIANTS = ("auto", "paper", "shared")
SHARED_SIGMA = DEFAULT_SIGMA


@dataclass(frozen=True)
class PlanarReach:
    """One movement under one variant."""

    name: str
    variant: str
    motion: Motion
    metrics: PathMetrics


def planar_reach(
    start: str, goal: str, variant: str, rate: float = DEFAULT_RATE, targets: dict[str, tuple[float, float]] = TARGETS
) -> PlanarReach:
    """The movement from target ``start`` to ``goal`` of ``targets`` under ``variant`` (module docstring)."""
    arm = planar_arm()
    q_start, q_goal = movement_postures(arm, start, goal, targets)
    sigma: object = SHARED_SIGMA if variant == "shared" else "auto"
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    motion = reach(
        q_start,
        q_goal,
        DURATION,
        sigma=sigma,  # type: ignore[arg-type]
        arm=arm,
        settle=SETTLE,
        rate=rate,
        aim="paper" if variant == "paper" else "goal",
    )
    assert motion.hand is not None
    return PlanarReach(f"{start}->{goal}", variant, motion, path_metrics(motion.t, motion.hand, DURATION))


def five_movements(
    rate: float = DEFAULT_RATE, targets: dict[str, tuple[float, float]] = TARGETS, variants: tuple[str, ...] = VARIANTS
) -> list[PlanarReach]:
    """Every movement of the paper's section 4.1 under every variant."""
    return [planar_reach(start, goal, variant, rate, targets) for start, goal in MOVEMENTS for variant in variants]
