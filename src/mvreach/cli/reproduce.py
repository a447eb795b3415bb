"""``mvreach reproduce``: redo every experiment of the paper into a report folder."""

from __future__ import annotations

from pathlib import Path

import click

from mvreach.cli.errors import library_errors
from mvreach.cli.options import check_output_folder
from mvreach.cli.preflight import RUCKIG, Need, check_extras, optional_extra
from mvreach.cli.sigma_table import REFIT_TIME


@click.command("reproduce")
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("report"),
    show_default=True,
    help="Directory for report.md, the PNG figures and metrics.json.",
)
@click.option(
    "--refit",
    is_flag=True,
    help=f"Refit the sigma table first (into OUT/sigma_table.json; {REFIT_TIME}) instead of using the shipped one.",
)
@click.option("--quiet", is_flag=True, help="No progress bar.")
@library_errors("reproduce")
def reproduce_command(out: Path, refit: bool, quiet: bool) -> None:
    """Redo every experiment of the paper (sections 2-4) into OUT/report.md with figures and metrics.json.

    Gain profiles (Fig. 1), the sigma table (Fig. 3), planar reaches (Figs. 6-8), Fitts' law (Figs. 9, 14b)
    and 7-DOF reaches (Figs. 12, 14a), each claim of the paper next to the number measured here.
    """
    check_extras(Need("plot", "mvreach reproduce (the report's figures)"))  # before the imports
    optional_extra(RUCKIG)
    from mvreach.experiments.reproduce import reproduce as run  # optional: the plot extra, checked first

    check_output_folder(out, "--out")
    if refit:
        from mvreach import sigma  # optional: the plot extra, checked first
        from mvreach.experiments.sigma_table_fit import regenerate_table  # optional: the plot extra, checked first

        out.mkdir(parents=True, exist_ok=True)
        regenerate_table(out / "sigma_table.json", progress=not quiet)
        sigma.use_table(out / "sigma_table.json")
    run(out, progress=not quiet)
    click.echo(f"wrote {out / 'report.md'} and {out / 'metrics.json'}", err=True)
