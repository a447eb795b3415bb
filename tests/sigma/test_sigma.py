"""The sigma table (fit, regeneration, lookup), its acceptance numbers and the 7-DOF mapping."""

from __future__ import annotations

import contextlib
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import mvreach as mr
from mvreach import metrics
from mvreach import sigma as sg
from mvreach.experiments import sigma_table_fit as sigma_fit
from mvreach.sigma import SigmaRangeWarning
from mvreach.sigma.lookup import checked_for_arm

TABLE = sg.shipped_table()
ARM2 = mr.PlanarArm([0.35, 0.35])
SETTINGS = sigma_fit.FitSettings()


@contextlib.contextmanager
def no_range_warnings():
    """Fail on any SigmaRangeWarning inside the block."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", SigmaRangeWarning)
        yield


# ---------------------------------------------------------------------------------------------- the fit


def test_cost_kernel_matches_reach_and_metrics():
    """The compiled J_traj / t_peak equal path_area and the speed argmax of reach() motions."""
    rng = np.random.default_rng(7)
    evaluator = sigma_fit._Evaluator(SETTINGS)
    q2 = rng.uniform(0.6, 2.6, 4)
    heading = rng.uniform(0.0, 2.0 * np.pi, 4)
    dq1, dq2 = 0.5 * np.cos(heading), 0.5 * np.sin(heading)
    k1, k2 = rng.integers(0, SETTINGS.sigma_lattice, (2, 4, 3))
    _, area, t_peak = evaluator.costs(q2, dq1, dq2, k1, k2)
    sigma = SETTINGS.sigma_values
    for c in range(4):
        for p in range(3):
            motion = mr.reach(
                [0.0, q2[c]],
                [dq1[c], q2[c] + dq2[c]],
                SETTINGS.duration,
                sigma=[sigma[k1[c, p]], sigma[k2[c, p]]],
                arm=ARM2,
            )
            assert area[c, p] == pytest.approx(metrics.path_area(motion.hand), rel=1e-12)
            assert t_peak[c, p] == motion.t[np.argmax(metrics.speed(motion.t, motion.hand))]


def test_shipped_table_is_what_the_fit_regenerates():
    rows, columns = [0, 9, 20], [0, 1, 17, 18, 30, 47, 54, 71]
    fresh = sigma_fit.fit_table(SETTINGS, rows=rows, columns=columns)
    grid = np.ix_(rows, columns)
    for name in ("sigma1", "sigma2", "peak_time"):  # lattice values and sample times: equal
        np.testing.assert_allclose(getattr(fresh, name), getattr(TABLE, name)[grid], rtol=1e-12, atol=0.0)
    # J_traj [m^2] of ~1e-4: ulp-level changes of the core's profiles show at ~1e-14 m^2
    np.testing.assert_allclose(fresh.path_area, TABLE.path_area[grid], rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(fresh.q2_start, TABLE.q2_start[rows])
    np.testing.assert_array_equal(fresh.heading, TABLE.heading[columns])
    assert TABLE.metadata == SETTINGS.metadata()


def test_table_shape_range_and_save_load_round_trip(tmp_path):
    assert TABLE.sigma1.shape == (21, 72)
    np.testing.assert_allclose(TABLE.q2_start, np.linspace(0.6, 2.6, 21))
    np.testing.assert_allclose(np.degrees(TABLE.heading), np.arange(0, 360, 5))
    for values in (TABLE.sigma1, TABLE.sigma2):
        assert values.min() > 0.0 and values.max() <= 0.5
    TABLE.save(tmp_path / "t.json")
    again = sg.SigmaTable.load(tmp_path / "t.json")
    for name in ("q2_start", "heading", "sigma1", "sigma2", "path_area", "peak_time"):
        np.testing.assert_array_equal(getattr(again, name), getattr(TABLE, name))
    assert again.metadata == TABLE.metadata


def test_fitted_motions_peak_near_mid_movement():
    """The J_vel term works: the fitted motions peak within 0.1 t_f of t_f / 2 (median within 0.01)."""
    ratio = TABLE.peak_time / SETTINGS.duration
    assert abs(np.median(ratio) - 0.5) < 0.01
    assert np.mean(np.abs(ratio - 0.5) < 0.1) > 0.95


def test_axis_headings_tie_break_and_the_static_joint_has_no_effect():
    axis = np.isin(np.arange(72) % 18, [0])  # 0, 90, 180, 270 deg
    np.testing.assert_array_equal(TABLE.sigma1[:, axis], TABLE.sigma2[:, axis])
    evaluator = sigma_fit._Evaluator(SETTINGS)
    dq1, dq2 = sigma_fit.cell_displacements(SETTINGS, [0, 90, 180, 270])
    moving = np.full((4, 5), 100)
    varied = np.tile([0, 40, 120, 200, 319], (4, 1))
    cost_1, _, _ = evaluator.costs(
        np.full(4, 1.3),
        dq1,
        dq2,
        np.where([[1], [0], [1], [0]], moving, varied),
        np.where([[1], [0], [1], [0]], varied, moving),
    )
    assert np.all(cost_1 == cost_1[:, :1])  # J is exactly constant in the static joint's sigma


def test_elbow_extension_gets_more_noise_than_flexion():
    """The paper's neuromuscular argument (section 2.4): sigma_2 larger when the elbow extends."""
    flexion = (TABLE.heading > 0.0) & (TABLE.heading < np.pi)
    extension = TABLE.heading > np.pi
    assert np.median(TABLE.sigma2[:, extension]) > 1.5 * np.median(TABLE.sigma2[:, flexion])


