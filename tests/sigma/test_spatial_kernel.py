"""The compiled sigma lookup (mvreach.sigma.spatial_kernel) against the numpy lookup it replaced
(tests/references/sigma_mapping.py): the same values, warnings and errors, and HumanArm's compiled joint frames
against its numpy product of exponentials."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from references import sigma_mapping as reference
from scipy.spatial.transform import Rotation

import mvreach as mr
from mvreach import sigma as sg
from mvreach.arms.human import HumanArm
from mvreach.arms.robots import load_human_right_arm, load_panda
from mvreach.sigma import SigmaRangeWarning, SigmaTable
from mvreach.sigma import spatial_kernel as kernel

TABLE = sg.shipped_table()
#: The tolerance of the brief: the compiled lookup equals the numpy one to this, absolutely.
ATOL = 1e-12
FIELDS = ("omega_s", "alpha", "q_s", "elbow_start", "elbow_goal", "sigma_s", "sigma_e", "sigma")


def caught(function, *args, **kwargs):
    """(result or the ValueError's text, [(category, message), ...]) of a call, every warning recorded."""
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        try:
            result = function(*args, **kwargs)
        except ValueError as error:
            result = f"ValueError: {error}"
    return result, [(w.category, str(w.message)) for w in record]


def assert_same_motion(fast, slow, atol=ATOL):
    for name in FIELDS:
        np.testing.assert_allclose(getattr(fast, name), getattr(slow, name), rtol=0, atol=atol, err_msg=name)
    np.testing.assert_array_equal(fast.shoulder_joint, slow.shoulder_joint)
    assert fast.shoulder_joint.dtype == slow.shoulder_joint.dtype
    assert fast.sigma.shape == slow.sigma.shape


def whole_range_pairs(arm, count, seed):
    """Seeded (start, goal) pairs uniform over the arm's whole joint ranges, each (count, n)."""
    rng = np.random.default_rng(seed)
    low, high = arm.limits[:, 0], arm.limits[:, 1]
    return rng.uniform(low, high, (count, arm.n_joints)), rng.uniform(low, high, (count, arm.n_joints))


# ---------------------------------------------------------------------------------------------- joint frames


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("shape", [(), (2,), (5, 3), (0,)])
def test_human_joint_frames_match_the_numpy_chain(side, shape):
    arm = HumanArm.from_height(1.6, side=side)
    q = np.random.default_rng(len(shape)).uniform(-np.pi, np.pi, (*shape, 7))
    points, axes = arm.joint_frames(q)
    chain_axes, chain_points, _, _ = arm._chain(q)
    assert points.shape == axes.shape == (*shape, 7, 3)
    np.testing.assert_allclose(points, chain_points, rtol=1e-14, atol=1e-14 * arm.reach)
    np.testing.assert_allclose(axes, chain_axes, rtol=1e-14, atol=1e-14)


def test_human_joint_frames_over_the_joint_ranges_and_their_errors():
    arm = HumanArm()
    q = np.random.default_rng(3).uniform(arm.limits[:, 0], arm.limits[:, 1], (20_000, 7))
    points, axes = arm.joint_frames(q)
    chain_axes, chain_points, _, _ = arm._chain(q)
    assert np.abs(points - chain_points).max() <= 1e-14 * arm.reach
    assert np.abs(axes - chain_axes).max() <= 1e-14
    np.testing.assert_allclose(np.linalg.norm(axes, axis=-1), 1.0, atol=1e-15)
    as_list = arm.joint_frames(q[0].tolist())
    np.testing.assert_array_equal(as_list[0], points[0])
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 7\)"):
        arm.joint_frames(np.zeros(6))
    with pytest.raises(ValueError, match="finite"):
        arm.joint_frames(np.full(7, np.nan))


# ---------------------------------------------------------------------------------------------- rotation vector


def rotation_vector(matrix):
    return np.array(kernel._rotation_vector(np.ascontiguousarray(matrix, dtype=float)))


