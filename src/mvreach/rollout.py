"""reach(): the noise-free closed-loop motion of the law, with settling phase and exact landing.

Landing. The noise-free motion of every joint is linear in its amplitude: with the law aimed at qbar,
``q(t) - qbar = (q(0) - qbar) Phi(t)`` during the movement, and the settling phase (:mod:`mvreach.settle`)
is linear in the state at t_f. So the arm ends at ``qbar + kappa (q(0) - qbar)`` with a residual fraction
kappa that depends only on (t_f / sigma, P0, T_s). Aiming the law at ``qbar = (goal - kappa start) /
(1 - kappa)`` therefore lands exactly at ``goal`` (``aim="goal"``, the default). ``aim="paper"`` aims the
law at the goal itself, as the paper does; the arm then stops short of it, by the bias of the minimum
variance trade-off.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_positions, choice, positive_per_joint, positive_scalar
from mvreach.trajectory import Motion, sample_motion, sample_times, substeps_per_sample
from mvreach.weights import check_lag, check_lag_ratio, check_weights

__all__ = [
    "DEFAULT_SETTLE",
    "DEFAULT_SIGMA",
    "JointLimitWarning",
    "Motion",
    "reach",
    "sample_times",
    "substeps_per_sample",
]

#: Variance scale factor used when none is given [dimensionless, acts like a time constant in s].
DEFAULT_SIGMA = 0.2
#: Settling time [s] after t_f used when none is given (the paper's 0.3 s, section 4.1).
DEFAULT_SETTLE = 0.3


class JointLimitWarning(UserWarning):
    """A planned motion leaves the arm's joint limits on the way (the law itself knows no limits)."""


