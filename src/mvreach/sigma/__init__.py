"""Sigma selection in one place: variance scale factors from the start and goal postures.

- :mod:`mvreach.sigma.table`: the table of the planar two-link arm (Fig. 3), the shipped copy, the table in use;
- :mod:`mvreach.sigma.lookup`: :func:`planar`, :func:`spatial` (the 7-DOF mapping), :func:`for_arm`, which
  ``reach(sigma="auto")`` calls, and :func:`auto_sigma_mapping`, the one check of which arms can use it;
- :mod:`mvreach.sigma.spatial_kernel`: the lookup's and the 7-DOF mapping's rules, compiled (numba), motion by
  motion;
- the fit that regenerates the table (``mvreach sigma-table``) runs ``reach``, so it sits above the library:
  :mod:`mvreach.experiments.sigma_table_fit`.
"""

from mvreach.sigma.lookup import (
    AMPLITUDE_RANGE,
    STATIC_TOLERANCE,
    ShoulderElbowMotion,
    SigmaRangeWarning,
    auto_sigma_mapping,
    for_arm,
    planar,
    shoulder_elbow_motion,
    spatial,
)
from mvreach.sigma.table import TABLE_FILE, SigmaTable, active_table, shipped_table, use_table

__all__ = [
    "AMPLITUDE_RANGE",
    "STATIC_TOLERANCE",
    "TABLE_FILE",
    "ShoulderElbowMotion",
    "SigmaRangeWarning",
    "SigmaTable",
    "active_table",
    "auto_sigma_mapping",
    "for_arm",
    "planar",
    "shipped_table",
    "shoulder_elbow_motion",
    "spatial",
    "use_table",
]
