"""The Li-Todorov two-link arm: rigid-body dynamics with a first-order torque filter.

Source: W. Li and E. Todorov, "Iterative linear quadratic regulator design for nonlinear biological movement
systems", ICINCO 2004, section 4 (arm model), and E. Todorov and W. Li, "A generalized iterative LQG method for
locally-optimal feedback control of constrained nonlinear stochastic systems", ACC 2005, section 5.

State ``x = (q1, q2, qd1, qd2, tau1, tau2)`` (joint angles [rad], joint velocities [rad/s], joint torques [N m]),
control ``u = (u1, u2)`` [N m] (the commanded torque). Continuous dynamics::

    M(q) qdd + C(q, qd) + B qd = torque                       (rigid-body equation)
    torque' = (u - torque) / tau                                  (40 ms first-order filter, "muscle-like")

    M(q) = [[a1 + 2 a2 cos q2, a3 + a2 cos q2],
            [a3 + a2 cos q2,   a3           ]]
    C(q, qd) = a2 sin q2 (-qd2 (2 qd1 + qd2), qd1^2)
    a1 = I1 + I2 + m2 l1^2,   a2 = m2 l1 s2,   a3 = I2

with ``I1, I2`` the segment inertias about their joints (as in Li & Todorov 2004, which is why ``m1`` and ``s1``
do not enter ``M``). Discretisation is explicit Euler, ``x_{k+1} = x_k + dt f(x_k, u_k)``, as in the papers.

Signal-dependent noise (Todorov & Li 2005, multiplicative control noise): the applied command is
``u (1 + noise xi)`` componentwise, ``xi ~ N(0, I_2)`` drawn once per step, so its standard deviation is
``noise |u_i|``. Since the Euler step is affine in ``u``, this is exactly
``x_{k+1} = step(x_k, u_k, dt) + G(u_k, dt) xi_k`` with ``G`` from :meth:`TwoLinkArm.control_noise`.
The papers do not fix one value of the noise scale; the default ``noise = 0.2`` (20 % of the command) is a
choice of this module.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_float_array, as_vector, positive_scalar
from mvreach.arms.planar import PlanarArm

__all__ = ["LI_TODOROV", "TwoLinkArm"]

_STATE = 6
_CONTROL = 2


def _matrix(name: str, value: ArrayLike) -> FloatArray:
    array = as_float_array(name, value)
    if array.shape != (2, 2):
        raise ValueError(f"{name} must have shape (2, 2), got {array.shape}")
    return array


def _pair(name: str, value: ArrayLike, positive: bool = True) -> FloatArray:
    array = as_vector(name, value, 2)
    if positive and np.any(array <= 0.0):
        raise ValueError(f"{name} must be > 0, got {array}")
    return array


@dataclass(frozen=True, eq=False)
class TwoLinkArm:
    """The Li-Todorov planar two-link arm (shoulder, elbow) with a torque filter.

    Parameters
    ----------
    lengths : array_like, shape (2,)
        Segment lengths ``l1, l2`` [m].
    masses : array_like, shape (2,)
        Segment masses ``m1, m2`` [kg].
    com : array_like, shape (2,)
        Distances ``s1, s2`` from each joint to its segment's centre of mass [m].
    inertias : array_like, shape (2,)
        Segment moments of inertia about their joints ``I1, I2`` [kg m^2].
    viscosity : array_like, shape (2, 2)
        Joint friction matrix ``B`` [N m s/rad].
    tau : float
        Time constant of the torque filter [s].
    noise : float
        Signal-dependent noise scale: the standard deviation of command ``i`` is ``noise |u_i|`` [-].

    Examples
    --------
    >>> x = np.array([np.pi / 4, np.pi / 2, 0.0, 0.0, 0.0, 0.0])
    >>> LI_TODOROV.step(x, np.zeros(2), 0.01).shape
    (6,)
    """

    lengths: FloatArray = field(default_factory=lambda: np.array([0.30, 0.33]))
    masses: FloatArray = field(default_factory=lambda: np.array([1.4, 1.0]))
    com: FloatArray = field(default_factory=lambda: np.array([0.11, 0.16]))
    inertias: FloatArray = field(default_factory=lambda: np.array([0.025, 0.045]))
    viscosity: FloatArray = field(default_factory=lambda: np.array([[0.05, 0.025], [0.025, 0.05]]))
    tau: float = 0.04
    noise: float = 0.2

    def __post_init__(self) -> None:
        object.__setattr__(self, "lengths", _pair("lengths", self.lengths))
        object.__setattr__(self, "masses", _pair("masses", self.masses))
        object.__setattr__(self, "com", _pair("com", self.com))
        object.__setattr__(self, "inertias", _pair("inertias", self.inertias))
        object.__setattr__(self, "viscosity", _matrix("viscosity", self.viscosity))
        object.__setattr__(self, "tau", positive_scalar("tau", self.tau))
        object.__setattr__(self, "noise", positive_scalar("noise", self.noise, allow_zero=True))

    # -- inertial constants -------------------------------------------------------------------------------
    @property
    def _a(self) -> tuple[float, float, float]:
        l1 = float(self.lengths[0])
        m2 = float(self.masses[1])
        s2 = float(self.com[1])
        i1, i2 = (float(v) for v in self.inertias)
        return i1 + i2 + m2 * l1**2, m2 * l1 * s2, i2

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """Inertia matrix ``M(q)``.

        Parameters
        ----------
        q : array_like, shape (2,)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (2, 2)
            ``M(q)`` [kg m^2].
        """
        q = as_vector("q", q, 2)
        a1, a2, a3 = self._a
        c2 = np.cos(q[1])
        return np.array([[a1 + 2.0 * a2 * c2, a3 + a2 * c2], [a3 + a2 * c2, a3]])

    # -- dynamics ----------------------------------------------------------------------------------------
    def _acceleration(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Joint acceleration ``qdd``, ``M``, and the right-hand side ``torque - C - B qd``."""
        a1, a2, a3 = self._a
        qd1, qd2 = x[2], x[3]
        c2, s2 = np.cos(x[1]), np.sin(x[1])
        mass = np.array([[a1 + 2.0 * a2 * c2, a3 + a2 * c2], [a3 + a2 * c2, a3]])
        coriolis = a2 * s2 * np.array([-qd2 * (2.0 * qd1 + qd2), qd1**2])
        rhs = x[4:6] - coriolis - self.viscosity @ x[2:4]
        return np.linalg.solve(mass, rhs), mass, rhs

    def dynamics(self, x: ArrayLike, u: ArrayLike) -> FloatArray:
        """Continuous-time state derivative ``f(x, u)``.

        Parameters
        ----------
        x : array_like, shape (6,)
            State ``(q1, q2, qd1, qd2, torque1, torque2)`` [rad, rad/s, N m].
        u : array_like, shape (2,)
            Commanded torque [N m].

        Returns
        -------
        ndarray, shape (6,)
            ``(qd, qdd, (u - torque) / tau)`` [rad/s, rad/s^2, N m/s].
        """
        x = as_vector("x", x, _STATE)
        u = as_vector("u", u, _CONTROL)
        qdd, _, _ = self._acceleration(x)
        return np.concatenate([x[2:4], qdd, (u - x[4:6]) / self.tau])

    def step(self, x: ArrayLike, u: ArrayLike, dt: float) -> FloatArray:
        """One explicit Euler step ``x + dt f(x, u)``.

        Parameters
        ----------
        x : array_like, shape (6,)
            State [rad, rad/s, N m].
        u : array_like, shape (2,)
            Commanded torque, held over the step [N m].
        dt : float
            Time step [s].

        Returns
        -------
        ndarray, shape (6,)
            The next state.
        """
        x = as_vector("x", x, _STATE)
        return x + dt * self.dynamics(x, u)

    def linearize(self, x: ArrayLike, u: ArrayLike, dt: float) -> tuple[FloatArray, FloatArray]:
        """Analytic Jacobians of :meth:`step`.

        Parameters
        ----------
        x : array_like, shape (6,)
            State [rad, rad/s, N m].
        u : array_like, shape (2,)
            Commanded torque [N m].
        dt : float
            Time step [s].

        Returns
        -------
        A : ndarray, shape (6, 6)
            ``d step / d x``.
        B : ndarray, shape (6, 2)
            ``d step / d u``.
        """
        x = as_vector("x", x, _STATE)
        as_vector("u", u, _CONTROL)
        a1, a2, a3 = self._a
        qd1, qd2 = x[2], x[3]
        c2, s2 = np.cos(x[1]), np.sin(x[1])
        qdd, mass, _ = self._acceleration(x)
        # d/dq2 of M qdd = rhs:  M dqdd = d rhs - dM qdd
        dmass = -a2 * s2 * np.array([[2.0, 1.0], [1.0, 0.0]])
        dcor_dq2 = a2 * c2 * np.array([-qd2 * (2.0 * qd1 + qd2), qd1**2])
        dcor_dqd = a2 * s2 * np.array([[-2.0 * qd2, -2.0 * qd1 - 2.0 * qd2], [2.0 * qd1, 0.0]])
        jac = np.zeros((2, _STATE))
        jac[:, 1] = -dcor_dq2 - dmass @ qdd
        jac[:, 2:4] = -dcor_dqd - self.viscosity
        jac[:, 4:6] = np.eye(2)
        dqdd = np.linalg.solve(mass, jac)
        f_x = np.zeros((_STATE, _STATE))
        f_x[0:2, 2:4] = np.eye(2)
        f_x[2:4, :] = dqdd
        f_x[4:6, 4:6] = -np.eye(2) / self.tau
        f_u = np.zeros((_STATE, _CONTROL))
        f_u[4:6, :] = np.eye(2) / self.tau
        return np.eye(_STATE) + dt * f_x, dt * f_u

    def control_noise(self, u: ArrayLike, dt: float) -> FloatArray:
        """Noise gain ``G(u)``: the noisy step is ``step(x, u, dt) + G xi`` with ``xi ~ N(0, I_2)``.

        Parameters
        ----------
        u : array_like, shape (2,)
            Commanded torque [N m].
        dt : float
            Time step [s].

        Returns
        -------
        ndarray, shape (6, 2)
            ``G = dt / tau [0; 0; diag(noise u)]`` [state units].
        """
        u = as_vector("u", u, _CONTROL)
        gain = np.zeros((_STATE, _CONTROL))
        gain[4:6, :] = (dt / self.tau) * self.noise * np.diag(u)
        return gain

    # -- kinematics --------------------------------------------------------------------------------------
    def hand(self, q: ArrayLike) -> FloatArray:
        """Hand (endpoint) position.

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (..., 2)
            Hand position in the shoulder frame [m].
        """
        q = as_float_array("q", q)
        if q.shape[-1:] != (2,):
            raise ValueError(f"q must have shape (..., 2), got {q.shape}")
        l1, l2 = self.lengths
        a = q[..., 0]
        b = q[..., 0] + q[..., 1]
        return np.stack([l1 * np.cos(a) + l2 * np.cos(b), l1 * np.sin(a) + l2 * np.sin(b)], axis=-1)

    def hand_jacobian(self, q: ArrayLike) -> FloatArray:
        """Jacobian of :meth:`hand`.

        Parameters
        ----------
        q : array_like, shape (2,)
            Joint angles [rad].

        Returns
        -------
        ndarray, shape (2, 2)
            ``d hand / d q`` [m/rad].
        """
        q = as_vector("q", q, 2)
        l1, l2 = self.lengths
        s1, c1 = np.sin(q[0]), np.cos(q[0])
        s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
        return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])

    def arm(self) -> PlanarArm:
        """The kinematic chain with these segment lengths.

        Returns
        -------
        PlanarArm
            ``PlanarArm(lengths)``.
        """
        return PlanarArm(self.lengths.copy())


LI_TODOROV = TwoLinkArm()
"""The Li & Todorov (2004) parameters: l = 0.30/0.33 m, m = 1.4/1.0 kg, s = 0.11/0.16 m, I = 0.025/0.045 kg m^2."""
