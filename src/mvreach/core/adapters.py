"""Adapters that layers above the core provide to the core's result types.

The core imports nothing above it (docs/architecture.md), so a method of a core type that needs an upper layer
calls the adapter registered here instead: :meth:`mvreach.core.motion.Motion.plot` calls :data:`plot_motion`,
which the facade (``mvreach/__init__.py``) sets at ``import mvreach`` to a function that imports the plotting
layer (:func:`mvreach.plotting.motion.plot_motion`, the ``plot`` extra) on first use. Every import of the
package runs the facade first, so the adapter is there whichever module a user imports. This module imports
nothing, so registering costs nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: Draws a single :class:`~mvreach.core.motion.Motion`: ``plot_motion(motion, title=None) -> Figure``.
plot_motion: Callable[..., Any] | None = None


def register_plot(function: Callable[..., Any]) -> None:
    """Make ``function(motion, title=None)`` the drawing of :meth:`mvreach.core.motion.Motion.plot`."""
    global plot_motion
    plot_motion = function
