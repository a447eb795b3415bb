"""The inverse kinematics of :func:`mvreach.planning.natural_posture.natural_posture`: the posture nearest a
preferred one (in a weighted norm) that puts the hand exactly on a target, within the joint limits.

Problem: minimise ``sum_j w_j (q_j - qhat_j)^2`` subject to ``fk(q) = x`` (and, with an orientation, the hand
rotation ``R(q) = R*``), ``lower <= q <= upper``. Each iteration linearises the constraint at ``q`` and takes the
step of the linearised problem (a sequential quadratic programming / weighted least-norm step)::

    d = qhat - q,  dq = d + W^-1 J' (J W^-1 J' + lambda^2 I)^-1 (e - J d)

with ``e`` the hand error (position, and ``orientation_weight`` times the rotation vector of ``R* R'``) and
``J`` its Jacobian. A step that takes the hand farther from the target (beyond 1e-4 m) is refused, and then
``lambda`` is multiplied by 4 and the pull ``d`` halved (an accepted step divides ``lambda`` by 10, from 1e-3,
and doubles the pull back up to 1), as in Levenberg-Marquardt; steps are capped at 0.3 rad, and joints pressed
against a limit with a step that pushes outward are held for that step (active set, as
:func:`mvreach.arms.ik.solve_ik` does). The iteration stops when the posture no longer moves (1e-8 rad), or when
the hand is within 1e-6 m and the weighted distance to ``qhat`` changed by less than 1e-7 of itself (the step
ignores the constraint's curvature, so far from ``qhat`` it can circle the optimum), or after
:data:`DAMPED_ITERATIONS` iterations. A final series of
undamped weighted least-norm steps ``dq = W^-1 J' (J W^-1 J')^-1 e`` lands the hand to rounding.

The kernel is compiled with numba and reads the arm only through the joint points, axes and hand point of its
zero posture (a product of exponentials), so it is a :class:`~mvreach.arms.human.HumanArm`'s kinematics; the
caller checks the landing with the arm's own ``fk`` and falls back on :func:`~mvreach.arms.ik.solve_ik` when the
kernel does not land.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.human import HumanArm

#: Largest step of one iteration [rad] (an infinity-norm cap).
MAX_STEP = 0.3
#: Iterations of the damped phase and of the landing phase.
DAMPED_ITERATIONS, LANDING_ITERATIONS = 50, 30


def zero_posture_chain(arm: HumanArm) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Joint axes (n, 3), points on them (n, 3) and the hand point (3,) [m] of ``arm`` in its zero posture."""
    n = arm.n_joints
    points, axes = arm.joint_frames(np.zeros(n))
    hand = np.asarray(arm.fk(np.zeros(n)), dtype=float)
    return np.ascontiguousarray(axes, dtype=float), np.ascontiguousarray(points, dtype=float), hand


# Small products as loops: numba compiles a BLAS-backed ``@`` per signature (about 1.7 s each), loops in 0.1 s.
@nb.njit(cache=True, nogil=True)
def _matmul(a, b):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    out = np.zeros((a.shape[0], b.shape[1]))
    for i in range(a.shape[0]):
        for k in range(a.shape[1]):
            value = a[i, k]
            for j in range(b.shape[1]):
                out[i, j] += value * b[k, j]
    return out


@nb.njit(cache=True, nogil=True)
def _matvec(a, x):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    out = np.zeros(a.shape[0])
    for i in range(a.shape[0]):
        for k in range(a.shape[1]):
            out[i] += a[i, k] * x[k]
    return out


@nb.njit(cache=True, nogil=True)
def _dot(x, y):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    total = 0.0
    for i in range(x.shape[0]):
        total += x[i] * y[i]
    return total


