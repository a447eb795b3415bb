"""Dataset specs: a TOML file describing a dataset of motions, checked field by field before any work starts.

A spec (``mvreach dataset --template`` prints one)::

    seed = 0              # the seed every shard's own seed is spawned from
    count = 1000          # motions in the dataset
    shard_size = 250      # motions per shard (the last one may be smaller)
    format = "parquet"    # or "zarr": dense (motion, time, joint) arrays (mvreach.dataset.zarr_store)
    dtype = "float32"     # of the stored samples (t, q, qd, qdd, hand, noise paths), or "float64"

    [arm]
    name = "human"        # "human", "planar" (with lengths = [...] [m]), "panda", "ur5", "human_urdf", or
                          # urdf = "path/to/arm.urdf" with tip = "frame"

    [start]               # start postures: uniform in a joint box [rad] within the joint limits
    low = [...]
    high = [...]

    [goal]                # goals: a joint box [rad] (low / high), or a hand box [m] (hand_low / hand_high)
    low = [...]           # solved by inverse kinematics from each start
    high = [...]
    posture = "human"     # optional, a hand box's goal posture: "human" (the human posture model) or "nearest"
                          # (the inverse kinematics nearest the start) [default: as reach, "human" with
                          # preset = "human" on the human arm, else "nearest"]

    [motion]
    duration = 1.0        # t_f [s]; or durations = [0.8, 1.0, 1.2] (one drawn per motion), or
                          # durations = {low = 0.6, high = 1.4} (uniform [s]; step = 0.01 draws on a grid,
                          # and motions of one duration are planned as one batch: much faster); or, with
                          # limits, no duration at all (below); without limits, absent is 1 s
    max_velocity = 2.0    # optional limits on the continuous motion, settling included: a number or a list (n,)
    max_acceleration = 10.0   # [rad/s, rad/s^2, rad/s^3] > 0, inf for none; one not given is the arm's own
    max_jerk = 200.0      # (e.g. a URDF's velocity limits), as reach does; max_jerk needs lag > 0.
                          # With a duration, a motion that breaks a limit is refused (reach's check); without
                          # one, every motion is planned with duration=None on its own: the motion of
                          # shape_duration stretched in time by its own smallest factor k that meets every
                          # limit (stored per motion: duration, settle, time_scale = k)
    shape_duration = 1.0  # optional, without a duration: reach's shape_duration [s] (default 1 s)
    timing = "shape"      # optional, without a duration: reach's timing, "shape" or "fixed-sigma"
    sigma = "auto"        # a number, a list (n,), {low = .., high = ..} (uniform per joint), or "auto"
    preset = "human"      # optional, instead of sigma (its sigma, weights, lag and settle)
    rate = 100.0          # [Hz]
    settle = 0.3          # optional [s]
    lag = 0.0             # optional [s]
    weights = [...]       # optional diag(D) (2n,)

    [noise]               # optional: Monte Carlo sample paths of the noisy law (eq. 39) per motion
    samples = 20          # over [0, t_f] at the sample period: columns noise_t, noise_q, noise_hand

Every check raises ``ValueError`` (``TypeError`` for a wrong type) whose message starts with the field's
dotted name, e.g. ``motion.sigma``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mvreach.arms.factory import ArmFieldError
from mvreach.arms.factory import build_arm as make_arm
from mvreach.arms.protocols import Arm
from mvreach.dataset.draws import draw_hand_goal, hand_goal_model
from mvreach.dataset.probe import check_motion_rules
from mvreach.dataset.spec_fields import (
    box,
    fail,
    integer,
    parse_durations,
    parse_limits,
    parse_noise,
    parse_sigma,
    parse_timing,
    positive,
    table,
    vector,
    within_limits,
)
from mvreach.dataset.spec_types import (
    DTYPES,
    FORMATS,
    IK_PROBES,
    LIMIT_FIELDS,
    MAX_DURATION_STEPS,
    MAX_SHARDS,
    DatasetSpec,
    Durations,
    SpecError,
)
from mvreach.dataset.storage import file_digest
from mvreach.planning.limits import check_rate_limits
from mvreach.planning.preset import load_preset
from mvreach.planning.resolve import POSTURES

__all__ = [
    "MAX_DURATION_STEPS",
    "MAX_SHARDS",
    "TEMPLATE",
    "DatasetSpec",
    "Durations",
    "SpecError",
    "build_arm",
    "file_digest",
    "load_spec",
    "parse_spec",
    "preset_digest",
]


TEMPLATE = """\
# mvreach dataset spec: mvreach dataset SPEC --out DIR
seed = 0
count = 1000
shard_size = 250
format = "parquet"  # or "zarr" (dense arrays per shard)
dtype = "float32"   # of the stored samples; "float64" for the planner's full precision

[arm]
name = "human"

