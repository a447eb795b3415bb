"""The natural duration model: its formula, clipping, arms without a reach, the resolver's checked path, JSON round
trip, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mvreach.arms.human import HumanArm
from mvreach.arms.planar import PlanarArm
from mvreach.planning.natural_duration import DurationModel, checked_natural_duration, hand_distance, natural_duration
from mvreach.planning.problem import ReachProblem
from mvreach.planning.resolve import resolve_preset


def _model(**changes: object) -> DurationModel:
    values: dict[str, object] = dict(
        intercept=0.5, distance_exponent=0.2, arm_length_exponent=1.0, distance_range=(0.1, 0.6),
        arm_length_range=(0.6, 0.8), reference_distance=0.3, reference_arm_length=0.7,
        provenance={"n_trials": 3},
    )  # fmt: skip
    values.update(changes)
    return DurationModel(**values)  # type: ignore[arg-type]


def test_formula_by_hand() -> None:
    arm = HumanArm(0.3, 0.25, 0.2)  # reach 0.75 m
    start = np.zeros(7)
    goal = np.array([0.1, 0.2, 0.0, 0.6, 0.0, 0.0, 0.0])
    distance = float(np.linalg.norm(arm.fk(goal) - arm.fk(start)))
    assert 0.1 < distance < 0.6
    expected = math.exp(0.5) * distance**0.2 * 0.75**1.0
    assert natural_duration(_model(), arm, start, goal) == pytest.approx(expected, rel=1e-12)
    # the hand target replaces the goal's hand
    assert natural_duration(_model(), arm, start, None, hand_target=arm.fk(goal)) == pytest.approx(expected, rel=1e-12)


def test_distance_matters_and_clips() -> None:
    arm = HumanArm(0.3, 0.25, 0.2)
    start = np.zeros(7)
    near, far = arm.fk(start) + [0.15, 0.0, 0.0], arm.fk(start) + [0.0, 0.0, -0.5]
    t_near = natural_duration(_model(), arm, start, None, near)
    t_far = natural_duration(_model(), arm, start, None, far)
    assert t_far / t_near == pytest.approx((0.5 / 0.15) ** 0.2, rel=1e-9)
    # beyond the fitted range: the nearest fitted distance
    farther = arm.fk(start) + [0.0, 0.0, -0.9]
    assert natural_duration(_model(), arm, start, None, farther) == pytest.approx(
        math.exp(0.5) * 0.6**0.2 * 0.75, rel=1e-12
    )
    assert _model(distance_range=(0.1, 0.6)).total_time(0.0, 0.7) == pytest.approx(math.exp(0.5) * 0.1**0.2 * 0.7)


def test_arm_without_reach_and_no_arm() -> None:
    planar = PlanarArm(np.array([0.3, 0.3]))
    start, goal = np.array([0.2, 0.5]), np.array([0.8, 1.2])
    d = hand_distance(planar, start, goal)
    assert natural_duration(_model(), planar, start, goal) == pytest.approx(math.exp(0.5) * d**0.2 * 0.7, rel=1e-12)
    assert natural_duration(_model(), None, start, goal) == pytest.approx(math.exp(0.5) * 0.3**0.2 * 0.7, rel=1e-12)


def test_the_resolvers_checked_path_gives_the_same_number() -> None:
    """checked_natural_duration (postures the resolver checked) is natural_duration to the bit, for a HumanArm
    (its two hands in one call), a PlanarArm (no reach: the reference length), a hand target and no arm, across
    the clipped range; and reach's natural t_f is the preset's split of it."""
    rng = np.random.default_rng(11)
    human, planar = HumanArm(0.3, 0.25, 0.2), PlanarArm(np.array([0.3, 0.3]))
    model = _model(distance_range=(0.1, 0.4))  # some draws clip
    for arm in (human, planar, None):
        n = 2 if arm is planar else 7
        for _ in range(100):
            start, goal = rng.uniform(-1.0, 1.0, n), rng.uniform(-1.0, 1.0, n)
            assert checked_natural_duration(model, arm, start, goal, None) == natural_duration(model, arm, start, goal)
            if arm is not None:
                target = rng.uniform(-0.5, 0.5, 3 if arm is human else 2)
                got = checked_natural_duration(model, arm, start, goal, target)
                assert got == natural_duration(model, arm, start, None, target)
    preset, arm = resolve_preset("human"), HumanArm()
    low, high = arm.limits[:, 0], arm.limits[:, 1]
    assert preset is not None and preset.duration is not None
    for _ in range(50):
        start, goal = low + (high - low) * rng.uniform(0.2, 0.8, (2, 7))
        t_f = ReachProblem.resolve(start, goal, preset="human", arm=arm).timing.duration
        assert t_f == preset.split(natural_duration(preset.duration, arm, start, goal))[0]


def test_json_round_trip() -> None:
    model = _model()
    again = DurationModel.from_dict(json.loads(json.dumps(model.as_dict())))
    assert again == model and again.provenance == {"n_trials": 3}


def test_bad_input() -> None:
    with pytest.raises(ValueError, match="distance_range"):
        _model(distance_range=(0.6, 0.1))
    with pytest.raises(ValueError, match="reference_distance"):
        _model(reference_distance=0.0)
    with pytest.raises(ValueError, match="unknown field 'x'"):
        DurationModel.from_dict({**_model().as_dict(), "x": 1})
    with pytest.raises(ValueError, match="missing field 'intercept'"):
        DurationModel.from_dict({k: v for k, v in _model().as_dict().items() if k != "intercept"})
    with pytest.raises(ValueError, match="goal and hand_target"):
        natural_duration(_model(), HumanArm(), np.zeros(7), None)
    with pytest.raises(TypeError, match="model must be a DurationModel"):
        natural_duration({}, HumanArm(), np.zeros(7), np.zeros(7))  # type: ignore[arg-type]
