"""The ``mvreach`` command line: plan motions, refit the sigma table, reproduce the paper, compare with people.

One module per command group: :mod:`~mvreach.cli.plan` (``plan``), :mod:`~mvreach.cli.sigma_table`
(``sigma-table``), :mod:`~mvreach.cli.reproduce` (``reproduce``), :mod:`~mvreach.cli.human`
(``validate-human``, ``fit-preset``); :mod:`~mvreach.cli.options` parses shared options and
:mod:`~mvreach.cli.errors` reports problems.

Every command checks its output paths before any long work: a file's folder must exist (and be writable), a
folder given with ``--out`` is created with its parents, and nothing is ever written inside the installed
package. Errors end the command with one line ``error: ...`` on standard error naming the options (the
library's parameter names are translated, :data:`mvreach.cli.errors.OPTION_NAMES`) and exit code 1, usage
errors with exit code 2, never a traceback (``MVREACH_TRACEBACK=1`` re-raises an internal error, with the
traceback). Warnings print as one line each, ``warning: <Category>: <message>``.
"""

from __future__ import annotations

import sys

import click

from mvreach._version import __version__
from mvreach.cli.compare import compare_command
from mvreach.cli.dataset import dataset_command
from mvreach.cli.human import fit_preset_command, validate_human_command
from mvreach.cli.plan import MAX_SAMPLES, plan_command
from mvreach.cli.reproduce import reproduce_command
from mvreach.cli.ros import ros_group
from mvreach.cli.sigma_table import sigma_table_command
from mvreach.cli.view import view_command

__all__ = ["MAX_SAMPLES", "main"]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="mvreach")
def main() -> None:
    """mvreach: human-like arm motions from the minimum-variance feedback law of Kim, Jang & Park (2014).

    Plan a motion with `mvreach plan`; see `mvreach COMMAND --help` for each command. Output files need an
    existing folder; output folders (--out DIR) are created; nothing is written inside the installed package.
    Errors are one line naming the option (set MVREACH_TRACEBACK=1 for the traceback of an internal error).
    """


for _command in (plan_command, sigma_table_command, reproduce_command, validate_human_command, fit_preset_command):
    main.add_command(_command)
main.add_command(view_command)
main.add_command(compare_command)
main.add_command(dataset_command)
main.add_command(ros_group)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
