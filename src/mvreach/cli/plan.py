"""``mvreach plan``: one natural motion, written as JSON, CSV, NPZ, a ROS JointTrajectory-shaped JSON or a
rosbag2 bag holding that JointTrajectory message."""

from __future__ import annotations

import shlex
import warnings
from pathlib import Path
from typing import Any

import click

from mvreach.arms.names import ARM_NAMES
from mvreach.arms.protocols import Arm
from mvreach.cli.errors import CommandError, library_errors
from mvreach.cli.options import (
    FiniteFloat,
    bounded,
    build_arm,
    check_output_file,
    parse_numbers,
    scalar_or_array,
)
from mvreach.cli.preflight import Need, arm_need, check_extras
from mvreach.core.rollout import PAPER_DURATION
from mvreach.export import format_for, motion_text, non_finite, write_motion
from mvreach.planning.preset import load_preset
from mvreach.planning.problem import ReachProblem
from mvreach.sigma.lookup import auto_sigma_mapping

#: Samples per planned motion, ``(duration + settle) * rate + 1``, that ``mvreach plan`` accepts: 1000 s at
#: 1 kHz; measured for 7 joints written as JSON: 3.0 GB peak memory, 66 s, a 336 MB file. More is refused
#: before planning.
MAX_SAMPLES = 1_000_000
#: Largest start / goal joint angle [rad] (about 1600 turns) and hand-goal coordinate [m] accepted.
MAX_ANGLE, MAX_HAND = 1e4, 1e3
LIMIT_OPTIONS = ("max_velocity", "max_acceleration", "max_jerk")
#: Formats that can go to standard output (without --output); NPZ is binary and needs a file.
STDOUT_FORMATS = ("json", "trajectory", "csv")


@click.command("plan")
@click.option(
    "--start",
    required=True,
    help=f"Start joint angles [rad], comma-separated, e.g. '0,1.5' (|angle| <= {MAX_ANGLE:g}).",
)
@click.option("--goal", default=None, help="Goal joint angles [rad], comma-separated (or use --goal-hand).")
@click.option(
    "--goal-hand",
    default=None,
    help="Hand-space goal [m], 'x,y' (planar) or 'x,y,z', solved by inverse kinematics within the limits.",
)
@click.option(
    "--posture",
    type=click.Choice(["human", "nearest"]),
    default=None,
    help="The goal posture of --goal-hand: 'human' (the human posture model of --preset human, for --arm human) "
    "or 'nearest' (the inverse kinematics nearest the start) [default: 'human' where the preset and the arm have "
    "it, else 'nearest'].",
)
@click.option(
    "--duration",
    type=FiniteFloat(min=0.0, min_open=True),
    default=None,
    help="Movement time t_f [s] [default: the --preset's natural duration for this movement (human); else 0.8; "
    "with --max-* limits (or --shape-duration), the shortest within them (and the arm's): the motion at "
    "--shape-duration stretched in time]. "
    f"(duration + settle) x rate may give at most {MAX_SAMPLES:,} samples.",
)
@click.option(
    "--shape-duration",
    type=FiniteFloat(min=0.0, min_open=True),
    default=None,
    help="Without --duration, under limits: the movement time [s] of the motion whose shape is kept and whose "
    "time is stretched (sigma, lag and settling with it) to the shortest that meets every limit [default: 1]; "
    "--settle is then the settling time at it.",
)
@click.option(
    "--timing",
    type=click.Choice(["shape", "fixed-sigma"]),
    default=None,
    help="Without --duration, under limits: 'shape' keeps the motion's shape and stretches its time (always "
    "feasible, exactly tight); 'fixed-sigma' holds --sigma and --lag and searches t_f (may be refused) "
    "[default: shape].",
)
@click.option(
    "--sigma",
    default=None,
    help="Variance scale factor(s): one number, one per joint (comma-separated), or 'auto' (an arm that has "
    "it: a two-link --lengths arm, --arm human, panda or human_urdf) [default: the --preset's; else 'auto' with "
    "such an arm; else 0.2].",
)
@click.option(
    "--weights",
    default=None,
    help="diag(D): 2n numbers, positions first (3n with --lag: accelerations last) [default: 1 and 0.1].",
)
@click.option("--lengths", default=None, help="Link lengths [m] of a planar arm, to compute the hand path.")
@click.option(
    "--arm",
    "arm_name",
    type=click.Choice(ARM_NAMES),
    default=None,
    help="A ready-made arm: the 7-DOF HumanArm, Franka Panda, UR5 or the human model's right arm (URDF).",
)
@click.option("--urdf", type=click.Path(exists=True, dir_okay=False, path_type=Path), default=None,
              help="A URDF file of any serial robot (with --tip).")  # fmt: skip
