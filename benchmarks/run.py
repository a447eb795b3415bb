"""Speed benchmarks of mvreach beside Ruckig, idle and under load. Prints one table.

Every figure is measured twice, each time in a fresh Python process (warm: after first calls): idle, and busy,
with ``cores + 1`` busy-loop processes running, each started in a session of its own
(``start_new_session=True``): the kernel schedules each session as one group, so busy loops started in the
benchmark's own session would hide the effect. p50 and p99 of single calls; rates for the batch rows.

Ruckig (the optional ``bench`` extra) runs in the same process: ``calculate`` plus sampling its trajectory at
every 1 kHz time step, for the same 7-joint rest-to-rest move, with the limits mvreach's motion reaches. The
calls users make are measured once more in short blocks in turn with it (rows ``... [x Ruckig, in turn]``: their
p50 and p99 over Ruckig's, :func:`paired_timings`), which is where the README's ratios come from.

Run: python benchmarks/run.py        (or make bench)
     python benchmarks/run.py --only planning --no-load    (the reach rows, idle only: for an A/B of two trees,
                                                            run it alternately with PYTHONPATH=<tree>/src)

``--only`` takes a comma-separated list of row groups (:data:`GROUPS`): ``gains`` (solve_gains, FeedbackLaw,
ReachController), ``planning`` (the reach rows), ``ruckig`` (with the planning rows' motion), ``noise``
(simulate), ``posture`` (natural_posture, :mod:`benchmarks.posture`), ``ros`` (ROS 2 messages,
:mod:`benchmarks.ros_messages`; left out without the ``ros2`` extra). ``--no-load`` skips the measurement under
load.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable

import numpy as np

BUSY_LOOP = "while True: pass"
ROWS_PER_SECOND = "rate"


def timings(function: Callable[[], object], repeats: int, seconds: float = 2.0) -> tuple[float, float]:
    """(p50, p99) wall time [s] of warm single calls: ``repeats`` calls or ``seconds``, whichever ends first."""
    function()
    function()
    samples = []
    deadline = time.perf_counter() + seconds
    while len(samples) < repeats and time.perf_counter() < deadline:
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return float(np.percentile(samples, 50)), float(np.percentile(samples, 99))


def paired_timings(
    function: Callable[[], object],
    reference: Callable[[], object],
    repeats: int,
    seconds: float = 6.0,
    block: int = 25,
) -> tuple[tuple[float, float], tuple[float, float]]:
    """(p50, p99) wall times [s] of warm single calls of ``function`` and of ``reference``, in short blocks of
    ``block`` calls each in turn (``repeats`` calls of each or ``seconds``, whichever ends first), the first call of
    each block not counted: both see the machine as it was at the same moments, so their ratio does not depend
    on when a long block of either happened to run (a shared host's speed drifts over minutes, and Ruckig's plan
    + sample alone has episodes of seconds at about twice its usual time), and each runs warm, as in a block of
    its own (one call of each in turn made both slower, each evicting the other's caches)."""
    ours: list[float] = []
    theirs: list[float] = []
    deadline = time.perf_counter() + seconds
    while len(ours) < repeats and time.perf_counter() < deadline:
        for call, samples in ((function, ours), (reference, theirs)):
            call()  # the block's warm-up
            for _ in range(block):
                start = time.perf_counter()
                call()
                samples.append(time.perf_counter() - start)
    return (float(np.percentile(ours, 50)), float(np.percentile(ours, 99))), (
        float(np.percentile(theirs, 50)),
        float(np.percentile(theirs, 99)),
    )


#: Suffix of the rows of a call's p50 and p99 over Ruckig's plan + sample, in blocks in turn (:func:`paired_timings`).
OVER_RUCKIG = " [x Ruckig, in turn]"


#: Row groups of the table, for ``--only``.
GROUPS = ("gains", "planning", "ruckig", "noise", "posture", "ros")


def measure(groups: tuple[str, ...] = GROUPS) -> dict[str, tuple[float, float]]:
    """The rows of ``groups`` in this process: name -> (p50, p99) seconds, or (rate p50, rate p99) per second."""
    import mvreach as mr

    rng = np.random.default_rng(0)
    n = 7
    start, goal = rng.uniform(-0.8, 0.8, n), rng.uniform(-0.8, 0.8, n)
    sigma = rng.uniform(0.1, 0.4, n)
    results: dict[str, tuple[float, float]] = {}
    if "gains" in groups:
        results.update(_gains_rows(start, goal, sigma))
    plan = lambda: mr.reach(start, goal, 1.0, sigma=sigma, settle=0.3)  # noqa: E731
    targets = rng.uniform(-0.8, 0.8, (64, 2, n))
    calls = iter(range(10**9))

    def replan() -> object:  # same settings, a new start and goal each call: the unit profiles are reused
        k = next(calls) % 64
        return mr.reach(targets[k, 0], targets[k, 1], 1.0, sigma=sigma, settle=0.3)

    def cold() -> object:  # a new sigma each call: everything is integrated afresh
        k = next(calls)
        return mr.reach(start, goal, 1.0, sigma=sigma * (1.0 + 1e-9 * k), settle=0.3)

    if "planning" in groups:
        human_calls = _human_arm_calls(rng)
        results.update({name: timings(call, 2000) for name, call in human_calls.items()})
        results["reach, one 7-joint motion, 1 kHz, 1.3 s"] = timings(replan, 2000)
        results["reach, one 7-joint motion, 1 kHz, 1.3 s, new sigma each call"] = timings(cold, 2000)
        results["reach, one 7-joint motion with lag 0.05 s, 1 kHz, 1.3 s, new sigma each call"] = timings(
            lambda: mr.reach(start, goal, 1.0, sigma=sigma * (1.0 + 1e-9 * next(calls)), settle=0.3, lag=0.05), 2000
        )
        results.update(_limits_rows(start, goal, sigma, calls))
        results["reach, two-link 0.6 s (0.44 + 0.16 settle), 100 Hz"] = timings(
            lambda: mr.reach([0.3, 1.2], [0.8, 0.6], 0.44, sigma=0.2, settle=0.16, rate=100.0), 5000
        )
    if "ruckig" in groups:
        try:
            results.update(_ruckig(start, goal, plan()))
            if "planning" in groups:  # the calls users make, in blocks in turn with Ruckig's plan + sample
                ruckig = _ruckig_calls(start, goal, plan())[1]
                in_turn = {**human_calls, "reach, one 7-joint motion, 1 kHz, 1.3 s": replan,
                           "reach, one 7-joint motion, 1 kHz, 1.3 s, new sigma each call": cold}  # fmt: skip
                for name, call in in_turn.items():
                    ours, theirs = paired_timings(call, ruckig, 2000)
                    results[name + OVER_RUCKIG] = (ours[0] / theirs[0], ours[1] / theirs[1])
        except ImportError:
            pass
    batch = 1000
    starts, goals = rng.uniform(-1, 1, (batch, n)), rng.uniform(-1, 1, (batch, n))
    sigmas = rng.uniform(0.05, 0.5, (batch, n))
    for dtype in ("float64", "float32") if "planning" in groups else ():
        p50, p99 = timings(lambda d=dtype: mr.reach(starts, goals, 1.0, sigma=sigmas, dtype=d), 7, seconds=20.0)
        results[f"reach, batch of 1,000 7-joint motions, own sigma, {dtype} [motions/s]"] = (batch / p50, batch / p99)
    if "planning" in groups:
        results.update(_thread_rows())
        for heap in HEAPS:
            results.update(_fresh_batch_rows(heap))
    if "noise" in groups:
        results["simulate, 10,000 samples of one 7-joint motion, dt = 1 ms"] = timings(
            lambda: mr.simulate(start, goal, 1.0, sigma, n_samples=10_000, seed=1), 3, seconds=20.0
        )
    if "posture" in groups:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from posture import posture_rows

        results.update(posture_rows(timings))
    if "ros" in groups:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from ros_messages import ros_rows

        results.update(ros_rows(timings))
    return results


#: The 7-joint limits of the duration=None rows [rad/s, rad/s^2, rad/s^3].
LIMITS = {"max_velocity": 1.0, "max_acceleration": 5.0, "max_jerk": 60.0}


def _limits_rows(
    start: np.ndarray, goal: np.ndarray, sigma: np.ndarray, calls: object
) -> dict[str, tuple[float, float]]:
    """duration=None under velocity, acceleration and jerk limits (the shape at 1 s stretched in time, issue 26)
    beside the same reach with its duration given, a new sigma each call (nothing reused)."""
    import mvreach as mr

    counter = iter(calls)  # type: ignore[call-overload]
    shaped = mr.reach(start, goal, None, sigma=sigma, lag=0.05, **LIMITS)
    k = shaped.time_scale

    def new(values: np.ndarray) -> np.ndarray:
        return values * (1.0 + 1e-9 * next(counter))

    given = {"settle": shaped.settle, "lag": 0.05 * k, "weights": shaped.weights}
    return {
        "reach, duration=None, 7 joints, v/a/j limits, lag 0.05 s, 1 kHz, new sigma each call": timings(
            lambda: mr.reach(start, goal, None, sigma=new(sigma), lag=0.05, **LIMITS), 500
        ),
        "reach, same motion, duration given, limits checked, new sigma each call": timings(
            lambda: mr.reach(start, goal, shaped.duration, sigma=new(sigma) * k, **given, **LIMITS), 500
        ),
        "reach, same motion, duration given, no limits, new sigma each call": timings(
            lambda: mr.reach(start, goal, shaped.duration, sigma=new(sigma) * k, **given), 500
        ),
    }


#: Names of the rows of the paths users call (issue 27), compared with Ruckig in :func:`main`.
PRESET_REACH = "reach(preset='human', arm=HumanArm()), new goal each call, 1 kHz"
AUTO_REACH = "reach(duration=1, sigma='auto', arm=HumanArm()), new goal each call, 1 kHz"
BATCH_THREADS = "reach, batch of 1,000 human-preset motions, 1 s, 100 Hz, {} thread(s) [motions/s]"
#: The same batch in a fresh process of its own, with glibc's default heap or after mr.tune_heap() (as the
#: dataset's workers do: the outputs reuse earlier calls' memory instead of being faulted in afresh).
BATCH_FRESH = "reach, the same batch in a fresh process, {heap}, {} thread(s) [motions/s]"
HEAPS = ("default heap", "after mr.tune_heap()")


def _human_postures(rng: np.random.Generator, count: int = 4096) -> tuple[object, np.ndarray]:
    """A HumanArm and ``count`` (start, goal) pairs inside the middle of its joint ranges, (count, 2, 7): more
    than the unit profiles reach() remembers, so that every call has new postures and most a new natural duration
    (hand distances clipped to the duration model's range share one)."""
    import mvreach as mr

    arm = mr.HumanArm()
    low, high = arm.limits[:, 0], arm.limits[:, 1]
    return arm, low + (high - low) * rng.uniform(0.3, 0.7, (count, 2, arm.n_joints))


def _human_arm_calls(rng: np.random.Generator) -> dict[str, Callable[[], object]]:
    """The human preset and sigma='auto' on the HumanArm, a new start and goal each call, by row name.

    The sigma table's range warning (about half of these postures' amplitudes lie outside its range) is ignored
    for the rest of this measuring process, once, as a user who expects it would silence it: a
    ``warnings.catch_warnings`` around each call added microseconds of the harness's own to the timed call.
    """
    import warnings

    import mvreach as mr
    from mvreach.sigma import SigmaRangeWarning

    warnings.filterwarnings("ignore", category=SigmaRangeWarning)
    arm, pairs = _human_postures(rng)
    calls = iter(range(10**9))

    def preset() -> object:
        start, goal = pairs[next(calls) % len(pairs)]
        return mr.reach(start, goal, preset="human", arm=arm)

    def auto() -> object:
        start, goal = pairs[next(calls) % len(pairs)]
        return mr.reach(start, goal, 1.0, sigma="auto", arm=arm)

    return {PRESET_REACH: preset, AUTO_REACH: auto}


def _thread_rows(ceiling: bool = True) -> dict[str, tuple[float, float]]:
    """Batches of 1,000 human-preset motions (1 s, 100 Hz) on 1 and on 2 threads of mvreach's pool, and (with
    ``ceiling``) what the machine gives a second thread without the batch (:mod:`ceilings`: its output alone,
    its write kernel with and without memory traffic, loops of multiply-adds): each timed call on 1 thread
    followed by one on 2 (alternating, so that what changes during the run, glibc's own heap thresholds among it,
    weighs on both alike)."""
    import mvreach as mr
    import mvreach.core.threads as threads

    arm, pairs = _human_postures(np.random.default_rng(3), 1000)

    def batch() -> object:
        return mr.reach(pairs[:, 0], pairs[:, 1], 1.0, preset="human", arm=arm, rate=100.0)

    shape = mr.reach(pairs[:, 0], pairs[:, 1], 1.0, preset="human", arm=arm, rate=100.0).q.shape
    rows = {}
    saved = threads.THREADS
    try:
        calls = [(BATCH_THREADS, batch)]
        if ceiling:  # what the machine gives a second thread (benchmarks/ceilings.py)
            sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
            from ceilings import ceiling_calls

            calls += ceiling_calls(shape)
        for name, call in calls:
            samples: dict[int, list[float]] = {1: [], 2: []}
            deadline = time.perf_counter() + 40.0
            for repeat in range(2 + 9):  # two warm-up rounds
                for count in (1, 2):
                    threads.THREADS = count
                    started = time.perf_counter()
                    call()
                    if repeat >= 2:
                        samples[count].append(time.perf_counter() - started)
                if time.perf_counter() > deadline:
                    break
            for count, times in samples.items():
                rows[name.format(count)] = (
                    1000 / float(np.percentile(times, 50)),
                    1000 / float(np.percentile(times, 99)),
                )
    finally:
        threads.THREADS = saved
    return rows


def _fresh_batch_rows(heap: str) -> dict[str, tuple[float, float]]:
    """:func:`_thread_rows`' batch first thing in a fresh process, with the ``heap`` of :data:`HEAPS` (in the
    measuring process earlier rows have already raised glibc's own thresholds; ``mr.tune_heap()`` holds for a
    whole process and cannot be undone)."""
    command = [sys.executable, __file__, "--fresh-batch", heap]
    output = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    return {key: tuple(value) for key, value in json.loads(output.splitlines()[-1]).items()}  # type: ignore[misc]


def _fresh_batch(heap: str) -> dict[str, tuple[float, float]]:
    """The rows of :func:`_fresh_batch_rows`, measured in this process."""
    import mvreach as mr

    if heap == HEAPS[1]:
        mr.tune_heap()
    rows = _thread_rows(ceiling=False)
    return {BATCH_FRESH.format(count, heap=heap): rows[BATCH_THREADS.format(count)] for count in (1, 2)}


def _gains_rows(start: np.ndarray, goal: np.ndarray, sigma: np.ndarray) -> dict[str, tuple[float, float]]:
    """The rows of solve_gains, FeedbackLaw and ReachController (group ``gains``)."""
    import mvreach as mr

    n = start.shape[0]
    results: dict[str, tuple[float, float]] = {}
    results["solve_gains, 7 joints, t_f = 1 s"] = timings(lambda: mr.solve_gains(sigma, 1.0, goal), 3000)
    gains = mr.solve_gains(sigma, 1.0, goal)
    results["solve_gains + FeedbackLaw (gains read), 7 joints"] = timings(
        lambda: mr.FeedbackLaw(mr.solve_gains(sigma, 1.0, goal)), 1000
    )
    calls = iter(range(1, 10**9))
    new = lambda: sigma * (1.0 + 1e-9 * next(calls))  # noqa: E731
    results["solve_gains, 7 joints, t_f = 1 s, new sigma each call"] = timings(
        lambda: mr.solve_gains(new(), 1.0, goal), 3000
    )
    results["FeedbackLaw(solve_gains(...)), 7 joints, new sigma each call"] = timings(
        lambda: mr.FeedbackLaw(mr.solve_gains(new(), 1.0, goal)), 3000
    )
    results["ReachController, 7 joints, new sigma each call"] = timings(
        lambda: mr.ReachController(start, goal, 1.0, sigma=new()), 1000
    )
    arm, pairs = _human_postures(np.random.default_rng(5))

    def controller_for_a_new_goal() -> object:
        start_posture, goal_posture = pairs[next(calls) % len(pairs)]
        return mr.ReachController(start_posture, goal_posture, preset="human", arm=arm)

    results["ReachController(preset='human', arm=HumanArm()), new goal each call"] = timings(
        controller_for_a_new_goal, 1000
    )
    law = mr.FeedbackLaw(gains)
    q, qd, out = start.copy(), np.zeros(n), np.empty(n)
    results["FeedbackLaw.step, 7 joints"] = timings(lambda: law.step(0.37, q, qd, out=out), 20000)
    results["FeedbackLaw(t, q, qd) (checked), 7 joints"] = timings(lambda: law(0.37, q, qd), 5000)
    controller = mr.ReachController(start, goal, 1.0, sigma=sigma)
    results["ReachController.step, 7 joints"] = timings(lambda: controller.step(0.37, q, qd, out=out), 20000)
    results["ReachController.step after t_f (settling, re-planned each call), 7 joints"] = timings(
        lambda: controller.step(1.1, q, qd, out=out), 20000
    )
    return results


def _ruckig(start: np.ndarray, goal: np.ndarray, motion: object) -> dict[str, tuple[float, float]]:
    """Ruckig's calculate + sampling at every 1 kHz step, with the peaks of mvreach's motion as its limits."""
    calculate, plan_and_sample = _ruckig_calls(start, goal, motion)
    return {
        "Ruckig calculate, 7 joints": timings(calculate, 5000),
        "Ruckig calculate + 1,301 at_time samples, 7 joints": timings(plan_and_sample, 2000),
    }


def _ruckig_calls(start: np.ndarray, goal: np.ndarray, motion: object) -> tuple[Callable[[], None], Callable[[], None]]:
    """Ruckig's calculate, and calculate + sampling at the times of ``motion``, with its peaks as the limits."""
    from ruckig import InputParameter, Ruckig, Trajectory

    n = start.shape[0]
    planner, parameters, trajectory = Ruckig(n), InputParameter(n), Trajectory(n)
    parameters.current_position, parameters.target_position = start.tolist(), goal.tolist()
    parameters.max_velocity = np.abs(motion.qd).max(axis=0).tolist()  # type: ignore[attr-defined]
    parameters.max_acceleration = np.abs(motion.qdd).max(axis=0).tolist()  # type: ignore[attr-defined]
    parameters.max_jerk = (10.0 * np.abs(motion.qdd).max(axis=0)).tolist()  # type: ignore[attr-defined]
    times = np.asarray(motion.t)  # type: ignore[attr-defined]

    def calculate() -> None:
        planner.calculate(parameters, trajectory)

    def plan_and_sample() -> None:
        planner.calculate(parameters, trajectory)
        for t in times:
            trajectory.at_time(float(t))

    return calculate, plan_and_sample


def ruckig_duration_ratios(count: int = 20) -> list[float]:
    """The whole-motion ratios of :func:`ruckig_ratios` (benchmarks/measure_docs.py quotes them)."""
    return ruckig_ratios(count)[0]


def ruckig_ratios(count: int = 20) -> tuple[list[float], list[float]]:
    """mvreach's duration=None motion under velocity/acceleration/jerk limits over Ruckig's time-optimal duration
    under the same limits: (whole motion t_f + settle, movement t_f only), for random 7-joint moves (start in
    [-1, 1], goal = start + U(-1.5, 1.5) rad, limits U(0.5, 3) rad/s, U(2, 20) rad/s^2, U(20, 400) rad/s^3,
    sigma 0.2, lag 0.05 s: the problems of issue 26)."""
    from ruckig import InputParameter, Ruckig, Trajectory

    import mvreach as mr

    rng = np.random.default_rng(7)
    whole, movement = [], []
    for _ in range(count):
        start = rng.uniform(-1.0, 1.0, 7)
        goal = start + rng.uniform(-1.5, 1.5, 7)
        spans = {"max_velocity": (0.5, 3.0), "max_acceleration": (2.0, 20.0), "max_jerk": (20.0, 400.0)}
        limits = {name: rng.uniform(*span, 7) for name, span in spans.items()}
        motion = mr.reach(start, goal, None, sigma=0.2, lag=0.05, **limits)
        planner, parameters, trajectory = Ruckig(7), InputParameter(7), Trajectory(7)
        parameters.current_position, parameters.target_position = start.tolist(), goal.tolist()
        parameters.max_velocity = limits["max_velocity"].tolist()
        parameters.max_acceleration = limits["max_acceleration"].tolist()
        parameters.max_jerk = limits["max_jerk"].tolist()
        planner.calculate(parameters, trajectory)
        whole.append((motion.duration + motion.settle) / trajectory.duration)
        movement.append(motion.duration / trajectory.duration)
    return whole, movement


TARGETS: dict[str, str] = {
    "solve_gains, 7 joints, t_f = 1 s": "p50 <= 20 us",
    "FeedbackLaw(solve_gains(...)), 7 joints, new sigma each call": "p50 <= 20 us",
    "ReachController(preset='human', arm=HumanArm()), new goal each call": "p50 <= 50 us",
    PRESET_REACH: "p50 <= 0.25 x Ruckig",
    AUTO_REACH: "p50 <= 0.25 x Ruckig",
    BATCH_THREADS.format(2): ">= 1.7 x 1 thread",
    "FeedbackLaw.step, 7 joints": "p50 <= 5 us",
    "FeedbackLaw(t, q, qd) (checked), 7 joints": "p50 <= 5 us",
    "ReachController.step, 7 joints": "p50 <= 10 us",
    "reach, one 7-joint motion, 1 kHz, 1.3 s": "p50 <= 0.5 x Ruckig",
    "reach, one 7-joint motion, 1 kHz, 1.3 s, new sigma each call": "(p50 <= 0.5 x Ruckig)",
    "reach, two-link 0.6 s (0.44 + 0.16 settle), 100 Hz": "p50 <= 30 us",
    "reach, duration=None, 7 joints, v/a/j limits, lag 0.05 s, 1 kHz, new sigma each call": "p50 <= 2 x given",
    "reach, batch of 1,000 7-joint motions, own sigma, float64 [motions/s]": ">= 5,000 /s",
    "natural_posture, 7-joint HumanArm, hand target": "p50 <= 1 ms",
}


def _in_fresh_process(groups: tuple[str, ...] = GROUPS) -> dict[str, tuple[float, float]]:
    command = [sys.executable, __file__, "--measure", "--only", ",".join(groups)]
    output = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    return {key: tuple(value) for key, value in json.loads(output.splitlines()[-1]).items()}  # type: ignore[misc]


def _busy_processes() -> list[subprocess.Popen[bytes]]:
    cores = os.cpu_count() or 1
    return [subprocess.Popen([sys.executable, "-c", BUSY_LOOP], start_new_session=True) for _ in range(cores + 1)]


def _shown(name: str, value: float) -> str:
    if name.endswith("/s]"):  # a rate
        return f"{value:,.0f}"
    if name.endswith(OVER_RUCKIG):
        return f"{value:.2f} x"
    return f"{value * 1e6:,.1f} us" if value < 1e-3 else f"{value * 1e3:,.3f} ms"


def _options(argv: list[str]) -> tuple[tuple[str, ...], bool]:
    """(row groups, whether to measure under load) from ``--only a,b`` and ``--no-load``."""
    groups = GROUPS
    if "--only" in argv:
        groups = tuple(argv[argv.index("--only") + 1].split(","))
        unknown = sorted(set(groups) - set(GROUPS))
        if unknown:
            raise SystemExit(f"--only takes groups of {', '.join(GROUPS)}; got {', '.join(unknown)}")
    return groups, "--no-load" not in argv


def main(groups: tuple[str, ...] = GROUPS, load: bool = True) -> None:
    idle = _in_fresh_process(groups)
    busy: dict[str, tuple[float, float]] = {}
    if load:
        busy_loops = _busy_processes()
        try:
            time.sleep(0.5)
            busy = _in_fresh_process(groups)
        finally:
            for process in busy_loops:
                process.kill()
                process.wait()
    cores = os.cpu_count()
    print(
        f"mvreach benchmarks ({cores} cores; busy = {cores + 1 if cores else '?'} busy-loop processes, "
        "each in a session of its own)"
    )
    header = f"{'benchmark':<72} {'idle p50':>11} {'idle p99':>11} {'busy p50':>11} {'busy p99':>11}  target"
    print(header)
    print("-" * len(header))
    for name, (p50, p99) in idle.items():
        b50, b99 = busy.get(name, (float("nan"), float("nan")))
        row = [_shown(name, v) for v in (p50, p99, b50, b99)]
        print(f"{name:<72} {row[0]:>11} {row[1]:>11} {row[2]:>11} {row[3]:>11}  {TARGETS.get(name, '')}")
    reach_name, ruckig_name = (
        "reach, one 7-joint motion, 1 kHz, 1.3 s",
        "Ruckig calculate + 1,301 at_time samples, 7 joints",
    )
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from ceilings import RATIOS

    rows = [("batch of 1,000 human-preset motions", BATCH_THREADS), *RATIOS]
    rows += [(f"the batch in a fresh process, {heap}", BATCH_FRESH.replace("{heap}", heap)) for heap in HEAPS]
    for what, row in rows:
        one, two = row.format(1), row.format(2)
        for label, table in (("idle", idle), ("busy", busy)) if load else (("idle", idle),):
            if one in table and two in table:
                ratio = table[two][0] / table[one][0]
                print(f"{what}, 2 threads / 1 thread, {label}: {ratio:.2f}")
    if ruckig_name in idle and reach_name in idle:
        for name in (reach_name, f"{reach_name}, new sigma each call", PRESET_REACH, AUTO_REACH):
            for label, table in (("idle", idle), ("busy", busy)) if load else (("idle", idle),):
                ratio50 = table[name][0] / table[ruckig_name][0]
                ratio99 = table[name][1] / table[ruckig_name][1]
                print(f"{name} / Ruckig plan+sample, {label}: p50 {ratio50:.2f}, p99 {ratio99:.2f}")
                if name + OVER_RUCKIG in table:
                    in_turn = table[name + OVER_RUCKIG]
                    print(f"  the same, in short blocks in turn, {label}: p50 {in_turn[0]:.2f}, p99 {in_turn[1]:.2f}")
        whole, movement = ruckig_ratios()
        for label, ratios in (("whole motion t_f + T_s", whole), ("movement t_f only", movement)):
            print(
                f"mvreach duration=None ({label}) / Ruckig time-optimal duration, same v/a/j limits, {len(ratios)} "
                f"random 7-joint moves: median {np.median(ratios):.2f}, range {min(ratios):.2f}-{max(ratios):.2f}"
            )
    shaped = "reach, duration=None, 7 joints, v/a/j limits, lag 0.05 s, 1 kHz, new sigma each call"
    for given in ("reach, same motion, duration given, limits checked, new sigma each call",
                  "reach, same motion, duration given, no limits, new sigma each call"):  # fmt: skip
        for label, table in (("idle", idle), ("busy", busy)) if load else (("idle", idle),):
            if shaped in table and given in table:
                ratio50, ratio99 = (table[shaped][i] / table[given][i] for i in (0, 1))
                print(f"duration=None / {given.removeprefix('reach, ')}, {label}: p50 {ratio50:.2f}, p99 {ratio99:.2f}")


if __name__ == "__main__":
    selected, under_load = _options(sys.argv)
    if "--measure" in sys.argv:
        print(json.dumps(measure(selected)))
    elif "--fresh-batch" in sys.argv:
        print(json.dumps(_fresh_batch(sys.argv[sys.argv.index("--fresh-batch") + 1])))
    else:
        main(selected, under_load)
