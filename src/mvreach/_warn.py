"""Warnings that point at the user's line: the first caller outside the mvreach package, not mvreach's own code.

``warnings.warn(..., stacklevel=k)`` with a fixed ``k`` points inside the library whenever the warning is raised
at another depth (``sigma="auto"`` through ``reach``, a batch, the 7-DOF mapping), and the source line shown is
then the library's, which reads as an error in mvreach. :func:`warn` counts the frames instead.
"""

from __future__ import annotations

import functools
import os
import sys
import warnings

__all__ = ["warn"]

#: The folder of the mvreach package, with a trailing separator (frames whose file is below it are mvreach's).
PACKAGE_FOLDER = os.path.dirname(os.path.abspath(__file__)) + os.sep


@functools.lru_cache(maxsize=1024)
def _is_mvreach(filename: str) -> bool:
    """Whether the code file ``filename`` (a frame's ``co_filename``) lies in the package; remembered per name, as
    ``os.path.abspath`` of every frame was most of a warning's cost (a frame's file name does not change)."""
    return os.path.abspath(filename).startswith(PACKAGE_FOLDER)


def caller_stacklevel() -> int:
    """The ``stacklevel`` for a ``warnings.warn`` called by :func:`warn` that names the first frame outside mvreach.

    Frames are counted from :func:`warn`'s own (level 1). If every frame is mvreach's (a script inside the
    package), the outermost one is named.
    """
    frame = sys._getframe(2)  # the caller of warn(): mvreach code
    level = 2
    while frame.f_back is not None and _is_mvreach(frame.f_code.co_filename):
        frame = frame.f_back
        level += 1
    return level


def warn(message: str, category: type[Warning] = UserWarning) -> None:
    """``warnings.warn(message, category)`` attributed to the user's code: the first calling frame outside the
    mvreach package (its file and line are what Python shows, and what warning filters by module match).

    Parameters
    ----------
    message : str
        The warning's text.
    category : type of Warning
        Its class, e.g. :class:`mvreach.sigma.SigmaRangeWarning`.
    """
    warnings.warn(message, category, stacklevel=caller_stacklevel())
