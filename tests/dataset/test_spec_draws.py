"""Duration distributions and Monte Carlo noise samples of a dataset spec (no cluster: one shard in process)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import mvreach as mr
import mvreach.dataset as ds
from mvreach.dataset.parquet import arrow_table
from mvreach.dataset.shards import shard_arrays

from .conftest import small_spec


def shard_table(spec: ds.DatasetSpec, k: int) -> Any:
    """Shard ``k`` as the Arrow table of its Parquet file."""
    return arrow_table(shard_arrays(spec, k))


def duration_spec(durations: object, count: int = 400) -> ds.DatasetSpec:
    data = small_spec(count=count, shard_size=count)
    data["motion"]["durations"] = durations
    return ds.parse_spec(data)


def test_a_continuous_duration_range_is_uniform() -> None:
    spec = duration_spec({"low": 0.6, "high": 1.4})
    draws = spec.durations.draw(np.random.default_rng(1), 20_000)
    assert draws.min() >= 0.6 and draws.max() <= 1.4
    # uniform on [0.6, 1.4]: mean 1.0, sd 0.8 / sqrt(12) = 0.231; 20,000 draws give a standard error of 0.0016
    assert abs(draws.mean() - 1.0) < 5 * 0.231 / np.sqrt(20_000)
    assert abs(draws.std() - 0.8 / np.sqrt(12)) < 0.005
    assert np.unique(draws).size == draws.size


def test_a_duration_grid_takes_every_step_with_equal_probability() -> None:
    spec = duration_spec({"low": 0.6, "high": 1.0, "step": 0.1})
    draws = spec.durations.draw(np.random.default_rng(2), 50_000)
    values, counts = np.unique(np.round(draws, 12), return_counts=True)
    np.testing.assert_allclose(values, [0.6, 0.7, 0.8, 0.9, 1.0], atol=1e-12)
    # binomial counts of p = 1/5 out of 50,000: sd 89; 5 sd
    assert np.all(np.abs(counts - 10_000) < 5 * np.sqrt(50_000 * 0.2 * 0.8))


def test_each_motion_has_its_own_duration_and_lands_at_its_goal() -> None:
    spec = duration_spec({"low": 0.7, "high": 1.1}, count=12)
    frame = shard_table(spec, 0).to_pandas()
    assert frame.duration.nunique() == 12
    for row in frame.itertuples():
        t, q, qd = np.asarray(row.t), row.q.reshape(-1, 7), row.qd.reshape(-1, 7)  # flat list columns
        assert t[-1] == pytest.approx(row.duration + row.settle, abs=1e-12)
        assert t.shape[0] == q.shape[0] == qd.shape[0]
        np.testing.assert_allclose(q[-1], row.goal, atol=1e-9)
        assert np.abs(qd[-1]).max() == 0.0
        # the same motion planned on its own
        alone = mr.reach(row.start, row.goal, row.duration, sigma=np.asarray(row.sigma), arm=mr.load_arm("human"),
                         rate=50.0)  # fmt: skip
        np.testing.assert_allclose(q, alone.q, atol=1e-12)


@pytest.mark.parametrize(
    ("durations", "field"),
    [
        ({"low": 1.0}, "motion.durations.high"),
        ({"low": 1.2, "high": 1.0}, "motion.durations.low"),
        ({"low": 0.5, "high": 1.0, "step": 0.0}, "motion.durations.step"),
        ({"low": 0.5, "high": 1.0, "shape": "normal"}, "motion.durations.shape"),
        ({"low": -0.5, "high": 1.0}, "motion.durations.low"),
        ([], "motion.durations"),
    ],
)
def test_bad_duration_distributions_name_the_field(durations: object, field: str) -> None:
    with pytest.raises(ds.SpecError, match=rf"^{field}: "):
        duration_spec(durations)


@pytest.mark.parametrize(("noise", "field"), [({"samples": 0}, "noise.samples"), ({"sample": 3}, "noise.sample"),
                                              ({"samples": 2.5}, "noise.samples")])  # fmt: skip
def test_bad_noise_tables_name_the_field(noise: dict[str, object], field: str) -> None:
    with pytest.raises(ds.SpecError, match=rf"^{field}: "):
        ds.parse_spec(small_spec(noise=noise))


def test_noise_samples_match_the_exact_endpoint_moments() -> None:
    """The Monte Carlo paths of each motion against :func:`mvreach.endpoint_moments` of its law."""
    samples = 400
    spec = ds.parse_spec(small_spec(count=2, shard_size=2, noise={"samples": samples}, dtype="float64"))
    table = shard_table(spec, 0)
    frame = table.to_pandas()
    assert table.schema.field("noise_q").metadata == {b"sample_width": b"7"}
    for row in frame.itertuples():
        t = np.asarray(row.noise_t)
        paths = np.array([path.reshape(-1, 7) for path in row.noise_q])  # K flat paths
        hands = np.array([path.reshape(-1, 3) for path in row.noise_hand])
        assert paths.shape == (samples, t.size, 7) and hands.shape == (samples, t.size, 3)
        assert t[-1] == pytest.approx(row.duration, abs=1e-12)
        # the stored times are the motion's own samples over [0, t_f] (50 Hz), and every path starts at rest there
        np.testing.assert_allclose(t, np.asarray(row.t)[: t.size], atol=1e-12)
        np.testing.assert_array_equal(paths[:, 0], np.broadcast_to(row.start, (samples, 7)))
        np.testing.assert_allclose(hands, mr.load_arm("human").fk(paths), atol=1e-12)
        mean, cov = mr.endpoint_moments(row.start, row.target, row.duration, np.asarray(row.sigma))
        spread = np.sqrt(np.diag(cov)[:7])
        # sample mean: 5 standard errors, plus the Euler bias (< 0.5 % of the amplitude, mvreach.stochastic.simulate)
        amplitude = np.abs(np.asarray(row.target) - row.start)
        bound = 5 * spread / np.sqrt(samples) + 0.005 * amplitude + 1e-12
        assert np.all(np.abs(paths[:, -1].mean(axis=0) - mean[:7]) <= bound)
        # the spread is of the law's size: heavy tails make the sample sd scatter (docs/method.md), so a factor 2
        assert np.all(paths[:, -1].std(axis=0) < 2 * spread) and np.all(paths[:, -1].std(axis=0) > spread / 2)


def test_noise_samples_are_deterministic_per_shard() -> None:
    spec = ds.parse_spec(small_spec(count=4, shard_size=2, noise={"samples": 3}))
    first, again, other = shard_table(spec, 0), shard_table(spec, 0), shard_table(spec, 1)
    assert first.equals(again)
    assert not np.array_equal(first.column("noise_q").to_pylist()[0], other.column("noise_q").to_pylist()[0])
