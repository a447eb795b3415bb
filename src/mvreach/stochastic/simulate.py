"""simulate(): Monte Carlo of the stochastic closed loop (eq. 39) by Ito Euler-Maruyama.

Each step of length h draws independent standard normals xi and updates, for every sample and joint,

    q  <- q + qd h,        qd <- qd + u h + sqrt(sigma) |u| sqrt(h) xi,

with u = law(t, q, qd) evaluated at the start of the step (the Ito convention). With a lag (docs/lag_law.md)
the noise enters the command and passes the lag:

    q <- q + qd h,    qd <- qd + qdd h,    qdd <- qdd + (u - qdd) / lag h + sqrt(sigma) |u| / lag sqrt(h) xi.

The law is the paper's,
aimed at ``goal`` with zero goal velocity, over the movement [0, t_f]. The endpoint distribution is
heavy-tailed (docs/method.md): sample variances converge slowly; :mod:`mvreach.stochastic.moments` is exact.

Step size. The closed loop is stiff: its fastest rate is about 1/sigma (the velocity gain of eq. 44), or
1/lag + 1/sigma with a lag, whatever the requested output rate. Explicit Euler-Maruyama diverges in the mean
once h > 2 sigma (lag 0: qd <- (1 - h/sigma) qd + ...) and in mean square once h > sigma (the second moment of
qd is multiplied by (1 - h/sigma)^2 + h/sigma per step), and it is inaccurate well before. So ``dt`` sets the
rate at which the state is stored, and every step of length ``dt`` is split into ``substeps`` Euler-Maruyama
steps of length h with ``h rho <= STEP_FRACTION``, where rho bounds the moduli of the closed-loop eigenvalues
over [0, t_f] (Fujiwara's bound on the roots of the characteristic polynomial, between the largest modulus and
twice it). For the paper's law with the default weights rho = 2 / sigma, so h <= sigma / 40 (and
h <= 1 / (40 (1/lag + 1/sigma)) with a lag). Measured at that step, against :mod:`mvreach.stochastic.moments`: the Euler
bias of the endpoint mean is below 0.5 % of the amplitude (1.2 % of amplitude / sigma for the velocity; worst
of 400 random movements with t_f / sigma in [0.5, 30]); that
of the endpoint variances is 4-12 % for t_f / sigma <= 16 and about 30 % at 40 (1-10 % and 6-13 % with a lag).
Both are O(h): a smaller ``dt`` makes them smaller. Monte Carlo variances scatter more than that anyway
(docs/method.md).

Cost: about 30 ns x n_samples x n per Euler-Maruyama step (measured on 2 shared cores; most of it is the normal
draws, the compiled update takes 5 ns), with at least t_f / dt and about t_f rho / STEP_FRACTION
(= 40 t_f / sigma for the paper's law) steps: 1,000 samples at sigma = 0.2 and t_f = 0.8 s take 25 ms (800 steps
of dt = 1 ms, as before), at sigma = 2e-4 5 s (160,000 steps). Runs beyond
:data:`MAX_STEPS` steps, :data:`MAX_WORK` sample-joint-steps or :data:`MAX_BYTES` of arrays are refused
before anything is allocated, with a ValueError that says why (t_f / sigma = 1e5 is refused in
milliseconds). For long horizons use :func:`mvreach.endpoint_moments`, which is exact and fast (0.06 s at
t_f / sigma = 1e4; beyond about 2e4 solve_gains refuses its grid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import ArrayLike
from tqdm import tqdm

from mvreach._checks import FloatArray, count, flag, positive_scalar, single_movement
from mvreach.core.gains import Gains, solve_gains
from mvreach.core.law import FeedbackLaw
from mvreach.core.weights import check_lag
from mvreach.stochastic.moments import check_finite_gains

#: Largest Euler-Maruyama step h as a fraction of the closed loop's time scale: h rho <= STEP_FRACTION.
STEP_FRACTION = 0.05
#: Most Euler-Maruyama steps of one simulate() call: t_f / sigma up to 5e4 for the paper's law (40 steps per
#: sigma), beyond which the exact moments are the tool.
MAX_STEPS = 2_000_000
#: Most sample-joint-steps (n_samples x n x steps) of one call: about two minutes at 30 ns each.
MAX_WORK = 4_000_000_000
#: Most bytes of the stored ensemble plus the working arrays of one call (2 GiB).
MAX_BYTES = 2**31
#: Most steps per block (gains evaluated and normals drawn at once).
_GAIN_BLOCK = 4096
#: Most normal draws per block (128 KiB: fresh memory is slow to fault in on these VMs, and caches stay warm).
_NORMALS_PER_BLOCK = 2**14
#: States below this fraction of the amplitude are set to 0: the paths decay like exp(-t / (2 sigma)) and
#: would otherwise reach subnormal floats, whose arithmetic is many times slower.
_FLUSH = 1e-60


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
        Output step [s]: ``t_f`` divided by a whole number of steps, at most the requested ``dt``. The stored
        times are multiples of it.
    qdd : ndarray, shape (S, N, n), or None
        Joint accelerations [rad/s^2] with a lag (a state of the lagged plant); None for lag 0.
    substeps : int
        Euler-Maruyama steps per output step (module docstring): the integration step is :attr:`step`.
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    dt: float
    qdd: FloatArray | None = None
    substeps: int = 1

    @property
    def step(self) -> float:
        """Euler-Maruyama step h [s] actually used, ``dt / substeps``."""
        return self.dt / self.substeps

    @property
    def endpoint(self) -> FloatArray:
        """(q, qd) at t_f of every sample, shape (S, 2n), positions first; (q, qd, qdd), (S, 3n), with a lag."""
        parts = [self.q[:, -1], self.qd[:, -1]] + ([] if self.qdd is None else [self.qdd[:, -1]])
        return np.concatenate(parts, axis=1)


def fastest_rate(gains: Gains) -> float:
    """Bound rho [1/s] on the moduli of the closed-loop eigenvalues of every joint over [0, t_f].

    The error dynamics of a joint under the law are a companion matrix with characteristic polynomial
    ``z^2 + K_v z + K_e`` (lag 0) or ``z^3 + (1 + K_a) / lag z^2 + K_v / lag z + K_e / lag``; Fujiwara's bound
    ``2 max(|a_{d-1}|, |a_{d-2}|^(1/2), ..., |a_0 / 2|^(1/d))`` on the roots is at most twice the largest
    modulus. Taken over the gain grid; ValueError if a gain is not finite.
    """
    check_finite_gains(gains)
    feedback = gains.feedback  # (N, n, 3): K_e, K_v, K_a
    k_e, k_v, k_a = np.abs(np.moveaxis(feedback, -1, 0))
    if not gains.has_lag:
        bound = np.maximum(k_v, np.sqrt(k_e / 2.0))
    else:
        lag = gains.lag
        bound = np.maximum(np.maximum((1.0 + k_a) / lag, np.sqrt(k_v / lag)), np.cbrt(k_e / (2.0 * lag)))
    return 2.0 * float(bound.max())


def _check_seed(seed: object) -> np.random.Generator:
    """The generator of ``seed`` (an int >= 0, a Generator or None), or a TypeError/ValueError naming it."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(None if seed is None else count("seed", seed, minimum=0))


