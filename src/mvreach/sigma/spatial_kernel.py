"""The compiled sigma lookup: the planar table rules and the 7-DOF spatial mapping, motion by motion (numba).

The one implementation of the rules in the module docstring of :mod:`mvreach.sigma.lookup` (wrapping, mirror
image, clamping of q2(0), half circles of headings never interpolated across a static heading, the tie-break
and no-motion rules; the upper-arm rotation, its sign and the joint that gets sigma_s). :mod:`mvreach.sigma.lookup`
checks the arguments, calls :func:`planar_rows` or :func:`spatial_rows` and turns the flags they return into the
:class:`~mvreach.sigma.lookup.SigmaRangeWarning` or ``ValueError`` the user sees. One motion costs a few
microseconds in the kernel and about 30-50 us in :func:`~mvreach.sigma.lookup.for_arm` with its checks and
warnings, against about 1 ms for the numpy version, which the tests keep as their reference
(``tests/references/sigma_mapping.py``). The kernels compile on their first call (a few seconds, once: numba's
on-disk cache keeps them).

The rotation vector of the relative upper-arm rotation follows scipy's ``Rotation.from_matrix(...).as_rotvec()``
step by step: the quaternion from the largest of the diagonal and the trace (robust at every angle, also near
pi, where ``(R - R^T) / 2`` alone loses the axis), made canonical (w >= 0), and its angle by ``atan2``.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from mvreach._checks import FloatArray
from mvreach._recent import Recent
from mvreach.sigma.table import SigmaTable

__all__ = [
    "AMPLITUDE_OUTSIDE",
    "PARALLEL_ELBOW_AXIS",
    "Q2_OUTSIDE",
    "ZERO_ELBOW_AXIS",
    "ZERO_UPPER_ARM",
    "TableArrays",
    "planar_rows",
    "spatial_rows",
    "table_arrays",
]

#: Flag bits of a motion (or-ed over the motions in the kernels' return value): q2(0) outside the table's rows ...
Q2_OUTSIDE = 1
#: ... an amplitude outside the range given to the kernel ...
AMPLITUDE_OUTSIDE = 2
#: ... an upper arm (distal shoulder joint origin to elbow joint origin) of zero length, start or goal ...
ZERO_UPPER_ARM = 4
#: ... an elbow axis of zero length at the start ...
ZERO_ELBOW_AXIS = 8
#: ... an elbow axis parallel to the upper arm (no link frame), start or goal (``link=True`` only).
PARALLEL_ELBOW_AXIS = 16

#: Lengths below this [m, or 1 for an axis] count as zero (the upper arm, the elbow axis, its perpendicular part).
_ZERO_LENGTH = 1e-12


#: A :class:`~mvreach.sigma.table.SigmaTable` laid out for the kernels (:func:`table_arrays`), a plain tuple (numba
#: takes it faster than a named one): ``(q2_grid, half_headings, half_counts, half_values)``.
TableArrays = tuple[FloatArray, FloatArray, np.ndarray, FloatArray]


#: Per table (by identity): the table, its :data:`TableArrays` and what makes it unusable.
_TABLE_ARRAYS: Recent[int, tuple[SigmaTable, TableArrays, str | None]] = Recent(64)


def table_arrays(table: SigmaTable) -> tuple[TableArrays, str | None]:
    """``table`` laid out for :func:`planar_rows` and :func:`spatial_rows` (made once per table, then cached).

    Per joint j (0: sigma_1, 1: sigma_2) and half circle h (0: centred on heading 0, 1: on pi, after turning joint
    j's static headings to +-pi/2), the columns strictly inside the half circle, in increasing heading.

    Returns
    -------
    arrays : tuple of ndarray
        ``q2_grid`` (R,): the table's rows q2(0) [rad], increasing; ``half_headings`` (2, 2, H): ``[j, h, :count]``
        the headings [rad] of those columns relative to the half circle's centre (padded with zeros);
        ``half_counts`` (2, 2) int64: how many columns there are; ``half_values`` (2, 2, R, H): ``[j, h, r, k]``
        sigma_{j+1} of row r at the k-th of them.
    problem : str or None
        Why the table cannot be looked up (a half circle without a column strictly inside it), else None; the
        caller raises it as ``ValueError`` after its range checks.
    """
    found = _TABLE_ARRAYS.get(id(table))
    if found is not None and found[0] is table:
        return found[1], found[2]
    n_rows, n_headings = table.sigma1.shape
    half_headings = np.zeros((2, 2, n_headings))
    half_counts = np.zeros((2, 2), dtype=np.int64)
    half_values = np.zeros((2, 2, n_rows, n_headings))
    for joint, values in enumerate((table.sigma1, table.sigma2)):
        phi_grid = table.heading - joint * np.pi / 2.0  # joint 0 is static at pi/2, 3 pi/2, joint 1 at 0, pi
        for half, centre in enumerate((0.0, np.pi)):
            relative_grid = np.angle(np.exp(1j * (phi_grid - centre)))  # in (-pi, pi]
            inside = np.flatnonzero(np.cos(relative_grid) > 1e-12)  # strictly inside the half circle
            columns = inside[np.argsort(relative_grid[inside])]
            half_counts[joint, half] = columns.size
            half_headings[joint, half, : columns.size] = relative_grid[columns]
            half_values[joint, half, :, : columns.size] = values[:, columns]
    problem = None
    if np.any(half_counts == 0):
        problem = "the sigma table has no heading strictly inside a half circle"
    arrays = (np.array(table.q2_start, dtype=np.float64), half_headings, half_counts, half_values)
    _TABLE_ARRAYS.keep(id(table), (table, arrays, problem))
    return arrays, problem


@nb.njit(cache=True, nogil=True)
def _bracket(grid, count, x):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Left index and weight of linear interpolation of x on ``grid[:count]`` (increasing), clamped to it."""
    if count == 1:
        return 0, 0.0
    low, high = 0, count  # numpy's searchsorted(side="right"): the first index with grid > x
    while low < high:
        middle = (low + high) // 2
        if grid[middle] <= x:
            low = middle + 1
        else:
            high = middle
    left = min(max(low - 1, 0), count - 2)
    weight = (x - grid[left]) / (grid[left + 1] - grid[left])
    return left, min(max(weight, 0.0), 1.0)


@nb.njit(cache=True, nogil=True)
def _heading_sigma(joint, row, row_weight, heading, table):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """sigma of ``joint`` (0 or 1) at table row ``row`` + ``row_weight`` and heading [rad] in [0, 2 pi),
    interpolated within its half circle of headings, never across a static one (held beyond the outer columns)."""
    phi = heading - joint * math.pi / 2.0  # turned so that the joint is static at +-pi/2
    half = 1 if math.cos(phi) < 0.0 else 0
    turned = phi - (math.pi if half == 1 else 0.0)
    relative = math.atan2(math.sin(turned), math.cos(turned))  # in (-pi, pi]
    _, half_headings, half_counts, half_values = table
    count = half_counts[joint, half]
    if count == 0:
        return math.nan  # an unusable table (table_arrays names the problem)
    left, weight = _bracket(half_headings[joint, half], count, relative)
    right = min(left + 1, count - 1)
    values = half_values[joint, half]
    next_row = min(row + 1, values.shape[0] - 1)
    at_row = (1.0 - weight) * values[row, left] + weight * values[row, right]
    at_next = (1.0 - weight) * values[next_row, left] + weight * values[next_row, right]
    return (1.0 - row_weight) * at_row + row_weight * at_next


@nb.njit(cache=True, nogil=True)
def _planar_row(q2, dq1, dq2, table, limits):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(sigma_1, sigma_2, flags) of one planar motion: elbow angle q2 [rad], displacement (dq1, dq2) [rad]."""
    static, amplitude_low, amplitude_high = limits
    q2_grid = table[0]
    q2 = math.pi - np.mod(math.pi - q2, 2.0 * math.pi)  # wrapped to (-pi, pi]
    if q2 < 0.0:  # mirror image: (q1, q2) -> (-q1, -q2)
        dq1, dq2 = -dq1, -dq2
    q2 = abs(q2)
    low, high = q2_grid[0], q2_grid[q2_grid.shape[0] - 1]
    amplitude = math.hypot(dq1, dq2)
    moving = amplitude > static
    flags = 0
    if q2 < low - 1e-9 or q2 > high + 1e-9:
        flags |= Q2_OUTSIDE
    if moving and (amplitude < amplitude_low or amplitude > amplitude_high):
        flags |= AMPLITUDE_OUTSIDE
    row, row_weight = _bracket(q2_grid, q2_grid.shape[0], min(max(q2, low), high))
    if not moving:  # no motion at all: sigma_1 of a pure shoulder motion on both joints
        alone = _heading_sigma(0, row, row_weight, 0.0, table)
        return alone, alone, flags
    heading = np.mod(math.atan2(dq2, dq1), 2.0 * math.pi)
    sigma_1 = _heading_sigma(0, row, row_weight, heading, table)
    sigma_2 = _heading_sigma(1, row, row_weight, heading, table)
    if abs(dq1) <= static:  # tie-break: a static joint takes the moving joint's sigma
        sigma_1 = sigma_2
    if abs(dq2) <= static:
        sigma_2 = sigma_1
    return sigma_1, sigma_2, flags


@nb.njit(cache=True, nogil=True)
def planar_rows(q2, delta, table, limits, sigma):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Table lookup of B planar two-link motions.

    Parameters
    ----------
    q2 : ndarray, shape (B,)
        Elbow angles q2(0) at the start [rad].
    delta : ndarray, shape (B, 2)
        Displacements (dq1, dq2) [rad].
    table : tuple of ndarray
        The table laid out by :func:`table_arrays`.
    limits : tuple of 3 float
        ``(static, amplitude_low, amplitude_high)`` [rad]: a joint moving at most ``static`` is static
        (:data:`mvreach.sigma.lookup.STATIC_TOLERANCE`); amplitudes outside the range are flagged
        (:data:`mvreach.sigma.lookup.AMPLITUDE_RANGE`).
    sigma : ndarray, shape (B, 2)
        Out: (sigma_1, sigma_2), dimensionless.

    Returns
    -------
    flags : int
        :data:`Q2_OUTSIDE` | :data:`AMPLITUDE_OUTSIDE` of all motions or-ed together (0: all inside the range).
    q2_outside, amplitude_outside : int
        How many motions have q2(0), their amplitude, outside the range.
    """
    every, q2_outside, amplitude_outside = 0, 0, 0
    for b in range(q2.shape[0]):
        sigma[b, 0], sigma[b, 1], flags = _planar_row(q2[b], delta[b, 0], delta[b, 1], table, limits)
        every |= flags
        q2_outside += (flags & Q2_OUTSIDE) != 0
        amplitude_outside += (flags & AMPLITUDE_OUTSIDE) != 0
    return every, q2_outside, amplitude_outside


@nb.njit(cache=True, nogil=True)
def _unit(x, y, z):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(x, y, z) / its length, and the length (the vector itself where it has zero length)."""
    length = math.sqrt(x * x + y * y + z * z)
    if length < _ZERO_LENGTH:
        return x, y, z, length
    return x / length, y / length, z / length, length


@nb.njit(cache=True, nogil=True)
def _link_frame(ux, uy, uz, ax, ay, az):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Columns of the upper-arm link's rotation: unit upper arm u, the elbow axis a made perpendicular to it
    (unit), u x that; and the length of the perpendicular part (below :data:`_ZERO_LENGTH`: no frame)."""
    along = ax * ux + ay * uy + az * uz
    sx, sy, sz, length = _unit(ax - along * ux, ay - along * uy, az - along * uz)
    return (ux, uy, uz), (sx, sy, sz), (uy * sz - uz * sy, uz * sx - ux * sz, ux * sy - uy * sx), length


@nb.njit(cache=True, nogil=True)
def _rotation_vector(m):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Rotation vector (3-tuple, angle [rad] in [0, pi] times the unit axis) of the rotation matrix m (3, 3), as
    scipy's ``Rotation.from_matrix(m).as_rotvec()``: the quaternion from the largest of the diagonal and the
    trace, canonical (w >= 0; for w = 0 the first non-zero of x, y, z positive)."""
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    choice = 0
    largest = m[0, 0]
    for i in (1, 2):
        if m[i, i] > largest:
            choice, largest = i, m[i, i]
    quaternion = np.empty(4)
    if trace > largest:
        quaternion[0] = m[2, 1] - m[1, 2]
        quaternion[1] = m[0, 2] - m[2, 0]
        quaternion[2] = m[1, 0] - m[0, 1]
        quaternion[3] = 1.0 + trace
    else:
        i = choice
        j = (i + 1) % 3
        k = (j + 1) % 3
        quaternion[i] = 1.0 - trace + 2.0 * m[i, i]
        quaternion[j] = m[j, i] + m[i, j]
        quaternion[k] = m[k, i] + m[i, k]
        quaternion[3] = m[k, j] - m[j, k]
    norm = math.sqrt(quaternion[0] ** 2 + quaternion[1] ** 2 + quaternion[2] ** 2 + quaternion[3] ** 2)
    x, y, z, w = quaternion[0] / norm, quaternion[1] / norm, quaternion[2] / norm, quaternion[3] / norm
    if w < 0.0 or (w == 0.0 and (x < 0.0 or (x == 0.0 and (y < 0.0 or (y == 0.0 and z < 0.0))))):
        x, y, z, w = -x, -y, -z, -w
    angle = 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), w)
    if angle <= 1e-3:  # series of angle / sin(angle / 2)
        squared = angle * angle
        scale = 2.0 + squared / 12.0 + 7.0 * squared * squared / 2880.0
    else:
        scale = angle / math.sin(angle / 2.0)
    return scale * x, scale * y, scale * z


@nb.njit(cache=True, nogil=True)
def _upper_arm_rotation(origins, axes, start, goal, shoulder, elbow, link):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """(omega_s (3-tuple), alpha [rad], elbow axis at the start (3-tuple), flags) of one motion: rows ``start``
    and ``goal`` of ``origins`` and ``axes`` (2B, n, 3); see :func:`spatial_rows`."""
    distal = shoulder[shoulder.shape[0] - 1]
    flags = 0
    u0 = _unit(
        origins[start, elbow, 0] - origins[start, distal, 0],
        origins[start, elbow, 1] - origins[start, distal, 1],
        origins[start, elbow, 2] - origins[start, distal, 2],
    )
    u1 = _unit(
        origins[goal, elbow, 0] - origins[goal, distal, 0],
        origins[goal, elbow, 1] - origins[goal, distal, 1],
        origins[goal, elbow, 2] - origins[goal, distal, 2],
    )
    a0 = _unit(axes[start, elbow, 0], axes[start, elbow, 1], axes[start, elbow, 2])
    if u0[3] < _ZERO_LENGTH or u1[3] < _ZERO_LENGTH:
        flags |= ZERO_UPPER_ARM
    if a0[3] < _ZERO_LENGTH:
        flags |= ZERO_ELBOW_AXIS
    if flags != 0:
        return (0.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0), flags
    elbow_axis = (a0[0], a0[1], a0[2])
    if link:
        f0 = _link_frame(u0[0], u0[1], u0[2], a0[0], a0[1], a0[2])
        f1 = _link_frame(u1[0], u1[1], u1[2], axes[goal, elbow, 0], axes[goal, elbow, 1], axes[goal, elbow, 2])
        if f0[3] < _ZERO_LENGTH or f1[3] < _ZERO_LENGTH:
            return (0.0, 0.0, 0.0), 0.0, elbow_axis, PARALLEL_ELBOW_AXIS
        relative = np.empty((3, 3))  # F1 F0^T, F = [u | side | u x side] as columns
        for i in range(3):
            for j in range(3):
                relative[i, j] = f1[0][i] * f0[0][j] + f1[1][i] * f0[1][j] + f1[2][i] * f0[2][j]
        rx, ry, rz = _rotation_vector(relative)
        alpha = math.sqrt(rx * rx + ry * ry + rz * rz)
        scale = max(alpha, 1e-300)
        return (rx / scale, ry / scale, rz / scale), alpha, elbow_axis, 0
    cx = u0[1] * u1[2] - u0[2] * u1[1]  # u0 x u1
    cy = u0[2] * u1[0] - u0[0] * u1[2]
    cz = u0[0] * u1[1] - u0[1] * u1[0]
    sine = math.sqrt(cx * cx + cy * cy + cz * cz)
    alpha = math.atan2(sine, u0[0] * u1[0] + u0[1] * u1[1] + u0[2] * u1[2])
    if not sine > 1e-12:  # a reversed direction has no unique axis: the elbow axis made perpendicular to u
        along = a0[0] * u0[0] + a0[1] * u0[1] + a0[2] * u0[2]
        cx, cy, cz = a0[0] - along * u0[0], a0[1] - along * u0[1], a0[2] - along * u0[2]
    length = max(math.sqrt(cx * cx + cy * cy + cz * cz), 1e-300)
    return (cx / length, cy / length, cz / length), alpha, elbow_axis, 0


@nb.njit(cache=True, nogil=True)
def spatial_rows(  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    origins, axes, start, goal, shoulder, elbow, link, table, limits, omega, alpha, q_s, planar, joint, sigma
):
    """The 7-DOF mapping (paper section 3, Fig. 4) of B motions of an arm with n joints.

    Parameters
    ----------
    origins, axes : ndarray, shape (2B, n, 3)
        A point on each joint axis [m] and the axis (unit, or any length for the goal's elbow axis), world
        frame: rows 0 ... B - 1 at the start postures, B ... 2B - 1 at the goals (``arm.joint_frames``).
    start, goal : ndarray, shape (B, n)
        The joint positions [rad] (the elbow's is the planar q2).
    shoulder : ndarray of int64, shape (3,)
        The shoulder joints, proximal to distal.
    elbow : int
        The elbow joint.
    link : bool
        The full rotation of the upper-arm link (``rotation="link"``), else the smallest rotation of its direction.
    table, limits
        As in :func:`planar_rows`.
    omega : ndarray, shape (B, 3)
        Out: unit axis omega_s of the upper-arm rotation, world frame (zeros where alpha = 0).
    alpha, q_s : ndarray, shape (B,)
        Out: rotation angle [rad] in [0, pi] (0 where at most ``static``) and the planar shoulder angle +-alpha.
    planar : ndarray, shape (B, 2)
        Out: (sigma_s, sigma_e), the planar lookup of (0, q2 start) -> (q_s, q2 goal).
    joint : ndarray of int64, shape (B,)
        Out: the joint that gets sigma_s (the shoulder joint whose axis is closest to omega_s; -1 where alpha = 0).
    sigma : ndarray, shape (B, n)
        Out: sigma_s on that joint, sigma_e on every other.

    Returns
    -------
    flags : int
        The flags of the planar lookup (:func:`planar_rows`) and :data:`ZERO_UPPER_ARM` |
        :data:`ZERO_ELBOW_AXIS` | :data:`PARALLEL_ELBOW_AXIS` of the motions without a mapping (whose outputs are
        meaningless), or-ed together.
    q2_outside, amplitude_outside : int
        As in :func:`planar_rows`.
    """
    n_motions = start.shape[0]
    every, q2_outside, amplitude_outside = 0, 0, 0
    for b in range(n_motions):
        axis, angle, elbow_axis, problems = _upper_arm_rotation(origins, axes, b, n_motions + b, shoulder, elbow, link)
        if problems != 0:
            every |= problems
            continue
        if not angle > limits[0]:  # no upper-arm rotation: no axis
            angle = 0.0
            axis = (0.0, 0.0, 0.0)
        shoulder_angle = angle
        if axis[0] * elbow_axis[0] + axis[1] * elbow_axis[1] + axis[2] * elbow_axis[2] < 0.0:
            shoulder_angle = -angle
        elbow_start = start[b, elbow]
        sigma_s, sigma_e, flags = _planar_row(elbow_start, shoulder_angle, goal[b, elbow] - elbow_start, table, limits)
        every |= flags
        q2_outside += (flags & Q2_OUTSIDE) != 0
        amplitude_outside += (flags & AMPLITUDE_OUTSIDE) != 0
        chosen = -1
        if angle > limits[0]:
            best = -1.0
            for i in range(shoulder.shape[0]):
                m = shoulder[i]
                alignment = abs(axes[b, m, 0] * axis[0] + axes[b, m, 1] * axis[1] + axes[b, m, 2] * axis[2])
                if alignment > best:  # the first on a tie
                    best, chosen = alignment, m
        omega[b, 0], omega[b, 1], omega[b, 2] = axis
        alpha[b], q_s[b] = angle, shoulder_angle
        planar[b, 0], planar[b, 1] = sigma_s, sigma_e
        joint[b] = chosen
        sigma[b, :] = sigma_e
        if chosen >= 0:
            sigma[b, chosen] = sigma_s
    return every, q2_outside, amplitude_outside
