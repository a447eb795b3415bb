"""Rate limits in the dataset spec (issue 26, item 4): ``motion.max_velocity`` / ``max_acceleration`` /
``max_jerk`` with or without a duration, each motion stretched by its own time scale, and the spec's checks.

Shards are made in this process (:func:`mvreach.dataset.shards.shard_arrays`), and one small dataset end to end
on a local cluster of one worker (127.0.0.1).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import mvreach as mr
import mvreach.dataset as ds
from mvreach.dataset.draws import draw_parameters
from mvreach.dataset.manifest import load_manifest, run_id
from mvreach.dataset.shards import generate_shard, shard_arrays, shard_name
from mvreach.dataset.spec import build_arm

from .conftest import small_spec

pytestmark = pytest.mark.filterwarnings("ignore::mvreach.sigma.lookup.SigmaRangeWarning")  # as the shards do

VELOCITY = [1.2, 1.0, 1.5, 0.9, 2.0, 2.0, 2.0]  # rad/s, per joint
ACCELERATION = 6.0  # rad/s^2
JERK = 150.0  # rad/s^3


def limited(count: int = 12, shard_size: int = 6, **motion: Any) -> dict[str, Any]:
    """The small spec without a duration, with velocity and acceleration limits, float64 samples at 200 Hz."""
    data = small_spec(count=count, shard_size=shard_size, dtype="float64")
    del data["motion"]["durations"]
    data["motion"].update(rate=200.0, max_velocity=VELOCITY, max_acceleration=ACCELERATION)
    data["motion"].update(motion)
    return data


def reach_alone(spec: ds.DatasetSpec, k: int, i: int) -> mr.Motion:
    """Motion ``i`` of shard ``k`` planned by itself, as a user would: ``mr.reach(start, goal, None, ...)``."""
    arm = build_arm(spec.arm)
    drawn = draw_parameters(spec, arm, k)
    return mr.reach(
        drawn["start"][i], drawn["goal"][i], None, sigma=spec.sigma, arm=arm, rate=spec.rate, lag=spec.lag,
        settle=spec.settle, weights=spec.weights, preset=spec.preset, dtype=spec.dtype, **dict(spec.limits),
        timing=spec.timing, shape_duration=spec.shape_duration,
    )  # fmt: skip


def motion_of(arrays: Any, i: int, name: str) -> np.ndarray:
    return np.asarray(arrays.trajectories[name][arrays.offsets[i] : arrays.offsets[i + 1]])


@pytest.mark.parametrize(
    ("motion", "field", "message"),
    [
        ({"max_velocity": 0.0}, "motion.max_velocity", "> 0"),
        ({"max_velocity": -1.0}, "motion.max_velocity", "> 0"),
        ({"max_velocity": [1.0, 2.0]}, "motion.max_velocity", "one value per joint"),
        ({"max_acceleration": "fast"}, "motion.max_acceleration", "a number or a list of 7 numbers"),
        ({"max_acceleration": True}, "motion.max_acceleration", "a number or a list"),
        ({"max_jerk": [1.0, "x", 1, 1, 1, 1, 1]}, "motion.max_jerk", "a number or a list"),
        ({"max_jerk": float("nan")}, "motion.max_jerk", ""),
        ({"max_jerk": 100.0}, "motion.max_jerk", "lag"),  # the paper's law steps its acceleration (reach's rule)
        ({"timing": "fastest"}, "motion.timing", "shape, fixed-sigma"),
        ({"shape_duration": 0.0}, "motion.shape_duration", "> 0"),
        ({"shape_duration": "1 s"}, "motion.shape_duration", "a number"),
        ({"max_speed": 1.0}, "motion.max_speed", "unknown field"),
        ({"duration": 1.0, "shape_duration": 0.8}, "motion.shape_duration", "leave out motion.duration"),
        ({"durations": [0.8, 1.0], "timing": "shape"}, "motion.timing", "leave out motion.duration"),
    ],
)
def test_bad_limits_and_timings_name_the_field(motion: dict[str, Any], field: str, message: str) -> None:
    with pytest.raises(ds.SpecError, match=rf"^{field}: .*{message}"):
        ds.parse_spec(limited(**motion))


def test_no_duration_without_any_limit_names_the_duration() -> None:
    data = small_spec()
    del data["motion"]["durations"]
    data["motion"]["timing"] = "shape"  # a timing asks for limits, but the human arm declares none
    with pytest.raises(ds.SpecError, match=r"^motion\.duration: missing: give duration or durations"):
        ds.parse_spec(data)
    data["motion"]["max_velocity"] = float("inf")  # no limit at all
    with pytest.raises(ds.SpecError, match=r"^motion\.duration: missing: give duration or durations"):
        ds.parse_spec(data)
    del data["motion"]["timing"], data["motion"]["max_velocity"]  # no duration and nothing else: 1 s, as before
    assert ds.parse_spec(data).durations == ds.Durations(values=(1.0,))


def test_each_motion_is_reach_of_its_own_draw_and_meets_the_limits() -> None:
    """Every motion of a shard planned within limits without a duration is ``mr.reach(..., None, ...)`` of its
    own draw to the bit (its own time scale, not its batch's largest), and its velocity and acceleration stay
    within the limits with the binding one used."""
    spec = ds.parse_spec(limited())
    assert spec.durations is None and set(spec.limits) == {"max_velocity", "max_acceleration"}
    arrays = shard_arrays(spec, 1)
    scales = arrays.columns["time_scale"]
    assert len(set(scales)) == len(scales)  # each motion its own k
    used = []
    for i in range(spec.shard_count(1)):
        alone = reach_alone(spec, 1, i)
        assert alone.time_scale == scales[i] and alone.duration == arrays.columns["duration"][i]
        assert alone.settle == arrays.columns["settle"][i]
        assert np.array_equal(alone.sigma, arrays.columns["sigma"][i])
        for name in ("t", "q", "qd", "qdd", "hand"):
            assert np.array_equal(getattr(alone, name), motion_of(arrays, i, name)), name
        velocity = np.abs(motion_of(arrays, i, "qd")).max(axis=0) / np.asarray(VELOCITY)
        acceleration = np.abs(motion_of(arrays, i, "qdd")).max(axis=0) / ACCELERATION
        assert velocity.max() <= 1 + 1e-9 and acceleration.max() <= 1 + 1e-9
        used.append(max(velocity.max(), acceleration.max()))
    assert min(used) > 0.97  # sampled at 200 Hz: the continuous peak lies between samples


def test_jerk_limits_with_a_lag_and_a_shape_duration() -> None:
    spec = ds.parse_spec(limited(count=4, shard_size=4, max_jerk=JERK, lag=0.05, shape_duration=0.8, settle=0.2))
    arrays = shard_arrays(spec, 0)
    for i in range(4):
        alone = reach_alone(spec, 0, i)
        assert np.array_equal(alone.q, motion_of(arrays, i, "q"))
        peaks = np.abs(alone.qddd).max(axis=0) / JERK
        assert peaks.max() <= 1 + 1e-9
        # the settling time given is the shape's, at shape_duration, stretched with the motion
        assert arrays.columns["settle"][i] == pytest.approx(0.2 * arrays.columns["time_scale"][i], rel=1e-12)
        assert arrays.columns["duration"][i] == pytest.approx(0.8 * arrays.columns["time_scale"][i], rel=1e-12)


def test_fixed_sigma_timing_plans_each_motion_by_its_search() -> None:
    spec = ds.parse_spec(limited(count=3, shard_size=3, timing="fixed-sigma", sigma=0.2))
    arrays = shard_arrays(spec, 0)
    assert np.all(arrays.columns["time_scale"] == 1.0)
    for i in range(3):
        assert arrays.columns["duration"][i] == reach_alone(spec, 0, i).duration


def test_a_duration_with_limits_is_checked_as_reach_checks_it() -> None:
    """A duration given with limits keeps its batches; a duration too short for the limits is refused up front
    (the probe motions), naming the field and the shortest motion of the same shape."""
    spec = ds.parse_spec(limited(duration=1.5, max_velocity=10.0, max_acceleration=1000.0))
    assert spec.durations == ds.Durations(values=(1.5,))
    assert np.all(shard_arrays(spec, 0).columns["duration"] == 1.5)
    with pytest.raises(ds.SpecError, match=r"^motion\.duration: duration = 0\.5 s breaks a limit") as error:
        ds.parse_spec(limited(duration=0.5))
    # its way out in the spec's words
    assert "leave out motion.duration and set motion.shape_duration = 0.5, motion.settle = 0.3" in str(error.value)


def test_the_arms_own_limits_apply_as_in_reach() -> None:
    """On the Panda (URDF velocity limits) an acceleration limit alone plans within the arm's velocity limits
    too, as reach does with the arm's own limits."""
    arm = build_arm({"name": "panda"})
    low, high = arm.limits[:, 0] + 0.3, arm.limits[:, 0] + 0.9
    data = limited(count=4, shard_size=4)
    data.update(arm={"name": "panda"}, start={"low": list(low), "high": list(high)},
                goal={"low": list(high - 0.2), "high": list(high + 1.2)})  # fmt: skip
    del data["motion"]["max_velocity"]
    spec = ds.parse_spec(data)
    arrays = shard_arrays(spec, 0)
    for i in range(4):
        alone = mr.reach(
            draw_parameters(spec, arm, 0)["start"][i], draw_parameters(spec, arm, 0)["goal"][i], None, arm=arm,
            sigma="auto", rate=spec.rate, dtype="float64", max_acceleration=ACCELERATION,
        )  # fmt: skip
        assert np.array_equal(alone.q, motion_of(arrays, i, "q"))
        assert (np.abs(motion_of(arrays, i, "qd")).max(axis=0) / arm.max_velocity).max() <= 1 + 1e-9


def test_the_spec_digest_and_the_manifest_cover_the_limits(tmp_path: Path) -> None:
    """A rerun with another limit is another dataset: another run id, and a folder of the first refuses it."""
    first = ds.parse_spec(limited(count=2, shard_size=2))
    other = ds.parse_spec(limited(count=2, shard_size=2, max_acceleration=ACCELERATION * 1.01))
    shape = ds.parse_spec(limited(count=2, shard_size=2, shape_duration=0.9))
    out = tmp_path / "data"
    assert len({run_id(first, out), run_id(other, out), run_id(shape, out)}) == 3
    (out / "shards").mkdir(parents=True)
    _, digest = generate_shard(first, 0, str(out / "shards"))
    ds.manifest.write_manifest(out, first, {shard_name(0, first.format): digest}, complete=True)
    assert load_manifest(out, first) == {shard_name(0, first.format): digest}
    for changed in (other, shape):
        with pytest.raises(ds.SpecError, match=r"^out: .* holds a dataset of another spec"):
            load_manifest(out, changed)


def test_the_memory_check_uses_the_stretched_durations() -> None:
    """Without durations the probes' stretched durations bound a shard: limits so low that one motion lasts
    hours are refused up front, naming the way out."""
    with pytest.raises(ds.SpecError, match=r"^motion\.rate: one motion of up to .* raise the limits"):
        ds.parse_spec(limited(count=1, shard_size=1, max_velocity=1e-7, rate=1000.0))
    with pytest.raises(ds.SpecError, match=r"^shard_size: a shard of 40 motions"):
        ds.parse_spec(limited(count=40, shard_size=40, max_velocity=1e-2, rate=1000.0))


def test_a_limited_spec_runs_end_to_end_and_reads_back(tmp_path: Path) -> None:
    """Generated on the local cluster of one worker (127.0.0.1), verified and read back: the stored duration,
    settling time and time scale of every motion are those of reach alone."""
    spec = ds.parse_spec(limited(count=6, shard_size=3))
    out = tmp_path / "data"
    ds.generate(spec, out, workers=1, progress=False)
    assert ds.verify(out) == []
    frame = ds.open_dataset(out)
    assert list(frame.motion) == list(range(6))
    for motion in range(6):
        alone = reach_alone(spec, motion // 3, motion % 3)
        row = frame.iloc[motion]
        assert (row.duration, row.settle, row.time_scale) == (alone.duration, alone.settle, alone.time_scale)
        assert np.array_equal(np.stack(row.q), alone.q)
        assert row.t[-1] == pytest.approx(alone.duration + alone.settle, abs=1e-12)


def test_the_memory_estimate_without_durations_covers_a_shards_samples(monkeypatch: pytest.MonkeyPatch) -> None:
    """The probes' longest stretched motion, counted for every motion of a shard, is above the samples the shard
    holds, and above nine in ten of its motions: with sigma = "auto", whose stretches range widely (a joint that
    barely moves gets a tiny sigma), and with one sigma."""
    from mvreach.dataset import probe

    seen: dict[str, Any] = {}
    check = probe.check_shard_memory

    def spy(spec: ds.DatasetSpec, n: int, d: int, longest: Any = None) -> None:
        seen["longest"] = longest
        check(spec, n, d, longest)

    monkeypatch.setattr(probe, "check_shard_memory", spy)
    for sigma in ("auto", 0.3):
        spec = ds.parse_spec(limited(count=200, shard_size=200, rate=50.0, sigma=sigma))
        t_f, settle = seen["longest"]
        arrays = shard_arrays(spec, 0)
        assert t_f >= 0.8 and 200 * (np.floor((t_f + settle) * spec.rate) + 2) >= arrays.offsets[-1], sigma
        # not a bound on the longest motion, but above nine in ten (the corners alone: 3.9 s against 5.3 s here)
        whole = arrays.columns["duration"] + arrays.columns["settle"]
        assert t_f + settle >= np.percentile(whole, 90), sigma
