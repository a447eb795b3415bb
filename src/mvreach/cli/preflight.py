"""Extras checked before the work: each command names, from its arguments, the extras it will need.

A command calls :func:`check_extras` with what its arguments need (:class:`Need`, e.g. ``--arm panda`` needs
``robots``) before any planning or loading, and :func:`optional_extra` for an output it can leave out (the
figures of ``validate-human``, the Ruckig row of ``compare``): missing, that output is skipped with one line
saying what and which extra adds it. Nothing is imported to check: :func:`mvreach._extras.missing_module`
looks the modules up, so the check takes milliseconds even where the extras are installed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import click

from mvreach._extras import EXTRA_MODULES, MissingExtraError, missing_message, missing_module
from mvreach.arms.names import ROBOT_ARM_NAMES

__all__ = ["ROBOT_ARMS", "RUCKIG", "Need", "arm_need", "check_extras", "optional_extra", "ue_adl_need"]

#: ``--arm`` names whose models come from example-robot-data (the ``robots`` extra); ``human`` is built in.
ROBOT_ARMS = ROBOT_ARM_NAMES


@dataclass(frozen=True)
class Need:
    """An extra that a command's arguments need.

    Parameters
    ----------
    extra : str
        The mvreach extra, a key of :data:`mvreach._extras.EXTRA_MODULES`.
    purpose : str
        What needs it, as the user asked for it, e.g. ``"--arm panda"`` or ``"the PNG figures"``.
    modules : tuple of str, optional
        The modules needed; default all the extra's.
    """

    extra: str
    purpose: str
    modules: tuple[str, ...] | None = None

    def missing(self) -> str | None:
        """The first needed module that is not installed, or None."""
        return missing_module(EXTRA_MODULES[self.extra] if self.modules is None else self.modules)


#: The Ruckig model of ``mvreach compare`` (and of the comparison in ``mvreach reproduce``), left out without it.
RUCKIG = Need("compare", "the Ruckig model of the comparison")


def check_extras(*needs: Need | None) -> None:
    """Raise :class:`~mvreach._extras.MissingExtraError` if any of ``needs`` (None entries ignored) is missing.

    One message names every missing extra and one ``pip install`` line installing just those, e.g.
    ``--arm panda needs pinocchio; --plot needs matplotlib; not installed: pip install 'mvreach[robots,plot]'``.
    """
    missing = [(need, module) for need in needs if need is not None and (module := need.missing()) is not None]
    if not missing:
        return
    if len(missing) == 1:
        need, module = missing[0]
        raise MissingExtraError(missing_message(need.purpose, module, need.extra), name=module)
    parts = "; ".join(f"{need.purpose} needs {module}" for need, module in missing)
    extras = ",".join(dict.fromkeys(need.extra for need, _ in missing))
    raise MissingExtraError(f"{parts}; not installed: pip install 'mvreach[{extras}]'", name=missing[0][1])


def optional_extra(need: Need) -> bool:
    """True if ``need`` is installed; else say in one line on standard error that its output is skipped.

    The line is ``skipped <purpose> (<module> is not installed: pip install 'mvreach[<extra>]')``.
    """
    module = need.missing()
    if module is None:
        return True
    click.echo(f"skipped {need.purpose} ({module} is not installed: pip install 'mvreach[{need.extra}]')", err=True)
    return False


def arm_need(arm_name: str | None, urdf: Path | None) -> Need | None:
    """What the arm options need: ``--arm panda|ur5|human_urdf`` the ``robots`` extra, ``--urdf`` ``urdf``."""
    if arm_name in ROBOT_ARMS:
        return Need("robots", f"--arm {arm_name}")
    if urdf is not None:
        return Need("urdf", "--urdf")
    return None


def ue_adl_need(root: Path | None) -> Need | None:
    """The ``human`` extra if the UE-ADL folder ``root`` has the published layout, whose participants sheet
    ADLinfo.xlsx is read with openpyxl; None otherwise (also for a folder that is no dataset: the command names
    that itself)."""
    if root is None:
        return None
    from mvreach.human.layouts import detect_layout  # optional: the human extra is what this function checks

    try:
        layout = detect_layout(root)
    except FileNotFoundError:
        return None
    if layout.kind != "published" or not layout.participants_file.is_file():
        return None
    return Need("human", f"reading {layout.participants_file}")
