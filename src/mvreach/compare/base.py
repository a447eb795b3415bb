"""The older path of :mod:`mvreach.evaluation.movement`: its public names, re-exported."""

from __future__ import annotations

from mvreach.evaluation.movement import (
    Model,
    Movement,
    Trajectory,
)

__all__ = ["Model", "Movement", "Trajectory"]