# ------------------------------------------------------------------------------------------- the lookup


def test_planar_on_grid_points_returns_table_values_for_any_q1():
    rng = np.random.default_rng(3)
    rows = rng.integers(0, 21, 30)
    columns = rng.choice([c for c in range(72) if c % 18], 30)  # headings off the axes
    q1 = rng.uniform(-3.0, 3.0, 30)
    start = np.column_stack([q1, TABLE.q2_start[rows]])
    goal = start + 0.5 * np.column_stack([np.cos(TABLE.heading[columns]), np.sin(TABLE.heading[columns])])
    with no_range_warnings():
        sigma = sg.planar(start, goal)
    np.testing.assert_allclose(sigma[:, 0], TABLE.sigma1[rows, columns], rtol=1e-9)
    np.testing.assert_allclose(sigma[:, 1], TABLE.sigma2[rows, columns], rtol=1e-9)
    assert sg.planar(start[0], goal[0]).shape == (2,)
    np.testing.assert_array_equal(sg.planar(start[0], goal[0]), sigma[0])


def planar_at(q2, degrees, amplitude=0.5):
    theta = np.radians(degrees)
    return sg.planar([0.0, q2], [amplitude * np.cos(theta), q2 + amplitude * np.sin(theta)])


def test_heading_interpolation_is_linear_inside_and_never_across_a_static_heading():
    row = 7
    q2 = TABLE.q2_start[row]
    s1, s2 = TABLE.sigma1[row], TABLE.sigma2[row]
    mid = planar_at(q2, 42.5)  # between columns 8 (40 deg) and 9 (45 deg)
    np.testing.assert_allclose(mid, [(s1[8] + s1[9]) / 2, (s2[8] + s2[9]) / 2], rtol=1e-9)
    # 1 deg: the elbow is static at 0 deg, so sigma_2 is held at its 5 deg value (never mixed with 355 deg);
    # the shoulder moves at 0 deg, so sigma_1 interpolates between its 0 and 5 deg values
    near = planar_at(q2, 1.0)
    assert near[1] == pytest.approx(s2[1], rel=1e-12)
    assert near[0] == pytest.approx(0.8 * s1[0] + 0.2 * s1[1], rel=1e-9)
    assert planar_at(q2, -1.0)[1] == pytest.approx(s2[71], rel=1e-12)
    assert planar_at(q2, 89.0)[0] == pytest.approx(s1[17], rel=1e-12)
    assert planar_at(q2, 91.0)[0] == pytest.approx(s1[19], rel=1e-12)
    # periodic in heading: 357.5 deg is between the 355 deg column and the 0 deg column for sigma_1
    assert planar_at(q2, 357.5)[0] == pytest.approx((s1[71] + s1[0]) / 2, rel=1e-9)


