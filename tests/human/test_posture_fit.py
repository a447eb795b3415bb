"""The posture fit: ridge against augmented least squares, deterministic in any order, fold isolation, the
target matters (synthetic and on the development set), bad input."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from references.human import DATA, joint_minimum_jerk, make_dataset, synthetic_trial

from mvreach.arms.human import HumanArm
from mvreach.arms.ik import solve_ik
from mvreach.human import posture_fit
from mvreach.human.layouts import TrialId
from mvreach.human.posture_fit import fit_posture_folder, fit_posture_model, trial_examples
from mvreach.planning.natural_posture import N_FEATURES, PostureModel, natural_posture

TABLE = np.radians([-23.0, -39.0, -11.0, 67.0, -26.0, -19.0, 0.0])
REACH = np.radians([4.0, -9.0, -5.0, 4.0, -23.0, -23.0, 10.0])


def synthetic_trials(people: tuple[str, ...] = ("P01", "P02", "P03", "P04"), per_person: int = 12) -> list:
    """Trials whose end posture follows the target: the end's shoulder angles swing with the target direction."""
    rng = np.random.default_rng(7)
    base = synthetic_trial(joint_minimum_jerk())
    trials = []
    for k, person in enumerate(people):
        upper, fore, hand = 0.30 + 0.01 * k, 0.24 + 0.01 * k, 0.17
        for r in range(per_person):
            side = "R" if r % 2 else "L"
            start = TABLE + rng.normal(0.0, 0.1, 7)
            swing = rng.uniform(-0.6, 0.6)
            end = REACH + np.array([swing, 0.3 * swing, -0.5 * swing, 0.0, 0.4 * swing, 0.0, 0.0])
            end = end + rng.normal(0.0, 0.02, 7)
            name = f"{person}F{side}{r}"
            trials.append(
                replace(
                    base,
                    id=TrialId(name, person, "F", side, r),
                    q=np.vstack([start, end]),
                    upper_arm=upper,
                    forearm=fore,
                    hand_length=hand,
                )  # fmt: skip
            )
    return trials


TRIALS = synthetic_trials()


def test_ridge_against_augmented_least_squares() -> None:
    examples = trial_examples(TRIALS)
    x, y = examples.features, examples.ends
    penalty = (1.0, 100.0, 10.0, 3.0, 30.0)
    mean, scale, coefficients, intercept = posture_fit._ridge(x, y, penalty)
    z = (x - x.mean(0)) / np.where(x.std(0) > 1e-12, x.std(0), 1.0)
    for j in range(7):
        root = np.full(x.shape[1], np.sqrt(penalty[2]))
        root[:7] = np.sqrt(penalty[1])
        root[j] = np.sqrt(penalty[0])
        root[17:21] = np.sqrt(penalty[2] * penalty[3])  # the displacement and its length
        root[21:] = np.sqrt(penalty[2] * penalty[4])  # start x target
        design = np.vstack([z, np.diag(root)])  # independent: ridge as an augmented least-squares problem
        wanted = np.r_[y[:, j] - y[:, j].mean(), np.zeros(x.shape[1])]
        reference = np.linalg.lstsq(design, wanted, rcond=None)[0]
        np.testing.assert_allclose(coefficients[:, j], reference, atol=1e-9)
    np.testing.assert_allclose(intercept, y.mean(0), atol=1e-15)


def test_deterministic_in_any_order() -> None:
    first = fit_posture_model(TRIALS)
    second = fit_posture_model(list(reversed(TRIALS)))
    assert first.as_dict() == second.as_dict()
    assert PostureModel.from_dict(first.as_dict()) == first


def test_fold_isolation() -> None:
    """A fit sees only the trials it is given: a fold's model does not change when the other participants'
    trials change, and it records the participants it saw."""
    train = [t for t in TRIALS if t.id.participant in ("P01", "P02", "P03")]
    model = fit_posture_model(train)
    assert model.provenance["participants"] == ["P01", "P02", "P03"] and model.provenance["n_trials"] == len(train)
    changed = [replace(t, q=t.q + 0.3) for t in TRIALS if t.id.participant == "P04"]
    assert fit_posture_model(train).as_dict() == model.as_dict()
    assert fit_posture_model(train + changed).as_dict() != model.as_dict()