def _refuse_steps(steps: float, step: float, rate: float, t_f: float, sigma: FloatArray, lag: FloatArray) -> None:
    """ValueError if ``steps`` Euler-Maruyama steps exceed :data:`MAX_STEPS`."""
    if steps <= MAX_STEPS:
        return
    about = "2 / sigma" if not (lag > 0.0).any() else "2 (1/lag + 1/sigma)"
    lag_text = "" if not (lag > 0.0).any() else f", lag = {lag} s"
    raise ValueError(
        f"simulate needs about {steps:.3g} Euler-Maruyama steps (more than MAX_STEPS = {MAX_STEPS:.0e}) over "
        f"duration = {t_f:g} s: the step must be at most dt = {step:.3g} s and at most STEP_FRACTION / rho = "
        f"{STEP_FRACTION / rate:.3g} s for stability and accuracy, with rho = {rate:.3g} 1/s bounding the closed "
        f"loop's fastest rate (about {about}, sigma = {sigma}{lag_text}). Use a larger dt, a larger sigma or a "
        "shorter duration, or endpoint_moments() for the exact mean and covariance"
    )


@nb.njit(cache=True)
def _euler_maruyama_steps(  # type: ignore[no-untyped-def]
    gain, h, noise_scale, lag, lagged, normals, error, velocity, acceleration
):  # pragma: no cover - numba
    """Advance every sample by ``normals.shape[0]`` Euler-Maruyama steps of length ``h``, in place.

    ``gain`` (K, n, 3) holds (K_e, K_v, K_a) at the start of each step, ``normals`` (K, S, n) the standard
    normal draws, ``noise_scale`` (n,) sqrt(sigma h); the states (S, n) are in units of the amplitude. A state
    that falls below :data:`_FLUSH` is set to 0.
    """
    steps, samples, n = normals.shape
    for k in range(steps):
        for i in range(samples):
            for j in range(n):
                e, v, a = error[i, j], velocity[i, j], acceleration[i, j]
                u = -gain[k, j, 0] * e - gain[k, j, 1] * v
                if lagged:
                    u -= gain[k, j, 2] * a
                noise = noise_scale[j] * abs(u) * normals[k, i, j]
                e += v * h
                if lagged:
                    v += a * h
                    a += ((u - a) * h + noise) / lag[j]
                else:
                    v += u * h + noise
                error[i, j] = e if abs(e) >= _FLUSH else 0.0
                velocity[i, j] = v if abs(v) >= _FLUSH else 0.0
                acceleration[i, j] = a if abs(a) >= _FLUSH else 0.0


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
        Start positions and the law's target q-bar [rad] (the posture the law drives toward, as the paper aims it;
        no landing correction).
    duration : float
        Movement time t_f [s] > 0.
    sigma : float or array_like, shape (n,)
        Variance scale factors > 0: they set both the law and the noise (eq. 39).
    n_samples : int
        Number of sample paths S >= 1 (bounded by :data:`MAX_BYTES` and :data:`MAX_WORK`).
    seed : int, numpy.random.Generator or None
        Seed (>= 0) or generator of the normal draws; the same seed gives the same ensemble.
    dt : float
        Largest output step [s] > 0; the step used divides t_f exactly. The Euler-Maruyama step is this step
        divided by :attr:`Ensemble.substeps`, small enough for the closed loop's stiffness (module docstring).
    weights : array_like, shape (2n,) or, with lag > 0, (3n,), optional
        ``diag(D)``, positions first.
    save_every : int, optional
        Store every this many output steps (and always t_f); default about 100 stored times.
    progress : bool
        Show a tqdm progress bar over the Euler-Maruyama steps (for large ensembles).
    lag : float or array_like, shape (n,)
        Lag [s] >= 0 of the smooth-onset law; with lag > 0 every path starts at rest with zero acceleration.

    Returns
    -------
    Ensemble

    Raises
    ------
    ValueError
        For bad input, and for runs beyond :data:`MAX_STEPS`, :data:`MAX_WORK` or :data:`MAX_BYTES` (checked
        before anything is allocated).
    """
    q0, target, t_f, s = single_movement(start, goal, duration, sigma)
    n = q0.shape[0]
    step = positive_scalar("dt", dt)
    samples = count("n_samples", n_samples, minimum=1)
    rng = _check_seed(seed)
    show_progress = flag("progress", progress)
    lags = check_lag(lag, n)
    n_steps = max(1, math.ceil(t_f / step - 1e-9))
    # K_v = 1/sigma (eq. 44) and (1 + K_a) / lag = 1/lag + 1/sigma (eq. L8) make fastest_rate() at least twice
    # these rates: hopeless runs are refused before the gains are solved
    lower_rate = 2.0 * float(np.max(1.0 / s if not (lags > 0.0).any() else 1.0 / lags + 1.0 / s))
    _refuse_steps(max(n_steps, t_f * lower_rate / STEP_FRACTION), step, lower_rate, t_f, s, lags)
    step = t_f / n_steps
    stride = max(1, n_steps // 100) if save_every is None else count("save_every", save_every, minimum=1)
    law = FeedbackLaw(solve_gains(s, t_f, target, weights, lag=lags))
    rate = fastest_rate(law.gains)
    substeps = max(1, math.ceil(step * rate / STEP_FRACTION - 1e-9))
    total = n_steps * substeps
    _refuse_steps(total, step, rate, t_f, s, lags)
    saved = [k for k in range(0, n_steps, stride)] + [n_steps]
    states = 3 if law.has_lag else 2
    memory = 8 * samples * n * (states * len(saved) + 8)
    if memory > MAX_BYTES:
        raise ValueError(
            f"simulate would need {memory / 2**30:.3g} GiB for n_samples = {samples} samples of {len(saved)} "
            f"stored times, more than MAX_BYTES = {MAX_BYTES / 2**30:g} GiB: use fewer samples or a larger "
            "save_every"
        )
    if samples * n * total > MAX_WORK:
        raise ValueError(
            f"simulate would take n_samples x n x steps = {samples} x {n} x {total} = {samples * n * total:.3g} "
            f"sample-joint-steps, more than MAX_WORK = {MAX_WORK:.0e} (about 30 ns each): use fewer samples, "
            f"or a larger dt (now {step:.3g} s, split into {substeps} steps for sigma = {s})"
        )
    h = step / substeps
    noise_scale = np.sqrt(s * h)
    q_out = np.empty((samples, len(saved), n))
    qd_out = np.empty_like(q_out)
    qdd_out = np.empty_like(q_out) if law.has_lag else None
    # the loop is linear and homogeneous in the amplitude: integrate in units of |start - goal| per joint
    scale = np.abs(q0 - target)
    scale[scale == 0.0] = 1.0
    error = np.broadcast_to((q0 - target) / scale, (samples, n)).copy()
    velocity = np.zeros((samples, n))
    acceleration = np.zeros((samples, n))
    block = max(1, min(_GAIN_BLOCK, total, _NORMALS_PER_BLOCK // (samples * n)))
    draws = np.empty((block, samples, n))  # reused: the normals of one block
    k = 0
    with tqdm(total=total, desc="simulate", unit="step", disable=not show_progress, leave=False) as bar:
        for slot, stored in enumerate(saved):
            while k < stored * substeps:  # advance to the next stored time, a block of steps at a time
                end = min(stored * substeps, k + block)
                gain = np.ascontiguousarray(law.feedback(np.arange(k, end) * h))  # (steps, n, 3): K_e, K_v, K_a
                normals = rng.standard_normal(out=draws[: end - k])
                _euler_maruyama_steps(gain, h, noise_scale, lags, law.has_lag, normals, error, velocity, acceleration)
                bar.update(end - k)
                k = end
            with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below, by name
                # the start as given, bit for bit (error * scale + target rounds it where q0 - target is inexact)
                q_out[:, slot] = q0 if k == 0 else error * scale + target
                qd_out[:, slot] = velocity * scale
                if qdd_out is not None:
                    qdd_out[:, slot] = acceleration * scale
    outputs = [q_out, qd_out] + ([] if qdd_out is None else [qdd_out])
    if not all(np.isfinite(array).all() for array in outputs):
        raise ValueError(
            "the sample paths overflow float64: the amplitude |start - goal| = "
            f"{np.abs(q0 - target).max():.3g} rad "
            f"times the law's gains (up to {rate:.3g}^2 1/s^2) is too large to represent; scale the movement down"
        )
    t = np.asarray(saved, dtype=float) * step
    return Ensemble(t=t, q=q_out, qd=qd_out, dt=step, qdd=qdd_out, substeps=substeps)
