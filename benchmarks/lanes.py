"""The cost of integrating k joints side by side in the motion kernel, over one joint alone. Prints one table.

:func:`mvreach.core.sampling._unit_profiles` integrates the paper's-law joints of a motion side by side on one
node grid. One joint's Runge-Kutta steps form a chain of dependent operations, so a second and third joint fill
the core's idle slots almost free; from about four on each costs its own work. The kernel decides from
:func:`mvreach.core.sampling._lanes_cost` (``LANE_FILL``, ``LANE_COST``) whether joints of other substep counts
share a grid; this script measures that curve (p50 of warm calls, k distinct joints, 2 substeps per 1 kHz
sample, a 1 s motion settled over 0.3 s) and prints it beside the model.

Run: python benchmarks/lanes.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from run import timings  # noqa: E402


def kernel_call(joints: int, substeps: int = 2) -> object:
    """A call of the motion kernel for ``joints`` distinct paper's-law joints with ``substeps`` each."""
    from mvreach.core import sampling
    from mvreach.core.steady import no_tails

    sigma = np.linspace(0.07, 0.09, joints)
    p0 = np.linspace(0.05, 0.07, joints)
    tails, tail_mats, tail_times = no_tails((1, joints))
    t_out = sampling.sample_times(1.0, 0.3, 1000.0)
    units, kappa = np.empty((joints, 4, t_out.shape[0])), np.empty(joints)
    counts = np.full(joints, substeps, dtype=np.int64)
    settings = (sigma, p0, np.zeros(joints), np.zeros(joints), counts, tails[0], tail_mats, tail_times)
    arguments = (*settings, sampling._built_here(joints), t_out, 1e-3, 1.0, 0.3, units, kappa)
    return lambda: sampling._unit_profiles(*arguments)


def main() -> None:
    from mvreach.core.sampling import _lanes_cost

    alone = timings(kernel_call(1), 2000)[0]
    print(f"{'joints':>6}  {'p50 [us]':>9}  {'over one':>8}  {'model':>6}")
    for joints in range(1, 8):
        p50 = alone if joints == 1 else timings(kernel_call(joints), 2000)[0]
        print(f"{joints:>6}  {p50 * 1e6:9.1f}  {p50 / alone:8.2f}  {_lanes_cost(joints):6.2f}")


if __name__ == "__main__":
    main()
