"""The compiled, unchecked step APIs of FeedbackLaw and ReachController give the checked calls' values."""

from __future__ import annotations

import numpy as np
import pytest
from references.profiles import travelled_fraction

import mvreach as mr
import mvreach.core.sampling


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_law_step_equals_the_checked_call(lag):
    rng = np.random.default_rng(5)
    goal = rng.uniform(-1, 1, 7)
    law = mr.FeedbackLaw(mr.solve_gains(rng.uniform(0.1, 0.4, 7), 0.9, goal, lag=lag))
    out = np.empty(7)
    for t in np.concatenate([[0.0, 0.9], rng.uniform(0.0, 0.9, 50), law.gains.t[::37]]):
        q, qd, qdd = rng.normal(size=(3, 7))
        expected = law(float(t), q, qd, qdd if lag else None)
        result = law.step(float(t), q, qd, qdd if lag else None, out=out)
        assert result is out
        np.testing.assert_allclose(result, expected, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_controller_step_equals_the_checked_call_over_a_pushed_run(lag):
    start, goal, dt = np.zeros(3), np.array([0.5, -0.3, 0.8]), 1e-3
    fast = mr.ReachController(start, goal, 0.8, sigma=[0.2, 0.3, 0.15], lag=lag)
    checked = mr.ReachController(start, goal, 0.8, sigma=[0.2, 0.3, 0.15], lag=lag)
    q, qd, qdd, out = start.copy(), np.zeros(3), np.zeros(3), np.empty(3)
    for k in range(1150):
        t = k * dt
        if k == 400:
            qd = qd + 0.3
        u = fast.step(t, q, qd, qdd if lag else None, out)
        # after t_f the two entry points re-plan the settling with differently ordered arithmetic, whose
        # rounding the re-planning gains (up to 12 / R^2) amplify to about 1e-11
        np.testing.assert_allclose(u, checked(t, q, qd, qdd if lag else None), rtol=1e-10, atol=1e-10)
        if lag:
            q, qd, qdd = q + qd * dt, qd + qdd * dt, qdd + (u - qdd) * dt / lag
        else:
            q, qd = q + qd * dt + 0.5 * u * dt**2, qd + u * dt
    assert np.abs(q - goal).max() < 2e-3


def test_float32_batches_round_the_float64_motion():
    rng = np.random.default_rng(2)
    start, goal, sigma = rng.uniform(-1, 1, (20, 7)), rng.uniform(-1, 1, (20, 7)), rng.uniform(0.1, 0.4, (20, 7))
    single = mr.reach(start, goal, 1.0, sigma=sigma, dtype="float32")
    double = mr.reach(start, goal, 1.0, sigma=sigma)
    assert single.q.dtype == np.float32 and single.qddd.dtype == np.float32
    for name in ("q", "qd", "qdd", "qddd"):
        a, b = getattr(single, name), getattr(double, name)
        assert np.abs(a - b).max() <= 1e-6 * np.abs(b).max()  # float32 rounding (2^-24 = 6e-8 relative)
    with pytest.raises(ValueError, match="dtype"):
        mr.reach(start, goal, 1.0, sigma=sigma, dtype="float16")


def test_serial_and_parallel_kernels_give_the_same_motions(monkeypatch):
    rng = np.random.default_rng(4)
    start, goal, sigma = rng.uniform(-1, 1, (6, 3)), rng.uniform(-1, 1, (6, 3)), rng.uniform(0.1, 0.4, (6, 3))
    monkeypatch.setattr(mvreach.core.sampling, "PARALLEL_WORK", 0)
    parallel = mr.reach(start, goal, 0.8, sigma=sigma, lag=0.05)
    monkeypatch.setattr(mvreach.core.sampling, "PARALLEL_WORK", 10**15)
    serial = mr.reach(start, goal, 0.8, sigma=sigma, lag=0.05)
    np.testing.assert_array_equal(parallel.q, serial.q)
    np.testing.assert_array_equal(parallel.qddd, serial.qddd)


def test_cached_unit_profiles_give_the_batch_kernel_motion():
    """Single motions reuse the unit profiles of earlier calls with the same settings (new start and goal):
    bit for bit the motion the batch kernel computes afresh."""
    rng = np.random.default_rng(8)
    sigma = rng.uniform(0.1, 0.4, 4)
    for lag in (0.0, 0.05):
        pairs = rng.uniform(-1, 1, (3, 2, 4))
        batch = mr.reach(pairs[:, 0], pairs[:, 1], 0.7, sigma=sigma, lag=lag, rate=250.0)
        for k in range(3):  # the first call fills the cache, the others reuse it
            single = mr.reach(pairs[k, 0], pairs[k, 1], 0.7, sigma=sigma, lag=lag, rate=250.0)
            for name in ("q", "qd", "qdd", "qddd"):
                np.testing.assert_array_equal(getattr(single, name), getattr(batch, name)[k])
            np.testing.assert_array_equal(single.target, batch.target[k])


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_a_batch_integrates_each_distinct_setting_once_and_gives_every_motion_to_the_bit(monkeypatch, lag):
    """Motions of a batch with equal settings share their unit profiles (integrated once per distinct setting):
    bit for bit the motions planned one by one, with tails (t_f / sigma > 20) and both aims, also when the work
    is shared out over threads."""
    rng = np.random.default_rng(9)
    settings = np.array([[0.2, 0.3, 0.04], [0.25, 0.35, 0.05]])  # sigma 0.04: t_f / sigma = 30, a steady tail
    sigma = settings[[0, 1, 0, 0, 1, 0]]
    pairs = rng.uniform(-1, 1, (6, 2, 3))
    calls = []
    kernel = mvreach.core.sampling._profiles_kernel
    monkeypatch.setattr(mvreach.core.sampling, "_profiles_kernel", lambda *a: calls.append(a[1] - a[0]) or kernel(*a))
    for aim in ("goal", "paper"):
        for parallel_work in (1, 10**15):
            monkeypatch.setattr(mvreach.core.sampling, "PARALLEL_WORK", parallel_work)
            calls.clear()
            batch = mr.reach(pairs[:, 0], pairs[:, 1], 1.2, sigma=sigma, lag=lag, rate=200.0, aim=aim)
            assert sum(calls) == 2  # two distinct settings
            for k in range(6):
                single = mr.reach(pairs[k, 0], pairs[k, 1], 1.2, sigma=sigma[k], lag=lag, rate=200.0, aim=aim)
                for name in ("q", "qd", "qdd", "qddd", "target"):
                    np.testing.assert_array_equal(getattr(batch, name)[k], getattr(single, name), err_msg=name)


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_joints_with_equal_settings_share_a_profile_and_keep_their_own_motion(lag):
    """A joint whose settings equal an earlier joint's (a preset's group) takes its unit profile: every joint's
    motion is bit for bit the one it has planned alone."""
    sigma = np.array([0.2, 0.3, 0.2, 0.2, 0.3])
    start, goal = np.array([0.1, -0.4, 0.7, -0.2, 0.3]), np.array([0.5, 0.2, -0.1, 0.4, -0.6])
    motion = mr.reach(start, goal, 0.9, sigma=sigma, lag=lag, rate=300.0)
    for j in range(5):
        alone = mr.reach(start[j : j + 1], goal[j : j + 1], 0.9, sigma=sigma[j : j + 1], lag=lag, rate=300.0)
        for name in ("q", "qd", "qdd", "qddd"):
            np.testing.assert_array_equal(getattr(motion, name)[:, j], getattr(alone, name)[:, 0], err_msg=name)


def test_twins_of_the_paper_s_law_are_integrated_once():
    """Paper's-law joints with one substep count are integrated side by side, and a joint whose settings equal an
    earlier one's (sigma="auto"'s shoulder and distal joints) is left out of the group (the caller marks it done and
    copies its twin's units). A joint with other settings joins the group."""
    side_by_side = mvreach.core.sampling._side_by_side
    sigma = np.array([0.08, 0.08, 0.5, 0.08, 0.5, 0.2])
    p0, c0, lag = sigma**2, np.zeros(6), np.zeros(6)
    substeps, tails = np.ones(6, dtype=np.int64), np.full(6, -1, dtype=np.int64)
    done, group = np.zeros(6, dtype=np.bool_), np.empty(6, dtype=np.int64)
    count, grid = side_by_side(0, done, sigma, p0, c0, lag, substeps, tails, group)
    assert group[:count].tolist() == [0, 2, 5] and grid == 1
    assert done.tolist() == [True, False, True, False, False, True]


def _grouping(substeps, lag=None, tails=None):
    """(group, grid substep count) of :func:`mvreach.core.sampling._side_by_side` from joint 0 for distinct
    joints with these substep counts."""
    n = len(substeps)
    sigma = np.linspace(0.1, 0.2, n)
    lag = np.zeros(n) if lag is None else np.asarray(lag, dtype=float)
    tails = np.full(n, -1, dtype=np.int64) if tails is None else np.asarray(tails, dtype=np.int64)
    done, group = np.zeros(n, dtype=np.bool_), np.empty(n, dtype=np.int64)
    count, grid = mvreach.core.sampling._side_by_side(
        0, done, sigma, sigma**2, np.zeros(n), lag, np.asarray(substeps, dtype=np.int64), tails, group
    )
    assert done.tolist() == [j in group[:count] for j in range(n)]
    return group[:count].tolist(), grid


def test_joints_of_other_substep_counts_share_the_grid_where_it_costs_less():
    """One joint alone leaves the core mostly idle (its steps are a chain of dependent operations), so a joint
    with fewer or more substeps shares the grid of the finest when that costs less than a grid of its own
    (:func:`mvreach.core.sampling._lanes_cost`); many joints with few substeps do not take on one joint's many."""
    assert _grouping([2, 1]) == ([0, 1], 2)  # sigma="auto" on the HumanArm: a distal group and one other joint
    assert _grouping([1, 3]) == ([0, 1], 3)
    assert _grouping([1, 1, 1, 1, 8]) == ([0, 1, 2, 3], 1)
    assert _grouping([8, 1, 1, 1, 1]) == ([0], 8)
    assert _grouping([2, 2, 1, 1, 1, 1, 1]) == ([0, 1], 2)
    # only the paper's law without a tail joins: lagged joints and joints with a tail are integrated alone
    assert _grouping([2, 1, 1], lag=[0.0, 0.05, 0.0]) == ([0, 2], 2)
    assert _grouping([2, 1, 1], tails=[0, -1, -1]) == ([0], 2)
    assert _grouping([2, 1, 1], tails=[-1, 0, -1]) == ([0, 2], 2)


def test_a_joint_on_a_shared_finer_grid_moves_as_planned_alone_to_the_integration_accuracy():
    """Sharing a finer grid only shortens a joint's steps: its motion stays within the integration accuracy (1e-9 of
    the amplitude, tests/core/test_profile.py) of the one it has planned alone, and it still lands exactly."""
    sigma = np.array([0.04, 0.5])  # substep counts 2 and 1 at 1 kHz: one grid
    start, goal = np.array([0.3, -0.2]), np.array([-0.5, 0.6])
    motion = mr.reach(start, goal, 1.0, sigma=sigma, settle=0.3)
    for j in range(2):
        alone = mr.reach(start[j : j + 1], goal[j : j + 1], 1.0, sigma=sigma[j : j + 1], settle=0.3)
        amplitude = abs(goal[j] - start[j])
        np.testing.assert_allclose(motion.q[:, j], alone.q[:, 0], rtol=0, atol=1e-9 * amplitude)
        assert motion.q[-1, j] == pytest.approx(goal[j], abs=1e-12)
    assert not np.array_equal(motion.q[:, 1], alone.q[:, 0])  # the grids differ: the shared one is finer


@pytest.mark.parametrize("sigma", [0.2, [0.2, 0.31]])
def test_the_shared_times_of_single_motions_cannot_be_changed_in_place(sigma):
    """Single motions of one timing share their sample times (a replanning loop's, sigma="auto"'s): they are
    read-only, so shifting one motion's t in place is refused instead of shifting every later motion's (it did:
    ``a.t[:] += 5`` moved the times of the next motions with those settings). A shifted copy is the way."""
    first = mr.reach([0.1, 0.2], [0.5, 0.6], 1.0, sigma=sigma)
    with pytest.raises(ValueError, match="read-only"):
        first.t[:] += 5.0
    shifted = first.t + 5.0
    again = mr.reach([0.3, -0.2], [0.5, -0.6], 1.0, sigma=sigma)
    np.testing.assert_array_equal(again.t, mvreach.core.sampling.sample_times(1.0, again.settle, 1000.0))
    assert shifted[0] == 5.0


def test_the_shared_constants_of_single_motions_stay_as_they_were():
    """A single motion's constant arguments are one array per joint count, shared by every plan (no tail index,
    the curves built in the kernel, zero acceleration weights): plans of every path (sigma="auto"'s new paper's
    settings, known settings, a lag, acceleration weights, a batch, a steady tail) leave them as they were."""
    from mvreach.core import steady

    n = 3
    start, goal = np.array([0.1, 0.2, -0.3]), np.array([0.5, 0.6, 0.4])
    for _ in range(2):  # new settings, then the same again (their record)
        mr.reach(start, goal, 1.0, sigma=[0.1, 0.2, 0.3])
    mr.reach(start, goal, 1.0, sigma=0.2, lag=0.05)
    mr.reach(start, goal, 1.0, sigma=0.2, lag=0.05, weights=[1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01])
    mr.reach(np.stack([start, goal]), np.stack([goal, start]), 1.0, sigma=[[0.1, 0.2, 0.3], [0.3, 0.2, 0.1]])
    mr.reach(start, goal, 40.0, sigma=0.05, rate=100.0)  # a steady tail
    np.testing.assert_array_equal(steady.no_tails((1, n))[0], np.full((1, n), -1))
    gains, mats, at = mvreach.core.sampling._built_here(n)
    assert gains.size == mats.size == 0
    np.testing.assert_array_equal(at, np.full((n, 2), -1))
    np.testing.assert_array_equal(mvreach.core.sampling._no_acceleration_weights(n), np.zeros((1, n)))


def test_new_paper_settings_plan_as_the_general_path_to_the_bit(monkeypatch):
    """A single motion's new settings of the paper's law take one compiled check (sampling._new_paper_settings)
    instead of the general path's records: the same unit profiles, residuals and times to the bit, over joint
    counts, weights, durations, settling and rates; settings it does not take (a steady tail, a lag, acceleration
    weights) go the general way."""
    sampling = mvreach.core.sampling
    taken = []
    fused = sampling._new_paper_settings
    monkeypatch.setattr(sampling, "_new_paper_settings", lambda *a: taken.append(fused(*a)) or taken[-1])
    rng = np.random.default_rng(17)
    for trial in range(80):
        n = int(rng.integers(1, 8))
        sigma = rng.uniform(0.005, 0.6, (1, n))
        weights = np.concatenate([rng.uniform(0.5, 2.0, (1, n)), rng.uniform(0.02, 1.0, (1, n))], axis=1)
        lag = np.zeros((1, n)) if trial % 10 else np.full((1, n), 0.05)
        if trial % 15 == 0:
            weights = np.concatenate([weights, np.full((1, n), 0.01)], axis=1)
        duration, settle = float(rng.uniform(0.2, 1.5)), float(rng.choice([0.0, 0.3]))
        rate = float(rng.choice([100.0, 1000.0, 333.0]))
        start = np.zeros((1, n))
        taken.clear()
        sampling._RECENT_PROFILES.clear()
        first = sampling._single_profiles(start, duration, settle, rate, sigma, weights, lag)
        sampling._RECENT_PROFILES.clear()
        sampling._single_joints(sampling._settings_key(sigma, weights, lag), sigma, weights, lag)  # now recorded
        general = sampling._single_profiles(start, duration, settle, rate, sigma, weights, lag)
        for a, b in zip(first, general, strict=True):
            np.testing.assert_array_equal(a, b)
        tailed = duration / sigma.min() > mvreach.core.steady.PAPER_TAIL_MIN_TAU
        ordinary = not lag.any() and weights.shape[1] == 2 * n and not tailed
        assert (bool(taken) and taken[0] is not None) == ordinary
    assert sampling._new_paper_settings is not fused


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"sigma": 2.0, "weights": [1e4, 1.0]}, "P0 = sigma"),  # P0 above MAX_P0: check_p0's message
        ({"sigma": 0.01, "rate": 0.001}, "too low for sigma"),  # too many substeps: substeps_per_sample's
    ],
)
def test_new_paper_settings_are_refused_as_before(kwargs, message):
    """Settings the compiled check refuses go the general way, which names the problem as it did."""
    arguments = {"duration": 1.0, **kwargs}
    with pytest.raises(ValueError, match=message):
        mr.reach([0.1], [0.5], **arguments)


