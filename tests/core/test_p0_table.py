"""The P0 table (mvreach.core.p0_table): a new sigma reads tabulated curves instead of integrating.

References: the curve integrated for the same P0 (the bank, RK4 at the accurate step), the raw gain equations
solved backward by DOP853 (tests/references/gains.py), and the law's value from those raw gains (eq. 44).
The table's own error is its Lagrange interpolation in ln P0 (degree 7, spacing 1/8: about 3e-9 relative at
worst, measured when the table was designed) on top of the bank's RK4 error (about 1e-9); the bounds below are
the issue's 1e-7 for the gains against the raw equations, and 1e-8 against the bank's curve.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from references.gains import reference_gains, reference_k, reference_law

import mvreach as mr
import mvreach.core.gains
import mvreach.core.p0_table as p0_table
from mvreach.core import universal
from mvreach.core.profile import tau_step


def _banked(p0: float) -> tuple[np.ndarray, int, float]:
    """(block, rows, step) of the curve integrated for p0 until steady (the bank's integration)."""
    step = float(tau_step(p0))
    block, used, status = universal._header_and_curve(False, p0, 0.0, 0.0, step, 100_000)
    assert status == universal.STEADY
    return block, used, step


def _table_curves(p0, duration: float = 1.0) -> universal.Curves | None:
    """The table's curves for joints of sigma 1 with these P0 (position weights P0, velocity weights 1)."""
    p0 = np.atleast_1d(np.asarray(p0, dtype=float))
    found = p0_table.TABLE.curves(np.ones(p0.shape[0]), np.concatenate([p0, np.ones(p0.shape[0])]), duration)
    return None if found is None else found[0]


def _states(curves: universal.Curves, joint: int, taus: np.ndarray) -> np.ndarray:
    out, scratch = np.empty((2, 8)), np.empty((2, 8))
    values = []
    for tau in taus:
        universal.sample(
            False, curves.array, curves.offsets[joint], curves.weights[joint], curves.counts[joint],
            curves.rows[joint], curves.steps[joint], tau, out, scratch,
        )  # fmt: skip
        values.append(out.copy())
    return np.array(values)  # (K, 2, 8): values and slopes


# P0 at nodes, between nodes, at the ends and at the segment boundaries of the table
P0S = [p0_table.MIN_P0, 3.3e-4, 0.01, math.exp(-16 * p0_table.LOG_STEP), 0.1234, 0.25, 0.2500001, 0.6, 1.0, 2.2,
       p0_table.MAX_P0]  # fmt: skip


def test_tabled_curves_equal_the_curves_integrated_for_their_p0():
    """All eight columns (values and tau-slopes) over the table's whole tau range, within 1e-8 relative."""
    taus = np.linspace(0.0, p0_table.TAU_END, 1201)
    curves = _table_curves(P0S, p0_table.TAU_END)
    assert curves is not None and (curves.counts == p0_table.STENCIL).all()
    for joint, p0 in enumerate(P0S):
        block, rows, step = _banked(p0)
        exact = _states(universal.Curves.single(block, np.array([1]), np.array([rows]), np.array([step])), 0, taus)
        tabled = _states(curves, joint, taus)
        error = np.abs(tabled - exact) / np.maximum(1.0, np.abs(exact))
        assert error[:, 0].max() < 1e-8, (p0, error[:, 0].max(axis=0))
        # the slopes between rows are the Hermite interpolant's, O(h^3) at the table's stored step (1.55 times the
        # bank's at P0 <= 1/4): gains' rates only (the law reads values)
        assert error[:, 1].max() < 1e-6, (p0, error[:, 1].max(axis=0))


def test_a_node_p0_reads_its_own_curve():
    """At a node the Lagrange weights are one and zeros: the stored rows themselves."""
    curves = _table_curves(math.exp(-20 * p0_table.LOG_STEP))
    assert curves is not None
    weights = curves.weights[0]
    assert np.count_nonzero(weights) == 1 and weights.max() == 1.0


def test_outside_the_table_solve_gains_takes_the_bank():
    """P0 beyond the table (or t_f / sigma beyond TAU_END, or a lag) is not tabled."""
    assert _table_curves(p0_table.MIN_P0 * 0.99) is None
    assert _table_curves(p0_table.MAX_P0 * 1.01) is None
    assert _table_curves([0.1, 0.2], p0_table.TAU_END * 1.01) is None
    assert _table_curves([0.1, 0.2], p0_table.TAU_END) is not None
    assert mr.solve_gains([0.2], 0.5, [1.0]).curves.counts[0] == p0_table.STENCIL
    assert mr.solve_gains([0.2], 0.5, [1.0], lag=0.05).curves.counts[0] == 1
    assert mr.solve_gains([0.01], 0.8, [1.0]).curves.counts[0] == 1  # t_f / sigma = 80


@pytest.mark.parametrize("with_velocity", [False, True])
def test_tabled_gains_match_the_raw_gain_equations(with_velocity):
    """k_i1..k_i5 and k0 within 1e-7 of each one's largest magnitude (DOP853, rtol 1e-12), for new sigmas whose
    P0 spread over all three segments, and the law within 1e-7 of eq. 44 from the raw gains."""
    rng = np.random.default_rng(41)
    for _ in range(3):
        n = 4
        sigma = rng.uniform(0.02, 0.6, n)
        duration = float(rng.uniform(0.3, 1.2))
        goal = rng.uniform(-1.0, 1.0, 2 * n if with_velocity else n)
        weights = np.concatenate([np.ones(n), np.full(n, 0.1)])
        gains = mr.solve_gains(sigma, duration, goal, weights)
        assert (gains.curves.counts == p0_table.STENCIL).all()
        reference = reference_gains(sigma, duration, goal, weights)
        k, k0 = reference_k(reference, gains.t, n)
        scale = np.abs(k).max(axis=0)
        assert (np.abs(gains.k - k).max(axis=0) / scale).max() < 1e-7
        assert np.abs(gains.k0 - k0).max() / np.abs(k0).max() < 1e-7
        law = mr.FeedbackLaw(gains)
        for t in rng.uniform(0.0, duration, 5):
            q, qd = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
            expected = reference_law(reference, n, sigma, t, q, qd)
            np.testing.assert_allclose(law(float(t), q, qd), expected, rtol=1e-7, atol=1e-7 * np.abs(expected).max())


def test_the_table_is_cached_on_disk_and_checked(tmp_path, monkeypatch):
    """Built once and saved under MVREACH_CACHE_DIR; a second process's table reads the file (the same bits);
    a damaged or stale file is rebuilt; MVREACH_CACHE_DIR empty writes nothing."""
    monkeypatch.setenv("MVREACH_CACHE_DIR", str(tmp_path))
    path = p0_table.cache_path()
    assert path is not None and path.parent == tmp_path and f"v{p0_table.TABLE_VERSION}" in path.name
    built = p0_table.P0Table().array
    assert path.exists()
    np.testing.assert_array_equal(np.load(path), built)
    saved = path.stat().st_mtime_ns
    np.testing.assert_array_equal(p0_table.P0Table().array, built)
    assert path.stat().st_mtime_ns == saved  # read, not rebuilt
    stale = built.copy()
    stale[5, 0] += 1e-12  # the first curve differs from a fresh integration
    np.save(path, stale)
    np.testing.assert_array_equal(p0_table.P0Table().array, built)
    path.write_bytes(b"not a table")
    np.testing.assert_array_equal(p0_table.P0Table().array, built)
    np.testing.assert_array_equal(np.load(path), built)
    monkeypatch.setenv("MVREACH_CACHE_DIR", "")
    assert p0_table.cache_path() is None


def test_a_new_sigma_is_planned_without_integrating_a_curve(monkeypatch):
    """The point of the table: solve_gains and FeedbackLaw with a sigma never seen before bank nothing."""
    bank = universal.ProfileBank(lag_law=False)
    monkeypatch.setattr(mvreach.core.gains, "PAPER", bank)
    law = mr.FeedbackLaw(mr.solve_gains([0.1234567, 0.2345678], 1.0, [0.3, -0.2]))
    law(0.5, np.zeros(2), np.zeros(2))
    assert bank._used == 1  # nothing banked