@click.option("--tip", default=None, help="Tip frame of the --urdf chain (the hand point).")
@click.option(
    "--settle",
    type=FiniteFloat(min=0.0),
    default=None,
    help="Settling time after t_f [s] [default: 0.3; without --duration under limits 0.375 x t_f, the paper's "
    "0.3 s after 0.8 s; or the preset's share]. Without --duration under limits: the settling time at "
    "--shape-duration, stretched with the motion.",
)
@click.option("--lag", type=FiniteFloat(min=0.0), default=None,
              help="Smooth onset: lag [s] between command and acceleration [0].")  # fmt: skip
@click.option(
    "--preset",
    default=None,
    help="Fitted parameters: 'human' (shipped, fitted on recorded reaches) or a preset file (mvreach fit-preset).",
)
@click.option("--max-velocity", default=None, help="Joint speed limit(s) [rad/s]: one number or one per joint.")
@click.option("--max-acceleration", default=None, help="Joint acceleration limit(s) [rad/s^2].")
@click.option("--max-jerk", default=None, help="Joint jerk limit(s) [rad/s^3] (needs --lag > 0).")
@click.option(
    "--rate",
    type=FiniteFloat(min=0.0, min_open=True),
    default=1000.0,
    show_default=True,
    help=f"Sampling rate [Hz]; at most {MAX_SAMPLES:,} samples per motion.",
)
@click.option(
    "--aim",
    type=click.Choice(["goal", "paper"]),
    default="goal",
    show_default=True,
    help="'goal' ends at rest exactly at the goal; 'paper' aims the law at the goal as the paper does.",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(path_type=Path),
    default=None,
    help="Output file (.json, .csv or .npz), written at exactly this path in --format; with --format rosbag2 the "
    "new bag folder. Without it, the motion goes to standard output (json, csv or trajectory; npz and rosbag2 "
    "need a path).",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["json", "csv", "npz", "trajectory", "rosbag2"]),
    default=None,
    help="Output format; 'trajectory' is a ROS JointTrajectory-shaped JSON; 'rosbag2' a ROS 2 bag (sqlite3) "
    "with that message on /joint_trajectory, for ros2 bag play (needs mvreach[ros]) [default: from the --output "
    "extension, else json].",
)
@click.option(
    "--plot",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also write a PNG of the hand path, speed profile and joint angles.",
)
@library_errors("plan")
def plan_command(
    start: str,
    goal: str | None,
    goal_hand: str | None,
    posture: str | None,
    duration: float | None,
    shape_duration: float | None,
    timing: str | None,
    sigma: str | None,
    weights: str | None,
    lengths: str | None,
    arm_name: str | None,
    urdf: Path | None,
    tip: str | None,
    settle: float | None,
    lag: float | None,
    preset: str | None,
    max_velocity: str | None,
    max_acceleration: str | None,
    max_jerk: str | None,
    rate: float,
    aim: str,
    output: Path | None,
    fmt: str | None,
    plot: Path | None,
) -> None:
    """Plan one natural motion from START to GOAL and write it as JSON, CSV, NPZ, a ROS trajectory or a bag.

    The arm is a planar chain (--lengths), a ready-made arm (--arm) or a URDF chain (--urdf FILE --tip FRAME);
    without one, only joint trajectories are planned. With an arm, JSON, NPZ and CSV also hold the hand path
    (CSV columns hand_x, hand_y[, hand_z]).

    \b
    Examples:
      mvreach plan --start 0,1.5 --goal 0.4,1.0 --duration 0.8 --lengths 0.35,0.35 -o m.csv --plot m.png
      mvreach plan --arm panda --start 0,-0.5,0,-2,0,1.6,0.8 --goal-hand 0.5,0.2,0.4 --duration 1 -o m.json
      mvreach plan --arm panda --start 0,-0.5,0,-2,0,1.6,0.8 --goal 0.3,0,0,-1.5,0,1.8,0.8 --lag 0.05 \\
          --max-acceleration 10 --max-jerk 200 -o fastest.csv
          (the shortest within the limits: the motion at 1 s stretched in time)
      mvreach plan --arm human --start 0,-1,0,1.5,0,0,0 --goal 0.3,0,0,0.5,0,0,0 --duration 0.8 --preset human
      mvreach plan --arm panda --start 0,-0.5,0,-2,0,1.6,0.8 --goal-hand 0.5,0.2,0.4 --format rosbag2 -o reach_bag
          (then: ros2 bag play reach_bag)
    """

    if (goal is None) == (goal_hand is None):
        raise click.UsageError("give exactly one of --goal (joint angles) or --goal-hand (a hand position)")
    if output is None and fmt not in (None, *STDOUT_FORMATS):
        raise click.UsageError(
            f"--format {fmt} needs --output {'PATH (a bag folder)' if fmt == 'rosbag2' else 'FILE (it is binary)'}; "
            f"{', '.join(STDOUT_FORMATS)} go to standard output"
        )
    try:
        fmt = (fmt or "json") if output is None else format_for(output, fmt)
    except ValueError as error:
        raise click.BadParameter(str(error).removeprefix("fmt: "), param_hint="--output / --format") from None
    check_extras(
        arm_need(arm_name, urdf),
        Need("ros", "--format rosbag2") if fmt == "rosbag2" else None,
        Need("plot", "--plot") if plot is not None else None,
    )
    arm = build_arm(lengths, arm_name, urdf, tip)
    if fmt == "rosbag2":
        check_new_bag(output)
    check_output_file(output, "--output")
    check_output_file(plot, "--plot")
    if plot is not None:
        from mvreach.plotting.motion import plot_motion  # optional: the plot extra (matplotlib)
    options = {
        "--start": start, "--goal": goal, "--goal-hand": goal_hand, "--posture": posture, "--duration": duration,
        "--shape-duration": shape_duration, "--timing": timing, "--sigma": sigma,
        "--weights": weights, "--settle": settle, "--lag": lag, "--preset": preset, "--max-velocity": max_velocity,
        "--max-acceleration": max_acceleration, "--max-jerk": max_jerk, "--rate": rate, "--aim": aim,
    }  # fmt: skip
    motion = plan_motion(options, arm)
    check_motion(motion, options, arm)
    if output is None:
        click.echo(motion_text(motion, fmt), nl=fmt != "csv")
    else:
        try:
            written = write_motion(motion, output, fmt)
        except OSError as error:  # e.g. /dev/full, a full disk: name the option, not only the errno
            raise CommandError(f"--output {output}: cannot write {fmt}: {error.strerror or error}") from error
        click.echo(f"wrote {written} ({fmt}, {motion.t.shape[0]} samples, {motion.n_joints} joints)", err=True)
    if plot is not None:
        figure = plot_motion(motion, title=f"mvreach plan: {motion.duration:g} s + {motion.settle:g} s settling")
        figure.savefig(plot, dpi=120, format="png")
        click.echo(f"wrote {plot}", err=True)


