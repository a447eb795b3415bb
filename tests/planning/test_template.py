"""The template of a problem's arguments but the postures (mvreach.planning.template): a problem resolved from a
template equals the problem resolved afresh, number for number, and a template serves only what it was kept for."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import mvreach as mr
from mvreach.planning import template as templates
from mvreach.planning.preset import load_preset
from mvreach.planning.problem import ReachProblem

HUMAN = mr.HumanArm()
LOW, HIGH = HUMAN.limits[:, 0], HUMAN.limits[:, 1]
POSTURES = LOW + (HIGH - LOW) * np.random.default_rng(3).uniform(0.3, 0.7, (6, 2, 7))
PRESET = load_preset("human")

#: Arguments of resolve other than the postures: a preset's natural duration, a fixed one, sigma="auto", a lag, a
#: Preset object, float32 at another rate, the paper's aim.
CASES = [
    {"preset": "human", "arm": HUMAN},
    {"preset": "human", "arm": HUMAN, "duration": 0.9, "settle": 0.25},
    {"sigma": "auto", "arm": HUMAN, "duration": 1.0},
    {"sigma": "auto", "arm": HUMAN, "duration": 0.9, "lag": 0.03, "settle": 0.2},
    {"preset": "human", "sigma": "auto", "arm": HUMAN, "duration": 0.9},
    {"sigma": 0.2, "lag": 0.05, "duration": 0.8, "arm": HUMAN},
    {"preset": PRESET, "arm": HUMAN, "rate": 250.0, "dtype": "float32"},
    {"sigma": 0.3, "duration": 1.2, "aim": "paper"},
]


def _afresh(start, goal, **arguments) -> ReachProblem:
    """The problem resolved without a template (the memo emptied before and after)."""
    templates.RECENT_TEMPLATES.clear()
    try:
        return ReachProblem.resolve(start, goal, **arguments)
    finally:
        templates.RECENT_TEMPLATES.clear()


@pytest.mark.parametrize("arguments", CASES)
def test_a_problem_from_a_template_is_the_problem_resolved_afresh(arguments):
    """The first call keeps a template, the later ones (new postures) are served from it: each equals its problem
    resolved afresh (``==`` compares every number, the rules, the origins and the arm), and its motion is the
    same to the bit."""
    templates.RECENT_TEMPLATES.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # sigma="auto" warns about joints at rest, both ways alike
        ReachProblem.resolve(*POSTURES[0], **arguments)
        assert len(templates.RECENT_TEMPLATES) == 1
        for start, goal in POSTURES[1:]:
            served = ReachProblem.resolve(start, goal, **arguments)
            fresh = _afresh(start, goal, **arguments)
            assert served == fresh
            assert served.describe() == fresh.describe()
            ReachProblem.resolve(*POSTURES[0], **arguments)  # the template back
            a, b = served.sample(), fresh.sample()
            for name in ("t", "q", "qd", "qdd", "qddd", "target"):
                np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_sigma_auto_from_a_template_checks_its_sigma_against_the_lag():
    """sigma="auto" reads the postures, so a template's lag is checked against each new sigma: a lag of 1.7e-4 s
    is at least MIN_LAG_RATIO x sigma for the sigma of the third postures (at most 0.166), not for the second's
    (up to 0.172); served from the template, the second are refused as afresh, naming lag."""
    templates.RECENT_TEMPLATES.clear()
    arguments = {"sigma": "auto", "arm": HUMAN, "duration": 1.0, "lag": 1.7e-4}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ReachProblem.resolve(*POSTURES[2], **arguments)
        assert len(templates.RECENT_TEMPLATES) == 1
        with pytest.raises(ValueError, match=r"^lag must be 0 or at least 0.001 x sigma") as served:
            ReachProblem.resolve(*POSTURES[1], **arguments)
        with pytest.raises(ValueError, match=r"^lag must be 0 or at least") as fresh:
            _afresh(*POSTURES[1], **arguments)
    assert str(served.value) == str(fresh.value)


def test_problems_from_one_template_own_their_arrays():
    """Changing one problem's settings in place (which the docs advise against) changes neither the template nor
    the next problem (the default weights are shared read-only arrays)."""
    templates.RECENT_TEMPLATES.clear()
    first = ReachProblem.resolve(*POSTURES[0], duration=0.8, sigma=0.2, lag=0.05)
    second = ReachProblem.resolve(*POSTURES[1], duration=0.8, sigma=0.2, lag=0.05)
    for problem in (first, second):
        problem.rollout.sigma[:] = 9.0
        problem.rollout.lag[:] = 0.5
        assert not problem.rollout.weights.flags.writeable
    third = ReachProblem.resolve(*POSTURES[2], duration=0.8, sigma=0.2, lag=0.05)
    assert third == _afresh(*POSTURES[2], duration=0.8, sigma=0.2, lag=0.05)


def test_a_template_serves_only_its_arm_and_its_postures_shape():
    """Another arm object (of other lengths) and postures of another shape (another joint count, a batch) are
    resolved afresh, not from the template of the same other arguments: one after the other, each equals its
    problem resolved afresh."""
    longer = mr.HumanArm(upper_arm=0.4)
    arms = [{"preset": "human", "arm": arm} for arm in (HUMAN, longer, HUMAN, longer)]
    shapes = [([0.1, 0.2], [0.4, 0.6]), ([0.1, 0.2, 0.3], [0.4, 0.6, 0.7]), (POSTURES[:3, 0, :2], [0.4, 0.6]),
              ([0.1, 0.2], [0.4, 0.6]), ([[0.1, 0.2]], [[0.4, 0.6]])]  # fmt: skip
    calls = [(POSTURES[1], arguments) for arguments in arms]
    calls += [((start, goal), {"duration": 0.8, "sigma": 0.2}) for start, goal in shapes]
    expected = [_afresh(*postures, **arguments) for postures, arguments in calls]
    for (postures, arguments), fresh in zip(calls, expected, strict=True):
        assert ReachProblem.resolve(*postures, **arguments) == fresh


def test_a_template_serves_its_own_arm_object_only():
    """The key holds the arm's id, which a new object may reuse once the old one is gone: the template checks the
    object itself."""
    templates.RECENT_TEMPLATES.clear()
    ReachProblem.resolve(*POSTURES[0], preset="human", arm=HUMAN)
    (kept,) = templates.RECENT_TEMPLATES._values.values()
    assert kept.serves(HUMAN, "human", (1, 7), False)
    assert not kept.serves(mr.HumanArm(), "human", (1, 7), False)
    assert not kept.serves(HUMAN, PRESET, (1, 7), False)


def test_a_template_still_checks_the_postures():
    """With a template kept, bad postures raise the resolver's own errors."""
    templates.RECENT_TEMPLATES.clear()
    ReachProblem.resolve(*POSTURES[0], preset="human", arm=HUMAN)
    outside = POSTURES[1, 1].copy()
    outside[3] = HIGH[3] + 0.5
    with pytest.raises(ValueError, match="goal breaks the limits of joint"):
        ReachProblem.resolve(POSTURES[1, 0], outside, preset="human", arm=HUMAN)
    with pytest.raises(ValueError, match="start must be finite"):
        ReachProblem.resolve(np.full(7, np.nan), POSTURES[1, 1], preset="human", arm=HUMAN)
    with pytest.raises(ValueError, match="arm has 7 joints but start has 6"):
        ReachProblem.resolve(np.zeros(6), np.zeros(6), preset="human", arm=HUMAN)


