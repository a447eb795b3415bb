"""Long motions (large t_f / sigma) and stiff weights: the steady-state tail and the cost bounds."""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import ThreadpoolController

import mvreach as mr
import mvreach.core.sampling
from mvreach.core import steady
from mvreach.core.profile import MAX_P0, tau_step
from mvreach.core.universal import steady_point


def _whole_and_tail(monkeypatch, **kwargs):
    tail = mr.reach(**kwargs)
    monkeypatch.setattr(steady, "TAIL_MIN_TAU", np.inf)  # integrate the whole motion
    monkeypatch.setattr(steady, "PAPER_TAIL_MIN_TAU", np.inf)
    mvreach.core.sampling._RECENT_PROFILES.clear()
    whole = mr.reach(**kwargs)
    return tail, whole


@pytest.mark.parametrize(
    ("ratio", "lag", "velocity_weight"),
    [
        (120.0, 0.0, 0.1),
        (121.0, 0.5, 0.1),
        (400.0, 0.0, 0.1),
        (300.0, 0.5, 0.1),
        (2000.0, 0.5, 0.1),
        (1e4, 0.0, 1e8),
        (3e3, 2.0, 1e12),
    ],  # fmt: skip
)
def test_the_steady_tail_gives_the_whole_integration(monkeypatch, ratio, lag, velocity_weight):
    """Exact propagation before the switch and Runge-Kutta after it give the motion integrated whole with the
    accurate step, to the integrator's accuracy (1e-9 of the amplitude). The last two cases have P0 = 1e-14
    and below, whose states start tiny and pass the change test long before the fixed point."""
    sigma = np.array([0.8 / ratio, 1.6 / ratio])
    weights = [1.0, 1.0, velocity_weight, velocity_weight] + ([0.0, 0.0] if lag else [])
    kwargs = dict(start=[0.0, 0.3], goal=[1.0, -0.5], duration=0.8, sigma=sigma, lag=lag * sigma, weights=weights)
    tails = steady.steady_tails(sigma[None], (sigma**2 / velocity_weight)[None], 0 * sigma[None], lag * sigma[None],
                                0.8, 1000.0)[0]  # fmt: skip
    assert tails[0, 0] >= 0  # joint 0 has a tail (t_f / sigma beyond the steady point)
    tail, whole = _whole_and_tail(monkeypatch, rate=1000.0, **kwargs)
    for name in ("q", "qd", "qdd", "qddd"):
        a, b = getattr(tail, name), getattr(whole, name)
        assert np.abs(a - b).max() <= 1e-9 * np.abs(b).max(), name
    np.testing.assert_allclose(tail.q[-1], [1.0, -0.5], rtol=0, atol=1e-12)


