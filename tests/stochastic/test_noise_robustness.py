"""simulate() and the exact moments at the edges: coarse output rates, stiff laws, huge and tiny amplitudes.

References: the exact moments of mvreach.stochastic.moments (the noise-free mean and the Ito covariance) and, for the
Euler-Maruyama scheme itself, the exact moment recursion of the scheme (:func:`scheme_moments`, written here
from the update formulas of stochastic.simulate), whose mean and covariance are what a Monte Carlo sample estimates.

Monte Carlo bounds. The endpoint distribution is heavy-tailed (docs/method.md, "The endpoint distribution is
heavy-tailed"): at t_f / sigma = 10 and 400 samples, |z| with the exact standard error exceeds 5 in 0.2 % of
seeds (up to 11.6 in 2000 seeds), because
one rare large sample moves the mean by many standard errors. Such a sample raises the sample standard deviation
as much, so means are tested with the standard error ``max(exact, sample) / sqrt(S)``: measured over the same
2000 seeds its largest |t| is 2.5 (1.3 at t_f / sigma = 40), and a tail no sample reaches can bias the mean by
about one exact standard error at most. The bound used is 5. Variances are tested at t_f / sigma <= 2 only, with
the chi-square interval of a sample variance whose degrees of freedom are reduced by the kurtosis,
``nu = 2 (S - 1) / (kurtosis - 1)`` (nu = S - 1 for normal data), at probability 1e-6 each side.
"""

from __future__ import annotations

import dataclasses
import time
import tracemalloc

import numpy as np
import pytest
from hypothesis import Phase, given, settings
from hypothesis import strategies as st
from references.fuzz import budget
from scipy import stats

import mvreach as mr
from mvreach.stochastic import moments as moments_module
from mvreach.stochastic import simulate as noise_module

#: Bound on |mean - expected| in standard errors max(exact, sample) / sqrt(S) (module docstring).
MEAN_BOUND = 5.0
#: One-sided probability of the variance interval.
VARIANCE_TAIL = 1e-6


def scheme_moments(start, goal, duration, sigma, lag, ensemble):
    """Exact mean and covariance of one joint's endpoint state (e, qd[, qdd]) under the Euler-Maruyama scheme of
    simulate() with the ensemble's step: gains at every step's start, noise sqrt(sigma h) |u| on qd (lag 0) or
    on the command through the lag."""
    law = mr.FeedbackLaw(mr.solve_gains(sigma, duration, [goal], lag=lag))
    h = ensemble.step
    steps = round(duration / h)
    gains = law.feedback(np.arange(steps) * h)[:, 0]
    d = 3 if lag > 0 else 2
    mean = np.zeros(d)
    mean[0] = start - goal
    cov = np.zeros((d, d))
    transition = np.eye(d) + np.eye(d, k=1) * h
    noise = sigma * h / (lag**2 if lag > 0 else 1.0)
    for gain in gains:
        k = gain[:d]
        if lag > 0:
            transition[2] = [-k[0] * h / lag, -k[1] * h / lag, 1.0 - (1.0 + k[2]) * h / lag]
        else:
            transition[1] = [-k[0] * h, 1.0 - k[1] * h]
        control = k @ (cov + np.outer(mean, mean)) @ k  # E[u^2]
        mean = transition @ mean
        cov = transition @ cov @ transition.T
        cov[-1, -1] += noise * control
    mean[0] += goal
    return mean, cov


def assert_mean_within(sample, expected, variance, bias=0.0):
    """|sample mean - expected| <= MEAN_BOUND max(sqrt(variance), sample sd) / sqrt(S) + |bias|, per column,
    plus the rounding of a mean of S numbers."""
    n_samples = sample.shape[0]
    spread = np.maximum(np.sqrt(variance), sample.std(axis=0, ddof=1))
    error = np.abs(sample.mean(axis=0) - expected)
    rounding = 1e-14 * np.abs(expected)
    bound = MEAN_BOUND * spread / np.sqrt(n_samples) + np.abs(bias) + rounding
    assert np.all(error <= bound), (error, spread, bias)


def variance_interval(sample):
    """(low, high) factors: the true variance lies in [sample variance / high, sample variance / low]."""
    n_samples = sample.shape[0]
    centred = sample - sample.mean()
    kurtosis = max(3.0, float(np.mean(centred**4) / np.mean(centred**2) ** 2))
    dof = 2.0 * (n_samples - 1) / (kurtosis - 1.0)
    return stats.chi2.ppf(VARIANCE_TAIL, dof) / dof, stats.chi2.ppf(1.0 - VARIANCE_TAIL, dof) / dof


