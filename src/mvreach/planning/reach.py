"""reach(): the planning layer over :func:`mvreach.core.rollout.rollout`.

It adds what needs an arm or a search: hand goals solved by inverse kinematics (``goal_hand``), joint-limit
checks and warnings, ``sigma="auto"`` (:mod:`mvreach.sigma`), presets fitted to people
(:mod:`mvreach.planning.preset`), and velocity / acceleration / jerk limits with the shortest duration that
respects them (:mod:`mvreach.planning.limits`). ``reach`` is resolve + sample: the rules that turn its
arguments into a :class:`~mvreach.planning.problem.ReachProblem` live in :mod:`mvreach.planning.resolve`, the
sampling in :meth:`~mvreach.planning.problem.ReachProblem.sample`. Landing is explained in
:mod:`mvreach.core.rollout`.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any, ParamSpec, cast

from mvreach.core.motion import Motion
from mvreach.core.rollout import DEFAULT_SETTLE, DEFAULT_SIGMA
from mvreach.planning.limits import MAX_SEARCHED_DURATION
from mvreach.planning.problem import JointLimitWarning, ReachProblem

__all__ = ["DEFAULT_SETTLE", "DEFAULT_SIGMA", "MAX_SEARCHED_DURATION", "JointLimitWarning", "ReachProblem", "reach"]


_Arguments = ParamSpec("_Arguments")


def _parameters_of(
    resolver: Callable[_Arguments, ReachProblem],
) -> Callable[[Callable[..., Motion]], Callable[_Arguments, Motion]]:
    """Give the decorated function the parameters of ``resolver``, for type checkers and ``inspect.signature``
    (help, the docs): reach's parameters are written once, in :meth:`ReachProblem.resolve`."""

    def adopt(function: Callable[..., Motion]) -> Callable[_Arguments, Motion]:
        function.__signature__ = inspect.signature(resolver).replace(return_annotation="Motion")  # type: ignore[attr-defined]
        return cast(Callable[_Arguments, Motion], function)

    return adopt