def reach(
    start: ArrayLike,
    goal: ArrayLike | None = None,
    duration: float | None = None,
    sigma: ArrayLike | str | None = None,
    weights: ArrayLike | None = None,
    arm: Any | None = None,
    settle: float | None = None,
    lag: ArrayLike | None = None,
    rate: float = 1000.0,
    aim: str = "goal",
    goal_hand: ArrayLike | None = None,
    goal_orientation: ArrayLike | None = None,
    preset: Any = None,
) -> Motion:
    """Noise-free closed-loop motion of the minimum-variance law (eq. 44) plus the settling phase.

    Parameters
    ----------
    start, goal : array_like, shape (n,) or (B, n)
        Start and goal joint positions [rad]. The arm starts at rest. A batch gives B motions at once.
    duration : float
        Movement time t_f [s] > 0 of the optimal law.
    sigma : float or array_like, shape (n,) or (B, n), or "auto"
        Variance scale factors sigma_i > 0 (eq. 39); default :data:`DEFAULT_SIGMA`. ``"auto"`` picks them from
        the paper's table (planar two-link arms) or 7-DOF mapping; it needs ``arm``.
    weights : array_like, shape (2n,) or (B, 2n), optional
        ``diag(D)`` of the cost (12), positions first; default :func:`mvreach.weights.default_weights`.
        With ``lag > 0`` also (3n,) / (B, 3n), accelerations last (:func:`mvreach.weights.check_weights`).
    arm : Arm, optional
        Fills ``Motion.hand`` by forward kinematics and enables ``sigma="auto"`` and ``goal_hand``. With an
        arm, start and goal must lie within its joint limits (``ValueError`` otherwise); a motion that
        leaves the limits on the way is returned unchanged with a :class:`JointLimitWarning` saying which
        joints and by how much (mvreach reports, it never clips).
    settle : float
        Settling time T_s [s] >= 0 after t_f (:mod:`mvreach.settle`); default :data:`DEFAULT_SETTLE`. With 0
        the motion ends at t_f, at the goal but generally still moving.
    lag : float or array_like, shape (n,) or (B, n)
        Time constant [s] >= 0 of a first-order lag between the law's command and the joint acceleration,
        ``d(qdd)/dt = (u - qdd) / lag``, with the signal-dependent noise on u: the minimum-variance law of that
        third-order plant (docs/lag_law.md) starts with zero acceleration and finite jerk. 0 (the default) is
        the paper's law exactly.
    rate : float
        Sampling rate [Hz] > 0.
    aim : {"goal", "paper"}
        ``"goal"`` aims the law so that the arm ends at rest exactly at ``goal``; ``"paper"`` aims it at
        ``goal`` itself, as the paper does, so the arm stops short.
    goal_hand : array_like, shape (d,), optional
        A hand-space goal [m] (d = 2 planar, 3 spatial) instead of ``goal``: the goal posture is solved by
        inverse kinematics from ``start`` within the joint limits (:func:`mvreach.arms.ik.solve_ik`); an
        unreachable target raises ``ValueError`` naming it. Needs ``arm`` and one start posture.
    goal_orientation : array_like, shape (3, 3), optional
        Hand orientation (rotation matrix) to reach with ``goal_hand``, for arms with a pose (``fk_pose``).
    preset : str, path or Preset, optional
        Parameters fitted to human reaches (:mod:`mvreach.preset`): ``"human"`` is the one shipped with the
        package, fitted on the UE-ADL recordings. It sets sigma per joint group (shoulder, elbow, the rest: from
        the arm's ``shoulder_joints`` and ``elbow_joint``, or the HumanArm layout for 7 joints), the weights,
        the lag and the settling time ``duration * f / (1 - f)`` for its settling share f. Arguments given
        explicitly (``sigma``, ``weights``, ``lag``, ``settle``) override the preset's.

    Returns
    -------
    Motion
        ``q``, ``qd``, ``qdd`` of shape (N, n), or (B, N, n) for batched input.

    Examples
    --------
    >>> import mvreach as mr
    >>> motion = mr.reach([0.0, 1.0], [0.5, 1.4], duration=0.8, sigma=0.2)
    >>> bool(abs(motion.q[-1] - [0.5, 1.4]).max() < 1e-9 and abs(motion.qd[-1]).max() == 0.0)
    True
    """
    start_array = as_positions("start", start)
    if duration is None:
        raise TypeError("duration is required: the movement time t_f [s] > 0")
    goal = _resolve_goal(arm, start_array, goal, goal_hand, goal_orientation)
    goal_array = as_positions("goal", goal, n_joints=start_array.shape[-1])
    if arm is not None:
        _check_arm_postures(arm, start_array, goal_array)
    n_joints = start_array.shape[-1]
    batched = start_array.ndim == 2 or goal_array.ndim == 2
    try:
        start_b, goal_b = np.broadcast_arrays(np.atleast_2d(start_array), np.atleast_2d(goal_array))
    except ValueError as error:
        raise ValueError(
            f"start and goal must have matching batch sizes, got shapes {start_array.shape} and {goal_array.shape}"
        ) from error
    batch = start_b.shape[0]
    t_f = positive_scalar("duration", duration)
    if preset is not None:
        sigma, weights, lag, settle = _preset_arguments(preset, arm, n_joints, t_f, sigma, weights, lag, settle)
    sigma = DEFAULT_SIGMA if sigma is None else sigma
    t_s = positive_scalar("settle", DEFAULT_SETTLE if settle is None else settle, allow_zero=True)
    rate_hz = positive_scalar("rate", rate)
    aim_mode = choice("aim", aim, ("goal", "paper"))
    if isinstance(sigma, str):
        sigma = _auto_sigma(sigma, arm, start_b, goal_b)
    sigma_b = positive_per_joint("sigma", sigma, n_joints, batch=batch)
    lag_b = check_lag(0.0 if lag is None else lag, n_joints, batch=batch)
    check_lag_ratio(lag_b, sigma_b)
    weights_b = check_weights(weights, n_joints, batch=batch, lag=lag_b)
    batch_motion = sample_motion(start_b, goal_b, t_f, t_s, rate_hz, sigma_b, weights_b, lag_b, aim_mode == "goal")
    q = batch_motion.q
    hand = None
    names = None
    if arm is not None:
        hand = _hand_path(arm, q)
        names = tuple(getattr(arm, "joint_names", ())) or None
        _warn_limit_violations(arm, q)
    motion = replace(batch_motion, hand=hand, joint_names=names)
    return motion if batched else motion.first()


