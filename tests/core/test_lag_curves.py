"""The lag law's motion from its universal curve (mvreach.core.lag_curves): against the direct integration of the
Riccati states and the closed loop over the motion's own nodes, kept curves against curves built on the spot (bit
for bit), and the buffers' bookkeeping."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import mvreach as mr
from mvreach._recent import Recent
from mvreach.core import lag_curves
from mvreach.core.profile import lag_tau_step
from mvreach.core.sampling import _movement_nodes

NONE = (np.empty((0, lag_curves.GAIN_COLUMNS)), np.empty((0, 3, 3)), np.full((1, 2), -1, dtype=np.int64))
#: (sigma, P0, C0, lag [s], t_f [s]): the human preset's three groups, a stiff P0, C0 > 0, a long lag
CASES = [
    (0.1336, 0.0416, 0.0794, 0.168, 0.976),
    (0.2819, 0.1852, 0.0040, 0.168, 0.976),
    (0.5094, 0.6048, 0.0004, 0.168, 0.976),
    (0.2, 0.4, 0.0, 0.05, 0.8),
    (0.05, 40.0, 0.0, 0.01, 0.31),
    (0.2, 0.4, 2.5, 0.05, 1.3),
    (0.3, 0.1, 0.0, 0.6, 2.0),
]


def _times(duration: float, rate: float) -> np.ndarray:
    """The sample times up to t_f and t_f itself, as sampling._unit_profiles lays out its columns."""
    count = int(np.floor(duration * rate + 1e-9)) + 1
    times = np.arange(count) / rate
    if duration - times[-1] > 1e-12 * max(1.0, duration):
        times = np.append(times, duration)
    times[-1] = duration
    return times


def _profile(sigma: float, p0: float, c0: float, lag: float, times: np.ndarray, curves=NONE) -> np.ndarray:
    out = np.empty((4, times.shape[0]))
    assert lag_curves.lag_unit_profile(sigma, p0, c0, lag, 0.0, (1.0, 0.0, 0.0), times, out, 0, curves, 0)
    return out


def _kept(sigma: float, p0: float, c0: float, lag: float, duration: float):
    """The curve as kept for a single motion."""
    keys = (np.array([p0]), np.array([c0]), np.array([lag / sigma]), np.array([duration / sigma]))
    curves = lag_curves.CURVES.offsets(*keys)
    assert curves[2][0, 0] >= 0
    return curves


@pytest.mark.parametrize("case", CASES)
def test_the_profile_is_the_direct_integration_over_the_motion_nodes(case):
    """Against the direct RK4 integration of (L10) and (L14) on nodes 4x finer than the curve's step (profile.
    unit_motion_lag): both are fourth order, so they agree to the coarser one's error, h^4 of the curve's step
    (about 1e-10 of the amplitude in position, and per derivative the fast rate 1 + sigma / lag more)."""
    from mvreach.core.profile import unit_motion_lag

    sigma, p0, c0, lag, duration = case
    times = _times(duration, 1000.0)
    new = _profile(sigma, p0, c0, lag, times)
    h = float(lag_tau_step(p0, lag / sigma)) * sigma
    node_t, outputs, _ = _movement_nodes(0.0, 0, min(h / 4.0, 1e-3), 1e-3, duration, 1)
    direct = np.empty((4, outputs.shape[0]))
    buf = np.empty((node_t.shape[0], 6))
    unit_motion_lag(node_t, sigma, p0, c0, sigma / lag, np.array([1.0, 0.0, 0.0]), buf, direct, outputs, 0)
    rate = (1.0 + sigma / lag) / sigma  # the fast closed-loop rate [1/s]
    for c in range(4):
        np.testing.assert_allclose(new[c], direct[c], rtol=0.0, atol=2e-9 * rate**c)


@pytest.mark.parametrize("case", [case[:4] for case in CASES[:4]] + [CASES[5][:4]])
@pytest.mark.parametrize("tau_f", [0.3, 0.5, 1.0])
def test_a_motion_that_barely_moves_is_accurate_relative_to_its_travel(case, tau_f):
    """Landing scales a unit profile by 1 / its travel 1 - kappa, down to 1e-6 (sampling._MIN_TRAVEL_FRACTION), so
    its errors too: a short lag motion (t_f / sigma 0.3 to 1, travels from 3e-6 to 0.07) must hold its travelled
    fraction d = 1 - e to 1e-7 of the travel (a landed motion of up to 10 rad within 1e-6 rad). Against a DOP853
    solve of d itself (tests/references/lag.py); what is left is e's rounding near 1, about 3e-14 (a four times
    coarser curve step, LAG_STEP_FACTOR 8, gives 7e-6 of the travel)."""
    from references.lag import travelled_fraction

    sigma, p0, c0, lag = case
    times = _times(tau_f * sigma, 1000.0)
    reference = travelled_fraction(sigma, p0, c0, lag, tau_f * sigma, times)
    travel = reference[-1]
    assert 1e-6 <= travel < 0.1  # landed (not refused), and short
    moved = 1.0 - _profile(sigma, p0, c0, lag, times)[0]
    np.testing.assert_allclose(moved, reference, rtol=0.0, atol=1e-7 * travel)


def test_the_profile_against_a_tight_solve_ivp_of_the_closed_loop():
    """An independent reference: the raw Riccati (L6) and the closed loop (L2) with u = -K x integrated together
    backward then forward by DOP853 at rtol 1e-12, for a case where (L6) is well conditioned (lag / sigma 0.25)."""
    sigma, p0, c0, lag, duration = 0.2, 0.4, 0.0, 0.05, 0.8
    a, b = 1.0, sigma**2 / p0
    big_a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / lag]])
    big_b = np.array([0.0, 0.0, 1.0 / lag])

    def riccati(t_rev, flat):
        p = flat.reshape(3, 3)
        pb = p @ big_b
        return (big_a.T @ p + p @ big_a - np.outer(pb, pb) / (sigma * big_b @ pb)).ravel()

    terminal = np.array([[a, 0.0, 0.0], [0.0, b, b * lag], [0.0, b * lag, b * lag**2]])
    backward = solve_ivp(riccati, (0.0, duration), terminal.ravel(), method="DOP853", rtol=1e-12, atol=1e-14,
                         dense_output=True)  # fmt: skip

    def loop(t, x):
        p = backward.sol(duration - t).reshape(3, 3)
        pb = p @ big_b
        u = -(pb @ x) / (sigma * big_b @ pb)
        return big_a @ x + big_b * u

    times = _times(duration, 1000.0)
    forward = solve_ivp(loop, (0.0, duration), [1.0, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14, t_eval=times)
    new = _profile(sigma, p0, c0, lag, times)
    np.testing.assert_allclose(new[0], forward.y[0], rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(new[1], forward.y[1], rtol=0.0, atol=1e-8)
    np.testing.assert_allclose(new[2], forward.y[2], rtol=0.0, atol=1e-7)


@pytest.mark.parametrize("case", CASES)
def test_a_kept_curve_gives_the_bits_of_one_built_on_the_spot(case):
    sigma, p0, c0, lag, duration = case
    times = _times(duration, 1000.0)
    np.testing.assert_array_equal(_profile(sigma, p0, c0, lag, times, _kept(sigma, p0, c0, lag, duration)),
                                  _profile(sigma, p0, c0, lag, times))  # fmt: skip


def test_the_motion_does_not_depend_on_the_rate_at_t_f_nor_on_what_was_planned_before(monkeypatch):
    """The curve's grid is fixed in tau, so the state at t_f is the same bits at any rate; and with buffers so
    small that they start afresh within one motion (every curve then built in the kernel) the motion is the
    same bits as with room to keep them."""
    start, goal = [0.0, 0.4, -0.2], [0.6, -0.3, 0.5]
    settings = {"sigma": [0.2, 0.13, 0.3], "lag": [0.05, 0.05, 0.1], "settle": 0.0}
    ends = [mr.reach(start, goal, 0.9, rate=rate, **settings) for rate in (100.0, 1000.0, 7919.0)]
    for motion in ends[1:]:
        np.testing.assert_array_equal(motion.qdd[-1], ends[0].qdd[-1])
        np.testing.assert_array_equal(motion.target, ends[0].target)
    roomy = mr.reach(start, goal, 1.1, **settings)
    monkeypatch.setattr(lag_curves, "CURVES", lag_curves.KeptCurves())
    monkeypatch.setattr(lag_curves.KeptCurves, "MAX_ROWS", 4000)  # one curve fits, not all three
    import mvreach.core.sampling as sampling

    monkeypatch.setattr(sampling, "CURVES", lag_curves.CURVES)
    monkeypatch.setattr(sampling, "_RECENT_PROFILES", Recent(64))
    tight = mr.reach(start, goal, 1.1, **settings)
    assert 0 < lag_curves.CURVES._used <= 4000
    np.testing.assert_array_equal(tight.q, roomy.q)
    np.testing.assert_array_equal(tight.qddd, roomy.qddd)


def test_kept_curves_are_read_further_when_a_longer_motion_needs_it():
    curves = lag_curves.KeptCurves()
    p0, c0, ratio = np.array([0.3]), np.array([0.0]), np.array([0.4])
    _, _, first = curves.offsets(p0, c0, ratio, np.array([2.0]))
    assert first[0, 0] == 0 and first[0, 1] >= 256
    _, _, again = curves.offsets(p0, c0, ratio, np.array([1.5]))
    np.testing.assert_array_equal(again, first)  # served by the curve already kept
    gains, mats, longer = curves.offsets(p0, c0, ratio, np.array([40.0]))
    assert longer[0, 1] > first[0, 1] and gains.shape[0] >= longer[0].sum() and mats.shape[0] == gains.shape[0]
    _, _, none = curves.offsets(p0, c0, np.array([0.0]), np.array([2.0]))
    assert (none == -1).all()  # no lag: no curve


def test_remembered_offsets_are_dropped_when_the_buffers_start_afresh(monkeypatch):
    """offsets() remembers a motion's joints' offsets; new buffers (too little room left) must not be read at the
    old offsets: the same joints again get their curve's rows, the same bits as when first built."""
    monkeypatch.setattr(lag_curves.KeptCurves, "MAX_ROWS", 3000)
    curves = lag_curves.KeptCurves()
    first, second = (
        (np.array([0.3]), np.array([0.0]), np.array([0.4])),
        (np.array([0.2]), np.array([0.0]), np.array([0.7])),
    )
    gains, _, at = curves.offsets(*first, np.array([10.0]))
    rows = gains[at[0, 0] : at[0, 0] + at[0, 1]].copy()
    _, _, served = curves.offsets(*first, np.array([9.0]))
    np.testing.assert_array_equal(served, at)  # remembered
    old_buffers = curves.gains
    curves.offsets(*second, np.array([12.0]))  # more rows than the room left: new buffers
    assert curves.gains is not old_buffers
    gains, _, again = curves.offsets(*first, np.array([10.0]))
    assert gains is curves.gains
    np.testing.assert_array_equal(gains[again[0, 0] : again[0, 0] + again[0, 1]], rows)


