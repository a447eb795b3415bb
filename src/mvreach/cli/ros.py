"""``mvreach ros serve``: a ROS 2 node that plans a natural motion for every goal, or streams the feedback law.

The arm and motion options are those of ``mvreach plan`` (the same click options, parsed by the same
:func:`mvreach.cli.plan.plan_motion`); each can also be a ROS parameter (``--ros-args -p duration:=1.0``).
The node itself is :class:`mvreach.ros.node.ReachNode`.
"""

from __future__ import annotations

import copy
from typing import Any

import click

from mvreach._checks import FloatArray
from mvreach.arms.planar import PlanarArm
from mvreach.arms.protocols import Arm
from mvreach.cli.errors import library_errors
from mvreach.cli.options import FiniteFloat, build_arm
from mvreach.cli.plan import check_motion, plan_command, plan_motion
from mvreach.cli.preflight import Need, arm_need, check_extras

#: The options of ``mvreach plan`` that ``mvreach ros serve`` takes (the arm's, and the motion's) ...
ARM_OPTIONS = ("lengths", "arm_name", "urdf", "tip")
#: ... of which these are also ROS parameters (read once, at start-up).
MOTION_OPTIONS = (
    "duration", "shape_duration", "timing", "sigma", "weights", "settle", "lag", "preset", "max_velocity",
    "max_acceleration", "max_jerk", "rate", "aim", "posture",
)  # fmt: skip
ROS2 = Need("ros2", "mvreach ros serve", modules=("rclpy",))


def plan_options() -> list[click.Parameter]:
    """Copies of ``mvreach plan``'s click options that ``serve`` takes (copies: a command owns its params)."""
    chosen = [param for param in plan_command.params if param.name in ARM_OPTIONS + MOTION_OPTIONS]
    return [copy.copy(param) for param in chosen]


def numbers_text(values: FloatArray | None) -> str | None:
    """Numbers as ``mvreach plan`` reads them, exactly (repr of each float round-trips), or None."""
    return None if values is None else ",".join(repr(float(value)) for value in values)


def parameter_option(name: str, value: Any) -> Any:
    """A ROS parameter's value as its ``mvreach plan`` option would have it (validated by the option's type)."""
    param = next(param for param in plan_command.params if param.name == name)
    if isinstance(value, list | tuple):
        value = ",".join(repr(item) if isinstance(item, float) else str(item) for item in value)
    if isinstance(param.type, FiniteFloat | click.Choice):
        return param.type.convert(value, param, None)
    return value if isinstance(value, str) else repr(value) if isinstance(value, float) else str(value)


class OptionPlanner:
    """``planner(start, goal, goal_hand)`` through :func:`mvreach.cli.plan.plan_motion`, the options as given.

    ``ValueError`` (and click's parameter errors, as ``ValueError``) name the option that refused the goal.
    """

    def __init__(self, options: dict[str, Any], arm: Arm | None) -> None:
        self.options, self.arm = options, arm
        self.aim = str(options.get("--aim") or "goal")  # the streamed law's aim (the node reads it)

    def __call__(self, start: FloatArray, goal: FloatArray | None, goal_hand: FloatArray | None) -> Any:
        if goal_hand is not None and isinstance(self.arm, PlanarArm):
            goal_hand = goal_hand[:2]  # a planar arm: the point's x, y (its plane's)
        options = {**self.options, "--start": numbers_text(start), "--goal": numbers_text(goal),
                   "--goal-hand": numbers_text(goal_hand)}  # fmt: skip
        try:
            motion = plan_motion(options, self.arm)
            check_motion(motion, options, self.arm)
        except click.ClickException as error:
            raise ValueError(error.format_message()) from None
        return motion


@click.group("ros")
def ros_group() -> None:
    """ROS 2 (the ros2 extra): `mvreach ros serve` runs a node that answers goals with natural motions."""


