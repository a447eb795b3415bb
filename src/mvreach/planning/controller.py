"""ReachController: the whole motion of :func:`mvreach.reach` as an online controller, closed loop to the end.

Three phases, each a feedback law on the measured state (q, qd), and with a lag (q, qd, qdd):

1. **Movement**, ``[0, t_f)``: the minimum-variance feedback law (eq. 44, or L8 with a lag) aimed for exact
   landing (the target ``Motion.target`` of reach()).
2. **Settling**, ``[t_f, t_f + T_s)``. At the first call at or after t_f the controller latches a reference,
   reach()'s landing plan from the state then (:func:`mvreach.core.settle.landing_state`: the settling blend from
   the measured velocity and the law's acceleration there, plus a minimum-jerk quintic for whatever position
   the blend would miss the goal by). At every call it then *replans from the measured state*: the plan is
   the rest of the reference plus the lowest-degree polynomial correction that takes the measured deviation
   from it to zero, with zero velocity and acceleration, at ``t_f + T_s``. With ``R`` the time left
   (floored at :attr:`ReachController.horizon_floor`, so the gains stay bounded) and ``e``, ``de`` the
   position and velocity deviations, the correction is a quartic and the command is its acceleration now,

       a_cmd = a_ref - 12 e / R^2 - 6 de / R.

   Unperturbed, e = de = 0 and this is reach()'s settling phase exactly; after a push it lands at
   ``t_f + T_s`` (the deviation decays like R^3 while R is above the floor).
3. **Holding**, from ``t_f + T_s`` on: a critically damped PD law toward the goal, at rest,

       a_cmd = -w^2 (q - goal) - 2 w qd,    w = 1 / :attr:`ReachController.hold_time`,

   which brings any later push back to rest at the goal (double pole at -w; before this law existed the
   controller commanded zero acceleration here, so a push after t_f left the joint drifting forever).

**Time scales.** The hold time constant is ``T_s / 10`` (a push is absorbed in about one settling time),
clipped to [:data:`MIN_HOLD_TIME`, :data:`MAX_HOLD_TIME`] = [1/40, 1/24] s: the lower end keeps the sampled
loop stable and well damped for control periods up to 10 ms (w dt <= 0.4; the sampled PD needs w dt < 1),
the upper end brings a push of 5 rad/s back to rest at the goal (1e-3 rad, 1e-2 rad/s) within 0.5 s. So
over the usual settling times (0.05-0.5 s) the clipping, not T_s, sets the hold for all but T_s = 0.25-0.42 s.
The settling horizon floor is ``3 x hold_time``, where the quartic's velocity gain 6 / R equals the hold's
2 w: below it the settling law is a PD of the same speed (damping ratio sqrt(3)/2) around the moving plan.

**With a lag** (docs/lag_law.md) the output is the command u of the lagged plant
``d(qdd)/dt = (u - qdd) / lag``, and the controller takes the measured acceleration too:
``controller(t, q, qd, qdd)``. After t_f the acceleration a_cmd above (with the measured qdd in its time
derivative) is the desired acceleration, and the command sets the plant's jerk to

    qddd = d(a_cmd)/dt - p (qdd - a_cmd),    u = qdd + lag qddd,    p = max(r, 1 / lag),

with ``r = 3 / R`` while settling and ``r = 2 w`` while holding. Unperturbed, qdd = a_ref and u is
``a_ref + lag j_ref``, reach()'s settling phase exactly. While settling with ``lag >= R / 3`` this is the jerk
now of the quintic from the measured (q, qd, qdd) to rest at the goal: the settling plan recomputed from the
measured state. A shorter lag (p = 1 / lag) gives ``u = a_cmd + lag d(a_cmd)/dt``, the lag-free law passed
through the lag's inverse, which works however short the lag is against the control period (a jerk law
does not: with a 1 ms lag and 10 ms periods it barely moves the joint). Holding, the closed-loop poles are
a double -w and -max(2 w, 1 / lag).

The controller is compiled (:meth:`ReachController.step`) in every phase.
"""

from __future__ import annotations

from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, positive_scalar
from mvreach.arms.protocols import Arm
from mvreach.core.gains import gains_of_checked
from mvreach.core.law import FeedbackLaw
from mvreach.core.rollout import DEFAULT_RATE
from mvreach.core.settle import landing_state
from mvreach.planning.problem import ReachProblem

#: Share of the settling time T_s that is the hold time constant (before clipping).
HOLD_SHARE = 0.1
#: Shortest hold time constant [s]: stable and well damped for control periods up to 10 ms.
MIN_HOLD_TIME = 1.0 / 40.0
#: Longest hold time constant [s]: a push of 5 rad/s comes back to rest at the goal within 0.5 s.
MAX_HOLD_TIME = 1.0 / 24.0