@pytest.mark.parametrize("settle", [0.0, None])
def test_a_controllers_target_walks_the_curves_to_t_f_only_and_is_the_motions_to_the_bit(monkeypatch, settle):
    """ReachProblem.law_settings of a lagged motion: the residuals from each joint's state at t_f alone
    (sampling._lag_residuals, no profile written), the same bits as the sampled motion's target."""
    import mvreach.core.sampling as sampling

    monkeypatch.setattr(sampling, "_RECENT_PROFILES", Recent(64))
    calls = []
    residuals = sampling._lag_residuals
    monkeypatch.setattr(sampling, "_lag_residuals", lambda *a: calls.append(1) or residuals(*a))
    arm = mr.HumanArm()
    low, high = arm.limits[:, 0], arm.limits[:, 1]
    rng = np.random.default_rng(4)
    for start, goal in low + (high - low) * rng.uniform(0.3, 0.7, (3, 2, 7)):
        problem = mr.ReachProblem.resolve(start, goal, preset="human", arm=arm, settle=settle)
        settings = problem.law_settings()
        np.testing.assert_array_equal(settings.target, problem.sample().target)
    assert len(calls) == 3


def _walk_rule(n: int, h: float, tau_start: float, taus: list[float]) -> list[tuple[int, float, float]]:
    """(interval, width, fraction) of each sample by the rule of a walk down the nodes n ... 0 (Python floats): a
    sample belongs to the first interval (i, i + 1) whose later node i h it does not precede, the last to 0."""
    found, o = [], 0
    for i in range(n, -1, -1):
        tau_early = tau_start if i == n else (i + 1) * h
        width = tau_early - i * h
        while o < len(taus) and (taus[o] >= i * h or i == 0):
            last = o == len(taus) - 1
            fraction = 1.0 if width <= 0.0 or i == 0 and last else min(1.0, max(0.0, (tau_early - taus[o]) / width))
            found.append((i, width, fraction))
            o += 1
    return found


