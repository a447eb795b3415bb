"""The position range the sampler records as it writes a motion (mvreach.core.motion.recorded_position_range):
each joint's smallest and largest written position, bit for bit the extremes of q itself, on every path of the
sampler (one motion, a batch of one setting, of a few, of all different), both dtypes, with and without a lag or a
settling phase; and the limit warning it feeds (mvreach.planning.problem)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import mvreach as mr
from mvreach.core.motion import recorded_position_range, with_hand


def extremes(q: np.ndarray) -> np.ndarray:
    return np.stack([q.min(axis=-2), q.max(axis=-2)], axis=-1)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@pytest.mark.parametrize("lag", [0.0, 0.04])
@pytest.mark.parametrize("settle", [0.0, 0.25])
def test_the_recorded_range_is_the_extremes_of_q_to_the_bit(dtype: str, lag: float, settle: float) -> None:
    rng = np.random.default_rng(11)
    batch, n = 40, 3
    starts, goals = rng.uniform(-1.0, 1.0, (batch, n)), rng.uniform(-1.0, 1.0, (batch, n))
    goals[:5] = starts[:5]  # joints that stay: start = goal, the range is one point
    own = rng.uniform(0.08, 0.4, (batch, n))
    few = own[rng.integers(0, 3, batch)]  # three settings among 40 motions: profiles shared
    for sigma in (own, few, own[0]):  # all different, a few, one setting (a preset's)
        for count in (batch, 2):
            motion = mr.reach(starts[:count], goals[:count], 0.7, sigma=sigma[:count] if sigma.ndim == 2 else sigma,
                              lag=lag, settle=settle, rate=137.0, dtype=dtype)  # fmt: skip
            recorded = recorded_position_range(motion)
            assert recorded is not None and recorded.dtype == motion.q.dtype
            np.testing.assert_array_equal(recorded, extremes(motion.q))
    # a single motion records none: its warning reads its positions (fewer than a batch's)
    assert recorded_position_range(mr.reach(starts[7], goals[7], 0.7, sigma=own[7], lag=lag, dtype=dtype)) is None


def test_a_range_travels_only_with_its_own_q() -> None:
    motion = mr.reach([[0.0, 1.0], [0.1, 1.0]], [[0.5, 1.4], [0.4, 1.3]], 0.8, sigma=0.2)
    assert recorded_position_range(with_hand(motion, None)) is recorded_position_range(motion)  # same q
    moved = dataclasses.replace(motion, q=motion.q + 1.0)
    assert recorded_position_range(moved) is None  # a copy with another q: the range is not carried over
    copy = object.__new__(mr.Motion)
    copy.__dict__.update(motion.__dict__, q=motion.q.copy())
    assert recorded_position_range(copy) is None  # the record names its own q
    assert recorded_position_range(mr.reach([[0.0, 1.0]] * 2, [[0.5, 1.4]] * 2, 0.8, sigma=0.2).first()) is None


def test_the_limit_warning_reads_the_recorded_range(monkeypatch: pytest.MonkeyPatch) -> None:
    """reach() with an arm checks a batch against the limits from the range the sampler recorded (the same
    answer as a pass over q: tests/arms/test_ik.py), without reading q again; a single motion by its q."""
    import mvreach.planning.problem as problem

    seen: list[np.ndarray] = []
    monkeypatch.setattr(problem, "range_leaves_limits", lambda arm, q_range, tol: seen.append(q_range) or False)
    monkeypatch.setattr(problem, "leaves_limits", lambda arm, q, tol: seen.append(q) or False)
    arm = mr.PlanarArm([0.3, 0.3], limits=[[-1.0, 1.0], [0.0, 2.0]])
    batch = mr.reach([[0.0, 0.5], [0.2, 0.5]], [[0.9, 1.5], [0.5, 1.0]], 0.8, sigma=0.2, arm=arm)
    single = mr.reach([0.0, 0.5], [0.9, 1.5], 0.8, sigma=0.2, arm=arm)
    assert len(seen) == 2
    np.testing.assert_array_equal(seen[0], extremes(batch.q))
    assert seen[1] is single.q


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_the_kernel_range_holds_for_any_unit_profile(dtype: type) -> None:
    """The writing kernel on random unit profiles (not monotone, unlike the law's: e rises above its start and
    falls below its end), either aim, both signs of the amplitude: the range is the extremes of what it wrote."""
    from mvreach.core import sampling

    rng = np.random.default_rng(5)
    for trial in range(200):
        n, count, batch = 3, int(rng.integers(2, 30)), 4
        units = rng.uniform(-2.0, 3.0, (n, 4, count))
        units[:, 0, 0] = 1.0
        kappa = rng.uniform(0.0, 0.9, n)
        start, goal = rng.uniform(-1.0, 1.0, (batch, n)), rng.uniform(-1.0, 1.0, (batch, n))
        outputs = [np.empty((batch, count, n), dtype=dtype) for _ in range(4)]
        target, residual, q_range = np.empty((batch, n)), np.empty((batch, n)), np.empty((batch, n, 2), dtype=dtype)
        e_range = np.empty((n, 2))
        sampling._unit_range(units, e_range)
        b = trial % batch
        land = bool(trial % 2)
        assert sampling._write_motion(units, kappa, b, start, goal, land, *outputs, target, residual, e_range, q_range)
        np.testing.assert_array_equal(q_range[b], extremes(outputs[0][b]))
