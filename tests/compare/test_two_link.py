"""The Li-Todorov two-link plant: Jacobians against central differences, energy balance, the noise gain."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mvreach.evaluation.two_link import LI_TODOROV, TwoLinkArm

RNG_SEED = 20050608


def _random_states(count: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(RNG_SEED)
    x = np.column_stack(
        [
            rng.uniform(-1.0, 2.0, count),
            rng.uniform(0.2, 2.5, count),
            rng.normal(0, 2.0, (count, 2)),
            rng.normal(0, 1.0, (count, 2)),
        ]
    )
    return x, rng.normal(0.0, 1.0, (count, 2))


def test_parameters_are_li_todorov() -> None:
    np.testing.assert_array_equal(LI_TODOROV.lengths, [0.30, 0.33])
    np.testing.assert_array_equal(LI_TODOROV.masses, [1.4, 1.0])
    np.testing.assert_array_equal(LI_TODOROV.com, [0.11, 0.16])
    np.testing.assert_array_equal(LI_TODOROV.inertias, [0.025, 0.045])
    np.testing.assert_array_equal(LI_TODOROV.viscosity, [[0.05, 0.025], [0.025, 0.05]])
    assert LI_TODOROV.tau == 0.04


def test_linearize_matches_central_differences() -> None:
    # Central differences with h = 1e-6 are accurate to ~h^2 |f'''| + eps/h ~ 1e-10 here.
    dt, h = 0.01, 1e-6
    for x, u in zip(*_random_states(20), strict=True):
        a, b = LI_TODOROV.linearize(x, u, dt)
        a_fd = np.column_stack(
            [(LI_TODOROV.step(x + h * e, u, dt) - LI_TODOROV.step(x - h * e, u, dt)) / (2 * h) for e in np.eye(6)]
        )
        b_fd = np.column_stack(
            [(LI_TODOROV.step(x, u + h * e, dt) - LI_TODOROV.step(x, u - h * e, dt)) / (2 * h) for e in np.eye(2)]
        )
        np.testing.assert_allclose(a, a_fd, rtol=0, atol=1e-8)
        np.testing.assert_allclose(b, b_fd, rtol=0, atol=1e-8)


def test_energy_balance_without_torque() -> None:
    """With zero torque, d/dt (qd^T M qd / 2) = -qd^T B qd exactly: checks M and the Coriolis terms together."""
    x0 = np.array([0.4, 1.2, 3.0, -4.0, 0.0, 0.0])

    def rhs(_: float, y: np.ndarray) -> np.ndarray:
        x = y[:6]
        dissipation = x[2:4] @ LI_TODOROV.viscosity @ x[2:4]
        return np.concatenate([LI_TODOROV.dynamics(x, np.zeros(2)), [dissipation]])

    sol = solve_ivp(rhs, (0.0, 1.0), np.concatenate([x0, [0.0]]), rtol=1e-11, atol=1e-12, dense_output=True)
    for y in sol.y.T[:: max(1, sol.y.shape[1] // 20)]:
        x = y[:6]
        energy = 0.5 * x[2:4] @ LI_TODOROV.mass_matrix(x[:2]) @ x[2:4]
        initial = 0.5 * x0[2:4] @ LI_TODOROV.mass_matrix(x0[:2]) @ x0[2:4]
        assert energy + y[6] == pytest.approx(initial, rel=1e-8)


def test_mass_matrix_symmetric_positive_definite() -> None:
    for q in np.linspace(-np.pi, np.pi, 13):
        m = LI_TODOROV.mass_matrix([0.3, q])
        np.testing.assert_array_equal(m, m.T)
        assert np.all(np.linalg.eigvalsh(m) > 0.0)


def test_torque_filter_time_constant() -> None:
    """The torque state follows a step command with the 40 ms time constant (Euler: (1 - dt/tau)^k)."""
    x = np.array([0.5, 1.0, 0.0, 0.0, 0.0, 0.0])
    dt = 0.001
    for _ in range(40):
        x = LI_TODOROV.step(x, np.array([1.0, -2.0]), dt)
    expected = 1.0 - (1.0 - dt / 0.04) ** 40
    np.testing.assert_allclose(x[4:6], [expected, -2.0 * expected], rtol=1e-12)
    assert expected == pytest.approx(1.0 - np.exp(-1.0), abs=0.01)


def test_control_noise_is_the_noisy_command() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for x, u in zip(*_random_states(5), strict=True):
        xi = rng.normal(size=2)
        noisy = LI_TODOROV.step(x, u * (1.0 + LI_TODOROV.noise * xi), 0.01)
        np.testing.assert_allclose(
            noisy, LI_TODOROV.step(x, u, 0.01) + LI_TODOROV.control_noise(u, 0.01) @ xi, rtol=0, atol=1e-14
        )


def test_kinematics_match_planar_arm() -> None:
    arm = LI_TODOROV.arm()
    q = _random_states(10)[0][:, :2]
    np.testing.assert_allclose(LI_TODOROV.hand(q), arm.fk(q), atol=1e-14)
    for row in q:
        np.testing.assert_allclose(LI_TODOROV.hand_jacobian(row), arm.jacobian(row), atol=1e-14)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"lengths": [0.3, -0.1]}, "lengths"), ({"tau": 0.0}, "tau"), ({"viscosity": np.eye(3)}, "viscosity")],
)
def test_bad_parameters(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        TwoLinkArm(**kwargs)  # type: ignore[arg-type]