def assert_psd(cov):
    """Symmetric, variances >= 0 (so their square roots are numbers), eigenvalues >= 0 to rounding."""
    assert np.array_equal(cov, np.swapaxes(cov, -1, -2))
    assert np.all(np.diagonal(cov, axis1=-2, axis2=-1) >= 0.0)
    assert np.all(np.isfinite(np.sqrt(np.diagonal(cov, axis1=-2, axis2=-1))))
    eigenvalues = np.linalg.eigvalsh(cov)
    assert np.all(eigenvalues[..., 0] >= -1e-14 * np.maximum(eigenvalues[..., -1], 1e-300))


# --- simulate() with an output step at or above 2 sigma (the law's stiffness is about 1/sigma) ---------------------


@pytest.mark.parametrize("sigma", [2e-4, 5e-4])
def test_issue_reproducers_are_finite_and_match_the_exact_moments(sigma):
    """Issue 11: dt = 1 ms at sigma = 2e-4 gave NaN and 2e298, at 5e-4 a std of 0.11 for an exact 0. At
    t_f / sigma = 1600-4000 the exact mean is at the goal and the variance 0 to float precision."""
    ensemble = mr.simulate([0.0], [1.0], 0.8, sigma, n_samples=100, seed=1)
    assert ensemble.substeps > 1 and ensemble.step * 2.0 / sigma <= noise_module.STEP_FRACTION * (1 + 1e-12)
    np.testing.assert_allclose(ensemble.t, np.linspace(0.0, 0.8, 101), rtol=0, atol=1e-12)  # the requested rate
    endpoint = ensemble.endpoint
    assert np.isfinite(ensemble.q).all() and np.isfinite(ensemble.qd).all()
    mean, cov = mr.endpoint_moments([0.0], [1.0], 0.8, sigma)
    assert abs(mean[0] - 1.0) < 1e-12 and np.abs(cov).max() < 1e-24
    np.testing.assert_allclose(endpoint.mean(axis=0), mean, atol=1e-12)
    assert endpoint.std(axis=0).max() < 1e-12


def test_one_output_step_of_two_sigma_gives_the_exact_mean_and_variance():
    """t_f = dt = 2 sigma: one output step, split so that the scheme is stable and accurate. Old behaviour: one
    Euler step, so the endpoint position was the start itself."""
    sigma, duration, n_samples = 0.02, 0.04, 20000
    ensemble = mr.simulate([0.0], [1.0], duration, sigma, n_samples=n_samples, seed=5, dt=duration)
    assert ensemble.t.tolist() == [0.0, duration] and ensemble.substeps >= 40
    mean, cov = mr.endpoint_moments([0.0], [1.0], duration, sigma)
    em_mean, em_cov = scheme_moments(0.0, 1.0, duration, sigma, 0.0, ensemble)
    bias = em_mean - mean
    assert np.all(np.abs(bias) <= 0.02 * np.array([1.0, 1.0 / sigma]))  # the scheme's accuracy (stochastic.simulate)
    assert_mean_within(ensemble.endpoint, mean, np.diag(em_cov), bias)
    for component in range(2):
        sample = ensemble.endpoint[:, component]
        low, high = variance_interval(sample)
        relative_bias = em_cov[component, component] / cov[component, component]
        assert 0.9 < relative_bias < 1.1  # h = sigma / 40: 5.6 % and 8.1 % here (stochastic.simulate)
        ratio = sample.var(ddof=1) / cov[component, component]
        assert low * min(1.0, relative_bias) <= ratio <= high * max(1.0, relative_bias), (component, ratio)


