"""``mvreach ros serve --stream``: the closed-loop law at 200 Hz around a kinematic robot in the test, pushed."""

from __future__ import annotations

import signal
import threading
import time

import numpy as np
import pytest

import mvreach as mr

pytestmark = pytest.mark.dds

NAMES = list(mr.HumanArm().joint_names)
Q0 = np.array([0.0, -1.0, 0.0, 1.5, 0.0, 0.0, 0.0])
GOAL = np.array([0.3, -0.4, 0.3, 0.8, 0.4, 0.3, -0.3])
RATE, PUSH, PUSH_AT = 200.0, 0.05, 0.5


class KinematicRobot:
    """Joints that move at the last commanded velocity (held between commands), or that reach the commanded
    position within the control period (their velocity the step over the period); publishes its state on each
    command (with ``late``, the state before that command: a driver whose joint states come a period late).
    ``blocked`` (from, to) [s after the goal]: the joints do not move then, whatever the command."""

    def __init__(self, client, q0, interface="velocity", velocities=True, late=False, blocked=(np.inf, np.inf)):
        self.client, self.q, self.v = client, np.array(q0, dtype=float), np.zeros(len(q0))
        self.interface, self.velocities, self.late, self.blocked = interface, velocities, late, blocked
        self.leads = []  # (time since the goal [s], the largest |command - q| [rad])
        self.last = None
        self.started = None
        self.pushed = False
        self.lock = threading.Lock()
        self.history = []  # (time since the goal [s], q, v)

    def resting(self, goal, since, hold=0.5):
        """True once it has been within 2e-3 rad of ``goal`` at under 1e-2 rad/s for ``hold`` s, after ``since``."""
        with self.lock:
            recent = [row for row in self.history if row[0] >= self.history[-1][0] - hold] if self.history else []
        return bool(
            recent and recent[0][0] >= since - hold and recent[-1][0] - recent[0][0] >= 0.9 * hold
            and all(np.abs(q - goal).max() <= 2e-3 and np.abs(v).max() <= 1e-2 for _, q, v in recent)
        )  # fmt: skip

    def command(self, now, message):
        with self.lock:
            command = np.array(message.data, dtype=float)
            before = (self.q.copy(), self.v.copy())
            elapsed = None if self.started is None else now - self.started
            if elapsed is not None and self.interface == "position":
                self.leads.append((elapsed, float(np.abs(command - self.q).max())))
            if elapsed is not None and self.blocked[0] <= elapsed < self.blocked[1]:
                self.v = np.zeros_like(self.q)
            elif self.interface == "position":  # at the command within its period, as a position loop is
                self.v = (command - self.q) * RATE
                self.q = command
            else:
                if self.last is not None:
                    self.q = self.q + self.v * (now - self.last)
                self.v = command
            self.last = now
            if self.started is not None:
                elapsed = now - self.started
                if not self.pushed and elapsed >= PUSH_AT:
                    self.q = self.q + PUSH
                    self.pushed = True
                self.history.append((elapsed, self.q.copy(), self.v.copy()))
            q, v = before if self.late else (self.q, self.v)
            self.client.publish_state(NAMES, q, v if self.velocities else None)


def _reach_the_goal(client, robot, within, since):
    """Connect, publish the robot at Q0, send GOAL and run the robot on the node's commands until it rests at the
    goal (after ``since`` s) or ``within`` s have passed."""
    client.wait_connected()
    client.on_command = robot.command
    for _ in range(5):
        client.publish_state(NAMES, Q0, np.zeros(7))
        time.sleep(0.02)
    robot.started = client.publish_goal(NAMES, GOAL)
    while time.perf_counter() - robot.started < within and not robot.resting(GOAL, since=since):
        time.sleep(0.1)
    client.on_command = None


