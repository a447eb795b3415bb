"""Motion.at (quintic Hermite between exact samples) and Motion.plot."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import mvreach as mr
import mvreach.core.adapters
import mvreach.core.motion

START, GOAL = [0.0, 1.0], [0.5, 1.4]


def plan(rate: float) -> mr.Motion:
    return mr.reach(START, GOAL, duration=0.8, sigma=0.2, rate=rate)


def test_at_returns_the_samples_exactly_at_sample_times() -> None:
    motion = plan(137.0)
    state = motion.at(motion.t)
    assert np.array_equal(state.q, motion.q) and np.array_equal(state.qd, motion.qd)
    assert np.array_equal(state.qdd, motion.qdd)


def test_at_matches_a_finer_plan_with_sixth_order_during_the_movement() -> None:
    """The reference is the law sampled at 8 kHz: exact to its integration's error (about 2e-11 rad here), which
    bounds what the comparison can see; at 20 and 40 Hz the interpolation's own error stands above it."""
    fine = plan(8000.0)
    moving = fine.t < 0.78
    errors = []
    for rate in (20.0, 40.0):
        state = plan(rate).at(fine.t)
        errors.append(np.abs(state.q - fine.q)[moving].max())
        assert np.abs(state.qd - fine.qd)[moving].max() < 1e-5
    # halving h divides a sixth-order error by 64; measured 2.8e-9 -> 4.6e-11 (the reference's floor near 2e-11)
    assert errors[0] / errors[1] > 32.0, errors
    assert errors[1] < 1e-10
    whole = plan(100.0).at(fine.t)
    assert np.abs(whole.q - fine.q).max() < 1e-8  # settling phase included: measured 5.7e-10


def test_at_is_at_rest_outside_the_motion_and_keeps_batch_and_scalar_shapes() -> None:
    motion = plan(100.0)
    before, after = motion.at(-1.0), motion.at(motion.t[-1] + 3.0)
    np.testing.assert_array_equal(before.q, START)
    np.testing.assert_array_equal(after.q, motion.q[-1])
    assert not before.qd.any() and not after.qdd.any() and before.q.shape == (2,)
    batch = mr.reach([[0.0, 1.0], [0.2, 0.9]], GOAL, duration=0.8, rate=100.0)
    assert batch.at([0.1, 0.2, 0.3]).q.shape == (2, 3, 2)
    np.testing.assert_array_equal(batch.at(batch.t[5]).q, batch.q[:, 5])


@pytest.mark.parametrize("bad", [np.nan, [[0.1]], "0.1"])
def test_at_refuses_bad_times(bad: object) -> None:
    with pytest.raises((ValueError, TypeError), match="^t "):
        plan(100.0).at(bad)  # type: ignore[arg-type]


def test_plot_draws_planar_and_spatial_paths() -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    planar = mr.reach(START, GOAL, 0.8, arm=mr.PlanarArm([0.35, 0.35]), rate=100.0)
    figure = planar.plot("planar")
    assert len(figure.axes) == 3 and figure.axes[0].name == "rectilinear"
    q0 = np.array([0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    spatial = mr.reach(q0, q0 + [0.3, 0.4, 0.2, 0.6, 0, 0, 0], 0.8, arm=mr.HumanArm(), sigma=0.2, rate=100.0)
    figure = spatial.plot()
    assert figure.axes[0].name == "3d"
    np.testing.assert_allclose(figure.axes[0].lines[0].get_data_3d()[2], spatial.hand[:, 2])
    joints_only = plan(100.0).plot()
    assert len(joints_only.axes) == 1 and len(joints_only.axes[0].lines) == 2 + 1  # two joints and the t_f line


def test_plot_is_the_plotting_layers_adapter() -> None:
    """Motion.plot draws through the adapter the facade registers (mvreach.core.adapters): the core never
    imports the plotting layer, and a user who imports only mvreach.core.motion still gets the figure."""
    pytest.importorskip("matplotlib")
    script = (
        "import sys\n"
        "from mvreach.core.rollout import rollout\n"
        "motion = rollout([0.0, 1.0], [0.5, 1.4], 0.8, rate=100.0)\n"
        "before = [m for m in sys.modules if m.startswith(('mvreach.plotting', 'matplotlib'))]\n"
        "figure = motion.plot('t')\n"
        "print(before, type(figure).__name__, 'mvreach.plotting.motion' in sys.modules)\n"
    )
    env = {**os.environ, "MPLBACKEND": "Agg"}
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True, env=env)
    assert result.stdout.split() == ["[]", "Figure", "True"], result.stdout + result.stderr


def test_plot_without_matplotlib_names_the_plot_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    motion = plan(100.0)
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith(("matplotlib.", "mvreach.plotting"))]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now raises ImportError
    with pytest.raises(
        ImportError, match=r"^plotting needs matplotlib, which is not installed: pip install 'mvreach\[plot\]'"
    ):
        motion.plot()