def test_lag_law_with_a_step_beyond_its_relaxation_time():
    """The lag law relaxes at 1/lag + 1/sigma = 255 1/s: dt = 10 ms made qdd <- -1.55 qdd per step (NaN)."""
    sigma, lag, duration, n_samples = 0.2, 0.004, 0.4, 4000
    ensemble = mr.simulate([0.0], [1.0], duration, sigma, n_samples=n_samples, seed=2, dt=0.01, lag=lag)
    assert ensemble.qdd is not None and np.isfinite(ensemble.endpoint).all()
    assert ensemble.step * (1.0 / lag + 1.0 / sigma) <= noise_module.STEP_FRACTION / 2.0 * (1 + 1e-12)
    mean, cov = mr.endpoint_moments([0.0], [1.0], duration, sigma, lag=lag)
    em_mean, em_cov = scheme_moments(0.0, 1.0, duration, sigma, lag, ensemble)
    bias = em_mean - mean
    assert np.all(np.abs(bias) <= 0.02 * np.array([1.0, 1.0 / sigma, 1.0 / sigma**2]))
    assert_mean_within(ensemble.endpoint, mean, np.diag(em_cov), bias)
    for component in range(3):
        sample = ensemble.endpoint[:, component]
        low, high = variance_interval(sample)
        relative_bias = em_cov[component, component] / cov[component, component]
        assert 0.95 < relative_bias < 1.05  # the lag sets the step: h = 2e-4 s = sigma / 1020
        ratio = sample.var(ddof=1) / cov[component, component]
        assert low * min(1.0, relative_bias) <= ratio <= high * max(1.0, relative_bias), (component, ratio)


def test_substeps_are_the_fine_run_stored_at_the_requested_rate():
    """The same answer two ways: dt = 10 ms split into m steps equals dt = h stored every m steps (same draws)."""
    arguments = {"start": [0.0, 0.3], "goal": [1.0, -0.2], "duration": 0.1, "sigma": [0.01, 0.02], "n_samples": 50}
    coarse = mr.simulate(**arguments, seed=4, dt=0.01)
    assert coarse.substeps > 1
    np.testing.assert_allclose(coarse.t, np.linspace(0.0, 0.1, 11), rtol=0, atol=1e-15)
    fine = mr.simulate(**arguments, seed=4, dt=coarse.step, save_every=coarse.substeps)
    assert fine.substeps == 1 and fine.step == pytest.approx(coarse.step, rel=1e-12)
    np.testing.assert_allclose(fine.t, coarse.t, rtol=0, atol=1e-15)
    np.testing.assert_allclose(fine.q, coarse.q, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(fine.qd, coarse.qd, rtol=1e-9, atol=1e-9)


# --- simulate(): input checks and bounded time and memory -----------------------------------------------------------


def test_extreme_horizon_is_refused_at_once(monkeypatch):
    """t_f / sigma = 1e5 needs 4e6 stable Euler-Maruyama steps: a clear error, before the gains are solved.
    Old behaviour: 1000 unstable steps, NaN returned. Timed in this process's CPU time, which other work on the
    machine does not stretch."""

    def solve_gains(*args, **kwargs):
        raise AssertionError("simulate solved the gains before refusing the horizon")

    monkeypatch.setattr(noise_module, "solve_gains", solve_gains)
    started = time.process_time()
    with pytest.raises(ValueError, match=r"MAX_STEPS.*dt = 0\.001 s.*sigma = \[1\.e-05\]") as caught:
        mr.simulate([0.0], [1.0], 1.0, 1e-5, n_samples=10, seed=0)
    assert "endpoint_moments" in str(caught.value)
    assert time.process_time() - started < 5.0  # milliseconds of CPU; generous


def test_tiny_output_step_is_refused():
    with pytest.raises(ValueError, match=r"MAX_STEPS.*dt = 1e-12 s"):
        mr.simulate([0.0], [1.0], 0.8, 0.2, n_samples=10, dt=1e-12)


def test_huge_ensemble_is_refused_before_allocating():
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match=r"n_samples = 1000000000000 .*MAX_BYTES"):
            mr.simulate([0.0], [1.0], 0.8, 0.2, n_samples=10**12)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 50 * 2**20


def test_too_much_work_is_refused(monkeypatch):
    """n_samples x n x steps beyond MAX_WORK (4e9, about two minutes) is refused; here with a lowered bound."""
    monkeypatch.setattr(noise_module, "MAX_WORK", 10_000)
    with pytest.raises(ValueError, match=r"n_samples x n x steps = 20 x 2 x 800 = 3.2e\+04 .*MAX_WORK"):
        mr.simulate([0.0, 0.0], [1.0, 1.0], 0.8, 0.2, n_samples=20)
    assert mr.simulate([0.0, 0.0], [1.0, 1.0], 0.8, 0.2, n_samples=6).q.shape == (6, 101, 2)  # 9,600: accepted


