"""Presets: every parameter of the feedback law fitted to recorded human reaches, in one file with its provenance.

A :class:`Preset` turns a start, a goal and a duration into the remaining arguments of :func:`mvreach.reach`:
variance scale factors per joint group, the terminal weights D, the smooth-onset lag and the split of a
recorded duration T into movement time and settling phase. ``load_preset("human")`` gives the one shipped
with the package (``mvreach/data/preset_human.json``, fitted by ``mvreach fit-preset`` on the UE-ADL
development set, see :mod:`mvreach.human.fit`).

Parameters (all fitted)
-----------------------
* Three sigma groups: ``shoulder`` (q1-q3 of :class:`~mvreach.arms.human.HumanArm`, or an arm's
  ``shoulder_joints``), ``elbow`` (q4, ``elbow_joint``) and ``distal`` (the remaining joints: forearm rotation
  and the wrist). Why these groups: in the UE-ADL recordings the shoulder leads and the elbow lags (median
  speed peaks at 0.37 and 0.51 of T; the elbow has covered only a tenth of its way at 0.3 T, the shoulder
  flexion a third), a smaller sigma moves a joint earlier, and one common sigma cannot do both. Fitting one
  sigma per joint with the other parameters held at the shipped values gives 0.11, 0.16, 0.10 for q1-q3,
  0.33 for the elbow and 0.72, 0.40, 0.45 for q5-q7, and lowers the fit objective by only 2 % against the
  three groups; three groups keep that order with fewer values to fit, and map onto any arm that declares
  its shoulder and elbow joints.
* ``velocity_weight``: d_{n+i} / d_i, the same for every joint (position weights d_i = 1).
* ``lag`` [s] >= 0: first-order lag between the law's command and the joint acceleration (0: the original
  law). With ``lag > 0`` the acceleration weights are ``acceleration_factor * velocity_weight * lag**2``;
  :meth:`Preset.weights` then always gives all 3n weights, so a preset never depends on the default that
  :func:`mvreach.reach` applies to 2n weights with a lag.
* ``settle_fraction`` f in [0, 1): the share of a recorded duration T given to the settling phase, so that
  the movement time is ``t_f = (1 - f) T`` and the settling time ``T_s = f T``.
* ``posture`` (optional): the human posture model of a hand target
  (:class:`~mvreach.planning.posture_model.PostureModel`, :func:`mvreach.natural_posture`): the goal posture
  :func:`mvreach.reach` gives ``goal_hand`` with this preset, ``posture="human"``.
* ``duration`` (optional): the natural whole time T of a movement
  (:class:`~mvreach.planning.natural_duration.DurationModel`): what :func:`mvreach.reach` plans with this preset
  when neither a duration nor limits are given.

``provenance`` records where the values come from (participants, command line, package version, objective
and its value, date); it is carried along but takes no part in comparisons (``==``).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._checks import MIN_SETTLE_RATIO, FloatArray, count, file_path, real_scalar
from mvreach._recent import Recent
from mvreach.arms.protocols import Arm, anatomical_layout
from mvreach.core.rollout import PAPER_SETTLE_FRACTION
from mvreach.core.weights import check_weights
from mvreach.planning.natural_duration import DurationModel
from mvreach.planning.posture_model import PostureModel
from mvreach.planning.rules import SettleRule

#: Joint groups that share a sigma, in order.
GROUPS: tuple[str, ...] = ("shoulder", "elbow", "distal")
#: Presets shipped with the package: name -> file in ``mvreach/data``.
SHIPPED_PRESETS: dict[str, str] = {"human": "preset_human.json"}
#: Value of the ``format`` field of a preset file.
FILE_FORMAT = "mvreach-preset"
#: Joints of the groups on a 7-joint arm without declared ones (the HumanArm layout).
HUMAN_SHOULDER_JOINTS: tuple[int, ...] = (0, 1, 2)
HUMAN_ELBOW_JOINT = 3
_FIELDS = ("sigma", "velocity_weight", "acceleration_factor", "lag", "settle_fraction")


def _number(name: str, value: object, low: float, high: float = math.inf, low_open: bool = True) -> float:
    """A finite real number in (low, high) (or [low, high) with ``low_open=False``): ``TypeError`` naming it for
    a non-number (bools included), ``ValueError`` out of range (:func:`mvreach._checks.real_scalar`)."""
    try:
        number = real_scalar(name, value)
    except ValueError:
        raise ValueError(f"{name} must be a number in {_interval(low, high, low_open)}, got {value!r}") from None
    if number < low or (low_open and number == low) or number >= high:
        raise ValueError(f"{name} must be a number in {_interval(low, high, low_open)}, got {number!r}")
    return number


def _interval(low: float, high: float, low_open: bool) -> str:
    """The accepted interval of :func:`_number`, for its messages (written only for them: 0.5 us a call)."""
    return f"{'(' if low_open else '['}{low:g}, {high:g})"


def _joint_index(name: str, value: object) -> int:
    """A joint index >= 0 (int or numpy integer)."""
    return count(name, value, minimum=0)


#: The preset's own part of a problem (nothing overridden), per preset (by identity) and arm layout.
_OWN_PARTS: Recent[tuple[int, tuple[Any, ...]], tuple[Any, PresetPart]] = Recent(64)


def _plain_layout(n_joints: object, shoulder_joints: object, elbow_joint: object) -> tuple[Any, ...] | None:
    """The cache key of an arm layout given as plain ints (a tuple or list of them for the shoulder), or None for
    anything else: such arguments are checked every time (and the first check of plain ones ran before they were
    remembered)."""
    if type(n_joints) is not int or not (elbow_joint is None or type(elbow_joint) is int):  # not bool, float, numpy
        return None
    if shoulder_joints is None:
        return (n_joints, None, elbow_joint)
    if not isinstance(shoulder_joints, tuple | list) or not all(type(j) is int for j in shoulder_joints):
        return None
    return (n_joints, tuple(shoulder_joints), elbow_joint)


@dataclass(frozen=True)
class Preset:
    """Parameters of :func:`mvreach.reach` fitted to human reaches (see the module docstring).

    Attributes
    ----------
    shoulder_sigma, elbow_sigma, distal_sigma : float
        Variance scale factors > 0 of the three joint groups (eq. 39).
    velocity_weight : float
        Velocity weight of D relative to the position weight, d_{n+i} / d_i > 0.
    acceleration_factor : float
        Acceleration weights of D = ``acceleration_factor * velocity_weight * lag**2`` (> 0; used if lag > 0).
    lag : float
        First-order lag [s] >= 0 between command and joint acceleration (0 = the original law).
    settle_fraction : float
        Share f in [0, 1) of a recorded duration T given to settling: ``t_f = (1 - f) T``, ``T_s = f T``; 0 or
        at least :data:`mvreach._checks.MIN_SETTLE_RATIO` (1e-6), as reach() refuses shorter settling phases.
    posture : PostureModel or None
        The human posture model of a hand target (``reach(goal_hand=..., posture="human")``), if fitted.
    duration : DurationModel or None
        The natural whole time T [s] of a movement (``reach`` without duration and limits), if fitted.
    provenance : dict
        Where the values come from (not compared by ``==``).
    """

    shoulder_sigma: float
    elbow_sigma: float
    distal_sigma: float
    velocity_weight: float
    acceleration_factor: float = 1.0
    lag: float = 0.0
    settle_fraction: float = PAPER_SETTLE_FRACTION
    posture: PostureModel | None = None
    duration: DurationModel | None = None
    provenance: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        for group in GROUPS:
            name = f"{group}_sigma"
            object.__setattr__(self, name, _number(name, getattr(self, name), 0.0))
        for name in ("velocity_weight", "acceleration_factor"):
            object.__setattr__(self, name, _number(name, getattr(self, name), 0.0))
        object.__setattr__(self, "lag", _number("lag", self.lag, 0.0, low_open=False))
        fraction = _number("settle_fraction", self.settle_fraction, 0.0, 1.0, low_open=False)
        if 0.0 < fraction < MIN_SETTLE_RATIO:  # settle = duration f / (1 - f) >= MIN_SETTLE_RATIO x duration
            raise ValueError(
                f"settle_fraction must be 0 or at least {MIN_SETTLE_RATIO:g} (a shorter settling phase is too "
                f"abrupt to compute: see mvreach._checks.MIN_SETTLE_RATIO), got {fraction!r}"
            )
        object.__setattr__(self, "settle_fraction", fraction)
        if self.lag > 0.0:  # the acceleration weights must pass the rule reach applies to every weight
            try:
                check_weights(self.weights(1), 1, lag=np.array([self.lag]))
            except ValueError as error:
                raise ValueError(
                    "acceleration_factor x velocity_weight x lag^2 (the acceleration weights of D) must be finite, got "
                    f"{self.acceleration_factor!r} x {self.velocity_weight!r} x {self.lag!r}^2 ({error})"
                ) from None
        for name, kind in (("posture", PostureModel), ("duration", DurationModel)):
            if getattr(self, name) is not None and not isinstance(getattr(self, name), kind):
                raise TypeError(f"{name} must be a {kind.__name__} or None, got {type(getattr(self, name)).__name__}")
        if not isinstance(self.provenance, Mapping):
            raise TypeError(f"provenance must be a dict, got {type(self.provenance).__name__}")
        object.__setattr__(self, "provenance", dict(self.provenance))

    @property
    def group_sigma(self) -> dict[str, float]:
        """Sigma per group, ``{"shoulder": .., "elbow": .., "distal": ..}``."""
        return {group: getattr(self, f"{group}_sigma") for group in GROUPS}

    def groups(
        self, n_joints: int, shoulder_joints: Sequence[int] | None = None, elbow_joint: int | None = None
    ) -> dict[str, tuple[int, ...]]:
        """Joint indices of each group on an arm of ``n_joints`` joints.

        Parameters
        ----------
        n_joints : int
            Number of joints n >= 2.
        shoulder_joints : sequence of int, optional
            The arm's shoulder joints (an arm's ``shoulder_joints`` attribute). Without them and
            ``elbow_joint``, a 7-joint arm is taken to have the HumanArm layout (shoulder q1-q3, elbow q4);
            other joint counts raise ``ValueError``: the groups are only defined where the shoulder and the
            elbow are known.
        elbow_joint : int, optional
            The arm's elbow joint (``elbow_joint``).
        """
        n_joints = count("n_joints", n_joints, minimum=2)
        if shoulder_joints is not None and (
            isinstance(shoulder_joints, str | bytes) or not isinstance(shoulder_joints, Sequence | np.ndarray)
        ):
            raise TypeError(
                f"shoulder_joints must be a sequence of joint indices, got {type(shoulder_joints).__name__}"
            )
        if shoulder_joints is None and elbow_joint is None:
            if n_joints != 7:
                raise ValueError(
                    f"shoulder_joints and elbow_joint are needed for n_joints = {n_joints}: the preset's sigma groups "
                    "(shoulder, elbow, distal) have a default only for 7-joint human-like arms (shoulder q1-q3, "
                    "elbow q4); give them (e.g. an arm's attributes of those names)"
                )
            shoulder_joints, elbow_joint = HUMAN_SHOULDER_JOINTS, HUMAN_ELBOW_JOINT
        if shoulder_joints is None or elbow_joint is None or len(shoulder_joints) == 0:
            raise ValueError(
                f"shoulder_joints (at least one) and elbow_joint must both be given, got {shoulder_joints!r} and "
                f"{elbow_joint!r}"
            )
        shoulder = tuple(_joint_index("shoulder_joints", j) for j in shoulder_joints)
        elbow_joint = _joint_index("elbow_joint", elbow_joint)
        chosen = (*shoulder, elbow_joint)
        if len(set(chosen)) != len(chosen) or not all(0 <= j < n_joints for j in chosen):
            raise ValueError(
                f"shoulder_joints {shoulder} and elbow_joint {elbow_joint} must be distinct joint indices in "
                f"[0, {n_joints})"
            )
        distal = tuple(j for j in range(n_joints) if j not in chosen)
        return {"shoulder": shoulder, "elbow": (int(elbow_joint),), "distal": distal}

    def sigma(
        self, n_joints: int, shoulder_joints: Sequence[int] | None = None, elbow_joint: int | None = None
    ) -> FloatArray:
        """Variance scale factors (n,): each joint gets its group's sigma (groups: :meth:`groups`)."""
        groups = self.groups(n_joints, shoulder_joints, elbow_joint)
        values = np.empty(int(n_joints))
        for group, joints in groups.items():
            values[list(joints)] = getattr(self, f"{group}_sigma")
        return values

    def weights(self, n_joints: int) -> FloatArray:
        """``diag(D)``: (3n,) positions, velocities, accelerations if ``lag > 0``, else (2n,) (eq. 12)."""
        n_joints = count("n_joints", n_joints, minimum=1)
        parts = [np.ones(n_joints), np.full(n_joints, self.velocity_weight)]
        if self.lag > 0.0:
            parts.append(np.full(n_joints, self.acceleration_factor * self.velocity_weight * self.lag * self.lag))
        return np.concatenate(parts)

    def reach_arguments(
        self,
        n_joints: int,
        duration: float,
        shoulder_joints: Sequence[int] | None = None,
        elbow_joint: int | None = None,
    ) -> dict[str, Any]:
        """Keyword arguments of :func:`mvreach.reach` for a movement time ``duration`` = t_f [s] > 0.

        Returns ``{"sigma": (n,), "weights": (3n,) or (2n,), "lag": float [s], "settle": float [s]}`` with
        ``settle = duration * f / (1 - f)`` (f = :attr:`settle_fraction`), so that ``duration + settle`` is the
        whole recorded-like span. ``shoulder_joints`` / ``elbow_joint``: see :meth:`groups`.
        """
        t_f = _number("duration", duration, 0.0)
        part = self.problem_part(n_joints, shoulder_joints, elbow_joint)
        return {"sigma": part.sigma, "weights": part.weights, "lag": part.lag, "settle": part.settle.settle(t_f)}

    @property
    def settle_rule(self) -> SettleRule:
        """The settling time as the share :attr:`settle_fraction` of the whole time T = t_f + T_s."""
        return SettleRule("share_of_total_time", self.settle_fraction, "preset")

    def problem_part(
        self,
        n_joints: int,
        shoulder_joints: Sequence[int] | None = None,
        elbow_joint: int | None = None,
        sigma: Any = None,
        weights: Any = None,
        lag: Any = None,
    ) -> PresetPart:
        """The preset's part of a :class:`~mvreach.planning.problem.ReachProblem` for ``n_joints`` joints.

        ``sigma``, ``weights`` and ``lag`` given (not None) are kept and override the preset's (as in
        :func:`mvreach.reach`); the preset's sigma needs the joint groups (``shoulder_joints`` /
        ``elbow_joint``: :meth:`groups`) only when ``sigma`` is not given. The preset's weights follow the lag:
        with a lag of 0 given over a lagged preset they are the 2n position and velocity weights only.
        """
        layout = _plain_layout(n_joints, shoulder_joints, elbow_joint)
        if sigma is None and weights is None and lag is None and layout is not None:  # the same every call
            found = _OWN_PARTS.get((id(self), layout))
            if found is not None and found[0] is self:
                return found[1]
        else:
            layout = None
        if sigma is None:
            sigma = self.sigma(n_joints, shoulder_joints, elbow_joint)
        lag = self.lag if lag is None else lag
        if weights is None:
            weights = self.weights(n_joints)
            if not np.any(np.asarray(lag) > 0.0):  # a lag of 0 given over a lagged preset: no acceleration weights
                weights = weights[: 2 * n_joints]
        part = PresetPart(sigma, weights, lag, self.settle_rule)
        if layout is not None:  # read-only: every problem shares them
            sigma.flags.writeable = weights.flags.writeable = False
            _OWN_PARTS.keep((id(self), layout), (self, part))
        return part

    def reach_kwargs(self, arm: Arm | int, total_time: float) -> dict[str, Any]:
        """Keyword arguments of :func:`mvreach.reach` spanning a total time T = ``total_time`` [s] (e.g. a trial's
        recorded time) with the movement and the settling phase.

        ``arm`` is an arm (its ``n_joints``, and ``shoulder_joints`` / ``elbow_joint`` if it declares them) or a
        joint count. Returns ``{"duration": (1 - f) T, "settle": f T, "sigma", "weights", "lag"}``.
        """
        if isinstance(arm, int | np.integer) and not isinstance(arm, bool):
            n_joints, shoulder, elbow = int(arm), None, None
        elif not isinstance(arm, int) and isinstance(getattr(arm, "n_joints", None), int):
            n_joints, (shoulder_joints, elbow_joint) = arm.n_joints, anatomical_layout(arm)
            shoulder, elbow = (
                (shoulder_joints, elbow_joint) if shoulder_joints and elbow_joint is not None else (None, None)
            )
        else:
            raise TypeError(f"arm must be an arm with n_joints or a joint count, got {type(arm).__name__}")
        t_f, t_s = self.split(total_time)
        arguments = self.reach_arguments(n_joints, t_f, shoulder, elbow)
        return {"duration": t_f, **arguments, "settle": t_s}

    def split(self, total_time: float) -> tuple[float, float]:
        """(t_f, T_s) [s] spanning a whole time T = ``total_time`` [s] > 0: ``t_f = (1 - f) T`` and
        ``T_s = T - t_f`` (f = :attr:`settle_fraction`), e.g. for
        ``ReachProblem.resolve(start, goal, t_f, settle=T_s, preset=preset)`` over a recorded time T."""
        total = _number("total_time", total_time, 0.0)
        t_f = (1.0 - self.settle_fraction) * total
        return t_f, total - t_f

    def as_dict(self) -> dict[str, Any]:
        """The preset file's content as a plain dict (see :func:`preset_from_dict`)."""
        return {
            "format": FILE_FORMAT,
            "format_version": 1,
            "sigma": self.group_sigma,
            "velocity_weight": self.velocity_weight,
            "acceleration_factor": self.acceleration_factor,
            "lag": self.lag,
            "settle_fraction": self.settle_fraction,
            **({} if self.posture is None else {"posture": self.posture.as_dict()}),
            **({} if self.duration is None else {"duration": self.duration.as_dict()}),
            "provenance": dict(self.provenance),
        }

    def to_json(self) -> str:
        """The preset file's text (JSON, indented)."""
        return json.dumps(self.as_dict(), indent=1) + "\n"

    def save(self, path: str | Path) -> Path:
        """Write :meth:`to_json` to ``path`` (parent folders are created); returns the path."""
        target = file_path("path", path)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(self.to_json())
        return target


