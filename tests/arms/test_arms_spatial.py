"""Spatial arms: HumanArm kinematics and conventions, UrdfArm (Pinocchio), the example-robot-data loaders."""

from __future__ import annotations

import numpy as np
import pytest
from references.arms import all_arms, random_postures
from scipy.spatial.transform import Rotation

from mvreach.arms.base import Arm
from mvreach.arms.human import HUMAN_JOINT_NAMES, WINTER_LENGTH_RATIOS, HumanArm
from mvreach.arms.planar import PlanarArm
from mvreach.arms.robots import load_arm, load_human_right_arm, load_panda, load_ur5, robot_data_path
from mvreach.arms.urdf import UrdfArm

# Central differences: truncation h^2/6 |f'''| ~ 1e-13 and rounding ~ eps |f| / h ~ 2e-10 for h = 1e-6
# and arms of about a metre, so 1e-8 leaves a margin of 50.
STEP = 1e-6
FD_TOLERANCE = 1e-8


@pytest.fixture(scope="module")
def arms() -> dict[str, Arm]:
    return all_arms()


def link(name: str) -> str:
    return f'<link name="{name}"/>'


def joint(
    name: str,
    parent: str,
    child: str,
    xyz: tuple[float, ...],
    axis: tuple[float, ...] | None,
    limits: tuple[float, float] = (-3.0, 3.0),
    kind: str = "revolute",
) -> str:
    origin = f'<origin xyz="{" ".join(map(repr, xyz))}" rpy="0 0 0"/>'
    ends = f'<parent link="{parent}"/><child link="{child}"/>'
    if axis is None:
        return f'<joint name="{name}" type="fixed">{ends}{origin}</joint>'
    return (
        f'<joint name="{name}" type="{kind}">{ends}{origin}'
        f'<axis xyz="{" ".join(map(repr, axis))}"/>'
        f'<limit lower="{limits[0]!r}" upper="{limits[1]!r}" effort="1" velocity="1"/></joint>'
    )


def planar_urdf(
    lengths: tuple[float, float], elbow: str = "revolute", elbow_axis: tuple[float, ...] = (0, 0, 1)
) -> str:
    return (
        "<robot name='planar'>"
        + "".join(map(link, ["base", "l1", "l2", "hand"]))
        + "".join(
            [
                joint("shoulder", "base", "l1", (0.0, 0.0, 0.0), (0, 0, 1)),
                joint("elbow", "l1", "l2", (lengths[0], 0.0, 0.0), elbow_axis, kind=elbow),
                joint("hand_fixed", "l2", "hand", (lengths[1], 0.0, 0.0), None),
            ]
        )
        + "</robot>"
    )


def human_urdf(arm: HumanArm) -> str:
    """The HumanArm of the module docstring's table written out as a URDF (an independent construction)."""
    x, y, z = (1, 0, 0), (0, 1, 0), (0, 0, 1)
    axes = [z, x, y, x, y, z, x]
    if arm.side == "left":  # mirror image in x = 0: rotations about y and z change sense
        axes = [(0, 0, -1), x, (0, -1, 0), x, (0, -1, 0), (0, 0, -1), x]
    offsets = [0.0, 0.0, 0.0, arm.upper_arm, 0.0, arm.forearm, 0.0]
    names = ["trunk"] + [f"s{i}" for i in range(1, 8)]
    body = "".join(map(link, names + ["fingertip"]))
    for i in range(7):
        lower, upper = (float(value) for value in arm.limits[i])
        body += joint(f"q{i + 1}", names[i], names[i + 1], (0.0, offsets[i], 0.0), axes[i], (lower, upper))
    body += joint("tip", names[7], "fingertip", (0.0, arm.hand_length, 0.0), None)
    return f"<robot name='human'>{body}</robot>"


# --- agreement with independent constructions -------------------------------------------------------


