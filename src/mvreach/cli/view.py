"""``mvreach view``: plan a motion as ``mvreach plan`` does and look at it in 3-D (an HTML file or a live server).

The motion options are ``mvreach plan``'s own (the same click options, shared from
:data:`mvreach.cli.plan.plan_command`), so both commands plan the same motion from the same flags.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from mvreach.cli.errors import library_errors
from mvreach.cli.options import build_arm, check_output_file
from mvreach.cli.plan import check_motion, plan_command, plan_motion
from mvreach.cli.preflight import Need, arm_need, check_extras
from mvreach.human.minimum_jerk import minimum_jerk_joint
from mvreach.viewer.api import view

#: The options of ``mvreach plan`` that ``mvreach view`` does not take (it writes no motion file).
_NOT_SHARED = ("output", "fmt", "plot")
#: ``mvreach plan``'s motion options: command-line flag -> parameter name.
_MOTION_FLAGS = {
    "--start": "start", "--goal": "goal", "--goal-hand": "goal_hand", "--duration": "duration", "--sigma": "sigma",
    "--weights": "weights", "--settle": "settle", "--lag": "lag", "--preset": "preset",
    "--max-velocity": "max_velocity", "--max-acceleration": "max_acceleration", "--max-jerk": "max_jerk",
    "--rate": "rate", "--aim": "aim", "--posture": "posture", "--shape-duration": "shape_duration",
    "--timing": "timing",
}  # fmt: skip


@click.command("view")
@click.option(
    "--html",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write one self-contained HTML file (it loads nothing from the network) with play / pause, a time "
    "slider, hand trails and hand speed over time.",
)
@click.option("--serve", is_flag=True, help="Start a live viewer on this machine (127.0.0.1) and print its address.")
@click.option("--port", type=click.IntRange(0, 65535), default=8080, show_default=True,
              help="Port of --serve (the next free one if taken).")  # fmt: skip
@click.option(
    "--minimum-jerk/--no-minimum-jerk",
    default=True,
    show_default=True,
    help="Also show the joint-space minimum-jerk motion between the same postures over the same time.",
)
@click.option(
    "--detail",
    type=click.Choice(["visual", "collision"]),
    default="visual",
    show_default=True,
    help="URDF meshes to draw: 'collision' ones are coarser and give smaller files.",
)
@library_errors("view")
def view_command(
    html: Path | None,
    serve: bool,
    port: int,
    minimum_jerk: bool,
    detail: str,
    lengths: str | None,
    arm_name: str | None,
    urdf: Path | None,
    tip: str | None,
    **motion_options: Any,
) -> None:
    """Plan one natural motion (the options of `mvreach plan`) and show it in 3-D: --html FILE or --serve.

    The arm is drawn with its meshes (--arm panda, ur5, human_urdf, or a --urdf whose meshes are found),
    else with capsules (--arm human, --lengths, mesh-less URDFs). Beside it, the minimum-jerk motion
    between the same postures (--no-minimum-jerk hides it).

    \b
    Examples:
      mvreach view --arm panda --start 0,-0.5,0,-2,0,1.6,0.8 --goal-hand 0.5,0.2,0.4 --html panda.html
      mvreach view --arm human --start 0,-1,0,1.5,0,0,0 --goal 0.3,0,0,0.5,0,0,0 --preset human --serve
    """
    if (html is None) == (not serve):
        raise click.UsageError("give one of --html FILE (write a file) or --serve (a live viewer)")
    check_extras(Need("view", "mvreach view"), arm_need(arm_name, urdf))  # named before any planning
    arm = build_arm(lengths, arm_name, urdf, tip)
    if arm is None:
        raise click.UsageError("the viewer needs an arm: --arm NAME, --lengths L1,L2,... or --urdf FILE --tip FRAME")
    if (motion_options["goal"] is None) == (motion_options["goal_hand"] is None):
        raise click.UsageError("give exactly one of --goal (joint angles) or --goal-hand (a hand position)")
    check_output_file(html, "--html")
    options = {flag: motion_options[name] for flag, name in _MOTION_FLAGS.items()}
    motion = plan_motion(options, arm)
    check_motion(motion, options, arm)
    motions: dict[str, Any] = {"mvreach": motion}
    if minimum_jerk:
        motions["minimum jerk"] = minimum_jerk_joint(motion.q[0], motion.q[-1], motion.t)
    if html is not None:
        written = view(motions, arm, html=html, detail=detail)
        click.echo(f"wrote {written} ({written.stat().st_size / 1e6:.1f} MB, {len(motions)} motions)", err=True)
    else:
        view(motions, arm, port=port, detail=detail, block=True)


# mvreach plan's options (all but its output ones), so that both commands parse the motion alike
view_command.params.extend(param for param in plan_command.params if param.name not in _NOT_SHARED)
