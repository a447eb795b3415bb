"""Shared test settings: the fuzzing budget.

Property tests (hypothesis) and generated-input fuzz tests take their example counts from :func:`budget`.
``make test`` (and CI) runs the CI subset; ``make fuzz`` sets ``MVREACH_FUZZ=1`` and runs the full campaign
with its fixed seed budget.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

#: True under ``make fuzz`` (the full campaign).
FULL_FUZZ = os.environ.get("MVREACH_FUZZ", "") == "1"


def budget(ci: int, full: int) -> int:
    """Number of generated cases: ``ci`` in the test suite, ``full`` under ``make fuzz``."""
    return full if FULL_FUZZ else ci


settings.register_profile(
    "mvreach",
    derandomize=True,  # a fixed seed budget: the same examples on every run
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    database=None,
)
settings.load_profile("mvreach")