def test_a_single_motion_keeps_its_profiles_from_the_second_time_its_settings_come(monkeypatch):
    """A replanning loop (same settings and timing, new start and goal) integrates its unit profiles twice and then
    reads them; settings that come once (sigma="auto"'s, a preset's natural duration) are not kept, so their
    memory serves the next call. Every call gives the motion planned afresh, to the bit."""
    sampling = mvreach.core.sampling
    integrated = []
    kernel = sampling._unit_profiles
    monkeypatch.setattr(sampling, "_unit_profiles", lambda *a: integrated.append(1) or kernel(*a))
    sigma = np.array([0.2137, 0.3319])  # settings no other test plans
    goals = np.array([[0.4, -0.3], [0.1, 0.5], [-0.2, 0.2], [0.6, 0.0]])
    motions = [mr.reach([0.0, 0.1], goal, 0.8, sigma=sigma) for goal in goals]
    assert len(integrated) == 2
    assert sampling._RECENT_PROFILES.get(sampling._profiles_key(
        sampling._settings_key(sigma[None], mr.default_weights(2)[None], np.zeros((1, 2))), 0.8,
        motions[0].settle, 1000.0)) is not None  # fmt: skip
    for goal, motion in zip(goals, motions, strict=True):
        sampling._RECENT_PROFILES.clear()
        sampling._SEEN_PROFILES.clear()
        afresh = mr.reach([0.0, 0.1], goal, 0.8, sigma=sigma)
        np.testing.assert_array_equal(motion.q, afresh.q)
        np.testing.assert_array_equal(motion.qddd, afresh.qddd)