def test_q2_interpolation_between_rows():
    sigma = planar_at(1.25, 30.0)  # halfway between rows 6 (1.2) and 7 (1.3), column 6
    expected = [(TABLE.sigma1[6, 6] + TABLE.sigma1[7, 6]) / 2, (TABLE.sigma2[6, 6] + TABLE.sigma2[7, 6]) / 2]
    np.testing.assert_allclose(sigma, expected, rtol=1e-9)


def test_mirror_and_periodicity_invariances():
    rng = np.random.default_rng(11)
    start = np.column_stack([rng.uniform(-2, 2, 20), rng.uniform(0.7, 2.5, 20)])
    goal = start + rng.uniform(-0.4, 0.4, (20, 2))
    sigma = sg.planar(start, goal, out_of_range="ignore")
    mirrored = sg.planar(-start, -goal, out_of_range="ignore")  # the mirror image of the arm
    np.testing.assert_allclose(mirrored, sigma, rtol=1e-12)
    shift = np.array([0.0, 2.0 * np.pi])
    np.testing.assert_allclose(sg.planar(start + shift, goal + shift, out_of_range="ignore"), sigma, rtol=1e-9)


def test_static_joint_and_no_motion_rules():
    pure_shoulder = sg.planar([0.2, 1.5], [0.6, 1.5])
    assert pure_shoulder[0] == pure_shoulder[1] == pytest.approx(TABLE.sigma1[9, 0], rel=1e-12)
    pure_elbow = sg.planar([0.2, 1.5], [0.2, 1.1])
    assert pure_elbow[0] == pure_elbow[1] == pytest.approx(TABLE.sigma2[9, 54], rel=1e-12)
    with no_range_warnings():  # no motion at all is defined, not out of range
        none = sg.planar([0.2, 1.5], [0.2, 1.5])
    np.testing.assert_allclose(none, [TABLE.sigma1[9, 0]] * 2, rtol=1e-12)


def test_out_of_range_rules():
    with pytest.warns(SigmaRangeWarning, match="q2"):
        straight = planar_at(0.3, 30.0)
    np.testing.assert_allclose(straight, [TABLE.sigma1[0, 6], TABLE.sigma2[0, 6]], rtol=1e-12)
    with pytest.warns(SigmaRangeWarning, match="amplitude"):
        big = planar_at(1.6, 30.0, amplitude=1.5)
    np.testing.assert_allclose(big, planar_at(1.6, 30.0), rtol=1e-12)  # heading only
    with pytest.raises(ValueError, match="out of range"):
        sg.planar([0.0, 2.9], [0.3, 2.9], out_of_range="raise")
    with no_range_warnings():
        sg.planar([0.0, 2.9], [0.3, 2.9], out_of_range="ignore")
    with pytest.raises(ValueError, match="out_of_range"):
        sg.planar([0.0, 1.0], [0.3, 1.0], out_of_range="loud")
    with pytest.raises(ValueError, match="q_start"):
        sg.planar([0.0, 1.0, 2.0], [0.3, 1.0])
    with pytest.raises(ValueError, match="batch"):
        sg.planar(np.zeros((3, 2)) + 1, np.ones((2, 2)))


# ---------------------------------------------------------------------------------------------- acceptance


def random_planar_movements(count=200, seed=20240601):
    """Seeded two-link movements off the fitting grid: q2(0) in [0.7, 2.5], amplitude 0.3-0.7 rad."""
    rng = np.random.default_rng(seed)
    q2 = rng.uniform(0.7, 2.5, count)
    amplitude = rng.uniform(0.3, 0.7, count)
    heading = rng.uniform(0.0, 2.0 * np.pi, count)
    start = np.column_stack([rng.uniform(-1.0, 1.0, count), q2])
    return start, start + amplitude[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])


def path_measures(motion):
    deviation = np.array([metrics.max_deviation_ratio(hand) for hand in motion.hand])
    peak = np.array(
        [metrics.peak_time_ratio(motion.t, metrics.speed(motion.t, hand), motion.duration) for hand in motion.hand]
    )
    return deviation, peak


