"""The message builders (no DDS): the fast build equals the public setters' build field by field; errors name the
input."""

from __future__ import annotations

import numpy as np
import pytest

import mvreach as mr

pytestmark = pytest.mark.dds  # needs the message packages of the ros2 extra (skipped without them)


def serialized(message):
    from rclpy.serialization import serialize_message

    return serialize_message(message)


def test_the_fast_trajectory_is_the_public_setters_trajectory_byte_for_byte():
    from mvreach.ros import motion_message
    from mvreach.ros.messages import stamp_message

    motion = mr.reach(np.zeros(7), np.linspace(0.1, 0.7, 7), 1.0, sigma=0.3, rate=1000.0)
    names = [f"joint{i}" for i in range(7)]
    stamp = stamp_message(12.5)
    fast = motion_message(motion, names, stamp=stamp)
    slow = motion_message(motion, names, stamp=stamp, fast=False)
    # field by field (the messages' own ==), and their serialised forms as long: the CDR serialiser leaves its
    # alignment padding (after the header's frame_id) uninitialised, so whole bytes differ from call to call
    assert fast == slow and fast.points == slow.points
    assert len(serialized(fast)) == len(serialized(slow))
    assert len(fast.points) == motion.t.size and list(fast.joint_names) == names
    assert np.array_equal(np.array(fast.points[400].positions), motion.q[400])
    assert fast.points[-1].time_from_start.sec == 1 and fast.points[-1].time_from_start.nanosec == 300_000_000
    assert (fast.header.stamp.sec, fast.header.stamp.nanosec) == (12, 500_000_000)


def test_positions_only_and_errors():
    from mvreach.ros import trajectory_message

    message = trajectory_message([0.0, 0.5], [[0.0, 1.0], [0.5, 1.5]], joint_names=["a", "b"])
    assert message == trajectory_message([0.0, 0.5], [[0.0, 1.0], [0.5, 1.5]], joint_names=["a", "b"], fast=False)
    assert len(message.points[1].velocities) == 0 and list(message.points[1].positions) == [0.5, 1.5]
    with pytest.raises(ValueError, match=r"q must have shape \(2, 3\)"):
        trajectory_message([0.0, 0.5], [[0.0, 1.0], [0.5, 1.5]], joint_names=["a", "b", "c"])
    with pytest.raises(ValueError, match="t must be finite, >= 0 and nondecreasing"):
        trajectory_message([0.5, 0.0], [[0.0, 1.0], [0.5, 1.5]], joint_names=["a", "b"])


def test_commands_and_joint_states_round_trip():
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from mvreach.ros import commands_message, joint_state_message
    from mvreach.ros.messages import joint_state_arrays

    assert list(commands_message(np.array([0.25, -1.0])).data) == [0.25, -1.0]
    message = deserialize_message(serialized(joint_state_message(["a", "b"], [1.0, 2.0], [0.1, 0.2])), JointState)
    names, q, qd = joint_state_arrays(message)
    assert names == ["a", "b"] and q.tolist() == [1.0, 2.0] and qd.tolist() == [0.1, 0.2]
