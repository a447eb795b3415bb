"""iLQG with signal-dependent noise on the Li-Todorov two-link arm (Todorov & Li 2005).

Source: E. Todorov and W. Li, "A generalized iterative LQG method for locally-optimal feedback control of
constrained nonlinear stochastic systems", ACC 2005 (sections 2-4: the algorithm; section 5: the arm), with the
plant of :mod:`mvreach.evaluation.two_link`. Own implementation from the paper's equations.

Problem. Discrete time ``t_k = k dt``, ``k = 0..N``, ``N dt = T``::

    x_{k+1} = F(x_k, u_k) + sum_i xi_{k,i} C_i u_k,    xi ~ N(0, I_2)     (F: Euler step; C_i u: noise column i)
    J = h(x_N) + sum_k r |u_k|^2 dt
    h(x) = w_p |p(q) - p*|^2 + w_v |J_p(q) qd|^2                          (endpoint error + stopping)

(``p``: hand position, ``J_p`` its Jacobian; the noise column ``C_i u = (dt/tau) noise u_i e_{4+i}`` has a
standard deviation proportional to the command, see :meth:`TwoLinkArm.control_noise`.)

Backward pass (paper eqs. 4-9, with ``l_x = 0``, ``l_xu = 0``). With the linearisation ``A_k, B_k`` of ``F`` at the
nominal ``(x_k, u_k)``, the quadratic value ``v_k(dx) = s_k + dx^T s_x + dx^T S dx / 2`` starting from the
Gauss-Newton expansion of ``h`` at ``x_N``::

    g = 2 r dt u + B^T s_x + sum_i C_i^T S c_i          (c_i = C_i u_k; the noise term)
    G = B^T S A
    H = 2 r dt I + B^T S B + sum_i C_i^T S C_i         (+ mu I, Levenberg-Marquardt regularisation)
    l = -H^{-1} g,   L = -H^{-1} G
    S <- A^T S A + L^T H L + L^T G + G^T L
    s_x <- A^T s_x + L^T H l + L^T g + G^T l

Forward pass: ``u_k <- u_k + alpha l_k + L_k (x_k^new - x_k)`` on the noise-free plant, backtracking over
``alpha``. The step is accepted only if the *expected cost* decreases, so that cost is monotone over iterations.
The expected cost is the cost of the noise-free (mean) trajectory plus the cost of the noise, both under the
closed-loop linearisation ``dx_{k+1} = (A + B L) dx + sum_i (c_i + C_i L dx) xi_i``::

    Sigma_{k+1} = (A + B L) Sigma (A + B L)^T + sum_i (c_i c_i^T + C_i L Sigma L^T C_i^T)
    E[J] = J(mean) + sum_k r dt tr(L Sigma_k L^T) + tr(D^T W D Sigma_N)

(``D^T W D``: the Gauss-Newton Hessian of ``h`` over 2; :func:`expected_cost`). ``Sigma_N`` gives the endpoint variance
``tr(J_p Sigma_qq J_p^T)`` [m^2]. The gradient of the noise-free cost ``J`` with respect to the control sequence
is computed by the adjoint ``lambda_N = h_x``, ``lambda_k = A_k^T lambda_{k+1}``,
``dJ/du_k = 2 r dt u_k + B_k^T lambda_{k+1}`` (:func:`cost_gradient`).

The cost weights are choices of this module (the paper's reaching example uses an endpoint + effort cost of the
same form): ``w_p = 1 m^-2``, ``w_v = 0.1 s^2/m^2``, ``r = 1e-4 (N m)^-2 s^-1``, ``dt = 0.01 s``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array, as_vector, count, positive_scalar
from mvreach.evaluation.ilqg_cost import (
    DEFAULT_COST,
    IlqgCost,
    _check_problem,
    _closed_loop,
    _noise_basis,
    _rollout,
    _terminal,
    cost,
    cost_gradient,
    expected_cost,
)
from mvreach.evaluation.movement import Movement, Trajectory
from mvreach.evaluation.two_link import LI_TODOROV, TwoLinkArm

__all__ = ["IlqgCost", "IlqgModel", "IlqgResult", "cost", "cost_gradient", "expected_cost", "solve_ilqg"]


@dataclass(frozen=True)
class IlqgResult:
    """Outcome of :func:`solve_ilqg`.

    Attributes
    ----------
    t : ndarray, shape (N+1,)
        Sample times [s].
    x : ndarray, shape (N+1, 6)
        Mean (noise-free) state trajectory of the optimised controller.
    u : ndarray, shape (N, 2)
        Nominal commands [N m].
    gains : ndarray, shape (N, 2, 6)
        Feedback gains ``L_k``: ``u = u_k + L_k (x - x_k)``.
    costs : ndarray, shape (iterations + 1,)
        Expected cost after each accepted iteration (the first entry: the initial controls) [-].
    covariance : ndarray, shape (N+1, 6, 6)
        Closed-loop linearised state covariance.
    endpoint_variance : float
        Trace of the final hand-position covariance [m^2].
    iterations : int
        Number of accepted iterations.
    converged : bool
        Whether the relative cost decrease fell below the tolerance.
    """

    t: FloatArray
    x: FloatArray
    u: FloatArray
    gains: FloatArray
    costs: FloatArray
    covariance: FloatArray
    endpoint_variance: float
    iterations: int
    converged: bool


def _backward(
    plant: TwoLinkArm,
    weights: IlqgCost,
    x: FloatArray,
    u: FloatArray,
    goal_hand: FloatArray,
    dt: float,
    mu: float,
) -> tuple[FloatArray, FloatArray] | None:
    """Feedforward ``l`` (N, 2) and gains ``L`` (N, 2, 6); ``None`` if ``H`` is not positive definite."""
    basis = _noise_basis(plant, dt)
    n = u.shape[0]
    _, s_x, s_xx = _terminal(plant, weights, x[-1], goal_hand)
    feedforward = np.zeros((n, 2))
    gains = np.zeros((n, 2, 6))
    r2 = 2.0 * weights.effort * dt
    for k in range(n - 1, -1, -1):
        a, b = plant.linearize(x[k], u[k], dt)
        g = r2 * u[k] + b.T @ s_x
        h = r2 * np.eye(2) + b.T @ s_xx @ b
        for i in range(2):
            g += basis[i].T @ s_xx @ (basis[i] @ u[k])  # noise terms (Todorov & Li 2005)
            h += basis[i].T @ s_xx @ basis[i]
        gg = b.T @ s_xx @ a
        h_reg = h + mu * np.eye(2)
        try:
            chol = np.linalg.cholesky(h_reg)
        except np.linalg.LinAlgError:
            return None
        sol = np.linalg.solve(chol.T, np.linalg.solve(chol, np.column_stack([g, gg])))
        l_k, gain = -sol[:, 0], -sol[:, 1:]
        feedforward[k], gains[k] = l_k, gain
        s_xx = a.T @ s_xx @ a + gain.T @ h @ gain + gain.T @ gg + gg.T @ gain
        s_xx = 0.5 * (s_xx + s_xx.T)
        s_x = a.T @ s_x + gain.T @ h @ l_k + gain.T @ g + gg.T @ l_k
    return feedforward, gains


def solve_ilqg(
    x0: ArrayLike,
    goal_hand: ArrayLike,
    duration: float,
    plant: TwoLinkArm = LI_TODOROV,
    weights: IlqgCost = DEFAULT_COST,
    dt: float = 0.01,
    u_init: ArrayLike | None = None,
    max_iterations: int = 100,
    tolerance: float = 1e-6,
) -> IlqgResult:
    """Optimise a locally optimal feedback controller by iLQG.

    Parameters
    ----------
    x0 : array_like, shape (6,)
        Initial state ``(q, qd, torque)`` [rad, rad/s, N m].
    goal_hand : array_like, shape (2,)
        Goal hand position [m].
    duration : float
        Movement time T [s]; ``N = round(T / dt)`` steps of ``T / N``.
    plant : TwoLinkArm
        The arm and its noise scale.
    weights : IlqgCost
        Cost weights.
    dt : float
        Nominal time step [s].
    u_init : array_like, shape (N, 2), optional
        Initial commands [N m]; zeros by default.
    max_iterations : int
        Upper bound on the iterations.
    tolerance : float
        Stop when the relative decrease of the expected cost falls below this.

    Returns
    -------
    IlqgResult
        The controller, its mean trajectory, the cost history and the covariance.
    """
    duration = positive_scalar("duration", duration)
    steps = max(1, round(duration / positive_scalar("dt", dt)))
    step = duration / steps
    u = np.zeros((steps, 2)) if u_init is None else as_float_array("u_init", u_init)
    x0, goal_hand, u = _check_problem(x0, goal_hand, u, step)
    if u.shape[0] != steps:
        raise ValueError(f"u_init must have shape ({steps}, 2), got {u.shape}")
    max_iterations = count("max_iterations", max_iterations, minimum=1)
    tolerance = positive_scalar("tolerance", tolerance)

    x = _rollout(plant, x0, u, step)
    gains = np.zeros((steps, 2, 6))
    value, sigma = _closed_loop(plant, weights, x, u, gains, goal_hand, step)
    costs = [value]
    mu, mu_min, mu_max = 1e-6, 1e-9, 1e6
    converged = False
    for _ in range(max_iterations):
        accepted = False
        while mu <= mu_max and not accepted:
            backward = _backward(plant, weights, x, u, goal_hand, step, mu)
            if backward is None:
                mu *= 10.0
                continue
            feedforward, new_gains = backward
            for alpha in (1.0, 0.5, 0.25, 0.1, 0.03, 0.01):
                x_new = np.empty_like(x)
                u_new = np.empty_like(u)
                x_new[0] = x0
                for k in range(steps):
                    u_new[k] = u[k] + alpha * feedforward[k] + new_gains[k] @ (x_new[k] - x[k])
                    x_new[k + 1] = plant.step(x_new[k], u_new[k], step)
                new_value, new_sigma = _closed_loop(plant, weights, x_new, u_new, new_gains, goal_hand, step)
                if np.isfinite(new_value) and new_value < value:
                    accepted = True
                    break
            if not accepted:
                mu *= 10.0
        if not accepted:
            converged = True  # no descent left at any regularisation: a local minimum to working precision
            break
        decrease = (value - new_value) / max(abs(value), 1e-300)
        x, u, gains, value, sigma = x_new, u_new, new_gains, new_value, new_sigma
        costs.append(value)
        mu = max(mu / 10.0, mu_min)
        if decrease < tolerance:
            converged = True
            break
    jac = plant.hand_jacobian(x[-1, 0:2])
    variance = float(np.trace(jac @ sigma[-1][0:2, 0:2] @ jac.T))
    return IlqgResult(
        t=np.arange(steps + 1, dtype=float) * step,
        x=x,
        u=u,
        gains=gains,
        costs=np.array(costs),
        covariance=sigma,
        endpoint_variance=variance,
        iterations=len(costs) - 1,
        converged=converged,
    )


@dataclass(frozen=True)
class IlqgModel:
    """iLQG on the Li-Todorov arm as a :class:`mvreach.evaluation.movement.Model`.

    The movement's arm must be a two-link planar chain; its segment lengths replace the plant's (the inertial
    parameters stay Li & Todorov's). The reach starts at rest with zero torque at ``movement.start`` and aims
    the hand at ``hand(movement.goal)``.

    Parameters
    ----------
    plant : TwoLinkArm
        The arm and its noise scale.
    weights : IlqgCost
        Cost weights.
    dt : float
        Time step [s]; the trajectory is sampled at ``1 / dt``.
    name : str
        Model name in the comparison tables.
    """

    plant: TwoLinkArm = field(default_factory=lambda: LI_TODOROV)
    weights: IlqgCost = field(default_factory=IlqgCost)
    dt: float = 0.01
    name: str = "ilqg_li_todorov"

    def solve(self, movement: Movement) -> IlqgResult:
        """Optimise the controller for one movement.

        Parameters
        ----------
        movement : Movement
            A reach on a two-link planar arm.

        Returns
        -------
        IlqgResult
            See :func:`solve_ilqg`.
        """
        plant = self._plant_for(movement)
        start = as_vector("movement.start", movement.start, 2)
        goal = as_vector("movement.goal", movement.goal, 2)
        x0 = np.concatenate([start, np.zeros(4)])
        return solve_ilqg(x0, plant.hand(goal), movement.total_time, plant, self.weights, self.dt)

    def plan(self, movement: Movement) -> Trajectory:
        """Mean (noise-free) trajectory of the optimised feedback controller.

        Parameters
        ----------
        movement : Movement
            A reach on a two-link planar arm.

        Returns
        -------
        Trajectory
            Sampled at ``1 / dt`` from 0 to ``movement.total_time``; ``endpoint_variance`` from the closed-loop
            linearised covariance [m^2].
        """
        result = self.solve(movement)
        plant = self._plant_for(movement)
        q = result.x[:, 0:2].copy()
        return Trajectory(t=result.t, q=q, hand=plant.hand(q), endpoint_variance=result.endpoint_variance)

    def _plant_for(self, movement: Movement) -> TwoLinkArm:
        lengths = getattr(movement.arm, "lengths", None)
        if lengths is None or np.shape(lengths) != (2,):
            raise ValueError(f"IlqgModel needs a two-link planar arm, got {type(movement.arm).__name__}")
        if np.allclose(lengths, self.plant.lengths):
            return self.plant
        return dataclasses.replace(self.plant, lengths=np.asarray(lengths, dtype=float))
