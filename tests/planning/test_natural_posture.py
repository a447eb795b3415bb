"""natural_posture: lands by fk within the limits, is the constrained nearest posture (against scipy's SLSQP), the
kernel's Jacobian against finite differences, mirror symmetry, determinism, the model's JSON and bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import minimize

from mvreach.arms.human import HumanArm
from mvreach.planning import natural_posture as module
from mvreach.planning.natural_posture import N_FEATURES, PostureModel, natural_posture, posture_features
from mvreach.planning.posture_ik import hand_jacobian

PREFERRED = np.radians([0.0, -10.0, -5.0, 10.0, -20.0, -20.0, 10.0])
WEIGHTS = (3.0, 1.5, 0.5, 0.8, 0.7, 0.3, 0.2)


def make_model(target_gain: float = 0.5, weights: tuple[float, ...] = WEIGHTS) -> PostureModel:
    """A hand-made model: PREFERRED, plus ``target_gain`` times the forward and sideways target components on the
    shoulder flexion and horizontal adduction (so the prediction depends on the target), and on the sideways
    displacement from the start hand and a start x target product, on unscaled features."""
    coefficients = np.zeros((N_FEATURES, 7))
    coefficients[8, 1] = target_gain  # g_y -> shoulder flexion
    coefficients[7, 0] = -target_gain  # g_x (to the right, mirrored for a left arm) -> horizontal adduction
    coefficients[17, 2] = 0.5 * target_gain  # d_x (mirrored) -> humeral rotation
    coefficients[21 + 3 * 3 + 0, 4] = 0.5 * target_gain  # elbow start x g_x -> supination
    coefficients[1, 1] = 0.2  # the start's flexion -> the end's
    big = tuple([1e3] * N_FEATURES)
    return PostureModel(
        feature_mean=tuple([0.0] * N_FEATURES),
        feature_scale=tuple([1.0] * N_FEATURES),
        feature_low=tuple(-b for b in big),
        feature_high=big,
        coefficients=tuple(tuple(row) for row in coefficients),
        intercept=tuple(PREFERRED),
        weights=weights,
        provenance={"data": "hand-made"},
    )


MODEL = make_model()


def random_cases(arm: HumanArm, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(start, goal posture, its pose) within the arm's limits."""
    rng = np.random.default_rng(seed)
    lower, upper = arm.limits.T
    return [(rng.uniform(lower, upper), q, arm.fk_pose(q)) for q in (rng.uniform(lower, upper) for _ in range(count))]


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("limits", ["anatomical", "recorded"])
def test_lands_by_fk_within_the_limits(side: str, limits: str) -> None:
    bounds = None if limits == "anatomical" else np.radians([[-180.0, 180.0]] * 7)
    arm = HumanArm(0.30, 0.26, 0.17, side=side, limits=bounds)
    lower, upper = arm.limits.T
    for start, _, pose in random_cases(arm, 40, seed=1):
        q = natural_posture(arm, start, pose[:3, 3], model=MODEL)
        assert q.shape == (7,) and np.all(q >= lower) and np.all(q <= upper)
        assert np.linalg.norm(arm.fk(q) - pose[:3, 3]) <= 1e-6


def test_lands_with_an_orientation() -> None:
    arm = HumanArm()
    for start, _, pose in random_cases(arm, 20, seed=2):
        q = natural_posture(arm, start, pose[:3, 3], pose[:3, :3], model=MODEL)
        reached = arm.fk_pose(q)
        assert np.linalg.norm(reached[:3, 3] - pose[:3, 3]) <= 1e-6
        angle = np.arccos(np.clip((np.trace(pose[:3, :3] @ reached[:3, :3].T) - 1) / 2, -1, 1))
        assert angle <= 1e-6 and np.all(q >= arm.limits[:, 0]) and np.all(q <= arm.limits[:, 1])


def test_a_preferred_posture_on_the_target_is_returned_as_is() -> None:
    model = make_model(target_gain=0.0)  # the prediction depends on the start only
    arm = HumanArm()
    start = np.radians([-23.0, -39.0, -11.0, 67.0, -26.0, -19.0, 0.0])
    preferred = model.predict(posture_features(start, np.zeros(3), arm.reach, 1.0, arm.fk(start)))
    q = natural_posture(arm, start, arm.fk(preferred), model=model)
    np.testing.assert_allclose(q, preferred, atol=1e-9)


