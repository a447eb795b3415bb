"""How the command line reports problems: one line per error or warning, naming options, never a traceback.

The library names its Python parameters in its messages (``"goal_hand needs arm= ..."``, ``"fmt: cannot
tell ..."``); a user of the command line typed options. :data:`OPTION_NAMES` (and, per command,
:data:`COMMAND_OPTIONS`) is the one table that maps the one to the other, and :func:`option_message` rewrites a
library message with it. :func:`library_errors` wraps every command: ``ValueError`` / ``TypeError`` / ``OSError``
become ``error: <message>`` with exit code 1, a missing optional dependency
(:class:`mvreach._extras.MissingExtraError`) too, anything else is reported as an internal error with its type
(``MVREACH_TRACEBACK=1`` re-raises it, with the traceback), and every warning is one line
``warning: <Category>: <message>`` on standard error, without the library's source line.
"""

from __future__ import annotations

import functools
import os
import re
import sys
import warnings
from collections.abc import Callable, Collection, Iterator, Mapping
from contextlib import contextmanager
from typing import IO, Any

import click

from mvreach._extras import MissingExtraError, extra_for

#: The option of each library parameter name, for every command (``arm`` is whichever option chose the arm).
OPTION_NAMES: dict[str, str] = {
    "start": "--start",
    "goal": "--goal",
    "goal_hand": "--goal-hand",
    "target_position": "--goal-hand",
    "duration": "--duration",
    "shape_duration": "--shape-duration",
    "timing": "--timing",
    "sigma": "--sigma",
    "weights": "--weights",
    "settle": "--settle",
    "lag": "--lag",
    "preset": "--preset",
    "name_or_path": "--preset",
    "rate": "--rate",
    "aim": "--aim",
    "max_velocity": "--max-velocity",
    "max_acceleration": "--max-acceleration",
    "max_jerk": "--max-jerk",
    "arm": "--arm/--lengths/--urdf",
    "lengths": "--lengths",
    "urdf": "--urdf",
    "tip": "--tip",
    "fmt": "--format",
    "path": "--output",
}
#: Parameter names that mean another option in one command (keyed by the command's name).
COMMAND_OPTIONS: dict[str, dict[str, str]] = {
    "fit-preset": {"path": "--out", "evaluations": "--evaluations", "fixed": "--fix", "name_or_path": "--base"},
    "validate-human": {
        "path": "--out",
        "limit": "--limit",
        "preset_folds": "--preset-folds",
        "natural_durations": "--natural-duration",
        "with_orientation": "--with-orientation",
    },
    "reproduce": {"path": "--out"},
    "sigma-table": {"path": "--output"},
}
#: Words after a leading parameter name that show it is the parameter, not the English word ("sigma table").
_NOT_A_PARAMETER = ("table",)
_IDENTIFIER = r"[A-Za-z_][A-Za-z0-9_]*"


def option_message(
    message: str, options: Mapping[str, str] | None = None, available: Collection[str] | None = None
) -> str:
    """``message`` with the library's parameter names replaced by the options of :data:`OPTION_NAMES`.

    Rewritten are: a parameter name that opens the message (``"weights must ..."``, ``"fmt: ..."``, also
    ``"start and goal ..."``), a keyword form anywhere (``"arm="``, ``"sigma='auto'"`` -> ``"--sigma auto"``,
    ``"settle=0.3"`` -> ``"--settle 0.3"``, ``"duration=None"`` -> ``"no --duration"``),
    a comparison (``"lag > 0"``), an instruction (``"pass sigma"``) and any name with an underscore
    (``goal_hand``), which cannot be an English word. Other occurrences of short names (``"the goal"``) stay.

    Parameters
    ----------
    message : str
        A library error message.
    options : mapping of str to str, optional
        Parameter name -> option, overriding :data:`OPTION_NAMES` (a command's own names).
    available : collection of str, optional
        The options the command has (``"--out"``, ...): a name whose option is not among them stays as it is,
        so that a message never names an option the command lacks. None: every option of the table.

    Returns
    -------
    str
        The message in the words of the command line.

    Examples
    --------
    >>> option_message("goal_hand needs arm= to solve the inverse kinematics")
    '--goal-hand needs --arm/--lengths/--urdf to solve the inverse kinematics'
    >>> option_message("fmt: cannot tell the format")
    '--format: cannot tell the format'
    >>> option_message("sigma table: 1 start outside")
    'sigma table: 1 start outside'
    >>> option_message("path starts and ends at the same point", available=["--out", "--arm"])
    'path starts and ends at the same point'
    >>> option_message("arm= has no hand", available=["--arm", "--urdf"])
    '--arm/--urdf has no hand'
    >>> option_message("plan it with duration=None, shape_duration=0.6, settle=0.3")
    'plan it with no --duration, --shape-duration 0.6, --settle 0.3'
    """
    table = {**OPTION_NAMES, **(options or {})}
    if available is not None:
        present = set(available)
        table = {
            name: "/".join(part for part in option.split("/") if part in present) for name, option in table.items()
        }
        table = {name: option for name, option in table.items() if option}

    def keyword(match: re.Match[str]) -> str:
        name, value = match.group("name"), match.group("value") or match.group("plain")
        if name not in table:
            return match.group(0)
        if value == "None":  # duration=None: the option left out
            return f"no {table[name]}"
        return table[name] + (f" {value}" if value else "")

    number = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w.])"
    text = re.sub(
        rf"\b(?P<name>{_IDENTIFIER})=(?!=)(?:'(?P<value>[^']*)'|(?P<plain>None\b|{number}))?", keyword, message
    )

    def leading(match: re.Match[str]) -> str:
        names = [part.strip() for part in match.group(0).split(" and ")]
        return " and ".join(table.get(name, name) for name in names)

    head = re.match(rf"(?:{_IDENTIFIER} and )?{_IDENTIFIER}(?=[\s:\[(.,]|$)", text)
    if head is not None:
        words = [part.strip() for part in head.group(0).split(" and ")]
        following = text[head.end() :].split(maxsplit=1)
        if all(word in table for word in words) and (
            not following or following[0].rstrip(":,.") not in _NOT_A_PARAMETER
        ):
            text = leading(head) + text[head.end() :]
    text = re.sub(
        rf"\b(?P<verb>[Pp]ass|[Gg]ive|[Ss]et) (?P<name>{_IDENTIFIER})\b",
        lambda match: f"{match.group('verb')} {table.get(match.group('name'), match.group('name'))}",
        text,
    )
    text = re.sub(
        rf"\b(?P<name>{_IDENTIFIER}) (?=(?:>|<|>=|<=) )",
        lambda match: table.get(match.group("name"), match.group("name")) + " ",
        text,
    )
    return re.sub(
        rf"(?<![-\w.])(?P<name>{_IDENTIFIER})\b",
        lambda match: table[match.group("name")] if "_" in match.group("name") and match.group("name") in table
        else match.group(0),
        text,
    )  # fmt: skip


