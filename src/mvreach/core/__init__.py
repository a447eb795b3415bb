"""The method in joint space; it knows no arms.

Pipeline: :mod:`~mvreach.core.weights` (the cost D) -> :mod:`~mvreach.core.gains` (backward Riccati, eqs. 45-56,
through the universal profile of :mod:`~mvreach.core.profile` / :mod:`~mvreach.core.universal`) ->
:mod:`~mvreach.core.law` (the feedback law, eq. 44) -> :mod:`~mvreach.core.rollout` (the noise-free closed-loop
motion with settling phase, :mod:`~mvreach.core.settle`, sampled by :mod:`~mvreach.core.sampling`) ->
:class:`~mvreach.core.motion.Motion`.

The numerical core under them, each written once: :mod:`~mvreach.core.riccati` (the right-hand sides of the
Riccati systems and closed loops), :mod:`~mvreach.core.rk4` (the one compiled RK4 step) and
:mod:`~mvreach.core.hermite` (the one cubic Hermite evaluator). :mod:`~mvreach.core.adapters` holds the hooks the
layers above provide (``Motion.plot``: the plotting layer).
"""
