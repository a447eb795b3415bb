"""One arm factory: an arm from a name, link lengths or a URDF file.

The command line (``--arm``, ``--lengths``, ``--urdf``/``--tip``, :func:`mvreach.cli.options.build_arm`) and the
dataset spec (its ``[arm]`` table, :func:`mvreach.dataset.spec.build_arm`) both build their arm here; each
reports a failure in its own terms (an option, a spec field) from the :class:`ArmFieldError` it gets.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from mvreach.arms.names import BUILDABLE_ARM_NAMES, PLANAR_ARM_NAME
from mvreach.arms.planar import PlanarArm
from mvreach.arms.protocols import Arm
from mvreach.arms.robots import load_arm
from mvreach.arms.urdf import UrdfArm

__all__ = ["ArmFieldError", "build_arm"]


class ArmFieldError(Exception):
    """An arm could not be built because of one of the inputs of :func:`build_arm`.

    Parameters
    ----------
    field : {"name", "lengths", "urdf", "tip"}
        The input at fault.
    error : Exception
        What went wrong: the arm's own ``ValueError`` / ``TypeError`` / ``ImportError`` (e.g.
        :class:`~mvreach._extras.MissingExtraError`), or the factory's ``ValueError``. ``str()`` of this
        exception is its message.
    """

    def __init__(self, field: str, error: Exception) -> None:
        super().__init__(str(error))
        self.field = field
        self.error = error


def build_arm(
    name: str | None = None,
    *,
    lengths: ArrayLike | None = None,
    urdf: object = None,
    tip: str | None = None,
    prefix: str = "",
) -> Arm:
    """The arm named ``name``, or the serial chain of the URDF file ``urdf`` up to frame ``tip``.

    Parameters
    ----------
    name : str, optional
        One of :data:`~mvreach.arms.names.BUILDABLE_ARM_NAMES`: ``"planar"`` (a
        :class:`~mvreach.arms.planar.PlanarArm` of ``lengths``) or a name of
        :func:`~mvreach.arms.robots.load_arm`. Not read when ``urdf`` is given.
    lengths : array_like, shape (n,), optional
        Link lengths [m] of the planar arm (anything ``numpy.asarray(lengths, dtype=float)`` reads).
    urdf : str or path-like, optional
        A URDF file (any other value is read as ``str(urdf)``); with ``tip``, the frame of the hand point.
    tip : str, optional
        The tip frame of the ``urdf`` chain.
    prefix : str
        Written before the field names in the factory's own messages (the dataset spec's ``"arm."``).

    Returns
    -------
    Arm

    Raises
    ------
    ArmFieldError
        Naming the field at fault (``field``) and carrying the error (``error``): an unknown name, no such
        ``urdf`` file, no ``tip`` for it, or what the arm's constructor or loader refused (``ValueError``,
        ``TypeError``, ``ImportError`` such as a missing extra).
    """
    if urdf is not None:
        path = Path(urdf) if isinstance(urdf, os.PathLike) else Path(str(urdf))
        if not path.is_file():
            raise ArmFieldError("urdf", ValueError(f"no such file {str(path)!r}"))
        if tip is None:
            raise ArmFieldError("tip", ValueError("a URDF arm needs its tip frame"))
        try:
            return UrdfArm(path, tip=str(tip))
        except (ValueError, TypeError, ImportError) as error:
            raise ArmFieldError("urdf", error) from error
    if name not in BUILDABLE_ARM_NAMES:
        choices = ", ".join(BUILDABLE_ARM_NAMES)
        raise ArmFieldError("name", ValueError(f"unknown arm {name!r}: choose one of {choices} or give {prefix}urdf"))
    if name == PLANAR_ARM_NAME:
        try:
            return PlanarArm(np.asarray(lengths, dtype=float))
        except (ValueError, TypeError) as error:
            raise ArmFieldError("lengths", error) from error
    try:
        return load_arm(str(name))
    except (ValueError, TypeError, ImportError) as error:
        raise ArmFieldError("name", error) from error