@pytest.mark.parametrize("h", [0.00849884, 0.0037, 0.1, 1.0 / 3.0])
def test_each_sample_lies_in_the_interval_of_the_walk_down_the_nodes(h):
    """lag_curves._locate (vectorized, in floats) against the walk's own rule, with samples exactly on nodes, one
    rounding either side of them, and tau_start itself on a node; the fractions to rounding (the reference divides
    by the width, the kernel multiplies by its inverse)."""
    rng = np.random.default_rng(7)
    for tau_start in (rng.uniform(1.0, 9.0), 40 * h, rng.uniform(1.0, 9.0)):
        n = int(tau_start / h)
        n -= 1 if n * h > tau_start else 0
        nodes = np.arange(n + 1) * h
        taus = np.concatenate([[tau_start], rng.uniform(0.0, tau_start, 400), nodes,
                               np.nextafter(nodes, np.inf), np.nextafter(nodes, -np.inf)])  # fmt: skip
        taus = np.sort(taus[(taus >= 0.0) & (taus <= tau_start)])[::-1]
        taus[-1] = 0.0  # the last sample is t_f: tau = 0
        s = 0.37  # any sigma: the samples' times are tau_f - tau = s t
        t_out = (tau_start - taus) * s
        t_out[0], t_out[-1] = 0.0, tau_start * s
        taus = [0.0 if o == len(t_out) - 1 else tau_start - t * (1.0 / s) for o, t in enumerate(t_out)]
        fraction, width, interval = np.empty(len(taus)), np.empty(len(taus)), np.empty(len(taus), dtype=np.int32)
        lag_curves._locate(n, h, tau_start, tau_start, 1.0 / s, t_out, fraction, width, interval)
        expected = np.array(_walk_rule(n, h, tau_start, taus))
        np.testing.assert_array_equal(interval, expected[:, 0])
        np.testing.assert_array_equal(width, expected[:, 1])
        np.testing.assert_allclose(fraction, expected[:, 2], rtol=0, atol=1e-12)