def test_acceptance_auto_sigma_beats_the_best_shared_sigma():
    start, goal = random_planar_movements()
    with no_range_warnings():
        auto = mr.reach(start, goal, 0.8, sigma="auto", arm=ARM2)
    deviation, peak = path_measures(auto)
    shared = []
    for value in np.arange(1, 21) * 0.025:  # one sigma for both joints and all 200 movements
        shared.append(np.median(path_measures(mr.reach(start, goal, 0.8, sigma=value, arm=ARM2))[0]))
    best_shared = min(shared)
    assert np.median(deviation) <= 0.5 * best_shared
    assert abs(np.median(peak) - 0.5) <= 0.05


# ------------------------------------------------------------------------------------------- 7-DOF mapping


def rotations(axis, angle):
    """Rotation matrices (..., 3, 3) about a fixed unit axis (3,) by angles (...)."""
    return (
        Rotation.from_rotvec(np.multiply.outer(np.asarray(angle), axis).reshape(-1, 3))
        .as_matrix()
        .reshape((*np.shape(angle), 3, 3))
    )


class SevenDofArm:
    """Test arm: shoulder z, y, x at the origin, upper arm 0.3 m along -z, elbow about y, forearm 0.25 m,
    wrist z, y, x, hand 0.08 m. ``elbow_sign=-1`` flips the elbow axis (the same arm, other convention)."""

    n_joints = 7
    hand_dim = 3
    shoulder_joints = (0, 1, 2)
    elbow_joint = 3
    joint_names = tuple(f"j{i}" for i in range(7))
    limits = np.tile([-np.inf, np.inf], (7, 1))
    local_axes = np.array([[0, 0, 1], [0, 1, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 1, 0], [1, 0, 0.0]])

    def __init__(self, elbow_sign=1.0):
        self.axes_local = self.local_axes.copy()
        self.axes_local[3] *= elbow_sign

    def chain(self, q):
        q = np.asarray(q, dtype=float)
        rotation = np.broadcast_to(np.eye(3), (*q.shape[:-1], 3, 3))
        point = np.zeros((*q.shape[:-1], 3))
        offsets = {3: [0, 0, -0.3], 4: [0, 0, -0.25]}
        origins, axes = [], []
        for i in range(7):
            point = point + rotation @ np.asarray(offsets.get(i, [0.0, 0.0, 0.0]))
            origins.append(point)
            axes.append(rotation @ self.axes_local[i])
            rotation = rotation @ rotations(self.axes_local[i], q[..., i])
        hand = point + rotation @ np.array([0, 0, -0.08])
        return np.stack(origins, axis=-2), np.stack(axes, axis=-2), hand

    def joint_frames(self, q):
        origins, axes, _ = self.chain(q)
        return origins, axes

    def fk(self, q):
        return self.chain(q)[2]

    def upper_arm_rotation(self, q):
        """Closed form: R_z(q0) R_y(q1) R_x(q2)."""
        q = np.asarray(q, dtype=float)
        return (
            rotations(self.axes_local[0], q[..., 0])
            @ rotations(self.axes_local[1], q[..., 1])
            @ rotations(self.axes_local[2], q[..., 2])
        )


ARM7 = SevenDofArm()


def test_pure_elbow_flexion_has_no_shoulder_rotation_and_shares_sigma_e():
    start = np.array([0.3, -0.4, 0.2, 1.0, 0.1, 0.0, 0.2])
    goal = start.copy()
    goal[3] = 1.5
    for mode in ("link", "direction"):
        result = sg.shoulder_elbow_motion(ARM7, start, goal, rotation=mode)
        assert result.alpha[0] == 0.0 and result.q_s[0] == 0.0 and result.shoulder_joint[0] == -1
        expected = sg.planar([0.0, 1.0], [0.0, 1.5])[1]
        np.testing.assert_array_equal(sg.spatial(ARM7, start, goal, rotation=mode), np.full(7, expected))