def check_new_bag(path: Path | None) -> None:
    """Refuse, before planning, a rosbag2 output that exists already (the ``ros`` extra is checked before)."""
    if path is not None and (path.exists() or path.is_symlink()):
        raise click.BadParameter(
            f"{path} exists already; a rosbag2 bag is a new folder: remove it or name another", param_hint="--output"
        )


def plan_motion(options: dict[str, Any], arm: Arm | None) -> Any:
    """Parse the options of ``mvreach plan`` (as given; None where not given), refuse motions of more than
    :data:`MAX_SAMPLES` samples before planning any (asking the resolved problem), and sample that problem: what
    :func:`mvreach.reach` does, with its arguments resolved once (``--goal-hand``'s inverse kinematics too)."""
    start = bounded(parse_numbers(options["--start"], "--start"), "--start", MAX_ANGLE, "rad")
    goal = bounded(parse_numbers(options["--goal"], "--goal"), "--goal", MAX_ANGLE, "rad")
    goal_hand = bounded(parse_numbers(options["--goal-hand"], "--goal-hand"), "--goal-hand", MAX_HAND, "m")
    sigma = options["--sigma"]
    if sigma is None and options["--preset"] is None and auto_sigma_mapping(arm) is not None:
        sigma = "auto"  # the default where the arm has it; a preset brings its own sigma
    sigma_value = "auto" if sigma is not None and sigma.strip() == "auto" else parse_numbers(sigma, "--sigma")
    limits = {
        name: scalar_or_array(parse_numbers(options[flag], flag, allow_inf=True))
        for name, flag in zip(LIMIT_OPTIONS, ("--max-velocity", "--max-acceleration", "--max-jerk"), strict=True)
    }
    preset = None if options["--preset"] is None else load_preset(options["--preset"])  # read once, for both uses
    duration = options["--duration"]
    natural = preset is not None and preset.duration is not None  # the preset's own duration is the default then
    timing = {"timing": options["--timing"]} if options.get("--timing") is not None else {}
    asked = options.get("--shape-duration") is not None or bool(timing)  # the limits' timing, the arm's limits too
    if duration is None and all(value is None for value in limits.values()) and not natural and not asked:
        duration = PAPER_DURATION
    arguments = {
        "start": start, "goal": goal, "duration": duration, "goal_hand": goal_hand,
        "sigma": sigma_value if isinstance(sigma_value, str) else scalar_or_array(sigma_value),
        "weights": parse_numbers(options["--weights"], "--weights"), "arm": arm, "settle": options["--settle"],
        "lag": options["--lag"], "preset": preset, "rate": options["--rate"], "aim": options["--aim"],
        "posture": options.get("--posture"), **limits, "shape_duration": options.get("--shape-duration"), **timing,
    }  # fmt: skip
    problem = ReachProblem.resolve(**arguments)
    check_sample_count(problem, options)
    return problem.sample()


