"""The fitted human posture model: its regression features and its parameters (:class:`PostureModel`).

:func:`mvreach.planning.natural_posture.natural_posture` uses it; :mod:`mvreach.human.posture_fit` fits it; a
preset file carries it (:class:`mvreach.planning.preset.Preset`, its ``"posture"`` entry).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, real_scalar
from mvreach.planning.fitted_model import model_from_dict

#: The ``form`` of a posture model's dict (:meth:`PostureModel.as_dict`).
POSTURE_FORMAT = "ridge-start-target-quadratic-cross/2"
#: Number of features of :func:`posture_features` for a 7-joint arm.
N_FEATURES = 42

_N_JOINTS = 7
_ROWS, _COLS = np.triu_indices(3)
_VECTOR_FIELDS = ("feature_mean", "feature_scale", "feature_low", "feature_high")
_JOINT_FIELDS = ("intercept", "weights")


def posture_features(
    start: ArrayLike, target: ArrayLike, length: ArrayLike, mirror: ArrayLike, start_hand: ArrayLike
) -> FloatArray:
    """The regression features of :class:`PostureModel`, shape ``(..., 42)``.

    Parameters
    ----------
    start : array_like, shape (..., 7)
        Start postures [rad].
    target : array_like, shape (..., 3)
        Hand targets [m] relative to the shoulder, in the arm's base frame.
    length : array_like, shape (...)
        Arm length [m] (:attr:`HumanArm.reach`): the target is divided by it.
    mirror : array_like, shape (...)
        -1 for a left arm (x is mirrored to the right side), +1 for a right arm.
    start_hand : array_like, shape (..., 3)
        Hand positions of the start postures [m] relative to the shoulder (``arm.fk(start)``).

    Returns
    -------
    ndarray, shape (..., 42)
        ``start`` (7), ``g = target / length`` mirrored (3), ``g_a g_b`` for a <= b (6), ``|g|`` (1), the
        displacement ``d = g - h`` from the start hand ``h = start_hand / length`` (mirrored) (3), ``|d|`` (1) and
        ``start_i g_k`` (21, index ``21 + 3 i + k``).
    """
    q = np.asarray(start, dtype=float)
    scale = np.asarray(length, dtype=float)[..., None]
    flip = np.asarray(mirror, dtype=float)
    g = np.array(target, dtype=float) / scale
    g[..., 0] *= flip
    h = np.array(start_hand, dtype=float) / scale
    h[..., 0] *= flip
    products = g[..., _ROWS] * g[..., _COLS]
    distance = np.sqrt(np.sum(g * g, axis=-1, keepdims=True))
    d = g - h
    moved = np.sqrt(np.sum(d * d, axis=-1, keepdims=True))
    cross = (q[..., :, None] * g[..., None, :]).reshape(*q.shape[:-1], 3 * q.shape[-1])
    return np.concatenate([q, g, products, distance, d, moved, cross], axis=-1)


def _floats(name: str, value: object, size: int) -> tuple[float, ...]:
    if isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray):
        raise TypeError(f"{name} must be a sequence of {size} numbers, got {type(value).__name__}")
    values = tuple(real_scalar(f"{name}[{i}]", item) for i, item in enumerate(value))
    if len(values) != size:
        raise ValueError(f"{name} must have {size} entries, got {len(values)}")
    if not all(math.isfinite(item) for item in values):
        raise ValueError(f"{name} must be finite, got {list(values)}")
    return values


@dataclass(frozen=True)
class PostureModel:
    """The fitted posture model of :func:`natural_posture` (see the module docstring).

    Attributes
    ----------
    feature_mean, feature_scale : tuple of 42 float
        Standardisation of :func:`posture_features`: ``z = (x - mean) / scale``.
    feature_low, feature_high : tuple of 42 float
        Range of ``z`` in the fit; ``z`` is clipped to it before the prediction.
    coefficients : tuple of 42 tuples of 7 float
        Ridge coefficients [rad per unit of z], row per feature, column per joint.
    intercept : tuple of 7 float
        Predicted posture [rad] at ``z = 0`` (the fit's mean end posture).
    weights : tuple of 7 float
        Projection weights ``w_j`` (inverse cross-validated mean squared error, normalised to mean 1).
    provenance : dict
        Where the values come from: data, participants, trial count, objective, settings (not compared).
    """

    feature_mean: tuple[float, ...]
    feature_scale: tuple[float, ...]
    feature_low: tuple[float, ...]
    feature_high: tuple[float, ...]
    coefficients: tuple[tuple[float, ...], ...]
    intercept: tuple[float, ...]
    weights: tuple[float, ...]
    provenance: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        for name in _VECTOR_FIELDS:
            object.__setattr__(self, name, _floats(name, getattr(self, name), N_FEATURES))
        for name in _JOINT_FIELDS:
            object.__setattr__(self, name, _floats(name, getattr(self, name), _N_JOINTS))
        rows = self.coefficients
        if isinstance(rows, str | bytes) or not isinstance(rows, Sequence | np.ndarray) or len(rows) != N_FEATURES:
            raise ValueError(f"coefficients must be {N_FEATURES} rows of {_N_JOINTS} numbers")
        object.__setattr__(
            self, "coefficients", tuple(_floats(f"coefficients[{i}]", row, _N_JOINTS) for i, row in enumerate(rows))
        )
        if min(self.feature_scale) <= 0.0:
            raise ValueError(f"feature_scale must be > 0, got {list(self.feature_scale)}")
        if min(self.weights) <= 0.0:
            raise ValueError(f"weights must be > 0, got {list(self.weights)}")
        if any(low > high for low, high in zip(self.feature_low, self.feature_high, strict=True)):
            raise ValueError("feature_low must not exceed feature_high")
        if not isinstance(self.provenance, Mapping):
            raise TypeError(f"provenance must be a dict, got {type(self.provenance).__name__}")
        object.__setattr__(self, "provenance", dict(self.provenance))
        arrays = (np.array(self.feature_mean), np.array(self.feature_scale), np.array(self.feature_low),
                  np.array(self.feature_high), np.array(self.coefficients), np.array(self.intercept))  # fmt: skip
        object.__setattr__(self, "_arrays", arrays)

    def predict(self, features: ArrayLike) -> FloatArray:
        """Predicted end postures [rad], shape ``(..., 7)``, for features ``(..., 42)`` of :func:`posture_features`."""
        mean, scale, low, high, coefficients, intercept = self._arrays  # type: ignore[attr-defined]
        z = np.clip((np.asarray(features, dtype=float) - mean) / scale, low, high)
        return np.asarray(intercept + z @ coefficients)

    def as_dict(self) -> dict[str, Any]:
        """A plain dict for JSON (the ``"posture"`` entry of a preset file; :meth:`from_dict` reads it back)."""
        data: dict[str, Any] = {"form": POSTURE_FORMAT}
        for name in (*_VECTOR_FIELDS, *_JOINT_FIELDS):
            data[name] = list(getattr(self, name))
        data["coefficients"] = [list(row) for row in self.coefficients]
        data["provenance"] = dict(self.provenance)
        return data

    @classmethod
    def from_dict(cls, data: object, source: str = "posture") -> PostureModel:
        """The model of an :meth:`as_dict` dict; ``ValueError`` naming ``source`` and the field if malformed."""
        required = (*_VECTOR_FIELDS, "coefficients", *_JOINT_FIELDS)
        return model_from_dict(cls, data, source, "posture model", POSTURE_FORMAT, required)
