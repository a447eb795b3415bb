"""Property tests of reach() with hypothesis: the invariants every motion keeps, over wide random inputs.

The CI run draws :func:`references.fuzz.budget` examples per invariant (500); ``make fuzz`` draws 5,000. Inputs that
reach() refuses for a documented reason (a motion too short to land, beyond the integration step budget) are
skipped and counted; any other exception fails.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from references.fuzz import budget
from scipy.integrate import solve_ivp

import mvreach as mr
from mvreach.planning.limits import MIN_SCALE

EXAMPLES = settings(max_examples=budget(ci=500, full=5000))
#: Refusals that are part of the contract (see README "Failure modes").
REFUSALS = ("too short", "Runge-Kutta steps (more than", "lose positive definiteness")


def _positive(low: float, high: float) -> st.SearchStrategy[float]:
    """Log-uniform-ish floats in [low, high], endpoints included."""
    return st.floats(np.log(low), np.log(high)).map(np.exp)


@st.composite
def problems(draw: st.DrawFn, n: int | None = None, lagged: bool | None = None) -> dict:
    n = draw(st.integers(1, 7)) if n is None else n
    joints = st.lists(st.floats(-3.0, 3.0), min_size=n, max_size=n)
    sigma = np.array(draw(st.lists(_positive(0.01, 2.0), min_size=n, max_size=n)))
    lagged = draw(st.booleans()) if lagged is None else lagged
    # lag / sigma up to 3: beyond 4 the raw (L6) that direct_motion integrates has the saddle mvreach projects
    # away (docs/lag_law.md, section 5), so the reference, not mvreach, would lose accuracy (tests/core/test_lag_long
    # covers long lags against a square-root reference)
    ratio = draw(_positive(0.02, 3.0)) if lagged else 0.0
    velocity_weight = draw(_positive(1e-3, 1e3))
    weights = [1.0] * n + [velocity_weight] * n + ([draw(st.sampled_from([0.0, 1e-3, 1.0]))] * n if lagged else [])
    return {
        "start": np.array(draw(joints)),
        "goal": np.array(draw(joints)),
        "duration": draw(_positive(0.05, 5.0)),
        "sigma": sigma,
        "lag": ratio * sigma,
        "weights": weights,
        "settle": draw(st.one_of(st.just(0.0), _positive(0.01, 1.0))),
        "rate": draw(st.sampled_from([20.0, 100.0, 333.0, 1000.0])),
    }


def _reach(**kwargs) -> mr.Motion:
    try:
        return mr.reach(**kwargs)
    except ValueError as error:
        if not any(reason in str(error) for reason in REFUSALS):
            raise
        assume(False)
        raise  # unreachable: assume(False) ends the example


def _scale(problem: dict) -> float:
    return max(1.0, float(np.abs(problem["goal"]).max()), float(np.abs(problem["start"]).max()))


@pytest.mark.fuzz
@EXAMPLES
@given(problems())
def test_every_motion_starts_at_rest_lands_and_stays_finite(problem):
    motion = _reach(**problem)
    for name in ("q", "qd", "qdd", "qddd"):
        assert np.isfinite(getattr(motion, name)).all(), name
    np.testing.assert_array_equal(motion.q[0], problem["start"])
    np.testing.assert_array_equal(motion.qd[0], 0.0)
    assert np.abs(motion.q[-1] - problem["goal"]).max() <= 1e-9 * _scale(problem)
    if problem["settle"] > 0.0:  # without a settling phase the law ends at t_f still moving (the paper's law)
        np.testing.assert_array_equal(motion.qd[-1], 0.0)
    if problem["lag"].any():
        np.testing.assert_array_equal(motion.qdd[0], 0.0)
    assert motion.t[-1] == problem["duration"] + problem["settle"]
    assert np.all(np.diff(motion.t) > 0.0)


@pytest.mark.fuzz
@EXAMPLES
@given(problems())
def test_every_joint_moves_monotonically_toward_its_goal(problem):
    """No overshoot and no reversal: (q - start) / (goal - start) never decreases, within rounding."""
    motion = _reach(**problem)
    travel = problem["goal"] - problem["start"]
    steps = np.diff(motion.q, axis=0) * np.sign(travel)
    assert steps.min() >= -1e-9 * _scale(problem)


@pytest.mark.fuzz
@EXAMPLES
@given(problems(), st.floats(-2.0, 2.0).filter(lambda c: abs(c) > 1e-3))
def test_motions_are_deterministic_and_linear_in_the_amplitude(problem, factor):
    """The same call gives the same arrays, bit for bit, and every joint is goal + amplitude x one unit
    profile: scaling start - goal by c scales q - goal, qd, qdd and qddd by c."""
    motion = _reach(**problem)
    again = mr.reach(**problem)
    for name in ("q", "qd", "qdd", "qddd"):
        np.testing.assert_array_equal(getattr(again, name), getattr(motion, name))
    scaled = _reach(**{**problem, "start": problem["goal"] + factor * (problem["start"] - problem["goal"])})
    tolerance = 1e-9 * max(1.0, abs(factor)) * _scale(problem)
    np.testing.assert_allclose(
        scaled.q - problem["goal"], factor * (motion.q - problem["goal"]), rtol=0, atol=tolerance
    )
    for name in ("qd", "qdd", "qddd"):
        reference = getattr(motion, name)
        np.testing.assert_allclose(
            getattr(scaled, name),
            factor * reference,
            rtol=0,
            atol=1e-9 * max(1.0, abs(factor)) * np.abs(reference).max(),
        )


def direct_motion(start, goal, duration, sigma, weights, lag, t):
    """q and qd (N, n) of the noise-free law aimed at the goal, integrated in physical units [s, rad] with
    ``solve_ivp`` (DOP853, rtol 1e-12), never in mvreach's dimensionless form: per joint the matrix Riccati
    equation -dP/dt = A'P + P A - P B B'P / (s B'P B) backward from its terminal cost (the paper's P_f =
    diag(a, b); with a lag, the plant alpha' = (u - alpha) / lag and P_f of docs/lag_law.md eq. L4), then the
    closed loop x' = A x + B u, u = -B'P x / (s B'P B), forward from rest."""
    n = start.shape[0]
    q, qd = np.empty((t.shape[0], n)), np.empty((t.shape[0], n))
    for j in range(n):
        s, a, b = sigma[j], weights[j], weights[n + j]
        if lag[j] > 0.0:
            c, lam = (weights[2 * n + j] if len(weights) == 3 * n else 0.0), lag[j]
            big_a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / lam]])
            big_b = np.array([0.0, 0.0, 1.0 / lam])
            p_f = np.array([[a, 0.0, 0.0], [0.0, b, b * lam], [0.0, b * lam, b * lam**2 + c]])
        else:
            big_a, big_b, p_f = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([0.0, 1.0]), np.diag([a, b])
        m = big_b.shape[0]

        def riccati(_t_rev, y, big_a=big_a, big_b=big_b, s=s, m=m):
            p = y.reshape(m, m)
            pb = p @ big_b
            return (big_a.T @ p + p @ big_a - np.outer(pb, pb) / (s * (big_b @ pb))).ravel()

        backward = solve_ivp(riccati, (0.0, duration), p_f.ravel(), method="DOP853", rtol=1e-12, atol=1e-20,
                             dense_output=True)  # fmt: skip
        assert backward.success, backward.message

        def loop(time, x, big_a=big_a, big_b=big_b, s=s, m=m, gains=backward.sol):
            pb = gains(duration - time).reshape(m, m) @ big_b
            return big_a @ x + big_b * (-(pb @ x) / (s * (pb @ big_b)))

        x0 = np.zeros(m)
        x0[0] = start[j] - goal[j]
        forward = solve_ivp(loop, (0.0, duration), x0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t)
        assert forward.success, forward.message
        q[:, j], qd[:, j] = goal[j] + forward.y[0], forward.y[1]
    return q, qd


