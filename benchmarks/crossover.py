"""Where sharing a batch out over threads starts to pay: the crossovers behind
``mvreach.core.sampling.PARALLEL_WORK`` and ``SAMPLES_PER_STEP``.

Batches of growing size, each planned on the calling thread alone and then shared out (the two thresholds
forced to "never" and "always"), alternately in one process, warm, after ``mr.tune_heap()``; p50 of each. Two
kinds of batch, whose kernels differ:

- 7-joint motions with a sigma of their own (1 s, 100 Hz): every motion integrated, ``_reach_kernel``; its work
  counted in integration steps (joints x samples x substeps);
- human-preset motions (1 s, 100 Hz): one set of unit profiles, then every motion written from it,
  ``_write_kernel``; its work counted in written joint samples.

The table gives each batch's work, both times, the gain from the threads, and what the thresholds choose. The
thresholds belong just above where the gain passes 1 on an idle machine (the work a thread's wake-up takes
back): PARALLEL_WORK for the first kind, PARALLEL_WORK x SAMPLES_PER_STEP for the second.

Run: python benchmarks/crossover.py
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

import mvreach as mr
import mvreach.core.sampling as sampling
from mvreach.core.threads import THREADS

#: Timed calls of each batch, each way (alternating).
REPEATS = 40


def _times(plan: Callable[[], object]) -> tuple[float, float]:
    """p50 [s] of ``plan`` on the calling thread alone and shared out (both thresholds forced), alternating."""
    saved = sampling.PARALLEL_WORK
    samples: dict[int, list[float]] = {10**18: [], 0: []}
    try:
        for _ in range(REPEATS):
            for threshold, times in samples.items():
                sampling.PARALLEL_WORK = threshold
                started = time.perf_counter()
                plan()
                times.append(time.perf_counter() - started)
    finally:
        sampling.PARALLEL_WORK = saved
    return statistics.median(samples[10**18]), statistics.median(samples[0])


def main() -> None:
    mr.tune_heap()
    _counting_substeps()
    rng = np.random.default_rng(1)
    arm = mr.HumanArm()
    low, high = arm.limits[:, 0], arm.limits[:, 1]
    print(f"sharing a batch out over {THREADS} threads (p50 of {REPEATS} calls each way, alternating)")
    header = f"{'batch':<40} {'work':>10} {'alone':>10} {'shared':>10} {'gain':>6}  thresholds choose"
    print(header)
    print("-" * len(header))
    rows: list[tuple[str, Callable[[], object], Callable[[object], int], int]] = []
    for size in (2, 4, 8, 16, 32, 64):
        start, goal = rng.uniform(-1, 1, (size, 7)), rng.uniform(-1, 1, (size, 7))
        sigma = rng.uniform(0.05, 0.5, (size, 7))
        rows.append((f"{size} motions, own sigma", lambda s=start, g=goal, sg=sigma: mr.reach(s, g, 1.0, sigma=sg,
                     rate=100.0), _steps, sampling.PARALLEL_WORK))  # fmt: skip
    for size in (25, 50, 100, 150, 200, 300, 400):
        pairs = low + (high - low) * rng.uniform(0.3, 0.7, (size, 2, 7))
        rows.append((f"{size} motions, human preset", lambda p=pairs: mr.reach(p[:, 0], p[:, 1], 1.0, preset="human",
                     arm=arm, rate=100.0), lambda m: int(np.prod(m.q.shape)),  # type: ignore[attr-defined]
                     sampling.PARALLEL_WORK * sampling.SAMPLES_PER_STEP))  # fmt: skip
    for name, plan, work_of, threshold in rows:
        work = work_of(plan())
        alone, shared = _times(plan)
        chosen = "shared" if work > threshold else "alone"
        print(f"{name:<40} {work:>10,} {alone * 1e3:>7.3f} ms {shared * 1e3:>7.3f} ms {alone / shared:>6.2f}  {chosen}")


def _steps(motion: object) -> int:
    """Integration steps of the last batch of own-sigma motions planned: joints x samples x substeps, from the
    substeps :func:`mvreach.core.sampling.substeps_per_sample` gave it (:func:`_counting_substeps`)."""
    return _SUBSTEPS[-1] * motion.q.shape[1]  # type: ignore[attr-defined]


_SUBSTEPS: list[int] = []


def _counting_substeps() -> None:
    """Keep the total substeps of every batch's :func:`mvreach.core.sampling.substeps_per_sample` in _SUBSTEPS."""
    count = sampling.substeps_per_sample

    def counted(*args: object, **keywords: object) -> np.ndarray:
        substeps = count(*args, **keywords)  # type: ignore[arg-type]
        _SUBSTEPS.append(int(substeps.sum()))
        return substeps

    sampling.substeps_per_sample = counted  # type: ignore[assignment]


if __name__ == "__main__":
    main()