def one_line(text: str) -> str:
    """``text`` with its line breaks (and the indentation after them) folded into single spaces."""
    return " ".join(part.strip() for part in text.splitlines() if part.strip())


class CommandError(click.ClickException):
    """A failed command, shown as ``error: <message>`` on standard error with exit code 1."""

    def show(self, file: IO[Any] | None = None) -> None:
        click.echo(f"error: {one_line(self.format_message())}", file=file or sys.stderr)


def show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: IO[str] | None = None,
    line: str | None = None,
) -> None:
    """A :func:`warnings.showwarning` that prints ``warning: <Category>: <message>`` as one line on standard
    error: no file name, line number or source line of the library."""
    click.echo(f"warning: {category.__name__}: {one_line(str(message))}", err=True)


@contextmanager
def one_line_warnings() -> Iterator[None]:
    """Show every warning raised inside as one line (:func:`show_warning`), restoring the previous hook after."""
    with warnings.catch_warnings():
        warnings.showwarning = show_warning
        yield


def _command_options() -> set[str] | None:
    """The option strings of the click command being run (``{"--out", "-o", ...}``), None outside click."""
    context = click.get_current_context(silent=True)
    if context is None:
        return None
    return {option for parameter in context.command.params for option in parameter.opts}


def library_errors(command: str | None = None) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorate a command so that its exceptions end it with one line and its warnings are one line each.

    Parameters
    ----------
    command : str, optional
        The command's name, choosing its entries of :data:`COMMAND_OPTIONS` for :func:`option_message`.

    Returns
    -------
    callable
        The decorator.
    """
    options = COMMAND_OPTIONS.get(command or "", {})

    def decorate(function: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(function)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            with one_line_warnings():
                try:
                    return function(*args, **kwargs)
                except (click.ClickException, click.exceptions.Exit, click.exceptions.Abort):
                    raise
                except ImportError as error:  # MissingExtraError (mvreach._extras or human.layouts) and kin
                    message = str(error) or type(error).__name__
                    if not isinstance(error, MissingExtraError) and "pip install" not in message:
                        extra = extra_for(error.name)
                        message += (
                            f" (an optional dependency is missing: pip install 'mvreach[{extra}]')"
                            if extra is not None
                            else " (an optional dependency is missing: pip install 'mvreach[all]' installs all)"
                        )
                    raise CommandError(message) from error
                except (ValueError, TypeError) as error:
                    message = option_message(str(error) or type(error).__name__, options, _command_options())
                    raise CommandError(message) from error
                except OSError as error:
                    raise CommandError(str(error) or type(error).__name__) from error
                except Exception as error:
                    if os.environ.get("MVREACH_TRACEBACK") == "1":
                        raise
                    kind = "out of memory: " if isinstance(error, MemoryError) else ""
                    raise CommandError(
                        f"internal error, {kind}{type(error).__name__}: {error} (a defect of mvreach: please report "
                        "it with the command line; MVREACH_TRACEBACK=1 shows the traceback)"
                    ) from error

        return wrapper

    return decorate