#: (sigma (n,), velocity weight over position weight, acceleration weight or None, lag / sigma, t_f [s], c).
UNIVERSAL_CASES = [
    ([0.2, 0.3], 0.1, None, 0.0, 0.8, 2.0),
    ([0.05, 0.4, 0.15], 3.0, None, 0.0, 0.6, 0.5),
    ([0.2, 0.25], 0.1, 0.0, 0.25, 0.8, 4.0),
    ([0.3], 1.0, 0.01, 1.0, 1.2, 0.5),
]


@pytest.mark.parametrize("sigma, ratio, acceleration, lag_ratio, duration, c", UNIVERSAL_CASES)
def test_the_profile_is_universal_in_time_over_sigma(sigma, ratio, acceleration, lag_ratio, duration, c):
    """docs/method.md, "Dimensionless form and the universal profile": with P0 = sigma^2 a / b and lag / sigma
    held, the motion depends on t / sigma only. Scaling sigma, duration and lag by c (velocity weight by c^2,
    acceleration weight by c^4) and the rate by 1 / c gives the same positions at the same samples,
    velocities divided by c. mvreach computes in that dimensionless form, so the two reaches alone would agree
    by construction; here each is checked against :func:`direct_motion` in physical units at its own sigma,
    and the two direct integrations against each other. Tolerance: 1e-8 of the amplitude (the profiles are
    accurate to 1e-9, core/profile.py); c is a power of two, so the scaled sample times are exact."""
    sigma = np.array(sigma)
    n = sigma.shape[0]
    start, goal = np.linspace(-0.4, 0.7, n), np.linspace(0.9, -0.3, n)
    weights = [1.0] * n + [ratio] * n + ([] if acceleration is None else [acceleration] * n)
    slow_weights = [1.0] * n + [ratio * c * c] * n + ([] if acceleration is None else [acceleration * c**4] * n)
    motions, directs = [], []
    for scale, w in ((1.0, weights), (c, slow_weights)):
        problem = {"sigma": scale * sigma, "lag": scale * lag_ratio * sigma, "weights": w}
        motion = mr.reach(start, goal, scale * duration, settle=0.0, rate=200.0 / scale, aim="paper", **problem)
        q, qd = direct_motion(start, goal, scale * duration, problem["sigma"], np.array(w), problem["lag"], motion.t)
        amplitude = np.abs(start - goal).max()
        np.testing.assert_allclose(motion.q, q, rtol=0, atol=1e-8 * amplitude)
        np.testing.assert_allclose(motion.qd, qd, rtol=0, atol=1e-8 * np.abs(qd).max())
        motions.append(motion)
        directs.append((q, qd))
    assert motions[1].t.shape == motions[0].t.shape
    np.testing.assert_array_equal(motions[1].t, c * motions[0].t)
    np.testing.assert_allclose(directs[1][0], directs[0][0], rtol=0, atol=1e-9 * np.abs(start - goal).max())
    np.testing.assert_allclose(c * directs[1][1], directs[0][1], rtol=0, atol=1e-9 * np.abs(directs[0][1]).max())
    np.testing.assert_allclose(motions[1].q, motions[0].q, rtol=0, atol=1e-8 * np.abs(start - goal).max())


