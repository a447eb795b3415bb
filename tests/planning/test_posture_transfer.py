"""The human posture model on other arms (human URDF, Panda): body axes, shoulder centre, the bounded least
squares against scipy, landing, determinism, the transfer against the model on the arm it is fitted in, the
swivel of recorded reaches, and the resolver's default."""

from __future__ import annotations

import numpy as np
import pytest
from references.human import DATA
from scipy.optimize import least_squares

import mvreach as mr
from mvreach.arms import load_human_right_arm, load_panda, load_ur5
from mvreach.arms.body_frame import arm_length, check_body_axes, rotation_of_axes, shoulder_centre
from mvreach.arms.ik import solve_ik
from mvreach.arms.urdf import UrdfArm
from mvreach.planning import posture_transfer
from mvreach.planning.natural_posture import knows_arm, natural_posture
from mvreach.planning.posture_transfer import (
    _bounded_least_squares,
    body_layout,
    elbow_offset,
    swivel_angle,
    swivelled_posture,
    transfers_to,
)
from mvreach.planning.problem import ReachProblem

PANDA = load_panda()
HUMAN_URDF = load_human_right_arm()
ROBOTS = {"panda": PANDA, "human_urdf": HUMAN_URDF}


def _within(arm: object, q: np.ndarray) -> bool:
    return bool(np.all(q >= arm.limits[:, 0]) and np.all(q <= arm.limits[:, 1]))  # type: ignore[attr-defined]


