"""The movement sets of the comparison: Todorov & Li's centre-out reaches and the paper's planar layout.

* :func:`centre_out` (``"centre_out"``): the eight centre-out reaches of Todorov & Li's two-link workspace
  (Todorov & Li 2005, the reaching figure: a centre in front of the body, eight targets on a circle around it).
  Taken here: the Li-Todorov arm's links ``l1 = 0.30 m``, ``l2 = 0.33 m``
  (:data:`mvreach.evaluation.two_link.LI_TODOROV`), the centre at hand position ``(0, 0.45) m`` from the shoulder
  (x to the right, y forward), targets ``centre + 0.10 m (cos a, sin a)`` for ``a = 0, 45, ..., 315 deg``, a
  total time ``T = 0.45 s`` (their reaches last 0.35-0.5 s), elbow-flexed postures.
* :func:`paper_planar` (``"paper_planar"``): the paper's five planar movements T2->T5, T5->T3, T3->T1, T1->T4,
  T4->T5 on the 0.35/0.35 m arm, exactly the layout ``mvreach reproduce`` uses
  (:mod:`mvreach.evaluation.paper_layout`), each in a total time T of the paper's t_f, 0.8 s.

* :func:`ue_adl` (``"ue_adl"``, only when a data folder is given: ``mvreach compare --ue-adl DIR``): the
  first repetition of every participant, task and side of the UE-ADL recordings, on a HumanArm sized to the
  participant (:func:`mvreach.evaluation.recorded.recorded_movement`), from the first to the last recorded posture
  over the recorded time; the recording itself (the forward kinematics of its angles on that arm, like every
  model's hand path: :meth:`~mvreach.evaluation.movement.Recording.kinematic_hand`) is the row
  ``human_recorded``. The two-link models (iLQG, Harris-Wolpert) do not plan these.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import mvreach.evaluation.paper_layout as layout
from mvreach.arms import PlanarArm
from mvreach.evaluation.movement import Movement
from mvreach.evaluation.recorded import recorded_movement
from mvreach.evaluation.two_link import LI_TODOROV
from mvreach.human.recordings import open_recordings
from mvreach.human.usable import load_usable_trials

__all__ = [
    "CENTRE",
    "CENTRE_OUT_DURATION",
    "CENTRE_OUT_TOTAL_TIME",
    "RADIUS",
    "RecordedSet",
    "centre_out",
    "load_ue_adl",
    "movement_sets",
    "paper_planar",
    "ue_adl",
]

#: Centre of the centre-out reaches [m], hand position from the shoulder.
CENTRE = (0.0, 0.45)
#: Distance of the eight targets from the centre [m].
RADIUS = 0.10
#: Total time T of the centre-out reaches [s] (``CENTRE_OUT_DURATION``: its older name).
CENTRE_OUT_TOTAL_TIME = 0.45
CENTRE_OUT_DURATION = CENTRE_OUT_TOTAL_TIME


def li_todorov_arm() -> PlanarArm:
    """The kinematic chain of the Li-Todorov arm (0.30 / 0.33 m, :data:`mvreach.evaluation.two_link.LI_TODOROV`)."""
    return PlanarArm(np.asarray(LI_TODOROV.lengths, dtype=float).copy())


def centre_out(total_time: float = CENTRE_OUT_TOTAL_TIME) -> tuple[Movement, ...]:
    """The eight centre-out reaches, named ``"out_000"`` ... ``"out_315"`` by their direction [deg].

    Parameters
    ----------
    total_time : float
        Total time T [s] of every reach.

    Returns
    -------
    tuple of Movement
        Eight movements from the centre posture to the goal postures.
    """
    arm = li_todorov_arm()
    centre = np.array(CENTRE)
    start = layout.two_link_posture(arm, centre)
    movements = []
    for degrees in range(0, 360, 45):
        angle = np.deg2rad(degrees)
        goal_hand = centre + RADIUS * np.array([np.cos(angle), np.sin(angle)])
        goal = layout.two_link_posture(arm, goal_hand)
        movements.append(Movement(f"out_{degrees:03d}", arm, start.copy(), goal, float(total_time)))
    return tuple(movements)


def paper_planar() -> tuple[Movement, ...]:
    """The paper's five planar movements (section 4.1), named ``"T2-T5"`` etc."""
    arm = layout.planar_arm()
    movements = []
    for start_name, goal_name in layout.MOVEMENTS:
        start, goal = layout.movement_postures(arm, start_name, goal_name)
        movements.append(Movement(f"{start_name}-{goal_name}", arm, start, goal, float(layout.DURATION)))
    return tuple(movements)


@dataclass(frozen=True)
class RecordedSet:
    """The movements of the recorded trials (:func:`load_ue_adl`) and ``skipped``, ``"<trial>: <reason>"`` for
    each trial of the repetition that is not usable (:mod:`mvreach.human.usable`)."""

    movements: tuple[Movement, ...]
    skipped: tuple[str, ...] = ()


def ue_adl(root: str | Path, repetition: int = 1) -> tuple[Movement, ...]:
    """The UE-ADL trials of repetition ``repetition`` in the folder ``root`` (either layout), with their recording.

    Only usable trials (:mod:`mvreach.human.usable`, the rule of ``validate-human``) are kept;
    :func:`load_ue_adl` also says which were left out and why.
    """
    return load_ue_adl(root, repetition).movements


def load_ue_adl(root: str | Path, repetition: int = 1) -> RecordedSet:
    """:func:`ue_adl` with the trials left out; ``ValueError`` naming ``root`` if none of the repetition is usable."""
    recordings = open_recordings(root)
    chosen = [trial_id for trial_id in recordings.trials if trial_id.repetition == repetition]
    trials, skipped = load_usable_trials(recordings, chosen)
    if not trials:
        shown = f" (first: {skipped[0]})" if skipped else ""
        raise ValueError(f"{root}: none of its {len(chosen)} trials of repetition {repetition} is usable{shown}")
    return RecordedSet(tuple(recorded_movement(trial, trial.arm()) for trial in trials), tuple(skipped))


def movement_sets(ue_adl_root: str | Path | None = None) -> dict[str, tuple[Movement, ...]]:
    """Every movement set by name: ``{"centre_out": ..., "paper_planar": ...}``, and ``"ue_adl"`` when
    ``ue_adl_root`` names a UE-ADL folder."""
    sets = {"centre_out": centre_out(), "paper_planar": paper_planar()}
    if ue_adl_root is not None:
        sets["ue_adl"] = ue_adl(ue_adl_root)
    return sets