@pytest.mark.parametrize(
    "kwargs,error,match",
    [
        ({"n_samples": 0}, ValueError, "n_samples must be an integer >= 1"),
        ({"n_samples": -3}, ValueError, "n_samples"),
        ({"n_samples": 2.0}, TypeError, "n_samples"),
        ({"n_samples": True}, TypeError, "n_samples"),
        ({"seed": 1.5}, TypeError, "seed must be an integer"),
        ({"seed": "x"}, TypeError, "seed"),
        ({"seed": True}, TypeError, "seed"),
        ({"seed": -1}, ValueError, "seed must be an integer >= 0"),
        ({"seed": np.random.RandomState(0)}, TypeError, "seed"),
        ({"save_every": 0}, ValueError, "save_every"),
        ({"save_every": 1.5}, TypeError, "save_every"),
        ({"progress": "yes"}, TypeError, "progress must be True or False"),
    ],
)
def test_simulate_names_the_bad_argument(kwargs, error, match):
    arguments = {"start": [0.0], "goal": [1.0], "duration": 0.5, "sigma": 0.2, "n_samples": 10}
    arguments.update(kwargs)
    with pytest.raises(error, match=match):
        mr.simulate(**arguments)


def test_zero_amplitude_stays_at_the_goal():
    ensemble = mr.simulate([0.3, -1.0], [0.3, 0.5], 0.4, [0.01, 0.2], n_samples=20, dt=0.02, lag=0.01)
    assert np.all(ensemble.q[:, :, 0] == 0.3) and np.all(ensemble.qd[:, :, 0] == 0.0)
    assert np.all(ensemble.qdd[:, :, 0] == 0.0) and np.isfinite(ensemble.q).all()


def test_numpy_integer_counts_and_seeds_are_accepted():
    first = mr.simulate([0.0], [1.0], 0.2, 0.2, n_samples=np.int64(5), seed=np.uint32(3), save_every=np.int16(4))
    again = mr.simulate([0.0], [1.0], 0.2, 0.2, n_samples=5, seed=3, save_every=4)
    np.testing.assert_array_equal(first.q, again.q)


# --- endpoint_moments / state_moments -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "start,goal,duration,sigma",
    [
        (0.0, 0.2488, 0.4288, 0.00298),  # fuzz find: var(qd) = -9.5e-15
        (0.0, 1.0, 0.8, 2e-4),  # var(q) = -1.3e-30
        (0.0, -2.984, 36.67, 0.3347),  # var(q) = -3.1e-17
    ],
)
def test_covariances_are_positive_semidefinite(start, goal, duration, sigma):
    mean, cov = mr.endpoint_moments([start], [goal], duration, sigma)
    assert_psd(cov)
    moments = mr.state_moments([start], [goal], duration, sigma)
    assert_psd(moments.cov)
    np.testing.assert_array_equal(moments.cov[-1], cov)


def test_clipping_keeps_psd_blocks_and_refuses_large_negative_eigenvalues():
    rng = np.random.default_rng(0)
    factor = rng.normal(size=(5, 3, 3))
    psd = factor @ np.swapaxes(factor, -1, -2)
    np.testing.assert_array_equal(moments_module.positive_semidefinite(psd), psd)  # symmetric already
    values, vectors = np.linalg.eigh(psd)

    def with_lowest(fraction):
        changed = values.copy()
        changed[:, 0] = -fraction * changed[:, -1]
        return (vectors * changed[:, None, :]) @ np.swapaxes(vectors, -1, -2)

    rounding = with_lowest(1e-10)  # below the tolerance (1e-8 of the largest eigenvalue): clipped
    clipped = moments_module.positive_semidefinite(rounding)
    assert_psd(clipped)
    np.testing.assert_allclose(clipped, rounding, rtol=0, atol=2e-10 * values.max())
    with pytest.raises(ValueError, match="not integrated accurately"):
        moments_module.positive_semidefinite(with_lowest(1e-6))


def test_amplitudes_whose_squares_overflow_are_refused():
    """Issue 11: an AttributeError (later 't must be finite') from deep inside solve_ivp."""
    with pytest.raises(ValueError, match=r"start - goal must be at most 1e\+154 rad"):
        mr.endpoint_moments([1e160], [0.0], 0.8, 0.2)
    with pytest.raises(ValueError, match=r"overflow float64 for start - goal"):
        mr.endpoint_moments([1e153], [0.0], 0.05, 0.01, weights=[1.0, 1e-8])  # var(qd) = 5e3 x 1e153^2