def test_is_the_weighted_nearest_posture_on_the_target_scipy_slsqp() -> None:
    """Independent reference: SLSQP on min sum w (q - qhat)^2 s.t. fk(q) = x, from the preferred posture."""
    arm = HumanArm(limits=np.radians([[-180.0, 180.0]] * 7))
    w = np.array(WEIGHTS) / np.mean(WEIGHTS)
    rng = np.random.default_rng(4)
    start = np.radians([-23.0, -39.0, -11.0, 67.0, -26.0, -19.0, 0.0])
    for _ in range(6):
        target = arm.fk(PREFERRED + rng.normal(0.0, 0.25, 7))
        preferred = MODEL.predict(posture_features(start, target, arm.reach, 1.0, arm.fk(start)))
        q = natural_posture(arm, start, target, model=MODEL)
        reference = minimize(
            lambda x, p=preferred: float(np.sum(w * (x - p) ** 2)),
            preferred,
            jac=lambda x, p=preferred: 2.0 * w * (x - p),
            constraints=[{"type": "eq", "fun": lambda x, t=target: arm.fk(x) - t}],
            method="SLSQP",
            options={"ftol": 1e-14, "maxiter": 500},
        )
        assert reference.success
        np.testing.assert_allclose(q, reference.x, atol=2e-4)
        assert np.sum(w * (q - preferred) ** 2) <= reference.fun * (1 + 1e-6) + 1e-12


def test_kernel_kinematics_against_fk_and_finite_differences() -> None:
    arm = HumanArm(0.31, 0.24, 0.19, side="left")
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, 7)
        rotation, hand, jac = hand_jacobian(arm, q)
        pose = arm.fk_pose(q)
        np.testing.assert_allclose(hand, pose[:3, 3], atol=1e-13)
        np.testing.assert_allclose(rotation, pose[:3, :3], atol=1e-13)
        h = 1e-6
        for i in range(7):
            step = np.zeros(7)
            step[i] = h
            linear = (arm.fk(q + step) - arm.fk(q - step)) / (2 * h)
            np.testing.assert_allclose(jac[:3, i], linear, atol=1e-8)
            turn = arm.fk_pose(q + step)[:3, :3] @ arm.fk_pose(q - step)[:3, :3].T  # angular: vee(dR R') / 2h
            angular = np.array([turn[2, 1] - turn[1, 2], turn[0, 2] - turn[2, 0], turn[1, 0] - turn[0, 1]]) / (4 * h)
            np.testing.assert_allclose(jac[3:, i], angular, atol=1e-7)


def test_the_target_matters() -> None:
    """A model that ignored the target would land nowhere; two targets give two postures, each on its target."""
    arm = HumanArm()
    start = np.radians([-23.0, -39.0, -11.0, 67.0, -26.0, -19.0, 0.0])
    targets = [np.array([0.1, 0.65, 0.1]), np.array([-0.3, 0.5, 0.05])]
    postures = [natural_posture(arm, start, target, model=MODEL) for target in targets]
    for q, target in zip(postures, targets, strict=True):
        assert np.linalg.norm(arm.fk(q) - target) <= 1e-6
    assert np.max(np.abs(postures[0] - postures[1])) > 0.1
    features = [posture_features(start, target, arm.reach, 1.0, arm.fk(start)) for target in targets]
    assert not np.allclose(MODEL.predict(features[0]), MODEL.predict(features[1]))