def _problems(arm: UrdfArm, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(start, target, rotation) triples: postures halfway between the limits' centre and a random one."""
    rng = np.random.default_rng(seed)
    lower, upper = arm.limits.T
    centre = np.clip(np.zeros(7), lower, upper)
    out = []
    for _ in range(count):
        start = centre + 0.5 * (rng.uniform(lower, upper) - centre)
        pose = arm.fk_pose(centre + 0.6 * (rng.uniform(lower, upper) - centre))
        out.append((start, pose[:3, 3].copy(), pose[:3, :3].copy()))
    return out


def test_body_axes_are_checked_and_become_a_rotation() -> None:
    np.testing.assert_array_equal(rotation_of_axes(("-y", "x", "z")), [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    assert PANDA.body_axes == ("-y", "x", "z") and HUMAN_URDF.body_axes == ("z", "x", "y")
    assert mr.HumanArm().body_axes == ("x", "y", "z") and mr.HumanArm(side="left").body_axes == ("-x", "y", "z")
    with pytest.raises(ValueError, match="body_axes must name three different axes"):
        check_body_axes(("x", "-x", "z"))
    with pytest.raises(ValueError, match="body_axes entries must be one of"):
        check_body_axes(("x", "y", "w"))
    with pytest.raises(TypeError, match="body_axes must be three axis names"):
        check_body_axes("xyz")
    with pytest.raises(ValueError, match="body_axes"):
        UrdfArm(PANDA.urdf, tip=PANDA.tip, body_axes=("x", "x", "z"))


def test_the_human_urdf_hangs_down_in_its_body_axes() -> None:
    """In body axes (lateral, forward, up) the hand of the hanging arm is below the shoulder."""
    layout = body_layout(HUMAN_URDF)
    hand = layout.rotation @ (HUMAN_URDF.fk(np.zeros(7)) - layout.shoulder)
    assert hand[2] < -0.95 * np.linalg.norm(hand)


def test_shoulder_centre_and_length() -> None:
    np.testing.assert_allclose(shoulder_centre(PANDA), [0.0, 0.0, 0.333], atol=1e-12)  # joints 1-2 meet there
    points, _ = HUMAN_URDF.joint_frames(np.zeros(7))
    np.testing.assert_allclose(shoulder_centre(HUMAN_URDF), points[0], atol=1e-12)
    np.testing.assert_allclose(shoulder_centre(mr.HumanArm()), np.zeros(3), atol=1e-12)
    human = mr.HumanArm()
    upper, reach = arm_length(human)
    assert upper == pytest.approx(human.upper_arm, abs=1e-12)
    assert 0.99 * human.reach <= reach <= human.reach  # sampled: the straight arm is the farthest
    with pytest.raises(ValueError, match="shoulder centre needs two"):
        shoulder_centre(load_ur5())


def test_bounded_least_squares_agrees_with_scipy() -> None:
    """A bounded nonlinear least squares whose optimum presses on a bound, against scipy's trust-region solver."""
    target = np.array([1.3, -0.4, 0.8])

    def pieces(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        residual = np.array([np.sin(q[0]) + q[1] ** 2 - target[0], q[0] * q[2] - target[1], q[2] - target[2],
                             0.1 * (q[1] - 0.2)])  # fmt: skip
        jacobian = np.array([[np.cos(q[0]), 2 * q[1], 0.0], [q[2], 0.0, q[0]], [0.0, 0.0, 1.0], [0.0, 0.1, 0.0]])
        return residual, jacobian

    lower, upper = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 0.9, 0.7])
    ours = _bounded_least_squares(pieces, np.zeros(3), lower, upper)
    theirs = least_squares(lambda q: pieces(q)[0], np.zeros(3), jac=lambda q: pieces(q)[1], bounds=(lower, upper),
                           xtol=1e-14, ftol=1e-14, gtol=1e-14).x  # fmt: skip
    assert ours[2] == upper[2]  # the bound binds
    cost = lambda q: float(np.sum(pieces(q)[0] ** 2))  # noqa: E731
    # it stops once a step lowers the cost by less than _COST_TOLERANCE (1e-5) of it: the cost is that close
    assert cost(ours) <= cost(theirs) * (1.0 + 10 * posture_transfer._COST_TOLERANCE)
    np.testing.assert_allclose(ours, theirs, atol=1e-4)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_lands_within_the_limits_and_is_deterministic(name: str) -> None:
    arm = ROBOTS[name]
    assert transfers_to(arm) and knows_arm(arm)
    for start, target, rotation in _problems(arm, 4, seed=1):
        q = natural_posture(arm, start, target)
        assert _within(arm, q) and np.linalg.norm(arm.fk(q) - target) <= 1e-6
        np.testing.assert_array_equal(natural_posture(arm, start, target), q)
        posed = natural_posture(arm, start, target, rotation)
        pose = arm.fk_pose(posed)
        angle = np.arccos(np.clip(0.5 * (np.trace(rotation @ pose[:3, :3].T) - 1.0), -1.0, 1.0))
        assert _within(arm, posed) and np.linalg.norm(pose[:3, 3] - target) <= 1e-6 and angle <= 1e-6


class DisguisedHumanArm:
    """A HumanArm seen only through the arm interface, with its base frame turned: x forward, y up, z lateral
    (as the human URDF), so that the transfer, not the HumanArm path, serves it."""

    def __init__(self, arm: mr.HumanArm) -> None:
        self.arm = arm
        self.turn = rotation_of_axes(("z", "x", "y")).T  # base = turn @ body
        self.n_joints, self.joint_names, self.limits, self.hand_dim = 7, arm.joint_names, arm.limits, 3
        self.shoulder_joints, self.elbow_joint, self.body_axes = (0, 1, 2), 3, ("z", "x", "y")

    def fk(self, q: np.ndarray) -> np.ndarray:
        return self.arm.fk(q) @ self.turn.T

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        return self.turn @ self.arm.jacobian(q)

    def fk_pose(self, q: np.ndarray) -> np.ndarray:
        pose = self.arm.fk_pose(q).copy()
        pose[:3, :3], pose[:3, 3] = self.turn @ pose[:3, :3], self.turn @ pose[:3, 3]
        return pose

    def pose_jacobian(self, q: np.ndarray) -> np.ndarray:
        jacobian = self.arm.pose_jacobian(q)
        return np.concatenate([self.turn @ jacobian[:3], self.turn @ jacobian[3:]])

    def joint_frames(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points, axes = self.arm.joint_frames(q)
        return points @ self.turn.T, axes @ self.turn.T


def test_the_transfer_gives_the_models_elbow_on_the_arm_it_is_fitted_in() -> None:
    """Carried to the same arm in other axes, the elbow swivel of the transferred posture is the model's own."""
    human = mr.HumanArm()
    disguised = DisguisedHumanArm(human)
    assert transfers_to(disguised) and not isinstance(disguised, mr.HumanArm)
    start = np.radians([-25.0, -40.0, -15.0, 65.0, -25.0, -10.0, -5.0])
    angles = []
    for reach in ([-5.0, -8.0, -5.0, 30.0, -20.0, -20.0, 10.0], [20.0, 5.0, -10.0, 50.0, -25.0, -25.0, 10.0]):
        target = human.fk(np.radians(reach))
        direct = natural_posture(human, start, target)
        carried = natural_posture(disguised, start, target @ disguised.turn.T)
        wanted = elbow_offset(human.segment_points(direct)[1], np.zeros(3), target)
        got = disguised.turn.T @ elbow_offset(disguised.joint_frames(carried)[0][3], np.zeros(3), disguised.fk(carried))
        angles.append(
            np.degrees(np.arccos(np.clip(wanted @ got / np.linalg.norm(wanted) / np.linalg.norm(got), -1, 1)))
        )
        nearest = solve_ik(disguised, target @ disguised.turn.T, start)
        away = disguised.turn.T @ elbow_offset(disguised.joint_frames(nearest)[0][3], np.zeros(3), target)
        assert np.linalg.norm(got - wanted) < np.linalg.norm(away - wanted)  # closer than the nearest posture
    assert max(angles) < 2.0  # the equivalent arm is the arm itself up to the sampled reach


@pytest.mark.skipif(not DATA.is_dir(), reason="the UE-ADL development set is not present")
def test_recorded_elbows_on_the_human_urdf() -> None:
    """Recorded reaches carried to the human URDF: the model's elbow swivel is nearer the recorded one than the
    nearest posture's (measured on all 160 trials with participant folds, benchmarks/posture_transfer.py: median
    14.6 against 37.6 deg; 14.4 on the HumanArm the model is fitted in)."""
    from mvreach.evaluation.swivel_transfer import swivel_errors
    from mvreach.human.recordings import open_recordings
    from mvreach.human.usable import load_usable_trials

    recordings = open_recordings(DATA)
    trials, _ = load_usable_trials(recordings, recordings.trials[::8])
    errors = swivel_errors(trials, HUMAN_URDF)
    assert len(errors.natural) == len(trials) and not errors.skipped
    assert np.median(errors.natural) < 0.6 * np.median(errors.nearest)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_the_swivel_is_the_one_asked_for(name: str) -> None:
    """swivelled_posture turns the elbow to a wanted direction as well as scipy's least squares to tight
    tolerances does (the evaluation's independent solver), in the median over random targets and directions."""
    from mvreach.evaluation.swivel_transfer import _swivelled_exactly

    arm = ROBOTS[name]
    layout = body_layout(arm)
    rng = np.random.default_rng(4)
    ours, exact = [], []
    for start, target, _ in _problems(arm, 8, seed=5):
        axis = (target - layout.shoulder) / np.linalg.norm(target - layout.shoulder)
        wanted = np.cross(axis, rng.normal(size=3))
        for q, out in ((swivelled_posture(arm, layout, start, target, wanted, None, 1e-6), ours),
                       (_swivelled_exactly(arm, target, wanted), exact)):  # fmt: skip
            assert np.linalg.norm(arm.fk(q) - target) <= 1e-6 and _within(arm, q)
            elbow = arm.joint_frames(q)[0][layout.elbow_joint] - layout.shoulder
            out.append(abs(np.degrees(swivel_angle(elbow, wanted, axis))))
    assert np.median(ours) <= np.median(exact) + 1.0


def test_the_resolver_gives_robots_the_human_posture_with_the_preset() -> None:
    start, target, _ = _problems(PANDA, 1, seed=2)[0]
    problem = ReachProblem.resolve(start, goal_hand=target, duration=1.0, arm=PANDA, preset="human")
    assert problem.posture.kind == "natural"
    np.testing.assert_array_equal(problem.goal, natural_posture(PANDA, start, target))
    nearest = ReachProblem.resolve(start, goal_hand=target, duration=1.0, arm=PANDA, preset="human", posture="nearest")
    np.testing.assert_array_equal(nearest.goal, solve_ik(PANDA, target, start))
    with pytest.raises(ValueError, match="posture='human' needs an arm of the human posture model"):
        ReachProblem.resolve(np.zeros(6), goal_hand=load_ur5().fk(np.full(6, 0.3)), duration=1.0, arm=load_ur5(),
                             sigma=0.2, posture="human")  # fmt: skip


def test_a_flipped_body_frame_changes_the_elbow(monkeypatch: pytest.MonkeyPatch) -> None:
    """The body axes matter: with the up axis turned over, the carried elbow is another one."""
    start, target, _ = _problems(HUMAN_URDF, 1, seed=3)[0]
    right = natural_posture(HUMAN_URDF, start, target)
    layout = body_layout(HUMAN_URDF)
    flipped = posture_transfer.BodyLayout(np.diag([1.0, 1.0, -1.0]) @ layout.rotation, layout.shoulder,
                                          layout.elbow_joint, layout.shoulder_joints, layout.human)  # fmt: skip
    monkeypatch.setattr(posture_transfer, "body_layout", lambda arm: flipped)
    assert np.abs(natural_posture(HUMAN_URDF, start, target) - right).max() > 0.05
