"""ROS 2 over real DDS, on this machine only: a node of ``mvreach ros serve`` in a subprocess, a client here.

Every process that starts a node gets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (loopback only), its own
``ROS_DOMAIN_ID`` and a temporary ``ROS_HOME`` / ``ROS_LOG_DIR`` (:func:`mvreach.ros.local_environment`); the
test process sets them in its own environment before its first ``rclpy.init``. The tests skip with one line
where the ROS 2 wheels cannot be imported (they are x86_64 Linux only).
"""

from __future__ import annotations

import os
import platform
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from mvreach._extras import missing_module
from mvreach.ros.environment import local_environment

ROS_REASON = (
    "the ROS 2 wheels (mvreach[ros2]) are x86_64 Linux only"
    if platform.machine() != "x86_64" or sys.platform != "linux"
    else "the ros2 extra (rclpy) is not installed"
)
HAVE_ROS = platform.machine() == "x86_64" and sys.platform == "linux" and missing_module(["rclpy"]) is None
#: Domain ids of this process: one of six blocks of 16 (2-17, 18-33, ..., 82-97, within ROS's 0-101). Under
#: pytest-xdist (``make test`` runs two workers) worker k takes block k, so the workers of one run never meet;
#: a plain run takes the block of its process id, so that two runs at once rarely meet.
DOMAINS = 16
_WORKER = os.environ.get("PYTEST_XDIST_WORKER", "")
_DOMAIN_BLOCK = int(_WORKER[2:]) % 6 if _WORKER.startswith("gw") and _WORKER[2:].isdigit() else os.getpid() % 6
_DOMAIN_BASE = DOMAINS * _DOMAIN_BLOCK + 2
_next_domain = iter(range(_DOMAIN_BASE, _DOMAIN_BASE + DOMAINS))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Skip the tests marked ``dds`` (they start nodes) where rclpy is missing, with one line."""
    if HAVE_ROS:
        return
    for item in items:
        if "dds" in item.keywords:
            item.add_marker(pytest.mark.skip(reason=ROS_REASON))


def new_domain() -> int:
    """A ROS_DOMAIN_ID no other node of this run uses."""
    domain = next(_next_domain, None)
    if domain is None:
        raise RuntimeError(f"tests/ros use more than {DOMAINS} ROS domains: raise DOMAINS in tests/ros/conftest.py")
    return domain


@pytest.fixture
def domain_id() -> int:
    """A ROS_DOMAIN_ID of this test's own."""
    return new_domain()


