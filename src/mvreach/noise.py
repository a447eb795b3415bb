"""simulate(): Monte Carlo of the stochastic closed loop (eq. 39) by Ito Euler-Maruyama.

Each step of length dt draws independent standard normals xi and updates, for every sample and joint,

    q  <- q + qd dt,        qd <- qd + u dt + sqrt(sigma) |u| sqrt(dt) xi,

with u = law(t, q, qd) evaluated at the start of the step (the Ito convention). With a lag (docs/lag_law.md)
the noise enters the command and passes the lag:

    q <- q + qd dt,    qd <- qd + qdd dt,    qdd <- qdd + (u - qdd) / lag dt + sqrt(sigma) |u| / lag sqrt(dt) xi.

The law is the paper's,
aimed at ``goal`` with zero goal velocity, over the movement [0, t_f]. The endpoint distribution is
heavy-tailed (DESIGN.md section 2): sample variances converge slowly; :mod:`mvreach.moments` is exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from tqdm import tqdm

from mvreach._checks import FloatArray, positive_scalar, single_movement
from mvreach.gains import solve_gains
from mvreach.law import FeedbackLaw


@dataclass(frozen=True)
class Ensemble:
    """Monte Carlo sample paths.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Stored times [s]; always ends at t_f.
    q, qd : ndarray, shape (S, N, n)
        Joint positions [rad] and velocities [rad/s] of the S samples at the stored times.
    dt : float
        Euler-Maruyama step [s] actually used (``t_f`` divided by a whole number of steps).
    qdd : ndarray, shape (S, N, n), or None
        Joint accelerations [rad/s^2] with a lag (a state of the lagged plant); None for lag 0.
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    dt: float
    qdd: FloatArray | None = None

    @property
    def endpoint(self) -> FloatArray:
        """(q, qd) at t_f of every sample, shape (S, 2n), positions first; (q, qd, qdd), (S, 3n), with a lag."""
        parts = [self.q[:, -1], self.qd[:, -1]] + ([] if self.qdd is None else [self.qdd[:, -1]])
        return np.concatenate(parts, axis=1)


def simulate(
    start: ArrayLike,
    goal: ArrayLike,
    duration: float,
    sigma: ArrayLike,
    n_samples: int = 1000,
    seed: int | np.random.Generator | None = 0,
    dt: float = 1e-3,
    weights: ArrayLike | None = None,
    save_every: int | None = None,
    progress: bool = False,
    lag: ArrayLike = 0.0,
) -> Ensemble:
    """Simulate ``n_samples`` noisy movements from rest at ``start`` under the law aimed at ``goal``.

    Parameters
    ----------
    start, goal : array_like, shape (n,)
        Start positions and the law's goal qbar [rad].
    duration : float
        Movement time t_f [s] > 0.
    sigma : float or array_like, shape (n,)
        Variance scale factors > 0: they set both the law and the noise (eq. 39).
    n_samples : int
        Number of sample paths S >= 1.
    seed : int, numpy.random.Generator or None
        Seed or generator of the normal draws; the same seed gives the same ensemble.
    dt : float
        Largest Euler-Maruyama step [s] > 0; the step used divides t_f exactly.
    weights : array_like, shape (2n,) or, with lag > 0, (3n,), optional
        ``diag(D)``, positions first.
    save_every : int, optional
        Store every this many steps (and always t_f); default about 100 stored times.
    progress : bool
        Show a tqdm progress bar over the time steps (for large ensembles).
    lag : float or array_like, shape (n,)
        Lag [s] >= 0 of the smooth-onset law; with lag > 0 every path starts at rest with zero acceleration.

    Returns
    -------
    Ensemble
    """
    q0, qbar, t_f, s = single_movement(start, goal, duration, sigma)
    n = q0.shape[0]
    step = positive_scalar("dt", dt)
    if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer) or n_samples < 1:
        raise ValueError(f"n_samples must be a positive integer, got {n_samples!r}")
    if seed is not None and not isinstance(seed, int | np.integer | np.random.Generator):
        raise TypeError(f"seed must be an int, a numpy.random.Generator or None, got {type(seed).__name__}")
    n_steps = max(1, math.ceil(t_f / step - 1e-9))
    step = t_f / n_steps
    stride = max(1, n_steps // 100) if save_every is None else int(save_every)
    if stride < 1:
        raise ValueError(f"save_every must be a positive integer, got {save_every!r}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    law = FeedbackLaw(solve_gains(s, t_f, qbar, weights, lag=lag))
    lags = law.gains.lag
    gain = law.feedback(np.arange(n_steps) * step)  # (n_steps, n, 3): K_e, K_v, K_a
    noise_scale = np.sqrt(s * step)
    saved = [k for k in range(0, n_steps, stride)] + [n_steps]
    q_out = np.empty((n_samples, len(saved), n))
    qd_out = np.empty_like(q_out)
    qdd_out = np.empty_like(q_out) if law.has_lag else None
    error = np.broadcast_to(q0 - qbar, (n_samples, n)).copy()
    velocity = np.zeros((n_samples, n))
    acceleration = np.zeros((n_samples, n))
    slot = 0
    for k in tqdm(range(n_steps + 1), desc="simulate", unit="step", disable=not progress, leave=False):
        if k == saved[slot]:
            q_out[:, slot] = error + qbar
            qd_out[:, slot] = velocity
            if qdd_out is not None:
                qdd_out[:, slot] = acceleration
            slot += 1
        if k == n_steps:
            break
        u = -gain[k, :, 0] * error - gain[k, :, 1] * velocity
        if qdd_out is not None:
            u -= gain[k, :, 2] * acceleration
        error += velocity * step
        noise = noise_scale * np.abs(u) * rng.standard_normal((n_samples, n))
        if qdd_out is None:
            velocity += u * step + noise
        else:
            velocity += acceleration * step
            acceleration += ((u - acceleration) * step + noise) / lags
    return Ensemble(t=np.asarray(saved, dtype=float) * step, q=q_out, qd=qd_out, dt=step, qdd=qdd_out)
