"""Every public function x every class of invalid input: a ValueError or TypeError whose message names the argument.

The table below lists each public function (everything exported by ``mvreach``, ``mvreach.arms``,
``mvreach.metrics``, ``mvreach.sigma``, ``mvreach.planning.preset`` and ``mvreach.export``) with a valid call and the
kind of each argument. From the kind, :func:`invalid_values` generates the invalid classes (NaN, inf,
complex, bool, datetime64 / timedelta64, objects, ragged and string sequences, None, dicts, sets, generators,
wrong shapes, empty, out of range, ...) and the valid 0-d numpy forms of scalar arguments (``np.float64(x)``,
``np.array(x)``, ...), which must be accepted. Each case changes one argument of the valid call, so it can
only fail because of that argument; the valid calls themselves are checked to run.

A case that still fails because of a file this test's author does not own is marked ``xfail(strict=True)``
in :data:`KNOWN_GAPS` with the change it needs (strict: once fixed, the marker must go).
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import Decimal
from fractions import Fraction
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from references.arms import PLANAR_URDF, random_postures
from references.fuzz import budget
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

import mvreach as mr
from mvreach import export, metrics
from mvreach import sigma as sigma_tables
from mvreach._checks import MIN_SETTLE_RATIO, as_float_array
from mvreach.arms import load_human_right_arm, load_panda, require_within_limits
from mvreach.planning.limits import check_rate_limits
from mvreach.planning.preset import Preset, preset_from_dict

NAN, INF = math.nan, math.inf


@dataclass(frozen=True)
class Arg:
    """How one argument is checked.

    kind: "array" (numbers of any shape, ``good`` gives the valid shape), "times" (strictly increasing
    1-D), "scalar", "count" (an integer >= ``minimum``), "choice" (one of a few strings) or "object"
    (``extra`` lists the invalid values). ``none_ok``: None is valid (a default); ``inf_ok``: inf is valid
    (no limit); ``match``: regex the message must start with (default: the argument's name).
    """

    kind: str
    good: Any
    none_ok: bool = False
    inf_ok: bool = False
    minimum: int = 0
    wrong_shapes: tuple[Any, ...] | None = None
    extra: tuple[tuple[str, Any], ...] = ()
    match: str | None = None
    skip: tuple[str, ...] = ()


@dataclass(frozen=True)
class Entry:
    """A public function: ``call(**kwargs)`` with the valid keyword arguments of ``args``."""

    call: Callable[..., Any]
    args: dict[str, Arg] = field(default_factory=dict)


class Opaque:
    """An object that is no number, no array and no path."""


def _float_array(good: Any) -> np.ndarray:
    return np.array(good, dtype=float)


def _first_set(good: Any, value: Any) -> Any:
    """``good`` as a nested list with its first number replaced by ``value`` (``[value]`` for a scalar)."""
    array = _float_array(good)
    if array.ndim == 0:
        return [value]
    nested = array.tolist()
    inner = nested
    while isinstance(inner[0], list):
        inner = inner[0]
    inner[0] = value
    return nested


def _with_first(good: Any, value: float) -> np.ndarray:
    array = _float_array(good)
    array.flat[0] = value
    return array


def _scalar_forms(good: Any) -> list[tuple[str, Any]]:
    """The valid numpy forms of a real scalar ``good``: they must be accepted."""
    forms: list[tuple[str, Any]] = [("accept-np.float64", np.float64(good)), ("accept-0d-array", np.array(good))]
    if float(np.float32(good)) == float(good):
        forms.append(("accept-np.float32", np.float32(good)))
    if float(good).is_integer():
        forms += [("accept-np.int64", np.int64(int(good))), ("accept-0d-int-array", np.array(int(good)))]
    return forms


def _array_cases(arg: Arg) -> list[tuple[str, Any]]:
    good = _float_array(arg.good)
    n = good.size
    cases: list[tuple[str, Any]] = [
        ("nan", _with_first(good, NAN)),
        ("minus-inf", _with_first(good, -INF)),
        ("nan-in-list", _first_set(good, NAN)),
        ("complex-array", good + 0.5j),
        ("complex-in-list", _first_set(good, complex(good.flat[0], 1.0))),
        ("bool-array", np.ones(good.shape, dtype=bool)),
        ("bool-in-list", _first_set(good, True)),
        ("numpy-bool-in-list", _first_set(good, np.True_)),
        ("datetime64", np.full(good.shape, np.datetime64("2024-01-01"))),
        ("timedelta64", np.full(good.shape, np.timedelta64(1, "s"))),
        ("object-array", np.full(good.shape, Opaque(), dtype=object)),
        ("object", Opaque()),
        ("none-in-list", _first_set(good, None)),
        ("ragged", [[1.0, 2.0], [3.0]]),
        ("ragged-deep", [[[1.0], [2.0, 3.0]]]),
        ("string", "0.5"),
        ("bytes", b"0.5"),
        ("strings-nested", [["0.1", "0.2"]]),
        ("string-in-list", _first_set(good, "x")),
        ("dict", {"value": 1.0}),
        ("set", {1.0, 2.0}),
        ("generator", (float(x) for x in good.ravel())),
        ("huge-int", _first_set(good, 10**400)),
        ("decimal", Decimal("0.5")),
        ("empty", []),
    ]
    if not arg.inf_ok:
        cases.append(("inf", _with_first(good, INF)))
    if not arg.none_ok:
        cases.append(("none", None))
    shapes = arg.wrong_shapes if arg.wrong_shapes is not None else (np.broadcast_to(good, (1, 1, 1, *good.shape)),)
    cases += [(f"wrong-shape-{i}", np.array(value)) for i, value in enumerate(shapes)]
    if good.ndim == 0:
        cases += [("bool", True), ("complex", complex(float(good), 0.5)), *_scalar_forms(float(good))]
    if arg.kind == "times" and n >= 2:
        cases += [("decreasing", good[::-1].copy()), ("duplicate", np.concatenate([good[:1], good[:-1]]))]
        cases += [("single-sample", good[:1].copy())]
    return cases


def _scalar_cases(arg: Arg) -> list[tuple[str, Any]]:
    good = float(arg.good)
    cases: list[tuple[str, Any]] = [
        ("nan", NAN),
        ("inf", INF),
        ("minus-inf", -INF),
        ("numpy-nan", np.float64(NAN)),
        ("0d-inf", np.array(INF)),
        ("complex", complex(good, 0.5)),
        ("complex-real-valued", complex(good, 0.0)),
        ("numpy-complex", np.complex128(good)),
        ("0d-complex", np.array(good + 0.5j)),
        ("bool", True),
        ("bool-false", False),
        ("numpy-bool", np.True_),
        ("0d-bool", np.array(True)),
        ("string", str(good)),
        ("numpy-string", np.str_(str(good))),
        ("bytes", str(good).encode()),
        ("object", Opaque()),
        ("list", [good]),
        ("array-1", np.array([good])),
        ("array-2x1", np.array([[good]])),
        ("datetime64", np.datetime64("2024-01-01")),
        ("timedelta64", np.timedelta64(1, "s")),
        ("dict", {"value": good}),
        ("generator", (x for x in [good])),
        ("decimal", Decimal(str(good))),
        ("huge-int", 10**400),
        *_scalar_forms(good),
        ("accept-fraction", Fraction(good).limit_denominator(10**6) if good != 0 else Fraction(0)),
    ]
    if not arg.none_ok:
        cases.append(("none", None))
    return cases


def _count_cases(arg: Arg) -> list[tuple[str, Any]]:
    good = int(arg.good)
    cases: list[tuple[str, Any]] = [
        ("below-minimum", arg.minimum - 1),
        ("float", good + 0.5),
        ("integral-float", float(good)),
        ("numpy-float", np.float64(good)),
        ("nan", NAN),
        ("inf", INF),
        ("complex", complex(good, 1.0)),
        ("bool", True),
        ("numpy-bool", np.True_),
        ("string", str(good)),
        ("object", Opaque()),
        ("list", [good]),
        ("array-1", np.array([good])),
        ("timedelta64", np.timedelta64(good, "s")),
        ("accept-np.int64", np.int64(good)),
        ("accept-np.int32", np.int32(good)),
        ("accept-0d-int-array", np.array(good)),
    ]
    if not arg.none_ok:
        cases.append(("none", None))
    return cases


def _choice_cases(arg: Arg) -> list[tuple[str, Any]]:
    cases: list[tuple[str, Any]] = [
        ("unknown", "nonsense"),
        ("empty-string", ""),
        ("wrong-case", str(arg.good).upper()),
        ("number", 3),
        ("bool", True),
        ("bytes", str(arg.good).encode()),
        ("list", [arg.good]),
        ("object", Opaque()),
        ("accept-numpy-str", np.str_(arg.good)),
    ]
    if not arg.none_ok:
        cases.append(("none", None))
    return cases


def invalid_values(arg: Arg) -> list[tuple[str, Any]]:
    """(case id, value) of every generated case of ``arg``; ids starting with "accept-" are valid values."""
    generate = {
        "array": _array_cases,
        "times": _array_cases,
        "scalar": _scalar_cases,
        "count": _count_cases,
        "choice": _choice_cases,
        "object": lambda arg: [],
    }[arg.kind]
    cases = generate(arg) + list(arg.extra)
    return [(case, value) for case, value in cases if case not in arg.skip]


# ---- shared valid objects (built once, on first use) --------------------------------------------------------


@cache
def planar_arm() -> mr.PlanarArm:
    return mr.PlanarArm([0.35, 0.35])


@cache
def human_arm() -> mr.HumanArm:
    return mr.HumanArm()


@cache
def urdf_arm() -> mr.UrdfArm:
    return mr.UrdfArm(PLANAR_URDF, tip="hand")


@cache
def gains() -> mr.Gains:
    return mr.solve_gains(0.25, 0.5, goal=[0.5, 1.5])


@cache
def law() -> mr.FeedbackLaw:
    return mr.FeedbackLaw(gains())


@cache
def lag_law() -> mr.FeedbackLaw:
    return mr.FeedbackLaw(mr.solve_gains(0.25, 0.5, goal=[0.5, 1.5], lag=0.05))


@cache
def controller() -> mr.ReachController:
    return mr.ReachController([0.0, 1.0], [0.5, 1.5], 0.5, sigma=0.25)


@cache
def motion() -> mr.Motion:
    return mr.reach([0.0, 1.0], [0.5, 1.5], 0.5, sigma=0.25, rate=100.0)


PRESET = Preset(0.1, 0.2, 0.3, velocity_weight=0.05, acceleration_factor=2.0, lag=0.04, settle_fraction=0.25)
HUMAN_MIDDLE = [0.5, 0.25, 0.0, 1.0, 0.0, 0.0, 0.0]
HUMAN_POSE = mr.HumanArm().fk_pose(HUMAN_MIDDLE)
T3 = [0.0, 0.5, 1.0]
PATH3 = [[0.0, 0.0], [0.5, 0.25], [1.0, 0.0]]

# ---- the table: every public function, with a valid call ---------------------------------------------------

REACH_COMMON = {
    "start": Arg("array", [0.0, 1.0]),
    "goal": Arg("array", [0.5, 1.5]),
    "duration": Arg("scalar", 0.5),
    "sigma": Arg("array", 0.25, none_ok=True, extra=(("unknown-string", "fast"),)),
    "weights": Arg("array", [1.0, 1.0, 0.125, 0.125], none_ok=True),
    "settle": Arg("scalar", 0.25, none_ok=True, extra=(("below-floor", 1e-300), ("negative", -0.25))),
    "lag": Arg("array", 0.0, none_ok=True),
    "aim": Arg("choice", "goal"),
}
POSITIVE = (("zero", 0.0), ("negative", -1.0))

FUNCTIONS: dict[str, Entry] = {
    "reach": Entry(
        mr.reach,
        {
            **REACH_COMMON,
            "duration": Arg("scalar", 0.5, none_ok=True),  # None: the shortest within max_velocity, ...
            "rate": Arg("scalar", 500.0, extra=POSITIVE),
            "dtype": Arg("choice", "float64"),
            "max_velocity": Arg("array", 100.0, none_ok=True, inf_ok=True, extra=POSITIVE),
            "max_acceleration": Arg("array", [1e4, 1e4], none_ok=True, inf_ok=True),
            "preset": Arg(
                "object",
                None,
                none_ok=True,
                match="preset|name_or_path",
                extra=(("number", 3), ("object", Opaque()), ("unknown-name", "robot"), ("list", ["human"])),
            ),
            "arm": Arg("object", None, none_ok=True, extra=(("number", 3), ("string", "human"), ("object", Opaque()))),
        },
    ),
    "reach[lag]": Entry(
        mr.reach,
        {
            "start": Arg("array", [0.0, 1.0]),
            "goal": Arg("array", [0.5, 1.5]),
            "duration": Arg("scalar", 0.5, none_ok=True),
            "sigma": Arg("array", [0.25, 0.25], none_ok=True),
            "lag": Arg(
                "array", 0.0625, extra=(("negative", -0.0625), ("too-short", 1e-9)), match="lag|max_jerk needs lag"
            ),
            "max_jerk": Arg("array", 1e9, none_ok=True, inf_ok=True, extra=POSITIVE),
        },
    ),
    "reach[arm]": Entry(
        mr.reach,
        {
            "start": Arg("array", [0.0, 1.0]),
            "goal": Arg("array", [0.25, 1.5], none_ok=True),
            "duration": Arg("scalar", 0.5),
            "arm": Arg("object", planar_arm),
            "sigma": Arg("object", "auto", extra=(("unknown-string", "Auto"), ("none-with-list", [None, 0.2]))),
        },
    ),
    "reach[goal_hand]": Entry(
        mr.reach,
        {
            "start": Arg("array", [0.0, 1.0]),
            "goal_hand": Arg(
                "array", [0.25, 0.5], match="goal_hand|goal is required", extra=(("3-d", [0.25, 0.5, 0.0]),)
            ),
            "duration": Arg("scalar", 0.5),
            "arm": Arg("object", planar_arm),
        },
    ),
    "solve_gains": Entry(
        mr.solve_gains,
        {
            "sigma": Arg("array", [0.25, 0.5], extra=(("zero", 0.0),)),
            "duration": Arg("scalar", 0.5, extra=POSITIVE),
            "goal": Arg("array", [0.5, 1.5]),
            "weights": Arg("array", [1.0, 1.0, 0.125, 0.125], none_ok=True),
            "n_intervals": Arg("count", 200, none_ok=True, minimum=1),
            "lag": Arg("array", 0.0),
        },
    ),
    "FeedbackLaw": Entry(
        mr.FeedbackLaw,
        {"gains": Arg("object", gains, extra=(("none", None), ("dict", {"t": [0.0, 1.0]}), ("law", law)))},
    ),
    "FeedbackLaw.__call__": Entry(
        lambda **kw: law()(**kw),
        {
            "t": Arg("scalar", 0.25, extra=(("negative", -0.25), ("after-t_f", 1.0))),
            "q": Arg("array", [0.0, 1.0]),
            "qd": Arg("array", [0.0, 0.0]),
        },
    ),
    "FeedbackLaw.__call__[lag]": Entry(
        lambda **kw: lag_law()(**kw),
        {
            "t": Arg("scalar", 0.25),
            "q": Arg("array", [0.0, 1.0]),
            "qd": Arg("array", [0.0, 0.0]),
            "qdd": Arg("array", [0.0, 0.0]),
        },
    ),
    "FeedbackLaw.feedback": Entry(
        lambda **kw: law().feedback(**kw),
        {
            "t": Arg(
                "array",
                [0.0, 0.25, 0.5],
                extra=(("after-t_f", [0.0, 1.0]), *_scalar_forms(0.25), ("accept-list", [0.25]), ("after-t_f-0d", 1.0)),
            )
        },
    ),
    "FeedbackLaw.position_gain": Entry(
        lambda **kw: law().position_gain(**kw), {"t": Arg("array", [0.25, 0.5], extra=_scalar_forms(0.25))}
    ),
    "ReachController": Entry(mr.ReachController, {k: v for k, v in REACH_COMMON.items() if k != "sigma"}),
    "ReachController.__call__": Entry(
        lambda **kw: controller()(**kw),
        {"t": Arg("scalar", 0.25), "q": Arg("array", [0.0, 1.0]), "qd": Arg("array", [0.0, 0.0])},
    ),
    "simulate": Entry(
        mr.simulate,
        {
            "start": Arg("array", [0.0, 1.0]),
            "goal": Arg("array", [0.5, 1.5]),
            "duration": Arg("scalar", 0.5),
            "sigma": Arg("array", 0.25),
            "n_samples": Arg("count", 2, minimum=1),
            "seed": Arg("count", 1, none_ok=True, skip=("below-minimum",)),
            "dt": Arg("scalar", 0.0625, extra=POSITIVE),
            "weights": Arg("array", [1.0, 1.0, 0.125, 0.125], none_ok=True),
            "save_every": Arg("count", 2, none_ok=True, minimum=1),
            "progress": Arg("object", False, extra=(("string", "yes"), ("number", 1), ("none", None))),
            "lag": Arg("array", 0.0),
        },
    ),
    "state_moments": Entry(
        mr.state_moments,
        {
            "start": Arg("array", [0.0]),
            "goal": Arg("array", [0.5]),
            "duration": Arg("scalar", 0.5),
            "sigma": Arg("array", 0.25),
            "weights": Arg("array", [1.0, 0.125], none_ok=True),
            "times": Arg(
                "times", [0.0, 0.25, 0.5], none_ok=True, extra=(("outside", [0.0, 1.0]),), skip=("single-sample",)
            ),
            "lag": Arg("array", 0.0),
        },
    ),
    "endpoint_moments": Entry(
        mr.endpoint_moments,
        {
            "start": Arg("array", [0.0]),
            "goal": Arg("array", [0.5]),
            "duration": Arg("scalar", 0.5),
            "sigma": Arg("array", 0.25),
            "weights": Arg("array", [1.0, 0.125], none_ok=True),
            "lag": Arg("array", 0.0),
        },
    ),
    "default_weights": Entry(mr.default_weights, {"n_joints": Arg("count", 2, minimum=1)}),
    "metrics.path_area": Entry(metrics.path_area, {"path": Arg("array", PATH3)}),
    "metrics.max_deviation_ratio": Entry(metrics.max_deviation_ratio, {"path": Arg("array", PATH3)}),
    "metrics.speed": Entry(metrics.speed, {"t": Arg("times", T3), "path": Arg("array", PATH3)}),
    "metrics.peak_time_ratio": Entry(
        metrics.peak_time_ratio,
        {
            "t": Arg("times", T3),
            "speed_profile": Arg("array", [0.0, 1.0, 0.0]),
            "duration": Arg("scalar", 1.0, none_ok=True, extra=POSITIVE),
        },
    ),
    "metrics.peak_to_mean_speed": Entry(
        metrics.peak_to_mean_speed, {"t": Arg("times", T3), "speed_profile": Arg("array", [0.0, 1.0, 0.0])}
    ),
    "metrics.path_metrics": Entry(
        metrics.path_metrics,
        {"t": Arg("times", T3), "path": Arg("array", PATH3), "duration": Arg("scalar", 1.0, none_ok=True)},
    ),
    "metrics.fitts_fit": Entry(
        metrics.fitts_fit,
        {
            "durations": Arg("array", [0.5, 0.625, 0.75], extra=(("two", [0.5, 0.625]), ("zero", [0.0, 0.5, 0.75]))),
            "amplitudes": Arg("array", 0.25, extra=(("zero", 0.0),)),
            "widths": Arg(
                "array",
                [0.125, 0.0625, 0.03125],
                extra=(("equal-widths", [0.0625, 0.0625, 0.0625]), ("negative", [0.125, -0.0625, 0.03125])),
                match="widths",
            ),
        },
    ),
    "PlanarArm": Entry(
        mr.PlanarArm,
        {
            "lengths": Arg("array", [0.35, 0.35], extra=(("zero", [0.35, 0.0]),)),
            "limits": Arg("array", [[-3.0, 3.0], [-3.0, 3.0]], none_ok=True, inf_ok=True, skip=("minus-inf",)),
        },
    ),
    "PlanarArm.fk": Entry(
        lambda **kw: planar_arm().fk(**kw), {"q": Arg("array", [0.0, 1.0], wrong_shapes=([0.0, 1.0, 2.0], 0.0))}
    ),
    "PlanarArm.jacobian": Entry(
        lambda **kw: planar_arm().jacobian(**kw), {"q": Arg("array", [0.0, 1.0], wrong_shapes=([0.0], 0.0))}
    ),
    "HumanArm": Entry(
        mr.HumanArm,
        {
            "upper_arm": Arg("scalar", 0.25, extra=POSITIVE),
            "forearm": Arg("scalar", 0.25),
            "hand_length": Arg("scalar", 0.125),
            "side": Arg("choice", "right"),
            "limits": Arg("array", np.tile([-3.0, 3.0], (7, 1)), none_ok=True, inf_ok=True, skip=("minus-inf",)),
        },
    ),
    "HumanArm.from_height": Entry(
        mr.HumanArm.from_height, {"height": Arg("scalar", 1.75, extra=POSITIVE), "side": Arg("choice", "left")}
    ),
    "HumanArm.fk": Entry(
        lambda **kw: human_arm().fk(**kw), {"q": Arg("array", HUMAN_MIDDLE, wrong_shapes=(np.zeros(6), 0.0))}
    ),
    "HumanArm.fk_pose": Entry(
        lambda **kw: human_arm().fk_pose(**kw), {"q": Arg("array", HUMAN_MIDDLE, wrong_shapes=(np.zeros((2, 8)),))}
    ),
    "HumanArm.jacobian": Entry(
        lambda **kw: human_arm().jacobian(**kw), {"q": Arg("array", HUMAN_MIDDLE, wrong_shapes=(np.zeros(8),))}
    ),
    "UrdfArm": Entry(
        mr.UrdfArm,
        {
            "urdf": Arg(
                "object",
                PLANAR_URDF,
                extra=(("none", None), ("number", 3), ("object", Opaque()), ("not-xml-or-file", "no such file")),
            ),
            "tip": Arg("object", "hand", extra=(("unknown", "nose"), ("number", 3), ("none", None))),
            "tip_offset": Arg("array", [0.0, 0.0, 0.125], none_ok=True),
            "max_acceleration": Arg("array", 10.0, none_ok=True, inf_ok=True, extra=POSITIVE),
            "max_jerk": Arg("array", [100.0, 100.0], none_ok=True, inf_ok=True),
        },
    ),
    "UrdfArm.fk": Entry(
        lambda **kw: urdf_arm().fk(**kw), {"q": Arg("array", [0.0, 1.0], wrong_shapes=(np.zeros(3), 0.0))}
    ),
    "load_arm": Entry(mr.load_arm, {"name": Arg("choice", "human")}),
    "arms.load_panda": Entry(
        load_panda, {"tip": Arg("object", "panda_hand_tcp", extra=(("number", 3), ("none", None), ("unknown", "nose")))}
    ),
    "arms.load_human_right_arm": Entry(
        load_human_right_arm, {"tip_offset": Arg("array", [0.0, -0.125, 0.0], none_ok=True)}
    ),
    "limit_violations": Entry(
        mr.limit_violations,
        {
            "arm": Arg("object", planar_arm, extra=(("none", None), ("number", 3), ("object", Opaque()))),
            "q_path": Arg("array", [[0.0, 1.0], [0.5, 1.5]], wrong_shapes=([0.0, 1.0], np.zeros((2, 3)))),
            "tolerance": Arg("scalar", 0.0, extra=(("negative", -1.0),)),
        },
    ),
    "require_within_limits": Entry(
        require_within_limits,
        {
            "arm": Arg("object", planar_arm),
            "name": Arg("object", "q"),
            "q": Arg("array", [0.0, 1.0], wrong_shapes=(np.zeros(3),)),
            "tolerance": Arg("scalar", 0.0),
        },
    ),
    "solve_ik": Entry(
        mr.solve_ik,
        {
            "arm": Arg("object", planar_arm, extra=(("none", None), ("object", Opaque()))),
            "target_position": Arg("array", [0.25, 0.5]),
            "q_start": Arg("array", [0.0, 1.0]),
            "target_orientation": Arg("object", None, none_ok=True, extra=(("on-a-planar-arm", np.eye(3)),)),
            "tolerance": Arg("scalar", 1e-6, extra=POSITIVE),
            "orientation_weight": Arg("scalar", 0.125),
            "max_iterations": Arg("count", 100, minimum=1),
            "restarts": Arg("count", 2, minimum=0),
        },
    ),
    "solve_ik[orientation]": Entry(
        mr.solve_ik,
        {
            "arm": Arg("object", human_arm),
            "target_position": Arg("array", HUMAN_POSE[:3, 3]),
            "q_start": Arg("array", HUMAN_MIDDLE),
            "target_orientation": Arg(
                "array", HUMAN_POSE[:3, :3], none_ok=True, extra=(("not-a-rotation", 2.0 * np.eye(3)),)
            ),
            "restarts": Arg("count", 0, minimum=0),
        },
    ),
    "load_preset": Entry(
        mr.load_preset,
        {
            "name_or_path": Arg(
                "object",
                "human",
                match=r"name_or_path|/",
                extra=(
                    ("none", None),
                    ("number", 3),
                    ("bytes", b"human"),
                    ("list", ["human"]),
                    ("object", Opaque()),
                    ("unknown-name", "robot"),
                    ("empty-string", ""),
                    ("nul-byte", "pre\x00set.json"),
                    ("name-too-long", "p" * 5000 + ".json"),
                    ("folder", "/"),
                ),
            )
        },
    ),
    "Preset": Entry(
        Preset,
        {
            "shoulder_sigma": Arg("scalar", 0.125, extra=POSITIVE),
            "elbow_sigma": Arg("scalar", 0.25),
            "distal_sigma": Arg("scalar", 0.375),
            "velocity_weight": Arg("scalar", 0.0625, extra=POSITIVE),
            "acceleration_factor": Arg("scalar", 2.0),
            "lag": Arg("scalar", 0.0625, extra=(("negative", -0.0625),)),
            "settle_fraction": Arg("scalar", 0.25, extra=(("one", 1.0), ("below-floor", 1e-12), ("negative", -0.25))),
            "provenance": Arg("object", {}, extra=(("list", [1]), ("string", "x"))),
        },
    ),
    "Preset.reach_arguments": Entry(
        PRESET.reach_arguments,
        {"n_joints": Arg("count", 7, minimum=2), "duration": Arg("scalar", 0.75, extra=POSITIVE)},
    ),
    "Preset.reach_arguments[groups]": Entry(
        PRESET.reach_arguments,
        {
            "n_joints": Arg("count", 4, minimum=2),
            "duration": Arg("scalar", 0.75),
            "shoulder_joints": Arg(
                "object", (0, 1), extra=(("string", "01"), ("float", (0.5, 1)), ("out-of-range", (0, 9)), ("number", 3))
            ),
            "elbow_joint": Arg(
                "count",
                2,
                extra=(("taken", 0), ("out-of-range", 9)),
                match=r"elbow_joint|shoulder_joints .*and elbow_joint",
            ),
        },
    ),
    "Preset.weights": Entry(PRESET.weights, {"n_joints": Arg("count", 7, minimum=1)}),
    "Preset.reach_kwargs": Entry(
        PRESET.reach_kwargs,
        {
            "arm": Arg("object", 7, extra=(("string", "seven"), ("none", None), ("bool", True))),
            "total_time": Arg("scalar", 1.0, extra=POSITIVE),
        },
    ),
    "preset_from_dict": Entry(
        preset_from_dict,
        {
            "data": Arg(
                "object",
                PRESET.as_dict(),
                match="preset",
                extra=(
                    ("list", [1, 2]),
                    ("string", "x"),
                    ("none", None),
                    ("number", 3),
                    ("non-string-key", {**PRESET.as_dict(), 1: 2}),
                    ("bool-field", {**PRESET.as_dict(), "lag": True}),
                    ("string-field", {**PRESET.as_dict(), "velocity_weight": "0.1"}),
                    ("nan-field", {**PRESET.as_dict(), "lag": NAN}),
                    ("null-field", {**PRESET.as_dict(), "settle_fraction": None}),
                    ("list-field", {**PRESET.as_dict(), "lag": [0.1]}),
                    ("sigma-not-object", {**PRESET.as_dict(), "sigma": [0.1, 0.2, 0.3]}),
                    ("bool-version", {**PRESET.as_dict(), "format_version": True}),
                    ("provenance-list", {**PRESET.as_dict(), "provenance": [1]}),
                ),
            )
        },
    ),
    "Preset.save": Entry(
        PRESET.save,
        {
            "path": Arg(
                "object",
                "TMP/saved.json",
                extra=(("none", None), ("number", 3), ("bytes", b"p.json"), ("nul-byte", "p\x00.json"), ("empty", "")),
            )
        },
    ),
    "sigma.use_table": Entry(
        sigma_tables.use_table,
        {
            "table": Arg(
                "object",
                None,
                none_ok=True,
                extra=(("number", 3), ("object", Opaque()), ("bytes", b"t.json"), ("folder", "/"), ("list", [1])),
            )
        },
    ),
    "sigma.planar": Entry(
        sigma_tables.planar,
        {
            "q_start": Arg("array", [0.0, 1.5]),
            "q_goal": Arg("array", [0.25, 1.25]),
            "out_of_range": Arg("choice", "ignore"),
        },
    ),
    "sigma.spatial": Entry(
        sigma_tables.spatial,
        {
            "arm": Arg("object", human_arm, extra=(("none", None), ("object", Opaque()), ("planar", planar_arm))),
            "q_start": Arg("array", HUMAN_MIDDLE),
            "q_goal": Arg("array", [0.75, 0.25, 0.0, 1.25, 0.0, 0.0, 0.0]),
            "rotation": Arg("choice", "link"),
            "out_of_range": Arg("choice", "ignore"),
        },
    ),
    "sigma.for_arm": Entry(
        sigma_tables.for_arm,
        {
            "arm": Arg("object", planar_arm, extra=(("none", None), ("object", Opaque()))),
            "start": Arg("array", [0.0, 1.5]),
            "goal": Arg("array", [0.25, 1.25]),
        },
    ),
    "export.to_dict": Entry(
        export.to_dict, {"motion": Arg("object", motion, extra=(("none", None), ("dict", {"t": [0.0]})))}
    ),
    "export.to_joint_trajectory": Entry(
        export.to_joint_trajectory, {"motion": Arg("object", motion, extra=(("none", None), ("object", Opaque())))}
    ),
    "export.write_motion": Entry(
        export.write_motion,
        {
            "motion": Arg("object", motion, extra=(("none", None), ("object", Opaque()))),
            "path": Arg("object", "TMP/motion.json", extra=(("none", None), ("number", 3), ("nul-byte", "m\x00.json"))),
            "fmt": Arg("choice", "json", none_ok=True),
        },
    ),
}

#: (function, argument) -> (the change it still needs; the cases it fails, None for every case but the accepted
#: values). Empty: every public function checks every argument.
KNOWN_GAPS: dict[tuple[str, str], tuple[str, tuple[str, ...] | None]] = {}


def _gap_reason(function: str, argument: str, case: str) -> str | None:
    reason, cases = KNOWN_GAPS.get((function, argument), (None, ()))
    if cases is None:
        return None if case.startswith("accept-") else reason
    return reason if case in cases else None


def _cases() -> list[Any]:
    params = []
    for function, entry in FUNCTIONS.items():
        for argument, arg in entry.args.items():
            for case, value in invalid_values(arg):
                reason = _gap_reason(function, argument, case)
                marks = [] if reason is None else [pytest.mark.xfail(strict=True, reason=reason)]
                case_id = f"{function}-{argument}-{case}"
                params.append(pytest.param(function, argument, case, value, id=case_id, marks=marks))
    return params


CASES = _cases()


def _good_kwargs(entry: Entry, tmp_path: Any) -> dict[str, Any]:
    return {name: _resolve(arg.good, tmp_path) for name, arg in entry.args.items()}


def _resolve(value: Any, tmp_path: Any) -> Any:
    """Shared objects are built on first use (their factories are cached); paths go to ``tmp_path``."""
    if hasattr(value, "cache_info"):
        return value()
    if isinstance(value, str) and value.startswith("TMP/"):
        return str(tmp_path / value.removeprefix("TMP/"))
    return value


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """One folder for the files the cases write (a tmp_path per case would cost more than the case)."""
    return tmp_path_factory.mktemp("bad_inputs")


def test_the_table_generates_enough_cases() -> None:
    assert len(CASES) > 1000, len(CASES)


# ---- independent references of the valid calls ----------------------------------------------------------------


def _two_link_hand(lengths: Any, q: Any) -> np.ndarray:
    """Hand of a two-link planar arm, the textbook closed form (eqs. 31-32): l1 (cos q1, sin q1) + l2 (cos(q1 +
    q2), sin(q1 + q2))."""
    (l1, l2), q = lengths, np.asarray(q, dtype=float)
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    return np.stack([l1 * np.cos(q1) + l2 * np.cos(q12), l1 * np.sin(q1) + l2 * np.sin(q12)], axis=-1)


def _rotation(axis: str, angle: float) -> np.ndarray:
    return np.asarray(Rotation.from_euler(axis, angle).as_matrix())


def _human_pose(arm: mr.HumanArm, q: Any) -> tuple[np.ndarray, np.ndarray]:
    """Hand rotation and position of the right HumanArm from its module docstring's conventions, with rotation
    matrices (no product of exponentials): shoulder Rz Rx Ry, elbow and forearm Rx Ry, wrist Rz Rx, segments
    along +y."""
    q = np.asarray(q, dtype=float)
    shoulder = _rotation("z", q[0]) @ _rotation("x", q[1]) @ _rotation("y", q[2])
    elbow = _rotation("x", q[3]) @ _rotation("y", q[4])
    wrist = _rotation("z", q[5]) @ _rotation("x", q[6])
    y = np.array([0.0, 1.0, 0.0])
    hand = shoulder @ (arm.upper_arm * y + elbow @ (arm.forearm * y + wrist @ (arm.hand_length * y)))
    return shoulder @ elbow @ wrist, hand


def _central_differences(function: Callable[[np.ndarray], np.ndarray], q: Any, step: float = 1e-6) -> np.ndarray:
    """d function / d q, (m, n), by central differences (truncation ~ step^2, rounding ~ 1e-16 / step)."""
    q = np.asarray(q, dtype=float)
    columns = [(function(q + step * e) - function(q - step * e)) / (2.0 * step) for e in np.eye(q.size)]
    return np.stack(columns, axis=-1)


def _paper_plan(start: Any, goal: Any, lag: float = 0.0) -> mr.Motion:
    """The law aimed at the goal itself, no settling, sampled at 1 kHz: a motion of the same law as
    ``FeedbackLaw(solve_gains(0.25, 0.5, goal))`` (the compiled rollout, not the law's __call__)."""
    return mr.reach(start, goal, 0.5, sigma=0.25, settle=0.0, rate=1000.0, aim="paper", lag=lag)


def _closed_loop(law: mr.FeedbackLaw, start: Any, times: np.ndarray) -> np.ndarray:
    """q at ``times`` of the closed loop qdd = law(t, q, qd) from rest at ``start``, by a tight solve_ivp."""
    n = len(start)
    solution = solve_ivp(
        lambda t, y: np.concatenate([y[n:], law(min(t, 0.5), y[:n], y[n:])]),
        (0.0, float(times[-1])),
        np.concatenate([start, np.zeros(n)]),
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        t_eval=times,
    )
    return np.asarray(solution.y[:n].T)


def _law_call(call: Callable[..., np.ndarray], u: np.ndarray, kw: dict[str, Any], plan: mr.Motion) -> None:
    """u = call(t, q, qd[, qdd]) is affine in the state and, on ``plan``, the plan's own command (qdd, plus
    lag * qddd with a lag): the two determine u at any state."""
    i = int(np.argmin(np.abs(plan.t - kw["t"])))
    assert abs(plan.t[i] - kw["t"]) < 1e-12, "the plan has a sample at t"
    on_plan = [plan.q[i], plan.qd[i]] + ([plan.qdd[i]] if "qdd" in kw else [])
    expected_on_plan = plan.qdd[i] + plan.lag * plan.qddd[i]
    np.testing.assert_allclose(call(plan.t[i], *on_plan), expected_on_plan, rtol=1e-6, atol=1e-6)
    given = [np.asarray(kw[key], dtype=float) for key in ("q", "qd", "qdd") if key in kw]
    middle = [(x + y) / 2.0 for x, y in zip(given, on_plan, strict=True)]
    affine = 2.0 * call(kw["t"], *middle) - call(kw["t"], *on_plan)
    np.testing.assert_allclose(u, affine, rtol=1e-9, atol=1e-9)


def _starts_and_lands(m: mr.Motion, kw: dict[str, Any]) -> None:
    """The method's boundary conditions: the motion starts at rest at ``start`` and lands at rest at ``goal``."""
    assert m.t[0] == 0.0
    np.testing.assert_array_equal(m.q[0], kw["start"])
    np.testing.assert_array_equal(m.qd[0], 0.0)
    np.testing.assert_allclose(m.q[-1], kw["goal"], atol=1e-9)
    np.testing.assert_allclose(m.qd[-1], 0.0, atol=1e-9)


def _reach(m: mr.Motion, kw: dict[str, Any]) -> None:
    _starts_and_lands(m, kw)
    assert m.t[-1] == pytest.approx(kw["duration"] + kw["settle"], abs=1e-12)
    assert np.diff(m.t).max() <= 1.0 / kw["rate"] + 1e-12


def _reach_arm(m: mr.Motion, kw: dict[str, Any]) -> None:
    _starts_and_lands(m, kw)
    np.testing.assert_array_equal(m.sigma, sigma_tables.planar(kw["start"], kw["goal"]))  # sigma="auto"
    np.testing.assert_allclose(m.hand, _two_link_hand([0.35, 0.35], m.q), atol=1e-12)


def _reach_goal_hand(m: mr.Motion, kw: dict[str, Any]) -> None:
    np.testing.assert_array_equal(m.q[0], kw["start"])
    np.testing.assert_allclose(_two_link_hand([0.35, 0.35], m.q[-1]), kw["goal_hand"], atol=1e-6)


def _gains(g: mr.Gains, kw: dict[str, Any]) -> None:
    np.testing.assert_allclose(g.t, np.linspace(0.0, kw["duration"], kw["n_intervals"] + 1), atol=1e-15)
    assert g.k.shape == (kw["n_intervals"] + 1, 2, 5) and g.k0.shape == g.t.shape
    times = np.linspace(0.0, 0.45, 10)  # the law's closed loop is the paper-aimed rollout of the same input
    plan = mr.reach([0.0, 1.0], kw["goal"], 0.5, sigma=kw["sigma"], weights=kw["weights"], settle=0.0, aim="paper")
    np.testing.assert_allclose(_closed_loop(mr.FeedbackLaw(g), [0.0, 1.0], times), plan.at(times).q, atol=1e-9)


def _feedback_law(made: mr.FeedbackLaw, kw: dict[str, Any]) -> None:
    """Its closed loop, integrated by solve_ivp, is the compiled rollout of the same input (tolerance: both
    integrations are ~1e-11 accurate; the rollout samples exactly, no interpolation)."""
    plan = _paper_plan([0.0, 1.0], [0.5, 1.5])
    rows = np.flatnonzero(plan.t <= 0.45)[::50]
    np.testing.assert_allclose(_closed_loop(made, [0.0, 1.0], plan.t[rows]), plan.q[rows], atol=1e-9)


def _feedback_gains(gains: np.ndarray, kw: dict[str, Any]) -> None:
    """feedback(t) holds -du/dq and -du/dqd of the law's __call__ (exact: the law is affine in the state)."""
    t = np.atleast_1d(np.asarray(kw["t"], dtype=float))
    assert gains.shape == (t.size, 2, 3)
    for k, time in enumerate(t):
        base = law()(time, [0.0, 1.0], [0.0, 0.0])
        for joint in range(2):
            step = np.eye(2)[joint]
            np.testing.assert_allclose(
                law()(time, [0.0, 1.0] + step, [0.0, 0.0]) - base, -gains[k, :, 0] * step, atol=1e-9
            )
            np.testing.assert_allclose(law()(time, [0.0, 1.0], step) - base, -gains[k, :, 1] * step, atol=1e-9)


def _position_gain(gain: np.ndarray, kw: dict[str, Any]) -> None:
    np.testing.assert_array_equal(gain, law().feedback(kw["t"])[..., 0])


def _controller(controller: mr.ReachController, kw: dict[str, Any]) -> None:
    plan = mr.reach(**kw)
    t = plan.t[plan.t <= kw["duration"]][::50]
    state = plan.at(t)
    for k, time in enumerate(t):  # on its own plan, the controller commands the plan's acceleration
        np.testing.assert_allclose(controller(time, state.q[k], state.qd[k]), state.qdd[k], rtol=1e-6, atol=1e-6)


def _moments_start(moments: Any, kw: dict[str, Any]) -> None:
    np.testing.assert_allclose(moments.mean[0], [*kw["start"], 0.0], atol=1e-15)
    np.testing.assert_allclose(moments.cov[0], 0.0, atol=1e-15)
    plan = mr.reach(
        kw["start"], kw["goal"], kw["duration"], sigma=kw["sigma"], weights=kw["weights"], settle=0.0, aim="paper"
    )
    state = plan.at(kw["times"])  # the mean of the linear SDE is the noise-free motion
    np.testing.assert_allclose(moments.mean, np.concatenate([state.q, state.qd], axis=-1), atol=1e-6)
    mean, cov = mr.endpoint_moments(kw["start"], kw["goal"], kw["duration"], sigma=kw["sigma"], weights=kw["weights"])
    np.testing.assert_allclose(moments.mean[-1], mean, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(moments.cov[-1], cov, rtol=1e-6, atol=1e-12)


def _endpoint(result: tuple[np.ndarray, np.ndarray], kw: dict[str, Any]) -> None:
    mean, cov = result
    plan = mr.reach(
        kw["start"], kw["goal"], kw["duration"], sigma=kw["sigma"], weights=kw["weights"], settle=0.0, aim="paper"
    )
    np.testing.assert_allclose(mean, [plan.q[-1, 0], plan.qd[-1, 0]], atol=1e-6)
    np.testing.assert_allclose(cov, cov.T, atol=0.0)
    assert np.linalg.eigvalsh(cov).min() > 0.0


def _ensemble(ensemble: Any, kw: dict[str, Any]) -> None:
    assert ensemble.q.shape == (kw["n_samples"], ensemble.t.size, 2) and ensemble.t[0] == 0.0
    assert ensemble.t[-1] == pytest.approx(kw["duration"])
    np.testing.assert_allclose(np.diff(ensemble.t), kw["dt"] * kw["save_every"], atol=1e-12)
    np.testing.assert_array_equal(ensemble.q[:, 0], np.broadcast_to(kw["start"], (kw["n_samples"], 2)))
    np.testing.assert_array_equal(ensemble.qd[:, 0], 0.0)


def _panda(arm: Any, kw: dict[str, Any]) -> None:
    """Franka's published kinematics (DH: d1 0.333, d3 0.316, d5 0.384, a7 0.088, flange 0.107, hand TCP 0.1034 m):
    at q = 0 the tool centre point is at (0.088, 0, 0.333 + 0.316 + 0.384 - 0.107 - 0.1034) m."""
    assert arm.n_joints == 7
    np.testing.assert_allclose(arm.fk(np.zeros(7)), [0.088, 0.0, 0.8226], atol=1e-4)


def _human_right_arm(arm: Any, kw: dict[str, Any]) -> None:
    """The hand point is the tip frame's origin moved by tip_offset in that frame: fk = p + R offset."""
    bare = load_human_right_arm(tip_offset=(0.0, 0.0, 0.0))
    for q in random_postures(arm, 3, seed=1):
        pose = bare.fk_pose(q)
        np.testing.assert_allclose(arm.fk(q), pose[:3, 3] + pose[:3, :3] @ kw["tip_offset"], atol=1e-12)


def _ik(q: np.ndarray, kw: dict[str, Any]) -> None:
    np.testing.assert_allclose(_two_link_hand([0.35, 0.35], q), kw["target_position"], atol=kw["tolerance"])
    x, y = kw["target_position"]  # the law of cosines fixes the elbow angle up to its sign
    assert abs(q[1]) == pytest.approx(np.arccos((x * x + y * y - 2 * 0.35**2) / (2 * 0.35**2)), abs=1e-5)


def _ik_orientation(q: np.ndarray, kw: dict[str, Any]) -> None:
    rotation, hand = _human_pose(human_arm(), q)
    np.testing.assert_allclose(hand, kw["target_position"], atol=1e-6)
    angle = Rotation.from_matrix(rotation @ np.asarray(kw["target_orientation"]).T).magnitude()
    assert angle <= 1e-6 * (1 + 1e-9)  # solve_ik's orientation_tolerance


def _spatial_sigma(result: np.ndarray, kw: dict[str, Any]) -> None:
    """The 7-DOF mapping recomputed from the module docstring with rotation matrices of the shoulder."""
    start, goal = np.asarray(kw["q_start"]), np.asarray(kw["q_goal"])

    def shoulder(q: np.ndarray) -> np.ndarray:
        return _rotation("z", q[0]) @ _rotation("x", q[1]) @ _rotation("y", q[2])

    rotvec = Rotation.from_matrix(shoulder(goal) @ shoulder(start).T).as_rotvec()
    alpha = float(np.linalg.norm(rotvec))
    omega = rotvec / alpha
    elbow_axis = shoulder(start) @ [1.0, 0.0, 0.0]
    q_s = alpha if omega @ elbow_axis >= 0.0 else -alpha
    sigma_s, sigma_e = sigma_tables.planar([0.0, start[3]], [q_s, goal[3]], out_of_range="ignore")
    axes = [np.array([0.0, 0.0, 1.0]), _rotation("z", start[0]) @ [1.0, 0.0, 0.0]]
    axes.append(_rotation("z", start[0]) @ _rotation("x", start[1]) @ [0.0, 1.0, 0.0])
    expected = np.full(7, sigma_e)
    expected[int(np.argmax(np.abs(np.array(axes) @ omega)))] = sigma_s
    np.testing.assert_allclose(result, expected, rtol=1e-12)


def _planar_sigma(result: np.ndarray, kw: dict[str, Any]) -> None:
    """q2(0) = 1.5 rad is row 9 of the table, the heading atan2(-0.25, 0.25) = 315 deg its column 63."""
    table = sigma_tables.active_table()
    assert table.q2_start[9] == pytest.approx(1.5) and np.degrees(table.heading[63]) == pytest.approx(315.0)
    np.testing.assert_allclose(result, [table.sigma1[9, 63], table.sigma2[9, 63]], rtol=1e-12)


def _saved_preset(path: Any, kw: dict[str, Any]) -> None:
    assert Path(path).read_text() == PRESET.to_json()
    assert mr.load_preset(str(path)) == PRESET


def _shipped_preset(preset: Preset, kw: dict[str, Any]) -> None:
    text = resources.files("mvreach").joinpath("data", "preset_human.json").read_text()
    assert preset == preset_from_dict(json.loads(text))


def _preset_weights(n: int) -> np.ndarray:
    """diag(D) of PRESET by its docstring: 1, velocity_weight, acceleration_factor * velocity_weight * lag^2."""
    return np.repeat([1.0, 0.05, 2.0 * 0.05 * 0.04**2], n)


def _preset_arguments(sigma: list[float], n: int) -> Callable[[Any, dict[str, Any]], None]:
    def check(arguments: dict[str, Any], kw: dict[str, Any]) -> None:
        np.testing.assert_array_equal(arguments["sigma"], sigma)
        np.testing.assert_allclose(arguments["weights"], _preset_weights(n), rtol=1e-15)
        assert arguments["lag"] == 0.04
        assert arguments["settle"] == pytest.approx(kw["duration"] * 0.25 / 0.75, rel=1e-15)

    return check


HUMAN_SIGMA = [0.1, 0.1, 0.1, 0.2, 0.3, 0.3, 0.3]  # PRESET's groups on HumanArm's joints (shoulder 0-2, elbow 3)


def _check(condition: Callable[[Any, dict[str, Any]], bool]) -> Callable[[Any, dict[str, Any]], None]:
    def check(result: Any, kw: dict[str, Any]) -> None:
        assert condition(result, kw), f"reference does not hold for {result!r}"

    return check


def _close(expected: Callable[[dict[str, Any]], Any], atol: float = 1e-12) -> Callable[[Any, dict[str, Any]], None]:
    return lambda result, kw: np.testing.assert_allclose(result, expected(kw), atol=atol)


def _path_metrics(result: Any, kw: dict[str, Any]) -> None:
    speed = metrics.speed(kw["t"], kw["path"])
    assert result.path_area == metrics.path_area(kw["path"]) == pytest.approx(0.125)
    assert result.max_deviation_ratio == metrics.max_deviation_ratio(kw["path"]) == pytest.approx(0.25)
    assert result.peak_time_ratio == metrics.peak_time_ratio(kw["t"], speed, kw["duration"])
    assert result.peak_to_mean_speed == metrics.peak_to_mean_speed(kw["t"], speed)


def _motion_dict(d: dict[str, Any], kw: dict[str, Any]) -> None:
    m = kw["motion"]
    assert d["duration"] == m.duration and d["settle"] == m.settle
    for key in ("t", "q", "qd", "qdd"):
        np.testing.assert_array_equal(d[key], getattr(m, key))


def _joint_trajectory(d: dict[str, Any], kw: dict[str, Any]) -> None:
    m = kw["motion"]
    assert len(d["points"]) == m.t.size
    for k, point in enumerate(d["points"]):
        np.testing.assert_array_equal(point["positions"], m.q[k])
        np.testing.assert_array_equal(point["velocities"], m.qd[k])
        stamp = point["time_from_start"]
        assert stamp["sec"] + 1e-9 * stamp["nanosec"] == pytest.approx(m.t[k], abs=1e-9)


def _written_motion(path: Any, kw: dict[str, Any]) -> None:
    assert json.loads(Path(path).read_text()) == export.to_dict(kw["motion"])


def _urdf_arm(arm: mr.UrdfArm, kw: dict[str, Any]) -> None:
    """PLANAR_URDF: two 0.3 m links about z, limits +-3 rad, speed limits 1 rad/s; the hand point offset by
    tip_offset (along z, the joints' axis)."""
    q = np.array([0.25, 1.0])
    np.testing.assert_allclose(arm.fk(q), [*_two_link_hand([0.3, 0.3], q), kw["tip_offset"][2]], atol=1e-12)
    np.testing.assert_array_equal(arm.limits, [[-3.0, 3.0], [-3.0, 3.0]])
    np.testing.assert_array_equal(arm.max_velocity, [1.0, 1.0])
    np.testing.assert_array_equal(arm.max_acceleration, [10.0, 10.0])
    np.testing.assert_array_equal(arm.max_jerk, kw["max_jerk"])


def _human_built(arm: mr.HumanArm, kw: dict[str, Any]) -> None:
    length = kw["upper_arm"] + kw["forearm"] + kw["hand_length"]
    assert arm.reach == pytest.approx(length)
    np.testing.assert_allclose(arm.fk(np.zeros(7)), [0.0, length, 0.0], atol=1e-15)  # straight ahead, +y
    np.testing.assert_array_equal(arm.limits, kw["limits"])
    for q in random_postures(arm, 3, seed=2):
        np.testing.assert_allclose(arm.fk(q), _human_pose(arm, q)[1], atol=1e-12)


def _left_arm(arm: mr.HumanArm, kw: dict[str, Any]) -> None:
    """Winter's ratios of the height, and the left arm is the right one mirrored in x = 0 (module docstring)."""
    np.testing.assert_allclose([arm.upper_arm, arm.forearm, arm.hand_length], np.array([0.186, 0.146, 0.108]) * 1.75)
    right = mr.HumanArm.from_height(1.75)
    for q in random_postures(arm, 3, seed=3):
        np.testing.assert_allclose(arm.fk(q), np.diag([-1.0, 1.0, 1.0]) @ right.fk(q), atol=1e-12)


def _human_fk_pose(pose: np.ndarray, kw: dict[str, Any]) -> None:
    rotation, hand = _human_pose(human_arm(), kw["q"])
    np.testing.assert_allclose(pose[:3, :3], rotation, atol=1e-12)
    np.testing.assert_allclose(pose[:3, 3], hand, atol=1e-12)
    np.testing.assert_array_equal(pose[3], [0.0, 0.0, 0.0, 1.0])


def _no_violations(report: Any, kw: dict[str, Any]) -> None:
    assert report.joint_names == () and not report.any  # the planar arm has no limits
    np.testing.assert_array_equal(report.below, 0.0)
    np.testing.assert_array_equal(report.above, 0.0)
    np.testing.assert_array_equal(report.first_sample, [-1, -1])


def _table_in_use(result: Any, kw: dict[str, Any]) -> None:
    shipped = sigma_tables.shipped_table()
    np.testing.assert_array_equal(sigma_tables.active_table().sigma1, shipped.sigma1)
    np.testing.assert_array_equal(sigma_tables.active_table().sigma2, shipped.sigma2)


#: function -> check of its valid call's result against an independent reference: (result, kwargs) -> None.
REFERENCES: dict[str, Callable[[Any, dict[str, Any]], None]] = {
    "reach": _reach,
    "reach[lag]": _starts_and_lands,
    "reach[arm]": _reach_arm,
    "reach[goal_hand]": _reach_goal_hand,
    "solve_gains": _gains,
    "FeedbackLaw": _feedback_law,
    "FeedbackLaw.__call__": lambda u, kw: _law_call(law(), u, kw, _paper_plan([0.0, 1.0], [0.5, 1.5])),
    "FeedbackLaw.__call__[lag]": lambda u, kw: _law_call(lag_law(), u, kw, _paper_plan([0.0, 1.0], [0.5, 1.5], 0.05)),
    "FeedbackLaw.feedback": _feedback_gains,
    "FeedbackLaw.position_gain": _position_gain,
    "ReachController": _controller,
    "ReachController.__call__": lambda u, kw: _law_call(
        controller(), u, kw, mr.reach([0.0, 1.0], [0.5, 1.5], 0.5, sigma=0.25)
    ),
    "simulate": _ensemble,
    "state_moments": _moments_start,
    "endpoint_moments": _endpoint,
    "default_weights": _close(lambda kw: [1.0, 1.0, 0.1, 0.1], atol=0.0),
    "metrics.path_area": _close(lambda kw: 0.5 * 1.0 * 0.25),  # a triangle: base 1, height 0.25
    "metrics.max_deviation_ratio": _close(lambda kw: 0.25 / 1.0),  # deviation 0.25, chord 1
    "metrics.speed": _close(lambda kw: np.linalg.norm(np.gradient(np.asarray(PATH3), T3, axis=0), axis=1)),
    "metrics.peak_time_ratio": _close(lambda kw: 0.5 / 1.0),
    "metrics.peak_to_mean_speed": _close(lambda kw: 1.0 / 0.5),  # the mean of the triangle profile is 0.5
    "metrics.path_metrics": _path_metrics,
    "metrics.fitts_fit": _check(
        lambda fit, kw: (
            np.allclose([fit.slope, fit.intercept, fit.r_squared], [0.125, 0.25, 1.0], atol=1e-12)
            and np.allclose(fit.index_of_difficulty, [2.0, 3.0, 4.0], atol=1e-12)
        )  # log2(2 A / W), 0.5 + 0.125 s/bit
    ),
    "PlanarArm": _check(
        lambda arm, kw: (
            np.allclose(arm.fk([0.25, 1.0]), _two_link_hand(kw["lengths"], [0.25, 1.0]), atol=1e-15)
            and np.array_equal(arm.limits, kw["limits"])
        )
    ),
    "PlanarArm.fk": _close(lambda kw: _two_link_hand([0.35, 0.35], kw["q"])),
    "PlanarArm.jacobian": _close(
        lambda kw: _central_differences(lambda q: _two_link_hand([0.35, 0.35], q), kw["q"]), 1e-8
    ),
    "HumanArm": _human_built,
    "HumanArm.from_height": _left_arm,
    "HumanArm.fk": _close(lambda kw: _human_pose(human_arm(), kw["q"])[1]),
    "HumanArm.fk_pose": _human_fk_pose,
    "HumanArm.jacobian": _close(
        lambda kw: _central_differences(lambda q: _human_pose(human_arm(), q)[1], kw["q"]), 1e-8
    ),
    "UrdfArm": _urdf_arm,
    "UrdfArm.fk": _close(lambda kw: [*_two_link_hand([0.3, 0.3], kw["q"]), 0.0]),
    "load_arm": _check(lambda arm, kw: np.allclose(arm.fk(np.zeros(7)), [0.0, 0.44 * 1.75, 0.0])),  # Winter's ratios
    "arms.load_panda": _panda,
    "arms.load_human_right_arm": _human_right_arm,
    "limit_violations": _no_violations,
    "require_within_limits": _close(lambda kw: kw["q"], atol=0.0),
    "solve_ik": _ik,
    "solve_ik[orientation]": _ik_orientation,
    "load_preset": _shipped_preset,
    "Preset": _check(lambda p, kw: all(getattr(p, key) == value for key, value in kw.items() if key != "provenance")),
    "Preset.reach_arguments": _preset_arguments(HUMAN_SIGMA, 7),
    "Preset.reach_arguments[groups]": _preset_arguments([0.1, 0.1, 0.2, 0.3], 4),
    "Preset.weights": _close(lambda kw: _preset_weights(7), atol=1e-18),
    "Preset.reach_kwargs": _check(
        lambda a, kw: a["duration"] == 0.75 and a["settle"] == 0.25 and np.array_equal(a["sigma"], HUMAN_SIGMA)
    ),
    "preset_from_dict": _check(lambda p, kw: p == PRESET),
    "Preset.save": _saved_preset,
    "sigma.use_table": _table_in_use,
    "sigma.planar": _planar_sigma,
    "sigma.spatial": _spatial_sigma,
    "sigma.for_arm": _check(lambda s, kw: np.array_equal(s, [sigma_tables.planar(kw["start"], kw["goal"])])),
    "export.to_dict": _motion_dict,
    "export.to_joint_trajectory": _joint_trajectory,
    "export.write_motion": _written_motion,
}


@pytest.mark.parametrize("function", list(FUNCTIONS))
def test_valid_call_matches_its_reference(function: str, workdir: Any) -> None:
    """The base call of every row is valid (each case fails only because of the argument it changes) and gives
    what an independent reference says: a closed form, another route to the same number, or a property of the
    method (see :data:`REFERENCES`). A row without a reference fails."""
    entry = FUNCTIONS[function]
    kwargs = _good_kwargs(entry, workdir)
    result = entry.call(**kwargs)
    assert function in REFERENCES, f"{function}: no reference for its valid call in REFERENCES"
    REFERENCES[function](result, kwargs)


def test_every_reference_has_its_row() -> None:
    assert set(REFERENCES) == set(FUNCTIONS)


def _canonical(value: Any) -> Any:
    """The plain form of an accepted value: a Python number or str for a numpy scalar, a 0-d array or a
    Fraction, an ndarray for a list. The function must treat the accepted value exactly as this form."""
    if isinstance(value, Fraction):
        return float(value)
    if isinstance(value, np.generic | np.ndarray) and np.ndim(value) == 0:
        return value.item()
    if isinstance(value, list):
        return np.array(value, dtype=float)
    raise AssertionError(f"no canonical form for {value!r}")


def _same(a: Any, b: Any, where: str = "result") -> None:
    """``a`` and ``b`` hold the same values, exactly: arrays (values and dtype), numbers, strings, containers,
    dataclasses (the fields in their repr) and other objects (their attributes, methods left out)."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    if dataclasses.is_dataclass(a):
        for item in dataclasses.fields(a):
            if item.repr:
                _same(getattr(a, item.name), getattr(b, item.name), f"{where}.{item.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype, f"{where}: dtype {a.dtype} != {b.dtype}"
        np.testing.assert_array_equal(a, b, err_msg=where)
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), f"{where}: keys {sorted(a)} != {sorted(b)}"
        for key in a:
            _same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), f"{where}: length {len(a)} != {len(b)}"
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{k}]")
    elif isinstance(a, float | np.floating):
        assert a == b or (math.isnan(a) and math.isnan(b)), f"{where}: {a!r} != {b!r}"
    elif a is None or isinstance(a, int | str | bool | np.generic | Path):
        assert a == b, f"{where}: {a!r} != {b!r}"
    else:
        attributes = {key: value for key, value in vars(a).items() if not callable(value)}
        other = {key: value for key, value in vars(b).items() if not callable(value)}
        assert attributes.keys() == other.keys(), f"{where}: attributes differ"
        for key in attributes:
            if not isinstance(attributes[key], threading.local):
                _same(attributes[key], other[key], f"{where}.{key}")


@pytest.mark.filterwarnings("ignore::mvreach.sigma.SigmaRangeWarning")
@pytest.mark.parametrize(("function", "argument", "case", "value"), CASES)
def test_bad_input(function: str, argument: str, case: str, value: Any, workdir: Any) -> None:
    """Each invalid value is refused naming its argument; each accepted form ("accept-" cases: numpy scalars,
    0-d arrays, a Fraction, a list) gives exactly what its plain form gives."""
    entry = FUNCTIONS[function]
    arg = entry.args[argument]
    kwargs = _good_kwargs(entry, workdir)
    kwargs[argument] = _resolve(value, workdir)
    if case.startswith("accept-"):
        accepted = entry.call(**kwargs)
        kwargs[argument] = _canonical(value)
        _same(accepted, entry.call(**kwargs))
        return
    with pytest.raises((ValueError, TypeError)) as caught:
        entry.call(**kwargs)
    message = str(caught.value)
    pattern = arg.match if arg.match is not None else re.escape(argument)
    assert re.match(rf"({pattern})\b", message), f"message does not start with {argument!r}: {message!r}"
    assert type(caught.value) in (ValueError, TypeError), f"a subclass {type(caught.value).__name__}: {message!r}"


# ---- regression tests of the fixes, one by one ---------------------------------------------------------------


@pytest.mark.parametrize("settle", [1e-300, 1e-20, 1e-12, 0.49e-6])
def test_tiny_settle_is_refused_naming_the_floor(settle: float) -> None:
    """A settle below 1e-6 x duration used to end 'at rest' by rounding (t_f + settle == t_f) or crash."""
    with pytest.raises(ValueError, match=r"^settle must be 0 or at least 1e-06 x duration = 5e-07 s"):
        mr.reach([0.0, 1.0], [0.5, 1.5], 0.5, sigma=0.25, settle=settle)
    with pytest.raises(ValueError, match=r"^settle must be 0 or at least"):
        mr.ReachController([0.0, 1.0], [0.5, 1.5], 0.5, sigma=0.25, settle=settle)


def test_settle_at_the_floor_ends_at_rest_after_t_f() -> None:
    duration = 0.5
    motion = mr.reach([0.0, 1.0], [0.5, 1.5], duration, sigma=0.25, settle=MIN_SETTLE_RATIO * duration)
    # the settling phase is a real interval; t_f, 5e-7 s before the end, is no sample of its own (the last interval
    # is at least half a period, core/sampling.MIN_LAST_INTERVAL)
    assert motion.t[-1] > duration >= motion.t[-2]
    assert np.abs(motion.q[-1] - [0.5, 1.5]).max() < 1e-12
    assert np.abs(motion.qd[-1]).max() < 1e-9 * np.abs(motion.qd[-2]).max()
    assert np.isfinite(motion.qddd).all()
    assert mr.reach([0.0], [0.5], duration, sigma=0.25, settle=0.0).t[-1] == duration  # 0 stays valid


def test_preset_settle_fraction_has_the_same_floor() -> None:
    with pytest.raises(ValueError, match=r"^settle_fraction must be 0 or at least 1e-06"):
        Preset(0.1, 0.2, 0.3, velocity_weight=0.05, settle_fraction=1e-9)
    assert Preset(0.1, 0.2, 0.3, velocity_weight=0.05, settle_fraction=0.0).settle_fraction == 0.0


def test_times_that_do_not_increase_name_their_context_once() -> None:
    from mvreach._checks import increasing_times

    with pytest.raises(ValueError) as refused:
        increasing_times("motion 'mvreach': t", [0.0, 0.0, 1.0])
    assert str(refused.value) == "motion 'mvreach': t must be strictly increasing, got t[1] = 0 after t[0] = 0"


@pytest.mark.parametrize(
    "t", [[0.0, 0.5, 0.25], [0.0, 0.5, 0.5], [1.0, 0.5, 0.0], [0.0, 0.0, 1.0]], ids=["back", "dup", "rev", "dup0"]
)
def test_metrics_refuse_times_that_do_not_increase(t: list[float]) -> None:
    profile = [0.0, 1.0, 0.0]
    for call in (
        lambda: metrics.peak_time_ratio(t, profile),
        lambda: metrics.peak_to_mean_speed(t, profile),
        lambda: metrics.speed(t, PATH3),
        lambda: metrics.path_metrics(t, PATH3),
    ):
        with pytest.raises(ValueError, match=r"^t must be strictly increasing, got t\[\d\] = "):
            call()


@pytest.mark.parametrize(
    ("amplitudes", "widths"),
    [(0.25, [0.0625] * 3), ([0.25, 0.5, 1.0], [0.0625, 0.125, 0.25]), (1.0, [0.1, 0.1 * (1 + 1e-13), 0.1])],
    ids=["equal-widths", "same-ratio", "equal-to-rounding"],
)
def test_fitts_fit_refuses_one_index_of_difficulty(amplitudes: Any, widths: list[float]) -> None:
    with pytest.raises(ValueError, match=r"^widths and amplitudes must give at least two different indices"):
        metrics.fitts_fit([0.5, 0.625, 0.75], amplitudes, widths)


def test_fitts_fit_still_fits_close_indices() -> None:
    widths = np.array([0.1, 0.1 * (1 - 1e-6), 0.1 * (1 - 2e-6)])
    difficulty = np.log2(2 * 0.3 / widths)
    fit = metrics.fitts_fit(0.2 + 0.15 * difficulty, 0.3, widths)
    assert fit.slope == pytest.approx(0.15, rel=1e-4)


@pytest.mark.parametrize(
    ("value", "error", "message"),
    [
        ([0.25, 0.5j], TypeError, "complex numbers"),
        (np.array([0.25, 0.5]) + 0j, TypeError, "complex numbers"),
        (True, TypeError, "bool"),
        ([0.25, True], TypeError, "bool"),
        (np.array([np.datetime64("2024-01-01")] * 2), TypeError, "datetime64"),
        (np.array([1, 2], dtype="timedelta64[s]"), TypeError, "timedelta64"),
        (np.array([Opaque(), Opaque()]), TypeError, "Opaque"),
        ([[0.25], [0.5, 0.5]], ValueError, "ragged"),
        ([["0.25", "0.5"]], TypeError, "strings"),
        ({"sigma": 0.25}, TypeError, "dict"),
        ((s for s in [0.25, 0.5]), TypeError, "generator"),
    ],
)
def test_sigma_of_reach_refuses_what_numpy_would_convert_or_choke_on(value: Any, error: type, message: str) -> None:
    with pytest.raises(error, match=rf"^sigma must .*{message}"):
        mr.reach([0.0, 1.0], [0.5, 1.5], 0.5, sigma=value)


@pytest.mark.parametrize(
    "duration", [np.float64(0.5), np.array(0.5), np.float32(0.5), Fraction(1, 2)], ids=lambda v: type(v).__name__
)
def test_0d_numpy_scalars_are_accepted_and_give_the_same_motion(duration: Any) -> None:
    reference = mr.reach([0.0, 1.0], [0.5, 1.5], 0.5, sigma=0.25, settle=0.25)
    motion = mr.reach([0.0, 1.0], [0.5, 1.5], duration, sigma=np.array(0.25), settle=np.array(0.25))
    np.testing.assert_array_equal(motion.q, reference.q)
    assert type(motion.duration) is float


def test_load_preset_names_the_file_for_files_that_are_no_preset(workdir: Any) -> None:
    for name, content in [("list.json", b"[1, 2]"), ("binary.json", b"\xff\xfe\x00"), ("deep.json", b"[" * 100000)]:
        path = workdir / name
        path.write_bytes(content)
        with pytest.raises(ValueError, match=rf"^{re.escape(str(path))}: "):
            mr.load_preset(path)
        with pytest.raises(ValueError, match=rf"^{re.escape(str(path))}: "):
            mr.reach([0.0] * 7, [0.5] * 7, 0.5, preset=path)


def test_load_preset_takes_any_path_like(workdir: Any) -> None:
    class PathLike:
        def __fspath__(self) -> str:
            return str(workdir / "preset.json")

    PRESET.save(workdir / "preset.json")
    assert mr.load_preset(PathLike()) == PRESET


# ---- regression tests of the gaps closed in limits, arms and sigma (issue 11) --------------------------------


@pytest.mark.parametrize(
    ("value", "error", "message"),
    [
        (True, TypeError, "booleans"),
        (np.True_, TypeError, "booleans"),
        (2.0 + 1j, TypeError, "complex numbers"),
        ([1.0, True], TypeError, "a bool in it"),
        ([1.0, 2.0 + 0j], TypeError, "complex numbers"),
        (np.timedelta64(1, "s"), TypeError, "timedelta64"),
        ([[1.0], [2.0, 3.0]], ValueError, "a rectangular array"),
        ([1.0, NAN], ValueError, "not be NaN"),
        ([1.0, -INF], ValueError, r"> 0 \[rad/s\^2\] for every joint"),
        ([1.0, 2.0, 3.0], ValueError, r"a scalar or one value per joint \(2,\)"),
    ],
    ids=["bool", "numpy-bool", "complex", "bool-in-list", "complex-in-list", "timedelta", "ragged", "nan", "-inf", "3"],
)
def test_check_rate_limits_refuses_bools_complex_and_ragged_limits(value: Any, error: type, message: str) -> None:
    """The CLI and reach() rely on check_rate_limits; it used to turn True into 1.0 and drop imaginary parts."""
    with pytest.raises(error, match=rf"^max_acceleration must .*{message}"):
        check_rate_limits(None, value, None, 2)


def test_check_rate_limits_names_the_arms_own_limits_and_keeps_inf() -> None:
    class Arm:
        max_velocity = [2.0, 0.0]

    with pytest.raises(ValueError, match=r"^arm\.max_velocity must be > 0 \[rad/s\] for every joint"):
        check_rate_limits(None, None, None, 2, Arm())
    Arm.max_velocity = [2.0, INF]
    limits = check_rate_limits(None, np.float32(4.0), None, 2, Arm())
    assert limits is not None
    np.testing.assert_array_equal(limits.values, [[2.0, INF], [4.0, 4.0], [INF, INF]])


#: kind -> (make the arm from its limits, number of joints)
ARMS_WITH_LIMITS: dict[str, tuple[Callable[[Any], Any], int]] = {
    "planar": (lambda limits: mr.PlanarArm([0.35, 0.35], limits=limits), 2),
    "human": (lambda limits: mr.HumanArm(limits=limits), 7),
}


@pytest.mark.parametrize("kind", list(ARMS_WITH_LIMITS))
def test_arm_limits_name_the_crossed_row_and_are_copied(kind: str) -> None:
    make, n = ARMS_WITH_LIMITS[kind]
    limits = np.tile([-1.0, INF], (n, 1))
    arm = make(limits)
    limits[0, 0] = 0.5  # the caller's array changes afterwards: the arm keeps what it was given
    assert arm.limits[0, 0] == -1.0 and arm.limits[1, 1] == INF
    crossed = np.tile([-1.0, 1.0], (n, 1))
    crossed[1] = [1.0, 1.0]
    with pytest.raises(ValueError, match=r"^limits must have lower < upper in every row \[rad\], got limits\[1\] = "):
        make(crossed)
    with pytest.raises(TypeError, match=r"^limits must hold numbers, got a list with a bool in it"):
        make([[-1.0, True]] * n)


LIMIT_ELEMENTS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5), st.booleans())


@pytest.mark.fuzz
@settings(max_examples=budget(500, 10000))
@given(st.lists(st.lists(LIMIT_ELEMENTS, min_size=2, max_size=2), min_size=2, max_size=2))
def test_planar_arm_takes_exactly_the_real_limits_with_lower_below_upper(rows: list[list[Any]]) -> None:
    numbers = all(not isinstance(x, bool) for row in rows for x in row)
    if numbers and all(lower < upper for lower, upper in rows):  # NaN fails every comparison
        np.testing.assert_array_equal(mr.PlanarArm([0.35, 0.35], limits=rows).limits, rows)
    else:
        with pytest.raises((ValueError, TypeError), match=r"^limits must "):
            mr.PlanarArm([0.35, 0.35], limits=rows)


def test_require_within_limits_checks_and_applies_its_tolerance() -> None:
    arm = mr.PlanarArm([0.35, 0.35], limits=[[-1.0, 1.0], [-1.0, 1.0]])
    outside = [1.0 + 1e-3, 0.0]
    np.testing.assert_array_equal(require_within_limits(arm, "q", outside, tolerance=np.float64(2e-3)), outside)
    with pytest.raises(ValueError, match=r"^q breaks the limits of joint 'joint1'"):
        require_within_limits(arm, "q", outside, tolerance=0.0)
    with pytest.raises(ValueError, match=r"^tolerance must be >= 0, got -0.001"):
        require_within_limits(arm, "q", [1.0, 0.0], tolerance=-1e-3)  # used to refuse q at its limit instead


class _LimitsOnly:
    """Joint limits but no kinematics: enough for check_joint_positions, not for solve_ik."""

    n_joints = 2
    limits = np.tile([-3.0, 3.0], (2, 1))


def test_ik_functions_name_the_arm_attributes_they_miss() -> None:
    with pytest.raises(TypeError, match=r"^arm must be an Arm, got _LimitsOnly without joint_names, hand_dim, fk"):
        mr.solve_ik(_LimitsOnly(), [0.25, 0.5], [0.0, 1.0])
    with pytest.raises(TypeError, match=r"^arm must be an Arm, got _LimitsOnly without joint_names$"):
        mr.limit_violations(_LimitsOnly(), [[0.0, 4.0]])
    with pytest.raises(TypeError, match=r"^arm must be an Arm, got int without n_joints, limits$"):
        require_within_limits(3, "q", [0.0, 1.0])  # type: ignore[arg-type]


def test_for_arm_errors_name_arm_start_and_goal() -> None:
    arm = planar_arm()
    with pytest.raises(ValueError, match=r"^start and goal must have matching batch sizes"):
        sigma_tables.for_arm(arm, np.zeros((2, 2)), np.ones((3, 2)))
    with pytest.raises(ValueError, match=r"^goal must have 2 joints in its last axis"):
        sigma_tables.for_arm(arm, [0.0, 1.5], [0.25, 1.25, 0.0])
    three_links = mr.PlanarArm([0.3, 0.3, 0.2])
    with pytest.raises(ValueError, match=r"^arm must be a two-link planar arm .* for sigma='auto'; got PlanarArm"):
        sigma_tables.for_arm(three_links, np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match=r"^arm must be a two-link planar arm"):  # reach(sigma="auto") says it too
        mr.reach(np.zeros(3), np.full(3, 0.25), 0.5, sigma="auto", arm=three_links)

    class FloatJoints:
        n_joints = 2.0

    with pytest.raises(TypeError, match=r"^arm\.n_joints must be an integer"):
        sigma_tables.for_arm(FloatJoints(), [0.0, 1.5], [0.25, 1.25])
    np.testing.assert_array_equal(
        sigma_tables.for_arm(arm, [0.0, 1.5], [0.25, 1.25]), [sigma_tables.planar([0.0, 1.5], [0.25, 1.25])]
    )


def _bad_table_files(folder: Any) -> list[tuple[Any, type, str]]:
    table = sigma_tables.shipped_table()
    files = {
        "not-json.json": b"{",
        "list.json": b"[1]",
        "binary.json": b"\xff\xfe",
        "no-arrays.json": b'{"format": "mvreach.sigma_table"}',
        "bad-shape.json": table.to_json().replace('"sigma1": [', '"sigma1": [[1.0],', 1).encode(),
    }
    for name, content in files.items():
        (folder / name).write_bytes(content)
    return [
        (3, TypeError, "must be a path"),
        (b"t.json", TypeError, "must be a path"),
        ([1], TypeError, "must be a path"),
        ("", ValueError, "must be a non-empty path"),
        (folder, ValueError, "is a folder"),
        (folder / "missing.json", FileNotFoundError, "sigma table file not found"),
        ("t" * 5000 + ".json", ValueError, "cannot be read"),
        (folder / "not-json.json", ValueError, "Expecting"),
        (folder / "list.json", ValueError, "not a sigma table"),
        (folder / "binary.json", ValueError, "not UTF-8"),
        (folder / "no-arrays.json", ValueError, "the JSON has no q2_start, heading"),
        (folder / "bad-shape.json", ValueError, "sigma1 must be a rectangular array of numbers"),
    ]


def test_use_table_refuses_what_is_no_table_and_keeps_the_table_in_use(workdir: Any) -> None:
    """use_table used to drop the table in use before it read the new one, and let OSError / KeyError out."""
    shipped = sigma_tables.shipped_table()
    half = sigma_tables.SigmaTable(
        shipped.q2_start, shipped.heading, shipped.sigma1 * 0.5, shipped.sigma2 * 0.5, shipped.path_area,
        shipped.peak_time,
    )  # fmt: skip
    folder = workdir / "tables"
    folder.mkdir()
    try:
        assert sigma_tables.use_table(half) is half
        for value, error, message in _bad_table_files(folder):
            with pytest.raises(error, match=rf"^table .*{message}") as caught:
                sigma_tables.use_table(value)
            assert type(caught.value) is error, (value, caught.value)
            assert sigma_tables.active_table() is half, value
        half.save(folder / "half.json")
        loaded = sigma_tables.use_table(folder / "half.json")
        np.testing.assert_array_equal(loaded.sigma1, half.sigma1)
    finally:
        sigma_tables.use_table(None)
    assert sigma_tables.active_table() is shipped


# ---- fuzz: as_float_array on random nested lists ------------------------------------------------------------

ELEMENTS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**6), 10**6),
    st.booleans(),
    st.complex_numbers(allow_nan=False, allow_infinity=False, max_magnitude=10.0),
    st.none(),
    st.text(max_size=3),
)


def _shape(value: Any) -> tuple[int, ...] | None:
    """Shape of a nested list, None if ragged (items of different shapes, also of different depths)."""
    if not isinstance(value, list):
        return ()
    shapes = {_shape(item) for item in value}
    if None in shapes or len(shapes) > 1:
        return None
    inner = shapes.pop() if shapes else ()
    return None if inner is None else (len(value), *inner)


def _rectangular(value: Any) -> bool:
    return _shape(value) is not None


def _flat(value: Any) -> list[Any]:
    return [x for item in value for x in _flat(item)] if isinstance(value, list) else [value]


def _numeric(element: Any) -> bool:
    return isinstance(element, int | float) and not isinstance(element, bool) and math.isfinite(element)


@pytest.mark.fuzz
@settings(max_examples=budget(500, 20000))
@given(st.recursive(ELEMENTS, lambda inner: st.lists(inner, max_size=4), max_leaves=12))
def test_as_float_array_converts_exactly_the_real_finite_rectangular_inputs(value: Any) -> None:
    valid = _rectangular(value) and all(_numeric(x) for x in _flat(value))
    if valid:
        np.testing.assert_array_equal(as_float_array("x", value), np.array(value, dtype=float))
    else:
        with pytest.raises((ValueError, TypeError), match=r"^x must "):
            as_float_array("x", value)