def _preset_arguments(
    preset: Any, arm: Any, n_joints: int, duration: float, sigma: Any, weights: Any, lag: Any, settle: Any
) -> tuple[Any, Any, Any, Any]:
    """(sigma, weights, lag, settle) from ``preset``, keeping the ones given explicitly (not None)."""
    from mvreach.preset import Preset, load_preset

    if isinstance(preset, str | Path):
        preset = load_preset(preset)
    if not isinstance(preset, Preset):
        raise TypeError(f"preset must be a name such as 'human', a preset file path or a Preset, got {preset!r}")
    shoulder = tuple(getattr(arm, "shoulder_joints", ()) or ()) or None
    elbow = getattr(arm, "elbow_joint", None) if shoulder else None
    fitted = preset.reach_arguments(n_joints, duration, shoulder_joints=shoulder, elbow_joint=elbow)
    lag = fitted["lag"] if lag is None else lag
    if weights is None:
        weights = fitted["weights"]
        if not np.any(np.asarray(lag) > 0.0):  # a lag of 0 given over a lagged preset: no acceleration weights
            weights = weights[: 2 * n_joints]
    return fitted["sigma"] if sigma is None else sigma, weights, lag, fitted["settle"] if settle is None else settle


def _hand_path(arm: object, q: FloatArray) -> FloatArray:
    fk = getattr(arm, "fk", None)
    if fk is None or getattr(arm, "n_joints", None) != q.shape[-1]:
        raise TypeError(
            f"arm must be an Arm with fk() and n_joints = {q.shape[-1]} (PlanarArm, HumanArm, UrdfArm), "
            f"got {type(arm).__name__}"
        )
    return np.asarray(fk(q))


def _resolve_goal(
    arm: Any, start: FloatArray, goal: ArrayLike | None, goal_hand: ArrayLike | None, orientation: ArrayLike | None
) -> ArrayLike:
    """The goal posture: ``goal`` itself, or the inverse kinematics of ``goal_hand`` from ``start``."""
    if goal_hand is None:
        if orientation is not None:
            raise ValueError("goal_orientation needs goal_hand")
        if goal is None:
            raise TypeError("goal is required: joint positions, or goal_hand= (a hand position) with arm=")
        return goal
    if goal is not None:
        raise ValueError("give either goal (joint positions) or goal_hand (a hand position), not both")
    if arm is None:
        raise ValueError("goal_hand needs arm= to solve the inverse kinematics")
    if start.ndim != 1:
        raise ValueError(f"goal_hand works with one start posture of shape (n,), got start of shape {start.shape}")
    from mvreach.arms.ik import solve_ik

    return solve_ik(arm, goal_hand, start, target_orientation=orientation)


def _check_arm_postures(arm: Any, start: FloatArray, goal: FloatArray) -> None:
    from mvreach.arms.base import check_within_limits

    n_joints = getattr(arm, "n_joints", None)
    if n_joints != start.shape[-1]:
        raise ValueError(
            f"arm has {n_joints} joints but start has {start.shape[-1]}: give one position per joint of the arm"
        )
    check_within_limits(arm, "start", start)
    check_within_limits(arm, "goal", goal)


def _warn_limit_violations(arm: Any, q: FloatArray) -> None:
    from mvreach.arms.ik import limit_violations

    report = limit_violations(arm, q, tolerance=1e-9)
    if report.any:
        worst = np.max(report.overshoot.reshape(-1, q.shape[-1]), axis=0)
        details = ", ".join(f"{name} by {worst[arm.joint_names.index(name)]:.3g} rad" for name in report.joint_names)
        warnings.warn(
            f"the motion leaves the joint limits on the way: {details}. The law knows no limits; the motion is "
            "returned as planned (try a longer duration, other sigma or an intermediate goal)",
            JointLimitWarning,
            stacklevel=3,
        )


def _auto_sigma(sigma: str, arm: object | None, start: FloatArray, goal: FloatArray) -> FloatArray:
    if sigma != "auto":
        raise ValueError(f"sigma must be a positive number, an array of them, or 'auto'; got {sigma!r}")
    if arm is None:
        raise ValueError("sigma='auto' needs arm= (a PlanarArm with 2 links or a 7-DOF arm)")
    from mvreach import sigma as sigma_tables

    return sigma_tables.for_arm(arm, start, goal)
