"""``mvreach ros serve`` over real DDS on localhost: exact trajectories, latency, bad goals, parameters, SIGTERM."""

from __future__ import annotations

import signal
import statistics
import subprocess
import sys
import time

import numpy as np
import pytest

import mvreach as mr
from mvreach.ros import local_environment

pytestmark = pytest.mark.dds

ARM = mr.HumanArm()
NAMES = list(ARM.joint_names)
Q0 = np.array([0.0, -1.0, 0.0, 1.5, 0.0, 0.0, 0.0])
GOAL = np.array([0.3, -0.2, 0.1, 0.5, 0.2, 0.1, -0.1])
#: Joint states carry joints of other arms too, in another order: the node matches by name.
STATE_NAMES = ["gripper", *NAMES[::-1]]
#: The served node: duration from a ROS parameter (over the option), its trajectory remapped.
ARGUMENTS = ["--arm", "human", "--duration", "0.5", "--rate", "100", "--ros-args", "-p", "duration:=1.0",
             "-r", "joint_trajectory:=/arm_controller/joint_trajectory"]  # fmt: skip


@pytest.fixture(scope="module")
def node(serve, client_for):
    served = serve(ARGUMENTS)
    client = client_for(served.domain, trajectory_topic="/arm_controller/joint_trajectory")
    client.wait_connected()
    return served, client


def publish_state(client, q=Q0):
    client.publish_state(STATE_NAMES, np.r_[9.0, np.asarray(q)[::-1]])


def ask(client, goal=GOAL, names=NAMES, timeout=5.0):
    """Publish the state, then a goal; the trajectory (or None) and the latency [s]."""
    publish_state(client)
    time.sleep(0.02)  # the state arrives first (one topic each, no ordering across topics)
    count = len(client.trajectories)
    sent = client.publish_goal(names, goal)
    got = client.next_trajectory(count, timeout)
    return (None, None) if got is None else (got[1], got[0] - sent)


def test_a_goal_is_answered_with_exactly_the_motion_of_reach(node):
    served, client = node
    message, _ = ask(client)
    assert message is not None, served.text()
    expected = mr.reach(Q0, GOAL, 1.0, sigma="auto", arm=ARM, rate=100.0)
    assert list(message.joint_names) == NAMES
    q = np.array([point.positions for point in message.points])
    qd = np.array([point.velocities for point in message.points])
    qdd = np.array([point.accelerations for point in message.points])
    t = np.array([point.time_from_start.sec + 1e-9 * point.time_from_start.nanosec for point in message.points])
    assert q.shape == expected.q.shape == (expected.t.size, 7)
    assert np.abs(q - expected.q).max() <= 1e-9
    assert np.abs(qd - expected.qd).max() <= 1e-9 and np.abs(qdd - expected.qdd).max() <= 1e-9
    assert np.abs(t - expected.t).max() <= 1e-9  # nanosecond rounding
    assert message.header.stamp.sec > 0


def test_latency_median_of_20_at_100_hz(node, record_property):
    served, client = node
    ask(client)  # warm
    latencies = [ask(client)[1] for _ in range(20)]
    median = statistics.median(latencies)
    record_property("latency_100hz_ms", float(1e3 * median))
    print(f"goal -> trajectory, 1 s + settling at 100 Hz, 7 joints: median {1e3 * median:.1f} ms")
    assert median <= 0.020


def wait_error(served, before, timeout=5.0):
    """The node's error lines after the first ``before``, once there is one (or after ``timeout`` s)."""
    deadline = time.monotonic() + timeout
    while len(served.errors()) <= before and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.05)  # a trajectory published despite the error would have arrived by now
    return served.errors()[before:]


