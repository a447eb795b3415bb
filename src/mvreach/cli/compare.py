"""``mvreach compare``: every comparison model on every movement set, into OUT/compare.json, compare.md and PNGs."""

from __future__ import annotations

from pathlib import Path

import click

from mvreach.cli.errors import library_errors
from mvreach.cli.options import check_output_folder, parse_numbers
from mvreach.cli.preflight import RUCKIG, Need, check_extras, optional_extra, ue_adl_need


@click.command("compare")
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("compare"),
    show_default=True,
    help="Directory for compare.json, compare.md and the PNG figures.",
)
@click.option("--repeats", type=click.IntRange(1), default=3, show_default=True,
              help="Plans per model and movement; the runtime is their median.")  # fmt: skip
@click.option(
    "--ue-adl",
    "ue_adl",
    type=click.Path(exists=True, file_okay=False, path_type=Path),
    default=None,
    help="A UE-ADL folder (either layout): adds the 7-DOF set of its first repetitions, recorded humans as a row.",
)
@click.option("--max-velocity", default="1.5", show_default=True,
              help="Joint speed limit(s) [rad/s] of the limits table: one number or one per joint.")  # fmt: skip
@click.option("--max-acceleration", default="10", show_default=True,
              help="Joint acceleration limit(s) [rad/s^2] of the limits table.")  # fmt: skip
@click.option("--max-jerk", default="400", show_default=True,
              help="Joint jerk limit(s) [rad/s^3] of the limits table.")  # fmt: skip
@click.option("--quiet", is_flag=True, help="No progress bar.")
@library_errors("compare")
def compare_command(
    out: Path,
    repeats: int,
    ue_adl: Path | None,
    max_velocity: str,
    max_acceleration: str,
    max_jerk: str,
    quiet: bool,
) -> None:
    """Compare mvreach with minimum jerk, Ruckig, iLQG and Harris-Wolpert on the same movements.

    Todorov & Li's eight centre-out reaches and the paper's planar layout; straightness, peak time, peak / mean
    speed, squared jerk, endpoint error and variance, runtime; the table names the measures where mvreach loses.
    Then, under the same joint limits (--max-velocity, --max-acceleration, --max-jerk), mvreach's natural motion
    (no duration given: the shape kept, its time stretched to the limits) beside Ruckig's time-optimal one: the
    whole duration of each (mvreach's movement plus settling) and the same shape measures.
    """
    check_extras(ue_adl_need(ue_adl))  # before the imports
    figures = optional_extra(Need("plot", "the PNG figures"))
    optional_extra(RUCKIG)
    from mvreach.evaluation.limits_comparison import Limits  # optional: the compare extra, checked first
    from mvreach.evaluation.model_comparison import run_comparison  # optional: the compare extra, checked first

    limits = Limits(
        *(
            _limit(text, flag)
            for text, flag in ((max_velocity, "--max-velocity"), (max_acceleration, "--max-acceleration"),
                               (max_jerk, "--max-jerk"))
        )
    )  # fmt: skip
    check_output_folder(out, "--out")
    result = run_comparison(out, repeats=repeats, progress=not quiet, figures=figures, ue_adl=ue_adl, limits=limits)
    for set_name, notes in result.skipped.items():  # the rule of validate-human: mvreach.human.usable
        click.echo(f"skipped {len(notes)} {set_name} trial(s), not usable (see compare.md): {notes[0]}", err=True)
    click.echo(f"wrote {', '.join(str(path) for path in result.files)}", err=True)


def _limit(text: str, flag: str) -> float | tuple[float, ...]:
    """One limit option: finite positive numbers, one (every joint) or one per joint; refused naming ``flag``."""
    values = parse_numbers(text, flag)
    if (values <= 0.0).any():
        raise click.BadParameter(f"expected positive numbers, got {text!r}", param_hint=flag)
    return float(values[0]) if values.size == 1 else tuple(float(v) for v in values)
