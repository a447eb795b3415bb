"""reach(goal_hand=..., posture=...) and the natural duration: the rules of the goal posture and of t_f a preset
brings, each against the function that owns it, computed apart (solve_ik, natural_posture, natural_duration)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import mvreach as mr
from mvreach.arms.ik import solve_ik
from mvreach.planning.natural_duration import DurationModel, natural_duration
from mvreach.planning.natural_posture import natural_posture
from mvreach.planning.preset import load_preset
from mvreach.planning.problem import ReachProblem

PRESET = load_preset("human")
ARM = mr.HumanArm()
START = np.radians([10.0, -70.0, 5.0, 80.0, 0.0, 5.0, 0.0])
TARGET = ARM.fk(np.radians([25.0, 20.0, -10.0, 40.0, 10.0, 10.0, -5.0]))


def test_the_preset_ships_a_posture_model_and_a_natural_duration() -> None:
    assert PRESET.posture is not None and PRESET.duration is not None
    assert PRESET.posture.provenance["n_trials"] > 0 and PRESET.duration.provenance["n_trials"] > 0


def test_posture_nearest_is_todays_inverse_kinematics_to_the_bit() -> None:
    problem = ReachProblem.resolve(START, goal_hand=TARGET, duration=0.9, arm=ARM, preset="human", posture="nearest")
    assert problem.posture.kind == "inverse_kinematics"
    np.testing.assert_array_equal(problem.goal, solve_ik(ARM, TARGET, START))
    without_preset = ReachProblem.resolve(START, goal_hand=TARGET, duration=0.9, arm=ARM, sigma=0.2)  # the default
    assert without_preset.posture.kind == "inverse_kinematics"
    np.testing.assert_array_equal(without_preset.goal, problem.goal)


def test_the_default_with_the_human_preset_is_the_human_posture_model() -> None:
    problem = ReachProblem.resolve(START, goal_hand=TARGET, duration=0.9, arm=ARM, preset="human")
    assert problem.posture.kind == "natural" and "posture model" in problem.describe()
    np.testing.assert_array_equal(problem.goal, natural_posture(ARM, START, TARGET, model=PRESET.posture))
    asked = ReachProblem.resolve(START, goal_hand=TARGET, duration=0.9, arm=ARM, preset="human", posture="human")
    np.testing.assert_array_equal(asked.goal, problem.goal)
    nearest = solve_ik(ARM, TARGET, START)
    assert np.abs(problem.goal - nearest).max() > 1e-3  # a rule of its own, not the nearest posture again
    motion = mr.reach(START, goal_hand=TARGET, duration=0.9, arm=ARM, preset="human", rate=200.0)
    assert np.abs(motion.hand[-1] - TARGET).max() < 1e-6 and np.abs(motion.q[-1] - problem.goal).max() < 1e-9


def test_posture_human_without_a_preset_uses_the_shipped_model() -> None:
    problem = ReachProblem.resolve(START, goal_hand=TARGET, duration=0.9, arm=ARM, sigma=0.2, posture="human")
    assert problem.posture.kind == "natural"
    np.testing.assert_array_equal(problem.goal, natural_posture(ARM, START, TARGET, model=PRESET.posture))


@pytest.mark.parametrize(
    ("arguments", "error", "message"),
    [
        ({"goal": START, "posture": "human"}, ValueError, "posture picks how the goal posture of goal_hand"),
        ({"goal_hand": TARGET, "posture": "elbow-up"}, ValueError, "posture must be one of"),
        ({"goal_hand": [0.3, 0.2], "arm": mr.PlanarArm([0.3, 0.3]), "posture": "human"}, ValueError,
         "posture='human' needs an arm of the human posture model"),
    ],
)  # fmt: skip
def test_bad_posture_arguments_are_named(arguments: dict, error: type, message: str) -> None:
    start = np.zeros(2) if "arm" in arguments else START
    with pytest.raises(error, match=message):
        mr.reach(start, duration=0.9, **{"arm": ARM, "sigma": 0.2, **arguments})


def test_without_duration_a_preset_plans_its_natural_duration() -> None:
    goal = np.radians([25.0, 20.0, -10.0, 40.0, 10.0, 10.0, -5.0])
    problem = ReachProblem.resolve(START, goal, arm=ARM, preset="human")
    total = natural_duration(PRESET.duration, ARM, START, goal)
    t_f, t_s = PRESET.split(total)
    assert problem.timing.source == "natural" and "natural duration" in problem.describe()
    assert problem.timing.duration == t_f
    motion = problem.sample()
    assert abs(motion.t[-1] - total) < 1e-12 and abs(motion.settle - t_s) < 1e-12
    longer = dataclasses.replace(PRESET.duration, intercept=PRESET.duration.intercept + np.log(2.0))
    slower = ReachProblem.resolve(START, goal, arm=ARM, preset=dataclasses.replace(PRESET, duration=longer))
    assert slower.timing.duration == pytest.approx(2.0 * t_f, rel=1e-12)  # the model's T, not a constant
    hand = ReachProblem.resolve(START, goal_hand=TARGET, arm=ARM, preset="human")  # D to the hand target
    assert hand.timing.duration == PRESET.split(natural_duration(PRESET.duration, ARM, START, None, TARGET))[0]


def test_the_natural_duration_needs_a_preset_that_has_one_and_one_movement() -> None:
    goal = np.radians([25.0, 20.0, -10.0, 40.0, 10.0, 10.0, -5.0])
    with pytest.raises(TypeError, match="duration is required"):
        mr.reach(START, goal, arm=ARM, preset=dataclasses.replace(PRESET, duration=None))
    with pytest.raises(TypeError, match="duration is required"):
        mr.reach(START, goal, arm=ARM, sigma=0.2)
    with pytest.raises(ValueError, match="duration is required for a batch"):
        mr.reach(np.stack([START, START]), goal, arm=ARM, preset="human")
    given = ReachProblem.resolve(START, goal, 0.7, arm=ARM, preset="human")  # a duration given wins
    assert given.timing.duration == 0.7 and given.timing.source == "given"


def test_a_duration_model_round_trips_through_the_preset_file(tmp_path) -> None:
    path = PRESET.save(tmp_path / "preset.json")
    again = load_preset(path)
    assert again == PRESET and again.posture == PRESET.posture and again.duration == PRESET.duration
    assert isinstance(again.duration, DurationModel)


def test_load_preset_leaves_out_the_models_asked(tmp_path) -> None:
    path = tmp_path / "preset.json"
    path.write_text(PRESET.to_json().replace('"form": "' + PRESET.posture.as_dict()["form"], '"form": "older/1'))
    with pytest.raises(ValueError, match="posture: field 'form' must be"):
        load_preset(path)
    without = load_preset(path, leave_out=("posture",))
    assert without.posture is None and without.duration == PRESET.duration and without.lag == PRESET.lag
    assert load_preset(PRESET, leave_out=("duration",)).duration is None
    with pytest.raises(ValueError, match="leave_out: 'lag' is not an optional field"):
        load_preset("human", leave_out=("lag",))
