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

    [motion]
    duration = 1.0        # t_f [s]; or durations = [0.8, 1.0, 1.2] (one drawn per motion), or
                          # durations = {low = 0.6, high = 1.4} (uniform [s]; step = 0.01 draws on a grid,
                          # and motions of one duration are planned as one batch: much faster)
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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._checks import FloatArray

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

ARM_NAMES = ("human", "planar", "panda", "ur5", "human_urdf")
FORMATS = ("parquet", "zarr")
#: Precisions of the stored samples: float32 (the default, what training code reads; half the bytes) or
#: float64 (the planner's own). Per-motion values (parameters, metrics) are float64 either way.
DTYPES = ("float32", "float64")
#: Hand targets tried by inverse kinematics when the spec is loaded (refused up front if any fails).
IK_PROBES = 8
#: Draws of a new hand target before a motion is refused at generation.
IK_DRAWS = 20
#: Most shards a dataset may have: the five digits of the shard file names (``shard-00000`` ... ``shard-99999``).
#: The shards' names, seeds and checksums are listed up front, so a bound keeps that listing small.
MAX_SHARDS = 100_000
#: Most grid points of a duration range with a ``step`` (motions of one duration are planned as one batch, so
#: a finer grid only makes every motion a batch of its own).
MAX_DURATION_STEPS = 1_000_000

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

# [noise]        # Monte Carlo sample paths of the noisy law per motion, over [0, t_f]
# samples = 20
"""


class SpecError(ValueError):
    """A spec field is wrong; the message starts with the field's dotted name."""


@dataclass(frozen=True)
class Durations:
    """The distribution of the movement time t_f [s] of a spec.

    Attributes
    ----------
    values : tuple of float
        Durations drawn with equal probability, or () for a range.
    low, high : float
        The range [s] of a uniform distribution (``values`` empty).
    step : float or None
        Grid step [s] of the range: ``low + step k`` for k = 0 ... floor((high - low) / step), drawn with equal
        probability; None for the continuous uniform distribution.
    """

    values: tuple[float, ...] = ()
    low: float = 0.0
    high: float = 0.0
    step: float | None = None

    def draw(self, rng: np.random.Generator, size: int) -> FloatArray:
        """``size`` durations [s] drawn from ``rng``."""
        if self.values:
            return np.asarray(self.values)[rng.integers(len(self.values), size=size)]
        if self.step is None:
            return rng.uniform(self.low, self.high, size=size)
        steps = int(np.floor((self.high - self.low) / self.step + 1e-9))
        return np.asarray(self.low + self.step * rng.integers(steps + 1, size=size), dtype=float)


