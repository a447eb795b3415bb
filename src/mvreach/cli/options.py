"""Option parsing shared by the commands: numbers, output paths and the arm."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import click
import numpy as np

from mvreach.arms.factory import ArmFieldError
from mvreach.arms.factory import build_arm as make_arm
from mvreach.arms.names import PLANAR_ARM_NAME
from mvreach.arms.protocols import Arm


def parse_numbers(text: str | None, name: str, allow_inf: bool = False) -> Any:
    """Comma- or space-separated finite numbers, e.g. ``"0, 1.5"`` (``inf`` too with ``allow_inf``).

    Parameters
    ----------
    text : str or None
        The option's value as typed; None (not given) stays None.
    name : str
        The option, e.g. ``"--start"``, named by the error.
    allow_inf : bool
        Accept ``inf`` (no limit).

    Returns
    -------
    numpy.ndarray of shape (k,) or None
        The numbers.
    """
    if text is None:
        return None
    parts = [part for part in text.replace(",", " ").split() if part]
    try:
        values = np.array([float(part) for part in parts])
    except ValueError:
        message = f"expected numbers separated by commas, got {text!r}"
        raise click.BadParameter(message, param_hint=name) from None
    if values.size == 0:
        raise click.BadParameter("expected at least one number", param_hint=name)
    if np.isnan(values).any() or not allow_inf and np.isinf(values).any():
        accepted = "numbers or inf (no limit)" if allow_inf else "finite numbers"
        raise click.BadParameter(f"expected {accepted}, got {text!r}", param_hint=name)
    return values


def scalar_or_array(values: Any) -> Any:
    """One parsed number as a float (shared by every joint), several as the array, None as None."""
    return float(values[0]) if values is not None and values.size == 1 else values


def bounded(values: Any, name: str, bound: float, unit: str) -> Any:
    """``values`` (or None), refused naming option ``name`` if some magnitude exceeds ``bound`` [``unit``]."""
    if values is not None and np.abs(values).max() > bound:
        raise click.BadParameter(
            f"values must lie within +-{bound:g} {unit}, got {np.abs(values).max():g}", param_hint=name
        )
    return values


def one_number(text: str, name: str, positive: bool = False) -> float:
    """Exactly one finite number (> 0 with ``positive``) from the value ``text`` of option ``name``."""
    values = parse_numbers(text, name)
    if values.size != 1 or positive and values[0] <= 0.0:
        raise click.BadParameter(f"expected one number{' > 0' if positive else ''}, got {text!r}", param_hint=name)
    return float(values[0])


class FiniteFloat(click.FloatRange):
    """A finite float in a range (click's FloatRange lets nan and inf through)."""

    name = "float"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        number = click.FLOAT.convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number.", param, ctx)
        return super().convert(number, param, ctx)


def check_output_file(path: Path | None, option: str) -> None:
    """Refuse, before any work, an output file that cannot be written: its folder must exist and be writable."""
    if path is None:
        return
    folder = path.parent
    if path.is_dir():
        raise click.BadParameter(f"{path} is a folder; give a file name", param_hint=option)
    if not folder.is_dir():
        reason = "is not a folder" if folder.exists() else "does not exist (create it first)"
        raise click.BadParameter(f"cannot write {path}: folder {folder} {reason}", param_hint=option)
    if not os.access(folder, os.W_OK | os.X_OK) or path.exists() and not os.access(path, os.W_OK):
        raise click.BadParameter(f"cannot write {path}: permission denied", param_hint=option)
    check_outside_package(path, option)


def check_output_folder(path: Path, option: str) -> None:
    """Refuse, before any work, an output folder that cannot be created or written (it is created later)."""
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise click.BadParameter(f"cannot write into {path}: {existing} is a file, not a folder", param_hint=option)
    if not os.access(existing, os.W_OK | os.X_OK):
        raise click.BadParameter(f"cannot write into {path}: permission denied on {existing}", param_hint=option)
    check_outside_package(path, option)


def package_folder() -> Path:
    """The folder of the installed ``mvreach`` package (resolved): the parent of this ``cli`` package."""
    return Path(__file__).resolve().parents[1]


def check_outside_package(path: Path, option: str) -> None:
    """Refuse an output path inside the installed package: the command line never writes there."""
    if path.resolve().is_relative_to(package_folder()):
        raise click.BadParameter(
            f"{path} is inside the installed mvreach package ({package_folder()}), which the command line never "
            "writes into; give a path elsewhere",
            param_hint=option,
        )


def build_arm(lengths: str | None, arm_name: str | None, urdf: Path | None, tip: str | None) -> Arm | None:
    """The arm chosen by ``--lengths``, ``--arm`` or ``--urdf``/``--tip`` (at most one), or None.

    Built by the one arm factory, :func:`mvreach.arms.factory.build_arm`; what it refuses is raised as the arm
    raised it (``ValueError``, ``TypeError``, a missing extra).
    """
    chosen = [flag for flag, value in (("--lengths", lengths), ("--arm", arm_name), ("--urdf", urdf)) if value]
    if len(chosen) > 1:
        raise click.UsageError(f"choose one arm, got {' and '.join(chosen)}")
    if tip is not None and urdf is None:
        raise click.UsageError("--tip needs --urdf")
    if urdf is not None and tip is None:
        raise click.UsageError("--urdf needs --tip FRAME, the frame of the hand point")
    if lengths is None and arm_name is None and urdf is None:
        return None
    if lengths is not None:
        arm_name = PLANAR_ARM_NAME
    try:
        return make_arm(arm_name, lengths=parse_numbers(lengths, "--lengths"), urdf=urdf, tip=tip)
    except ArmFieldError as failure:
        raise failure.error from None