@st.composite
def batches(draw: st.DrawFn) -> list[dict]:
    """2-4 problems with one joint count and law (they batch into one call)."""
    n, lagged = draw(st.integers(1, 7)), draw(st.booleans())
    return draw(st.lists(problems(n=n, lagged=lagged), min_size=2, max_size=4))


@pytest.mark.fuzz
@settings(max_examples=budget(ci=500, full=5000))
@given(batches())
def test_a_batch_is_its_motions_one_by_one(same):
    """Motions with the same duration, settle, rate and joint count batch into one call, entry by entry equal
    to the single calls (the batch runs on the thread pool, the single calls do not)."""
    first = same[0]
    weights = [np.array(p["weights"], dtype=float) for p in same]
    singles = [_reach(**{**p, "weights": w, "duration": first["duration"], "settle": first["settle"],
                         "rate": first["rate"]}) for p, w in zip(same, weights, strict=True)]  # fmt: skip
    batch = mr.reach(
        np.array([p["start"] for p in same]), np.array([p["goal"] for p in same]), first["duration"],
        sigma=np.array([p["sigma"] for p in same]), lag=np.array([p["lag"] for p in same]),
        weights=np.array(weights), settle=first["settle"], rate=first["rate"],
    )  # fmt: skip
    for k, single in enumerate(singles):
        np.testing.assert_array_equal(batch.q[k], single.q)
        np.testing.assert_array_equal(batch.qddd[k], single.qddd)