@pytest.fixture(scope="session")
def ros_home(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The test process's ROS environment (loopback only, a temporary ROS_HOME), set before rclpy.init."""
    home = tmp_path_factory.mktemp("ros_home")
    saved = dict(os.environ)
    os.environ.update(local_environment(new_domain(), home))
    yield home
    os.environ.clear()
    os.environ.update(saved)


class Served:
    """A ``mvreach ros serve`` subprocess on its own domain, with its standard error in a file."""

    def __init__(self, arguments: list[str], folder: Path) -> None:
        self.domain = new_domain()
        folder.mkdir(parents=True, exist_ok=True)
        self.env = local_environment(self.domain, folder)
        assert self.env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
        self.log = folder / "stderr.txt"
        self._err = self.log.open("w")
        command = [sys.executable, "-m", "mvreach.cli", "ros", "serve", *arguments]
        self.process = subprocess.Popen(command, env=self.env, stdout=self._err, stderr=self._err, cwd=folder)
        deadline = time.monotonic() + 90.0  # a cold numba cache: the warm-up compiles
        while "ready:" not in self.text():
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise AssertionError(f"the node did not start: {self.text()}")
            time.sleep(0.05)

    def text(self) -> str:
        return self.log.read_text()

    def errors(self) -> list[str]:
        return [line for line in self.text().splitlines() if "[ERROR]" in line]

    def stop(self, number: int = signal.SIGTERM) -> tuple[int | None, float]:
        """Send ``number``; (exit code, seconds to exit) (None: killed after 5 s)."""
        if self.process.poll() is not None:
            return self.process.returncode, 0.0
        started = time.monotonic()
        self.process.send_signal(number)
        try:
            code: int | None = self.process.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
            code = None
        self._err.close()
        return code, time.monotonic() - started


class Client:
    """The test's own node (in this process, on the served node's domain): publishes, records what it gets."""

    def __init__(self, domain: int, trajectory_topic: str = "joint_trajectory") -> None:
        assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
        import rclpy
        from geometry_msgs.msg import PointStamped
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        self.context = Context()
        # rclpy's own SIGINT / SIGTERM handlers would outlive this client in the pytest process: none
        rclpy.init(context=self.context, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("mvreach_test_client", context=self.context)
        self.states = self.node.create_publisher(JointState, "joint_states", 10)
        self.goals = self.node.create_publisher(JointState, "/mvreach/goal", 10)
        self.hand_goals = self.node.create_publisher(PointStamped, "/mvreach/goal_hand", 10)
        self.trajectories: list[tuple[float, Any]] = []
        self.commands: list[tuple[float, Any]] = []
        self.on_command: Callable[[float, Any], None] | None = None
        self.received = threading.Condition()
        self.node.create_subscription(JointTrajectory, trajectory_topic, self._trajectory, 10)
        self.node.create_subscription(Float64MultiArray, "commands", self._command, 100)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # the context shut down under us
                return

    def _trajectory(self, message: Any) -> None:
        with self.received:
            self.trajectories.append((time.perf_counter(), message))
            self.received.notify_all()

    def _command(self, message: Any) -> None:
        now = time.perf_counter()
        if self.on_command is not None:
            self.on_command(now, message)
        with self.received:
            self.commands.append((now, message))
            self.received.notify_all()

    def wait_connected(self, timeout: float = 10.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if min(p.get_subscription_count() for p in (self.states, self.goals, self.hand_goals)) > 0:
                return
            time.sleep(0.02)
        raise AssertionError("the served node's subscriptions were not discovered")

    def publish_state(self, names: list[str], q: Any, qd: Any = None) -> None:
        from mvreach.ros.messages import joint_state_message

        self.states.publish(joint_state_message(names, q, qd, stamp=self.node.get_clock().now().to_msg()))

    def publish_goal(self, names: list[str], q: Any) -> float:
        from mvreach.ros.messages import joint_state_message

        message = joint_state_message(names, q)
        sent = time.perf_counter()
        self.goals.publish(message)
        return sent

    def publish_hand_goal(self, point: Any) -> None:
        from geometry_msgs.msg import PointStamped

        message = PointStamped()
        message.point.x, message.point.y, message.point.z = (float(value) for value in point)
        self.hand_goals.publish(message)

    def next_trajectory(self, count: int, timeout: float = 5.0) -> tuple[float, Any] | None:
        """The trajectory number ``count`` (0-based) received, waiting up to ``timeout`` s; None if none came."""
        with self.received:
            self.received.wait_for(lambda: len(self.trajectories) > count, timeout=timeout)
            return self.trajectories[count] if len(self.trajectories) > count else None

    def close(self) -> None:
        self.context.try_shutdown()
        self.thread.join(timeout=2.0)
        self.node.destroy_node()


@pytest.fixture(scope="module")
def serve(ros_home: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Callable[[list[str]], Served]]:
    """Start ``mvreach ros serve`` subprocesses (stopped with SIGTERM at the end of the module)."""
    started: list[Served] = []

    def start(arguments: list[str]) -> Served:
        served = Served(arguments, tmp_path_factory.mktemp("served"))
        started.append(served)
        return served

    yield start
    for served in started:
        served.stop()


@pytest.fixture(scope="module")
def client_for(ros_home: Path) -> Iterator[Callable[..., Client]]:
    """Clients on a served node's domain (closed at the end of the module)."""
    made: list[Client] = []

    def make(domain: int, **keywords: Any) -> Client:
        client = Client(domain, **keywords)
        made.append(client)
        return client

    yield make
    for client in made:
        client.close()