@_parameters_of(ReachProblem.resolve)
def reach(*arguments: Any, **keywords: Any) -> Motion:
    """Noise-free closed-loop motion of the minimum-variance law (eq. 44) plus the settling phase.

    Parameters
    ----------
    start, goal : array_like, shape (n,) or (B, n)
        Start and goal joint positions [rad]. The arm starts at rest. A batch gives B motions at once.
    duration : float or None
        Movement time t_f [s] > 0 of the optimal law. None with a preset that has a natural duration (``"human"``)
        and no limit given: the preset's natural duration for this movement (a power law in the hand distance
        and the arm length fitted on the UE-ADL development set, :mod:`mvreach.planning.natural_duration`; the
        arm's own limits check it as a given duration). None with limits: the shortest motion of one shape that
        respects every limit, always found, exactly tight (``timing``, :mod:`mvreach.planning.time_scaling`).
    sigma : float or array_like, shape (n,) or (B, n), or "auto"
        Variance scale factors sigma_i > 0 (eq. 39); default :data:`DEFAULT_SIGMA`. ``"auto"`` picks them from
        the paper's table (planar two-link arms) or 7-DOF mapping; it needs ``arm``.
    weights : array_like, shape (2n,) or (B, 2n), optional
        ``diag(D)`` of the cost (12), positions first; default :func:`mvreach.core.weights.default_weights`.
        With ``lag > 0`` also (3n,) / (B, 3n), accelerations last (:func:`mvreach.core.weights.check_weights`).
    arm : Arm, optional
        Fills ``Motion.hand`` by forward kinematics and enables ``sigma="auto"`` and ``goal_hand``. With an
        arm, start and goal must lie within its joint limits (``ValueError`` otherwise); a motion that
        leaves the limits on the way is returned unchanged with a :class:`JointLimitWarning` saying which
        joints and by how much (mvreach reports, it never clips).
    settle : float
        Settling time T_s [s] after t_f (:mod:`mvreach.core.settle`); default :data:`DEFAULT_SETTLE`. With 0
        the motion ends at t_f, at the goal but generally still moving; a nonzero T_s must be at least
        :data:`mvreach._checks.MIN_SETTLE_RATIO` (1e-6) x t_f (``ValueError`` below: see there why).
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
        A hand-space goal [m] (d = 2 planar, 3 spatial) instead of ``goal``: the goal posture is found within the
        joint limits by the rule ``posture``; an unreachable target raises ``ValueError`` naming it. Needs
        ``arm`` and one start posture.
    goal_orientation : array_like, shape (3, 3), optional
        Hand orientation (rotation matrix) to reach with ``goal_hand``, for arms with a pose (``fk_pose``).
    preset : str, path or Preset, optional
        Parameters fitted to human reaches (:mod:`mvreach.planning.preset`): ``"human"`` is the one shipped with the
        package, fitted on the UE-ADL recordings. It sets sigma per joint group (shoulder, elbow, the rest: from
        the arm's ``shoulder_joints`` and ``elbow_joint``, or the HumanArm layout for 7 joints), the weights,
        the lag and the settling time ``duration * f / (1 - f)`` for its settling share f. Arguments given
        explicitly (``sigma``, ``weights``, ``lag``, ``settle``) override the preset's.
    max_velocity, max_acceleration, max_jerk : float or array_like, shape (n,), optional
        Limits [rad/s, rad/s^2, rad/s^3] > 0 (``inf`` for none) on the continuous motion, between its samples
        and in the settling phase too, whatever the rate (:func:`mvreach.planning.limits.continuous_peaks`).
        With ``arm``, a limit not given defaults to the arm's own (``arm.max_velocity`` etc., e.g. the URDF's
        ``<limit velocity=...>``). A ``duration`` whose motion breaks a limit raises ``ValueError`` naming the
        joint, the limit, the value reached and the shortest motion of the same shape, with the arguments that
        plan it (``duration=None, shape_duration=<that duration>, settle=<its settling time>``).
        ``max_jerk`` needs ``lag > 0``: the paper's law steps its acceleration at t = 0. With
        ``duration=None`` and no ``settle`` given, the settling time keeps the paper's proportion 0.3 / 0.8 of t_f
        (a ``settle`` given is the shape's, at ``shape_duration``, and scales with the motion).
    dtype : {"float64", "float32"}
        Precision of the sampled q, qd, qdd, qddd (computed in float64 either way); float32 halves the memory
        of large batches.
    posture : {"human", "nearest"}, optional
        The goal posture of ``goal_hand``. ``"human"``: the human posture model (:func:`mvreach.natural_posture`,
        the preset's, else the shipped human preset's), for a :class:`~mvreach.arms.human.HumanArm`.
        ``"nearest"``: the inverse kinematics from ``start`` (:func:`mvreach.arms.ik.solve_ik`), usually the
        posture nearest the start. Default: ``"human"`` where the preset has a posture model and the arm is a
        HumanArm, else ``"nearest"``. The model was fitted on the UE-ADL development set (8 healthy adults, 160
        reaches forward and across to targets at 86-100 % of the arm's length, start postures with the hand on
        a table). On people it never saw, its end postures lie about a third as far from the recorded ones as
        ``"nearest"``'s (``mvreach validate-human DATA --from-hand`` measures it); the elbow, the humeral
        rotation and the wrist are its weakest joints, each person's own offsets its largest error. It knows no
        orientation (met exactly when given, with nothing human about the rest) and, outside that workspace,
        clips its inputs to what it saw.
    timing : {"shape", "fixed-sigma"}
        How ``duration=None`` meets the limits. ``"shape"`` (the default): the motion these arguments give at
        ``shape_duration``, stretched in time by the smallest factor k that meets every limit, k = the largest of
        peak velocity / max_velocity, (peak acceleration / max_acceleration)^(1/2) and (peak jerk /
        max_jerk)^(1/3) over the joints, from the continuous peaks: the same motion, ``q(t) = q_ref(t / k)``, with
        sigma, lag, t_f and the settling time times k and the weights adjusted so that P0 = sigma^2 a / b (and the
        lag law's C0, lag / sigma) stay fixed. Never refused, exactly tight (the binding limit is used to 1e-9),
        no search; k < 1 speeds a motion up to its limits. ``Motion.time_scale`` is k, ``Motion.sigma``, ``lag``
        and ``weights`` the scaled ones used. ``"fixed-sigma"``: sigma, lag and weights held as given, t_f
        searched (:func:`mvreach.planning.limits.plan_within_limits` says what it guarantees); it refuses limits
        that the law's own time scale, sigma, cannot meet.
    shape_duration : float, optional
        The movement time [s] > 0 of the reference motion whose shape ``timing="shape"`` keeps; default
        :data:`~mvreach.planning.time_scaling.DEFAULT_SHAPE_DURATION` (1 s, for presets too: their sigma were
        fitted on reaches of 0.6-1.6 s). Only with ``duration=None`` under limits.

    Returns
    -------
    Motion
        ``q``, ``qd``, ``qdd``, ``qddd`` of shape (N, n), or (B, N, n) for batched input.

    See Also
    --------
    ReachProblem : ``reach(...)`` is ``ReachProblem.resolve(...).sample()``: the resolved problem says where
        each number comes from (``describe()``) and how many samples it gives (``max_samples()``) before
        anything is planned.

    Notes
    -----
    Measured (``make bench``, 2 cores): one 7-joint motion at 1 kHz over 1.3 s takes 0.05 ms p50 when replanned
    with the settings of a recent call (its unit profiles are reused) and 0.29 ms idle / 0.26 ms with 3
    busy-loop processes running with new ones (a single motion runs on the calling thread); with a 0.05 s lag
    1.8 ms idle, 2.4 ms busy.

    Examples
    --------
    >>> import mvreach as mr
    >>> motion = mr.reach([0.0, 1.0], [0.5, 1.4], duration=0.8, sigma=0.2)
    >>> bool(abs(motion.q[-1] - [0.5, 1.4]).max() < 1e-9 and abs(motion.qd[-1]).max() == 0.0)
    True
    """
    return ReachProblem.resolve(*arguments, **keywords).sample()