def test_planar_arm_and_its_urdf_agree() -> None:
    lengths = (0.30, 0.33)
    planar, urdf = PlanarArm(list(lengths)), UrdfArm(planar_urdf(lengths), tip="hand")
    q = np.random.default_rng(0).uniform(-3.0, 3.0, size=(50, 2))
    np.testing.assert_allclose(urdf.fk(q)[:, :2], planar.fk(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(urdf.fk(q)[:, 2], 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(urdf.jacobian(q)[:, :2], planar.jacobian(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(urdf.jacobian(q)[:, 2], 0.0, rtol=0, atol=1e-12)
    assert urdf.joint_names == ("shoulder", "elbow")
    np.testing.assert_array_equal(urdf.limits, [[-3.0, 3.0], [-3.0, 3.0]])


@pytest.mark.parametrize("side", ["right", "left"])
def test_human_arm_matches_the_same_arm_written_as_urdf(side: str) -> None:
    arm = HumanArm(0.31, 0.26, 0.19, side=side)
    reference = UrdfArm(human_urdf(arm), tip="fingertip")
    q = random_postures(arm, 100, seed=1)
    np.testing.assert_allclose(arm.fk(q), reference.fk(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(arm.fk_pose(q), reference.fk_pose(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(arm.jacobian(q), reference.jacobian(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(arm.pose_jacobian(q), reference.pose_jacobian(q), rtol=0, atol=1e-12)
    # the angular columns of a revolute chain are its world joint axes
    np.testing.assert_allclose(
        arm.joint_axes(q), np.swapaxes(reference.pose_jacobian(q)[:, 3:], 1, 2), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(arm.limits, reference.limits, rtol=0, atol=1e-12)
    for mine, theirs in zip(arm.joint_frames(q), reference.joint_frames(q), strict=True):
        np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-12)


def test_left_arm_is_the_mirror_image_of_the_right() -> None:
    right, left = HumanArm(), HumanArm(side="left")
    q = random_postures(right, 50, seed=2)
    np.testing.assert_allclose(left.fk(q), right.fk(q) * [-1.0, 1.0, 1.0], rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["planar", "human", "human_left", "panda", "ur5", "human_urdf"])
def test_jacobian_matches_central_differences(arms: dict[str, Arm], name: str) -> None:
    arm = arms[name]
    for q in random_postures(arm, 5, seed=3):
        shifts = STEP * np.eye(arm.n_joints)
        numeric = (arm.fk(q + shifts) - arm.fk(q - shifts)).T / (2 * STEP)
        np.testing.assert_allclose(arm.jacobian(q), numeric, rtol=0, atol=FD_TOLERANCE)


@pytest.mark.parametrize("name", ["human", "human_left", "panda", "ur5", "human_urdf"])
def test_angular_jacobian_matches_central_differences(arms: dict[str, Arm], name: str) -> None:
    arm = arms[name]
    for q in random_postures(arm, 3, seed=4):
        jacobian = arm.pose_jacobian(q)  # type: ignore[attr-defined]
        np.testing.assert_allclose(jacobian[:3], arm.jacobian(q), rtol=0, atol=1e-14)
        for i in range(arm.n_joints):
            shift = STEP * np.eye(arm.n_joints)[i]
            plus, minus = arm.fk_pose(q + shift), arm.fk_pose(q - shift)  # type: ignore[attr-defined]
            omega = Rotation.from_matrix(plus[:3, :3] @ minus[:3, :3].T).as_rotvec() / (2 * STEP)
            np.testing.assert_allclose(jacobian[3:, i], omega, rtol=0, atol=FD_TOLERANCE)


# --- the documented convention of HumanArm ------------------------------------------------------------


def angles(**degrees: float) -> np.ndarray:
    q = np.zeros(7)
    for key, value in degrees.items():
        q[HUMAN_JOINT_NAMES.index(key)] = np.radians(value)
    return q


@pytest.mark.parametrize("side, lateral", [("right", 1.0), ("left", -1.0)])
def test_human_angle_signs_follow_the_dataset_convention(side: str, lateral: float) -> None:
    arm = HumanArm(0.3, 0.25, 0.2, side=side)
    np.testing.assert_allclose(arm.fk(np.zeros(7)), [0.0, 0.75, 0.0], atol=1e-15)
    # horizontal adduction 90: the straight arm points to the midline
    np.testing.assert_allclose(arm.fk(angles(shoulder_horizontal_adduction=90)), [-lateral * 0.75, 0, 0], atol=1e-15)
    # flexion 90: the arm points up; extension to -90 hangs it down
    np.testing.assert_allclose(arm.fk(angles(shoulder_flexion=90)), [0, 0, 0.75], atol=1e-15)
    np.testing.assert_allclose(arm.fk(angles(shoulder_flexion=-90)), [0, 0, -0.75], atol=1e-15)
    # elbow flexion 90 (elbow axis lateral): forearm and hand point up from the elbow
    np.testing.assert_allclose(arm.fk(angles(elbow_flexion=90)), [0, 0.3, 0.45], atol=1e-15)
    # external rotation 90 with the elbow flexed: the forearm turns outward
    np.testing.assert_allclose(
        arm.fk(angles(shoulder_external_rotation=90, elbow_flexion=90)), [lateral * 0.45, 0.3, 0], atol=1e-15
    )
    # wrist flexion 90 (thumb up, palm toward the midline): hand turns toward the midline
    np.testing.assert_allclose(arm.fk(angles(wrist_flexion=90)), [-lateral * 0.2, 0.55, 0], atol=1e-15)
    # radial deviation 90 (toward the thumb, which points up): hand points up
    np.testing.assert_allclose(arm.fk(angles(wrist_radial_deviation=90)), [0, 0.55, 0.2], atol=1e-15)
    # supination 90 then wrist flexion 90: the palm faces up, so flexion bends the hand up
    np.testing.assert_allclose(arm.fk(angles(forearm_supination=90, wrist_flexion=90)), [0, 0.55, 0.2], atol=1e-15)


def test_human_joint_axes_and_segment_points() -> None:
    arm = HumanArm()
    q = random_postures(arm, 20, seed=5)
    axes, points = arm.joint_axes(q), arm.segment_points(q)
    assert axes.shape == (20, 7, 3) and points.shape == (20, 4, 3)
    np.testing.assert_allclose(np.linalg.norm(axes, axis=-1), 1.0, atol=1e-14)
    np.testing.assert_allclose(points[:, 0], 0.0, atol=1e-15)
    lengths = np.linalg.norm(np.diff(points, axis=1), axis=-1)
    np.testing.assert_allclose(lengths, np.tile([arm.upper_arm, arm.forearm, arm.hand_length], (20, 1)), atol=1e-14)
    np.testing.assert_allclose(points[:, 3], arm.fk(q), atol=1e-15)
    np.testing.assert_allclose(arm.upper_arm_direction(q), points[:, 1] / arm.upper_arm, atol=1e-15)
    # the elbow axis is perpendicular to the upper arm; the humeral-rotation axis lies along it
    np.testing.assert_allclose(np.einsum("bi,bi->b", axes[:, 3], arm.upper_arm_direction(q)), 0.0, atol=1e-14)
    np.testing.assert_allclose(axes[:, 2], arm.upper_arm_direction(q), atol=1e-14)
    np.testing.assert_allclose(axes[:, 0], np.tile([0.0, 0.0, 1.0], (20, 1)), atol=1e-15)  # q1 about vertical


@pytest.mark.parametrize("side", ["right", "left"])
def test_compiled_hand_points_equal_the_vectorized_chain(side: str) -> None:
    """fk (compiled, posture by posture) against the translation of fk_pose (numpy, all postures at once)."""
    arm = HumanArm(0.29, 0.27, 0.18, side=side)
    q = random_postures(arm, 2_000, seed=11)
    np.testing.assert_allclose(arm.fk(q), arm.fk_pose(q)[:, :3, 3], rtol=0, atol=2e-15)
    assert arm.fk(np.zeros((0, 7))).shape == (0, 3)
    np.testing.assert_allclose(arm.fk_unchecked(q[:2]), arm.fk_pose(q[:2])[:, :3, 3], rtol=0, atol=2e-15)
    np.testing.assert_array_equal(arm.fk_unchecked(q), arm.fk(q))  # the checked call is the unchecked one


def test_human_batches_equal_single_postures() -> None:
    arm = HumanArm()
    q = random_postures(arm, 6, seed=6).reshape(2, 3, 7)
    assert arm.fk(q).shape == (2, 3, 3) and arm.jacobian(q).shape == (2, 3, 3, 7)
    assert arm.fk_pose(q).shape == (2, 3, 4, 4)
    for b in range(2):
        for k in range(3):
            np.testing.assert_allclose(arm.fk(q)[b, k], arm.fk(q[b, k]), atol=1e-15)
            np.testing.assert_allclose(arm.jacobian(q)[b, k], arm.jacobian(q[b, k]), atol=1e-15)


def test_human_arm_parameters() -> None:
    arm = HumanArm.from_height(1.60, side="left")
    np.testing.assert_allclose([arm.upper_arm, arm.forearm, arm.hand_length], np.array(WINTER_LENGTH_RATIOS) * 1.60)
    assert arm.reach == pytest.approx(0.44 * 1.60)
    assert (arm.shoulder_joints, arm.elbow_joint, arm.n_joints, arm.hand_dim) == ((0, 1, 2), 3, 7, 3)
    assert isinstance(arm, Arm)
    np.testing.assert_allclose(np.degrees(arm.limits[3]), [-10.0, 150.0])
    with pytest.raises(ValueError, match="upper_arm"):
        HumanArm(upper_arm=-0.3)
    with pytest.raises(TypeError, match="hand_length"):
        HumanArm(hand_length="long")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="side"):
        HumanArm(side="middle")
    with pytest.raises(ValueError, match="limits"):
        HumanArm(limits=np.zeros((6, 2)))
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 7\)"):
        HumanArm().fk(np.zeros(6))


# --- UrdfArm: chains, locking, frames, errors ---------------------------------------------------------


def test_joints_off_the_chain_are_locked(arms: dict[str, Arm]) -> None:
    assert arms["panda"].joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))  # no finger joints
    # a second branch (a gripper slide) off the chain does not count and does not move the tip
    slide = joint("slide", "l1", "finger", (0.1, 0.0, 0.0), (0, 1, 0), kind="prismatic")
    text = planar_urdf((0.3, 0.3)).replace("</robot>", link("finger") + slide + "</robot>")
    arm, plain = UrdfArm(text, tip="hand"), PlanarArm([0.3, 0.3])
    assert arm.joint_names == ("shoulder", "elbow")
    q = random_postures(plain, 5, seed=7)
    np.testing.assert_allclose(arm.fk(q)[:, :2], plain.fk(q), atol=1e-12)
    assert UrdfArm(text, tip="finger").joint_names == ("shoulder", "slide")


def test_base_frame_and_tip_offset(arms: dict[str, Arm]) -> None:
    path = robot_data_path("panda_description/urdf/panda.urdf")
    sub = UrdfArm(path, tip="panda_hand_tcp", base="panda_link2")
    assert sub.joint_names == tuple(f"panda_joint{i}" for i in range(3, 8))
    base_pose = UrdfArm(path, tip="panda_link2").fk_pose(np.zeros(2))
    q = random_postures(sub, 5, seed=8)
    world = arms["panda"].fk(np.concatenate([np.zeros((5, 2)), q], axis=1))
    np.testing.assert_allclose(sub.fk(q), (world - base_pose[:3, 3]) @ base_pose[:3, :3], atol=1e-12)
    offset = np.array([0.01, -0.02, 0.1])
    shifted = UrdfArm(path, tip="panda_hand_tcp", tip_offset=offset)
    q7 = random_postures(shifted, 5, seed=9)
    pose = arms["panda"].fk_pose(q7)  # type: ignore[attr-defined]
    np.testing.assert_allclose(shifted.fk(q7), pose[:, :3, 3] + pose[:, :3, :3] @ offset, atol=1e-12)


def test_joint_frames_of_urdf_arms(arms: dict[str, Arm]) -> None:
    panda = arms["panda"]
    q = random_postures(panda, 4, seed=10)
    origins, axes = panda.joint_frames(q)  # type: ignore[attr-defined]
    assert origins.shape == axes.shape == (4, 7, 3)
    np.testing.assert_allclose(np.linalg.norm(axes, axis=-1), 1.0, atol=1e-12)
    # revolute columns of the position Jacobian: axis x (hand - point on the axis)
    hand = panda.fk(q)
    np.testing.assert_allclose(
        np.swapaxes(np.cross(axes, hand[:, None] - origins), 1, 2), panda.jacobian(q), atol=1e-12
    )
    # a prismatic joint's axis is its direction of travel, in the base frame
    arm = UrdfArm(planar_urdf((0.3, 0.3), elbow="prismatic", elbow_axis=(1, 0, 0)), tip="hand")
    np.testing.assert_allclose(arm.joint_frames([np.pi / 2, 0.1])[1], [[0, 0, 1], [0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(arm.fk([np.pi / 2, 0.1]), [0, 0.7, 0], atol=1e-15)


def test_shoulder_and_elbow_declarations() -> None:
    assert (load_panda().shoulder_joints, load_panda().elbow_joint) == ((0, 1, 2), 3)
    assert (load_human_right_arm().shoulder_joints, load_human_right_arm().elbow_joint) == ((0, 1, 2), 3)
    assert (load_ur5().shoulder_joints, load_ur5().elbow_joint) == ((), None)
    named = UrdfArm(planar_urdf((0.3, 0.3)), tip="hand", shoulder_joints=("shoulder",), elbow_joint="elbow")
    assert (named.shoulder_joints, named.elbow_joint) == ((0,), 1)
    with pytest.raises(ValueError, match="shoulder_joints: 'wrist' is not a joint of the chain"):
        UrdfArm(planar_urdf((0.3, 0.3)), tip="hand", shoulder_joints=("wrist",))
    with pytest.raises(ValueError, match=r"elbow_joint must hold joint names or indices in \[0, 2\)"):
        UrdfArm(planar_urdf((0.3, 0.3)), tip="hand", elbow_joint=2)
    with pytest.raises(ValueError, match="must be distinct"):
        UrdfArm(planar_urdf((0.3, 0.3)), tip="hand", shoulder_joints=(0,), elbow_joint=0)


def test_loaders() -> None:
    expected = {"human": 7, "panda": 7, "ur5": 6, "human_urdf": 7}
    for name, n in expected.items():
        arm = load_arm(name)
        assert isinstance(arm, Arm) and arm.n_joints == n and arm.limits.shape == (n, 2)
        assert np.all(arm.limits[:, 0] < arm.limits[:, 1])
    assert isinstance(load_arm("human"), HumanArm)
    assert load_ur5().joint_names[0] == "shoulder_pan_joint"
    assert load_human_right_arm().joint_names == (
        "right_shoulder_Z",
        "right_shoulder_X",
        "right_shoulder_Y",
        "right_elbow_Z",
        "right_elbow_Y",
        "right_wrist_Z",
        "right_wrist_X",
    )
    # zero posture of the human model: the arm hangs straight down (-y) from the shoulder
    hand = load_human_right_arm().fk(np.zeros(7))
    np.testing.assert_allclose(hand, [0.008, -0.075 - 0.276 - 0.287 - 0.168, 0.21], atol=1e-12)
    with pytest.raises(ValueError, match="name"):
        load_arm("kuka")
    with pytest.raises(FileNotFoundError, match="example-robot-data"):
        robot_data_path("no_description/robot.urdf")


def test_malformed_urdf_is_a_clear_error(tmp_path) -> None:
    with pytest.raises(ValueError, match="urdf is not well-formed XML"):
        UrdfArm("<robot name='x'><link name='a'/>", tip="a")
    with pytest.raises(ValueError, match="<robot> root"):
        UrdfArm("<model/>", tip="a")
    limit = '<limit lower="-3.0" upper="3.0" effort="1" velocity="1"/>'
    no_limits = planar_urdf((0.3, 0.3)).replace(limit, "")
    with pytest.raises(ValueError, match="not a valid URDF model.*does not specify limits"):
        UrdfArm(no_limits, tip="hand")
    broken = tmp_path / "broken.urdf"
    broken.write_text(planar_urdf((0.3, 0.3)).replace('child link="l2"', 'child link="missing"'))
    with pytest.raises(ValueError, match="not a valid URDF model.*missing"):
        UrdfArm(broken, tip="hand")
    with pytest.raises(ValueError, match="no file at"):
        UrdfArm(tmp_path / "absent.urdf", tip="hand")
    with pytest.raises(TypeError, match="urdf must be"):
        UrdfArm(42, tip="hand")  # type: ignore[arg-type]


def test_unknown_frames_and_bad_chains() -> None:
    text = planar_urdf((0.3, 0.3))
    with pytest.raises(ValueError, match="tip 'gripper' is not a frame"):
        UrdfArm(text, tip="gripper")
    with pytest.raises(TypeError, match="tip must be a frame name"):
        UrdfArm(text, tip=3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="base 'nowhere' is not a frame"):
        UrdfArm(text, tip="hand", base="nowhere")
    with pytest.raises(ValueError, match="base 'l2' is not on the path"):
        UrdfArm(text, tip="l1", base="l2")
    with pytest.raises(ValueError, match="no joint between"):
        UrdfArm(text, tip="base")
    for kind in ["continuous", "floating", "planar"]:
        other = planar_urdf((0.3, 0.3), elbow=kind)
        with pytest.raises(ValueError, match="joint 'elbow' .* only 1-DOF revolute and prismatic"):
            UrdfArm(other, tip="hand")
        assert UrdfArm(other, tip="l1").n_joints == 1  # off the chain, the same joint is locked


def test_wrong_joint_count_is_a_clear_error(arms: dict[str, Arm]) -> None:
    for name in ["panda", "ur5"]:
        arm = arms[name]
        for method in (arm.fk, arm.jacobian):
            with pytest.raises(ValueError, match=rf"q must have shape \(\.\.\., {arm.n_joints}\)"):
                method(np.zeros(arm.n_joints + 1))
        with pytest.raises(TypeError, match="q must be an array of numbers"):
            arm.fk("zero")
        with pytest.raises(ValueError, match="q must be finite"):
            arm.fk(np.full(arm.n_joints, np.nan))


def test_human_fk_of_many_postures_is_shared_over_threads_with_the_same_bits():
    """Above the threshold HumanArm.fk runs on mvreach's threads: the same hand points as posture by posture."""
    import mvreach.arms.human

    arm = HumanArm()
    q = np.random.default_rng(4).uniform(-1.0, 1.0, (3, 9_000, 7))  # 27,000 postures
    assert q[..., 0].size > mvreach.arms.human._PARALLEL_POSTURES
    together = arm.fk(q)
    one_by_one = np.array([[arm.fk(posture) for posture in motion] for motion in q[:, ::97]])
    np.testing.assert_array_equal(together[:, ::97], one_by_one)
    np.testing.assert_array_equal(together, np.concatenate([arm.fk(part) for part in np.split(q, 3)]))
