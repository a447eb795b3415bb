"""The types of a dataset spec, below every module of the dataset that reads one: :class:`DatasetSpec`, its
:class:`Durations`, :class:`SpecError` and the spec's bounds (:mod:`mvreach.dataset.spec` parses a spec into
them)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from mvreach._checks import FloatArray

__all__ = [
    "DTYPES",
    "FORMATS",
    "IK_DRAWS",
    "IK_PROBES",
    "LIMIT_FIELDS",
    "MAX_DURATION_STEPS",
    "MAX_SHARDS",
    "DatasetSpec",
    "Durations",
    "SpecError",
]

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
#: The rate-limit fields of ``[motion]`` (and :func:`mvreach.reach`'s keywords of the same names).
LIMIT_FIELDS = ("max_velocity", "max_acceleration", "max_jerk")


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
    posture : {"human", "nearest"} or None
        The goal posture of a hand-box target (``goal.posture``, :func:`mvreach.reach`'s ``posture``): None is
        reach's default, the human posture model with ``preset = "human"`` on the human arm, else the nearest
        inverse kinematics.
    durations : Durations or None
        The distribution of the movement time t_f [s]; None when every motion is planned without a duration
        within the limits (``duration=None``: each motion on its own, its t_f and settling time its own).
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
    limits : dict of str to ndarray (n,)
        The rate limits given (``max_velocity`` [rad/s], ``max_acceleration`` [rad/s^2], ``max_jerk``
        [rad/s^3], ``inf`` for none), by :func:`mvreach.reach` keyword; a limit not given is the arm's own, if
        any (as reach does).
    timing : {"shape", "fixed-sigma"}
        reach's ``timing`` without a duration.
    shape_duration : float or None
        reach's ``shape_duration`` [s] without a duration; None for its default.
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
    durations: Durations | None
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
    posture: str | None = None
    limits: Mapping[str, FloatArray] = dataclasses.field(default_factory=dict)
    timing: str = "shape"
    shape_duration: float | None = None

    @property
    def n_shards(self) -> int:
        """Number of shards, ``ceil(count / shard_size)``."""
        return -(-self.count // self.shard_size)

    def shard_count(self, k: int) -> int:
        """Motions in shard ``k``."""
        return min(self.shard_size, self.count - k * self.shard_size)
