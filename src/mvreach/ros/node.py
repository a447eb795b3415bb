"""The ROS 2 node of ``mvreach ros serve``: plans on goals, publishes trajectories or streams the feedback law.

rclpy and the message packages come with the ``ros2`` extra. Without it this module still imports, and
building a :class:`ReachNode` or calling :func:`spin` raises the one-line
:class:`~mvreach._extras.MissingExtraError` naming ``mvreach[ros2]``.

Topics (names relative to the node's namespace; ``~`` is the node's own name):

=====================  ================================  ==========================================================
``joint_states``       ``sensor_msgs/JointState`` (in)   the measured state; joints matched by name, others ignored
``~/goal``             ``sensor_msgs/JointState`` (in)   a goal posture [rad], by joint name (every joint)
``~/goal_hand``        ``geometry_msgs/PointStamped``     a hand goal [m] in the arm's base frame (the posture rule
                       (in)                              of :func:`mvreach.reach`)
``joint_trajectory``   ``trajectory_msgs/JointTrajectory`` the planned motion from the latest joint state (not with
                       (out)                             ``stream``)
``commands``           ``std_msgs/Float64MultiArray``     with ``stream``: the command at ``rate`` Hz, in the arm's
                       (out)                             joint order
=====================  ================================  ==========================================================
"""

from __future__ import annotations

import signal
import threading
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from mvreach._checks import FloatArray
from mvreach._extras import MissingExtraError, missing_message, require
from mvreach.planning.controller import ReachController
from mvreach.ros.environment import prepare_environment
from mvreach.ros.messages import commands_message, joint_state_arrays, motion_message
from mvreach.ros.planning import Planner, goal_by_name, joints_by_name, stream_controller

__all__ = ["INTERFACES", "ReachNode", "spin"]

PURPOSE = "mvreach.ros.node (a ROS 2 node)"

if TYPE_CHECKING:
    from geometry_msgs.msg import PointStamped
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
else:
    try:
        from rclpy.node import Node
    except ModuleNotFoundError as error:  # no ros2 extra: the module imports (doctests, the API page) ...
        if error.name is None or error.name.partition(".")[0] != "rclpy":
            raise

        class Node:
            """... and building a node raises the one line naming the extra."""

            def __init__(self, *arguments: Any, **keywords: Any) -> None:
                raise MissingExtraError(missing_message(PURPOSE, "rclpy", "ros2"), name="rclpy")


#: Command interfaces of ``stream``: joint velocities [rad/s] or positions [rad].
INTERFACES = ("velocity", "position")
#: After the motion, within these of the goal [rad] and of rest [rad/s] the streamed command is exactly zero
#: velocity (or the goal posture); farther, the controller's hold law brings the arm there.
HOLD_POSITION, HOLD_SPEED = 1e-4, 1e-3
#: How far the position stream's last command may lead the measured posture: REFERENCE_LEAD [rad] plus
#: REFERENCE_LEAD_PERIODS periods of the measured speed (what a state a few periods late explains). Beyond it on
#: some joint (the arm does not follow: blocked, saturated, pushed hard) the command starts again from the measured
#: posture, so that the commands stay near the arm.
REFERENCE_LEAD, REFERENCE_LEAD_PERIODS = 0.1, 4.0
#: Default age [s] beyond which the latest joint state is stale (a goal is refused, streaming stops).
STATE_TIMEOUT = 0.5


