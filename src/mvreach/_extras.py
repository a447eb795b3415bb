"""Optional dependencies: import them where they are used, with one clear line naming the extra when missing."""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Sequence
from types import ModuleType

__all__ = [
    "EXTRA_MODULES",
    "MissingExtraError",
    "extra_for",
    "missing_message",
    "missing_module",
    "require",
    "require_installed",
]

#: The top-level modules mvreach imports from each extra (pyproject.toml's optional dependencies), in the order
#: they are checked: an extra is installed when all of them are.
EXTRA_MODULES: dict[str, tuple[str, ...]] = {
    "urdf": ("pinocchio",),
    "robots": ("pinocchio", "example_robot_data"),
    "plot": ("matplotlib",),
    "human": ("openpyxl",),
    "compare": ("ruckig",),
    "sim": ("mujoco",),
    "view": ("viser", "trimesh"),
    "ros": ("rosbags",),
    "ros2": ("rclpy",),  # and the message packages of ROS 2 that come with it
    "dataset": ("distributed", "pyarrow"),  # and zarr for format = "zarr" shards
}
#: Other top-level modules an extra installs that mvreach imports (for :func:`extra_for`).
_ALSO_INSTALLED_BY: dict[str, str] = {"dask": "dataset", "pandas": "dataset", "zarr": "dataset", "collada": "view"}


class MissingExtraError(ImportError):
    """An optional dependency is not installed; the message names the extra that installs it."""


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module``, or raise :class:`MissingExtraError` saying ``purpose needs it: pip install 'mvreach[extra]'``.

    Parameters
    ----------
    module : str
        Module to import, e.g. ``"pinocchio"``.
    extra : str
        The mvreach extra that installs it, e.g. ``"urdf"``.
    purpose : str
        What needs it, e.g. ``"URDF arms"``.

    Examples
    --------
    >>> require("math", "none", "arithmetic").sqrt(4.0)
    2.0
    >>> require("no_such_module_here", "plot", "plotting")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mvreach._extras.MissingExtraError: plotting needs no_such_module_here, which is not installed: pip install ...
    """
    try:
        return importlib.import_module(module)
    except ImportError as error:
        if error.name is not None and error.name != module and not module.startswith(error.name + "."):
            raise  # the module is there but one of its own imports failed: show that
        raise MissingExtraError(missing_message(purpose, module, extra), name=module) from None


def missing_message(purpose: str, module: str, extra: str) -> str:
    """The one line of a missing extra: ``"<purpose> needs <module>, which is not installed: pip install ..."``."""
    return f"{purpose} needs {module}, which is not installed: pip install 'mvreach[{extra}]'"


def missing_module(modules: Sequence[str]) -> str | None:
    """The first of ``modules`` (top-level names) that is not installed, or None; found without importing any.

    A module hidden by an import hook (a meta-path finder raising ``ImportError``, ``sys.modules[name] = None``)
    counts as missing.

    Examples
    --------
    >>> missing_module(["math", "no_such_module_here"])
    'no_such_module_here'
    """
    for module in modules:
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):  # ValueError: in sys.modules without a spec (a stub)
            found = False
        if not found:
            return module
    return None


def require_installed(extra: str, purpose: str, modules: Sequence[str] | None = None) -> None:
    """Raise :class:`MissingExtraError` (the message of :func:`require`) unless ``extra``'s modules are installed.

    Cheap (nothing is imported), so commands call it before their work.

    Parameters
    ----------
    extra : str
        The mvreach extra, a key of :data:`EXTRA_MODULES`.
    purpose : str
        What needs it, e.g. ``"--arm panda"``.
    modules : sequence of str, optional
        The modules needed; default all of ``EXTRA_MODULES[extra]``.

    Examples
    --------
    >>> require_installed("plot", "figures", modules=["math"])
    >>> require_installed("plot", "figures", modules=["no_such_module_here"])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mvreach._extras.MissingExtraError: figures needs no_such_module_here, which is not installed: pip install ...
    """
    module = missing_module(EXTRA_MODULES[extra] if modules is None else modules)
    if module is not None:
        raise MissingExtraError(missing_message(purpose, module, extra), name=module)


def extra_for(module: str | None) -> str | None:
    """The smallest extra that installs ``module`` (or its top-level package), or None if no extra does.

    Examples
    --------
    >>> extra_for("matplotlib.pyplot"), extra_for("pinocchio"), extra_for("numpy")
    ('plot', 'urdf', None)
    """
    top = (module or "").partition(".")[0]
    chosen = [extra for extra, modules in EXTRA_MODULES.items() if top in modules]
    if chosen:
        return min(chosen, key=lambda extra: len(EXTRA_MODULES[extra]))
    return _ALSO_INSTALLED_BY.get(top)