def test_a_long_paper_motion_is_the_critically_damped_closed_form():
    """Far from t_f the paper's gains sit at the fixed point R = 1/2, where e'' = -e/4 - e' (T = t / sigma):
    e = (1 + T/2) exp(-T/2). At t_f / sigma = 1e5 the motion is that closed form (aimed at the goal)."""
    sigma, duration, rate = 2e-4, 20.0, 2e4
    motion = mr.reach([0.0], [1.0], duration, sigma=sigma, rate=rate, aim="paper", settle=0.0)
    t = motion.t[motion.t < 0.5 * duration]
    big_t = t / sigma
    expected = 1.0 - (1.0 + big_t / 2.0) * np.exp(-big_t / 2.0)
    np.testing.assert_allclose(motion.q[: t.size, 0], expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(motion.qd[: t.size, 0], big_t / 4.0 * np.exp(-big_t / 2.0) / sigma, rtol=0, atol=1e-9)


@pytest.mark.parametrize("ratio", [1e5, 1e6, 1e9])
@pytest.mark.parametrize("lag", [0.0, 0.5])
def test_extreme_duration_over_sigma_lands_finite(ratio, lag):
    """t_f / sigma = 1e5 took 5 s and 0.7 GB, 1e6 51 s and 4.8 GB; the tail makes the cost independent of it
    (at most steady.MAX_STEPS Runge-Kutta steps per joint)."""
    sigma = 0.8 / ratio
    motion = mr.reach([0.0, 0.5], [1.0, -0.2], 0.8, sigma=sigma, lag=lag * sigma)
    for name in ("q", "qd", "qdd", "qddd"):
        assert np.isfinite(getattr(motion, name)).all()
    np.testing.assert_array_equal(motion.q[-1], [1.0, -0.2])
    np.testing.assert_allclose(motion.qd[-1], 0.0, atol=1e-12)


@pytest.mark.parametrize("weights", [[1e40, 1.0], [1e12, 1.0], [1.0, 0.0 + 1e-300]])
def test_stiff_weights_are_refused_naming_weights_and_p0(weights):
    with pytest.raises(ValueError, match=r"weights: joint 0 .*P0 = sigma\^2 a / b"):
        mr.reach([0.0], [1.0], 0.8, sigma=0.2, weights=weights)


def test_a_motion_beyond_the_step_budget_is_refused_naming_the_lag():
    """lag / sigma = 1.5e-3 needs steps of 1.5e-5 in tau: the gains settle only after about 8e6 steps, beyond
    the budget, so a motion longer than the budget is refused instead of taking minutes and gigabytes."""
    with pytest.raises(ValueError, match=r"joint 0 would need .* Runge-Kutta steps .*use a larger lag"):
        mr.reach([0.0], [1.0], 100.0, sigma=0.2, lag=0.2 * 1.5e-3, rate=100.0)


@pytest.mark.parametrize(("duration", "rate"), [(1.0, 1e9), (1e5, 1e5), (0.8, 1e300)])
def test_an_output_beyond_the_memory_bound_is_refused_before_allocating(duration, rate):
    """--rate 1e9 and --duration 1e6 ended in MemoryError (and 1e308 in OverflowError) from numpy."""
    with pytest.raises(ValueError, match=r"samples per joint: .* GiB, more than the 8 GiB a call may allocate"):
        mr.reach([0.0], [1.0], duration, sigma=0.2, rate=rate, settle=0.3)


def test_solve_gains_refuses_stiff_weights_and_oversized_grids_before_allocating():
    """A weight ratio of 1e12 grew to 17 GB before a MemoryError; t_f / sigma = 1e5 needs 1e7 grid intervals."""
    with pytest.raises(ValueError, match=r"weights: joint 0 .*P0 = sigma\^2 a / b = 4e\+10"):
        mr.solve_gains([0.2], 0.8, [1.0], weights=[1e12, 1.0])
    with pytest.raises(ValueError, match=r"needs 10,000,000 grid intervals .* n_intervals for a coarser grid"):
        mr.solve_gains([0.8e-5], 0.8, [1.0])
    coarse = mr.solve_gains([0.8e-5], 0.8, [1.0], n_intervals=1000)  # asked for explicitly: allowed
    assert coarse.t.shape == (1001,)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(start=[0, -0.2052], goal=[0.6232, -0.01634], duration=0.8, lag=1e308, rate=174.9), "lag"),
        (dict(start=[-0.5177, -0.2575], goal=[-0.05665, -0.08069], duration=1.08, sigma=1e-9, lag=0.05515), "lag"),
        (dict(start=[0.5897], goal=[-1e308], duration=0.87), "start and goal are too large"),
        (dict(start=[1e308, 1], goal=[0.4, 1.0], duration=0.8), "start and goal are too large"),
        (dict(start=[0.25, -0.04], goal=[0.5, -0.85], duration=0.8, rate=5e-324), "rate"),
        (dict(start=[0.25, -0.04], goal=[0.5, -0.85], duration=0.8, rate=1e-6), "rate = 1e-06 Hz is too low"),
        (dict(start=[-0.98], goal=[-0.74], duration=None, settle=0.42, max_velocity=5e-324, rate=168), "limits"),
        (dict(start=[-0.98], goal=[-0.74], duration=None, max_velocity=1e-9), "beyond the 1e\\+06 s planned"),
        (
            dict(start=[-0.98], goal=[-0.74], duration=None, max_velocity=1e-9, timing="fixed-sigma"),
            "beyond the 1e\\+06 s searched",
        ),  # fmt: skip
        (dict(start=[-0.98], goal=[-0.74], duration=0.87, max_velocity=5e-324), "beyond the 1e\\+06 s planned"),
    ],
)
def test_library_reproducers_of_the_cli_fuzz_are_clear_errors(kwargs, message):
    """Each returned NaN or inf silently, hung (max_velocity 5e-324) or ran out of memory before."""
    with pytest.raises(ValueError, match=message):
        mr.reach(**kwargs)