@dataclass(frozen=True)
class PresetPart:
    """What a :class:`Preset` contributes to a reach problem (:meth:`Preset.problem_part`).

    Attributes
    ----------
    sigma : float or array_like, shape (n,)
        Variance scale factors: each joint its group's, or the ones given.
    weights : ndarray, shape (2n,) or (3n,), or array_like
        ``diag(D)``: the preset's, or the ones given.
    lag : float or array_like, shape (n,)
        The lag [s]: the preset's, or the one given.
    settle : SettleRule
        The settling time as the preset's share of the whole time (:attr:`Preset.settle_rule`).
    """

    sigma: Any
    weights: Any
    lag: Any
    settle: SettleRule


def preset_from_dict(data: object, source: str = "preset") -> Preset:
    """A :class:`Preset` from the dict of a preset file; ``ValueError`` naming ``source`` and the bad field.

    Required fields: ``sigma`` ({"shoulder", "elbow", "distal"} -> number), ``velocity_weight``, ``lag``,
    ``settle_fraction``; optional: ``acceleration_factor`` (1), ``posture`` and ``duration`` (the models' dicts,
    :meth:`PostureModel.from_dict <mvreach.planning.posture_model.PostureModel.from_dict>`,
    :meth:`DurationModel.from_dict <mvreach.planning.natural_duration.DurationModel.from_dict>`; none),
    ``provenance`` ({}), ``format`` (must be ``"mvreach-preset"`` if given), ``format_version`` (1). Unknown
    fields are refused (they are typos).
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"{source}: a preset must be a JSON object, got {type(data).__name__}")
    known = {*_FIELDS, "posture", "duration", "provenance", "format", "format_version"}
    unknown = sorted(repr(key) for key in data if key not in known)  # repr: keys of any type sort
    if unknown:
        raise ValueError(f"{source}: unknown field {unknown[0]} (known: {', '.join(sorted(known))})")
    if data.get("format", FILE_FORMAT) != FILE_FORMAT:
        raise ValueError(f"{source}: field 'format' must be {FILE_FORMAT!r}, got {data['format']!r}")
    version = data.get("format_version", 1)
    if isinstance(version, bool) or version != 1:
        raise ValueError(f"{source}: field 'format_version' must be 1, got {data['format_version']!r}")
    for name in ("sigma", "velocity_weight", "lag", "settle_fraction"):
        if name not in data:
            raise ValueError(f"{source}: missing field {name!r}")
    sigma = data["sigma"]
    if not isinstance(sigma, Mapping) or set(sigma) != set(GROUPS):
        raise ValueError(
            f"{source}: field 'sigma' must map exactly the groups {', '.join(GROUPS)} to numbers, got {sigma!r}"
        )
    posture = data.get("posture")  # each model names its own fields in its errors
    duration = data.get("duration")
    posture_model = None if posture is None else PostureModel.from_dict(posture, f"{source}: posture")
    duration_model = None if duration is None else DurationModel.from_dict(duration, f"{source}: duration")
    try:
        return Preset(
            shoulder_sigma=sigma["shoulder"],
            elbow_sigma=sigma["elbow"],
            distal_sigma=sigma["distal"],
            velocity_weight=data["velocity_weight"],
            acceleration_factor=data.get("acceleration_factor", 1.0),
            lag=data["lag"],
            settle_fraction=data["settle_fraction"],
            posture=posture_model,
            duration=duration_model,
            provenance=data.get("provenance", {}),
        )
    except (ValueError, TypeError) as error:  # a bad value or a wrong type: either way a malformed file
        text = str(error)
        for group in GROUPS:  # the file spells the group sigmas sigma.<group>
            text = text.replace(f"{group}_sigma must", f"sigma.{group} must")
        raise ValueError(f"{source}: field {text}") from None


def load_preset(name_or_path: str | os.PathLike[str] | Preset, leave_out: Sequence[str] = ()) -> Preset:
    """A shipped preset by name (``"human"``) or a preset JSON file by path (a Preset is returned as is).

    ``leave_out``: optional fields of the file not read, e.g. ``("posture",)`` for a model about to be refitted,
    whose entry may be of an older form (a Preset given is returned without them too).

    An :class:`os.PathLike` (e.g. a :class:`~pathlib.Path`), or a string that contains a path separator or ends
    in ``.json``, is read as a file (``FileNotFoundError`` if missing); any other string must be a shipped name
    (:data:`SHIPPED_PRESETS`) or an existing file, else ``ValueError``. Other types raise ``TypeError``. A path
    that cannot name a file, a folder, a file that is not UTF-8 text or JSON, and a malformed preset raise
    ``ValueError`` naming the argument or the file (and the field).
    """
    unknown = sorted(set(leave_out) - {"posture", "duration"})
    if unknown:
        raise ValueError(f"leave_out: {unknown[0]!r} is not an optional field of a preset (posture, duration)")
    if isinstance(name_or_path, Preset):
        cleared: dict[str, Any] = {name: None for name in leave_out}
        return replace(name_or_path, **cleared)
    if not isinstance(name_or_path, str | os.PathLike):
        raise TypeError(f"name_or_path must be a preset name, a path or a Preset, got {type(name_or_path).__name__}")
    text_name = name_or_path if isinstance(name_or_path, str) else None
    is_path = text_name is None or "/" in text_name or "\\" in text_name or text_name.endswith(".json")
    if text_name is not None and not is_path and text_name in SHIPPED_PRESETS:
        return _shipped_preset(text_name, tuple(sorted(set(leave_out))))
    if not is_path and (not text_name or "\x00" in text_name or not _is_file(Path(text_name))):
        raise ValueError(
            f"name_or_path: unknown preset {text_name!r}: give a shipped name ({', '.join(SHIPPED_PRESETS)}) or "
            "the path of a preset JSON file"
        )
    path = file_path("name_or_path", name_or_path)
    if not _is_file(path):
        if path.is_dir():
            raise ValueError(f"name_or_path {str(path)!r} is a folder, not a preset file")
        raise FileNotFoundError(f"{path}: preset file not found")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a preset file (not UTF-8 text)") from None
    return preset_from_dict(_without(_parse_json(text, str(path)), leave_out), str(path))


@lru_cache(maxsize=16)
def _shipped_preset(name: str, leave_out: tuple[str, ...]) -> Preset:
    """The shipped preset ``name`` without ``leave_out``, read and checked once per process: the package's data
    files do not change under it, and a Preset is frozen (``reach(preset="human")`` asks for it every call)."""
    source = f"shipped preset {name!r}"
    text = resources.files("mvreach").joinpath("data", SHIPPED_PRESETS[name]).read_text()
    return preset_from_dict(_without(_parse_json(text, source), leave_out), source)


def _without(data: object, fields: Sequence[str]) -> object:
    """A preset file's dict without ``fields`` (anything else as it is, for :func:`preset_from_dict` to judge)."""
    return {key: value for key, value in data.items() if key not in fields} if isinstance(data, Mapping) else data


def _is_file(path: Path) -> bool:
    """``path.is_file()``, with a path the system cannot even look up (too long, ...) a ``ValueError``."""
    try:
        return path.is_file()
    except (OSError, ValueError) as error:
        shown = str(path) if len(str(path)) <= 60 else str(path)[:57] + "..."
        raise ValueError(f"name_or_path {shown!r} cannot name a file: {error}") from None


def _parse_json(text: str, source: str) -> object:
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(f"{source}: not valid JSON ({error})") from None
    except RecursionError:
        raise ValueError(f"{source}: not a preset (JSON nested too deeply)") from None
