"""rollout(): the noise-free closed-loop motion of the law in joint space, with settling phase and exact landing.

Landing. The noise-free motion of every joint is linear in its amplitude: with the law aimed at qbar,
``q(t) - qbar = (q(0) - qbar) Phi(t)`` during the movement, and the settling phase (:mod:`mvreach.core.settle`)
is linear in the state at t_f. So the arm ends at ``qbar + kappa (q(0) - qbar)`` with a residual fraction
kappa that depends only on (t_f / sigma, P0, T_s). Aiming the law at ``qbar = (goal - kappa start) /
(1 - kappa)`` therefore lands exactly at ``goal`` (``aim="goal"``, the default). ``aim="paper"`` aims the
law at the goal itself, as the paper does; the arm then stops short of it, by the bias of the minimum
variance trade-off.

The core knows no arms: :func:`mvreach.reach` (:mod:`mvreach.planning.reach`) adds them, hand goals,
``sigma="auto"``, presets and rate limits on top of :func:`rollout`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import (
    FloatArray,
    as_positions,
    choice,
    positive_per_joint,
    positive_scalar,
    settling_time,
)
from mvreach._recent import Recent
from mvreach.core.motion import Motion
from mvreach.core.sampling import landing_target, sample_motion
from mvreach.core.weights import check_lag, check_lag_ratio, check_weights

__all__ = ["DEFAULT_RATE", "DEFAULT_SETTLE", "DEFAULT_SIGMA", "Rollout", "rollout"]

#: Variance scale factor used when none is given [dimensionless, acts like a time constant in s].
DEFAULT_SIGMA = 0.2
#: Settling time [s] after t_f used when none is given (the paper's 0.3 s, section 4.1).
DEFAULT_SETTLE = 0.3
#: Sampling rate [Hz] used when none is given.
DEFAULT_RATE = 1000.0
#: The paper's movement time t_f [s] (section 4.1), which its settling time :data:`DEFAULT_SETTLE` follows.
PAPER_DURATION = 0.8
#: The paper's settling time as a share of t_f, ``settle_share`` = 0.3 / 0.8 (used where t_f is searched).
PAPER_SETTLE_SHARE = DEFAULT_SETTLE / PAPER_DURATION
#: The paper's settling time as a share of the whole time T = t_f + T_s, 0.3 / 1.1 (the share of a recorded
#: duration given to settling, as :attr:`mvreach.planning.preset.Preset.settle_fraction`).
PAPER_SETTLE_FRACTION = DEFAULT_SETTLE / (PAPER_DURATION + DEFAULT_SETTLE)

#: The checked (sigma, lag, weights) of recent settings given as plain numbers or small arrays (a preset's), by
#: :func:`_plain_settings_key`: a control loop replans with the same ones, and their checks cost a quarter of a
#: small replan.
_RECENT_SETTINGS: Recent[tuple[object, ...], tuple[FloatArray, FloatArray, FloatArray]] = Recent(64)


@dataclass(frozen=True)
class Rollout:
    """A checked joint-space problem: B start/goal pairs and the law's settings, ready to sample at any t_f.

    Attributes
    ----------
    start, goal : ndarray, shape (B, n)
        Start and goal joint positions [rad].
    sigma, lag : ndarray, shape (B, n)
        Variance scale factors and lags [s].
    weights : ndarray, shape (B, 2n) or (B, 3n)
        ``diag(D)``.
    rate : float
        Sampling rate [Hz].
    land : bool
        True to aim for exact landing at the goal (``aim="goal"``).
    dtype : type
        numpy float type of the sampled arrays.
    batched : bool
        Whether the caller gave a batch (the result keeps its batch axis).
    joint_names : tuple of str, or None
        Names carried into the Motion.
    """

    start: FloatArray
    goal: FloatArray
    sigma: FloatArray
    lag: FloatArray
    weights: FloatArray
    rate: float
    land: bool
    dtype: type
    batched: bool
    joint_names: tuple[str, ...] | None = None

    @classmethod
    def from_postures(
        cls,
        start: FloatArray,
        goal: FloatArray,
        batched: bool,
        sigma: ArrayLike,
        weights: ArrayLike | None = None,
        lag: ArrayLike | None = None,
        rate: float = DEFAULT_RATE,
        aim: str = "goal",
        dtype: str = "float64",
        joint_names: tuple[str, ...] | None = None,
    ) -> Rollout:
        """Validate the settings of :func:`rollout` (see there) for start and goal already checked and broadcast
        (:func:`broadcast_postures`), (B, n), and broadcast the settings to the batch."""
        batch, n_joints = start.shape
        rate_hz = positive_scalar("rate", rate)
        if not math.isfinite(1.0 / rate_hz):
            raise ValueError(f"rate must be a rate whose sample period 1 / rate is finite, got {rate_hz:g} Hz")
        land = choice("aim", aim, ("goal", "paper")) == "goal"
        out_type = {"float64": np.float64, "float32": np.float32}[choice("dtype", dtype, ("float64", "float32"))]
        key = _plain_settings_key(sigma, lag, weights, n_joints, batch)
        checked = _RECENT_SETTINGS.get(key) if key is not None else None
        if checked is None:
            sigma_b = positive_per_joint("sigma", sigma, n_joints, batch=batch)
            lag_b = check_lag(0.0 if lag is None else lag, n_joints, batch=batch)
            check_lag_ratio(lag_b, sigma_b)
            weights_b = check_weights(weights, n_joints, batch=batch, lag=lag_b)
            if key is not None:
                _RECENT_SETTINGS.keep(key, (_private(sigma_b), _private(lag_b), _private(weights_b)))
        else:  # the same checks passed before for these numbers: their results, each problem owning its own
            sigma_b, lag_b, weights_b = (_owned(values) for values in checked)
        # the fields set at once: the frozen __init__'s ten object.__setattr__ cost 2 us of a replan
        made = object.__new__(cls)
        made.__dict__.update(start=start, goal=goal, sigma=sigma_b, lag=lag_b, weights=weights_b, rate=rate_hz,
                             land=land, dtype=out_type, batched=batched, joint_names=joint_names)  # fmt: skip
        return made

    def with_postures(self, start: FloatArray, goal: FloatArray) -> Rollout:
        """This problem for other postures of the same shape (B, n), checked and broadcast as for
        :meth:`from_postures`: the same checked settings, each problem owning its own (copies of writable arrays, as
        there)."""
        if start.shape != self.start.shape or goal.shape != self.goal.shape:
            raise ValueError(
                f"with_postures takes postures of shape {self.start.shape}, got {start.shape}, {goal.shape}"
            )
        made = object.__new__(Rollout)
        made.__dict__.update(self.__dict__)
        made.__dict__.update(start=start, goal=goal, sigma=_owned(self.sigma), lag=_owned(self.lag),
                             weights=_owned(self.weights))  # fmt: skip
        return made

    def with_sigma(self, start: FloatArray, goal: FloatArray, sigma: ArrayLike) -> Rollout:
        """:meth:`with_postures` with another ``sigma`` (as :meth:`from_postures` takes it), checked as there (> 0
        per joint, and against the lag: :func:`~mvreach.core.weights.check_lag_ratio`); the lag and weights
        are this problem's, whose checks do not read sigma. For ``sigma="auto"``, whose sigma reads the postures."""
        made = self.with_postures(start, goal)
        sigma_b = positive_per_joint("sigma", sigma, self.sigma.shape[1], batch=self.sigma.shape[0])
        check_lag_ratio(made.lag, sigma_b)
        made.__dict__["sigma"] = sigma_b
        return made

    def landing_target(self, duration: float, settle: float) -> FloatArray:
        """The law's target q-bar (n,) of :meth:`sample`'s motion for a single problem, to the bit, without
        sampling it (:func:`mvreach.core.sampling.landing_target`)."""
        if self.start.shape[0] != 1:
            raise ValueError(f"landing_target takes a single motion, got a batch of {self.start.shape[0]}")
        settling_time(settle, duration)
        return landing_target(
            self.start, self.goal, duration, settle, self.rate, self.sigma, self.weights, self.lag, self.land
        )

    def sample(self, duration: float, settle: float, single: bool = False) -> Motion:
        """The batch of motions with movement time ``duration`` [s] and settling time ``settle`` [s], (B, N, n);
        with ``single``, for a single problem (B = 1), its one motion (N, n) (``first()`` of the batch)."""
        settling_time(settle, duration)  # 0 or at least MIN_SETTLE_RATIO x duration
        if single and self.start.shape[0] != 1:
            raise ValueError(f"single takes a single motion, got a batch of {self.start.shape[0]}")
        return sample_motion(
            self.start, self.goal, duration, settle, self.rate, self.sigma, self.weights, self.lag, self.land,
            self.dtype, self.joint_names, single,
        )  # fmt: skip