@pytest.mark.parametrize("lag", [0.0, 0.3])
def test_a_sub_picosecond_tail_after_the_last_sample_is_sampled_right(lag):
    """t_f one rounding step past a sample time: the tail segment has no node, so two outputs share the last
    node; the second was left unwritten (garbage residual, a motion 5x off). Found by make fuzz."""
    weights = [1.0, 1.0] + ([0.0] if lag else [])
    nudged = mr.reach([0.0], [1.0], np.exp(1e-12), sigma=1.0, weights=weights, settle=0.0, rate=20.0, lag=lag)
    exact = mr.reach([0.0], [1.0], 1.0, sigma=1.0, weights=weights, settle=0.0, rate=20.0, lag=lag)
    np.testing.assert_allclose(nudged.q[:-1], exact.q[:-1], rtol=0, atol=1e-9)


def test_a_batch_shares_the_tails_of_equal_joints_and_keeps_the_others_apart():
    """steady_tails computes one tail per distinct (sigma, P0, C0, lag): a batch that repeats some settings and
    mixes others gives every motion bit for bit as planned on its own, and as many tails as distinct joints."""
    rng = np.random.default_rng(7)
    sigma = np.array([[0.02, 0.03, 0.04]] * 3 + [[0.02, 0.025, 0.04], [0.035, 0.03, 0.045]])  # rows 0-2 equal
    start, goal = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    p0 = sigma**2 / 0.1
    index, mats, _ = steady.steady_tails(sigma, p0, 0 * sigma, 0 * sigma, 5.0, 200.0)
    distinct = {tuple(row) for row in np.stack([sigma, p0], -1)[index >= 0].tolist()}
    assert mats.shape[0] == len(distinct) and (index >= 0).sum() > len(distinct)  # shared, yet all there
    batch = mr.reach(start, goal, 5.0, sigma=sigma, weights=[1.0] * 3 + [0.1] * 3, rate=200.0)
    for b in range(5):
        mvreach.core.sampling._RECENT_PROFILES.clear()
        alone = mr.reach(start[b], goal[b], 5.0, sigma=sigma[b], weights=[1.0] * 3 + [0.1] * 3, rate=200.0)
        np.testing.assert_array_equal(batch.q[b], alone.q)
        np.testing.assert_array_equal(batch.qddd[b], alone.qddd)


def test_the_tails_propagators_wake_no_blas_threads(monkeypatch):
    """scipy's expm of the tails runs with one BLAS thread: with more, OpenBLAS's woken workers busy-wait after it
    and take CPU time from the planner on a loaded machine (threads.one_blas_thread)."""
    seen, expm = [], steady.scipy.linalg.expm

    def recording_expm(a):
        seen.append([lib["num_threads"] for lib in ThreadpoolController().info() if lib["user_api"] == "blas"])
        return expm(a)

    monkeypatch.setattr(steady.scipy.linalg, "expm", recording_expm)
    with ThreadpoolController().limit(limits=2, user_api="blas"):
        sigma = np.array([[0.01, 0.012], [0.01, 0.014]])
        index, _, _ = steady.steady_tails(sigma, sigma**2 / 0.1, 0 * sigma, 0 * sigma, 2.0, 100.0)
    assert (index >= 0).sum() == 4 and len(seen) == 6  # 3 distinct tails, 2 propagators each
    assert all(counts and set(counts) == {1} for counts in seen)


