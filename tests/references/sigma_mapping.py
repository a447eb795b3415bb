"""The numpy sigma lookup of mvreach before the compiled kernel (:mod:`mvreach.sigma.spatial_kernel`), kept as
the tests' reference: the planar table rules and the 7-DOF mapping as :mod:`mvreach.sigma.lookup` computed them up
to commit e5358cd (scipy's ``Rotation`` for the rotation vector), with the same warnings and errors. The joint
frames of a :class:`~mvreach.arms.human.HumanArm` come from its numpy product of exponentials (``_chain``), not
from the compiled :meth:`~mvreach.arms.human.HumanArm.joint_frames`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from mvreach._checks import FloatArray, choice
from mvreach._warn import warn
from mvreach.arms.human import HumanArm
from mvreach.sigma.lookup import (
    AMPLITUDE_RANGE,
    STATIC_TOLERANCE,
    ShoulderElbowMotion,
    SigmaRangeWarning,
    _frames,
    _pair,
    _spatial_joints,
)
from mvreach.sigma.table import SigmaTable, active_table

if TYPE_CHECKING:
    from mvreach.arms.protocols import SpatialLayoutArm


def planar_reference(
    q_start: ArrayLike, q_goal: ArrayLike, table: SigmaTable | None = None, out_of_range: str = "warn"
) -> FloatArray:
    """:func:`mvreach.sigma.planar` as it was in numpy (commit e5358cd)."""
    start, goal = _pair(q_start, q_goal, 2)
    mode = choice("out_of_range", out_of_range, ("warn", "ignore", "raise"))
    sigma = planar_lookup(table if table is not None else active_table(), start[:, 1], goal - start, mode)
    return sigma if np.ndim(q_start) == 2 or np.ndim(q_goal) == 2 else sigma[0]


def planar_lookup(table: SigmaTable, q2: FloatArray, delta: FloatArray, mode: str) -> FloatArray:
    """Rows (sigma_1, sigma_2), shape (B, 2), for elbow angles q2 (B,) and displacements delta (B, 2)."""
    q2 = np.pi - np.mod(np.pi - q2, 2.0 * np.pi)  # wrapped to (-pi, pi]
    delta = np.where(q2[:, None] < 0.0, -delta, delta)  # mirror image: (q1, q2) -> (-q1, -q2)
    q2 = np.abs(q2)
    low, high = table.q2_start[0], table.q2_start[-1]
    amplitude = np.hypot(delta[:, 0], delta[:, 1])
    moving = amplitude > STATIC_TOLERANCE
    outside = (q2 < low - 1e-9) | (q2 > high + 1e-9)
    far = moving & ((amplitude < AMPLITUDE_RANGE[0]) | (amplitude > AMPLITUDE_RANGE[1]))
    problems = []
    if np.any(outside):
        problems.append(
            f"{int(outside.sum())} start(s) with |q2(0)| outside the fitted [{low}, {high}] rad (the "
            "nearest row is used)"
        )
    if np.any(far):
        problems.append(
            f"{int(far.sum())} motion(s) with amplitudes outside {AMPLITUDE_RANGE} rad (the table was "
            f"fitted at {table.metadata.get('amplitude', 0.5)} rad; its values are used as they are)"
        )
    if problems and mode == "raise":
        raise ValueError("sigma table out of range: " + "; ".join(problems))
    if problems and mode == "warn":
        warn("sigma table: " + "; ".join(problems), SigmaRangeWarning)
    row, row_weight = _bracket(table.q2_start, np.clip(q2, low, high))
    heading = np.mod(np.arctan2(delta[:, 1], delta[:, 0]), 2.0 * np.pi)
    sigma = np.column_stack([_heading_lookup(table, joint, row, row_weight, heading) for joint in (0, 1)])
    static = np.abs(delta) <= STATIC_TOLERANCE  # tie-break: a static joint takes the moving joint's sigma
    sigma[:, 0] = np.where(static[:, 0], sigma[:, 1], sigma[:, 0])
    sigma[:, 1] = np.where(static[:, 1], sigma[:, 0], sigma[:, 1])
    if not np.all(moving):  # no motion at all: sigma_1 of a pure shoulder motion on both joints
        alone = _heading_lookup(table, 0, row, row_weight, np.zeros(len(q2)))
        sigma[~moving] = alone[~moving, None]
    return sigma


def _bracket(grid: FloatArray, x: FloatArray) -> tuple[np.ndarray, FloatArray]:
    """Left indices (B,) and weights (B,) of linear interpolation on ``grid`` of x, clamped to the grid."""
    if len(grid) == 1:
        return np.zeros(len(x), dtype=np.int64), np.zeros(len(x))
    left = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, len(grid) - 2)
    return left, np.clip((x - grid[left]) / (grid[left + 1] - grid[left]), 0.0, 1.0)


def _heading_lookup(
    table: SigmaTable, joint: int, row: np.ndarray, row_weight: FloatArray, heading: FloatArray
) -> FloatArray:
    """sigma of ``joint`` (B,), interpolated within its half circle of headings, never across a static one."""
    values = table.sigma1 if joint == 0 else table.sigma2
    # joint 0 is static at theta = pi/2, 3 pi/2 and joint 1 at 0, pi: turn so that they are at +-pi/2
    phi = heading - joint * np.pi / 2.0
    result = np.empty(len(heading))
    in_far_half = np.cos(phi) < 0.0  # half circle centred on 0 (False) or on pi (True)
    for (far_half, centre), (columns, column_headings) in zip(
        ((False, 0.0), (True, np.pi)), _half_circles(table, joint), strict=True
    ):
        selected = in_far_half == far_half
        if not selected.any():
            continue
        relative = np.angle(np.exp(1j * (phi[selected] - centre)))
        left, weight = _bracket(column_headings, relative)  # constant beyond the outer columns
        right = np.minimum(left + 1, len(columns) - 1)
        r0 = row[selected]
        r1 = np.minimum(r0 + 1, values.shape[0] - 1)
        at = [(1.0 - weight) * values[r, columns[left]] + weight * values[r, columns[right]] for r in (r0, r1)]
        result[selected] = (1.0 - row_weight[selected]) * at[0] + row_weight[selected] * at[1]
    return result


#: Per table (by identity) and joint: the columns of each half circle, sorted, and their headings there.
_HALF_CIRCLES: dict[tuple[int, int], tuple[SigmaTable, list[tuple[np.ndarray, FloatArray]]]] = {}


def _half_circles(table: SigmaTable, joint: int) -> list[tuple[np.ndarray, FloatArray]]:
    """For the half circles centred on 0 and on pi (turned so that ``joint`` is static at +-pi/2): the table's
    columns strictly inside, in increasing heading, and those headings relative to the centre, in (-pi, pi]."""
    found = _HALF_CIRCLES.get((id(table), joint))
    if found is not None and found[0] is table:
        return found[1]
    phi_grid = table.heading - joint * np.pi / 2.0
    halves = []
    for centre in (0.0, np.pi):
        relative_grid = np.angle(np.exp(1j * (phi_grid - centre)))  # in (-pi, pi]
        inside = np.flatnonzero(np.cos(relative_grid) > 1e-12)  # strictly inside the half circle
        if inside.size == 0:
            raise ValueError("the sigma table has no heading strictly inside a half circle")
        columns = inside[np.argsort(relative_grid[inside])]
        halves.append((columns, relative_grid[columns]))
    if len(_HALF_CIRCLES) > 64:
        _HALF_CIRCLES.clear()
    _HALF_CIRCLES[(id(table), joint)] = (table, halves)
    return halves


def shoulder_elbow_motion_reference(
    arm: SpatialLayoutArm,
    q_start: ArrayLike,
    q_goal: ArrayLike,
    rotation: str = "link",
    table: SigmaTable | None = None,
    out_of_range: str = "warn",
) -> ShoulderElbowMotion:
    """:func:`mvreach.sigma.shoulder_elbow_motion` as it was in numpy (commit e5358cd)."""
    shoulder, elbow, n_joints = _spatial_joints(arm)
    start, goal = _pair(q_start, q_goal, n_joints)
    mode = choice("rotation", rotation, ("link", "direction"))
    origins, axes = _numpy_frames(arm, np.concatenate([start, goal]))  # one call for both postures
    (origins_0, origins_1), (axes_0, axes_1) = np.split(origins, 2), np.split(axes, 2)
    upper_0 = _unit(origins_0[:, elbow] - origins_0[:, shoulder[-1]], "the upper arm (shoulder to elbow)")
    upper_1 = _unit(origins_1[:, elbow] - origins_1[:, shoulder[-1]], "the upper arm (shoulder to elbow)")
    elbow_axis = _unit(axes_0[:, elbow], "the elbow axis")
    if mode == "link":
        relative = _link_frame(upper_1, axes_1[:, elbow]) @ np.swapaxes(_link_frame(upper_0, elbow_axis), -1, -2)
        rotvec = Rotation.from_matrix(relative).as_rotvec()
        alpha = np.linalg.norm(rotvec, axis=-1)
        omega = rotvec / np.maximum(alpha, 1e-300)[:, None]
    else:
        cross = np.cross(upper_0, upper_1)
        alpha = np.arctan2(np.linalg.norm(cross, axis=-1), np.sum(upper_0 * upper_1, axis=-1))
        # a reversed direction has no unique axis: take the elbow axis made perpendicular to u
        fallback = elbow_axis - np.sum(elbow_axis * upper_0, axis=-1, keepdims=True) * upper_0
        use_cross = np.linalg.norm(cross, axis=-1) > 1e-12
        omega = np.where(use_cross[:, None], cross, fallback)
        omega = omega / np.maximum(np.linalg.norm(omega, axis=-1, keepdims=True), 1e-300)
    rotates = alpha > STATIC_TOLERANCE
    alpha = np.where(rotates, alpha, 0.0)
    omega = np.where(rotates[:, None], omega, 0.0)
    q_s = np.where(np.sum(omega * elbow_axis, axis=-1) >= 0.0, alpha, -alpha)
    elbow_start, elbow_goal = start[:, elbow], goal[:, elbow]
    planar_sigma = planar_reference(
        np.stack([np.zeros_like(q_s), elbow_start], axis=-1),
        np.stack([q_s, elbow_goal], axis=-1),
        table=table,
        out_of_range=out_of_range,
    )
    alignment = np.abs(np.einsum("bjk,bk->bj", axes_0[:, list(shoulder)], omega))
    joint_m = np.where(rotates, np.asarray(shoulder)[np.argmax(alignment, axis=-1)], -1)
    sigma = np.repeat(planar_sigma[:, 1:2], n_joints, axis=1)
    rows = np.flatnonzero(rotates)
    sigma[rows, joint_m[rows]] = planar_sigma[rows, 0]
    return ShoulderElbowMotion(
        omega, alpha, q_s, elbow_start, elbow_goal, planar_sigma[:, 0], planar_sigma[:, 1], joint_m, sigma
    )


def spatial_reference(
    arm: SpatialLayoutArm,
    q_start: ArrayLike,
    q_goal: ArrayLike,
    rotation: str = "link",
    table: SigmaTable | None = None,
    out_of_range: str = "warn",
) -> FloatArray:
    """:func:`mvreach.sigma.spatial` as it was in numpy (commit e5358cd)."""
    result = shoulder_elbow_motion_reference(
        arm, q_start, q_goal, rotation=rotation, table=table, out_of_range=out_of_range
    )
    return result.sigma if np.ndim(q_start) == 2 or np.ndim(q_goal) == 2 else result.sigma[0]


def _unit(vector: FloatArray, what: str) -> FloatArray:
    norm = np.linalg.norm(vector, axis=-1, keepdims=True)
    if np.any(norm < 1e-12):
        raise ValueError(f"{what} has zero length: the arm's joint frames cannot define the mapping")
    return np.asarray(vector / norm)


def _link_frame(upper: FloatArray, elbow_axis: FloatArray) -> FloatArray:
    """Rotation matrices (B, 3, 3) of the upper-arm link: columns u, elbow axis made perpendicular, u x it."""
    side = elbow_axis - np.sum(elbow_axis * upper, axis=-1, keepdims=True) * upper
    side = _unit(side, "the elbow axis made perpendicular to the upper arm (it is parallel to it)")
    return np.stack([upper, side, np.cross(upper, side)], axis=-1)


def _numpy_frames(arm: SpatialLayoutArm, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``arm.joint_frames(q)``, checked; for a :class:`HumanArm` its numpy product of exponentials (``_chain``)."""
    if isinstance(arm, HumanArm):
        axes, points, _, _ = arm._chain(q)
        return points, axes
    return _frames(arm, q)