def test_weights_are_the_inverse_held_out_errors() -> None:
    model = fit_posture_model(TRIALS)
    examples = trial_examples(TRIALS)
    groups = np.array(examples.people)
    squared = np.zeros(7)
    for person in sorted(set(examples.people)):  # the held-out errors again, by prediction through the model
        test = groups == person
        fold = fit_posture_model([t for t in TRIALS if t.id.participant != person])
        unclipped = (-1e9,) * N_FEATURES, (1e9,) * N_FEATURES  # no clipping, like the fit's
        fold = replace(fold, feature_low=unclipped[0], feature_high=unclipped[1])
        squared += np.sum((fold.predict(examples.features[test]) - examples.ends[test]) ** 2, axis=0)
    inverse = 1.0 / (squared / len(TRIALS))
    np.testing.assert_allclose(model.weights, inverse / inverse.mean(), rtol=1e-9)
    assert np.mean(model.weights) == pytest.approx(1.0)


def test_a_model_that_ignores_the_target_does_worse() -> None:
    train = [t for t in TRIALS if t.id.participant != "P04"]
    test = [t for t in TRIALS if t.id.participant == "P04"]
    model = fit_posture_model(train)
    coefficients = np.array(model.coefficients)
    coefficients[7:] = 0.0  # no target features
    blind = replace(model, coefficients=tuple(tuple(row) for row in coefficients))
    examples = trial_examples(test)
    errors = [np.sqrt(np.mean((m.predict(examples.features) - examples.ends) ** 2)) for m in (model, blind)]
    assert errors[0] < 0.5 * errors[1]


def test_fit_of_a_folder_equals_the_fit_of_its_trials(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from mvreach.human.recordings import open_recordings
    from mvreach.human.usable import load_usable_trials

    people = {"SUB01": (1.7, 320.0, 250.0), "SUB02": (1.6, 300.0, 240.0)}
    root = make_dataset(tmp_path, people, ["SUB01FR1", "SUB01AL2", "SUB02FR1", "SUB02AR1"])
    model = fit_posture_folder(root)
    recordings = open_recordings(root)
    trials, _ = load_usable_trials(recordings, recordings.trials)
    expected = fit_posture_model(trials, data=root.name)
    assert model == expected and model.provenance["trials_left_out"] == []
    assert model.provenance["n_trials"] == 4 and model.provenance["data"] == root.name


def test_bad_input() -> None:
    with pytest.raises(ValueError, match="at least 2 participants"):
        fit_posture_model([t for t in TRIALS if t.id.participant == "P01"])
    with pytest.raises(ValueError, match="own must be a non-empty sequence"):
        fit_posture_model(TRIALS, own=())
    with pytest.raises(ValueError, match="target must be a non-empty sequence"):
        fit_posture_model(TRIALS, target=(1.0, -1.0))
    with pytest.raises(ValueError, match="cross must be a non-empty sequence"):
        fit_posture_model(TRIALS, cross=(math.nan,))
    with pytest.raises(ValueError, match="must not repeat a trial"):
        fit_posture_model(TRIALS + TRIALS[:1])


@pytest.fixture(scope="module")
def real_trials() -> list:
    from mvreach.human.recordings import open_recordings
    from mvreach.human.usable import load_usable_trials

    recordings = open_recordings(DATA)
    trials, _ = load_usable_trials(recordings, recordings.trials)
    return trials


@pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
def test_on_held_out_participants_of_the_development_set(real_trials: list) -> None:
    """Fitted on ADL001-006, on ADL007-008 (the last fold of validate-human's four): within 6 deg (median),
    better than the nearest IK and than the model without its target features; every hand on its target."""
    test = ("ADL007", "ADL008")
    model = fit_posture_model([t for t in real_trials if t.id.participant not in test])
    coefficients = np.array(model.coefficients)
    coefficients[7:] = 0.0
    blind = replace(model, coefficients=tuple(tuple(row) for row in coefficients))
    errors: dict[str, list[float]] = {"model": [], "blind": [], "nearest": []}
    for trial in (t for t in real_trials if t.id.participant in test):
        arm: HumanArm = trial.arm()
        target = arm.fk(trial.q[-1])
        postures = {
            "model": natural_posture(arm, trial.q[0], target, model=model),
            "blind": natural_posture(arm, trial.q[0], target, model=blind),
            "nearest": solve_ik(arm, target, trial.q[0]),
        }
        for name, q in postures.items():
            assert np.linalg.norm(arm.fk(q) - target) <= 1e-6
            errors[name].append(float(np.degrees(np.sqrt(np.mean((q - trial.q[-1]) ** 2)))))
    medians = {name: float(np.median(values)) for name, values in errors.items()}
    assert medians["model"] <= 6.0
    assert medians["model"] < medians["nearest"] - 3.0 and medians["model"] < medians["blind"]