@ros_group.command("serve", context_settings={"ignore_unknown_options": True, "allow_interspersed_args": False})
@click.option("--stream", is_flag=True, help="Stream the closed-loop law at --rate Hz on 'commands' instead of "
              "publishing one trajectory per goal.")  # fmt: skip
@click.option("--interface", type=click.Choice(["velocity", "position"]), default="velocity", show_default=True,
              help="With --stream: command joint velocities [rad/s] or positions [rad].")  # fmt: skip
@click.option("--joint-names", default=None, help="The robot's joint names in the arm's order, comma-separated "
              "[default: the arm's]; required without an arm.")  # fmt: skip
@click.option("--state-timeout", type=FiniteFloat(min=0.0, min_open=True), default=0.5, show_default=True,
              help="A joint state older than this [s] is stale: goals are refused, streaming stops.")  # fmt: skip
@click.option("--name", "node_name", default="mvreach", show_default=True, help="The node's name.")
@click.argument("ros_args", nargs=-1, type=click.UNPROCESSED)
@library_errors("plan")
def serve_command(
    stream: bool, interface: str, joint_names: str | None, state_timeout: float, node_name: str,
    ros_args: tuple[str, ...], **plan: Any,
) -> None:  # fmt: skip
    """Run a ROS 2 node: each goal on ~/goal (JointState) or ~/goal_hand (PointStamped) is planned from the
    latest joint_states and published on joint_trajectory (JointTrajectory), or with --stream followed closed
    loop on commands (Float64MultiArray). Arm and motion options as in `mvreach plan`; ROS arguments after
    --ros-args (remaps -r, parameters -p NAME:=VALUE for the motion options). SIGINT / SIGTERM stop it.

    \b
    Examples:
      mvreach ros serve --arm panda --duration 1 --rate 100 \\
          --ros-args -r joint_trajectory:=/arm_controller/joint_trajectory
      mvreach ros serve --arm human --stream --rate 200 --ros-args -p duration:=1.5
    """
    if ros_args and ros_args[0] != "--ros-args":
        raise click.UsageError(f"unexpected argument {ros_args[0]!r}: ROS arguments follow --ros-args")
    check_extras(ROS2, arm_need(plan["arm_name"], plan["urdf"]))
    arm = build_arm(plan["lengths"], plan["arm_name"], plan["urdf"], plan["tip"])
    if joint_names is not None:
        names = [name for name in joint_names.replace(",", " ").split() if name]
    elif arm is not None and arm.joint_names is not None:
        names = list(arm.joint_names)
    else:
        raise click.UsageError("give --joint-names (the robot's joints) or an arm that names them (--arm, --urdf)")
    if arm is not None and len(names) != arm.n_joints:
        raise click.BadParameter(f"{len(names)} names for an arm of {arm.n_joints} joints", param_hint="--joint-names")

    defaults = {name: plan[name] for name in MOTION_OPTIONS}

    def planner(values: dict[str, Any]) -> OptionPlanner:
        given = dict(defaults)
        for name, value in values.items():
            if value is not None:
                try:
                    given[name] = parameter_option(name, value)
                except click.BadParameter as error:
                    raise click.BadParameter(error.message, param_hint=f"ROS parameter {name}") from None
        return OptionPlanner({"--" + name.replace("_", "-"): value for name, value in given.items()}, arm)

    from mvreach.ros.node import ReachNode, spin  # optional: the ros2 extra (rclpy)

    def make_node() -> Any:
        return ReachNode(
            planner, names, stream=stream, rate=plan["rate"], interface=interface, aim=plan["aim"],
            state_timeout=state_timeout, node_name=node_name, parameters={name: None for name in MOTION_OPTIONS},
            limits=None if arm is None else arm.limits,
        )  # fmt: skip

    spin(make_node, list(ros_args))


for _param in plan_options():
    serve_command.params.insert(len(serve_command.params) - 1, _param)