@pytest.mark.parametrize("amplitude", [1e150, 1e-150, -3e-7])
def test_moments_scale_with_the_amplitude(amplitude):
    """Mean linear, covariance quadratic in start - goal (the equations are homogeneous): huge and tiny
    amplitudes are as accurate as a unit one. Old behaviour: overflow (1e150), or atol-sized garbage (1e-150)."""
    unit_mean, unit_cov = mr.endpoint_moments([1.0], [0.0], 0.8, 0.2)
    mean, cov = mr.endpoint_moments([amplitude], [0.0], 0.8, 0.2)
    np.testing.assert_allclose(mean / amplitude, unit_mean, rtol=1e-12)
    np.testing.assert_allclose(cov / amplitude**2, unit_cov, rtol=1e-12)


def test_extreme_horizon_moments_are_exact_and_psd():
    """t_f / sigma = 1e4: the loop is stiff (rate 1/sigma). Old behaviour: 20,000 DOP853 evaluations (1.4-4 s)
    and an asymmetric covariance (off-diagonal +-2.8e-16, variances 7e-33 and 7e-26); now LSODA switches to
    BDF. The mean is at the goal and the covariance zero to the tolerance (1e-14 of the amplitude)."""
    mean, cov = mr.endpoint_moments([0.0], [1.0], 1.0, 1e-4)
    assert_psd(cov)
    assert abs(mean[0] - 1.0) < 1e-12 and abs(mean[1]) < 1e-9 and cov.max() < 1e-14