@pytest.mark.parametrize(
    ("plain", "preset"),
    [
        ((np.array([0.2, 0.3]), None), None),  # an array: its values are no key
        (([0.2, 0.3], None), None),  # a list can change after the call
        ((0.2, None), "presets/human.json"),  # a file may change
    ],
)
def test_no_template_for_arguments_that_are_not_keys(plain, preset):
    assert templates.template_key(plain, HUMAN, preset) is None


def test_keys_tell_floats_by_their_bits_and_type():
    """-0.0 and 0.0, 1 and 1.0 and True give other keys (each is checked as what it is)."""
    keys = {templates.template_key((value,), None, None) for value in (0.0, -0.0, 1, 1.0, True, np.float64(1.0))}
    assert len(keys) == 6


def test_the_last_key_serves_only_the_same_objects():
    """template_key gives the last call's key again for the same objects only: another arm, preset or value makes
    its own key, the key made from the values (equal values that are other objects: the test above)."""
    plain = (None, 0.5, "goal")
    first = templates.template_key(plain, HUMAN, "human")
    assert templates.template_key(plain, HUMAN, "human") is first  # the same objects: the last key
    other_arm, preset = mr.HumanArm(), mr.load_preset("human")
    for arm, chosen, values in (
        (other_arm, "human", plain),
        (HUMAN, preset, plain),
        (HUMAN, "human", (None, 1.0, "goal")),
    ):
        key = templates.template_key(values, arm, chosen)
        assert key != first and key == templates._key_of(values, arm, chosen)
    assert templates.template_key(plain, HUMAN, "human") == first
