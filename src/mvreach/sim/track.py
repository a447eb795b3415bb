"""Computed-torque tracking of a planned motion in MuJoCo: :func:`track` -> :class:`TrackResult`.

At every simulation step (period ``dt`` <= ``timestep``, a whole number of them between two samples of the
motion) the commanded joint acceleration is held for the step, and its torque comes from MuJoCo's inverse
dynamics (``mj_inverse``) of the model at the measured state, gravity included:

    a_cmd = qdd_plan(t) + kp (q_plan(t) - q) + kd (qd_plan(t) - qd),    kp = w^2, kd = 2 w,
    tau = M(q) a_cmd + c(q, qd) + g(q),

a critically damped PD of bandwidth ``w`` on the tracking error (double pole at -w). With a ``controller`` (a
feedback law ``controller(t, q, qd) -> acceleration``, e.g. :class:`mvreach.ReachController`), its command is
``a_cmd`` instead, closed around the simulated state, and the plan is only the yardstick of the error.
The model knows the arm exactly, so the tracking error comes from the step's hold of ``a_cmd`` and the
integrator alone; pushes (:class:`mvreach.sim.Push`) are forces the control does not know.

The joints are ideal motors (torques are not clipped); torques above a URDF's ``<limit effort>`` give a
:class:`EffortLimitWarning` naming the joint.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mvreach._checks import FloatArray, choice, has_attributes, positive_scalar
from mvreach._warn import warn
from mvreach.arms.protocols import Arm
from mvreach.sim.model import SimModel, build_model, mujoco
from mvreach.sim.push import Push, check_push

#: Bandwidth w [rad/s] of the PD on the tracking error (kp = w^2, kd = 2 w).
DEFAULT_BANDWIDTH = 40.0
#: Longest simulation step [s].
DEFAULT_TIMESTEP = 1e-3
_INTEGRATORS = ("RK4", "Euler", "implicitfast")


class EffortLimitWarning(UserWarning):
    """A joint needs more torque than its URDF ``<limit effort>``."""


@dataclass(frozen=True)
class TrackResult:
    """A simulated motion, sampled at the plan's times.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Times [s], those of the plan (``motion.t``).
    q, qd : ndarray, shape (N, n)
        Simulated joint positions [rad] and velocities [rad/s].
    torque : ndarray, shape (N, n)
        Joint torques [N m] applied from each sample time on (the last one computed, not applied).
    error : ndarray, shape (N, n)
        ``q - motion.q`` [rad].
    error_rms, error_max : ndarray, shape (n,)
        Root mean square and largest absolute tracking error of each joint [rad].
    joint_names : tuple of str
        The joints.
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    torque: FloatArray
    error: FloatArray
    error_rms: FloatArray
    error_max: FloatArray
    joint_names: tuple[str, ...]

    @property
    def final_error(self) -> float:
        """Largest joint distance [rad] from the plan's last posture at the end (the landing error)."""
        return float(np.abs(self.error[-1]).max())

    @property
    def final_speed(self) -> float:
        """Largest joint speed [rad/s] at the end."""
        return float(np.abs(self.qd[-1]).max())