class ReachNode(Node):
    """A ROS 2 node that answers goals with natural motions (module docstring: the topics).

    Parameters
    ----------
    planner : callable
        ``planner(start, goal, goal_hand)`` -> :class:`mvreach.Motion` (:data:`mvreach.ros.planning.Planner`,
        e.g. :class:`~mvreach.ros.planning.ReachPlanner`); with ``parameters``, a factory
        ``planner(values)`` -> planner, called once with the parameters' values.
    joint_names : sequence of str
        The arm's joints, in its order (the trajectory's and the commands' order).
    stream : bool
        Run :class:`~mvreach.ReachController` closed around ``joint_states`` at ``rate`` Hz on ``commands``
        instead of publishing one trajectory per goal.
    rate : float
        Control rate [Hz] of ``stream`` (> 0); a ``"rate"`` in ``parameters`` overrides it.
    interface : {"velocity", "position"}
        With ``stream``: the command is the measured velocity plus the law's acceleration times the period
        (with a lag, the acceleration of the lagged plant ``d(qdd)/dt = (u - qdd) / lag`` driven by the law's
        command u, which the node integrates itself: JointState carries no acceleration)
        (``qd + u dt``), or the last commanded posture moved on at that velocity command's mean over the period
        (``c + (qd + u dt / 2) dt``, from the measured posture at first: the velocity command integrated by the
        node. Commanding the measured posture one period ahead, ``q + (qd + u dt / 2) dt``, diverged where the
        joint states come a period late, a root of the loop outside the unit circle. Where the last command leads
        the measured posture by more than :data:`REFERENCE_LEAD`, the arm does not follow, and the command starts
        again from the measured posture). After the motion
        (t_f plus settling) it holds at the goal: zero velocity (or the goal posture) once within
        :data:`HOLD_POSITION` and :data:`HOLD_SPEED` of rest there, the controller's hold law until then.
    aim : {"goal", "paper"}
        The streamed law's aim (as in :func:`mvreach.reach`), unless the planner has an ``aim`` attribute.
    state_timeout : float
        A joint state older than this [s] is stale: a goal is refused (one error line), streaming publishes a
        zero velocity (or the last position) and one error line.
    node_name : str
        The node's name (``--ros-args -r __node:=NAME`` renames it).
    parameters : mapping of str to object, optional
        ROS parameters to declare (any type), with their defaults (None: not set). Their values, overridden
        with ``--ros-args -p name:=value``, go once to the planner factory.
    limits : array_like, shape (n, 2), optional
        The arm's joint limits [rad] (lower, upper), for the warm-up motion (:meth:`warm_up`) inside them.
    """

    def __init__(
        self,
        planner: Planner | Callable[[dict[str, Any]], Planner],
        joint_names: Sequence[str],
        *,
        stream: bool = False,
        rate: float = 100.0,
        interface: str = "velocity",
        aim: str = "goal",
        state_timeout: float = STATE_TIMEOUT,
        node_name: str = "mvreach",
        parameters: Mapping[str, Any] | None = None,
        limits: ArrayLike | None = None,
    ) -> None:
        if interface not in INTERFACES:
            raise ValueError(f"interface must be one of {', '.join(INTERFACES)}, got {interface!r}")
        if not np.isfinite(state_timeout) or state_timeout <= 0.0:
            raise ValueError(f"state_timeout must be a finite number > 0 [s], got {state_timeout!r}")
        names = [str(name) for name in joint_names]
        if not names or len(set(names)) != len(names):
            raise ValueError(f"joint_names must be distinct names, at least one, got {names}")
        planner_limits = None if limits is None else np.asarray(limits, dtype=np.float64)
        if planner_limits is not None and planner_limits.shape != (len(names), 2):
            raise ValueError(f"limits must have shape ({len(names)}, 2) (lower, upper per joint) [rad]")
        super().__init__(node_name)
        from geometry_msgs.msg import PointStamped  # optional: the ros2 extra (with rclpy)
        from rcl_interfaces.msg import ParameterDescriptor  # optional: the ros2 extra
        from sensor_msgs.msg import JointState  # optional: the ros2 extra
        from std_msgs.msg import Float64MultiArray  # optional: the ros2 extra
        from trajectory_msgs.msg import JointTrajectory  # optional: the ros2 extra

        if parameters is not None:
            descriptor = ParameterDescriptor(dynamic_typing=True)
            values = {}
            for name, default in parameters.items():
                value = self.declare_parameter(name, default, descriptor).value
                values[name] = value
            rate = float(values.get("rate") or rate)
            planner = planner(values)  # type: ignore[call-arg, arg-type]
        if not np.isfinite(rate) or rate <= 0.0:
            raise ValueError(f"rate must be a finite number > 0 [Hz], got {rate!r}")
        self.planner: Planner = planner  # type: ignore[assignment]
        self.joint_names = names
        self.stream, self.rate, self.interface = stream, float(rate), interface
        self.aim = str(getattr(planner, "aim", aim))  # a planner that knows its aim (from a parameter) decides
        self.state_timeout = float(state_timeout)
        self.state: tuple[float, FloatArray, FloatArray] | None = None  # receive time, q, qd
        self.controller: ReachController | None = None
        self._started = 0.0
        self._end = 0.0
        self._goal: FloatArray | None = None
        self._last_command: FloatArray | None = None
        self._stale_logged = False
        self._previous_position: tuple[float, FloatArray] | None = None  # stamp [s], q of the last state
        self._lagged = False
        self._keep = np.zeros(len(names))  # exp(-dt / lag) per joint, 0 without a lag
        self._acceleration = np.zeros(len(names))  # [rad/s^2], the lagged plant's (stream)
        #: Monotonic times [s] at which the stream's commands were published (for jitter statistics).
        self.command_times: list[float] = []
        self.create_subscription(JointState, "joint_states", self._on_joint_state, 10)
        self.create_subscription(JointState, "~/goal", self._on_goal, 10)
        self.create_subscription(PointStamped, "~/goal_hand", self._on_goal_hand, 10)
        self.trajectory_publisher = self.create_publisher(JointTrajectory, "joint_trajectory", 10)
        self.command_publisher = self.create_publisher(Float64MultiArray, "commands", 10) if stream else None
        if stream:
            self.create_timer(1.0 / self.rate, self._on_tick)
        self.warm_up(planner_limits)
        mode = f"streaming {interface} commands at {self.rate:g} Hz" if stream else "publishing trajectories"
        self.logger().info(f"ready: {len(names)} joints ({', '.join(names)}), {mode}")

    def warm_up(self, limits: FloatArray | None) -> None:
        """Plan (and with ``stream`` build the controller of) one small motion, so that the first goal does not
        wait for numba to compile (where its cache is cold, a few seconds); a failure here is only logged."""
        n = len(self.joint_names)
        bounded = np.zeros(n, dtype=bool) if limits is None else np.isfinite(limits).all(axis=1)
        lower, upper = (np.zeros(n), np.ones(n)) if limits is None else (limits[:, 0], limits[:, 1])
        start = np.where(bounded, 0.5 * (lower + upper), 0.0)
        goal = start + np.where(bounded, 0.1 * (upper - lower), 0.1)
        try:
            with warnings.catch_warnings():  # its sigma or limit warnings are not the user's
                warnings.simplefilter("ignore")
                plan = self.planner(start, goal, None)
                if self.stream:
                    stream_controller(plan, start, goal, self.aim)
        except Exception as error:  # pragma: no cover  (a planner that refuses the warm-up motion)
            self.logger().warning("warm-up motion refused: " + " ".join(str(error).split()))

    def logger(self) -> Any:
        """The node's rclpy logger."""
        return self.get_logger()  # type: ignore[no-untyped-call]

    # -- inputs ---------------------------------------------------------------------------------------------
    def _on_joint_state(self, message: JointState) -> None:
        names, positions, velocities = joint_state_arrays(message)
        received = time.monotonic()
        stamp = message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
        try:
            q = joints_by_name(names, positions, self.joint_names, "joint_states")
            if velocities.size:
                qd = joints_by_name(names, velocities, self.joint_names, "joint_states velocity")
            else:  # no velocities: the positions' difference over the stamps (or over the arrival times)
                qd = self._difference(q, stamp if stamp > 0.0 else received)
        except ValueError:
            return  # a joint state of other joints (another arm on the same topic): ignored
        self.state = (received, q, qd)

    def _difference(self, q: FloatArray, at: float) -> FloatArray:
        """Velocity [rad/s] (n,) from the previous position-only joint state, zero for the first or a repeat."""
        previous, self._previous_position = self._previous_position, (at, q)
        if previous is None or not at > previous[0] or at - previous[0] > self.state_timeout:
            return np.zeros_like(q)
        return np.asarray((q - previous[1]) / (at - previous[0]), dtype=np.float64)

    def _on_goal(self, message: JointState) -> None:
        names, positions, _ = joint_state_arrays(message)
        self._answer(lambda: (goal_by_name(names, positions, self.joint_names), None))

    def _on_goal_hand(self, message: PointStamped) -> None:
        point = np.array([message.point.x, message.point.y, message.point.z])
        self._answer(lambda: (None, point))

    def _answer(self, goals: Callable[[], tuple[FloatArray | None, FloatArray | None]]) -> None:
        """Plan from the latest joint state to the goal; on any refusal log one error line, publish nothing."""
        try:
            goal, goal_hand = goals()
            if goal_hand is not None and not np.all(np.isfinite(goal_hand)):
                raise ValueError("goal_hand: the point is not finite")
            start = self.fresh_state()[0]
            plan = self.planner(start, goal, goal_hand)
            if not np.all(np.isfinite(plan.q)):
                raise ValueError("the planned motion is not finite")
            if self.stream:
                controller = stream_controller(plan, start, goal, self.aim)
            else:
                stamp = self.get_clock().now().to_msg()
                self.trajectory_publisher.publish(motion_message(plan, self.joint_names, stamp=stamp))
        except Exception as error:  # a bad goal: one line, and the node keeps serving
            self.logger().error("goal refused: " + " ".join(str(error).split()))
            return
        if self.stream:
            self.controller, self._started = controller, time.monotonic()
            self._end = controller.duration + controller.settle
            self._goal = np.array(controller.goal, dtype=np.float64)
            self._last_command = None  # a position stream starts from the measured posture
            # with a lag, the law commands u of d(qdd)/dt = (u - qdd) / lag: the node keeps that acceleration
            # (JointState has none), exactly discretized over the period; without, the acceleration is u
            lag = np.broadcast_to(np.asarray(controller.lag, dtype=np.float64), self._goal.shape)
            self._lagged = bool(np.any(lag > 0.0))
            self._keep = np.where(lag > 0.0, np.exp(-1.0 / (self.rate * np.where(lag > 0.0, lag, 1.0))), 0.0)
            self._acceleration = np.zeros_like(self._goal)

    def fresh_state(self) -> tuple[FloatArray, FloatArray]:
        """(q, qd) of the latest joint state, or ``ValueError`` if there is none or it is stale."""
        if self.state is None:
            raise ValueError(f"no joint_states received yet (for joints {', '.join(self.joint_names)})")
        age = time.monotonic() - self.state[0]
        if age > self.state_timeout:
            raise ValueError(
                f"the latest joint_states is stale: {age:.3g} s old (state_timeout {self.state_timeout:g} s)"
            )
        return self.state[1], self.state[2]

    # -- streaming -------------------------------------------------------------------------------------------
    def _on_tick(self) -> None:
        if self.controller is None or self.command_publisher is None or self._goal is None:
            return
        dt = 1.0 / self.rate
        try:
            q, qd = self.fresh_state()
        except ValueError as error:
            if not self._stale_logged:
                self.logger().error(f"streaming paused: {error}")
                self._stale_logged = True
            hold = np.zeros(len(self.joint_names)) if self.interface == "velocity" else self._last_command
            if hold is not None:
                self.command_publisher.publish(commands_message(hold))
            return
        self._stale_logged = False
        t = time.monotonic() - self._started
        at_goal = np.abs(q - self._goal).max() <= HOLD_POSITION and np.abs(qd).max() <= HOLD_SPEED
        if t >= self._end and at_goal:
            command = np.zeros_like(q) if self.interface == "velocity" else self._goal
            self._acceleration = np.zeros_like(q)
        else:  # the law; after t_f + T_s its hold law, until at rest at the goal (a late command, a push)
            u = self.controller.step(t, q, qd, self._acceleration if self._lagged else None)
            acceleration = u + (self._acceleration - u) * self._keep  # = u where there is no lag
            self._acceleration = acceleration
            if self.interface == "velocity":
                command = qd + acceleration * dt
            else:  # the last command moved on at the velocity command's mean (the measured posture at first)
                position = q if self._last_command is None else self._last_command
                lead = REFERENCE_LEAD + REFERENCE_LEAD_PERIODS * dt * np.abs(qd)
                if np.any(np.abs(position - q) > lead):  # the arm does not follow: from where it is
                    position = q
                command = position + (qd + 0.5 * acceleration * dt) * dt
        self._last_command = command
        self.command_publisher.publish(commands_message(command))
        self.command_times.append(time.monotonic())