@pytest.mark.parametrize("unit", [1e-50, 1e40])
def test_moments_do_not_depend_on_the_unit_of_time(unit):
    """The same movement in seconds and in units of 1e-50 s (or 1e40 s): the moments scale exactly, weights
    with them (b ~ time^2). A stiff solver in dimensional time stalled at t_f = 1e-49 s."""
    mean, cov = mr.endpoint_moments([0.0], [1.0], 1.0, 0.1, weights=[1.0, 0.1], lag=0.02)
    scaled_mean, scaled_cov = mr.endpoint_moments(
        [0.0], [1.0], unit, 0.1 * unit, weights=[1.0, 0.1 * unit**2, 0.0], lag=0.02 * unit
    )
    powers = unit ** np.arange(3)
    np.testing.assert_allclose(scaled_mean * powers, mean, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(scaled_cov * np.outer(powers, powers), cov, rtol=1e-8, atol=1e-14)


def test_overflowing_moment_equations_are_reported(monkeypatch):
    """Finite gains whose products overflow (here K_e = 1e300): a ValueError, not an endless step-size search."""
    solve = mr.solve_gains

    def huge(*args, **kwargs):
        gains = solve(*args, **kwargs)
        tables = gains.tables()
        tables["feedback"] = tables["feedback"].copy()
        tables["feedback"][:, 0, 0] = 1e300
        return dataclasses.replace(gains, tables=lambda: tables)

    class HugeLaw(mr.FeedbackLaw):  # the law reads the curves, not the tables: the same K_e there
        def _interpolate(self, t):
            gains = super()._interpolate(t)
            gains[..., 0, 0] = 1e300
            return gains

    monkeypatch.setattr(moments_module, "solve_gains", huge)
    monkeypatch.setattr(moments_module, "FeedbackLaw", HugeLaw)
    with pytest.raises(ValueError, match=r"could not be integrated .*overflow float64: gains up to 1e\+300"):
        mr.endpoint_moments([0.0], [1.0], 0.8, 0.2)


def test_failed_integration_names_the_inputs(monkeypatch):
    """A solve_ivp failure was not checked (the result's y was read regardless)."""

    def failing(fun, span, y0, t_eval, **options):
        return dataclasses.make_dataclass("Result", ["success", "message", "y"])(
            False, "Required step size is less than spacing between numbers.", np.zeros((y0.shape[0], len(t_eval)))
        )

    monkeypatch.setattr(moments_module, "solve_ivp", failing)
    with pytest.raises(ValueError, match=r"could not be integrated for start = \[0.5\], goal = \[1.\].*sigma.*step"):
        mr.endpoint_moments([0.5], [1.0], 0.8, 0.2)


def test_non_finite_gains_are_reported_by_name(monkeypatch):
    """Non-finite gains (the lag law gave NaN gains at lag / sigma >= 5 over long horizons, now refused by
    solve_gains) gave NaN paths silently and 't must be finite' from the moment integration."""
    solve = mr.solve_gains

    def broken(*args, **kwargs):
        gains = solve(*args, **kwargs)
        tables = gains.tables()
        tables["feedback"] = tables["feedback"].copy()
        tables["feedback"][len(gains.t) // 2, 0, 0] = np.nan
        return dataclasses.replace(gains, tables=lambda: tables)

    monkeypatch.setattr(moments_module, "solve_gains", broken)
    monkeypatch.setattr(noise_module, "solve_gains", broken)
    with pytest.raises(ValueError, match=r"gains of the law are not finite for sigma = \[0.2\]"):
        mr.endpoint_moments([0.0], [1.0], 0.8, 0.2)
    with pytest.raises(ValueError, match=r"gains of the law are not finite for sigma = \[0.2\]"):
        mr.simulate([0.0], [1.0], 0.8, 0.2, n_samples=10)


# --- the property ---------------------------------------------------------------------------------------------------


def random_case(seed):
    """sigma, t_f / sigma, dt / sigma, lag / sigma, start, goal of one generated movement (log-uniform ranges).

    dt / sigma reaches 20, ten times the old stability limit of 2; lag / sigma stops at 3 (from about 5 the lag
    law is unstable at long horizons and solve_gains refuses it); |start - goal| spans 1e-3 to 2 rad (the
    scaling beyond it: test_moments_scale_with_the_amplitude)."""
    rng = np.random.default_rng(seed)

    def log_uniform(low, high):
        return float(np.exp(rng.uniform(np.log(low), np.log(high))))

    sigma, horizon, step = log_uniform(2e-3, 0.5), log_uniform(0.5, 30.0), log_uniform(0.01, 20.0)
    lag = 0.0 if rng.random() < 0.5 else log_uniform(0.25, 3.0)
    goal = float(rng.uniform(-1.0, 1.0))
    start = goal + float(rng.choice([-1.0, 1.0])) * log_uniform(1e-3, 2.0)
    return sigma, horizon, step, lag, start, goal


#: Seeds are drawn, not built: the movement comes from them (random_case), so shrinking teaches nothing.
@pytest.mark.fuzz
@settings(max_examples=budget(ci=500, full=5000), phases=[Phase.explicit, Phase.generate])
@given(seed=st.integers(0, 2**32 - 1))
def test_simulate_is_finite_and_unbiased_and_the_covariance_psd(seed):
    """For random sigma, duration, rate and lag: finite paths at the requested rate, a sample mean endpoint at
    the noise-free reach (the exact mean, equal to reach(aim='paper', settle=0): tests/stochastic/test_moments_noise.py)
    within MEAN_BOUND standard errors plus the scheme's bias (itself within 2 % of the scale), and a positive
    semidefinite exact endpoint covariance."""
    sigma, horizon, step, lag, start, goal = random_case(seed)
    duration, dt, lag_s, n_samples = horizon * sigma, step * sigma, lag * sigma, 200
    ensemble = mr.simulate([start], [goal], duration, sigma, n_samples=n_samples, seed=seed, dt=dt, lag=lag_s)
    endpoint = ensemble.endpoint
    assert all(np.isfinite(array).all() for array in (ensemble.q, ensemble.qd, endpoint))
    assert ensemble.t[-1] == pytest.approx(duration) and ensemble.dt <= dt * (1 + 1e-9)
    assert np.allclose(np.diff(ensemble.t) / ensemble.dt, np.round(np.diff(ensemble.t) / ensemble.dt))
    mean, cov = mr.endpoint_moments([start], [goal], duration, sigma, lag=lag_s)
    assert_psd(cov)
    em_mean, em_cov = scheme_moments(start, goal, duration, sigma, lag_s, ensemble)
    scale = abs(start - goal) / sigma ** np.arange(mean.shape[0])  # amplitude, / sigma, / sigma^2: q, qd, qdd
    bias = em_mean - mean
    assert np.all(np.abs(bias) <= 0.02 * scale), (bias, scale)  # measured: up to 0.5 % and 1.2 % (stochastic.simulate)
    assert_mean_within(endpoint, mean, np.diag(em_cov), bias)


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_every_path_starts_at_the_start_as_given(lag):
    """The first stored sample is the start to the bit, as a Motion's is: the loop integrates in units of the
    amplitude, and (start - target) / scale * scale + target rounds the start where start - target is inexact."""
    start, goal = np.array([0.1, -0.41002590435142094, 0.07638745932064966]), np.array([0.7, 0.3, -0.9])
    ensemble = mr.simulate(start, goal, 0.6, [0.2, 0.3, 0.15], n_samples=5, seed=1, dt=0.01, lag=lag)
    np.testing.assert_array_equal(ensemble.q[:, 0], np.broadcast_to(start, (5, 3)))
    assert (ensemble.qd[:, 0] == 0.0).all()
