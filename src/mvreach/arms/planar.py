"""An n-link planar chain of revolute joints (the paper's two-link arm, section 2.2, eqs. 31-32)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray, as_vector
from mvreach.arms.base import check_joint_limits, check_joint_positions


@dataclass(frozen=True, eq=False)
class PlanarArm:
    """Planar serial chain; joint i rotates link i relative to link i-1 about the z axis.

    Parameters
    ----------
    lengths : array_like, shape (n,)
        Link lengths [m], all > 0. The base is at the origin; with all angles zero the arm lies along +x.
    limits : array_like, shape (n, 2), optional
        Joint limits [rad]; unlimited by default.

    Examples
    --------
    >>> arm = PlanarArm([0.35, 0.35])
    >>> arm.fk([0.0, np.pi / 2]).round(3)
    array([0.35, 0.35])
    """

    lengths: FloatArray
    limits: FloatArray = field(default=None)  # type: ignore[arg-type]
    joint_names: tuple[str, ...] = field(init=False)
    n_joints: int = field(init=False)
    hand_dim: int = field(init=False, default=2)
    shoulder_joints: tuple[int, ...] = field(init=False, default=(0,))
    elbow_joint: int = field(init=False, default=1)

    def __post_init__(self) -> None:
        lengths = as_vector("lengths", self.lengths)
        if np.any(lengths <= 0.0):
            raise ValueError(f"lengths must all be > 0 [m], got {lengths}")
        n = lengths.shape[0]
        if self.limits is None:
            limits = np.tile([-np.inf, np.inf], (n, 1))
        else:
            limits = check_joint_limits(self.limits, n)
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "limits", limits)
        object.__setattr__(self, "n_joints", n)
        object.__setattr__(self, "joint_names", tuple(f"joint{i + 1}" for i in range(n)))

    def _link_angles(self, q: ArrayLike) -> FloatArray:
        return np.cumsum(check_joint_positions(self, "q", q), axis=-1)

    def fk(self, q: ArrayLike) -> FloatArray:
        """Hand position, shape ``(..., 2)`` [m], for ``q`` of shape ``(..., n)`` [rad]."""
        angles = self._link_angles(q)
        return np.stack(
            [np.cos(angles) @ self.lengths, np.sin(angles) @ self.lengths],
            axis=-1,
        )

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Position Jacobian ``d hand / d q``, shape ``(..., 2, n)`` [m/rad]."""
        angles = self._link_angles(q)
        # column j sums the links at and beyond joint j: reverse cumulative sums
        x_terms = self.lengths * np.cos(angles)
        y_terms = self.lengths * np.sin(angles)
        dx = -np.flip(np.cumsum(np.flip(y_terms, -1), -1), -1)
        dy = np.flip(np.cumsum(np.flip(x_terms, -1), -1), -1)
        return np.stack([dx, dy], axis=-2)
