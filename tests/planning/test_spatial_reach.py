"""reach() on robot arms: 100 seeded random start/goal pairs within the limits per arm."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from references.arms import random_postures

import mvreach as mr


def hand_path_summary(arm_name, count=100, seed=0):
    arm = mr.load_arm(arm_name)
    rng = np.random.default_rng(seed)
    start, goal = random_postures(arm, count, rng), random_postures(arm, count, rng)
    with warnings.catch_warnings():
        warnings.simplefilter("error", mr.JointLimitWarning)
        # full-range random postures in 1 s exceed the URDF speed limits: these tests are about the path
        motion = mr.reach(start, goal, 1.0, sigma=0.2, arm=arm, rate=200.0, max_velocity=np.inf)
    deviations = [mr.metrics.max_deviation_ratio(path) for path in motion.hand]
    peaks = [mr.metrics.peak_time_ratio(motion.t, mr.metrics.speed(motion.t, path), 1.0) for path in motion.hand]
    return arm, start, goal, motion, np.array(deviations), np.array(peaks)


@pytest.mark.parametrize("arm_name", ["panda", "ur5", "human_urdf", "human"])
def test_random_reaches_are_finite_within_limits_and_land(arm_name):
    arm, start, goal, motion, deviations, peaks = hand_path_summary(arm_name)
    for values in (motion.q, motion.qd, motion.qdd, motion.hand):
        assert np.all(np.isfinite(values))
    assert not mr.limit_violations(arm, motion.q, tolerance=1e-9).any
    np.testing.assert_allclose(motion.q[:, -1], goal, atol=1e-9)
    np.testing.assert_array_equal(motion.qd[:, -1], 0.0)
    np.testing.assert_allclose(motion.hand[:, -1], arm.fk(goal), atol=1e-9)
    # the law moves every joint monotonically from start to goal, so the hand speed has a single interior peak
    assert np.all((peaks > 0.1) & (peaks < 0.9))
    assert np.all(np.isfinite(deviations))


def test_every_joint_moves_monotonically_so_the_limits_hold_on_the_way():
    """Across sigma in [0.01, 1], t_f in [0.1, 3] s, velocity/position weights 1e-4..1e4 and settling times
    0-0.6 s, no joint velocity changes sign and no joint passes its goal (beyond rounding): a motion between
    postures within the (box) joint limits stays within them."""
    rng = np.random.default_rng(5)
    count = 400
    sigma = np.exp(rng.uniform(np.log(0.01), np.log(1.0), (count, 1)))
    refused_cases = 0
    for duration in (0.1, 0.8, 3.0):
        for ratio in (1e-4, 1.0, 1e4):
            kept = np.ones(count, dtype=bool)
            if duration == 0.1 and ratio == 1e4:
                # a stiff velocity weight over 0.1 s: the law would move the slower motions less than 1e-6 of the
                # way, so reach() refuses them (documented); the test keeps every motion it can land. The refusal
                # depends on neither settle nor rate (were it to, the batches below would raise)
                for b in range(count):
                    try:
                        mr.reach([0.0], [1.0], duration, sigma=sigma[b], weights=[1.0, ratio], settle=0.0, rate=50.0)
                    except ValueError as error:
                        assert "too short" in str(error)
                        kept[b] = False
                assert 50 <= kept.sum() <= count - 50, kept.sum()  # both outcomes occur: a real boundary
            for settle in (0.0, 0.3, 0.6):
                options = {"weights": [1.0, ratio], "settle": settle, "rate": 2000.0}
                if not kept.all():
                    refused_cases += 1
                    with pytest.raises(ValueError, match="too short"):
                        mr.reach(np.zeros((count, 1)), np.ones((count, 1)), duration, sigma=sigma, **options)
                size = int(kept.sum())
                motion = mr.reach(np.zeros((size, 1)), np.ones((size, 1)), duration, sigma=sigma[kept], **options)
                assert motion.q.shape[0] == size
                assert motion.qd.min() >= 0.0
                assert motion.q.max() <= 1.0 + 1e-9
                np.testing.assert_allclose(motion.q[:, -1], 1.0, atol=1e-9)
    assert refused_cases == 3


def test_limit_overshoot_is_reported_not_clipped():
    from mvreach.planning.problem import _warn_limit_violations

    arm = mr.PlanarArm([0.3, 0.3], limits=[[-1.0, 1.0], [0.1, 2.0]])
    path = np.array([[0.0, 1.0], [1.2, 1.0], [0.9, 1.0]])
    with pytest.warns(mr.JointLimitWarning, match=r"joint1 by 0\.2 rad"):
        _warn_limit_violations(arm, path)
    with pytest.raises(ValueError, match="goal breaks the limits of joint 'joint1'"):
        mr.reach([0.0, 1.0], [1.5, 1.0], 0.8, arm=arm)
    with pytest.raises(ValueError, match="start breaks the limits of joint 'joint2'"):
        mr.reach([0.0, 0.0], [0.5, 1.0], 0.8, arm=arm)


def test_hand_paths_of_a_large_batch_equal_forward_kinematics_posture_by_posture() -> None:
    """The hand path of a batch is the forward kinematics of every posture of it, each computed alone."""
    arm = mr.HumanArm()
    rng = np.random.default_rng(7)
    middle = arm.limits.mean(axis=1)
    start = middle + rng.uniform(-0.2, 0.2, (77, 7))
    goal = middle + rng.uniform(-0.2, 0.2, (77, 7))
    motion = mr.reach(start, goal, 1.0, sigma=0.3, arm=arm, rate=100.0)
    assert motion.hand is not None and motion.hand.shape == (77, motion.t.size, 3)
    for b, k in zip(rng.integers(0, 77, 40), rng.integers(0, motion.t.size, 40), strict=True):
        np.testing.assert_allclose(motion.hand[b, k], arm.fk(motion.q[b, k]), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(motion.hand, arm.fk(motion.q))
    planar = mr.reach(start[:, :2], goal[:, :2], 1.0, sigma=0.3, arm=mr.PlanarArm([0.3, 0.33]), rate=100.0)
    np.testing.assert_array_equal(planar.hand, mr.PlanarArm([0.3, 0.33]).fk(planar.q))