def check_sample_count(problem: ReachProblem, options: dict[str, Any]) -> None:
    """Refuse (naming the options) a plan whose motions could have more than :data:`MAX_SAMPLES` samples.

    Asks the problem: :meth:`~mvreach.planning.problem.ReachProblem.max_samples` at a fixed duration, and where
    limits apply (given or the arm's) the count at the upper end of the duration search
    (:class:`~mvreach.planning.rules.TimingRule`), which also runs to name the shortest duration when a given
    one breaks a limit.
    """
    rate, timing = problem.rate, problem.timing

    def refuse(t_f: float, samples: float, flags: str, what: str, advice: str) -> None:
        if samples > MAX_SAMPLES:
            raise click.BadParameter(
                f"{what}{t_f:.4g} s + {problem.settle.settle(t_f):.4g} s settling at {rate:g} Hz: {samples:.4g} "
                f"samples, more than the {MAX_SAMPLES:,} samples per motion accepted; {advice}",
                param_hint=" / ".join(flag for flag in flags.split() if _given(flag, options)) or None,
            )

    if timing.duration is not None:
        advice = "lower the duration, the settling time or the rate"
        refuse(timing.duration, problem.max_samples(), "--duration --settle --rate", "", advice)
    elif timing.shape_duration is not None:  # the motion stretched in time to meet the limits: known exactly
        what = "the motion stretched in time to meet the joint limits (given or the arm's) lasts "
        flags = "--max-velocity --max-acceleration --max-jerk --shape-duration --settle --rate"
        stretched = problem.time_scale() * timing.shape_duration
        refuse(stretched, problem.max_samples(), flags, what, "raise the limits, or lower the rate")
    if timing.upper is not None:
        what = "the shortest-duration search within the joint limits (given or the arm's) may plan up to "
        flags = "--max-velocity --max-acceleration --max-jerk --sigma --preset --rate"
        refuse(timing.upper, problem.samples(timing.upper), flags, what, "raise the limits, lower sigma or the rate")


def _given(flag: str, options: dict[str, Any]) -> bool:
    """True if the user gave option ``flag`` (not its default) on the command line."""
    context = click.get_current_context(silent=True)
    if options.get(flag) is None:
        return False
    if context is None or flag not in ("--rate", "--aim"):
        return True
    return context.get_parameter_source(flag.removeprefix("--")) is not click.core.ParameterSource.DEFAULT


def check_motion(motion: Any, options: dict[str, Any], arm: Arm | None) -> None:
    """Refuse to write a motion holding NaN or inf, naming where and, if one option alone causes it, which.

    mvreach.reach accepted the inputs, so this is a defect of the library: the message says so.
    """

    problem = non_finite(motion)
    if problem is None:
        return
    culprit = "no single option alone causes it"
    for flag in ("--sigma", "--weights", "--lag", "--settle", "--duration", "--rate", "--preset", "--aim",
                 "--max-velocity", "--max-acceleration", "--max-jerk"):  # fmt: skip
        if not _given(flag, options):
            continue
        default = {"--rate": 1000.0, "--aim": "goal"}.get(flag)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if non_finite(plan_motion({**options, flag: default}, arm)) is None:
                    culprit = f"it comes from {flag} {shlex.quote(str(options[flag]))} (finite without it)"
                    break
        except Exception:  # without that option the plan may be refused (too many samples): try the next
            continue
    given = " ".join(f"{flag} {shlex.quote(str(value))}" for flag, value in options.items() if _given(flag, options))
    raise click.ClickException(
        f"the planned motion is not finite, {problem}; {culprit}. Nothing was written. mvreach.reach accepted "
        f"these inputs ({given}): a defect of the library, please report it"
    )