@nb.njit(cache=True)
def after_movement(t, end, hold_time, settling, start_time, q0, v0, a0, goal, lag, q, qd, qdd, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Command of every element at time ``t >= t_f`` into ``out`` (K,); see the module docstring.

    ``end`` = t_f + T_s [s]; ``settling`` is True when a reference plan is latched and ``t < end``; it
    started at ``start_time`` [s] from ``(q0, v0, a0)``. ``goal`` and ``lag`` [s] are (K,), as are the
    measured ``q``, ``qd`` and ``qdd`` (``qdd`` is read only where ``lag > 0``).
    """
    floor = 3.0 * hold_time
    span = end - start_time
    x = (t - start_time) / span if settling else 1.0
    if settling:
        left = end - t
        horizon = max(left, floor)
        k_e, k_v, rate = 12.0 / (horizon * horizon), 6.0 / horizon, 3.0 / horizon
        # the gains grow as the time left shrinks (d/dt of 12 / R^2 and 6 / R), until the floor
        dk_e, dk_v = (24.0 / left**3, 6.0 / (left * left)) if left > floor else (0.0, 0.0)
    else:
        w = 1.0 / hold_time
        k_e, k_v, dk_e, dk_v, rate = w * w, 2.0 * w, 0.0, 0.0, 2.0 * w
    for i in range(q.shape[0]):
        if settling:
            q_ref, v_ref, a_ref, j_ref = landing_state(q0[i], v0[i], a0[i], goal[i], span, x)
        else:
            q_ref, v_ref, a_ref, j_ref = goal[i], 0.0, 0.0, 0.0
        e, de = q[i] - q_ref, qd[i] - v_ref
        wanted = a_ref - k_e * e - k_v * de
        if lag[i] > 0.0:
            dde = qdd[i] - a_ref
            wanted_rate = j_ref - k_e * de - k_v * dde - dk_e * e - dk_v * de
            pole = max(rate, 1.0 / lag[i])
            out[i] = qdd[i] + lag[i] * (wanted_rate - pole * (qdd[i] - wanted))
        else:
            out[i] = wanted
    return out


class ReachController:
    """``u = controller(t, q, qd)``: joint accelerations [rad/s^2] from rest at ``start`` to rest at ``goal``.

    Parameters
    ----------
    start, goal : array_like, shape (n,)
        Start and goal joint positions [rad] (or ``goal_hand`` instead of ``goal``).
    duration : float or None
        Movement time t_f [s] > 0 of the optimal law; None: the preset's natural duration for this movement, or
        with limits (given, or an arm's that declares them) the shortest motion of the same shape within them, as
        in :func:`mvreach.reach`: the law is then that of the stretched motion (its scaled sigma, lag and
        weights, ``Motion.time_scale``).
    sigma, weights, settle, aim, lag, preset, arm, goal_hand, goal_orientation, posture
    max_velocity, max_acceleration, max_jerk, timing, shape_duration
        As in :func:`mvreach.reach` (``sigma`` numbers; resolve ``"auto"`` with :mod:`mvreach.sigma` first;
        ``arm`` checks the postures against its limits, places the preset's joint groups and solves
        ``goal_hand``: by default the human posture model with ``preset="human"`` on a HumanArm).

    Attributes
    ----------
    hold_time : float
        Time constant [s] of the holding law after ``t_f + settle`` (module docstring).
    horizon_floor : float
        Smallest time left [s] the settling law replans over, ``3 x hold_time``.
    time_scale : float
        The planned motion's :attr:`~mvreach.core.motion.Motion.time_scale` (k of a shape stretched to meet
        limits; 1.0 otherwise).

    Notes
    -----
    The controller is a feedback law in every phase (module docstring): during the movement the optimal
    law, while settling reach()'s landing plan re-planned from the measured state at every call, after it a
    critically damped hold at the goal. So it ends at rest at the goal after any push, at any time. Its one
    piece of state is the settling reference latched at the first call at or after t_f (if that call leaves
    at least half the settling time; a later first call goes straight to the hold). Call :meth:`reset`
    before running it again from the start. Calls must come in increasing time.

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
        goal: ArrayLike | None = None,
        duration: float | None = None,
        sigma: ArrayLike | None = None,
        weights: ArrayLike | None = None,
        settle: float | None = None,
        aim: str = "goal",
        lag: ArrayLike | None = None,
        preset: Any = None,
        arm: Arm | None = None,
        goal_hand: ArrayLike | None = None,
        goal_orientation: ArrayLike | None = None,
        posture: str | None = None,
        max_velocity: ArrayLike | None = None,
        max_acceleration: ArrayLike | None = None,
        max_jerk: ArrayLike | None = None,
        timing: str = "shape",
        shape_duration: float | None = None,
    ) -> None:
        if isinstance(sigma, str):
            raise TypeError("sigma must be numbers here; resolve sigma='auto' with mvreach.sigma.for_arm first")
        problem = ReachProblem.resolve(
            start, goal, duration, sigma=sigma, weights=weights, settle=settle, rate=DEFAULT_RATE, aim=aim, lag=lag,
            preset=preset, arm=arm, goal_hand=goal_hand, goal_orientation=goal_orientation, posture=posture,
            max_velocity=max_velocity, max_acceleration=max_acceleration, max_jerk=max_jerk, timing=timing,
            shape_duration=shape_duration,
        )  # fmt: skip
        plan = problem.law_settings()  # the law's aim is the landing's, as reach() plans it
        self.goal = problem.goal
        self.duration = plan.duration
        self.settle = plan.settle
        self.target = plan.target
        self.lag = plan.lag
        self.time_scale = plan.time_scale
        # the problem's checked settings (solve_gains' checks): the gains of them, without checking them again; the
        # gains keep their arrays, so not the lag the controller shows (self.lag) but a copy
        self.law = FeedbackLaw(gains_of_checked(plan.sigma, plan.weights, plan.lag.copy(), self.duration, plan.target))
        self.hold_time = min(max(HOLD_SHARE * self.settle, MIN_HOLD_TIME), MAX_HOLD_TIME)
        self.horizon_floor = 3.0 * self.hold_time
        self._end = self.duration + self.settle
        self._latched: tuple[float, FloatArray, FloatArray, FloatArray] | None = None
        self._flat: tuple[FloatArray, FloatArray] | None = None  # goal and lag tiled to a batch's size
        self._shape: tuple[int, ...] = (self.law.n_joints,)  # of the states, when the reference was latched

    def step(
        self, t: float, q: FloatArray, qd: FloatArray, qdd: FloatArray | None = None, out: FloatArray | None = None
    ) -> FloatArray:
        """The controller for one state, compiled and unchecked, for 1-10 kHz control loops.

        Same value as ``controller(t, q, qd, qdd)``, but ``q``, ``qd`` (and ``qdd`` with a lag) must be float64
        arrays of shape (n,) and are not checked; ``out`` (n,), if given, receives the output and is returned.
        Calls must come in increasing time, as for ``__call__`` (the two share the latched settling reference).
        ``make bench`` measures it (rows ``ReachController.step``).
        """
        if out is None:
            out = np.empty(self.law.n_joints)
        if t < self.duration:
            return self.law.step(t, q, qd, qdd, out)
        self._shape = q.shape
        return self._after_movement(t, q, qd, qdd, out, self.goal, self.lag)

    def reset(self) -> None:
        """Forget the latched settling reference (to run the controller again from t = 0)."""
        self._latched = None

    def __call__(self, t: float, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike | None = None) -> FloatArray:
        """Acceleration [rad/s^2] (with a lag: the command u) at time ``t`` [s] for the state (q, qd), each
        (n,) or a batch (B, n), and with a lag the measured acceleration ``qdd`` (required then)."""
        time = positive_scalar("t", t, allow_zero=True)
        q_array, qd_array, qdd_array = self.law.check_state(q, qd, qdd)
        if time < self.duration:
            return self.law(time, q_array, qd_array, qdd_array)
        if self._latched is not None and self._shape != q_array.shape:
            raise ValueError(f"q must keep the shape {self._shape} it had when the settling phase began")
        self._shape = q_array.shape
        if q_array.ndim == 1:
            return self._after_movement(time, q_array, qd_array, qdd_array, np.empty_like(q_array), self.goal, self.lag)
        size = q_array.size
        if self._flat is None or self._flat[0].shape[0] != size:
            shape = q_array.shape
            self._flat = (np.broadcast_to(self.goal, shape).ravel(), np.broadcast_to(self.lag, shape).ravel())
        flat = [np.ascontiguousarray(array).ravel() for array in (q_array, qd_array)]
        flat_qdd = None if qdd_array is None else np.ascontiguousarray(qdd_array).ravel()
        out = self._after_movement(time, flat[0], flat[1], flat_qdd, np.empty(size), *self._flat)
        return out.reshape(q_array.shape)

    def _after_movement(
        self,
        t: float,
        q: FloatArray,
        qd: FloatArray,
        qdd: FloatArray | None,
        out: FloatArray,
        goal: FloatArray,
        lag: FloatArray,
    ) -> FloatArray:
        """The command at or after t_f into ``out`` for flat (K,) states and their ``goal`` and ``lag``.

        Latches the settling reference at the first call here, from the state then (with a lag its measured
        acceleration, else the law's at t_f), if that call leaves at least half the settling time.
        """
        if self._latched is None and self._end - t > 0.0 and self._end - t >= 0.5 * self.settle:
            acceleration = qdd.copy() if qdd is not None else self._law_at_end(q, qd)
            self._latched = (t, q.copy(), qd.copy(), acceleration)
        measured_qdd = qd if qdd is None else qdd
        command: FloatArray
        if self._latched is None:
            command = after_movement(
                t, self._end, self.hold_time, False, t, q, q, q, goal, lag, q, qd, measured_qdd, out
            )  # fmt: skip
            return command
        start_time, q0, v0, a0 = self._latched
        settling = t < self._end
        command = after_movement(
            t, self._end, self.hold_time, settling, start_time, q0, v0, a0, goal, lag, q, qd, measured_qdd, out,
        )  # fmt: skip
        return command

    def _law_at_end(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """The law's acceleration at t_f for flat (K,) states (a batch is flattened, n joints a row)."""
        n = self.law.n_joints
        if q.shape[0] == n:
            return self.law.step(self.duration, q, qd, None, np.empty(n))
        return np.asarray(self.law(self.duration, q.reshape(-1, n), qd.reshape(-1, n))).ravel()