@pytest.mark.parametrize(
    "interface, velocities, options, late",
    [
        ("velocity", True, [], False),
        ("position", True, [], False),
        ("velocity", False, [], False),
        ("velocity", True, ["--preset", "human"], False),
        ("position", True, [], True),
        ("velocity", True, [], True),
    ],
    ids=["velocity", "position", "velocity-from-positions-only", "velocity-human-preset-with-its-lag",
         "position-states-a-period-late", "velocity-states-a-period-late"],
)  # fmt: skip
def test_stream_200_hz_pushed_lands_at_the_goal_and_rests(
    serve, client_for, record_property, interface, velocities, options, late
):
    duration = [] if options else ["--duration", "1"]  # the preset's natural duration
    # a state timeout above the default 0.5 s: a loaded 2-core host once held this test's robot thread for 0.503 s,
    # and the pause that logs is the behaviour test_node.py's stale-state test checks, not this one's
    served = serve(["--arm", "human", *duration, *options, "--stream", "--rate", str(RATE), "--interface", interface,
                    "--state-timeout", "2"])  # fmt: skip
    client = client_for(served.domain)
    robot = KinematicRobot(client, Q0, interface, velocities, late)
    _reach_the_goal(client, robot, within=4.3, since=1.8)
    with robot.lock:
        history = list(robot.history)
    assert robot.pushed, served.text()
    times = np.array([row[0] for row in history])
    error = np.array([np.abs(row[1] - GOAL).max() for row in history])
    speed = np.array([np.abs(row[2]).max() for row in history])
    inside = (error <= 2e-3) & (speed <= 1e-2)
    outside = np.flatnonzero(~inside)
    settled = times[outside[-1] + 1] if outside.size and outside[-1] + 1 < times.size else times[0]
    assert inside[-1], (error[-1], speed[-1], settled)
    # the bound, for velocity commands; with positions this robot's velocity (the step over the period)
    # slows the hold at the goal (1.9-2.1 s alone, up to 4.3 s beside another test), so only the landing is
    # checked there
    assert settled <= 4.0 or interface == "position", (error[-1], speed[-1], settled)
    period = np.diff([row[0] for row in client.commands[-int(3 * RATE) :]])
    p50, p99 = np.percentile(period, [50, 99])
    record_property(
        "stream", {"settled_s": float(settled), "final_error": float(error[-1]), "p50_ms": float(1e3 * p50)}
    )
    variant = ("" if velocities else ", positions only") + "".join(" " + option for option in options)
    variant += ", joint states a period late" if late else ""
    print(
        f"--stream {RATE:g} Hz --interface {interface}{variant}, "
        f"pushed {PUSH} rad at {PUSH_AT} s: within 2e-3 rad and "
        f"1e-2 rad/s from {settled:.2f} s, "
        f"final error {error[-1]:.2e} rad, speed {speed[-1]:.1e} rad/s; command period p50 {1e3 * p50:.2f} ms, "
        f"p99 {1e3 * p99:.2f} ms (received)"
    )
    assert not served.errors(), served.errors()
    code, seconds = served.stop(signal.SIGINT)
    print(f"SIGINT: exit code {code} after {seconds:.2f} s")
    assert code == 0 and seconds < 5.0, (code, seconds)  # 0.4-0.9 s idle, 2-2.7 s seen on a loaded machine


def test_a_position_stream_stays_near_an_arm_that_does_not_follow(serve, client_for):
    """A robot held still for 2 s of the motion (blocked; its states a period late too): the position stream's
    commands stay within a few tenths of a radian of the arm all along (they start again from the measured
    posture once the last one leads it by REFERENCE_LEAD; without that bound they led it by 2.4 rad here), and
    once free the arm lands at the goal."""
    from mvreach.ros.node import REFERENCE_LEAD

    # the state timeout above the default, as in the test above (a loaded host held this test's robot thread for
    # 0.503 s once here too)
    served = serve(["--arm", "human", "--duration", "1", "--stream", "--rate", str(RATE), "--interface", "position",
                    "--state-timeout", "2"])  # fmt: skip
    client = client_for(served.domain)
    robot = KinematicRobot(client, Q0, "position", True, late=True, blocked=(0.3, 2.3))
    _reach_the_goal(client, robot, within=6.0, since=3.0)
    with robot.lock:
        leads, history = list(robot.leads), list(robot.history)
    during = [lead for at, lead in leads if 0.3 <= at < 2.3]
    assert len(during) > 200, len(during)
    assert max(during) <= 3 * REFERENCE_LEAD, max(during)
    error = np.abs(history[-1][1] - GOAL).max()
    assert error <= 2e-3 and robot.resting(GOAL, since=3.0), (error, served.text())
    assert not served.errors(), served.errors()
