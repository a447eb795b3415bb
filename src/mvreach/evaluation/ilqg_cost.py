"""The iLQG problem's cost on the two-link arm (:mod:`mvreach.evaluation.ilqg`): its weights (:class:`IlqgCost`),
the noise-free cost and its adjoint gradient (:func:`cost`, :func:`cost_gradient`), and the expected cost under
the closed-loop linearisation (:func:`expected_cost`); the equations are in :mod:`mvreach.evaluation.ilqg`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array, as_vector, positive_scalar
from mvreach.evaluation.two_link import LI_TODOROV, TwoLinkArm

__all__ = ["DEFAULT_COST", "IlqgCost", "cost", "cost_gradient", "expected_cost"]


@dataclass(frozen=True)
class IlqgCost:
    """Weights of the iLQG cost ``w_p |p - p*|^2 + w_v |v|^2 + r sum |u|^2 dt``.

    Parameters
    ----------
    position : float
        ``w_p``, weight of the squared endpoint error [1/m^2].
    velocity : float
        ``w_v``, weight of the squared final hand speed [s^2/m^2].
    effort : float
        ``r``, weight of the integrated squared command [1/(N^2 m^2 s)].
    """

    position: float = 1.0
    velocity: float = 0.1
    effort: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "effort"):
            object.__setattr__(self, name, positive_scalar(name, getattr(self, name), allow_zero=True))


#: The module's cost weights (see :mod:`mvreach.evaluation.ilqg`).
DEFAULT_COST = IlqgCost()


def _terminal(
    plant: TwoLinkArm, weights: IlqgCost, x: FloatArray, goal_hand: FloatArray
) -> tuple[float, FloatArray, FloatArray]:
    """Terminal cost ``h``, its exact gradient, and its Gauss-Newton Hessian."""
    q, qd = x[0:2], x[2:4]
    l1, l2 = plant.lengths
    jac = plant.hand_jacobian(q)
    w = qd[0] + qd[1]
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    # d(J_p qd)/dq
    dv_dq = np.array(
        [
            [-l1 * c1 * qd[0] - l2 * c12 * w, -l2 * c12 * w],
            [-l1 * s1 * qd[0] - l2 * s12 * w, -l2 * s12 * w],
        ]
    )
    residual = np.concatenate(
        [np.sqrt(weights.position) * (plant.hand(q) - goal_hand), np.sqrt(weights.velocity) * (jac @ qd)]
    )
    d = np.zeros((4, 6))
    d[0:2, 0:2] = np.sqrt(weights.position) * jac
    d[2:4, 0:2] = np.sqrt(weights.velocity) * dv_dq
    d[2:4, 2:4] = np.sqrt(weights.velocity) * jac
    return float(residual @ residual), 2.0 * d.T @ residual, 2.0 * d.T @ d


def _rollout(plant: TwoLinkArm, x0: FloatArray, u: FloatArray, dt: float) -> FloatArray:
    x = np.empty((u.shape[0] + 1, 6))
    x[0] = x0
    for k in range(u.shape[0]):
        x[k + 1] = plant.step(x[k], u[k], dt)
    return x


def _check_problem(x0: ArrayLike, goal_hand: ArrayLike, u: ArrayLike, dt: float) -> tuple[FloatArray, ...]:
    x0 = as_vector("x0", x0, 6)
    goal_hand = as_vector("goal_hand", goal_hand, 2)
    u = as_float_array("u", u)
    if u.ndim != 2 or u.shape[1] != 2 or u.shape[0] < 1:
        raise ValueError(f"u must have shape (N, 2) with N >= 1, got {u.shape}")
    positive_scalar("dt", dt)
    return x0, goal_hand, u


def cost(
    u: ArrayLike,
    x0: ArrayLike,
    goal_hand: ArrayLike,
    dt: float,
    plant: TwoLinkArm = LI_TODOROV,
    weights: IlqgCost = DEFAULT_COST,
) -> float:
    """Noise-free cost ``J = h(x_N) + r sum |u_k|^2 dt`` of a control sequence.

    Parameters
    ----------
    u : array_like, shape (N, 2)
        Commands [N m].
    x0 : array_like, shape (6,)
        Initial state.
    goal_hand : array_like, shape (2,)
        Goal hand position [m].
    dt : float
        Time step [s].
    plant : TwoLinkArm
        The arm.
    weights : IlqgCost
        Cost weights.

    Returns
    -------
    float
        The cost [-].
    """
    x0, goal_hand, u = _check_problem(x0, goal_hand, u, dt)
    x = _rollout(plant, x0, u, dt)
    return _terminal(plant, weights, x[-1], goal_hand)[0] + weights.effort * dt * float(np.sum(u**2))


def cost_gradient(
    u: ArrayLike,
    x0: ArrayLike,
    goal_hand: ArrayLike,
    dt: float,
    plant: TwoLinkArm = LI_TODOROV,
    weights: IlqgCost = DEFAULT_COST,
) -> FloatArray:
    """Gradient of :func:`cost` with respect to the control sequence, by the adjoint recursion.

    Parameters
    ----------
    u, x0, goal_hand, dt, plant, weights
        As in :func:`cost`.

    Returns
    -------
    ndarray, shape (N, 2)
        ``dJ/du_k``.
    """
    x0, goal_hand, u = _check_problem(x0, goal_hand, u, dt)
    x = _rollout(plant, x0, u, dt)
    adjoint = _terminal(plant, weights, x[-1], goal_hand)[1]
    grad = np.empty_like(u)
    for k in range(u.shape[0] - 1, -1, -1):
        a, b = plant.linearize(x[k], u[k], dt)
        grad[k] = 2.0 * weights.effort * dt * u[k] + b.T @ adjoint
        adjoint = a.T @ adjoint
    return grad


def _noise_basis(plant: TwoLinkArm, dt: float) -> FloatArray:
    """``C_i`` (2, 6, 2): noise column ``i`` is ``C_i u``."""
    basis = np.zeros((2, 6, 2))
    for i in range(2):
        basis[i, 4 + i, i] = (dt / plant.tau) * plant.noise
    return basis


def _closed_loop(
    plant: TwoLinkArm,
    weights: IlqgCost,
    x: FloatArray,
    u: FloatArray,
    gains: FloatArray,
    goal_hand: FloatArray,
    dt: float,
) -> tuple[float, FloatArray]:
    """Expected cost and covariance (N+1, 6, 6) of the closed-loop linearisation about ``(x, u)``."""
    basis = _noise_basis(plant, dt)
    n = u.shape[0]
    sigma = np.zeros((n + 1, 6, 6))
    noise_cost = 0.0
    for k in range(n):
        a, b = plant.linearize(x[k], u[k], dt)
        gain = gains[k]
        closed = a + b @ gain
        nxt = closed @ sigma[k] @ closed.T
        feedback = gain @ sigma[k] @ gain.T
        for i in range(2):
            column = basis[i] @ u[k]
            nxt += np.outer(column, column) + basis[i] @ feedback @ basis[i].T
        sigma[k + 1] = nxt
        noise_cost += weights.effort * dt * float(np.trace(feedback))
    value, _, hessian = _terminal(plant, weights, x[-1], goal_hand)
    noise_cost += 0.5 * float(np.sum(hessian * sigma[-1]))
    return value + weights.effort * dt * float(np.sum(u**2)) + noise_cost, sigma


def expected_cost(
    x: ArrayLike,
    u: ArrayLike,
    gains: ArrayLike,
    goal_hand: ArrayLike,
    dt: float,
    plant: TwoLinkArm = LI_TODOROV,
    weights: IlqgCost = DEFAULT_COST,
) -> tuple[float, FloatArray]:
    """Expected cost of a feedback controller under the closed-loop linearisation (the line-search objective).

    Parameters
    ----------
    x : array_like, shape (N+1, 6)
        Nominal (noise-free) states.
    u : array_like, shape (N, 2)
        Nominal commands [N m].
    gains : array_like, shape (N, 2, 6)
        Feedback gains ``L_k``.
    goal_hand : array_like, shape (2,)
        Goal hand position [m].
    dt : float
        Time step [s].
    plant : TwoLinkArm
        The arm and its noise scale.
    weights : IlqgCost
        Cost weights.

    Returns
    -------
    value : float
        ``J(mean) + sum_k r dt tr(L Sigma_k L^T) + tr(D^T W D Sigma_N)`` [-].
    covariance : ndarray, shape (N+1, 6, 6)
        The state covariance ``Sigma_k``.
    """
    u = as_float_array("u", u)
    x = as_float_array("x", x)
    gains = as_float_array("gains", gains)
    if u.ndim != 2 or u.shape[1] != 2 or x.shape != (u.shape[0] + 1, 6) or gains.shape != (u.shape[0], 2, 6):
        raise ValueError(f"need x (N+1, 6), u (N, 2), gains (N, 2, 6); got {x.shape}, {u.shape}, {gains.shape}")
    goal_hand = as_vector("goal_hand", goal_hand, 2)
    return _closed_loop(plant, weights, x, u, gains, goal_hand, positive_scalar("dt", dt))