@pytest.mark.parametrize("joint", [0, 1, 2])
def test_rotation_about_one_shoulder_axis_gives_that_joint_sigma_s(joint):
    rng = np.random.default_rng(joint)
    start = np.concatenate([rng.uniform(-0.6, 0.6, 3), [1.2], rng.uniform(-0.5, 0.5, 3)])
    for step in (0.4, -0.4):
        goal = start.copy()
        goal[joint] += step
        goal[3] = 1.5
        result = sg.shoulder_elbow_motion(ARM7, start, goal)
        axis = ARM7.joint_frames(start)[1][joint]
        assert result.alpha[0] == pytest.approx(0.4, abs=1e-12)
        assert abs(result.omega_s[0] @ axis) == pytest.approx(1.0, abs=1e-12)
        assert result.shoulder_joint[0] == joint
        sigma = sg.spatial(ARM7, start, goal)
        planar_sigma = sg.planar([0.0, 1.2], [result.q_s[0], 1.5])
        assert sigma[joint] == planar_sigma[0]
        np.testing.assert_array_equal(np.delete(sigma, joint), planar_sigma[1])


def test_sign_rule_follows_the_elbow_axis():
    """Joint 1's axis is parallel to the elbow axis: rotating it like the planar q1 gives q_s = +-alpha."""
    start = np.array([0.0, 0.2, 0.0, 1.0, 0.0, 0.0, 0.0])
    for step, sign in ((0.45, 1.0), (-0.45, -1.0)):
        goal = start + np.array([0.0, step, 0.0, 0.4, 0.0, 0.0, 0.0])
        result = sg.shoulder_elbow_motion(ARM7, start, goal)
        assert result.q_s[0] == pytest.approx(sign * 0.45, abs=1e-12)
        np.testing.assert_allclose(
            [result.sigma_s[0], result.sigma_e[0]], sg.planar([0.0, 1.0], [step, 1.4]), rtol=1e-9
        )
    # flexion with the elbow (same sense) and against it pick different table headings: 41.6 vs 138.4 deg
    along = sg.spatial(ARM7, start, start + [0, 0.45, 0, 0.4, 0, 0, 0])
    against = sg.spatial(ARM7, start, start + [0, -0.45, 0, 0.4, 0, 0, 0])
    assert not np.allclose(along, against)


def test_link_rotation_matches_the_closed_form_and_direction_ignores_humeral_rotation():
    rng = np.random.default_rng(5)
    start = np.column_stack([rng.uniform(-1, 1, (10, 3)), rng.uniform(0.7, 2.0, 10), rng.uniform(-1, 1, (10, 3))])
    goal = start + rng.uniform(-0.5, 0.5, (10, 7))
    result = sg.shoulder_elbow_motion(ARM7, start, goal, out_of_range="ignore")
    relative = ARM7.upper_arm_rotation(goal) @ np.swapaxes(ARM7.upper_arm_rotation(start), -1, -2)
    rotvec = Rotation.from_matrix(relative).as_rotvec()
    np.testing.assert_allclose(result.alpha, np.linalg.norm(rotvec, axis=1), atol=1e-12)
    np.testing.assert_allclose(result.omega_s * result.alpha[:, None], rotvec, atol=1e-12)
    humeral = np.zeros(7), np.array([0.5, 0, 0, 0, 0, 0, 0.0])  # joint 0 turns the arm about its long axis
    humeral_start = humeral[0] + [0, 0, 0, 1.2, 0, 0, 0]
    humeral_goal = humeral[1] + [0, 0, 0, 1.2, 0, 0, 0]
    link = sg.shoulder_elbow_motion(ARM7, humeral_start, humeral_goal, rotation="link")
    direction = sg.shoulder_elbow_motion(ARM7, humeral_start, humeral_goal, rotation="direction")
    assert link.alpha[0] == pytest.approx(0.5) and link.shoulder_joint[0] == 0
    assert direction.alpha[0] == pytest.approx(0.0, abs=1e-12) and direction.shoulder_joint[0] == -1


def test_mapping_does_not_depend_on_the_elbow_sign_convention():
    rng = np.random.default_rng(9)
    start = np.column_stack([rng.uniform(-1, 1, (8, 3)), rng.uniform(0.8, 2.0, 8), rng.uniform(-1, 1, (8, 3))])
    goal = start + rng.uniform(-0.4, 0.4, (8, 7))
    flipped = SevenDofArm(elbow_sign=-1.0)
    mirror = np.array([1, 1, 1, -1, 1, 1, 1.0])  # the same postures in the flipped convention
    np.testing.assert_allclose(flipped.fk(start * mirror), ARM7.fk(start), atol=1e-12)
    for mode in ("link", "direction"):
        np.testing.assert_allclose(
            sg.spatial(flipped, start * mirror, goal * mirror, rotation=mode, out_of_range="ignore"),
            sg.spatial(ARM7, start, goal, rotation=mode, out_of_range="ignore"),
            rtol=1e-9,
        )


