"""ReachController: the whole motion of :func:`mvreach.reach` as an online controller.

During the movement, ``[0, t_f]``, it is the minimum-variance feedback law (eq. 44) aimed for exact landing
(the target ``Motion.aim`` of reach()). At the first call at or after t_f it plans the settling phase from the
state it is given: reach()'s settling blend from the measured velocity and the law's acceleration there, plus
a minimum-jerk correction for whatever position the blend would miss the goal by
(:func:`mvreach.settle.landing_acceleration`). Unperturbed the correction is zero and the controller
reproduces reach(); perturbed, it still ends at rest at the goal at ``t_f + settle``. After that it commands
zero acceleration.

With a lag (docs/lag_law.md) the controller's output is the command u of the lagged plant
``d(qdd)/dt = (u - qdd) / lag``, and it takes the measured acceleration too: ``controller(t, q, qd, qdd)``.
During the settling phase it commands ``u = a_plan + lag j_plan``, which makes the lagged plant follow the
planned acceleration a_plan (with jerk j_plan) exactly.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, positive_scalar
from mvreach.gains import solve_gains
from mvreach.law import FeedbackLaw
from mvreach.rollout import reach
from mvreach.settle import landing_acceleration, landing_rates


class ReachController:
    """``u = controller(t, q, qd)``: joint accelerations [rad/s^2] from rest at ``start`` to rest at ``goal``.

    Parameters
    ----------
    start, goal : array_like, shape (n,)
        Start and goal joint positions [rad].
    duration : float
        Movement time t_f [s] > 0 of the optimal law.
    sigma, weights, settle, aim, lag, preset, arm
        As in :func:`mvreach.reach` (``sigma`` numbers; resolve ``"auto"`` with :mod:`mvreach.sigma` first;
        ``arm`` only checks the postures against its limits and places the preset's joint groups).

    Notes
    -----
    The controller keeps one piece of state: the settling plan latched at the first call at or after t_f.
    Call :meth:`reset` before running it again from the start. Calls must come in increasing time.

    Examples
    --------
    >>> import numpy as np, mvreach as mr
    >>> controller = mr.ReachController([0.0, 1.5], [0.4, 1.0], duration=0.8, sigma=0.2)
    >>> q, qd, dt = np.array([0.0, 1.5]), np.zeros(2), 1e-3
    >>> for k in range(1100):
    ...     u = controller(k * dt, q, qd)
    ...     q, qd = q + qd * dt + 0.5 * u * dt**2, qd + u * dt
    >>> bool(np.abs(q - [0.4, 1.0]).max() < 1e-3 and np.abs(qd).max() < 1e-3)
    True
    """

    def __init__(
        self,
        start: ArrayLike,
        goal: ArrayLike,
        duration: float,
        sigma: ArrayLike | None = None,
        weights: ArrayLike | None = None,
        settle: float | None = None,
        aim: str = "goal",
        lag: ArrayLike | None = None,
        preset: Any = None,
        arm: Any = None,
    ) -> None:
        if isinstance(sigma, str):
            raise TypeError("sigma must be numbers here; resolve sigma='auto' with mvreach.sigma.for_arm first")
        plan = reach(
            start, goal, duration, sigma=sigma, weights=weights, settle=settle, rate=1000.0, aim=aim, lag=lag,
            preset=preset, arm=arm,
        )  # fmt: skip
        if plan.is_batch:
            raise ValueError("start and goal must be single postures of shape (n,)")
        self.goal = np.asarray(goal, dtype=float)
        self.duration = positive_scalar("duration", duration)
        self.settle = plan.settle
        self.aim = plan.aim
        self.lag = plan.lag
        self.law = FeedbackLaw(solve_gains(plan.sigma, self.duration, plan.aim, plan.weights, lag=plan.lag))
        self._latched: tuple[float, FloatArray, FloatArray, FloatArray] | None = None
        self._phase = np.empty(self.law.n_joints)

    def step(
        self, t: float, q: FloatArray, qd: FloatArray, qdd: FloatArray | None = None, out: FloatArray | None = None
    ) -> FloatArray:
        """The controller for one state, compiled and unchecked, for 1-10 kHz control loops.

        Same value as ``controller(t, q, qd, qdd)``, but ``q``, ``qd`` (and ``qdd`` with a lag) must be float64
        arrays of shape (n,) and are not checked; ``out`` (n,), if given, receives the output and is returned.
        Calls must come in increasing time, as for ``__call__`` (the two share the latched settling plan).
        Measured (``make bench``, 7 joints, 2 cores): 1.2 us p50 idle and with 3 busy-loop processes running.
        """
        if out is None:
            out = np.empty(self.law.n_joints)
        if t < self.duration:
            return self.law.step(t, q, qd, qdd, out)
        return self._settling(t, q, qd, qdd, out)

    def reset(self) -> None:
        """Forget the latched settling plan (to run the controller again from t = 0)."""
        self._latched = None

    def __call__(self, t: float, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike | None = None) -> FloatArray:
        """Acceleration [rad/s^2] (with a lag: the command u) at time ``t`` [s] for the state (q, qd), each
        (n,) or a batch (B, n), and with a lag the measured acceleration ``qdd`` (required then)."""
        time = positive_scalar("t", t, allow_zero=True)
        q_array, qd_array, qdd_array = self.law.check_state(q, qd, qdd)
        if time < self.duration:
            return self.law(time, q_array, qd_array, qdd_array)
        if self._latched is not None and self._latched[1].shape != q_array.shape:
            raise ValueError(f"q must keep the shape {self._latched[1].shape} it had when the settling phase began")
        return self._settling(time, q_array, qd_array, qdd_array, np.empty_like(q_array))

    def _settling(self, t: float, q: FloatArray, qd: FloatArray, qdd: FloatArray | None, out: FloatArray) -> FloatArray:
        """The output at or after t_f into ``out`` (the shape of q): the landing plan latched at the first such
        call from the state then (with a lag its measured acceleration, else the law's), zero after the end."""
        end = self.duration + self.settle
        if self.settle == 0.0 or t >= end:
            out[...] = 0.0
            return out
        if self._latched is None:
            acceleration = qdd.copy() if qdd is not None else self.law(self.duration, q, qd)
            self._latched = (t, q.copy(), qd.copy(), acceleration)
        start_time, q0, v0, a0 = self._latched
        remaining = end - start_time
        self._phase[...] = (t - start_time) / remaining
        if out.shape == self._phase.shape:  # one state: compiled, into out
            return landing_rates(q0, v0, a0, self.goal, remaining, self._phase, self.lag, out)
        out[...] = landing_acceleration(q0, v0, a0, self.goal, remaining, self._phase[0], lag=self.lag)
        return out