[start]  # joint box [rad], within the joint limits
low = [-0.8, -0.5, -0.3, 0.5, -0.5, -0.4, -0.2]
high = [0.0, 0.5, 0.3, 1.5, 0.5, 0.4, 0.1]

[goal]  # a joint box [rad] (low / high) or a hand box [m] (hand_low / hand_high, by inverse kinematics)
low = [-0.8, -0.5, -0.3, 0.5, -0.5, -0.4, -0.2]
high = [0.0, 0.5, 0.3, 1.5, 0.5, 0.4, 0.1]

[motion]
duration = 1.0   # t_f [s]; or durations = [0.8, 1.0, 1.2], or {low = 0.6, high = 1.4, step = 0.01}
sigma = "auto"   # a number, a list, {low = 0.5, high = 2.0}, or "auto"; or preset = "human" instead
rate = 100.0     # [Hz]
# max_velocity = 2.0       # optional limits [rad/s, rad/s^2, rad/s^3]: a number or a list; leave out duration
# max_acceleration = 10.0  # to plan each motion as the shortest of its shape within them (duration=None)

# [noise]        # Monte Carlo sample paths of the noisy law per motion, over [0, t_f]
# samples = 20
"""


def build_arm(arm: Mapping[str, Any]) -> Arm:
    """The arm of an ``[arm]`` table (:func:`mvreach.arms.factory.build_arm`); ``SpecError`` naming ``arm.name`` /
    ``arm.lengths`` / ``arm.urdf`` / ``arm.tip``."""
    try:
        return make_arm(
            arm.get("name"), lengths=arm.get("lengths"), urdf=arm.get("urdf"), tip=arm.get("tip"), prefix="arm."
        )
    except ArmFieldError as error:
        raise fail(f"arm.{error.field}", str(error)) from None


def _probe_hand_targets(arm: Arm, spec: DatasetSpec) -> None:
    """Solve a few hand targets of the spec by IK; ``SpecError`` naming ``goal.hand_low`` if one fails."""
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed).spawn(1)[0].generate_state(4))
    model = hand_goal_model(spec, arm)
    for _ in range(IK_PROBES):
        start = rng.uniform(spec.start_low, spec.start_high)
        draw_hand_goal(arm, spec, start, rng, draws=1, model=model)


def preset_digest(preset: Any) -> str:
    """Hex sha256 of a preset's fitted values (its provenance left out): the same for the same values, whether
    shipped or read from a file."""
    values = {item.name: getattr(preset, item.name) for item in dataclasses.fields(preset) if item.name != "provenance"}
    for name in ("posture", "duration"):  # its fitted models by their values too (absent ones as before they were)
        model = values.pop(name, None)
        if model is not None:
            values[name] = {key: value for key, value in model.as_dict().items() if key != "provenance"}
    return hashlib.sha256(json.dumps(values, sort_keys=True, default=str).encode()).hexdigest()


def parse_spec(data: Mapping[str, Any], check_ik: bool = True, check_motions: bool = True) -> DatasetSpec:
    """Check a spec parsed from TOML and return it as a :class:`DatasetSpec`.

    Parameters
    ----------
    data : mapping
        The parsed TOML document.
    check_ik : bool
        Solve a few hand targets up front (a hand-box goal only).
    check_motions : bool
        Bound a shard's memory and plan probe motions at the spec's extremes up front
        (:func:`mvreach.dataset.probe.check_motion_rules`): a value :func:`mvreach.reach` refuses is refused
        here, naming the spec field, not in every worker.

    Raises
    ------
    SpecError
        Naming the field: unknown arm, sigma <= 0, a box outside the joint limits, unreachable hand targets,
        shard size 0, more than :data:`MAX_SHARDS` shards, a shard too large for memory, a lag, settling time,
        rate or duration that reach refuses, ...
    """
    known = {"seed", "count", "shard_size", "format", "dtype", "arm", "start", "goal", "motion", "noise"}
    for key in data:
        if key not in known:
            raise fail(str(key), f"unknown field: accepted {', '.join(sorted(known))}")
    seed = integer(data, "seed", 0, default=0)
    count = integer(data, "count", 1)
    shard_size = integer(data, "shard_size", 1)
    if -(-count // shard_size) > MAX_SHARDS:
        raise fail(
            "count",
            f"{count:,} motions in shards of {shard_size:,} make {-(-count // shard_size):,} shards, more than "
            f"{MAX_SHARDS:,}: raise shard_size to at least {-(-count // MAX_SHARDS):,} or lower count",
        )
    fmt = data.get("format", "parquet")
    if fmt not in FORMATS:
        raise fail("format", f"must be one of {', '.join(FORMATS)}, got {fmt!r}")
    dtype = data.get("dtype", "float32")
    if dtype not in DTYPES:
        raise fail("dtype", f"must be one of {', '.join(DTYPES)}, got {dtype!r}")
    arm_table = table(data, "arm")
    arm = build_arm(arm_table)
    inputs = {} if "urdf" not in arm_table else {"arm.urdf": file_digest(Path(str(arm_table["urdf"])))}
    n = int(arm.n_joints)
    start = table(data, "start")
    start_low, start_high = box(start, "start", ("low", "high"), n)
    within_limits(arm, start_low, start_high, "start")
    goal = table(data, "goal")
    goal_low = goal_high = hand_low = hand_high = None
    if "hand_low" in goal or "hand_high" in goal:
        if "low" in goal or "high" in goal:
            raise fail("goal", "give a joint box (low / high) or a hand box (hand_low / hand_high), not both")
        hand_low, hand_high = box(goal, "goal", ("hand_low", "hand_high"), int(arm.hand_dim))
    elif "posture" in goal:
        raise fail("goal.posture", "is the goal posture of a hand box (hand_low / hand_high): leave it out here")
    else:
        goal_low, goal_high = box(goal, "goal", ("low", "high"), n)
        within_limits(arm, goal_low, goal_high, "goal")
    posture = goal.get("posture")
    if posture is not None and posture not in POSTURES:
        raise fail("goal.posture", f"must be one of {', '.join(POSTURES)}, got {posture!r}")
    motion = table(data, "motion")
    if "duration" in motion and "durations" in motion:
        raise fail("motion.duration", "give duration or durations, not both")
    limits = parse_limits(motion, n)
    limited = bool(limits) or "timing" in motion or "shape_duration" in motion
    durations = parse_durations(motion, limited)
    timing, shape_duration = parse_timing(motion, durations)
    velocity, acceleration, jerk = (limits.get(name) for name in LIMIT_FIELDS)
    if durations is None and check_rate_limits(velocity, acceleration, jerk, n, arm) is None:
        raise fail(
            "motion.duration",
            "missing: give duration or durations [s], or a finite max_velocity / max_acceleration / max_jerk to "
            "plan each motion's shortest duration within them (this arm declares no limits of its own)",
        )
    preset = motion.get("preset")
    if preset is not None and not isinstance(preset, str):
        raise fail("motion.preset", f"must be a name or a path, got {preset!r}")
    sigma = None if "sigma" not in motion else parse_sigma(motion["sigma"], n)
    if preset is None and sigma is None:
        sigma = "auto"
    if preset is not None:
        try:
            inputs["motion.preset"] = preset_digest(load_preset(preset))
        except (ValueError, TypeError, OSError) as error:
            raise fail("motion.preset", str(error)) from None
    rate = positive(motion.get("rate", 100.0), "motion.rate")
    settle = None if "settle" not in motion else positive(motion["settle"], "motion.settle", allow_zero=True)
    lag = None if "lag" not in motion else positive(motion["lag"], "motion.lag", allow_zero=True)
    weights = None if "weights" not in motion else vector(motion["weights"], "motion.weights", 2 * n)
    if weights is not None and np.any(weights < 0):
        raise fail("motion.weights", "must be >= 0")
    accepted = {"duration", "durations", "preset", "sigma", "rate", "settle", "lag", "weights", "timing"}
    unknown = set(motion) - accepted - {"shape_duration", *LIMIT_FIELDS}
    if unknown:
        raise fail(f"motion.{sorted(unknown)[0]}", "unknown field")
    spec = DatasetSpec(
        seed=seed,
        count=count,
        shard_size=shard_size,
        arm=dict(arm_table),
        start_low=start_low,
        start_high=start_high,
        goal_low=goal_low,
        goal_high=goal_high,
        hand_low=hand_low,
        hand_high=hand_high,
        durations=durations,
        sigma=sigma,
        preset=preset,
        rate=rate,
        settle=settle,
        lag=lag,
        weights=weights,
        format=str(fmt),
        dtype=str(dtype),
        noise_samples=parse_noise(data),
        source=dict(data),
        inputs=inputs,
        posture=posture,
        limits=limits,
        timing=timing,
        shape_duration=shape_duration,
    )
    if check_ik and hand_low is not None:
        _probe_hand_targets(arm, spec)
    if check_motions:
        check_motion_rules(spec, arm)
    return spec


def load_spec(path: str | Path, check_ik: bool = True, check_motions: bool = True) -> DatasetSpec:
    """Read and check a TOML spec file (:func:`parse_spec`); ``SpecError`` naming ``spec`` if unreadable."""
    path = Path(path)
    try:
        with path.open("rb") as file:
            data = tomllib.load(file)
    except OSError as error:
        raise SpecError(f"spec: cannot read {str(path)!r}: {error.strerror}") from None
    except tomllib.TOMLDecodeError as error:
        raise SpecError(f"spec: {str(path)!r} is not valid TOML: {error}") from None
    return parse_spec(data, check_ik=check_ik, check_motions=check_motions)
