"""Harris & Wolpert's minimum-variance reach on the Li-Todorov two-link arm.

Source: C. M. Harris and D. M. Wolpert, "Signal-dependent noise determines motor planning", Nature 394,
780-784 (1998). The motor command is noisy with a standard deviation proportional to its size, and the planned
(open-loop) command sequence is the one that brings the mean movement to the goal and minimises the
variance of the final position over a post-movement period.

Plant (:mod:`mvreach.evaluation.two_link`): state ``x = (q, qd, torque)`` (6,), command ``u`` (2,) [N m], explicit
Euler ``x_{k+1} = f(x_k, u_k)`` with step ``dt``; the applied command is ``u_k (1 + c xi_k)`` componentwise,
``xi_k ~ N(0, I_2)``, so component ``i`` has standard deviation ``c |u_{k,i}|`` (``c`` = ``plant.noise``).

Equations implemented here (own derivation from the paper's formulation):

* Linearisation around the mean (noise-free) trajectory ``xbar_k``::

      dx_{k+1} = A_k dx_k + B_k diag(c u_k) xi_k,        A_k, B_k = d f / d(x, u) at (xbar_k, u_k)

  so the state covariance obeys ``Sigma_{k+1} = A_k Sigma_k A_k' + B_k diag(c^2 u_k^2) B_k'``,
  ``Sigma_0 = 0``, i.e. ``Sigma_j = sum_{k<j} Phi_{j,k+1} B_k diag(c^2 u_k^2) B_k' Phi_{j,k+1}'`` with
  ``Phi_{j,k+1} = A_{j-1} ... A_{k+1}``; the hand covariance is ``H_j Sigma_j H_j'``, ``H_j = [J(qbar_j), 0, 0]``.
* Cost (following the paper's post-movement period; its length is the choice of this module, by default
  ``T_post = T / 2``): the mean over the ``P + 1`` samples ``j = K ... K + P`` of the post-movement period
  ``[T, T + T_post]`` of ``trace(H_j Sigma_j H_j')`` [m^2], with the command zero after ``T`` (the arm then
  rests at the goal: zero velocity and torque are an equilibrium of the horizontal arm). It is a diagonal
  quadratic form in the commands::

      V(u) = c^2 sum_{k,i} w_{k,i} u_{k,i}^2,     w_{k,i} = b_{k,i}' S_{k+1} b_{k,i} / (P + 1)

  with ``b_{k,i}`` column ``i`` of ``B_k`` and the backward sum ``S_j = [j >= K] H_j' H_j + A_j' S_{j+1} A_j``.
  The noise scale ``c`` only scales ``V``: the optimal commands do not depend on it.
* Constraint: the mean reaches the goal at rest, ``xbar_K = (q_goal, 0, 0, 0, 0)`` (6 equations), and
  linearised ``xbar_K + C (u - ubar) = x_goal`` with ``C = [Phi_{K,1} B_0, ..., Phi_{K,K} B_{K-1}]`` (6, 2K).
* Iteration (sequential quadratic programming with ``w`` and ``C`` frozen at the current mean): the
  equality-constrained quadratic program ``min u' W u  s.t.  C u = d``, ``d = x_goal - xbar_K + C ubar``, has the
  closed form ``u = W^-1 C' (C W^-1 C')^-1 d``; re-simulate the nonlinear plant with ``u`` to get the new mean,
  relinearise, repeat until the endpoint error and the change of ``u`` are below tolerance. At convergence
  the nonlinear mean meets the constraint, and ``u`` minimises the variance linearised around its own mean
  (the derivative of ``w`` with respect to the mean trajectory is neglected, as in a Gauss-Newton step).

The reported ``endpoint_variance`` is ``trace(H_K Sigma_K H_K')`` [m^2], the hand variance at ``T``; the
minimised post-movement mean is :attr:`MinimumVarianceReach.post_variance`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_vector, positive_scalar
from mvreach.arms.protocols import Arm
from mvreach.evaluation.movement import Movement, Trajectory
from mvreach.evaluation.two_link import LI_TODOROV, TwoLinkArm

__all__ = [
    "HarrisWolpertModel",
    "MinimumVarianceReach",
    "hand_covariances",
    "minimum_variance_reach",
    "simulate",
    "state_covariances",
]

_STATE = 6


@dataclass(frozen=True)
class MinimumVarianceReach:
    """The planned minimum-variance reach and its linearised statistics.

    Attributes
    ----------
    t : FloatArray, shape (K + 1,)
        Sample times ``k dt`` [s], from 0 to T.
    x : FloatArray, shape (K + 1, 6)
        Mean state ``(q, qd, torque)`` [rad, rad/s, N m] (the noise-free nonlinear plant under ``u``).
    u : FloatArray, shape (K, 2)
        Open-loop command [N m], held over each step.
    hand : FloatArray, shape (K + 1, 2)
        Mean hand position [m].
    hand_covariance : FloatArray, shape (2, 2)
        Linearised hand covariance at T [m^2].
    endpoint_variance : float
        ``trace(hand_covariance)`` [m^2].
    post_variance : float
        The minimised cost: mean hand-variance trace over the post-movement period [m^2].
    endpoint_error : float
        Norm of the mean final state minus the goal state ``(q_goal, 0, 0)`` [mixed units].
    iterations : int
        Quadratic programs solved.
    """

    t: FloatArray
    x: FloatArray
    u: FloatArray
    hand: FloatArray
    hand_covariance: FloatArray
    endpoint_variance: float
    post_variance: float
    endpoint_error: float
    iterations: int


def simulate(plant: TwoLinkArm, x0: FloatArray, u: FloatArray, dt: float) -> FloatArray:
    """Noise-free rollout of the plant.

    Parameters
    ----------
    plant : TwoLinkArm
        The arm.
    x0 : ndarray, shape (6,)
        Initial state [rad, rad/s, N m].
    u : ndarray, shape (K, 2)
        Commands [N m].
    dt : float
        Step [s].

    Returns
    -------
    ndarray, shape (K + 1, 6)
        States ``x_0 ... x_K``.
    """
    x = np.empty((u.shape[0] + 1, _STATE))
    x[0] = x0
    for k in range(u.shape[0]):
        x[k + 1] = plant.step(x[k], u[k], dt)
    return x


def _linearize(plant: TwoLinkArm, x: FloatArray, u: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """``A_k`` (K, 6, 6) and ``B_k`` (K, 6, 2) along the trajectory ``x`` (K + 1, 6), ``u`` (K, 2)."""
    pairs = [plant.linearize(x[k], u[k], dt) for k in range(u.shape[0])]
    return np.array([a for a, _ in pairs]), np.array([b for _, b in pairs])


def state_covariances(plant: TwoLinkArm, x: ArrayLike, u: ArrayLike, dt: float) -> FloatArray:
    """Linearised state covariances ``Sigma_k`` along a mean trajectory under signal-dependent noise.

    ``Sigma_{k+1} = A_k Sigma_k A_k' + B_k diag(c^2 u_k^2) B_k'``, ``Sigma_0 = 0``, with ``c = plant.noise``.

    Parameters
    ----------
    plant : TwoLinkArm
        The arm (its ``noise`` is the noise scale ``c``).
    x : array_like, shape (K + 1, 6)
        Mean states [rad, rad/s, N m].
    u : array_like, shape (K, 2)
        Commands [N m].
    dt : float
        Step [s].

    Returns
    -------
    ndarray, shape (K + 1, 6, 6)
        ``Sigma_0 ... Sigma_K`` [state units squared].
    """
    states = np.asarray(x, dtype=float)
    commands = np.asarray(u, dtype=float)
    if states.ndim != 2 or states.shape[1] != _STATE or commands.shape != (states.shape[0] - 1, 2):
        raise ValueError(f"x must have shape (K + 1, 6) and u (K, 2), got {states.shape} and {commands.shape}")
    a, b = _linearize(plant, states, commands, dt)
    sigma = np.zeros((states.shape[0], _STATE, _STATE))
    for k in range(commands.shape[0]):
        noise = b[k] * (plant.noise * commands[k])  # B_k diag(c u_k)
        sigma[k + 1] = a[k] @ sigma[k] @ a[k].T + noise @ noise.T
    return sigma


def hand_covariances(plant: TwoLinkArm, x: ArrayLike, sigma: ArrayLike) -> FloatArray:
    """Hand covariances ``J(q_k) Sigma_qq,k J(q_k)'`` [m^2], shape (K + 1, 2, 2), from states (K + 1, 6) and
    state covariances (K + 1, 6, 6)."""
    states = np.asarray(x, dtype=float)
    covariances = np.asarray(sigma, dtype=float)
    jac = np.array([plant.hand_jacobian(state[:2]) for state in states])
    return np.asarray(jac @ covariances[:, :2, :2] @ np.transpose(jac, (0, 2, 1)))


def _weights_and_constraint(
    plant: TwoLinkArm, x: FloatArray, u: FloatArray, dt: float, post_steps: int
) -> tuple[FloatArray, FloatArray]:
    """Variance weights ``w`` (K, 2) (cost ``sum w u^2``, without ``c^2``) and the constraint matrix ``C`` (6, 2K)."""
    steps = u.shape[0]
    a, b = _linearize(plant, x, u, dt)
    rest = x[-1]  # the post-movement period is linearised at the current final state, command zero
    a_post, _ = plant.linearize(rest, np.zeros(2), dt)
    jac = plant.hand_jacobian(rest[:2])
    h_rest = np.zeros((2, _STATE))
    h_rest[:, :2] = jac
    p_rest = h_rest.T @ h_rest / (post_steps + 1)
    # S_K = sum_{m=0..P} (A_post^m)' P A_post^m: hand variance over the post period per unit covariance at T
    s = p_rest.copy()
    for _ in range(post_steps):
        s = p_rest + a_post.T @ s @ a_post
    weights = np.empty((steps, 2))
    constraint = np.empty((_STATE, 2 * steps))
    phi = np.eye(_STATE)  # Phi_{K,k+1}
    for k in range(steps - 1, -1, -1):
        weights[k] = np.einsum("ji,jl,li->i", b[k], s, b[k])  # b_{k,i}' S_{k+1} b_{k,i}
        constraint[:, 2 * k : 2 * k + 2] = phi @ b[k]
        s = a[k].T @ s @ a[k]  # S_k (no cost before T)
        phi = phi @ a[k]
    return weights, constraint


def minimum_variance_reach(
    plant: TwoLinkArm,
    start: ArrayLike,
    goal: ArrayLike,
    duration: float,
    *,
    dt: float = 0.01,
    post_fraction: float = 0.5,
    max_iterations: int = 50,
    tolerance: float = 1e-9,
) -> MinimumVarianceReach:
    """The open-loop command that brings the mean arm to ``goal`` at rest at T with least endpoint variance.

    Parameters
    ----------
    plant : TwoLinkArm
        The arm and its noise scale.
    start, goal : array_like, shape (2,)
        Joint angles [rad]; the arm starts at rest with zero torque and must end so.
    duration : float
        Movement time T [s] > 0; the step is ``T / K`` with ``K = max(round(T / dt), 4)``.
    dt : float
        Nominal time step [s] > 0.
    post_fraction : float
        Length of the post-movement period over which the hand variance is averaged, as a fraction of T (> 0;
        the period must span at least two steps).
    max_iterations : int
        Largest number of quadratic programs.
    tolerance : float
        Convergence: endpoint error [mixed units] and largest command change [N m] both below it.

    Returns
    -------
    MinimumVarianceReach
        The plan. If it did not converge in ``max_iterations`` a ``RuntimeError`` is raised.
    """
    q_start = as_vector("start", start, 2)
    q_goal = as_vector("goal", goal, 2)
    total = positive_scalar("duration", duration)
    nominal = positive_scalar("dt", dt)
    fraction = positive_scalar("post_fraction", post_fraction)
    steps = max(round(total / nominal), 4)
    step = total / steps
    post_steps = round(fraction * steps)
    if post_steps < 2:
        # u_{K-1} reaches the hand position only two steps after T (command -> torque -> velocity -> angle)
        raise ValueError(f"post_fraction must give a post-movement period of at least 2 steps, got {fraction}")
    x0 = np.concatenate([q_start, np.zeros(4)])
    goal_state = np.concatenate([q_goal, np.zeros(4)])
    u = np.zeros((steps, 2))
    x = simulate(plant, x0, u, step)
    iteration = 0
    while True:
        iteration += 1
        if iteration > max_iterations:
            raise RuntimeError(f"minimum_variance_reach did not converge in {max_iterations} iterations")
        weights, constraint = _weights_and_constraint(plant, x, u, step, post_steps)
        inverse = 1.0 / weights.reshape(-1)
        rhs = goal_state - x[-1] + constraint @ u.reshape(-1)
        gram = (constraint * inverse) @ constraint.T  # C W^-1 C'
        u_new = (inverse * (constraint.T @ np.linalg.solve(gram, rhs))).reshape(steps, 2)
        change = float(np.max(np.abs(u_new - u)))
        u = u_new
        x = simulate(plant, x0, u, step)
        error = float(np.linalg.norm(x[-1] - goal_state))
        if error < tolerance and change < tolerance * max(1.0, float(np.max(np.abs(u)))):
            break
    sigma = state_covariances(plant, x, u, step)
    hand_cov = hand_covariances(plant, x, sigma)
    weights, _ = _weights_and_constraint(plant, x, u, step, post_steps)
    return MinimumVarianceReach(
        t=np.arange(steps + 1, dtype=np.float64) * step,
        x=x,
        u=u,
        hand=plant.hand(x[:, :2]),
        hand_covariance=hand_cov[-1],
        endpoint_variance=float(np.trace(hand_cov[-1])),
        post_variance=float(plant.noise**2 * np.sum(weights * u**2)),
        endpoint_error=error,
        iterations=iteration,
    )


@dataclass(frozen=True)
class HarrisWolpertModel:
    """Harris & Wolpert (1998) minimum variance as a comparison :class:`~mvreach.evaluation.movement.Model`.

    Parameters
    ----------
    plant : TwoLinkArm
        The arm dynamics and noise; for a movement on a two-link arm with other segment lengths, the plant
        takes those lengths and keeps its masses, centres of mass and inertias.
    dt : float
        Nominal time step [s].
    post_fraction : float
        Post-movement period of the cost, as a fraction of the movement time.
    name : str
        Name in the tables.
    """

    plant: TwoLinkArm = field(default_factory=lambda: LI_TODOROV)
    dt: float = 0.01
    post_fraction: float = 0.5
    name: str = "harris_wolpert"

    def plant_for(self, arm: Arm | None) -> TwoLinkArm:
        """The plant with the segment lengths of ``arm`` (a two-link arm with ``lengths``, shape (2,) [m])."""
        lengths = getattr(arm, "lengths", None)
        if lengths is None or np.shape(lengths) != (2,):
            raise ValueError(f"HarrisWolpertModel needs a planar two-link arm, got {type(arm).__name__}")
        lengths = np.asarray(lengths, dtype=float)
        if np.array_equal(lengths, self.plant.lengths):
            return self.plant
        return dataclasses.replace(self.plant, lengths=lengths.copy())

    def plan(self, movement: Movement) -> Trajectory:
        """Plan the minimum-variance reach; ``endpoint_variance`` is the hand variance trace at T [m^2]."""
        plant = self.plant_for(movement.arm)
        reach = minimum_variance_reach(
            plant,
            movement.start,
            movement.goal,
            movement.total_time,
            dt=self.dt,
            post_fraction=self.post_fraction,
        )
        return Trajectory(
            t=reach.t,
            q=reach.x[:, :2].copy(),
            hand=reach.hand,
            endpoint_variance=reach.endpoint_variance,
        )
