"""rollout(): the joint-space core of reach(), without arms, presets or limits."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import mvreach as mr


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_rollout_is_reach_without_an_arm(lag: float) -> None:
    start, goal = np.array([[0.0, 1.0], [0.3, -0.2]]), np.array([0.5, 1.4])
    core = mr.rollout(start, goal, 0.8, sigma=[0.2, 0.3], settle=0.2, lag=lag, rate=250.0)
    planned = mr.reach(start, goal, 0.8, sigma=[0.2, 0.3], settle=0.2, lag=lag, rate=250.0)
    for name in ("t", "q", "qd", "qdd", "qddd", "target", "sigma", "lag", "weights"):
        assert np.array_equal(getattr(core, name), getattr(planned, name)), name
    assert core.hand is None and core.q.shape == (2, 251, 2)  # (0.8 + 0.2) s at 250 Hz, both ends


#: Bad arguments both rollout() and reach() take: (positional args, keyword args).
BAD_CALLS = [
    (([0.0], [1.0], -1.0), {}),
    (([0.0], [1.0], 0.8), {"sigma": 0.0}),
    ((np.zeros((2, 1)), np.zeros((3, 1)), 0.8), {}),
    (([0.0], [1.0], 0.8), {"rate": -5.0}),
    (([0.0], [1.0], 0.8), {"settle": -0.1}),
    (([0.0], [1.0], 0.8), {"lag": -0.05}),
    (([0.0, 1.0], [1.0, 0.5], 0.8), {"weights": [1.0, 1.0, 0.0, 1.0]}),
    (([0.0], [1.0], 0.8), {"aim": "target"}),
    (([0.0], [np.nan], 0.8), {}),
]


@pytest.mark.parametrize("args, kwargs", BAD_CALLS)
def test_rollout_checks_its_arguments_like_reach(args: tuple, kwargs: dict) -> None:
    """rollout() refuses what reach() refuses, with the same exception type and the same message."""
    with pytest.raises((ValueError, TypeError)) as planned:
        mr.reach(*args, **kwargs)
    with pytest.raises(planned.type) as core:
        mr.rollout(*args, **kwargs)
    assert str(core.value) == str(planned.value)
    first_word = str(core.value).split(" ")[0]
    assert first_word in {"duration", "sigma", "start", "rate", "settle", "lag", "weights", "aim", "goal"}, str(
        core.value
    )


def test_the_core_imports_no_arm_and_no_optional_dependency() -> None:
    """The core (mvreach.core) knows no arms: planning a joint-space motion imports neither mvreach.arms nor
    mvreach.planning, nor pinocchio, matplotlib or scipy.spatial."""
    script = (
        "import sys, mvreach.core.rollout as r\n"
        "r.rollout([0.0, 1.0], [0.5, 1.4], 0.8)\n"
        "bad = [m for m in sys.modules if m.startswith(('mvreach.arms', 'mvreach.planning', 'pinocchio', "
        "'matplotlib', 'example_robot_data', 'scipy.spatial'))]\n"
        "print(bad)\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]", result.stdout
