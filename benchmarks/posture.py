"""The ``posture`` rows of ``benchmarks/run.py``: :func:`mvreach.planning.natural_posture.natural_posture`.

The model is the shipped one (the ``"posture"`` entry of the human preset); without it, the model fitted on the
UE-ADL development set (``$MVREACH_UE_DATA``, default ``../shared/data/ue-adl`` beside the repository) if that
folder is present; else the rows are left out. The calls: the default right HumanArm (anatomical limits), 64
starts near the arm hanging at the side and 64 hand targets of forward and across reaches at 85-100 % of the arm's
length (the workspace the model was fitted on), one pair per call in turn, with and without a hand orientation;
and the model carried to the human URDF and the Panda (32 starts and targets halfway between the limits' centre
and random postures).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

DATA = Path(os.environ.get("MVREACH_UE_DATA", Path(__file__).resolve().parents[2] / "shared" / "data" / "ue-adl"))


def posture_model() -> object | None:
    """The shipped posture model, else one fitted on :data:`DATA`, else None."""
    from mvreach.planning.natural_posture import shipped_posture_model

    try:
        return shipped_posture_model()
    except LookupError:
        pass
    if not DATA.is_dir():
        return None
    from mvreach.human.posture_fit import fit_posture_model
    from mvreach.human.recordings import open_recordings
    from mvreach.human.usable import load_usable_trials

    recordings = open_recordings(DATA)
    trials, _ = load_usable_trials(recordings, recordings.trials)
    return fit_posture_model(trials)


def calls(count: int = 64) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``count`` (start posture, hand target, hand rotation) triples on the default right HumanArm."""
    from mvreach.arms.human import HumanArm

    arm = HumanArm()
    rng = np.random.default_rng(3)
    lower, upper = arm.limits.T
    rest = np.radians([-23.0, -39.0, -11.0, 67.0, -26.0, -19.0, 0.0])  # hand on the table (the data's mean start)
    forward = np.radians([-5.0, -8.0, -5.0, 3.0, -20.0, -20.0, 10.0])
    across = np.radians([15.0, -10.0, -5.0, 5.0, -25.0, -25.0, 10.0])
    out = []
    while len(out) < count:
        start = np.clip(rest + rng.normal(0.0, np.radians(8.0), 7), lower, upper)
        reach = (forward if len(out) % 2 else across) + rng.normal(0.0, np.radians(8.0), 7)
        pose = arm.fk_pose(np.clip(reach, lower, upper))
        if 0.85 <= np.linalg.norm(pose[:3, 3]) / arm.reach <= 1.0:
            out.append((start, pose[:3, 3].copy(), pose[:3, :3].copy()))
    return out


def posture_rows(timings: Callable[[Callable[[], object], int], tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """name -> (p50, p99) [s] of single natural_posture calls, measured with ``timings(function, repeats)``."""
    from mvreach.arms.human import HumanArm
    from mvreach.planning.natural_posture import natural_posture

    model = posture_model()
    if model is None:
        print(f"posture rows left out: no shipped posture model and no data at {DATA}", file=sys.stderr)
        return {}
    arm = HumanArm()
    pairs = calls()
    counter = iter(range(10**9))

    def position() -> object:
        start, target, _ = pairs[next(counter) % len(pairs)]
        return natural_posture(arm, start, target, model=model)  # type: ignore[arg-type]

    def posed() -> object:
        start, target, rotation = pairs[next(counter) % len(pairs)]
        return natural_posture(arm, start, target, rotation, model=model)  # type: ignore[arg-type]

    rows = {
        "natural_posture, 7-joint HumanArm, hand target": timings(position, 2000),
        "natural_posture, 7-joint HumanArm, hand target and orientation": timings(posed, 1000),
    }
    rows.update(transferred_rows(timings, model))
    return rows


def robot_calls(arm: object, count: int = 32) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` (start, hand target) pairs of a URDF arm: postures halfway from the limits' centre to random ones."""
    rng = np.random.default_rng(5)
    lower, upper = arm.limits.T  # type: ignore[attr-defined]
    centre = np.clip(np.zeros(len(lower)), lower, upper)
    return [
        (
            centre + 0.5 * (rng.uniform(lower, upper) - centre),
            arm.fk(centre + 0.6 * (rng.uniform(lower, upper) - centre)),
        )  # type: ignore[attr-defined]
        for _ in range(count)
    ]


def transferred_rows(
    timings: Callable[[Callable[[], object], int], tuple[float, float]], model: object
) -> dict[str, tuple[float, float]]:
    """The model carried to the human URDF and the Panda (:mod:`mvreach.planning.posture_transfer`); none without
    the robots extra."""
    from mvreach._extras import MissingExtraError
    from mvreach.arms.robots import load_arm
    from mvreach.planning.natural_posture import natural_posture

    rows = {}
    for name in ("human_urdf", "panda"):
        try:
            arm = load_arm(name)
        except MissingExtraError:
            return rows
        pairs = robot_calls(arm)
        turns = iter(range(10**9))

        def call(arm: object = arm, pairs: list = pairs, turns: object = turns) -> object:
            start, target = pairs[next(turns) % len(pairs)]  # type: ignore[call-overload]
            return natural_posture(arm, start, target, model=model)  # type: ignore[arg-type]

        rows[f"natural_posture, {name} (the model carried over), hand target"] = timings(call, 200)
    return rows
