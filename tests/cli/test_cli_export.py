"""The mvreach CLI and the export formats."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from click.testing import CliRunner

import mvreach as mr
from mvreach.cli import main
from mvreach.export import to_joint_trajectory, write_motion

PLAN = ["plan", "--start", "0,1.5", "--goal", "0.4,1.0", "--duration", "0.8", "--lengths", "0.35,0.35"]


def test_help_texts_read_well():
    runner = CliRunner()
    result = runner.invoke(main, ["--help"])
    assert result.exit_code == 0 and "plan" in result.output
    result = runner.invoke(main, ["plan", "--help"])
    assert result.exit_code == 0
    for option in ("--start", "--goal", "--duration", "--sigma", "--weights", "--lengths", "--plot"):
        assert option in result.output


def test_plan_csv_matches_reach(tmp_path):
    out = tmp_path / "m.csv"
    result = CliRunner().invoke(main, PLAN + ["-o", str(out)])
    assert result.exit_code == 0, result.output
    with out.open() as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    joints = ["q_joint1", "q_joint2", "qd_joint1", "qd_joint2", "qdd_joint1", "qdd_joint2"]
    assert header == ["t", *joints, "hand_x", "hand_y"]
    table = np.array(rows[1:], dtype=float)
    motion = mr.reach([0, 1.5], [0.4, 1.0], 0.8, sigma="auto", arm=mr.PlanarArm([0.35, 0.35]))  # the default
    np.testing.assert_allclose(table[:, 0], motion.t)
    np.testing.assert_allclose(table[:, 1:3], motion.q, rtol=1e-15)
    np.testing.assert_allclose(table[:, 7:], motion.hand, rtol=1e-15)
    np.testing.assert_allclose(table[-1, 1:3], [0.4, 1.0], atol=1e-9)


def test_plan_json_npz_and_png(tmp_path):
    runner = CliRunner()
    result = runner.invoke(main, PLAN + ["--sigma", "0.2,0.3", "--rate", "200"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["sigma"] == [0.2, 0.3] and len(data["hand"]) == len(data["t"])
    npz_path, png_path = tmp_path / "m.npz", tmp_path / "m.png"
    result = runner.invoke(main, PLAN + ["-o", str(npz_path), "--plot", str(png_path)])
    assert result.exit_code == 0, result.output
    with np.load(npz_path) as archive:
        assert archive["q"].shape == (1101, 2) and archive["hand"].shape == (1101, 2)
        assert float(archive["time_scale"]) == 1.0  # no limits: not stretched
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "arguments,message",
    [
        (["--duration", "-1"], "duration"),
        (["--sigma", "0"], "sigma"),
        (["--rate", "0"], "rate"),
        (["--goal", "1,2,3"], "goal"),
        (["--start", "a,b"], "--start"),
        (["--weights", "1,1"], "weights"),
    ],
)
def test_plan_errors_are_one_line(arguments, message):
    base = {"--start": "0,1.5", "--goal": "0.4,1.0"}
    flat = ["plan"]
    overridden = dict(zip(arguments[::2], arguments[1::2], strict=True))
    for key, value in {**base, **overridden}.items():
        flat += [key, value]
    result = CliRunner().invoke(main, flat)
    assert result.exit_code != 0
    assert message in result.output and "Traceback" not in result.output


def test_plan_writes_a_ros_shaped_trajectory(tmp_path):
    out = tmp_path / "m.json"
    result = CliRunner().invoke(main, PLAN + ["-o", str(out), "--format", "trajectory", "--rate", "100"])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert list(data) == ["header", "joint_names", "points"]  # trajectory_msgs/msg/JointTrajectory's fields
    assert data["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert data["joint_names"] == ["joint1", "joint2"] and len(data["points"]) == 111
    assert data["points"][-1]["time_from_start"] == {"sec": 1, "nanosec": 100000000}
    assert data["points"][-1]["effort"] == []  # no torques computed: the message's empty effort


def test_joint_trajectory_shape_and_batch_refusal(tmp_path):
    motion = mr.reach([0.0], [1.0], 0.5, sigma=0.2, rate=100)
    trajectory = to_joint_trajectory(motion)
    assert trajectory["joint_names"] == ["joint1"]
    last = trajectory["points"][-1]
    assert list(last) == ["positions", "velocities", "accelerations", "effort", "time_from_start"]
    assert last["time_from_start"] == {"sec": 0, "nanosec": 800000000}
    torques = to_joint_trajectory(motion, np.full(motion.q.shape, 2.5))["points"]
    assert all(point["effort"] == [2.5] for point in torques)
    assert last["positions"] == pytest.approx([1.0])
    batch = mr.reach([[0.0], [0.5]], [[1.0], [1.0]], 0.5, sigma=0.2, rate=100)
    with pytest.raises(ValueError, match="batch"):
        write_motion(batch, tmp_path / "b.csv")
    with pytest.raises(ValueError, match="fmt"):
        write_motion(motion, tmp_path / "b.txt")
    write_motion(batch, tmp_path / "b.npz")


def test_file_errors_are_one_line(tmp_path):
    runner = CliRunner()
    result = runner.invoke(main, ["validate-human", str(tmp_path), "--out", str(tmp_path / "out")])
    assert result.exit_code != 0 and "participants.csv" in result.output and "Traceback" not in result.output
    result = runner.invoke(main, PLAN + ["-o", str(tmp_path / "missing" / "m.csv")])
    assert result.exit_code != 0 and "Traceback" not in result.output


def test_plan_with_ready_made_and_urdf_arms(tmp_path):
    runner = CliRunner()
    start = "0,-0.5,0,-2,0,1.6,0.8"
    out = tmp_path / "panda.json"
    result = runner.invoke(main, ["plan", "--arm", "panda", "--start", start, "--goal-hand", "0.5,0.2,0.4",
                                  "--duration", "1", "--rate", "100", "-o", str(out)])  # fmt: skip
    assert result.exit_code == 0, result.output
    hand = np.array(json.loads(out.read_text())["hand"])
    np.testing.assert_allclose(hand[-1], [0.5, 0.2, 0.4], atol=1e-6)
    urdf = tmp_path / "two_link.urdf"
    urdf.write_text(TWO_LINK_URDF)
    result = runner.invoke(main, ["plan", "--urdf", str(urdf), "--tip", "tip", "--start", "0,1.5",
                                  "--goal-hand", "0.3,0.3", "--rate", "100"])  # fmt: skip
    assert result.exit_code != 0 and "--goal-hand must have length 3" in result.output
    result = runner.invoke(main, ["plan", "--urdf", str(urdf), "--tip", "tip", "--start", "0,1.5",
                                  "--goal", "0.4,1.0", "--rate", "100"])  # fmt: skip
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["joint_names"] == ["shoulder", "elbow"]
    planar = mr.reach([0, 1.5], [0.4, 1.0], 0.8, sigma=0.2, arm=mr.PlanarArm([0.35, 0.35]), rate=100)
    np.testing.assert_allclose(np.array(data["hand"])[:, :2], planar.hand, atol=1e-12)
    result = runner.invoke(main, ["plan", "--urdf", str(urdf), "--tip", "nowhere", "--start", "0,1", "--goal", "1,1"])
    assert result.exit_code != 0 and "nowhere" in result.output and "Traceback" not in result.output


TWO_LINK_URDF = """<robot name="two_link">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="tip"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.35 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="hand" type="fixed"><parent link="fore"/><child link="tip"/><origin xyz="0.35 0 0"/></joint>
</robot>"""


def test_plan_with_lag_preset_and_limits(tmp_path):
    runner = CliRunner()
    base = ["plan", "--start", "0,1.5", "--goal", "0.4,1.0", "--rate", "500"]
    result = runner.invoke(main, [*base, "--lag", "0.05", "--max-velocity", "0.5", "--max-jerk", "80"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    reference = mr.reach([0, 1.5], [0.4, 1.0], None, lag=0.05, max_velocity=0.5, max_jerk=80.0, rate=500)
    assert data["duration"] == pytest.approx(reference.duration)
    # the lag actually used: the shape at 1 s (lag 0.05 s) stretched in time, its lag with it
    assert data["lag"] == pytest.approx([0.05 * reference.time_scale] * 2, rel=1e-12)
    assert data["time_scale"] == reference.time_scale != 1.0  # the stretch is written with the motion
    assert np.abs(np.array(data["qd"])).max() <= 0.5 * (1 + 1e-9) and data["qdd"][0] == [0.0, 0.0]
    result = runner.invoke(main, [*base, "--duration", "0.3", "--max-velocity", "0.5"])
    assert result.exit_code != 0 and "breaks a limit" in result.output and "Traceback" not in result.output
    result = runner.invoke(main, [*base, "--max-jerk", "40"])
    assert result.exit_code != 0 and "--max-jerk needs --lag > 0" in result.output
    human = ["plan", "--arm", "human", "--start", "0,-1,0,1.5,0,0,0", "--goal", "0.3,0,0,0.5,0,0,0"]
    result = runner.invoke(main, [*human, "--duration", "0.8", "--preset", "human", "--rate", "200"])
    assert result.exit_code == 0, result.output
    preset = mr.reach(np.array([0, -1, 0, 1.5, 0, 0, 0]), np.array([0.3, 0, 0, 0.5, 0, 0, 0]), 0.8,
                      arm=mr.HumanArm(), preset="human", rate=200)  # fmt: skip
    np.testing.assert_allclose(np.array(json.loads(result.output)["q"]), preset.q, atol=1e-12)
    result = runner.invoke(main, [*human, "--preset", "nonsense"])
    assert result.exit_code != 0 and "nonsense" in result.output and "Traceback" not in result.output