@pytest.mark.parametrize("lag", [0.0, 0.05])
@pytest.mark.parametrize("off_grid", [0.0, 0.2e-3, 0.7e-3])
def test_the_movement_is_the_same_whatever_the_settling_after_it(off_grid, lag):
    """The unit profiles up to t_f do not depend on the settling after it: with settle = 0 and t_f less than half a
    sample period past a grid time, the end merges into that sample and the kernel integrates beside the unit
    profiles; otherwise it writes them in place. Both give the same samples, to the bit (the motions differ by
    their landing, whose residual includes the settling's travel)."""
    sampling = mvreach.core.sampling
    duration = 0.8 + off_grid
    sigma, lags = np.array([[0.08, 0.2, 0.35]]), np.full((1, 3), lag)
    weights, start = mr.default_weights(3)[None], np.zeros((1, 3))
    settled = sampling._single_profiles(start, duration, 0.3, 1000.0, sigma, weights, lags)
    plain = sampling._single_profiles(start, duration, 0.0, 1000.0, sigma, weights, lags)
    grid = int(np.floor(duration * 1000.0 + 1e-9))  # the last grid sample at or before t_f
    merged = 0.0 < off_grid < 0.5e-3  # with settle = 0 that sample became the end
    shared = grid if merged else grid + 1
    assert plain[0].shape[2] == (grid + 2 if off_grid >= 0.5e-3 else grid + 1)  # merged: t_f itself is the end
    np.testing.assert_array_equal(settled[0][:, :, :shared], plain[0][:, :, :shared])
    np.testing.assert_array_equal(settled[2][:shared], plain[2][:shared])