@dataclass(frozen=True)
class DatasetSpec:
    """A checked dataset spec (see the module docstring for the fields).

    Attributes
    ----------
    seed : int
        Root seed; shard k uses ``np.random.SeedSequence(seed).spawn(n_shards)[k]``.
    count, shard_size : int
        Motions in the dataset and per shard.
    arm : dict
        The ``[arm]`` table as given.
    start_low, start_high : ndarray, shape (n,)
        Start box [rad].
    goal_low, goal_high : ndarray, shape (n,) or None
        Goal joint box [rad], or None with a hand box.
    hand_low, hand_high : ndarray, shape (d,) or None
        Goal hand box [m], or None with a joint box.
    durations : Durations
        The distribution of the movement time t_f [s].
    sigma : float, ndarray (n,), "auto", tuple (low (n,), high (n,)), or None
        Sigma or its distribution; None with a preset.
    preset : str or None
        Preset name or path.
    rate : float
        Sampling rate [Hz].
    settle, lag : float or None
        Settling time [s] and lag [s]; None for the defaults.
    weights : ndarray, shape (2n,) or None
        ``diag(D)``; None for the default.
    format : str
        Output format, ``"parquet"`` (one row per motion) or ``"zarr"`` (dense arrays).
    dtype : str
        Precision of the stored samples, ``"float32"`` (default) or ``"float64"`` (:data:`DTYPES`).
    noise_samples : int
        Monte Carlo sample paths per motion (0: none).
    source : dict
        The spec as parsed from TOML (written into the manifest).
    inputs : dict of str to str
        sha256 of the content of the files the spec names, by field: ``arm.urdf`` (the file's bytes) and
        ``motion.preset`` (the preset's fitted values, :func:`preset_digest`). The manifest keeps them, and a
        rerun refuses to add shards to a dataset whose inputs have changed since.
    """

    seed: int
    count: int
    shard_size: int
    arm: Mapping[str, Any]
    start_low: FloatArray
    start_high: FloatArray
    goal_low: FloatArray | None
    goal_high: FloatArray | None
    hand_low: FloatArray | None
    hand_high: FloatArray | None
    durations: Durations
    sigma: float | FloatArray | str | tuple[FloatArray, FloatArray] | None
    preset: str | None
    rate: float
    settle: float | None
    lag: float | None
    weights: FloatArray | None
    format: str
    dtype: str
    noise_samples: int
    source: Mapping[str, Any] = dataclasses.field(repr=False)
    inputs: Mapping[str, str] = dataclasses.field(default_factory=dict, repr=False)

    @property
    def n_shards(self) -> int:
        """Number of shards, ``ceil(count / shard_size)``."""
        return -(-self.count // self.shard_size)

    def shard_count(self, k: int) -> int:
        """Motions in shard ``k``."""
        return min(self.shard_size, self.count - k * self.shard_size)


def _fail(field: str, message: str) -> SpecError:
    return SpecError(f"{field}: {message}")


def _table(data: Mapping[str, Any], field: str, required: bool = True) -> Mapping[str, Any]:
    value = data.get(field)
    if value is None:
        if required:
            raise _fail(field, "missing table")
        return {}
    if not isinstance(value, Mapping):
        raise _fail(field, f"must be a table, got {type(value).__name__}")
    return value


def _int(data: Mapping[str, Any], key: str, minimum: int, default: int | None = None, field: str = "") -> int:
    """``data[key]``, an integer >= ``minimum``; errors name ``field`` (default: ``key``)."""
    field = field or key
    value = data.get(key, default)
    if value is None:
        raise _fail(field, "missing")
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(field, f"must be an integer, got {value!r}")
    if value < minimum:
        raise _fail(field, f"must be >= {minimum}, got {value}")
    return value


def _positive(value: Any, field: str, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _fail(field, f"must be a number, got {value!r}")
    number = float(value)
    if not np.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        raise _fail(field, f"must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return number


def _vector(value: Any, field: str, size: int) -> FloatArray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _fail(field, f"must be a list of {size} numbers, got {value!r}") from None
    if array.shape != (size,):
        raise _fail(field, f"must be a list of {size} numbers, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise _fail(field, "must be finite")
    return array


def build_arm(arm: Mapping[str, Any]) -> Any:
    """The arm of an ``[arm]`` table; ``SpecError`` naming ``arm.name`` / ``arm.lengths`` / ``arm.urdf``."""
    if "urdf" in arm:
        from mvreach.arms.urdf import UrdfArm

        path = Path(str(arm["urdf"]))
        if not path.is_file():
            raise _fail("arm.urdf", f"no such file {str(path)!r}")
        if "tip" not in arm:
            raise _fail("arm.tip", "a URDF arm needs its tip frame")
        try:
            return UrdfArm(path, tip=str(arm["tip"]))
        except (ValueError, TypeError, ImportError) as error:
            raise _fail("arm.urdf", str(error)) from None
    name = arm.get("name")
    if name not in ARM_NAMES:
        raise _fail("arm.name", f"unknown arm {name!r}: choose one of {', '.join(ARM_NAMES)} or give arm.urdf")
    if name == "planar":
        from mvreach.arms.planar import PlanarArm

        try:
            return PlanarArm(np.asarray(arm.get("lengths"), dtype=float))
        except (ValueError, TypeError) as error:
            raise _fail("arm.lengths", str(error)) from None
    from mvreach.arms.robots import load_arm

    try:
        return load_arm(str(name))
    except (ValueError, TypeError, ImportError) as error:
        raise _fail("arm.name", str(error)) from None


def _box(table: Mapping[str, Any], prefix: str, keys: tuple[str, str], size: int) -> tuple[FloatArray, FloatArray]:
    low_key, high_key = keys
    for key in keys:
        if key not in table:
            raise _fail(f"{prefix}.{key}", "missing")
    low = _vector(table[low_key], f"{prefix}.{low_key}", size)
    high = _vector(table[high_key], f"{prefix}.{high_key}", size)
    if np.any(low > high):
        joint = int(np.argmax(low > high))
        raise _fail(
            f"{prefix}.{low_key}", f"must be <= {prefix}.{high_key}, entry {joint}: {low[joint]} > {high[joint]}"
        )
    return low, high


def _within_limits(arm: Any, low: FloatArray, high: FloatArray, prefix: str) -> None:
    lower, upper = arm.limits[:, 0], arm.limits[:, 1]
    for key, values in (("low", low), ("high", high)):
        bad = (values < lower - 1e-12) | (values > upper + 1e-12)
        if np.any(bad):
            joint = int(np.argmax(bad))
            raise _fail(
                f"{prefix}.{key}",
                f"outside the joint limits: joint {arm.joint_names[joint]!r} accepts "
                f"[{lower[joint]:.4g}, {upper[joint]:.4g}] rad, got {values[joint]:.4g}",
            )


def _sigma(value: Any, size: int) -> float | FloatArray | str | tuple[FloatArray, FloatArray]:
    if isinstance(value, str):
        if value != "auto":
            raise _fail("motion.sigma", f"the only name accepted is 'auto', got {value!r}")
        return value
    if isinstance(value, Mapping):
        low, high = (
            _box(value, "motion.sigma", ("low", "high"), size) if not _scalar_box(value) else _scalar(value, size)
        )
        if np.any(low <= 0):
            raise _fail("motion.sigma.low", f"sigma must be > 0, got {low.min():.4g}")
        return low, high
    if isinstance(value, list):
        array = _vector(value, "motion.sigma", size)
        if np.any(array <= 0):
            raise _fail("motion.sigma", f"sigma must be > 0, got {array.min():.4g}")
        return array
    return _positive(value, "motion.sigma")


def _scalar_box(value: Mapping[str, Any]) -> bool:
    return all(
        isinstance(value.get(key), int | float) and not isinstance(value.get(key), bool) for key in ("low", "high")
    )


def _scalar(value: Mapping[str, Any], size: int) -> tuple[FloatArray, FloatArray]:
    low, high = float(value["low"]), float(value["high"])
    if low > high:
        raise _fail("motion.sigma.low", f"must be <= motion.sigma.high, got {low} > {high}")
    return np.full(size, low), np.full(size, high)


def _durations(motion: Mapping[str, Any]) -> Durations:
    """The ``motion.duration`` / ``motion.durations`` field as a :class:`Durations`."""
    raw = motion.get("durations")
    if raw is None:
        return Durations(values=(_positive(motion.get("duration", 1.0), "motion.duration"),))
    if isinstance(raw, list) and raw:
        return Durations(values=tuple(_positive(value, "motion.durations") for value in raw))
    if not isinstance(raw, Mapping):
        raise _fail("motion.durations", f"must be a non-empty list of durations [s] or {{low, high}}, got {raw!r}")
    unknown = set(raw) - {"low", "high", "step"}
    if unknown:
        raise _fail(f"motion.durations.{sorted(unknown)[0]}", "unknown field: accepted low, high, step")
    for key in ("low", "high"):
        if key not in raw:
            raise _fail(f"motion.durations.{key}", "missing")
    low, high = _positive(raw["low"], "motion.durations.low"), _positive(raw["high"], "motion.durations.high")
    if low > high:
        raise _fail("motion.durations.low", f"must be <= motion.durations.high, got {low} > {high}")
    step = None if "step" not in raw else _positive(raw["step"], "motion.durations.step")
    if step is not None and (high - low) / step > MAX_DURATION_STEPS:
        raise _fail(
            "motion.durations.step",
            f"{step!r} s makes {(high - low) / step:.3g} grid steps from {low:g} to {high:g} s, more than "
            f"{MAX_DURATION_STEPS:,}: give a larger step, or no step for the continuous range",
        )
    return Durations(low=low, high=high, step=step)


def _noise(data: Mapping[str, Any]) -> int:
    """The ``[noise]`` table's sample count (0 without the table)."""
    noise = _table(data, "noise", required=False)
    unknown = set(noise) - {"samples"}
    if unknown:
        raise _fail(f"noise.{sorted(unknown)[0]}", "unknown field: accepted samples")
    return _int(noise, "samples", 1, field="noise.samples") if noise else 0


def _probe_hand_targets(arm: Any, spec: DatasetSpec) -> None:
    """Solve a few hand targets of the spec by IK; ``SpecError`` naming ``goal.hand_low`` if one fails."""
    from mvreach.dataset.draws import draw_hand_goal

    rng = np.random.default_rng(np.random.SeedSequence(spec.seed).spawn(1)[0].generate_state(4))
    for _ in range(IK_PROBES):
        start = rng.uniform(spec.start_low, spec.start_high)
        draw_hand_goal(arm, spec, start, rng, draws=1)


def file_digest(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def preset_digest(preset: Any) -> str:
    """Hex sha256 of a preset's fitted values (its provenance left out): the same for the same values, whether
    shipped or read from a file."""
    values = {item.name: getattr(preset, item.name) for item in dataclasses.fields(preset) if item.name != "provenance"}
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
            raise _fail(str(key), f"unknown field: accepted {', '.join(sorted(known))}")
    seed = _int(data, "seed", 0, default=0)
    count = _int(data, "count", 1)
    shard_size = _int(data, "shard_size", 1)
    if -(-count // shard_size) > MAX_SHARDS:
        raise _fail(
            "count",
            f"{count:,} motions in shards of {shard_size:,} make {-(-count // shard_size):,} shards, more than "
            f"{MAX_SHARDS:,}: raise shard_size to at least {-(-count // MAX_SHARDS):,} or lower count",
        )
    fmt = data.get("format", "parquet")
    if fmt not in FORMATS:
        raise _fail("format", f"must be one of {', '.join(FORMATS)}, got {fmt!r}")
    dtype = data.get("dtype", "float32")
    if dtype not in DTYPES:
        raise _fail("dtype", f"must be one of {', '.join(DTYPES)}, got {dtype!r}")
    arm_table = _table(data, "arm")
    arm = build_arm(arm_table)
    inputs = {} if "urdf" not in arm_table else {"arm.urdf": file_digest(Path(str(arm_table["urdf"])))}
    n = int(arm.n_joints)
    start = _table(data, "start")
    start_low, start_high = _box(start, "start", ("low", "high"), n)
    _within_limits(arm, start_low, start_high, "start")
    goal = _table(data, "goal")
    goal_low = goal_high = hand_low = hand_high = None
    if "hand_low" in goal or "hand_high" in goal:
        if "low" in goal or "high" in goal:
            raise _fail("goal", "give a joint box (low / high) or a hand box (hand_low / hand_high), not both")
        hand_low, hand_high = _box(goal, "goal", ("hand_low", "hand_high"), int(arm.hand_dim))
    else:
        goal_low, goal_high = _box(goal, "goal", ("low", "high"), n)
        _within_limits(arm, goal_low, goal_high, "goal")
    motion = _table(data, "motion")
    if "duration" in motion and "durations" in motion:
        raise _fail("motion.duration", "give duration or durations, not both")
    durations = _durations(motion)
    preset = motion.get("preset")
    if preset is not None and not isinstance(preset, str):
        raise _fail("motion.preset", f"must be a name or a path, got {preset!r}")
    sigma = None if "sigma" not in motion else _sigma(motion["sigma"], n)
    if preset is None and sigma is None:
        sigma = "auto"
    if preset is not None:
        from mvreach.planning.preset import load_preset

        try:
            inputs["motion.preset"] = preset_digest(load_preset(preset))
        except (ValueError, TypeError, OSError) as error:
            raise _fail("motion.preset", str(error)) from None
    rate = _positive(motion.get("rate", 100.0), "motion.rate")
    settle = None if "settle" not in motion else _positive(motion["settle"], "motion.settle", allow_zero=True)
    lag = None if "lag" not in motion else _positive(motion["lag"], "motion.lag", allow_zero=True)
    weights = None if "weights" not in motion else _vector(motion["weights"], "motion.weights", 2 * n)
    if weights is not None and np.any(weights < 0):
        raise _fail("motion.weights", "must be >= 0")
    unknown = set(motion) - {"duration", "durations", "preset", "sigma", "rate", "settle", "lag", "weights"}
    if unknown:
        raise _fail(f"motion.{sorted(unknown)[0]}", "unknown field")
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
        noise_samples=_noise(data),
        source=dict(data),
        inputs=inputs,
    )
    if check_ik and hand_low is not None:
        _probe_hand_targets(arm, spec)
    if check_motions:
        from mvreach.dataset.probe import check_motion_rules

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
