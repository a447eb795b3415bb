"""rollout(): the joint-space core of reach(), without arms, presets or limits."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import mvreach as mr
from mvreach.core import rollout as rollout_module
from mvreach.core.rollout import Rollout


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


@pytest.mark.parametrize("sigma, lag", [(0.2, None), (1, 0.05), (0.3, 0.0), (0.25, -0.0)])
def test_settings_given_as_plain_numbers_are_checked_once_and_owned_by_each_rollout(sigma: float, lag: float) -> None:
    """The cache of checked plain-number settings gives what the checks of the same settings as arrays give, to the
    bit, and every Rollout its own arrays: changing one problem's in place leaves the next problem as it was."""
    start, goal = np.zeros((1, 3)), np.full((1, 3), 0.4)
    given_lag = None if lag is None else np.full(3, lag)
    reference = Rollout.from_postures(start, goal, False, np.full(3, float(sigma)), None, given_lag)  # another key
    rollout_module._RECENT_SETTINGS.clear()
    first = Rollout.from_postures(start, goal, False, sigma, None, lag)  # checked, and its results kept
    checked = {name: getattr(first, name).copy() for name in ("sigma", "lag", "weights")}
    for name in ("sigma", "lag", "weights"):  # a caller breaking "do not change in place" harms only its own problem
        if getattr(first, name).flags.writeable:  # (the default weights are shared and read-only)
            getattr(first, name)[...] = 9.0
    second = Rollout.from_postures(start, goal, False, sigma, None, lag)  # from the cache
    for name in ("sigma", "lag", "weights"):
        assert np.array_equal(getattr(second, name), getattr(reference, name)), name
        assert getattr(second, name).tobytes() == checked[name].tobytes(), name  # the bits of the checks' result
        assert getattr(second, name).flags.writeable == getattr(first, name).flags.writeable, name
        if getattr(second, name).flags.writeable:
            assert not np.shares_memory(getattr(second, name), getattr(first, name)), name
    other_lag = Rollout.from_postures(start, goal, False, sigma, None, 0.07)  # each number is in the key
    assert np.array_equal(other_lag.lag, np.full((1, 3), 0.07)) and other_lag.weights.shape == (1, 9)
    other_batch = Rollout.from_postures(np.zeros((2, 4)), np.ones((2, 4)), True, sigma, None, lag)  # so is the shape
    assert other_batch.sigma.shape == other_batch.lag.shape == (2, 4)
    with pytest.raises(ValueError, match="sigma must be > 0"):
        Rollout.from_postures(start, goal, False, -float(sigma), None, lag)  # another number: checked again


def test_settings_given_as_small_arrays_are_checked_once_and_every_value_is_in_the_key() -> None:
    """A preset's per-joint sigma, weights and lag (small float64 arrays) are cached by their bytes: the same
    results as the first checks, owned by each Rollout; an array differing in one value is checked again."""
    start, goal = np.zeros((1, 3)), np.full((1, 3), 0.4)
    sigma, lag, weights = np.array([0.2, 0.3, 0.4]), np.full(3, 0.05), np.array([1.0, 1, 1, 0.1, 0.1, 0.1, 0, 0, 1e-3])
    rollout_module._RECENT_SETTINGS.clear()
    first = Rollout.from_postures(start, goal, False, sigma, weights, lag)
    assert len(rollout_module._RECENT_SETTINGS) == 1
    second = Rollout.from_postures(start, goal, False, sigma.copy(), weights.copy(), lag.copy())  # the same values
    assert len(rollout_module._RECENT_SETTINGS) == 1
    for name in ("sigma", "lag", "weights"):
        assert getattr(second, name).tobytes() == getattr(first, name).tobytes(), name
        assert not np.shares_memory(getattr(second, name), getattr(first, name)), name
    sigma[1] = 0.35  # the caller changes its array afterwards: the cache kept its own copy
    again = Rollout.from_postures(start, goal, False, np.array([0.2, 0.3, 0.4]), weights, lag)
    np.testing.assert_array_equal(again.sigma, [[0.2, 0.3, 0.4]])
    with pytest.raises(ValueError, match="sigma must be > 0"):
        Rollout.from_postures(start, goal, False, np.array([0.2, -0.3, 0.4]), weights, lag)
    with pytest.raises(ValueError, match="lag must be 0 or at least"):
        Rollout.from_postures(start, goal, False, sigma, weights, np.array([0.05, 1e-9, 0.05]))


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_a_motion_that_overflows_its_float_type_is_refused(dtype):
    """Jerks of about amplitude / sigma^3 (times a few): 1e37 rad at sigma 0.1 overflows float32 but not float64,
    1e306 overflows both. Refused with a ValueError, never returned holding inf."""
    for amplitude, refused in ((1e37, dtype == "float32"), (1e306, True)):
        if refused:
            with pytest.raises(ValueError, match="too large for sigma"):
                mr.reach([0.0], [amplitude], 1.0, sigma=0.1, dtype=dtype)
        else:
            motion = mr.reach([0.0], [amplitude], 1.0, sigma=0.1, dtype=dtype)
            assert all(np.isfinite(getattr(motion, name)).all() for name in ("q", "qd", "qdd", "qddd"))


def test_remembered_dimensionless_weights_are_per_shape_and_handed_out_as_copies():
    """sampling._checked_weights remembers (P0, C0) by the bytes of (sigma, weights): arrays of other shapes with
    the same bytes are other parameters, and what a caller does with its copy changes nothing."""
    from mvreach.core import sampling

    values = np.array([0.1, 0.2, 0.3, 0.4])
    weights = np.array([1.0, 2.0, 3.0, 4.0, 0.5, 0.6, 0.7, 0.8])
    one = sampling._checked_weights(np.zeros((1, 4)), 1.0, 0.3, 100.0, values[None], weights[None])
    two = sampling._checked_weights(np.zeros((2, 2)), 1.0, 0.3, 100.0, values.reshape(2, 2), weights.reshape(2, 4))
    np.testing.assert_array_equal(one[0], sampling.dimensionless_weights(values[None], weights[None])[0])
    np.testing.assert_array_equal(
        two[0], sampling.dimensionless_weights(values.reshape(2, 2), weights.reshape(2, 4))[0]
    )
    assert one[0].shape == (1, 4) and two[0].shape == (2, 2)
    one[0][...] = -1.0
    again = sampling._checked_weights(np.zeros((1, 4)), 1.0, 0.3, 100.0, values[None], weights[None])
    assert (again[0] > 0.0).all()


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_a_single_motion_is_the_first_of_its_batch(lag):
    """Rollout.sample(single=True) makes the one motion of a single problem as Motion.first() of the batch gives
    it: every field, to the bit; a batch is refused."""
    start, goal = np.array([[0.1, -0.4, 0.3]]), np.array([[0.6, 0.2, -0.1]])
    rollout = Rollout.from_postures(start, goal, False, [0.15, 0.2, 0.3], lag=lag)
    single, first = rollout.sample(0.9, 0.3, single=True), rollout.sample(0.9, 0.3).first()
    assert single.q.shape == first.q.shape == (1201, 3)
    for name, value in first.__getstate__().items():
        mine = single.__getstate__()[name]
        assert np.array_equal(mine, value) if isinstance(value, np.ndarray) else mine == value, name
    batch = Rollout.from_postures(np.vstack([start, goal]), np.vstack([goal, start]), True, 0.2)
    with pytest.raises(ValueError, match="single takes a single motion, got a batch of 2"):
        batch.sample(0.9, 0.3, single=True)
