"""The acceptance table of issue 26: ``duration=None`` under velocity / acceleration / jerk limits, shape kept.

Run: python benchmarks/limits_table.py [--quick]

Four parts, each printed as a small table:

1. 60 random problems like the issue's: 1-7 joints, start in [-1, 1] rad and goal = start + U(-1.5, 1.5) rad,
   per-joint limits velocity U(0.5, 3) rad/s, acceleration U(2, 20) rad/s^2, jerk U(20, 400) rad/s^3; half
   with sigma 0.2 and lag 0.05 s, half with the human preset on HumanArm (7 joints, postures clipped to its
   joint limits). For each: refused or not; the largest peak / limit on the samples at 1 kHz and at 10 kHz, and
   on ``Motion.at`` 10 times between the 1 kHz samples (velocity, acceleration); the binding limit's use on the
   same motion planned at 100 kHz through the public API (its scaled sigma, lag, weights, t_f and settling
   time); and |q(k t) - q_ref(t)|, with q_ref the motion at the shape duration (1 s) planned independently by
   ``reach(..., 1.0, settle=...)`` at 1 kHz and q the motion at 1 / k kHz (the same sample instants k t).
2. The fixed-sigma search (``timing="fixed-sigma"``) on 40 velocity / acceleration problems at sigma 0.2
   without lag: refusals, and how far the returned t_f is above the shortest feasible one found by a scan of
   0.1 % steps below it (settling kept at the paper's share of t_f).
3. The Ruckig ratio on 20 random 7-DOF problems (sigma 0.2, lag 0.05 s, the limits of part 1): the whole
   natural motion (t_f + T_s) and the movement t_f alone over Ruckig's time-optimal duration.
4. Speed: p50 of one 7-joint ``duration=None`` plan with velocity, acceleration and jerk limits, beside the same
   reach with its duration given (with and without the limits checked), and Ruckig's calculate.
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np

import mvreach as mr
from mvreach.planning.limits import peak_rates

LIMIT_KEYS = ("max_velocity", "max_acceleration", "max_jerk")


def draw_problem(rng: np.random.Generator, human: bool) -> dict:
    """One problem of part 1: the keyword arguments of reach() without the duration."""
    arm = mr.HumanArm() if human else None
    n = 7 if human else int(rng.integers(1, 8))
    start = rng.uniform(-1.0, 1.0, n)
    goal = start + rng.uniform(-1.5, 1.5, n)
    if arm is not None:
        low, high = arm.limits[:, 0] + 1e-3, arm.limits[:, 1] - 1e-3
        start, goal = np.clip(start, low, high), np.clip(goal, low, high)
    limits = {
        "max_velocity": rng.uniform(0.5, 3.0, n),
        "max_acceleration": rng.uniform(2.0, 20.0, n),
        "max_jerk": rng.uniform(20.0, 400.0, n),
    }
    settings = {"arm": arm, "preset": "human"} if human else {"sigma": 0.2, "lag": 0.05}
    return {"start": start, "goal": goal, **settings, **limits}


def _ratio(motion: mr.Motion, limits: np.ndarray) -> float:
    """Largest peak / limit over the samples of ``motion``."""
    return float((peak_rates(motion.qd, motion.qdd, motion.qddd) / limits).max())


def _between(motion: mr.Motion, limits: np.ndarray) -> float:
    """Largest |qd| / v_max and |qdd| / a_max of ``Motion.at`` at 10 points inside every sample interval."""
    t = motion.t
    inner = (t[:-1, None] + np.diff(t)[:, None] * (np.arange(1, 10) / 10.0)[None, :]).ravel()
    state = motion.at(inner)
    return float(
        max((np.abs(state.qd).max(axis=0) / limits[0]).max(), (np.abs(state.qdd).max(axis=0) / limits[1]).max())
    )


def part_one(count: int = 60, seed: int = 26) -> list[dict]:
    rng = np.random.default_rng(seed)
    rows = []
    for index in range(count):
        problem = draw_problem(rng, human=index % 2 == 1)
        limits = np.stack([problem[key] for key in LIMIT_KEYS])
        row: dict = {"n": problem["start"].shape[0], "human": index % 2 == 1}
        try:
            motion = mr.reach(duration=None, **problem)
        except ValueError as error:
            row["refused"] = str(error)
            rows.append(row)
            continue
        k = motion.time_scale
        row.update(refused=None, k=k, duration=motion.duration, settle=motion.settle)
        row["held_1k"] = _ratio(motion, limits) - 1.0
        row["held_10k"] = _ratio(mr.reach(duration=None, rate=1e4, **problem), limits) - 1.0
        row["held_at"] = _between(motion, limits) - 1.0
        # the binding limit's use: the same motion through the public API with its own (scaled) settings, 100 kHz
        fine = mr.reach(
            problem["start"], problem["goal"], motion.duration, sigma=motion.sigma, lag=motion.lag,
            weights=motion.weights, settle=motion.settle, rate=1e5, arm=problem.get("arm"),
        )  # fmt: skip
        row["used"] = _ratio(fine, limits)
        # |q(k t) - q_ref(t)|: the reference at the shape duration (1 s), planned independently at 1 kHz
        shape_settle = motion.settle / k
        settings = {key: problem[key] for key in ("arm", "preset", "sigma", "lag") if key in problem}
        reference = mr.reach(problem["start"], problem["goal"], 1.0, settle=shape_settle, **settings)
        stretched = mr.reach(duration=None, rate=1000.0 / k, **problem)
        if stretched.t.shape != reference.t.shape:
            row["shape_error"] = float("nan")
        else:
            row["shape_error"] = float(np.abs(stretched.q - reference.q).max())
            row["time_error"] = float(np.abs(stretched.t - k * reference.t).max())
        rows.append(row)
    return rows


def part_two(count: int = 40, seed: int = 40) -> list[dict]:
    """The fixed-sigma search on velocity / acceleration problems at sigma 0.2 without lag."""
    rng = np.random.default_rng(seed)
    rows = []
    share = 0.3 / 0.8
    for _ in range(count):
        n = int(rng.integers(1, 8))
        start = rng.uniform(-1.0, 1.0, n)
        goal = start + rng.uniform(-1.5, 1.5, n)
        limits = {"max_velocity": rng.uniform(0.5, 3.0, n), "max_acceleration": rng.uniform(2.0, 20.0, n)}
        values = np.stack([limits["max_velocity"], limits["max_acceleration"], np.full(n, np.inf)])
        try:
            motion = mr.reach(start, goal, None, sigma=0.2, timing="fixed-sigma", **limits)
        except ValueError:
            rows.append({"refused": True})
            continue
        shape = mr.reach(start, goal, None, sigma=0.2, **limits)

        def feasible(t_f: float, settle: float | None, start=start, goal=goal, values=values) -> bool:  # type: ignore[no-untyped-def]
            try:
                check = mr.reach(
                    start, goal, t_f, sigma=0.2, settle=share * t_f if settle is None else settle, rate=1e4
                )
            except ValueError:
                return False
            return _ratio(check, values) <= 1.0 + 1e-9

        shortest = {"share": motion.duration, "held": motion.duration}
        t_f = motion.duration / 1.001
        while t_f > 0.3 * motion.duration:
            if feasible(t_f, None):
                shortest["share"] = t_f
            if feasible(t_f, motion.settle):
                shortest["held"] = t_f
            t_f /= 1.001
        rows.append(
            {
                "refused": False,
                "over": motion.duration / shortest["share"] - 1.0,
                "over_held": motion.duration / shortest["held"] - 1.0,
                "used": _ratio(
                    mr.reach(start, goal, motion.duration, sigma=0.2, settle=motion.settle, rate=1e4), values
                ),
                "shape_over_fixed": (shape.duration + shape.settle) / (motion.duration + motion.settle),
            }
        )
    return rows


def part_three(count: int = 20) -> tuple[list[float], list[float]]:
    """(whole, movement-only) ratios over Ruckig's time-optimal duration, random 7-DOF problems: those of
    ``make bench`` (benchmarks/run.py ``ruckig_ratios``)."""
    from run import ruckig_ratios  # benchmarks/run.py, beside this script

    return ruckig_ratios(count)


def _p50(function, repeats: int = 200) -> float:
    function()
    function()
    samples = []
    for _ in range(repeats):
        begin = time.perf_counter()
        function()
        samples.append(time.perf_counter() - begin)
    return float(np.median(samples))


def part_four() -> dict[str, float]:
    from ruckig import InputParameter, Ruckig, Trajectory

    rng = np.random.default_rng(0)
    start, goal = rng.uniform(-0.8, 0.8, 7), rng.uniform(-0.8, 0.8, 7)
    sigma = rng.uniform(0.1, 0.4, 7)
    nominal = mr.reach(start, goal, 1.0, sigma=sigma, lag=0.05, settle=0.375)  # limits at its peaks (k near 1)
    peaks = peak_rates(nominal.qd, nominal.qdd, nominal.qddd)
    limits = dict(zip(LIMIT_KEYS, peaks, strict=True))
    calls = iter(range(10**9))
    shaped = mr.reach(start, goal, None, sigma=sigma, lag=0.05, **limits)

    def new_sigma() -> np.ndarray:
        return sigma * (1.0 + 1e-9 * next(calls))

    rows = {
        "duration=None with v/a/j limits, new sigma each call": _p50(
            lambda: mr.reach(start, goal, None, sigma=new_sigma(), lag=0.05, **limits)
        ),
        "the same reach with its duration given, limits checked": _p50(
            lambda: mr.reach(
                start,
                goal,
                shaped.duration,
                settle=shaped.settle,
                sigma=new_sigma() * shaped.time_scale,
                lag=0.05 * shaped.time_scale,
                weights=shaped.weights,
                **limits,
            )  # fmt: skip
        ),
        "the same reach with its duration given, no limits": _p50(
            lambda: mr.reach(
                start,
                goal,
                shaped.duration,
                settle=shaped.settle,
                sigma=new_sigma() * shaped.time_scale,
                lag=0.05 * shaped.time_scale,
                weights=shaped.weights,
            )  # fmt: skip
        ),
    }
    va_limits = {key: limits[key] for key in LIMIT_KEYS[:2]}
    rows["duration=None with v/a limits only"] = _p50(
        lambda: mr.reach(start, goal, None, sigma=new_sigma(), lag=0.05, **va_limits)
    )
    rows["duration=None with v/a limits only, timing='fixed-sigma' (the old default)"] = _p50(
        lambda: mr.reach(start, goal, None, sigma=new_sigma(), lag=0.05, timing="fixed-sigma", **va_limits), 10
    )
    planner, parameters, trajectory = Ruckig(7), InputParameter(7), Trajectory(7)
    parameters.current_position, parameters.target_position = start.tolist(), goal.tolist()
    parameters.max_velocity, parameters.max_acceleration, parameters.max_jerk = (limit.tolist() for limit in peaks)
    rows["Ruckig calculate, same limits"] = _p50(lambda: planner.calculate(parameters, trajectory), 2000)
    return rows


def main(quick: bool = False) -> None:
    warnings.simplefilter("ignore")  # joint-limit warnings of HumanArm postures near its limits
    rows = part_one(20 if quick else 60)
    done = [row for row in rows if row["refused"] is None]
    print(f"Part 1: {len(rows)} random problems (half sigma 0.2 + lag 0.05 s, half the human preset on HumanArm)")
    print(f"  refused: {len(rows) - len(done)}")
    for key, label in (
        ("held_1k", "largest peak / limit - 1, samples at 1 kHz"),
        ("held_10k", "largest peak / limit - 1, samples at 10 kHz"),
        ("held_at", "largest |qd|, |qdd| / limit - 1, Motion.at between 1 kHz samples"),
    ):
        print(f"  {label:<70} max {max(row[key] for row in done):+.3g}")
    used = [row["used"] for row in done]
    print(f"  {'binding limit used (100 kHz, public API): 1 - used':<70} max {max(1 - u for u in used):.3g}")
    errors = [row["shape_error"] for row in done]
    print(f"  {'|q(k t) - q_ref(t)| [rad]':<70} max {max(errors):.3g}")
    scales = [row["k"] for row in done]
    print(f"  {'time scale k':<70} {min(scales):.3g} - {max(scales):.3g} (median {np.median(scales):.3g})")
    fixed = part_two(10 if quick else 40)
    accepted = [row for row in fixed if not row["refused"]]
    print(f"Part 2: timing='fixed-sigma', {len(fixed)} velocity/acceleration problems at sigma 0.2, no lag")
    print(f"  refused: {len(fixed) - len(accepted)}")
    if accepted:
        over = [row["over"] for row in accepted]
        print(f"  returned t_f / shortest feasible on a 0.1 % scan - 1, settling a share of t_f (as searched): max "
              f"{max(over):.3g}, median {np.median(over):.3g}")  # fmt: skip
        held = [row["over_held"] for row in accepted]
        print(f"  the same, settling held at the returned motion's: max {max(held):.3g}, median {np.median(held):.3g}, "
              f"{sum(h > 0 for h in held)} of {len(held)} shorter")  # fmt: skip
        print(f"  binding limit used: min {min(row['used'] for row in accepted):.6f}")
        ratio = [row["shape_over_fixed"] for row in accepted]
        print(
            f"  whole time, shape-kept / fixed-sigma: median {np.median(ratio):.3g}, {min(ratio):.3g}-{max(ratio):.3g}"
        )
    try:
        whole, movement = part_three(20)
    except ImportError:
        print("Part 3: ruckig is not installed (pip install 'mvreach[bench]')")
    else:
        print("Part 3: over Ruckig's time-optimal duration, 20 random 7-DOF problems (sigma 0.2, lag 0.05 s)")
        for label, ratios in (("whole natural motion (t_f + T_s)", whole), ("movement only (t_f)", movement)):
            spread = f"median {np.median(ratios):.3g}, range {min(ratios):.3g}-{max(ratios):.3g}"
            print(f"  {label:<34} {spread}")
        speed = part_four()
        print("Part 4: p50, one 7-joint motion, 1 kHz")
        for name, value in speed.items():
            print(f"  {name:<70} {value * 1e3:8.3f} ms")
        base = speed["the same reach with its duration given, limits checked"]
        ratio = speed["duration=None with v/a/j limits, new sigma each call"] / base
        print(f"  duration=None / duration given (limits checked): {ratio:.2f}")
        ratio = (
            speed["duration=None with v/a/j limits, new sigma each call"]
            / speed["the same reach with its duration given, no limits"]
        )
        print(f"  duration=None / duration given (no limits): {ratio:.2f}")


if __name__ == "__main__":
    main("--quick" in sys.argv)