@st.composite
def limited_problems(draw: st.DrawFn) -> dict:
    """A problem of issue 26 under limits, duration left out: 1-7 joints, start in [-1, 1] rad, goal within
    1.5 rad of it, per-joint limits velocity 0.5-3 rad/s, acceleration 2-20 rad/s^2, jerk 20-400 rad/s^3 (each
    kind present or not, one at least; jerk with a lag), sigma 0.05-0.5, a lag up to sigma, the settling time
    by default, 0 or in seconds, a shape duration 0.3-2 s."""
    n = draw(st.integers(1, 7))
    start = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n)))
    goal = start + np.array(draw(st.lists(st.floats(-1.5, 1.5), min_size=n, max_size=n)))
    sigma = draw(_positive(0.05, 0.5))
    lag = draw(st.one_of(st.just(0.0), _positive(0.05, 1.0).map(lambda ratio: ratio * sigma)))
    spans = {"max_velocity": (0.5, 3.0), "max_acceleration": (2.0, 20.0), "max_jerk": (20.0, 400.0)}
    kinds = [kind for kind in spans if (kind != "max_jerk" or lag > 0.0) and draw(st.booleans())]
    kinds = kinds or ["max_velocity"]
    limits = {kind: np.array(draw(st.lists(st.floats(*spans[kind]), min_size=n, max_size=n))) for kind in kinds}
    settle = draw(st.one_of(st.none(), st.just(0.0), _positive(0.05, 0.6)))
    return {
        "start": start, "goal": goal, "sigma": sigma, "lag": lag, "settle": settle,
        "shape_duration": draw(_positive(0.3, 2.0)), "rate": draw(st.sampled_from([1000.0, 10000.0])), **limits,
    }  # fmt: skip


@pytest.mark.fuzz
@settings(max_examples=budget(ci=30, full=500))
@given(limited_problems())
def test_limits_are_met_exactly_by_the_shape_stretched_in_time(problem):
    """duration=None under limits (issue 26): never refused; every limit holds on the samples (1 kHz or 10 kHz)
    to 1e-9; the binding one is used to 1 - 1e-6 (the reference motion at its shape duration sampled at 50 kHz,
    its peaks divided by k, k^2, k^3); and the motion is the reference in stretched time, |q(k t) - q_ref(t)|
    <= 1e-9 rad, against the reference planned by reach() at its shape duration."""
    limits = np.stack([np.broadcast_to(problem.get(kind, np.inf), problem["start"].shape) for kind in
                       ("max_velocity", "max_acceleration", "max_jerk")])  # fmt: skip
    motion = mr.reach(duration=None, **problem)
    k = motion.time_scale
    peaks = np.stack([np.abs(x).max(axis=0) for x in (motion.qd, motion.qdd, motion.qddd)])
    assert np.all(peaks <= limits * (1.0 + 1e-9))
    shape_duration = problem["shape_duration"]
    settle = 0.375 * shape_duration if problem["settle"] is None else problem["settle"]
    assert motion.duration == pytest.approx(k * shape_duration, rel=1e-14)
    assert motion.settle == pytest.approx(k * settle, rel=1e-12)
    law = {"sigma": problem["sigma"], "lag": problem["lag"], "settle": settle}
    fine = mr.reach(problem["start"], problem["goal"], shape_duration, rate=5e4, **law)
    reference_peaks = np.stack([np.abs(x).max(axis=0) for x in (fine.qd, fine.qdd, fine.qddd)])
    used = reference_peaks / k ** np.array([[1.0], [2.0], [3.0]]) / limits
    assert used.max() >= 1.0 - 1e-6 or k == MIN_SCALE
    reference = mr.reach(problem["start"], problem["goal"], shape_duration, rate=1000.0, **law)
    stretched = mr.reach(duration=None, **{**problem, "rate": 1000.0 / k})
    assert stretched.t.shape == reference.t.shape
    assert np.abs(stretched.q - reference.q).max() <= 1e-9
