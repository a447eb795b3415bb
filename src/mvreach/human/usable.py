"""Which recorded trials can be compared with models: the one rule of ``validate-human``, ``compare --ue-adl``
and ``fit-preset``.

A trial is usable if it loads (:meth:`mvreach.human.recordings.Recordings.load`: its files exist and are well formed,
its angles within :data:`~mvreach.human.recordings.MAX_RECORDED_ANGLE_DEG`) and it is a reach: the hand ends at
least :data:`MIN_REACH_DISTANCE` from where it started, both in the recording (the fingertip marker) and by the
forward kinematics of the first and last recorded postures on the trial's arm, which are the start and the goal
of every model. A trial whose posture never changes gives the models nothing to plan, and the path measures,
taken relative to the start-to-end chord, are undefined for it.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from mvreach.human.recordings import Recordings, Trial, TrialId

__all__ = ["MIN_REACH_DISTANCE", "check_reach", "load_usable", "load_usable_trials"]

#: Smallest distance [m] between a trial's first and last hand positions that makes it a reach. The reaches of
#: the UE-ADL development set (160 trials) cover at least 9.3 cm recorded and 12 cm by forward kinematics;
#: Vicon marker noise is below a millimetre. A centimetre is ten times that noise and a ninth of the
#: shortest reach.
MIN_REACH_DISTANCE = 0.01


def check_reach(trial: Trial) -> None:
    """``ValueError`` if ``trial`` is not a reach (see the module docstring); the message says which distance,
    recorded or by forward kinematics, is below :data:`MIN_REACH_DISTANCE`."""
    ends = np.asarray(trial.arm().fk(trial.q[[0, -1]]))
    planned = float(np.linalg.norm(ends[1] - ends[0]))
    recorded = float(np.linalg.norm(trial.hand[-1] - trial.hand[0]))
    measured = {"recorded fingertip": recorded, "forward kinematics of the first and last postures": planned}
    short = [f"{what}: {distance:.3g} m" for what, distance in measured.items() if distance < MIN_REACH_DISTANCE]
    if short:
        raise ValueError(
            f"not a reach: the hand ends within {MIN_REACH_DISTANCE:g} m of where it started ({'; '.join(short)})"
        )


def load_usable(recordings: Recordings, trial: TrialId | str) -> Trial:
    """Load ``trial`` of ``recordings`` (:meth:`~mvreach.human.recordings.Recordings.load`) and check that it is a reach
    (:func:`check_reach`); ``ValueError`` / ``FileNotFoundError`` say why it is not usable."""
    loaded = recordings.load(trial)
    check_reach(loaded)
    return loaded


def load_usable_trials(recordings: Recordings, trials: Iterable[TrialId]) -> tuple[list[Trial], list[str]]:
    """The usable ones of ``trials`` (:func:`load_usable`), in order, and ``"<name>: <reason>"`` for each left out."""
    usable, skipped = [], []
    for trial_id in trials:
        try:
            usable.append(load_usable(recordings, trial_id))
        except (ValueError, FileNotFoundError) as error:
            skipped.append(f"{trial_id.name}: {error}")
    return usable, skipped