def test_features_one_by_one() -> None:
    """Independent reference: every feature written out by index, for a left arm (x mirrored), and a batch."""
    arm = HumanArm(0.31, 0.25, 0.18, side="left")
    start = np.radians([-23.0, -39.0, -11.0, 67.0, -26.0, -19.0, 5.0])
    target = np.array([-0.2, 0.55, 0.15])
    hand = arm.fk(start)
    f = posture_features(start, target, arm.reach, -1.0, hand)
    g = [-target[0] / arm.reach, target[1] / arm.reach, target[2] / arm.reach]
    h = [-hand[0] / arm.reach, hand[1] / arm.reach, hand[2] / arm.reach]
    d = [g[k] - h[k] for k in range(3)]
    expected = [*start, *g, g[0] * g[0], g[0] * g[1], g[0] * g[2], g[1] * g[1], g[1] * g[2], g[2] * g[2],
                math.sqrt(sum(v * v for v in g)), *d, math.sqrt(sum(v * v for v in d))]  # fmt: skip
    expected += [start[i] * g[k] for i in range(7) for k in range(3)]
    assert f.shape == (N_FEATURES,) == (len(expected),)
    np.testing.assert_allclose(f, expected, rtol=1e-14, atol=1e-15)
    batch = posture_features(np.vstack([start, start]), np.vstack([target, target]), [arm.reach] * 2, [-1.0] * 2,
                             np.vstack([hand, hand]))  # fmt: skip
    np.testing.assert_allclose(batch, [f, f], rtol=0, atol=0)


def test_mirror_symmetry_and_determinism() -> None:
    right, left = HumanArm(side="right"), HumanArm(side="left")
    start = np.radians([-23.0, -39.0, -11.0, 67.0, -26.0, -19.0, 0.0])
    target = np.array([0.15, 0.6, 0.1])
    q_right = natural_posture(right, start, target, model=MODEL)
    q_left = natural_posture(left, start, target * [-1.0, 1.0, 1.0], model=MODEL)
    np.testing.assert_allclose(q_left, q_right, atol=1e-10)
    assert natural_posture(right, start, target, model=MODEL).tobytes() == q_right.tobytes()


def test_model_json_round_trip_and_malformed() -> None:
    data = json.loads(json.dumps(MODEL.as_dict()))
    again = PostureModel.from_dict(data)
    assert again == MODEL and again.as_dict() == MODEL.as_dict()
    with pytest.raises(ValueError, match="unknown field 'extra'"):
        PostureModel.from_dict({**data, "extra": 1})
    with pytest.raises(ValueError, match="missing field 'weights'"):
        PostureModel.from_dict({k: v for k, v in data.items() if k != "weights"})
    with pytest.raises(ValueError, match="weights must be > 0"):
        PostureModel.from_dict({**data, "weights": [1.0, 0.0, 1, 1, 1, 1, 1]})
    with pytest.raises(ValueError, match="intercept must have 7 entries"):
        PostureModel.from_dict({**data, "intercept": [0.0] * 6})


def test_bad_input() -> None:
    arm = HumanArm()
    start = np.radians([-23.0, -39.0, -11.0, 67.0, -26.0, -19.0, 0.0])
    target = np.array([0.1, 0.6, 0.1])
    with pytest.raises(ValueError, match="start must be finite"):
        natural_posture(arm, np.r_[np.nan, start[1:]], target, model=MODEL)
    with pytest.raises(ValueError, match="start must have length 7"):
        natural_posture(arm, start[:6], target, model=MODEL)
    with pytest.raises(ValueError, match="start breaks the limits"):
        natural_posture(arm, np.r_[3.0, start[1:]], target, model=MODEL)
    with pytest.raises(ValueError, match="hand_target must have length 3"):
        natural_posture(arm, start, target[:2], model=MODEL)
    with pytest.raises(ValueError, match="hand_target .* is beyond the reach"):
        natural_posture(arm, start, [0.0, 2.0, 0.0], model=MODEL)
    with pytest.raises(ValueError, match="supports mvreach.HumanArm"):
        natural_posture(object(), start, target, model=MODEL)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="model must be 'human' or a PostureModel"):
        natural_posture(arm, start, target, model=3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="model must be 'human' or a PostureModel"):
        natural_posture(arm, start, target, model="robot")
    with pytest.raises(ValueError, match="orientation must be a 3x3 rotation"):
        natural_posture(arm, start, target, np.eye(2), model=MODEL)


def test_shipped_model_or_a_clear_error() -> None:
    module.shipped_posture_model.cache_clear()
    try:
        model = module.shipped_posture_model()
    except LookupError as error:
        assert "no 'posture' entry" in str(error)
    else:
        assert isinstance(model, PostureModel)