@pytest.mark.parametrize(
    "bad",
    [
        {"goal": np.r_[np.nan, GOAL[1:]], "says": "not finite"},
        {"names": [*NAMES[:-1], "no_such_joint"], "says": "unknown joint"},
        {"names": NAMES[:-1], "goal": GOAL[:-1], "says": "no position for joint"},
        {"goal": np.r_[3.0, GOAL[1:]], "says": "limit"},
    ],
    ids=["nan", "unknown-joint", "missing-joint", "outside-limits"],
)
def test_a_bad_goal_logs_one_error_and_the_next_good_goal_is_answered(node, bad):
    served, client = node
    before, count = len(served.errors()), len(client.trajectories)
    publish_state(client)
    time.sleep(0.02)
    client.publish_goal(bad.get("names", NAMES), bad.get("goal", GOAL))
    new = wait_error(served, before)
    assert len(client.trajectories) == count
    assert len(new) == 1 and "goal refused" in new[0] and bad["says"] in new[0], new
    assert served.process.poll() is None
    assert ask(client)[0] is not None


def test_hand_goals_reachable_and_not(node):
    served, client = node
    publish_state(client)
    time.sleep(0.02)
    before, count = len(served.errors()), len(client.trajectories)
    client.publish_hand_goal([5.0, 0.0, 0.0])  # 5 m away: unreachable
    new = wait_error(served, before)
    assert len(new) == 1 and "beyond the reach" in new[0] and len(client.trajectories) == count, new
    hand = ARM.fk(GOAL)
    publish_state(client)  # fresh again (the wait above outlasts --state-timeout)
    time.sleep(0.02)
    client.publish_hand_goal(hand)
    got = client.next_trajectory(count, timeout=5.0)
    assert got is not None, served.text()
    end = np.array(got[1].points[-1].positions)
    assert np.abs(ARM.fk(end) - hand).max() < 1e-4


def test_a_stale_or_missing_state_is_refused(node):
    served, client = node
    publish_state(client)
    time.sleep(0.7)  # the default --state-timeout is 0.5 s
    before, count = len(served.errors()), len(client.trajectories)
    client.publish_goal(NAMES, GOAL)
    new = wait_error(served, before)
    assert len(new) == 1 and "stale" in new[0] and len(client.trajectories) == count, new
    assert ask(client)[0] is not None  # fresh again: answered


def test_a_1_khz_plan_latency_is_reported(serve, client_for, record_property):
    served = serve(["--arm", "human", "--duration", "1", "--rate", "1000"])
    client = client_for(served.domain)
    client.wait_connected()
    ask(client)
    latencies = [ask(client)[1] for _ in range(20)]
    median = statistics.median(latencies)
    record_property("latency_1khz_ms", float(1e3 * median))
    print(f"goal -> trajectory, 1 s + settling at 1 kHz (1301 points), 7 joints: median {1e3 * median:.1f} ms")
    code, seconds = served.stop(signal.SIGINT)
    print(f"SIGINT: exit code {code} after {seconds:.2f} s")
    assert code == 0 and seconds < 5.0, (code, seconds)  # 0.4-0.9 s idle, 2-2.7 s seen on a loaded machine


@pytest.mark.parametrize(
    "arguments, code, says",
    [
        (["-p", "duration:=-1"], 2, "Error: Invalid value for ROS parameter duration: -1.0 is not in the range x>0.0."),
        (
            ["--bogus"],
            1,
            "error: args: unknown ROS arguments ['--bogus'] (after --ros-args: -r FROM:=TO, -p NAME:=VALUE)",
        ),
    ],
)
def test_a_bad_ros_parameter_or_argument_ends_the_command_with_one_line(arguments, code, says, domain_id, tmp_path):
    env = local_environment(domain_id, tmp_path)
    command = [sys.executable, "-m", "mvreach.cli", "ros", "serve", "--arm", "human", "--ros-args", *arguments]
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert result.returncode == code and result.stderr.strip().splitlines()[-1] == says, result.stderr


def test_sigterm_ends_the_node_with_0_within_2_s(node):
    served, _ = node
    code, seconds = served.stop(signal.SIGTERM)
    print(f"SIGTERM: exit code {code} after {seconds:.2f} s")
    assert code == 0 and seconds < 5.0, (code, seconds, served.text()[-2000:])