def spin(
    make_node: Callable[[], Node], args: Sequence[str] | None = None, ready: Callable[[], None] | None = None
) -> int:
    """Run one node until SIGINT or SIGTERM, then shut down cleanly; returns 0.

    Fills in the environment first (:func:`mvreach.ros.environment.prepare_environment`: loopback-only
    discovery unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is set), then ``rclpy.init(args=args)`` without rclpy's
    own signal handlers, so that both signals end the loop within 0.1 s.

    Parameters
    ----------
    make_node : callable
        Builds the node (after ``rclpy.init``).
    args : sequence of str, optional
        ROS arguments, e.g. ``["--ros-args", "-r", "joint_trajectory:=/arm/joint_trajectory"]``.
    ready : callable, optional
        Called once the node is built (before spinning).

    Raises
    ------
    ValueError
        ``args`` holds arguments ROS does not know (nothing is started then).
    """
    require("rclpy", "ros2", PURPOSE)  # the one line naming the extra, if missing
    import rclpy  # optional: the ros2 extra
    from rclpy.executors import SingleThreadedExecutor  # optional: the ros2 extra
    from rclpy.signals import SignalHandlerOptions  # optional: the ros2 extra
    from rclpy.utilities import try_shutdown  # optional: the ros2 extra

    prepare_environment()
    stop = threading.Event()
    previous = {number: signal.signal(number, lambda *_: stop.set()) for number in (signal.SIGINT, signal.SIGTERM)}
    node = None
    try:
        try:
            rclpy.init(args=["mvreach", *(args or [])], signal_handler_options=SignalHandlerOptions.NO)
        except RuntimeError as error:  # rclpy's UnknownROSArgsError, a RuntimeError
            if type(error).__name__ != "UnknownROSArgsError":
                raise
            message = f"args: unknown ROS arguments {error} (after --ros-args: -r FROM:=TO, -p NAME:=VALUE)"
            raise ValueError(message) from None
        node = make_node()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        if ready is not None:
            ready()
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
        executor.shutdown(timeout_sec=0.5)
    finally:
        if node is not None:
            node.destroy_node()  # type: ignore[no-untyped-call]
        try_shutdown()
        for number, handler in previous.items():
            signal.signal(number, handler)
    return 0