@nb.njit(cache=True, nogil=True)
def _chain(q, axes0, points0, hand0, axes, points):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Product of exponentials at ``q``: world axes and points of the joints (written into ``axes``, ``points``),
    returns the hand rotation (3, 3) and position (3,)."""
    n = q.shape[0]
    rotation = np.eye(3)
    translation = np.zeros(3)
    local = np.empty((3, 3))
    skew = np.empty((3, 3))
    for i in range(n):
        for a in range(3):  # world frame of joint i: moved by the joints before it
            axes[i, a] = rotation[a, 0] * axes0[i, 0] + rotation[a, 1] * axes0[i, 1] + rotation[a, 2] * axes0[i, 2]
            points[i, a] = (
                rotation[a, 0] * points0[i, 0] + rotation[a, 1] * points0[i, 1] + rotation[a, 2] * points0[i, 2]
            ) + translation[a]
        wx, wy, wz = axes0[i, 0], axes0[i, 1], axes0[i, 2]
        skew[0, 0], skew[0, 1], skew[0, 2] = 0.0, -wz, wy
        skew[1, 0], skew[1, 1], skew[1, 2] = wz, 0.0, -wx
        skew[2, 0], skew[2, 1], skew[2, 2] = -wy, wx, 0.0
        sin, cos = math.sin(q[i]), math.cos(q[i])
        for a in range(3):  # Rodrigues: I + sin [w] + (1 - cos) [w]^2
            for b in range(3):
                square = skew[a, 0] * skew[0, b] + skew[a, 1] * skew[1, b] + skew[a, 2] * skew[2, b]
                local[a, b] = (1.0 if a == b else 0.0) + sin * skew[a, b] + (1.0 - cos) * square
        moved = np.empty(3)
        for a in range(3):  # (I - L) p
            moved[a] = points0[i, a] - (local[a, 0] * points0[i, 0] + local[a, 1] * points0[i, 1]
                                        + local[a, 2] * points0[i, 2])  # fmt: skip
        for a in range(3):
            translation[a] += rotation[a, 0] * moved[0] + rotation[a, 1] * moved[1] + rotation[a, 2] * moved[2]
        rotation[:, :] = _matmul(rotation, local)
    hand = _matvec(rotation, hand0) + translation
    return rotation, hand


@nb.njit(cache=True, nogil=True)
def _rotation_vector(m):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Rotation vector (axis times angle [rad]) of the rotation matrix ``m`` (3, 3)."""
    vee = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    cos = min(1.0, max(-1.0, 0.5 * (m[0, 0] + m[1, 1] + m[2, 2] - 1.0)))
    angle = math.acos(cos)
    sin = math.sin(angle)
    if sin > 1e-7:
        return vee * (0.5 * angle / sin)
    if angle < 1.0:  # near the identity: the first-order form
        return 0.5 * vee
    # near a half turn: the axis from the symmetric part, its sign from the skew part
    k = 0
    for a in range(1, 3):
        if m[a, a] > m[k, k]:
            k = a
    axis = np.empty(3)
    for a in range(3):
        axis[a] = 0.5 * (m[a, k] + m[k, a])
    axis[k] = math.sqrt(max(0.5 * (m[k, k] + 1.0), 0.0))
    axis = axis / max(float(np.linalg.norm(axis)), 1e-300)
    if _dot(axis, vee) < 0.0:
        axis = -axis
    return axis * angle


