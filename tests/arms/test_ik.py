"""Hand-space goals (solve_ik) and joint-limit checks (limit_violations, require_within_limits)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from references.arms import PLANAR_URDF, all_arms, random_postures
from scipy.spatial.transform import Rotation

from mvreach.arms.base import Arm
from mvreach.arms.human import HumanArm
from mvreach.arms.ik import (
    LimitViolations,
    leaves_limits,
    limit_violations,
    range_leaves_limits,
    require_within_limits,
    solve_ik,
)
from mvreach.arms.planar import PlanarArm
from mvreach.arms.urdf import UrdfArm

TOLERANCE = 1e-6  # [m], the default of solve_ik


@pytest.fixture(scope="module")
def arms() -> dict[str, Arm]:
    return all_arms(planar_limits=[[-np.pi, np.pi], [0.0, 2.6]])


def middle(arm: Arm) -> np.ndarray:
    return arm.limits.mean(axis=1)


def within(arm: Arm, q: np.ndarray) -> bool:
    return bool(np.all(q >= arm.limits[:, 0]) and np.all(q <= arm.limits[:, 1]))


@pytest.mark.parametrize("name", ["planar", "human", "human_left", "panda", "ur5", "human_urdf"])
def test_reaches_targets_of_random_postures(arms: dict[str, Arm], name: str) -> None:
    arm = arms[name]
    for q in random_postures(arm, 8, seed=10):
        target = arm.fk(q)
        goal = solve_ik(arm, target, middle(arm))
        assert goal.shape == (arm.n_joints,) and within(arm, goal)
        assert np.linalg.norm(arm.fk(goal) - target) <= TOLERANCE


@pytest.mark.parametrize("name", ["human", "panda", "ur5", "human_urdf"])
def test_reaches_target_poses(arms: dict[str, Arm], name: str) -> None:
    arm = arms[name]
    for q in random_postures(arm, 4, seed=11):
        pose = arm.fk_pose(q)  # type: ignore[attr-defined]
        goal = solve_ik(arm, pose[:3, 3], middle(arm), target_orientation=pose[:3, :3])
        reached = arm.fk_pose(goal)  # type: ignore[attr-defined]
        assert within(arm, goal)
        assert np.linalg.norm(reached[:3, 3] - pose[:3, 3]) <= TOLERANCE
        assert np.linalg.norm(Rotation.from_matrix(reached[:3, :3] @ pose[:3, :3].T).as_rotvec()) <= 1e-6


def test_start_on_target_is_returned_unchanged(arms: dict[str, Arm]) -> None:
    arm = arms["human"]
    q = random_postures(arm, 1, seed=12)[0]
    np.testing.assert_array_equal(solve_ik(arm, arm.fk(q), q), q)


def test_nearby_target_stays_near_the_start(arms: dict[str, Arm]) -> None:
    # redundant arm: damped least squares from the start moves little for a small hand displacement
    arm = arms["panda"]
    q = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
    goal = solve_ik(arm, arm.fk(q) + [0.01, -0.01, 0.01], q)
    assert np.linalg.norm(goal - q) < 0.1


def test_beyond_reach_is_refused_naming_the_target(arms: dict[str, Arm]) -> None:
    with pytest.raises(
        ValueError,
        match=r"target_position \[1\. 0\. 0\.\] is beyond the reach.*residual "
        r"distance 0\.23 m",
    ):
        solve_ik(arms["human"], [1.0, 0.0, 0.0], middle(arms["human"]))
    with pytest.raises(ValueError, match=r"target_position \[2\. 0\. 0\.\] is not reachable.*residual"):
        solve_ik(arms["panda"], [2.0, 0.0, 0.0], middle(arms["panda"]), restarts=2)


def test_target_only_reachable_outside_the_limits_is_refused() -> None:
    # both joints limited to [0, pi/2]: (-0.5, 0) is within reach but needs q1 > pi/2 or q2 > pi/2;
    # the closest reachable point is the hand at q = (pi/2, pi/2), (-0.3, 0.3), 0.3606 m away
    arm = PlanarArm([0.3, 0.3], limits=[[0.0, np.pi / 2], [0.0, np.pi / 2]])
    with pytest.raises(ValueError, match=r"target_position \[-0\.5  0\. \] is not reachable.*0\.361 m away"):
        solve_ik(arm, [-0.5, 0.0], [0.1, 0.1])
    unlimited = PlanarArm([0.3, 0.3])
    assert np.linalg.norm(unlimited.fk(solve_ik(unlimited, [-0.5, 0.0], [0.1, 0.1])) - [-0.5, 0]) <= TOLERANCE


def test_unreachable_orientation_is_refused() -> None:
    # a planar arm turns its hand about z only: a reachable position with the hand tilted about x is refused
    arm = UrdfArm(PLANAR_URDF, tip="hand")
    tilted = Rotation.from_rotvec([np.pi / 2, 0.0, 0.0]).as_matrix()
    expected = r"target_position \[0\.4 0\.2 0\. \].*orientation error of 1\.\d+ rad"
    with pytest.raises(ValueError, match=expected):
        solve_ik(arm, [0.4, 0.2, 0.0], [0.1, 0.2], target_orientation=tilted, restarts=2)
    assert np.linalg.norm(arm.fk(solve_ik(arm, [0.4, 0.2, 0.0], [0.1, 0.2])) - [0.4, 0.2, 0.0]) <= TOLERANCE


def test_invalid_arguments(arms: dict[str, Arm]) -> None:
    human, planar = arms["human"], arms["planar"]
    outside = middle(human)
    outside[3] = np.radians(170.0)
    with pytest.raises(ValueError, match="q_start breaks the limits of joint 'elbow_flexion'"):
        solve_ik(human, [0.3, 0.3, 0.0], outside)
    with pytest.raises(ValueError, match="q_start must have shape"):
        solve_ik(human, [0.3, 0.3, 0.0], np.zeros(6))
    with pytest.raises(ValueError, match="q_start must be one posture"):
        solve_ik(human, [0.3, 0.3, 0.0], np.zeros((2, 7)))
    with pytest.raises(ValueError, match="target_position must have length 3"):
        solve_ik(human, [0.3, 0.3], middle(human))
    with pytest.raises(TypeError, match="target_orientation needs an arm with fk_pose"):
        solve_ik(planar, [0.3, 0.3], middle(planar), target_orientation=np.eye(3))
    with pytest.raises(ValueError, match="target_orientation must be a rotation matrix"):
        solve_ik(human, [0.3, 0.3, 0.0], middle(human), target_orientation=2 * np.eye(3))
    with pytest.raises(ValueError, match="target_orientation must be a 3x3"):
        solve_ik(human, [0.3, 0.3, 0.0], middle(human), target_orientation=np.eye(4))
    with pytest.raises(ValueError, match="tolerance must be > 0"):
        solve_ik(human, [0.3, 0.3, 0.0], middle(human), tolerance=0.0)
    with pytest.raises(TypeError, match="restarts must be an integer"):
        solve_ik(human, [0.3, 0.3, 0.0], middle(human), restarts=1.5)  # type: ignore[arg-type]


# --- joint limits along a path ------------------------------------------------------------------------


def test_limit_violations_of_one_path() -> None:
    arm = PlanarArm([0.3, 0.3, 0.2], limits=[[-1.0, 1.0], [0.0, 2.0], [-0.5, 0.5]])
    path = np.zeros((10, 3))
    path[:, 1] = 1.0
    path[4:7, 0] = [1.1, 1.2, 1.05]  # joint1: above its upper limit from sample 4, by 0.2 at most
    path[8, 2] = -0.6  # joint3: below its lower limit at sample 8, by 0.1
    report = limit_violations(arm, path)
    assert isinstance(report, LimitViolations) and report.any
    assert report.joint_names == ("joint1", "joint3")
    np.testing.assert_allclose(report.above, [0.2, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(report.below, [0.0, 0.0, 0.1], atol=1e-15)
    np.testing.assert_allclose(report.overshoot, [0.2, 0.0, 0.1], atol=1e-15)
    np.testing.assert_array_equal(report.first_sample, [4, -1, 8])
    # a tolerance of 0.15 forgives joint3 and the first two samples of joint1
    tolerant = limit_violations(arm, path, tolerance=0.15)
    assert tolerant.joint_names == ("joint1",)
    np.testing.assert_array_equal(tolerant.first_sample, [5, -1, -1])
    np.testing.assert_allclose(tolerant.above, [0.2, 0.0, 0.0], atol=1e-15)


@pytest.mark.parametrize("tolerance", [0.0, 1e-9, 0.15])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_leaves_limits_is_the_any_of_limit_violations(tolerance: float, dtype: type) -> None:
    """The one-pass check agrees with the full report exactly, also for samples one ulp either side of a limit
    plus or minus the tolerance, NaN samples and an unlimited joint, on paths of 1-20 samples (the one-pass check
    takes blocks of rows and then the rows left over)."""
    arm = PlanarArm([0.3, 0.3, 0.2], limits=[[-1.0, 1.0], [0.0, 2.0], [-np.inf, np.inf]])
    lower, upper = arm.limits[:2, 0], arm.limits[:2, 1]
    edges = np.concatenate([lower - tolerance, upper + tolerance])
    close = np.concatenate([edges, np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf), [np.nan, 0.5]])
    rng = np.random.default_rng(7)
    outcomes = set()
    for _ in range(400):
        paths = rng.uniform(-0.9, 0.9, (3, int(rng.integers(1, 21)), 3)) + [0.0, 1.0, 0.0]
        picks = rng.random(paths.shape) < 0.1
        paths[picks] = rng.choice(close, picks.sum())
        paths[..., 2] = rng.choice([-1e9, 0.0, 1e9, np.nan], paths.shape[:2])
        paths = paths.astype(dtype)
        expected = limit_violations(arm, np.nan_to_num(paths, nan=0.5), tolerance).any
        assert leaves_limits(arm, np.where(np.isnan(paths), 0.5, paths), tolerance) is expected
        assert leaves_limits(arm, paths, tolerance) is expected  # NaN counts nowhere
        one_path = limit_violations(arm, np.nan_to_num(paths[0], nan=0.5), tolerance).any
        assert leaves_limits(arm, paths[0], tolerance) is one_path
        # from the paths' extremes (NaN skipped, as a sampler's range would never hold one)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN column: NaN extremes
            extremes = np.stack([np.nanmin(paths, axis=1), np.nanmax(paths, axis=1)], axis=-1)
        assert range_leaves_limits(arm, extremes, tolerance) is expected
        assert range_leaves_limits(arm, extremes[0], tolerance) is one_path
        outcomes.add(expected)
    assert outcomes == {False, True}


def test_limit_violations_of_a_batch() -> None:
    arm = HumanArm()
    paths = np.zeros((3, 5, 7))
    paths[1, 2, 3] = np.radians(160.0)  # elbow of motion 1 overshoots 150 deg by 10 deg
    report = limit_violations(arm, paths)
    assert report.joint_names == ("elbow_flexion",)
    assert report.above.shape == report.below.shape == report.first_sample.shape == (3, 7)
    expected = np.zeros((3, 7))
    expected[1, 3] = np.radians(10.0)
    np.testing.assert_allclose(report.above, expected, atol=1e-14)
    assert report.first_sample[1, 3] == 2 and np.sum(report.first_sample >= 0) == 1
    clean = limit_violations(arm, np.zeros((4, 7)))
    assert not clean.any and clean.joint_names == () and np.all(clean.overshoot == 0.0)


def test_limit_checks_reject_bad_input() -> None:
    arm = HumanArm()
    with pytest.raises(ValueError, match="q_path must have shape"):
        limit_violations(arm, np.zeros(7))
    with pytest.raises(ValueError, match=r"q_path must have shape \(\.\.\., 7\)"):
        limit_violations(arm, np.zeros((5, 6)))
    goal = np.zeros(7)
    goal[1] = np.radians(100.0)  # flexion limit is +90 deg above the horizontal
    with pytest.raises(ValueError, match="goal breaks the limits of joint 'shoulder_flexion'"):
        require_within_limits(arm, "goal", goal)
    np.testing.assert_array_equal(require_within_limits(arm, "start", np.zeros(7)), np.zeros(7))


def test_check_within_limits_names_the_first_joint_that_breaks_them() -> None:
    """The compiled check names the joint of lowest index with any posture outside [lower - tol, upper + tol],
    as a numpy reference finds it, for single postures and batches, at one ulp either side of the bounds."""
    from mvreach.arms.base import check_within_limits

    arm = PlanarArm([0.3, 0.3, 0.2, 0.1], limits=[[-1.0, 1.0], [0.0, 2.0], [-np.inf, np.inf], [-0.5, 0.5]])
    tolerance = 1e-9
    lower, upper = arm.limits[:, 0], arm.limits[:, 1]
    edges = np.concatenate([lower - tolerance, upper + tolerance])[np.isfinite(np.r_[lower, upper])]
    close = np.concatenate([edges, np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf)])
    rng = np.random.default_rng(11)
    named = set()
    for _ in range(300):
        postures = rng.uniform(-0.4, 0.4, (rng.integers(1, 5), 4)) + [0.0, 1.0, 0.0, 0.0]
        picks = rng.random(postures.shape) < 0.15
        postures[picks] = rng.choice(close, picks.sum())
        outside = (postures < lower - tolerance) | (postures > upper + tolerance)
        for q in (postures, postures[0]):
            breaking = np.flatnonzero(outside.reshape(-1, 4).any(axis=0) if q.ndim == 2 else outside[0])
            if breaking.size == 0:
                check_within_limits(arm, "goal", q)
                continue
            name = arm.joint_names[breaking[0]]
            with pytest.raises(ValueError, match=f"goal breaks the limits of joint '{name}'"):
                check_within_limits(arm, "goal", q)
            named.add(name)
    assert len(named) >= 3  # the case mix reached several joints
