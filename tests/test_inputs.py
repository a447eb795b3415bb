"""Bad inputs to solve_gains, FeedbackLaw and reach raise ValueError or TypeError naming the argument."""

from __future__ import annotations

import math

import numpy as np
import pytest

import mvreach as mr

NAN, INF = math.nan, math.inf

# ---- solve_gains(sigma, duration, goal, weights) ----------------------------------------------------------

GOOD_GAINS = {"sigma": [0.2, 0.3], "duration": 0.8, "goal": [0.5, 1.0], "weights": None}

SOLVE_GAINS_CASES = [
    # (id, overrides, error type, argument named)
    ("sigma-nan", {"sigma": [0.2, NAN]}, ValueError, "sigma"),
    ("sigma-inf", {"sigma": INF}, ValueError, "sigma"),
    ("sigma-zero", {"sigma": 0.0}, ValueError, "sigma"),
    ("sigma-negative-one-joint", {"sigma": [0.2, -0.1]}, ValueError, "sigma"),
    ("sigma-2d", {"sigma": [[0.2, 0.3]]}, ValueError, "sigma"),
    ("sigma-too-long", {"sigma": [0.2, 0.3, 0.4], "goal": [0.5, 1.0]}, ValueError, "goal|sigma"),
    ("sigma-string", {"sigma": "auto"}, TypeError, "sigma"),
    ("sigma-none", {"sigma": None}, TypeError, "sigma"),
    ("duration-nan", {"duration": NAN}, ValueError, "duration"),
    ("duration-inf", {"duration": INF}, ValueError, "duration"),
    ("duration-zero", {"duration": 0.0}, ValueError, "duration"),
    ("duration-negative", {"duration": -0.8}, ValueError, "duration"),
    ("duration-string", {"duration": "0.8"}, TypeError, "duration"),
    ("duration-array", {"duration": np.array([0.8])}, TypeError, "duration"),
    ("goal-nan", {"goal": [0.5, NAN]}, ValueError, "goal"),
    ("goal-inf", {"goal": [INF, 1.0]}, ValueError, "goal"),
    ("goal-2d", {"goal": [[0.5, 1.0]]}, ValueError, "goal"),
    ("goal-empty", {"goal": []}, ValueError, "goal"),
    ("goal-wrong-length", {"goal": [0.5, 1.0, 2.0]}, ValueError, "goal"),
    ("goal-velocity-wrong-size", {"goal": [0.5, 1.0, 0.1, 0.2, 0.3]}, ValueError, "goal"),
    ("goal-none", {"goal": None}, TypeError, "goal"),
    ("weights-wrong-length", {"weights": [1.0, 1.0, 0.1]}, ValueError, "weights"),
    ("weights-2d", {"weights": [[1.0, 1.0, 0.1, 0.1]]}, ValueError, "weights"),
    ("weights-zero", {"weights": [1.0, 0.0, 0.1, 0.1]}, ValueError, "weights"),
    ("weights-negative", {"weights": [1.0, 1.0, -0.1, 0.1]}, ValueError, "weights"),
    ("weights-nan", {"weights": [1.0, 1.0, NAN, 0.1]}, ValueError, "weights"),
]


@pytest.mark.parametrize(
    "overrides, error, name", [c[1:] for c in SOLVE_GAINS_CASES], ids=[c[0] for c in SOLVE_GAINS_CASES]
)
def test_solve_gains_rejects(overrides, error, name):
    kwargs = {**GOOD_GAINS, **overrides}
    with pytest.raises(error, match=rf"^({name})\b"):
        mr.solve_gains(**kwargs)


def test_solve_gains_good_input_is_accepted():
    """The baseline of the cases above is valid, so each case fails only because of its override."""
    gains = mr.solve_gains(**GOOD_GAINS)
    assert gains.k.shape[1:] == (2, 5)


# ---- FeedbackLaw(gains)(t, q, qd) ----------------------------------------------------------------------


def test_feedback_law_rejects_non_gains():
    with pytest.raises(TypeError, match=r"^gains\b"):
        mr.FeedbackLaw({"t": [0.0, 1.0]})


@pytest.fixture(scope="module")
def law():
    return mr.FeedbackLaw(mr.solve_gains([0.2, 0.3], 0.8, goal=[0.5, 1.0]))


LAW_CASES = [
    ("t-nan", (NAN, [0.0, 0.0], [0.0, 0.0]), ValueError, "t"),
    ("t-inf", (INF, [0.0, 0.0], [0.0, 0.0]), ValueError, "t"),
    ("t-negative", (-0.1, [0.0, 0.0], [0.0, 0.0]), ValueError, "t"),
    ("t-after-tf", (0.9, [0.0, 0.0], [0.0, 0.0]), ValueError, "t"),
    ("t-array", (np.array([0.1, 0.2]), [0.0, 0.0], [0.0, 0.0]), TypeError, "t"),
    ("t-string", ("0.1", [0.0, 0.0], [0.0, 0.0]), TypeError, "t"),
    ("q-nan", (0.1, [NAN, 0.0], [0.0, 0.0]), ValueError, "q"),
    ("q-inf", (0.1, [0.0, -INF], [0.0, 0.0]), ValueError, "q"),
    ("q-wrong-joints", (0.1, [0.0, 0.0, 0.0], [0.0, 0.0]), ValueError, "q"),
    ("q-3d", (0.1, np.zeros((1, 2, 2)), [0.0, 0.0]), ValueError, "q"),
    ("q-none", (0.1, None, [0.0, 0.0]), TypeError, "q"),
    ("qd-nan", (0.1, [0.0, 0.0], [0.0, NAN]), ValueError, "qd"),
    ("qd-wrong-joints", (0.1, [0.0, 0.0], [0.0]), ValueError, "qd"),
    ("qd-batch-mismatch", (0.1, np.zeros((3, 2)), np.zeros((4, 2))), ValueError, "q and qd"),
    ("qd-single-vs-batch", (0.1, np.zeros((3, 2)), np.zeros(2)), ValueError, "q and qd"),
]