@nb.njit(cache=True, nogil=True)
def _residual(q, axes0, points0, hand0, position, orientation, use_orientation, weight, axes, points, jac, error):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Fill the stacked hand error ``error`` (m,) and its Jacobian ``jac`` (m, n) at ``q``; returns
    (position error [m], angle error [rad])."""
    rotation, hand = _chain(q, axes0, points0, hand0, axes, points)
    n = q.shape[0]
    for a in range(3):
        error[a] = position[a] - hand[a]
    for i in range(n):
        r0, r1, r2 = hand[0] - points[i, 0], hand[1] - points[i, 1], hand[2] - points[i, 2]
        jac[0, i] = axes[i, 1] * r2 - axes[i, 2] * r1
        jac[1, i] = axes[i, 2] * r0 - axes[i, 0] * r2
        jac[2, i] = axes[i, 0] * r1 - axes[i, 1] * r0
    position_error = math.sqrt(error[0] ** 2 + error[1] ** 2 + error[2] ** 2)
    angle_error = 0.0
    if use_orientation:
        vector = _rotation_vector(_matmul(orientation, rotation.T.copy()))
        angle_error = math.sqrt(vector[0] ** 2 + vector[1] ** 2 + vector[2] ** 2)
        for a in range(3):
            error[3 + a] = weight * vector[a]
            for i in range(n):
                jac[3 + a, i] = weight * axes[i, a]
    return position_error, angle_error


@nb.njit(cache=True, nogil=True)
def _weighted_step(jac, winv, free, d, error, damping):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """``d + W^-1 J' (J W^-1 J' + (damping^2 + floor) I)^-1 (e - J d)`` over the free joints (held ones: 0),
    with a floor of 1e-12 times the mean eigenvalue of ``J W^-1 J'``."""
    m, n = jac.shape
    scaled = np.zeros((m, n))
    dfree = np.zeros(n)
    for i in range(n):
        if free[i]:
            dfree[i] = d[i]
            for a in range(m):
                scaled[a, i] = jac[a, i] * winv[i]
    normal = _matmul(scaled, jac.T.copy())
    floor = 1e-12 * max(np.trace(normal) / m, 1e-12)  # keeps a rank-deficient system (held joints) solvable
    for a in range(m):
        normal[a, a] += damping * damping + floor
    rhs = error - _matvec(jac, dfree)
    multiplier = _solve_positive_definite(normal, rhs)
    return dfree + _matvec(scaled.T.copy(), multiplier)


@nb.njit(cache=True, nogil=True)
def _solve_positive_definite(a, b):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """``a^-1 b`` for a small symmetric positive definite ``a`` (m, m), by Cholesky (no LAPACK: compiles fast)."""
    m = a.shape[0]
    lower = np.zeros((m, m))
    for i in range(m):
        for j in range(i + 1):
            total = a[i, j]
            for k in range(j):
                total -= lower[i, k] * lower[j, k]
            if i == j:
                lower[i, i] = math.sqrt(max(total, 1e-300))
            else:
                lower[i, j] = total / lower[j, j]
    y = np.empty(m)
    for i in range(m):
        total = b[i]
        for k in range(i):
            total -= lower[i, k] * y[k]
        y[i] = total / lower[i, i]
    x = np.empty(m)
    for i in range(m - 1, -1, -1):
        total = y[i]
        for k in range(i + 1, m):
            total -= lower[k, i] * x[k]
        x[i] = total / lower[i, i]
    return x


