"""The one classical fourth-order Runge-Kutta step of the core, compiled with numba.

Every integration of the core takes this step: the Riccati systems of the universal curves
(:mod:`mvreach.core.universal`) and of a motion's own nodes, and the closed-loop motions
(:mod:`mvreach.core.profile`). Their right-hand sides are in :mod:`mvreach.core.riccati`.

The state is a tuple of floats, so that the compiled step keeps it in registers (a motion integrates its
joints side by side, one step each per node; arrays would go through memory). A right-hand side is a
compiled function ``rhs(y, at, args) -> dy/dx`` (a tuple as long as ``y``): ``at`` is the stage's argument,
given for the start, the middle and the end of the step (the time, or coefficients interpolated there), and
``args`` the constant parameters.
"""

from __future__ import annotations

import numba as nb
from numba.cpython.unsafe.tuple import tuple_setitem


@nb.njit(cache=True, inline="always")
def _shifted(y, a, k):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The tuple ``y + a k``."""
    out = y
    for c in range(len(y)):
        out = tuple_setitem(out, c, y[c] + a * k[c])  # type: ignore[call-arg]  # numba intrinsic
    return out


@nb.njit(cache=True, inline="always")
def _combined(y, a, k1, k2, k3, k4):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The tuple ``y + a (k1 + 2 k2 + 2 k3 + k4)``."""
    out = y
    for c in range(len(y)):
        out = tuple_setitem(out, c, y[c] + a * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]))  # type: ignore[call-arg]
    return out


@nb.njit(cache=True, inline="always")
def rk4_step(rhs, y, h, start, middle, end, args):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """One classical RK4 step of length ``h`` from the state ``y`` (a tuple of floats); returns the new state.

    ``rhs(y, at, args)`` is evaluated with ``at = start`` at the start of the step, ``middle`` at its two
    midpoint stages and ``end`` at its end (see the module docstring). Global error O(h^4).
    """
    k1 = rhs(y, start, args)
    k2 = rhs(_shifted(y, 0.5 * h, k1), middle, args)
    k3 = rhs(_shifted(y, 0.5 * h, k2), middle, args)
    k4 = rhs(_shifted(y, h, k3), end, args)
    return _combined(y, h / 6.0, k1, k2, k3, k4)