@pytest.mark.parametrize("args, error, name", [c[1:] for c in LAW_CASES], ids=[c[0] for c in LAW_CASES])
def test_feedback_law_rejects(law, args, error, name):
    with pytest.raises(error, match=rf"^({name})\b"):
        law(*args)


def test_feedback_law_accepts_the_ends_of_the_interval(law):
    assert law(0.0, [0.0, 0.0], [0.0, 0.0]).shape == (2,)
    assert law(0.8, np.zeros((3, 2)), np.zeros((3, 2))).shape == (3, 2)


# ---- reach(start, goal, duration, sigma, weights, arm, settle, rate, aim) ------------------------------

GOOD_REACH = {"start": [0.0, 1.0], "goal": [0.5, 1.4], "duration": 0.8, "sigma": 0.2}

REACH_CASES = [
    ("start-nan", {"start": [NAN, 1.0]}, ValueError, "start"),
    ("start-inf", {"start": [0.0, INF]}, ValueError, "start"),
    ("start-3d", {"start": np.zeros((1, 1, 2))}, ValueError, "start"),
    ("start-empty", {"start": []}, ValueError, "start"),
    ("start-string", {"start": "0 1"}, TypeError, "start"),
    ("goal-nan", {"goal": [0.5, NAN]}, ValueError, "goal"),
    ("goal-wrong-joints", {"goal": [0.5, 1.4, 0.0]}, ValueError, "goal"),
    ("goal-none", {"goal": None}, TypeError, "goal"),
    ("start-goal-batch-mismatch", {"start": np.zeros((2, 2)), "goal": np.ones((3, 2))}, ValueError, "start and goal"),
    ("duration-zero", {"duration": 0.0}, ValueError, "duration"),
    ("duration-negative", {"duration": -1.0}, ValueError, "duration"),
    ("duration-nan", {"duration": NAN}, ValueError, "duration"),
    ("duration-inf", {"duration": INF}, ValueError, "duration"),
    ("sigma-zero", {"sigma": 0.0}, ValueError, "sigma"),
    ("sigma-negative", {"sigma": [0.2, -0.2]}, ValueError, "sigma"),
    ("sigma-nan", {"sigma": NAN}, ValueError, "sigma"),
    ("sigma-wrong-length", {"sigma": [0.2, 0.2, 0.2]}, ValueError, "sigma"),
    ("sigma-unknown-string", {"sigma": "fast"}, ValueError, "sigma"),
    ("sigma-auto-without-arm", {"sigma": "auto"}, ValueError, "sigma"),
    ("rate-zero", {"rate": 0.0}, ValueError, "rate"),
    ("rate-negative", {"rate": -100.0}, ValueError, "rate"),
    ("rate-nan", {"rate": NAN}, ValueError, "rate"),
    ("rate-inf", {"rate": INF}, ValueError, "rate"),
    ("rate-string", {"rate": "1000"}, TypeError, "rate"),
    ("settle-negative", {"settle": -0.1}, ValueError, "settle"),
    ("settle-nan", {"settle": NAN}, ValueError, "settle"),
    ("aim-unknown", {"aim": "target"}, ValueError, "aim"),
    ("aim-none", {"aim": None}, ValueError, "aim"),
    ("weights-wrong-length", {"weights": [1.0, 1.0, 0.1]}, ValueError, "weights"),
    ("weights-negative", {"weights": [1.0, -1.0, 0.1, 0.1]}, ValueError, "weights"),
    ("weights-inf", {"weights": [1.0, 1.0, INF, 0.1]}, ValueError, "weights"),
]


@pytest.mark.parametrize("overrides, error, name", [c[1:] for c in REACH_CASES], ids=[c[0] for c in REACH_CASES])
def test_reach_rejects(overrides, error, name):
    kwargs = {**GOOD_REACH, **overrides}
    with pytest.raises(error, match=rf"^({name})\b"):
        mr.reach(**kwargs)


def test_reach_good_input_is_accepted():
    motion = mr.reach(**GOOD_REACH)
    assert motion.q.shape == (motion.t.shape[0], 2)


def test_a_positive_per_joint_array_of_a_batch_is_checked_as_any_other():
    """positive_per_joint's path for a float64 array of exactly the asked shape ((n,), or (B, n) with a batch:
    sigma="auto"'s) gives what the general path gives and refuses what it refuses, naming the argument."""
    from mvreach._checks import per_joint, positive_per_joint

    rng = np.random.default_rng(4)
    for shape, batch in (((3,), None), ((1, 3), 1), ((4, 3), 4)):
        value = rng.uniform(0.01, 1.0, shape)
        np.testing.assert_array_equal(positive_per_joint("sigma", value, 3, batch), per_joint("sigma", value, 3, batch))
        for bad in (0.0, -1e-300, NAN, INF, -INF):
            broken = value.copy()
            broken.flat[-1] = bad
            with pytest.raises(ValueError, match=r"^sigma"):
                positive_per_joint("sigma", broken, 3, batch)
    tall = rng.uniform(0.01, 1.0, (30, 3))  # beyond the floats' path: numpy's checks
    tall[29, 2] = -0.5
    with pytest.raises(ValueError, match=r"^sigma must be > 0"):
        positive_per_joint("sigma", tall, 3, 30)
