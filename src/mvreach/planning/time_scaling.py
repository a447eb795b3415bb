"""Keeping a motion's shape and scaling its time: the closed-form shortest motion of one shape within limits.

The law's noise-free motion is universal (docs/method.md, docs/lag_law.md): joint i moves as its amplitude times
one profile of ``t / sigma``, ``t_f / sigma``, ``P0 = sigma^2 a / b`` and, with a lag, ``L = lag / sigma`` and
``C0 = c / (a sigma^4)``; the settling phase (:mod:`mvreach.core.settle`) depends on the state at t_f through
``a0 T_s / v0`` only. Scale sigma, lag, t_f and the settling time T_s by k, and the weights so that P0 and C0
stay fixed (the position weight a as it is, the velocity weight b by k^2, the acceleration weight c by k^4):
every dimensionless number is unchanged, so the result is the same motion in stretched time,

    q(t) = q_ref(t / k),   qd = qd_ref / k,   qdd = qdd_ref / k^2,   qddd = qddd_ref / k^3,

landing exactly where the reference lands (the aim depends only on the dimensionless numbers). The peaks scale
the same way, so the shortest stretch that keeps every limit is a closed form in the reference motion's
continuous peaks (:func:`mvreach.planning.limits.limit_scale`): no search, never infeasible, and exactly tight
(the binding limit is used to the accuracy of the peaks: measured on the 60 random problems of issue 26,
benchmarks/limits_table.py, every limit held to 1e-12 on the samples at 1 kHz and 10 kHz and the binding one
used to 1 - 1.3e-9 on the motion sampled at 100 kHz; |q(k t) - q_ref(t)| <= 5e-15 rad).

``reach(duration=None, max_velocity=...)`` plans the reference at ``shape_duration`` (1 s by default) and
returns it stretched by the smallest such k (:func:`plan_shape`). k < 1 (a motion sped up to its limits) is
allowed: ``duration=None`` has always meant the shortest motion within the limits, and only so is the binding
limit used whatever the limits are (on those 60 problems k ran from 0.11 to 3.1). A batch has one time axis, so
one k, the largest of its motions'. The cost is two integrations of the law (the reference on the check grid of
its continuous peaks, then the stretched motion), which cover the same dimensionless horizon.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from mvreach.core.motion import Motion
from mvreach.core.rollout import Rollout
from mvreach.planning.limits import RateLimits, check_intervals, check_stretch, continuous_peaks, limit_scale

__all__ = ["DEFAULT_SHAPE_DURATION", "plan_shape", "scale_reference", "scaled_rollout"]

#: The movement time t_f [s] of the reference motion whose shape ``duration=None`` keeps under limits. Also for
#: presets: their sigma were fitted on reaches of 0.6-1.6 s.
DEFAULT_SHAPE_DURATION = 1.0


def scaled_rollout(rollout: Rollout, scale: float) -> Rollout:
    """``rollout`` with sigma and lag times ``scale`` = k and the weights scaled so that P0 and C0 stay fixed:
    positions as they are, velocities times k^2, accelerations times k^4 (the module docstring)."""
    n_joints = rollout.start.shape[1]
    weights = np.array(rollout.weights)
    weights[:, n_joints : 2 * n_joints] *= scale * scale
    weights[:, 2 * n_joints :] *= scale**4
    return replace(rollout, sigma=rollout.sigma * scale, lag=rollout.lag * scale, weights=weights)


def scale_reference(rollout: Rollout, shape_duration: float, settle: float, limits: RateLimits) -> tuple[float, Motion]:
    """(k, the reference motion): the motion at movement time ``shape_duration`` [s] and settling time ``settle``
    [s], sampled in float64 on the check grid of :func:`mvreach.planning.limits.continuous_peaks` (so that its own
    samples give its continuous peaks), and the smallest time scale that keeps it within ``limits``."""
    intervals = check_intervals(rollout, shape_duration, 0.0)
    check = replace(rollout, rate=intervals / shape_duration, dtype=np.float64)
    reference = check.sample(shape_duration, settle)
    return limit_scale(continuous_peaks(check, reference), limits), reference


def plan_shape(rollout: Rollout, shape_duration: float, settle: float, limits: RateLimits) -> Motion:
    """The shortest motion of the shape of ``rollout`` at ``shape_duration`` [s] (settling time ``settle`` [s])
    that keeps every limit, (B, N, n): that reference motion stretched in time by k
    (:func:`~mvreach.planning.limits.limit_scale` of its continuous peaks), planned at ``rollout``'s rate and
    dtype with the scaled settings (:func:`scaled_rollout`), movement time ``k shape_duration`` and settling
    time ``k settle``. Its ``time_scale`` is k."""
    scale, _ = scale_reference(rollout, shape_duration, settle, limits)
    check_stretch(scale, shape_duration)
    return replace(scaled_rollout(rollout, scale).sample(scale * shape_duration, scale * settle), time_scale=scale)
