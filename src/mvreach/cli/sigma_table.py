"""``mvreach sigma-table``: refit the variance-scale-factor table of the paper's Fig. 3."""

from __future__ import annotations

from pathlib import Path

import click

from mvreach.cli.errors import library_errors
from mvreach.cli.options import check_output_file
from mvreach.cli.preflight import Need, check_extras
from mvreach.experiments import sigma_table_fit

#: How long a refit takes, in the help texts: in words, since a number would drift (the measured time is in
#: docs/measured.json, written by ``make measured``, and shown in docs/getting_started.md).
REFIT_TIME = "the slowest of the paper's experiments: a search over a lattice of sigmas for every cell of the table"
#: Where ``mvreach sigma-table`` writes without ``-o``: this name in the current folder (never the package).
DEFAULT_OUTPUT = Path("sigma_table.json")


@click.command("sigma-table")
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    default=DEFAULT_OUTPUT,
    show_default=True,
    help="Where to write the table (JSON); without -o, sigma_table.json in the current folder. The table shipped "
    "inside the installed package is never overwritten (use the file with mvreach.sigma.use_table).",
)
@click.option("--plot", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also write the polar plot of Fig. 3 as PNG.")  # fmt: skip
@click.option("--quiet", is_flag=True, help="No progress bar.")
@library_errors("sigma-table")
def sigma_table_command(output: Path, plot: Path | None, quiet: bool) -> None:
    """Refit the variance-scale-factor table of the paper's Fig. 3 (section 2.4) into a JSON file.

    Two-link arm, L1 = L2 = 0.35 m, q2(0) from 0.6 to 2.6 rad, goals every 5 degrees on a 0.5 rad circle,
    t_f = 0.8 s, sigma in (0, 0.5], minimizing J = w1 J_traj + w2 J_vel. See mvreach.experiments.sigma_table_fit for the
    choices the paper leaves open. It is {refit_time}.
    """
    check_extras(Need("plot", "--plot") if plot is not None else None)  # before the work
    check_output_file(output, "--output")
    check_output_file(plot, "--plot")
    table = sigma_table_fit.regenerate_table(output, progress=not quiet)
    click.echo(f"wrote {output}", err=True)
    if plot is not None:
        from mvreach.plotting.sigma import plot_sigma_table  # optional: the plot extra (matplotlib)

        plot_sigma_table(table).savefig(plot, dpi=110, format="png")
        click.echo(f"wrote {plot}", err=True)


sigma_table_command.help = (sigma_table_command.help or "").replace("{refit_time}", REFIT_TIME)