def _plain_settings_key(
    sigma: object, lag: object, weights: object, n_joints: int, batch: int
) -> tuple[object, ...] | None:
    """The cache key of settings given as plain numbers or small float64 arrays (sigma, lag, weights; lag and
    weights may be None), with the exact bits of each number (``float.hex``: -0.0 is not 0.0; an array's bytes
    and shape); None for any other settings (those are checked every time)."""
    key: list[object] = [n_joints, batch]
    for value in (sigma, lag, weights):
        if value is None:
            key.append(None)
        elif type(value) in (float, int):
            key.append(float(value).hex())  # type: ignore[arg-type]
        elif type(value) is np.ndarray and value.dtype == np.float64 and value.size <= 64:
            key.append((value.shape, value.tobytes()))
        else:
            return None
    return tuple(key)


def _private(values: FloatArray) -> FloatArray:
    """A copy for the settings cache, as writable as ``values``: a read-only result may be a view of the caller's
    array (a broadcast), which the caller could change later."""
    copy = np.array(values)
    copy.flags.writeable = values.flags.writeable
    return copy


def _owned(values: FloatArray) -> FloatArray:
    """A copy of a writable array; a read-only one (the shared default weights) as it is."""
    return values.copy() if values.flags.writeable else values


def broadcast_postures(start: FloatArray, goal: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``start`` and ``goal`` of shape (n,) or (B, n) as two (B, n) arrays; ``ValueError`` on mismatched batches."""
    if start.shape == goal.shape and start.ndim == 1:
        return start[None], goal[None]
    try:
        start_b, goal_b = np.broadcast_arrays(np.atleast_2d(start), np.atleast_2d(goal))
    except ValueError as error:
        raise ValueError(
            f"start and goal must have matching batch sizes, got shapes {start.shape} and {goal.shape}"
        ) from error
    return start_b, goal_b


def rollout(
    start: ArrayLike,
    goal: ArrayLike,
    duration: float,
    sigma: ArrayLike = DEFAULT_SIGMA,
    weights: ArrayLike | None = None,
    settle: float = DEFAULT_SETTLE,
    lag: ArrayLike | None = None,
    rate: float = DEFAULT_RATE,
    aim: str = "goal",
    dtype: str = "float64",
) -> Motion:
    """Noise-free closed-loop motion of the minimum-variance law (eq. 44) plus the settling phase, in joint space.

    The core of :func:`mvreach.reach`, without arms, hand goals, presets or limits.

    Parameters
    ----------
    start, goal : array_like, shape (n,) or (B, n)
        Start and goal joint positions [rad]; the arm starts at rest. A batch gives B motions at once.
    duration : float
        Movement time t_f [s] > 0.
    sigma : float or array_like, shape (n,) or (B, n)
        Variance scale factors sigma_i > 0 (eq. 39).
    weights : array_like, shape (2n,) / (3n,) or (B, 2n) / (B, 3n), optional
        ``diag(D)`` of the cost (12), positions first (:func:`mvreach.core.weights.check_weights`).
    settle : float
        Settling time T_s [s] >= 0 after t_f (:mod:`mvreach.core.settle`).
    lag : float or array_like, shape (n,) or (B, n), optional
        Time constant [s] >= 0 of the smooth-onset law (docs: the lag law); 0 or None is the paper's law.
    rate : float
        Sampling rate [Hz] > 0.
    aim : {"goal", "paper"}
        ``"goal"`` lands at rest exactly at ``goal``; ``"paper"`` aims the law at the goal itself.
    dtype : {"float64", "float32"}
        Precision of the sampled arrays.

    Returns
    -------
    Motion
        Shapes (N, n), or (B, N, n) for batched input; ``hand`` is None.

    Examples
    --------
    >>> from mvreach.core.rollout import rollout
    >>> motion = rollout([0.0, 1.0], [0.5, 1.4], duration=0.8, sigma=0.2)
    >>> motion.q.shape, float(abs(motion.q[-1] - [0.5, 1.4]).max()) < 1e-9
    ((1101, 2), True)
    """
    start_array = as_positions("start", start)
    goal_array = as_positions("goal", goal, n_joints=start_array.shape[-1])
    start_b, goal_b = broadcast_postures(start_array, goal_array)
    batched = start_array.ndim == 2 or goal_array.ndim == 2
    problem = Rollout.from_postures(start_b, goal_b, batched, sigma, weights, lag, rate, aim, dtype)
    t_f = positive_scalar("duration", duration)
    t_s = positive_scalar("settle", settle, allow_zero=True)
    motion = problem.sample(t_f, t_s)
    return motion if problem.batched else motion.first()