def test_the_quick_test_for_tails_is_the_full_ones():
    """steady_tails' compiled test of which joints look for a tail marks them as a numpy test of every joint does,
    also at t_f / sigma = its threshold (PAPER_TAIL_MIN_TAU, TAIL_MIN_TAU with a lag) exactly and one ulp either
    side, with and without a lag."""
    rng = np.random.default_rng(21)
    decided = set()
    for _ in range(2000):
        sigma = rng.uniform(0.01, 1.0, (int(rng.integers(1, 4)), 3))
        p0 = 10.0 ** rng.uniform(-4.0, 4.0, sigma.shape)
        lag = np.where(rng.random((sigma.shape[0], 1)) < 0.5, 0.0, sigma * 10.0 ** rng.uniform(-3.0, 3.0, sigma.shape))
        threshold = np.where(lag > 0.0, steady.TAIL_MIN_TAU, steady.PAPER_TAIL_MIN_TAU)
        edge = float(threshold[0, 0] * sigma[0, 0])
        duration = float(rng.choice([rng.uniform(0.1, 120.0), edge, np.nextafter(edge, 0.0), np.nextafter(edge, 1e9)]))
        span = duration / sigma
        wanted = (span > threshold) | (span / steady.integration_steps(sigma, p0, lag) > steady.MAX_STEPS)
        marked = np.empty(sigma.shape, dtype=np.bool_)
        assert steady.tails_wanted(sigma, p0, lag, duration, marked) == bool(wanted.any())
        np.testing.assert_array_equal(marked, wanted)
        decided.add(bool(wanted.any()))
    assert decided == {False, True}


def test_no_paper_joint_is_steady_before_its_tail_threshold():
    """PAPER_TAIL_MIN_TAU skips the search for a tail where none can be found: the paper's gains are steady (the
    search's own test, universal.steady_point, at the step the search takes) later than tau = PAPER_TAIL_MIN_TAU - 1
    for every P0 from 1e-14 to MAX_P0 (a tail needs tau_s + 1 < t_f / sigma). 2,000 P0 a factor 1.02 apart:
    tau_s jumps by up to about 5 between neighbours where the approach to the fixed point oscillates, and its
    smallest value, about 109.6, keeps a margin of about 5 above the threshold."""
    steady_taus = []
    for p0 in np.geomspace(1e-14, MAX_P0, 2000):
        states = np.empty(2)
        steady_taus.append(steady_point(False, float(p0), 0.0, 0.0, float(tau_step(p0)), 10**8, states))
        assert abs(states[0] - 0.5) < 1e-9 and abs(states[1] - 0.0625) < 1e-9  # the fixed point: it settled
    assert min(steady_taus) > steady.PAPER_TAIL_MIN_TAU + 3.0, min(steady_taus)


def test_no_joint_looks_for_a_tail_up_to_the_tail_free_duration():
    """steady.tail_free_duration against the rule it solves (steady.tails_wanted): no joint looks for a tail at
    that duration, and one does just past it (a relative 1e-8 on, beyond its margin of 1e-9), with the joint
    that sets it found by either of the rule's tests: t_f / sigma above its threshold, or more than MAX_STEPS
    steps (a stiff P0 of 1e14, whose step is about 1e-7)."""
    rng = np.random.default_rng(11)
    for stiff in (False, True):
        for _ in range(200):
            sigma = rng.uniform(0.01, 0.5, (2, 4))
            p0 = np.exp(rng.uniform(np.log(1e-4), np.log(4.0), (2, 4)))
            lag = np.where(rng.uniform(size=(2, 4)) < 0.5, 0.0, rng.uniform(0.01, 0.5, (2, 4)))
            if stiff:
                p0[1, 2], lag[1, 2] = 1e14, 0.0
            duration = steady.tail_free_duration(sigma, p0, lag)
            wanted = np.empty(sigma.shape, dtype=np.bool_)
            assert not steady.tails_wanted(sigma, p0, lag, duration, wanted)
            assert steady.tails_wanted(sigma, p0, lag, duration * (1.0 + 1e-8), wanted)
            if stiff:  # the steps' test sets it, far below TAIL_MIN_TAU x sigma
                assert wanted[1, 2] and duration < 1e-3 * steady.TAIL_MIN_TAU * sigma[1, 2]