@pytest.mark.parametrize("stride", [1, 3])
@pytest.mark.parametrize("t_f", [1.0, 1.0003, 0.9997])
def test_the_nodes_pass_through_every_stride_th_sample_and_t_f(t_f, stride):
    """A joint whose step spans several sample intervals is integrated on every stride-th sample (and t_f, which may
    fall between two samples); :func:`mvreach.core.profile.unit_motions` fills the samples between them."""
    dt = 1e-3
    node_t, outputs, columns = mvreach.core.sampling._movement_nodes(0.0, 0, stride * dt, dt, t_f, stride)
    last = int(np.floor(t_f / dt + 1e-9))
    end = last + (1 if t_f - last * dt > 1e-12 else 0)
    np.testing.assert_array_equal(columns[:-1], np.arange(0, end, stride))
    assert columns[-1] == end and node_t[outputs[-1]] == t_f == node_t[-1]
    np.testing.assert_array_equal(node_t[outputs[:-1]], columns[:-1] * dt)
    assert np.diff(node_t).max() <= stride * dt * (1.0 + 1e-9) and (np.diff(node_t) > 0.0).all()
    if stride == 1:  # every sample is a node
        np.testing.assert_array_equal(outputs, np.arange(node_t.shape[0]))


@pytest.mark.parametrize("rate", [1000.0, 3233.0])
def test_a_short_movement_that_barely_moves_is_accurate_relative_to_its_travel(rate):
    """Landing divides the unit profile by its travel 1 - kappa (here 7e-6: t_f / sigma = 0.07), and its error
    with it: the movement takes at least MIN_MOVEMENT_NODES steps, whatever the rate and the accurate step, so that
    the motion is within 1e-9 of its amplitude (5 steps gave 5e-7)."""
    sigma, duration = 0.37803187, 0.027936651406374288
    weights = np.array([1.0, 2.76709495])
    start, goal = np.array([-0.7543166]), np.array([0.61755239])
    motion = mr.reach(start, goal, duration, sigma=sigma, weights=weights, rate=rate, settle=0.0)
    p0 = sigma**2 * weights[0] / weights[1]
    d = travelled_fraction(p0, duration / sigma, motion.t / sigma)
    assert d[-1] < 1e-5  # it barely moves
    expected = start + (goal - start) * d[:, None] / d[-1]  # q = goal + A (e - kappa), A = (start - goal) / d_f
    np.testing.assert_allclose(motion.q, expected, rtol=0, atol=1e-9 * abs(goal - start).max())