def test_plot_without_an_adapter_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(mvreach.core.adapters, "plot_motion", None)
    with pytest.raises(RuntimeError, match="no plotting adapter registered"):
        plan(100.0).plot()


#: Issue 23, fuzzing finding 3: durations whose end lies just past a 1 kHz grid time left a last sample interval
#: of 1e-12 to 1e-9 s.
JUST_PAST_A_SAMPLE = [0.8 + 3e-12, 0.8 + 1e-10, 0.8 + 7e-10, 0.8 + 2e-7]


@pytest.mark.parametrize("settle", [0.0, 0.3])
@pytest.mark.parametrize("duration", JUST_PAST_A_SAMPLE)
def test_the_last_sample_interval_is_at_least_half_a_period_and_at_stays_accurate(duration, settle) -> None:
    """The grid rule: k / 1000 up to the end, the last interval 0.5 to 1.5 ms, the end (at rest at the goal with a
    settling phase) the last sample. Motion.at inside that interval against the same motion at 7,919 Hz (a rate
    whose grid stays far from the end): within 1e-6 rad/s^2 while still moving (settle=0), where a 3e-12 s
    interval was off by 1.8e7."""
    motion = mr.reach(START, GOAL, duration, sigma=0.2, settle=settle, lag=0.05)
    intervals = np.diff(motion.t)
    assert motion.t[-1] == duration + settle and intervals.min() >= 0.5e-3 * (1.0 - 1e-9)
    assert intervals[-1] <= 1.5e-3 * (1.0 + 1e-9)
    np.testing.assert_allclose(motion.t[:-1], np.arange(motion.t.shape[0] - 1) / 1000.0, rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(motion.q[-1], GOAL, rtol=0.0, atol=1e-9)
    if settle > 0.0:
        assert not motion.qd[-1].any() and not motion.qdd[-1].any()
    reference = mr.reach(START, GOAL, duration, sigma=0.2, settle=settle, lag=0.05, rate=7919.0)
    inside = motion.t[-2] + np.linspace(0.0, 1.0, 11) * intervals[-1]
    state, expected = motion.at(inside), reference.at(inside)
    np.testing.assert_allclose(state.q, expected.q, rtol=0.0, atol=1e-10)
    np.testing.assert_allclose(state.qd, expected.qd, rtol=0.0, atol=1e-8)
    # the settling phase's end is not polynomial ((1 - x)^c, Motion.at): measured 1.3e-5 there, 3e-7 while moving
    np.testing.assert_allclose(state.qdd, expected.qdd, rtol=0.0, atol=1e-4 if settle else 1e-6)


def test_motion_of_is_the_dataclass_and_time_scale_defaults_to_one() -> None:
    """motion_of (the sampler's fast constructor) gives the same value as Motion(...), with the 13 fields of the
    sampler (time_scale 1.0) or all 14; a batch's first() keeps time_scale."""
    from dataclasses import fields, replace

    from mvreach.core.motion import Motion, motion_of

    motion = mr.reach([0.0, 1.0], [0.5, 1.4], duration=0.8, sigma=0.2, rate=100.0)
    values = [getattr(motion, field.name) for field in fields(Motion)]
    assert motion.time_scale == 1.0 and fields(Motion)[-1].name == "time_scale"
    assert motion_of(*values[:-1]).__dict__.keys() == Motion(*values).__dict__.keys()
    assert motion_of(*values[:-1]).time_scale == 1.0 and motion_of(*values[:-1], 2.5).time_scale == 2.5
    with pytest.raises(TypeError, match="motion_of takes 13 or 14 values, got 12"):
        motion_of(*values[:-2])
    batch = mr.reach([[0.0, 1.0], [0.2, 1.0]], [0.5, 1.4], duration=0.8, sigma=0.2, rate=100.0)
    assert replace(batch, time_scale=1.7).first().time_scale == 1.7


# ------------------------------------------------------------------------------ the hand path, computed when read
def _deferred(motion: mr.Motion) -> bool:
    return isinstance(motion.__dict__["_hand"], mvreach.core.motion.DeferredHand)


@pytest.mark.parametrize("arm", [mr.HumanArm(), mr.PlanarArm([0.3, 0.33])], ids=["human", "planar"])
def test_the_hand_path_is_computed_when_first_read_and_equals_the_arms_fk(arm) -> None:
    low, high = np.clip(arm.limits[:, 0], -2.0, 2.0), np.clip(arm.limits[:, 1], -2.0, 2.0)  # planar: unlimited
    start, goal = low + (high - low) * np.random.default_rng(4).uniform(0.3, 0.7, (2, arm.n_joints))
    motion = mr.reach(start, goal, 0.7, sigma=0.3, arm=arm, rate=200.0)
    assert _deferred(motion)  # planning ran no forward kinematics
    hand = motion.hand
    assert not _deferred(motion) and motion.hand is hand  # computed once, then kept
    np.testing.assert_array_equal(hand, arm.fk(motion.q))
    assert hand.shape == (motion.t.shape[0], 3 if arm.n_joints == 7 else 2)


def test_a_batch_keeps_its_hand_path_deferred_through_first_and_pickling() -> None:
    import copy
    import pickle

    arm = mr.HumanArm()
    low, high = arm.limits[:, 0], arm.limits[:, 1]
    pairs = low + (high - low) * np.random.default_rng(5).uniform(0.3, 0.7, (3, 2, 7))
    batch = mr.reach(pairs[:, 0], pairs[:, 1], 0.8, sigma=0.3, arm=arm, rate=100.0)
    first = batch.first()
    assert _deferred(batch) and _deferred(first)
    np.testing.assert_array_equal(first.hand, arm.fk(batch.q[0]))
    restored = pickle.loads(pickle.dumps(batch))  # the state holds the computed path, not the arm
    assert not isinstance(restored.__dict__["_hand"], mvreach.core.motion.DeferredHand)
    np.testing.assert_array_equal(restored.hand, arm.fk(batch.q))
    np.testing.assert_array_equal(copy.deepcopy(first).hand, first.hand)
    no_hand = mr.reach(pairs[0, 0], pairs[0, 1], 0.8, sigma=0.3, rate=100.0)
    assert no_hand.hand is None and pickle.loads(pickle.dumps(no_hand)).hand is None


def test_motions_with_a_deferred_hand_path_compare_and_replace_as_computed_ones() -> None:
    import dataclasses

    arm = mr.PlanarArm([0.3, 0.33])
    one = mr.reach([0.1, 1.0], [0.5, 1.4], 0.8, sigma=0.2, arm=arm, rate=100.0)
    two = mr.reach([0.1, 1.0], [0.5, 1.4], 0.8, sigma=0.2, arm=arm, rate=100.0)
    assert _deferred(one) and _deferred(two)
    for name in ("q", "qd", "target"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name))
    np.testing.assert_array_equal(dataclasses.replace(one, settle=1.0).hand, two.hand)
    assert dataclasses.replace(one, hand=None).hand is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        one.hand = None  # type: ignore[misc]