def test_a_new_paper_setting_is_known_tail_free_exactly_where_no_joint_looks_for_a_tail(monkeypatch):
    """The shortcut of a single motion's new settings (sampling._known_tail_free: no lag and steady.paper_tail_free,
    t_f / sigma at most PAPER_TAIL_MIN_TAU) says "no tail" only where steady.tails_wanted marks no joint, at t_f /
    sigma at the threshold exactly and one ulp either side, at any accepted P0 (up to MAX_P0, whose step is the
    smallest); it leaves settings with a lag to the search, and reads the threshold at each call."""
    sampling = mvreach.core.sampling
    rng = np.random.default_rng(5)
    decided = set()
    for _ in range(600):
        sigma = rng.uniform(0.01, 1.0, (1, 3))
        p0 = np.where(rng.random((1, 3)) < 0.2, MAX_P0 * (1.0 - 1e-9), 10.0 ** rng.uniform(-4.0, 4.0, (1, 3)))
        lag = np.where(rng.random() < 0.2, sigma * 0.5, 0.0 * sigma)
        edge = float(steady.PAPER_TAIL_MIN_TAU * sigma.min())
        duration = float(rng.choice([rng.uniform(0.1, 120.0), edge, np.nextafter(edge, 0.0), np.nextafter(edge, 1e9)]))
        weights = np.concatenate([p0 / sigma**2, np.ones((1, 3))], axis=1)
        joints = sampling._single_joints(sampling._settings_key(sigma, weights, lag), sigma, weights, lag)
        assert joints.tail_free is None  # new settings: no record, the shortcut decides
        known = sampling._known_tail_free(joints, sigma, duration)
        wanted = steady.tails_wanted(sigma, joints.p0, lag, duration, np.empty(sigma.shape, dtype=np.bool_))
        assert not (known and wanted)
        assert known == (not wanted) or lag.any()
        decided.add(known)
    assert decided == {False, True}
    joints = sampling._single_joints(b"patched", np.full((1, 2), 0.1), np.ones((1, 4)), np.zeros((1, 2)))
    assert sampling._known_tail_free(joints, np.full((1, 2), 0.1), 1.0)
    monkeypatch.setattr(steady, "PAPER_TAIL_MIN_TAU", 5.0)
    assert not sampling._known_tail_free(joints, np.full((1, 2), 0.1), 1.0)


def test_substeps_per_sample_is_its_rule():
    """The compiled count of Runge-Kutta steps per sample interval against the rule written in numpy: the sample
    period over the accurate step, ceil(1 / rate / (sigma step) - 1e-9), at least 1, 1 for a joint with a tail;
    more than MAX_STEPS is a ValueError naming rate, also where the count exceeds every integer."""
    rng = np.random.default_rng(8)
    refused = 0
    for _ in range(3000):
        shape = (int(rng.integers(1, 4)), int(rng.integers(1, 8)))
        sigma, p0 = 10.0 ** rng.uniform(-3.0, 0.0, shape), 10.0 ** rng.uniform(-4.0, 4.0, shape)
        lag = np.where(rng.random(shape) < 0.5, 0.0, 10.0 ** rng.uniform(-3.0, -1.0, shape))
        tails = np.where(rng.random(shape) < 0.3, 0, -1)
        rate = 10.0 ** rng.uniform(-3.0, 4.0) if _ % 100 else 1e-300  # counts beyond any integer too
        for given_lag, given_tails in ((None, None), (lag, None), (lag, tails)):
            step = steady.integration_steps(sigma, p0, np.zeros(shape) if given_lag is None else given_lag)
            counts = np.ceil((1.0 / rate) / (sigma * step) - 1e-9)
            counts = counts if given_tails is None else np.where(given_tails >= 0, 1.0, counts)
            if counts.max() > steady.MAX_STEPS:
                refused += 1
                with pytest.raises(ValueError, match=r"^rate = .* Hz is too low"):
                    mvreach.core.sampling.substeps_per_sample(sigma, p0, rate, given_lag, given_tails)
                continue
            found = mvreach.core.sampling.substeps_per_sample(sigma, p0, rate, given_lag, given_tails)
            assert found.dtype == np.int64
            np.testing.assert_array_equal(found, np.maximum(counts, 1.0))
    assert 0 < refused < 9000