@nb.njit(cache=True, nogil=True)
def _step_within_limits(q, jac, winv, d, error, damping, lower, upper):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The weighted step with joints pressed against a limit (and pushed outward) held."""
    n = q.shape[0]
    free = np.ones(n, dtype=np.bool_)
    step = _weighted_step(jac, winv, free, d, error, damping)
    for _ in range(n):
        pressing = False
        count = 0
        for i in range(n):
            if free[i] and ((q[i] <= lower[i] and step[i] < 0.0) or (q[i] >= upper[i] and step[i] > 0.0)):
                free[i] = False
                pressing = True
            if free[i]:
                count += 1
        if not pressing or count < 1:
            break
        step = _weighted_step(jac, winv, free, d, error, damping)
    largest = 0.0
    for i in range(n):
        largest = max(largest, abs(step[i]))
    if largest > MAX_STEP:
        step *= MAX_STEP / largest
    return step


@nb.njit(cache=True, nogil=True)
def project_posture(  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    preferred, initial, winv, lower, upper, axes0, points0, hand0, position, orientation, use_orientation, weight
):
    """The posture nearest ``preferred`` (weights ``1 / winv``) with the hand on ``position`` (and
    ``orientation``), within ``[lower, upper]`` (see the module docstring), iterated from ``initial``.

    Returns (q (n,), position error [m], angle error [rad], iterations) at the end.
    """
    n = preferred.shape[0]
    m = 6 if use_orientation else 3
    axes, points = np.empty((n, 3)), np.empty((n, 3))
    jac, error = np.zeros((m, n)), np.zeros(m)
    trial_jac, trial_error = np.zeros((m, n)), np.zeros(m)
    target = np.minimum(np.maximum(preferred, lower), upper)
    q = np.minimum(np.maximum(initial, lower), upper)
    position_error, angle_error = _residual(q, axes0, points0, hand0, position, orientation, use_orientation,
                                            weight, axes, points, jac, error)  # fmt: skip
    cost = _dot(error, error)
    damping, pull = 1e-3, 1.0
    objective = np.inf  # the weighted squared distance to the preferred posture
    iterations = 0
    for _ in range(DAMPED_ITERATIONS):
        iterations += 1
        step = _step_within_limits(q, jac, winv, pull * (target - q), error, damping, lower, upper)
        trial = np.minimum(np.maximum(q + step, lower), upper)
        trial_position, trial_angle = _residual(
            trial, axes0, points0, hand0, position, orientation, use_orientation, weight, axes, points, trial_jac,
            trial_error,
        )  # fmt: skip
        trial_cost = _dot(trial_error, trial_error)
        if trial_cost < cost or trial_cost < 1e-8:  # accept
            damping, pull = max(damping / 10.0, 1e-7), min(2.0 * pull, 1.0)
            moved = np.max(np.abs(trial - q))
            q = trial
            jac[:, :], error[:] = trial_jac, trial_error
            cost, position_error, angle_error = trial_cost, trial_position, trial_angle
            distance = np.sum((q - target) ** 2 / winv)
            if moved < 1e-8 and cost < 1e-20:  # stationary [rad] and on the target
                break
            if cost < 1e-12 and abs(distance - objective) <= 1e-7 * distance:  # near the target, no more gain
                break
            objective = distance
        else:  # the hand got farther: damp the step and weaken the pull toward the preferred posture
            damping, pull = min(damping * 4.0, 1.0), 0.5 * pull
    for _ in range(LANDING_ITERATIONS):  # undamped weighted least-norm steps onto the target
        if position_error < 1e-12 and angle_error < 1e-12:
            break
        iterations += 1
        step = _step_within_limits(q, jac, winv, np.zeros(n), error, 1e-9, lower, upper)
        trial = np.minimum(np.maximum(q + step, lower), upper)
        trial_position, trial_angle = _residual(
            trial, axes0, points0, hand0, position, orientation, use_orientation, weight, axes, points, trial_jac,
            trial_error,
        )  # fmt: skip
        if _dot(trial_error, trial_error) >= cost:
            break
        q = trial
        jac[:, :], error[:] = trial_jac, trial_error
        cost, position_error, angle_error = _dot(trial_error, trial_error), trial_position, trial_angle
    return q, position_error, angle_error, iterations


def hand_jacobian(arm: HumanArm, q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Hand rotation (3, 3), position (3,) [m] and pose Jacobian (6, n) (linear [m/rad]; angular) of the
    kernel at posture ``q`` (n,): the kinematics :func:`project_posture` uses, exposed for tests."""
    axes0, points0, hand0 = zero_posture_chain(arm)
    n = arm.n_joints
    axes, points = np.empty((n, 3)), np.empty((n, 3))
    jac, error = np.zeros((6, n)), np.zeros(6)
    q = np.ascontiguousarray(q, dtype=float)
    rotation, hand = _chain(q, axes0, points0, hand0, axes, points)
    _residual(q, axes0, points0, hand0, hand, rotation, True, 1.0, axes, points, jac, error)
    return rotation, hand, jac