def test_rotation_vector_matches_scipy_near_zero_and_near_pi():
    rng = np.random.default_rng(7)
    axes = rng.normal(size=(400, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate(
        [
            rng.uniform(0.0, np.pi, 100),
            [0.0, 1e-300, 1e-12, 1e-9, 1e-6, 9.99e-4, 1e-3, 1.001e-3, 0.5, 1.0, 2.0, 3.0],
            np.pi - np.logspace(-1, -9, 88),
            np.pi - np.logspace(-10, -15, 100),
            np.full(100, np.pi),
        ]
    )
    matrices = Rotation.from_rotvec(axes * angles[:, None]).as_matrix()
    expected = Rotation.from_matrix(matrices).as_rotvec()
    found = np.array([rotation_vector(m) for m in matrices])
    np.testing.assert_allclose(found, expected, rtol=0, atol=ATOL)
    # the axes themselves (not only the matrices' rotation vectors) come back, up to the sign at pi
    cosine = np.abs(np.sum(found * axes, axis=1)) / np.maximum(np.linalg.norm(found, axis=1), 1e-300)
    assert np.all(cosine[angles > 1e-6] > 1 - 1e-9)
    assert np.all(np.linalg.norm(found, axis=1) <= np.pi + 1e-15)
    # the identity, and rotations by pi about the coordinate axes (no antisymmetric part at all)
    np.testing.assert_array_equal(rotation_vector(np.eye(3)), np.zeros(3))
    for axis in np.eye(3):
        turned = Rotation.from_rotvec(np.pi * axis).as_matrix()
        np.testing.assert_allclose(np.abs(rotation_vector(turned)), np.pi * axis, atol=ATOL)


# ---------------------------------------------------------------------------------------------- planar lookup


def planar_motions(count, seed):
    """Planar motions over and beyond the table: q2(0) in [-2 pi, 2 pi] (mirror, wrapping, outside the rows),
    amplitudes 0 - 2 rad, and the special cases: static joints, tiny motions, no motion, grid points."""
    rng = np.random.default_rng(seed)
    start = np.column_stack([rng.uniform(-3, 3, count), rng.uniform(-2 * np.pi, 2 * np.pi, count)])
    delta = rng.uniform(-1.4, 1.4, (count, 2))
    kind = rng.integers(0, 8, count)
    delta[kind == 1, 0] = 0.0  # static shoulder
    delta[kind == 2, 1] = 0.0  # static elbow
    delta[kind == 3] = 0.0  # no motion
    delta[kind == 4] *= 1e-9  # around the static tolerance
    row = rng.integers(0, TABLE.q2_start.size, count)
    column = rng.integers(0, TABLE.heading.size, count)
    on_grid = kind == 5  # exactly on the table's rows and headings
    start[on_grid, 1] = TABLE.q2_start[row[on_grid]] * rng.choice([-1.0, 1.0], on_grid.sum())
    amplitude = rng.uniform(0.1, 1.2, count)
    heading = TABLE.heading[column]
    delta[on_grid] = (amplitude[:, None] * np.column_stack([np.cos(heading), np.sin(heading)]))[on_grid]
    return start, start + delta


def test_planar_matches_the_numpy_rules_on_many_motions():
    start, goal = planar_motions(20_000, seed=2024)
    fast = sg.planar(start, goal, out_of_range="ignore")
    slow = reference.planar_reference(start, goal, out_of_range="ignore")
    np.testing.assert_allclose(fast, slow, rtol=0, atol=ATOL)
    for i in range(0, 200, 7):  # one motion at a time, shape (2,)
        np.testing.assert_allclose(sg.planar(start[i], goal[i], out_of_range="ignore"), slow[i], rtol=0, atol=ATOL)


@pytest.mark.parametrize("mode", ["warn", "raise", "ignore"])
def test_planar_warns_and_raises_as_the_numpy_rules(mode):
    start, goal = planar_motions(300, seed=5)
    batches = [
        (start, goal),
        (start[:1], goal[:1]),
        ([0.0, 1.5], [0.3, 1.5]),  # inside
        ([0.0, 0.3], [0.3, 0.3]),  # q2(0) below the rows
        ([0.0, 1.5], [1.3, 1.5]),  # amplitude above the range
        ([0.0, 2.9], [0.05, 2.9]),  # both
        ([0.0, 2.9], [0.0, 2.9]),  # no motion: only q2(0)
    ]
    for q_start, q_goal in batches:
        fast = caught(sg.planar, q_start, q_goal, out_of_range=mode)
        slow = caught(reference.planar_reference, q_start, q_goal, out_of_range=mode)
        assert fast[1] == slow[1]
        if isinstance(slow[0], str):
            assert fast[0] == slow[0]
        else:
            np.testing.assert_allclose(fast[0], slow[0], rtol=0, atol=ATOL)


def test_planar_warning_points_at_the_callers_line():
    with pytest.warns(SigmaRangeWarning) as record:
        sg.planar([0.0, 0.3], [0.3, 0.3])
    assert record[0].filename == __file__


def sub_table(rows, columns):
    """The shipped table restricted to some rows and heading columns."""
    arrays = {name: getattr(TABLE, name)[np.ix_(rows, columns)] for name in ("sigma1", "sigma2")}
    arrays |= {name: getattr(TABLE, name)[np.ix_(rows, columns)] for name in ("path_area", "peak_time")}
    return SigmaTable(TABLE.q2_start[rows], TABLE.heading[columns], **arrays, metadata={"amplitude": 0.4})


@pytest.mark.parametrize(
    "rows, columns",
    [
        (slice(None), slice(None, None, 5)),  # coarse headings
        ([9], slice(None)),  # a single row
        ([0, 20], [3, 20, 40, 60]),  # one column strictly inside each half circle
        ([2, 5, 11], [0, 18, 36, 54]),  # only the axis headings: one column inside each half circle
        ([2, 5, 11], [18, 54]),  # pi/2 and 3 pi/2 only: sigma_1 has no column strictly inside a half circle
    ],
)
def test_planar_with_other_tables(rows, columns):
    rows = np.arange(TABLE.q2_start.size)[rows]
    columns = np.arange(TABLE.heading.size)[columns]
    table = sub_table(rows, columns)
    start, goal = planar_motions(2000, seed=int(rows.sum() + columns.sum()))
    for mode in ("warn", "ignore", "raise"):
        fast = caught(sg.planar, start, goal, table=table, out_of_range=mode)
        slow = caught(reference.planar_reference, start, goal, table=table, out_of_range=mode)
        assert fast[1] == slow[1]
        if isinstance(slow[0], str):
            assert fast[0] == slow[0]
        else:
            np.testing.assert_allclose(fast[0], slow[0], rtol=0, atol=ATOL)
    if columns.size == 2:
        with pytest.raises(ValueError, match="no heading strictly inside a half circle"):
            sg.planar(start, goal, table=table, out_of_range="ignore")


# ---------------------------------------------------------------------------------------------- spatial mapping


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("rotation", ["link", "direction"])
def test_spatial_matches_the_numpy_mapping_over_the_whole_joint_ranges(side, rotation):
    arm = HumanArm(side=side)
    start, goal = whole_range_pairs(arm, 10_000, seed=11 if side == "right" else 12)
    fast = sg.shoulder_elbow_motion(arm, start, goal, rotation=rotation, out_of_range="ignore")
    slow = reference.shoulder_elbow_motion_reference(arm, start, goal, rotation=rotation, out_of_range="ignore")
    assert_same_motion(fast, slow)
    # the cases the random pairs cover: mirror (q2 < 0), q2 outside the rows, amplitudes outside the range
    assert np.any(start[:, 3] < 0) and np.any(start[:, 3] > TABLE.q2_start[-1])
    amplitude = np.hypot(fast.q_s, fast.elbow_goal - fast.elbow_start)
    assert np.any(amplitude > sg.AMPLITUDE_RANGE[1])  # (amplitudes below the range: edge_motions)
    assert fast.alpha.max() > 3.0


def edge_motions(arm):
    """(start, goal) rows of the special cases of the mapping for a HumanArm."""
    base = np.array([0.3, -0.4, 0.2, 1.0, 0.1, 0.0, 0.2])
    cases = []
    cases.append((base, base))  # no motion at all
    cases.append((base, base + [0, 0, 0, 0.5, 0, 0, 0]))  # pure elbow motion: no rotation
    cases.append((base, base + [0, 0, 0, 0, 0.4, -0.3, 0.1]))  # pure forearm and wrist motion
    cases.append((base, base + [0.4, -0.3, 0.2, 0, 0, 0, 0]))  # static elbow
    cases.append((base, base + [0.4, -0.3, 0.2, 1e-10, 0, 0, 0]))  # elbow within the static tolerance
    cases.append((base, base + [1e-10, 0, 0, 0.3, 0, 0, 0]))  # rotation within the static tolerance
    cases.append((base, base + [0, 0.5, 0, 0.4, 0, 0, 0]))  # flexion with the elbow
    for step in (1e-3, 1e-6, 1e-9):  # upper-arm rotations near pi (q1 spans pi: -135 to 45 deg)
        low = np.array([-0.75 * np.pi, -0.2, 0.3, 0.9, 0, 0, 0])
        cases.append((low, low + [np.pi - step, 0, 0, 0.2, 0, 0, 0]))
    cases.append(([0.1, 0.2, 0.0, -0.1, 0, 0, 0], [0.3, 0.1, 0.2, -0.15, 0, 0, 0]))  # mirror: q2 < 0
    cases.append(([0.1, 0.2, 0.0, 0.2, 0, 0, 0], [0.3, 0.1, 0.2, 0.6, 0, 0, 0]))  # q2 below the rows
    cases.append(([0.1, 0.2, 0.3, 1.5, 0, 0, 0], [0.12, 0.2, 0.3, 1.6, 0, 0, 0]))  # amplitude below the range
    cases.append(([-2.0, -2.0, -1.0, 0.8, 0, 0, 0], [0.5, 1.2, 1.2, 2.4, 0, 0, 0]))  # amplitude above it
    start, goal = (np.array(rows, dtype=float) for rows in zip(*cases, strict=True))
    return np.clip(start, arm.limits[:, 0], arm.limits[:, 1]), np.clip(goal, arm.limits[:, 0], arm.limits[:, 1])


@pytest.mark.parametrize("rotation", ["link", "direction"])
def test_spatial_edge_cases_match_the_numpy_mapping(rotation):
    arm = HumanArm()
    start, goal = edge_motions(arm)
    fast = sg.shoulder_elbow_motion(arm, start, goal, rotation=rotation, out_of_range="ignore")
    slow = reference.shoulder_elbow_motion_reference(arm, start, goal, rotation=rotation, out_of_range="ignore")
    assert_same_motion(fast, slow)
    assert fast.alpha[0] == fast.alpha[1] == fast.alpha[2] == 0.0 and fast.shoulder_joint[1] == -1
    assert np.all(fast.sigma[1] == fast.sigma_e[1])
    if rotation == "link":
        assert np.pi - fast.alpha[-5] == pytest.approx(1e-9, abs=1e-11)
    for i in range(len(start)):  # one motion at a time, shape (7,)
        np.testing.assert_allclose(
            sg.spatial(arm, start[i], goal[i], rotation=rotation, out_of_range="ignore"),
            slow.sigma[i],
            rtol=0,
            atol=ATOL,
        )


def test_spatial_at_exactly_pi_has_the_numpy_angle_and_an_axis_up_to_its_sign():
    arm = HumanArm()
    start = np.array([-0.75 * np.pi, 0.0, 0.0, 1.2, 0, 0, 0])
    goal = start + [np.pi, 0, 0, 0.3, 0, 0, 0]
    fast = sg.shoulder_elbow_motion(arm, start, goal, out_of_range="ignore")
    slow = reference.shoulder_elbow_motion_reference(arm, start, goal, out_of_range="ignore")
    assert fast.alpha[0] == pytest.approx(np.pi, abs=1e-12) and slow.alpha[0] == pytest.approx(np.pi, abs=1e-12)
    assert abs(fast.omega_s[0] @ slow.omega_s[0]) == pytest.approx(1.0, abs=1e-12)
    assert fast.shoulder_joint[0] == slow.shoulder_joint[0] == 0


def test_a_tie_of_the_sign_rule_is_decided_by_rounding_in_both():
    """Horizontal adduction alone (axis z) with q3 = 0 (elbow axis horizontal): omega_s . omega_e is 0 up to
    rounding, so q_s = +-alpha flips with the last bit of the joint frames, in the numpy mapping as here; both
    agree on everything else."""
    arm = HumanArm()
    start = np.array([0.1, 0.2, 0.0, 1.5, 0, 0, 0])
    goal = start + [0.3, 0, 0, 0.1, 0, 0, 0]
    fast = sg.shoulder_elbow_motion(arm, start, goal)
    slow = reference.shoulder_elbow_motion_reference(arm, start, goal)
    assert abs(fast.omega_s[0] @ arm.joint_frames(start)[1][3]) < 1e-15
    np.testing.assert_allclose(np.abs(fast.q_s), np.abs(slow.q_s), atol=ATOL)
    np.testing.assert_allclose(fast.alpha, slow.alpha, atol=ATOL)
    assert fast.shoulder_joint[0] == slow.shoulder_joint[0] == 0


@pytest.mark.parametrize("mode", ["warn", "raise", "ignore"])
def test_spatial_warns_and_raises_as_the_numpy_mapping(mode):
    arm = HumanArm()
    start, goal = edge_motions(arm)
    random_start, random_goal = whole_range_pairs(arm, 50, seed=3)
    batches = [(start, goal), (random_start, random_goal)] + [(start[i], goal[i]) for i in range(len(start))]
    for q_start, q_goal in batches:
        for rotation in ("link", "direction"):
            fast = caught(sg.spatial, arm, q_start, q_goal, rotation=rotation, out_of_range=mode)
            slow = caught(reference.spatial_reference, arm, q_start, q_goal, rotation=rotation, out_of_range=mode)
            assert fast[1] == slow[1]
            if isinstance(slow[0], str):
                assert fast[0] == slow[0]
            else:
                np.testing.assert_allclose(fast[0], slow[0], rtol=0, atol=ATOL)


def test_spatial_warning_points_at_the_callers_line_and_bad_arguments_are_named():
    arm = HumanArm()
    start = np.array([0.1, 0.2, 0.0, 0.2, 0, 0, 0])
    with pytest.warns(SigmaRangeWarning, match="q2") as record:
        sg.spatial(arm, start, start + 0.3)
    assert record[0].filename == __file__
    with pytest.warns(SigmaRangeWarning) as record:
        sg.for_arm(arm, start, start + 0.3)
    assert record[0].filename == __file__
    for function in (sg.spatial, reference.spatial_reference):
        for kwargs, match in (({"rotation": "twist"}, "rotation"), ({"out_of_range": "loud"}, "out_of_range")):
            with pytest.raises(ValueError, match=match):
                function(arm, start, start + 0.3, **kwargs)
        with pytest.raises(ValueError, match="q_goal must have 7 joints"):
            function(arm, start, np.zeros(6))
        with pytest.raises(ValueError, match="matching batch sizes"):
            function(arm, np.zeros((3, 7)), np.zeros((2, 7)))


class FramedArm:
    """A 7-joint arm whose joint frames are HumanArm's, changed by ``edit(origins, axes)`` (degenerate arms)."""

    n_joints = 7
    shoulder_joints = (0, 1, 2)
    elbow_joint = 3

    def __init__(self, edit):
        self.human = HumanArm()
        self.limits = self.human.limits
        self.joint_names = self.human.joint_names
        self.edit = edit

    def joint_frames(self, q):
        origins, axes = self.human.joint_frames(q)
        origins, axes = origins.copy(), axes.copy()
        self.edit(origins, axes)
        return origins, axes

    def fk(self, q):
        return self.human.fk(q)


def zero_upper_arm(origins, axes):
    origins[..., 3, :] = origins[..., 2, :]


def zero_elbow_axis(origins, axes):
    axes[..., 3, :] = 0.0


def elbow_axis_along_the_upper_arm(origins, axes):
    axes[..., 3, :] = origins[..., 3, :] - origins[..., 2, :]


def zero_elbow_axis_at_the_goal(origins, axes):
    axes[axes.shape[0] // 2 :, 3, :] = 0.0  # the mapping's one call has the goals in its second half


@pytest.mark.parametrize(
    "edit", [zero_upper_arm, zero_elbow_axis, elbow_axis_along_the_upper_arm, zero_elbow_axis_at_the_goal]
)
def test_degenerate_joint_frames_raise_as_the_numpy_mapping(edit):
    arm = FramedArm(edit)
    start, goal = whole_range_pairs(arm.human, 4, seed=1)
    for rotation in ("link", "direction"):
        fast = caught(sg.spatial, arm, start, goal, rotation=rotation)
        slow = caught(reference.spatial_reference, arm, start, goal, rotation=rotation)
        assert fast[1] == slow[1]
        if isinstance(slow[0], str):
            assert fast[0] == slow[0]
        else:
            np.testing.assert_allclose(fast[0], slow[0], rtol=0, atol=ATOL)
    if edit is not zero_elbow_axis_at_the_goal:
        with pytest.raises(ValueError, match="zero length"):
            sg.spatial(arm, start, goal)


@pytest.mark.parametrize("load", [load_human_right_arm, load_panda])
def test_spatial_of_urdf_arms_matches_the_numpy_mapping(load):
    arm = load()
    start, goal = whole_range_pairs(arm, 2000, seed=4)
    for rotation in ("link", "direction"):
        fast = sg.shoulder_elbow_motion(arm, start, goal, rotation=rotation, out_of_range="ignore")
        slow = reference.shoulder_elbow_motion_reference(arm, start, goal, rotation=rotation, out_of_range="ignore")
        assert_same_motion(fast, slow)


def test_for_arm_and_reach_auto_use_the_same_mapping():
    arm = HumanArm()
    start, goal = whole_range_pairs(arm, 300, seed=8)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SigmaRangeWarning)
        batch = sg.for_arm(arm, start, goal)
        np.testing.assert_array_equal(batch, sg.spatial(arm, start, goal))
        np.testing.assert_allclose(batch, reference.spatial_reference(arm, start, goal), rtol=0, atol=ATOL)
        single = sg.for_arm(arm, start[0], goal[0])
        assert single.shape == (1, 7)
        np.testing.assert_array_equal(single[0], batch[0])
        motion = mr.reach(start[:3], goal[:3], 1.0, sigma="auto", arm=arm)
    np.testing.assert_array_equal(motion.sigma, batch[:3])
