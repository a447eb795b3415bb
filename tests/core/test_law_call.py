"""The checked call ``law(t, q, qd[, qdd])``: its compiled path for one float64 state gives the general path's u
(to rounding: both are the same cubic Hermite interpolation, one vectorised, one per joint) and ``law.step``'s u
to the bit, and every input the general path refuses is refused with the same message."""

from __future__ import annotations

import numpy as np
import pytest

import mvreach as mr
from mvreach.core import law as law_module

N = 7
SIGMA = np.linspace(0.1, 0.4, N)
GOAL = np.linspace(-1.0, 1.2, N)
PLAIN = mr.FeedbackLaw(mr.solve_gains(SIGMA, 0.9, goal=GOAL))
LAGGED = mr.FeedbackLaw(mr.solve_gains(SIGMA, 0.9, goal=GOAL, lag=0.05))


def _general(law: mr.FeedbackLaw, t: float, *state: np.ndarray) -> np.ndarray:
    """The general path: the same call with lists, which the compiled path never takes."""
    return law(t, *(list(x) for x in state))


@pytest.mark.parametrize("lagged", [False, True])
def test_compiled_call_equals_step_and_the_general_path(lagged: bool) -> None:
    law = LAGGED if lagged else PLAIN
    rng = np.random.default_rng(0)
    for t in np.r_[0.0, rng.uniform(0.0, 0.9, 20), 0.9]:
        state = [rng.normal(size=N) for _ in range(3 if lagged else 2)]
        u = law(float(t), *state)
        assert u.shape == (N,) and u.dtype == np.float64
        np.testing.assert_array_equal(u, law.step(float(t), *state))
        np.testing.assert_allclose(u, _general(law, float(t), *state), rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(law(np.float64(t), *state), u)  # numpy floats take it too


def test_the_compiled_call_is_taken(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []
    kernel = law_module.checked_law_step
    monkeypatch.setattr(law_module, "checked_law_step", lambda *a: calls.append(1) or kernel(*a))
    PLAIN(0.3, np.zeros(N), np.zeros(N))
    PLAIN(0.3, [0.0] * N, [0.0] * N)  # lists: the general path
    PLAIN(0.3, np.zeros(N, dtype=np.float32), np.zeros(N))  # float32: the general path
    assert len(calls) == 1


@pytest.mark.parametrize(
    ("args", "error", "message"),
    [
        ((0.3, np.r_[np.nan, np.zeros(N - 1)], np.zeros(N)), ValueError, "q must be finite"),
        ((0.3, np.zeros(N), np.r_[np.zeros(N - 1), np.inf]), ValueError, "qd must be finite"),
        ((float("nan"), np.zeros(N), np.zeros(N)), ValueError, "t must be finite"),
        ((-0.1, np.zeros(N), np.zeros(N)), ValueError, "t must be >= 0"),
        ((1.5, np.zeros(N), np.zeros(N)), ValueError, r"t must lie in \[0, t_f\]"),
        ((0.3, np.zeros(N - 1), np.zeros(N - 1)), ValueError, "q must have"),
        ((0.3, np.zeros(N), np.zeros(N), np.zeros(N)), TypeError, "qdd is only taken with lag > 0"),
    ],
)
def test_bad_input_is_refused_as_by_the_general_path(args: tuple, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        PLAIN(*args)


def test_the_lagged_law_needs_qdd_and_checks_it() -> None:
    with pytest.raises(TypeError, match="qdd is required with lag > 0"):
        LAGGED(0.3, np.zeros(N), np.zeros(N))
    with pytest.raises(ValueError, match="qdd must be finite"):
        LAGGED(0.3, np.zeros(N), np.zeros(N), np.r_[np.nan, np.zeros(N - 1)])
