"""The noise-aware forcing fit (designcalc.signals.forcing), on records made in the tests.

The rig's record (Krak 2016, Section 6): a ramp from T_o = 957.5 N·m to T_f = 100 N·m over
t_e = 4 ms starting at t = 0, pre-trigger samples from −0.05 s, τ_s = 0.781 ms, 2 s, white noise.
Tolerances are derived from the noise (standard errors of least-squares lines) and keep a factor
of margin; random data use seeded generators.
"""

import math
import time
import tracemalloc

import numpy as np
import pytest

from designcalc.errors import InputError
from designcalc.signals.forcing import (FALSE_KNOT_RATE, ForcingFit, _PiecewiseFit, acceptance_threshold,
                                        estimate_noise, fit_forcing)
from designcalc.signals.measurement import difference_noise

TAU = 0.781e-3                        # sample period [s]
N = int(round(2.0 / TAU))             # a 2-s record
T = -0.05 + TAU * np.arange(N)        # pre-trigger samples from −0.05 s
T_O, T_F, T_E = 957.5, 100.0, 4e-3    # the ramp [N·m, N·m, s]
RAMP = np.interp(T, [0.0, T_E], [T_O, T_F])
NOISE_LEVELS = (0.5, 0.002 * (T_O - T_F))  # 0.5 N·m and 0.2 % of the step (1.7 N·m)


def line_bound(sigma, m, z=4.0):
    """z standard errors of a least-squares line over m samples at its worst point, an end:
    var = σ²(1/m + (x_end − x̄)²/Sxx) = σ²(1/m + 3(m − 1)/(m(m + 1))) ≈ 4σ²/m."""
    return z * sigma * math.sqrt(1.0 / m + 3.0 * (m - 1) / (m * (m + 1)))


# --- validation: the rig's noisy ramp


@pytest.mark.parametrize("sigma", NOISE_LEVELS)
@pytest.mark.parametrize("seed", range(4))
def test_noisy_ramp_gives_its_four_corner_knots(sigma, seed):
    y = RAMP + sigma * np.random.default_rng(seed).standard_normal(N)
    fit = fit_forcing(T, y)
    assert fit.method == "free-knot-bic"
    assert fit.n_knots == 4  # the ≤ 6 of the brief, met with its ideal
    assert fit.times[0] == T[0] and fit.times[-1] == T[-1]
    # corners: within one sample (the brief); in fact within 0.1 sample, which is ~15 standard
    # errors of a corner time (σ√(2/m_ramp)/slope ≈ 5 µs = 0.007 τ_s at σ = 1.7 N·m, m_ramp ≈ 5)
    corners = fit.times[1:3]
    assert np.all(np.abs(corners - [0.0, T_E]) <= 0.1 * TAU)
    # plateaus, away from the corners by two samples: within 4 standard errors of a fitted line
    # over the plateau's samples (2σ/√m at its ends)
    fitted = fit.evaluate(T)
    for mask in (T < -2 * TAU, T > T_E + 2 * TAU):
        m = int(np.count_nonzero(mask))
        assert np.max(np.abs(fitted[mask] - RAMP[mask])) <= line_bound(sigma, m)
    # the knot values are least-squares values, not noisy samples
    assert abs(fit.torques[0] - T_O) <= line_bound(sigma, 64)
    assert abs(fit.torques[-1] - T_F) <= line_bound(sigma, N - 70)
    # the residual is the noise: rms within 5 standard errors (σ/√(2n)) of σ
    assert abs(fit.residual_rms - sigma) <= 5 * sigma / math.sqrt(2 * N) + 0.02 * sigma
    assert fit.sigma == pytest.approx(sigma, rel=0.1)