def test_for_arm_dispatch_and_reach_auto():
    start, goal = random_planar_movements(count=5, seed=1)
    np.testing.assert_array_equal(sg.for_arm(ARM2, start, goal), sg.planar(start, goal))
    assert sg.for_arm(ARM2, start[0], goal[0]).shape == (1, 2)
    motion = mr.reach(start, goal, 0.8, sigma="auto", arm=ARM2)
    np.testing.assert_array_equal(motion.sigma, sg.planar(start, goal))
    q0 = np.array([0.1, 0.3, -0.2, 1.0, 0.0, 0.1, 0.0])
    q1 = np.array([0.3, 0.6, -0.1, 1.4, 0.2, 0.0, 0.1])
    spatial = mr.reach(q0, q1, 0.8, sigma="auto", arm=ARM7)
    np.testing.assert_array_equal(spatial.sigma, sg.spatial(ARM7, q0, q1))
    assert spatial.hand is not None and spatial.hand.shape[-1] == 3
    with pytest.raises(ValueError, match="sigma='auto'"):
        sg.for_arm(mr.PlanarArm([0.3, 0.3, 0.2]), np.zeros((1, 3)), np.ones((1, 3)))
    with pytest.raises(TypeError, match="joint_frames"):
        sg.spatial(mr.PlanarArm([0.3, 0.3]), np.zeros(2), np.ones(2))


def test_fig3_polar_plot():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    from mvreach.plotting.sigma import plot_sigma_table

    figure = plot_sigma_table(TABLE, q2_start=[0.6, 1.98, 2.6], columns=2)
    polar = [axes for axes in figure.axes if axes.name == "polar"]
    assert len(polar) == 3
    assert [axes.get_title() for axes in polar][1] == r"$q_2(0) = 2.00$ rad"  # nearest row
    colors = [matplotlib.colors.to_hex(line.get_color()) for line in polar[0].get_lines()]
    assert colors == ["#999999", "#000000"]  # gray sigma_2, black sigma_1
    np.testing.assert_allclose(polar[0].get_lines()[1].get_ydata()[:-1], TABLE.sigma1[0])
    with pytest.raises(ValueError, match="q2_start"):
        plot_sigma_table(TABLE, q2_start=[])
    matplotlib.pyplot.close("all")


def test_shipped_weights_are_the_rounded_calibration():
    """w1, w2 are 1 / the medians of J_traj and J_vel over the coarse search, rounded to two digits."""
    w1, w2 = sigma_fit.calibrate_weights(SETTINGS)
    assert 1.0 / SETTINGS.weight_traj == pytest.approx(float(f"{1.0 / w1:.1e}"), rel=1e-12)
    assert 1.0 / SETTINGS.weight_vel == pytest.approx(float(f"{1.0 / w2:.1e}"), rel=1e-12)


def test_use_table_switches_the_default_and_restores_it(tmp_path):
    start, goal = [0.0, 1.5], [0.3, 1.8]
    shipped = sg.planar(start, goal)
    halved = sg.SigmaTable(
        TABLE.q2_start, TABLE.heading, TABLE.sigma1 * 0.5, TABLE.sigma2 * 0.5, TABLE.path_area, TABLE.peak_time
    )
    halved.save(tmp_path / "half.json")
    try:
        assert sg.use_table(tmp_path / "half.json") is sg.active_table()
        np.testing.assert_allclose(sg.planar(start, goal), 0.5 * shipped, rtol=1e-12)
        motion = mr.reach(start, goal, 0.8, sigma="auto", arm=ARM2)
        np.testing.assert_allclose(motion.sigma, 0.5 * shipped, rtol=1e-12)
    finally:
        assert sg.use_table(None) is TABLE
    np.testing.assert_array_equal(sg.planar(start, goal), shipped)
    with pytest.raises(ValueError, match="sigma1"):
        sg.SigmaTable(TABLE.q2_start, TABLE.heading, -TABLE.sigma1, TABLE.sigma2, TABLE.path_area, TABLE.peak_time)
    assert not TABLE.sigma1.flags.writeable


