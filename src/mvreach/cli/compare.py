"""``mvreach compare``: every comparison model on every movement set, into OUT/compare.json, compare.md and PNGs."""

from __future__ import annotations

from pathlib import Path

import click

from mvreach.cli.errors import library_errors
from mvreach.cli.options import check_output_folder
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
@click.option("--quiet", is_flag=True, help="No progress bar.")
@library_errors("compare")
def compare_command(out: Path, repeats: int, ue_adl: Path | None, quiet: bool) -> None:
    """Compare mvreach with minimum jerk, Ruckig, iLQG and Harris-Wolpert on the same movements.

    Todorov & Li's eight centre-out reaches and the paper's planar layout; straightness, peak time, peak / mean
    speed, squared jerk, endpoint error and variance, runtime; the table names the measures where mvreach loses.
    """
    check_extras(ue_adl_need(ue_adl))  # before the imports
    figures = optional_extra(Need("plot", "the PNG figures"))
    optional_extra(RUCKIG)
    from mvreach.evaluation.model_comparison import run_comparison  # optional: the compare extra, checked first

    check_output_folder(out, "--out")
    result = run_comparison(out, repeats=repeats, progress=not quiet, figures=figures, ue_adl=ue_adl)
    for set_name, notes in result.skipped.items():  # the rule of validate-human: mvreach.human.usable
        click.echo(f"skipped {len(notes)} {set_name} trial(s), not usable (see compare.md): {notes[0]}", err=True)
    click.echo(f"wrote {', '.join(str(path) for path in result.files)}", err=True)