def test_douglas_peucker_at_three_sigma_keeps_hundreds_of_knots():
    """The former forcing of the diagnosis (Douglas–Peucker, simplify_polyline, within 3σ of the
    final tenth's noise) against the fit, on the 0.5 N·m ramp."""
    from designcalc.signals.forcing import simplify_polyline

    y = RAMP + 0.5 * np.random.default_rng(0).standard_normal(N)
    knots_today = simplify_polyline(T, y, 3.0 * difference_noise(y[-N // 10:]))
    assert len(knots_today) > 100  # noise spikes (252 for this seed)
    assert fit_forcing(T, y).n_knots == 4


def test_noise_estimate_is_robust_to_the_ramp():
    sigma = 0.5
    y = RAMP + sigma * np.random.default_rng(3).standard_normal(N)
    # the corners inflate the standard deviation of the second differences (~1.8 N·m) ...
    assert difference_noise(y) > 3 * sigma
    # ... not their median: within 10 % (the MAD's standard error over n samples is ~2 %)
    assert estimate_noise(T, y) == pytest.approx(sigma, rel=0.1)
    # on pure white noise both estimate σ
    e = sigma * np.random.default_rng(4).standard_normal(N)
    assert estimate_noise(T, e) == pytest.approx(difference_noise(e), rel=0.1)


# --- the threshold: pure white noise adds no knot


def test_threshold_is_bic_plus_the_derived_margin():
    n = N
    c = acceptance_threshold(n)
    assert c == pytest.approx(2 * math.log(n) + 2 * math.log(1 / FALSE_KNOT_RATE))
    # union bound over n positions with the Gaussian tail: P(false knot) <= α √(2/(πc)) < α
    tail = math.erfc(math.sqrt(c / 2))  # P(χ²₁ > c)
    assert n * tail <= FALSE_KNOT_RATE * math.sqrt(2 / (math.pi * c)) < FALSE_KNOT_RATE


def test_pure_white_noise_is_a_constant_in_99_percent_of_seeds():
    knots = [fit_forcing(T, 500.0 + 0.5 * np.random.default_rng(seed).standard_normal(N)).n_knots
             for seed in range(200)]
    assert sum(k == 2 for k in knots) >= 198  # 200 of 200 measured


# --- clean records: the Douglas–Peucker path of today


def test_clean_ramp_is_exact_with_its_corner_knots():
    from designcalc.signals.forcing import simplify_polyline

    fit = fit_forcing(T, RAMP)
    assert fit.method == "douglas-peucker" and fit.sigma < 1e-9
    assert np.max(np.abs(fit.evaluate(T) - RAMP)) <= 1e-9 * (T_O - T_F)
    # the corners fall between samples: the bracketing samples are the knots, as today
    expected = simplify_polyline(T, RAMP, 1e-6 * np.ptp(RAMP))
    np.testing.assert_array_equal(fit.times, T[expected])
    np.testing.assert_array_equal(fit.torques, RAMP[expected])
    # corners on samples: exactly the four corner knots
    on_grid = np.interp(T, [T[64], T[69]], [T_O, T_F])
    fit = fit_forcing(T, on_grid, sigma=0.0)
    np.testing.assert_array_equal(fit.times, T[[0, 64, 69, N - 1]])
    np.testing.assert_allclose(fit.torques, [T_O, T_O, T_F, T_F], rtol=1e-12)


# --- staircases, steps, smooth torques


@pytest.mark.parametrize("seed", range(3))
def test_two_step_staircase(seed):
    times, levels = [0.0, 2e-3, 0.8, 0.803], [100.0, 400.0, 400.0, 700.0]
    truth = np.interp(T, times, levels)
    sigma = 1.0
    fit = fit_forcing(T, truth + sigma * np.random.default_rng(seed).standard_normal(N))
    assert fit.n_knots == 6
    assert np.all(np.abs(fit.times[1:-1] - times) <= 0.1 * TAU)
    fitted = fit.evaluate(T)
    for lo, hi in ((-1.0, 0.0), (2e-3, 0.8), (0.803, 3.0)):
        mask = (T > lo + 2 * TAU) & (T < hi - 2 * TAU)
        assert np.max(np.abs(fitted[mask] - truth[mask])) <= line_bound(sigma, int(mask.sum()))


def test_step_faster_than_one_sample_becomes_a_one_sample_ramp():
    y = np.where(T < 3e-4, 900.0, 100.0) + 0.5 * np.random.default_rng(1).standard_normal(N)
    fit = fit_forcing(T, y)
    assert fit.n_knots == 4
    i = int(np.searchsorted(T, 3e-4))  # the first sample after the step
    np.testing.assert_allclose(fit.times[1:3], T[[i - 1, i]], atol=1e-12)


def test_slow_sine_gets_bounded_knots_and_a_warning_at_the_budget():
    sigma = 0.5
    y = 10.0 * np.sin(2 * np.pi * 2.0 * T) + sigma * np.random.default_rng(1).standard_normal(N)
    fit = fit_forcing(T, y)  # documented: as many knots as the data support, at most 64
    assert 10 <= fit.n_knots < 64 and not fit.warnings  # 20 measured
    # each further knot would gain less than c σ²: the misfit stays a fraction of σ (1.17 σ)
    assert sigma < fit.residual_rms < 1.5 * sigma
    small = fit_forcing(T, y, max_knots=8)
    assert small.n_knots == 8
    assert small.warnings and "knot budget (8)" in small.warnings[0]
    assert small.residual_rms > 2 * fit.residual_rms  # 3.0 N·m


# --- the numerical core against brute force


def test_insertion_gain_and_removal_cost_are_exact():
    rng = np.random.default_rng(7)
    t = np.sort(rng.uniform(0.0, 1.0, 300))
    y = np.interp(t, [0.0, 0.3, 0.35, 1.0], [0.0, 5.0, 1.0, 1.5]) + 0.1 * rng.standard_normal(300)
    fit = _PiecewiseFit(t, y, np.array([t[0], 0.31, t[-1]]))
    split = fit.best_insertion()
    refitted = _PiecewiseFit(t, y, np.sort(np.append(fit.knots, split.time)))
    assert fit.sse() - refitted.sse() == pytest.approx(split.gain, rel=1e-9)
    # no sample position does better than the scan (the refined time may do slightly better)
    brute = max(fit.sse() - _PiecewiseFit(t, y, np.sort(np.append(fit.knots, tp))).sse()
                for tp in t[2:-2] if tp != 0.31)
    assert split.gain >= brute * (1 - 1e-9)
    cost = fit.removal_costs()[0]
    assert cost == pytest.approx(_PiecewiseFit(t, y, np.array([t[0], t[-1]])).sse() - fit.sse(), rel=1e-9)
    # the sums kept per segment equal a fresh assembly after insertions and removals
    q = fit.insert(split)
    fit.remove(q)
    fresh = _PiecewiseFit(t, y, fit.knots)
    np.testing.assert_allclose(fit.values, fresh.values, rtol=1e-10)


# --- bounded work


def test_a_million_samples_in_seconds_and_bounded_memory():
    n = 1_000_000
    t = np.linspace(-0.05, 2.0, n)
    y = np.interp(t, [0.0, T_E], [T_O, T_F]) + 0.5 * np.random.default_rng(0).standard_normal(n)
    tracemalloc.start()
    start = time.perf_counter()
    fit = fit_forcing(t, y)
    elapsed = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert fit.n_knots == 4
    assert elapsed < 15.0  # 2-4 s measured on a loaded 2-CPU machine
    assert peak < 20 * n * 8  # about a dozen arrays of n floats; a dense n × m matrix would not pass
    assert np.all(np.abs(fit.times[1:3] - [0.0, T_E]) <= 2 * (t[1] - t[0]))


# --- input checks


@pytest.mark.parametrize("t, torque, kwargs, field", [
    (T, RAMP[:-1], {}, "torque"),
    (T[:1], RAMP[:1], {}, "t"),
    (np.where(np.arange(N) == 5, np.nan, T), RAMP, {}, "t[5]"),
    (T, np.where(np.arange(N) == 5, np.inf, RAMP), {}, "torque[5]"),
    (T[::-1], RAMP, {}, "t[1]"),
    (np.zeros((2, 3)), np.zeros((2, 3)), {}, "t"),
    (T, RAMP, {"sigma": -1.0}, "sigma"),
    (T, RAMP, {"sigma": float("nan")}, "sigma"),
    (T, RAMP, {"max_knots": 1}, "max_knots"),
    (T, RAMP, {"max_knots": 4.5}, "max_knots"),
])
def test_bad_input_raises_naming_the_argument(t, torque, kwargs, field):
    with pytest.raises(ValueError) as excinfo:
        fit_forcing(t, torque, **kwargs)
    assert isinstance(excinfo.value, InputError) and excinfo.value.field == field
    assert f"'{field}'" in str(excinfo.value)


def test_result_is_frozen_and_becomes_a_dataframe():
    fit = fit_forcing(T, RAMP)
    assert isinstance(fit, ForcingFit)
    with pytest.raises(AttributeError):
        fit.n_knots = 3
    frame = fit.to_dataframe()
    assert list(frame.columns) == ["time", "torque"] and len(frame) == fit.n_knots