class _NoFrames:
    """Declares three shoulder joints and an elbow, but gives no joint frames."""

    n_joints = 7
    shoulder_joints = (0, 1, 2)
    elbow_joint = 3


AUTO_SIGMA_ARMS = {
    "planar-2": (lambda: mr.PlanarArm([0.3, 0.3]), "planar"),
    "planar-3": (lambda: mr.PlanarArm([0.3, 0.3, 0.2]), None),
    "human": (lambda: mr.HumanArm(), "spatial"),
    "seven-dof-test-arm": (lambda: ARM7, "spatial"),
    "panda": (lambda: mr.load_arm("panda"), "spatial"),
    "ur5": (lambda: mr.load_arm("ur5"), None),
    "human_urdf": (lambda: mr.load_arm("human_urdf"), "spatial"),
    "no-frames": (_NoFrames, None),
    "no-layout": (lambda: mr.UrdfArm(mr.load_arm("panda").urdf, tip="panda_hand_tcp"), None),
}


@pytest.mark.parametrize("kind", list(AUTO_SIGMA_ARMS))
def test_auto_sigma_mapping_is_the_one_check_for_arm_follows(kind: str) -> None:
    """auto_sigma_mapping says which arms sigma='auto' serves; for_arm uses that mapping and refuses the others,
    so the command line's default (auto where auto_sigma_mapping says so) never meets a refusal."""
    make, expected = AUTO_SIGMA_ARMS[kind]
    arm = make()
    assert sg.auto_sigma_mapping(arm) == expected
    start = np.zeros(arm.n_joints) + 0.5
    goal = start + 0.25
    if expected is None:
        with pytest.raises(ValueError, match=r"^arm must be a two-link planar arm"):
            sg.for_arm(arm, start, goal)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SigmaRangeWarning)
        sigma = sg.for_arm(arm, start, goal)
        reference = sg.planar(start, goal) if expected == "planar" else sg.spatial(arm, start, goal)
        checked = checked_for_arm(arm, start[None], goal[None])  # reach's path: postures checked by rule 1
    np.testing.assert_array_equal(sigma, np.atleast_2d(reference))
    np.testing.assert_array_equal(checked, sigma)


class _OtherShoulder(SevenDofArm):
    """ARM7 with the first wrist joint declared as its third shoulder joint: the same frames, another layout."""

    shoulder_joints = (0, 1, 4)


def test_the_checked_mapping_reads_each_arms_own_layout():
    """checked_for_arm keeps the last arm's layout; the next arm asked, of another layout, gets its own sigma (the
    shoulder's sigma on another joint), the HumanArm's unchecked joint frames give its checked ones' sigma, and
    refusals stay for_arm's."""
    rng = np.random.default_rng(3)
    human, other_arm = mr.HumanArm(), _OtherShoulder()
    moved = 0
    for k in range(12):
        arm = (ARM7, other_arm, human)[k % 3]
        start = rng.uniform(-0.4, 0.4, (2, 7)) + np.array([0.0, 0.5, 0.0, 1.0, 0.0, 0.0, 0.0])
        goal = start + rng.uniform(-0.5, 0.5, (2, 7))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SigmaRangeWarning)
            np.testing.assert_array_equal(checked_for_arm(arm, start, goal), sg.for_arm(arm, start, goal))
            if arm is other_arm:
                moved += int((sg.for_arm(arm, start, goal) != sg.for_arm(ARM7, start, goal)).any())
    assert moved  # the layouts do give other sigma
    human_points, human_axes = human.joint_frames(start)
    unchecked = human.joint_frames_unchecked(np.ascontiguousarray(start))
    np.testing.assert_array_equal(unchecked[0], human_points)
    np.testing.assert_array_equal(unchecked[1], human_axes)
    with pytest.raises(ValueError, match=r"^arm must be a two-link planar arm"):
        checked_for_arm(mr.PlanarArm([0.3, 0.3, 0.2]), np.zeros((1, 3)), np.ones((1, 3)))


def test_auto_sigma_mapping_of_no_arm_is_none() -> None:
    assert sg.auto_sigma_mapping(None) is None
    assert sg.auto_sigma_mapping(object()) is None
