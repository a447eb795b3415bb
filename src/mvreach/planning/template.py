"""The posture-independent part of a :class:`~mvreach.planning.problem.ReachProblem`, kept for the same arguments.

A robot that replans toward new goals calls :func:`mvreach.reach` (or builds a
:class:`~mvreach.planning.controller.ReachController`) with the same preset, arm, rate and settings every time:
only the postures change. Most of what :meth:`ReachProblem.resolve` works out does not depend on them: the
preset, the limits, the settings and their checks, the joint names. A :class:`ProblemTemplate` keeps those
results, by the arguments other than the postures (:func:`template_key`), so that the resolver applies only the
rules that read the postures: the postures themselves (their checks, inverse kinematics for a hand goal), the
natural duration of a preset, ``sigma="auto"``, the timing rule.

A template is kept only where nothing it holds depends on the postures but through their shape: without limits
(given or the arm's: the fixed-sigma search interval reads the amplitude), and for settings given as plain
numbers or strings (arrays are not keys). The arm and a :class:`~mvreach.planning.preset.Preset` are keyed by
identity: both are frozen values. Its results are the resolver's own, so a problem from a template equals,
number for number, the problem resolved afresh (tests/planning/test_template.py).
"""

from __future__ import annotations

import operator
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mvreach._recent import Recent
from mvreach.arms.protocols import Arm
from mvreach.core.rollout import Rollout
from mvreach.planning.preset import SHIPPED_PRESETS, Preset
from mvreach.planning.rules import SettleRule

__all__ = ["RECENT_TEMPLATES", "ProblemTemplate", "template_key"]


@dataclass(frozen=True, eq=False)
class ProblemTemplate:
    """What :meth:`~mvreach.planning.problem.ReachProblem.resolve` found for one set of arguments, but for the
    postures.

    Attributes
    ----------
    arm : Arm or None
        The arm, keyed by identity (held, so that its identity stays its own).
    preset_argument : str, Preset or None
        The ``preset`` argument (a Preset is keyed by identity).
    preset : Preset or None
        The preset, loaded.
    shape : tuple of int
        The shape (B, n) of the broadcast postures, and ``batched``: a template serves postures of this shape.
    batched : bool
        Whether the caller gave a batch.
    duration : float or None
        The checked fixed movement time t_f [s]; None where it is the preset's natural duration (per posture).
    origins : dict of str to str
        Where sigma, weights and lag come from (:func:`~mvreach.planning.resolve.resolve_settings`); sigma from
        ``"auto"`` reads the postures (:func:`~mvreach.planning.resolve.auto_sigma`), the rest does not.
    settle : SettleRule
        The settling rule of the problem.
    rollout : Rollout
        A problem's core part with the checked settings (:meth:`~mvreach.core.rollout.Rollout.with_postures`
        serves other postures from it, :meth:`~mvreach.core.rollout.Rollout.with_sigma` other postures with
        their own sigma).
    """

    arm: Arm | None
    preset_argument: str | Preset | None
    preset: Preset | None
    shape: tuple[int, ...]
    batched: bool
    duration: float | None
    origins: Mapping[str, str]
    settle: SettleRule
    rollout: Rollout

    def serves(self, arm: Any, preset: Any, shape: tuple[int, ...], batched: bool) -> bool:
        """True for this arm and preset (the same objects) and postures of this shape."""
        same_preset = preset is self.preset_argument or type(preset) is str and preset == self.preset_argument
        return arm is self.arm and same_preset and shape == self.shape and batched == self.batched


def template_key(plain: tuple[Any, ...], arm: Any, preset: Any) -> tuple[Any, ...] | None:
    """The key of the arguments of :meth:`ReachProblem.resolve` other than the postures, or None where no template
    is kept: ``plain`` each None, a bool, an int, a float or a string (an array or a list of numbers: its values
    are not a key), ``preset`` None, a shipped preset's name or a Preset (not a file, which may change), ``arm``
    any. Floats by their exact bits (``float.hex``: -0.0 is not 0.0), the arm and a Preset by identity (the
    template holds them, :meth:`ProblemTemplate.serves`).

    The same objects as the last call's (a loop's arguments, reach's defaults) give the last call's key at once:
    ``plain``'s values are immutable where a key is made (an array gives None whatever it holds)."""
    last = _LAST_KEY[0]
    if last is not None and last[1] is arm and last[2] is preset and len(plain) == len(last[0]):
        if all(map(operator.is_, plain, last[0])):
            return last[3]
    key = _key_of(plain, arm, preset)
    _LAST_KEY[0] = (plain, arm, preset, key)
    return key


#: The last call of :func:`template_key`: (plain, arm, preset, its key), replaced whole (safe across threads).
_LAST_KEY: list[tuple[tuple[Any, ...], Any, Any, tuple[Any, ...] | None] | None] = [None]


def _key_of(plain: tuple[Any, ...], arm: Any, preset: Any) -> tuple[Any, ...] | None:
    """:func:`template_key`, made from the values."""
    key: list[Any] = []
    for value in plain:
        kind = type(value)
        if value is None or kind is bool or kind is int or kind is str:
            key.append((kind, value))
        elif isinstance(value, float):  # a numpy float64 too, apart from a float (the key holds the type)
            key.append((kind, float(value).hex()))
        else:
            return None
    if preset is None or isinstance(preset, Preset):
        key.append(id(preset))
    elif type(preset) is str and preset in SHIPPED_PRESETS:
        key.append(preset)
    else:
        return None
    key.append(id(arm))
    return tuple(key)


#: Templates of recent arguments (a replanning loop's, a controller's): a few at a time.
RECENT_TEMPLATES: Recent[tuple[Any, ...], ProblemTemplate] = Recent(16)
