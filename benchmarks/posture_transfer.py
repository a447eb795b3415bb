"""The human posture model on other arms: elbow swivel errors on the UE-ADL development set, and the call's time.

Run ``python benchmarks/posture_transfer.py [DATA]`` (default ``$MVREACH_UE_DATA`` or ``../shared/data/ue-adl``
beside the repository). Each recorded reach is carried to the arm (:mod:`mvreach.evaluation.swivel_transfer`):
its start hand and elbow give the arm a start posture, its end hand a target, and the end posture's elbow swivel
is compared with the recorded end's. ``natural`` is :func:`mvreach.natural_posture` with a posture model fitted
without the trial's participants (four participant folds, as ``validate-human --from-hand``); ``nearest`` is
:func:`mvreach.arms.ik.solve_ik` from the start. The HumanArm row is the arm the model is fitted in. The
timing is one ``natural_posture`` call with the shipped model, p50 / p99 over the trials' starts and targets.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

DATA = Path(os.environ.get("MVREACH_UE_DATA", Path(__file__).resolve().parents[2] / "shared" / "data" / "ue-adl"))
ARMS = ("human", "human_urdf", "panda")


def main(data: Path = DATA) -> None:
    from mvreach.arms.robots import load_arm
    from mvreach.evaluation.swivel_transfer import swivel_errors
    from mvreach.evaluation.validation import participant_folds
    from mvreach.human.posture_fit import fit_posture_model
    from mvreach.human.recordings import open_recordings
    from mvreach.human.usable import load_usable_trials
    from mvreach.planning.natural_posture import natural_posture

    recordings = open_recordings(data)
    trials, _ = load_usable_trials(recordings, recordings.trials)
    people = sorted({trial.id.participant for trial in trials})
    models = {}
    for test in participant_folds(people, 4):
        fitted = fit_posture_model([trial for trial in trials if trial.id.participant not in test])
        models.update(dict.fromkeys(test, fitted))
    print(f"{len(trials)} trials of {len(people)} participants ({data})")
    print(
        "| arm | trials | swivel error, natural (median, p90) [deg] | nearest IK [deg] "
        "| natural_posture p50 / p99 [ms] |"
    )
    print("|---|---|---|---|---|")
    for name in ARMS:
        arm = load_arm(name)
        errors = swivel_errors(trials, arm, lambda trial: models[trial.id.participant])
        times = []
        for start, target in _calls(arm, trials):
            began = time.perf_counter()
            natural_posture(arm, start, target)
            times.append(time.perf_counter() - began)
        p50, p99 = np.percentile(times, [50, 99]) * 1e3
        nat, near = errors.natural, errors.nearest
        print(
            f"| {name} | {len(nat)} (skipped {len(errors.skipped)}) "
            f"| {np.median(nat):.1f}, {np.percentile(nat, 90):.1f} "
            f"| {np.median(near):.1f}, {np.percentile(near, 90):.1f} | {p50:.2f} / {p99:.2f} |"
        )


def _calls(arm: object, trials: list) -> list[tuple[np.ndarray, np.ndarray]]:
    """(start, target) pairs of the arm: its starts and targets of :func:`swivel_errors`, taken from the trials."""
    from mvreach.evaluation.swivel_transfer import carried_reach

    pairs = []
    for trial in trials:
        try:
            start, target, _ = carried_reach(arm, trial)
        except ValueError:
            continue
        pairs.append((start, target))
    return pairs


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else DATA)