def track(
    motion: Any,
    arm: Arm | None = None,
    *,
    model: SimModel | None = None,
    bandwidth: float = DEFAULT_BANDWIDTH,
    timestep: float = DEFAULT_TIMESTEP,
    controller: Callable[[float, FloatArray, FloatArray], Any] | None = None,
    push: Push | None = None,
    integrator: str = "RK4",
) -> TrackResult:
    """Simulate ``arm`` in MuJoCo following ``motion`` with computed torque (module docstring).

    Parameters
    ----------
    motion : Motion
        A single planned motion (N, n) of the arm's joints; the simulation starts in its first state.
    arm : UrdfArm, HumanArm or PlanarArm, optional
        The arm; its model is built with :func:`mvreach.sim.build_model` (give ``model`` to reuse one).
    model : SimModel, optional
        A model built before (``arm`` is then not needed).
    bandwidth : float
        PD bandwidth w [rad/s] > 0 (unused with a ``controller``).
    timestep : float
        Longest simulation step [s] > 0.
    controller : callable, optional
        ``controller(t, q, qd) -> acceleration (n,)`` [rad/s^2], called at every step instead of the plan's
        acceleration and PD (a :class:`~mvreach.ReachController` is reset first).
    push : Push, optional
        An external force on a body for a while.
    integrator : {"RK4", "Euler", "implicitfast"}
        MuJoCo's integrator.

    Returns
    -------
    TrackResult

    Warns
    -----
    EffortLimitWarning
        When a joint's torque exceeds its effort limit, naming the joint.
    """
    has_attributes("motion", motion, ("t", "q", "qd", "qdd", "at"), "a Motion")
    if motion.q.ndim != 2:
        raise ValueError(f"motion must be a single motion (N, n), got q of shape {motion.q.shape}; use .first()")
    if model is None:
        if arm is None:
            raise TypeError("track needs the arm (or a model from mvreach.sim.build_model)")
        model = build_model(arm)
    if motion.q.shape[1] != model.n_joints:
        raise ValueError(f"motion has {motion.q.shape[1]} joints, the arm {model.n_joints}")
    names = getattr(motion, "joint_names", None)
    if names is not None and tuple(names) != model.joint_names:
        raise ValueError(f"motion's joints {tuple(names)} are not the arm's {model.joint_names}")
    w = positive_scalar("bandwidth", bandwidth)
    step_limit = positive_scalar("timestep", timestep)
    choice("integrator", integrator, _INTEGRATORS)
    mj = mujoco()
    compiled = model.compile()
    compiled.opt.integrator = getattr(mj.mjtIntegrator, f"mjINT_{integrator.upper()}")
    body = check_push(push, compiled, model.hand_body, mj) if push is not None else -1
    if controller is not None and hasattr(controller, "reset"):
        controller.reset()
    data, scratch = mj.MjData(compiled), mj.MjData(compiled)
    qi, di = model.qpos_index, model.dof_index
    times = np.asarray(motion.t, dtype=float)
    n_samples, n = motion.q.shape
    data.qpos[qi], data.qvel[di] = motion.q[0], motion.qd[0]
    q_out, qd_out, torque = np.empty((n_samples, n)), np.empty((n_samples, n)), np.empty((n_samples, n))
    peak = np.zeros(n)

    def command(t: float, plan_q: FloatArray, plan_qd: FloatArray, plan_qdd: FloatArray) -> FloatArray:
        q, qd = data.qpos[qi], data.qvel[di]
        if controller is not None:
            acceleration = np.asarray(controller(t, q.copy(), qd.copy()), dtype=float)
        else:
            acceleration = plan_qdd + w * w * (plan_q - q) + 2.0 * w * (plan_qd - qd)
        scratch.qpos[:], scratch.qvel[:] = data.qpos, data.qvel
        scratch.qacc[:] = 0.0
        scratch.qacc[di] = acceleration
        mj.mj_inverse(compiled, scratch)
        return np.array(scratch.qfrc_inverse[di])

    for k in range(n_samples):
        q_out[k], qd_out[k] = data.qpos[qi], data.qvel[di]
        if k == n_samples - 1:
            torque[k] = command(times[k], motion.q[k], motion.qd[k], motion.qdd[k])
            break
        span = times[k + 1] - times[k]
        steps = max(1, math.ceil(span / step_limit - 1e-9))
        dt = span / steps
        compiled.opt.timestep = dt
        sub = times[k] + dt * np.arange(steps)
        plan = motion.at(sub)
        for j in range(steps):
            tau = command(float(sub[j]), plan.q[j], plan.qd[j], plan.qdd[j])
            if j == 0:
                torque[k] = tau
            np.maximum(peak, np.abs(tau), out=peak)
            data.qfrc_applied[di] = tau
            if body >= 0:
                data.xfrc_applied[body] = push.wrench_at(float(sub[j])) if push is not None else 0.0
            mj.mj_step(compiled, data)
    np.maximum(peak, np.abs(torque[-1]), out=peak)
    for name, need, limit in zip(model.joint_names, peak, model.effort_limit, strict=True):
        if need > limit:
            warn(f"joint {name!r} needs {need:.4g} N m, above its effort limit of {limit:g} N m", EffortLimitWarning)
    error = q_out - motion.q
    return TrackResult(
        t=times.copy(),
        q=q_out,
        qd=qd_out,
        torque=torque,
        error=error,
        error_rms=np.sqrt(np.mean(error**2, axis=0)),
        error_max=np.abs(error).max(axis=0),
        joint_names=model.joint_names,
    )
