"""Metrics on constructed responses whose regimes and periods are known analytically."""


import numpy as np
import pytest
from scipy.optimize import brentq

from designcalc.sdof.metrics import Normalization, period_boundaries, step_metrics


def signal(t):
    """θ = 3 + a(t) cos 2πt with a linearly decaying amplitude a = 6 − 0.4 t."""
    return 3.0 + (6.0 - 0.4 * t) * np.cos(2 * np.pi * t)


def test_regimes_periods_and_impacts_on_a_constructed_response():
    t = np.arange(0.0, 12.0, 1e-3)
    theta = signal(t)
    alpha = np.cos(2 * np.pi * t) * (1.0 + 0.1 * np.floor(t))  # P-P in period k is 2(1 + 0.1(k−1))
    norm = Normalization(natural_period=1.0, clearance_angle=1.0, reference_stiffness=1.0)
    m = step_metrics(t, theta, alpha, alpha * 10, norm, (-1.0, 1.0))
    # DS while the minimum 3 − a reaches −1 (a ≥ 4, t ≤ 5): the last such minimum is at t = 4.5;
    # SS while 3 − a ≤ 1 (a ≥ 2, t ≤ 10): last minimum at t = 9.5. Crossing times by root finding.
    t_ds = brentq(lambda x: signal(x) + 1.0, 4.5, 4.75)
    t_ss = brentq(lambda x: signal(x) - 1.0, 9.5, 9.75)
    assert m.t_ds_ss == pytest.approx(t_ds, abs=1e-5)
    assert m.t_ss_ni == pytest.approx(t_ss, abs=1e-5)
    assert [r["regime"] for r in m.regimes] == ["DS", "SS", "NI"]
    # periods bounded by the maxima of θ at integer t (the amplitude decay shifts them slightly)
    assert np.allclose(m.period_bounds[:6], np.arange(6), atol=0.02)
    expected = [2 * (1 + 0.1 * k) for k in range(6)]
    assert np.allclose(m.p2p_alpha_norm[:6], expected, atol=0.11)  # each window spans a jump
    # first impact: entry into coast contact after the first swing; second: back on the drive side
    t1 = brentq(lambda x: signal(x) + 1.0, 0.25, 0.5)
    t2 = brentq(lambda x: signal(x) + 1.0, 0.5, 0.75)
    t3 = brentq(lambda x: signal(x) - 1.0, 0.5, 1.0)
    assert m.impact_times[0] == pytest.approx(t1, abs=1e-5)
    assert m.impact_interval == pytest.approx(t3 - t1, abs=1e-5)
    assert t2 < t3


def test_transitions_are_none_when_not_observed():
    t = np.linspace(0, 5, 5001)
    theta = 3 + 0.5 * np.cos(2 * np.pi * t)  # always in drive contact
    norm = Normalization(1.0, 1.0, 1.0)
    m = step_metrics(t, theta, theta, theta, norm, (-1.0, 1.0))
    assert m.t_ds_ss is None and m.t_ss_ni is None
    assert [r["regime"] for r in m.regimes] == ["NI"]
    still_free = 0.5 * np.cos(2 * np.pi * t)  # ends inside the clearance: NI never reached
    m2 = step_metrics(t, still_free, still_free, still_free, norm, (-1.0, 1.0))
    assert m2.t_ss_ni is None


def test_period_boundaries_ignore_small_wiggles():
    t = np.linspace(0, 4, 4001)
    theta = np.cos(2 * np.pi * t) + 0.001 * np.sin(2 * np.pi * 40 * t)
    b = period_boundaries(t, theta)
    assert np.allclose(b, [0, 1, 2, 3], atol=0.01)


@pytest.mark.parametrize("seed", range(6))
def test_peak_rules_are_scipys(seed):
    """The compiled period bounds use scipy.signal.find_peaks' rules (plateaus, distance, prominence):
    same peaks on noisy decaying oscillations with flat tops and chatter. (Two distinct peaks of
    exactly equal height closer than the distance are an exception: scipy orders them by numpy's
    unstable sort, the kernel keeps the later one.)"""
    from scipy.signal import find_peaks

    from designcalc.sdof.metrics import _peaks

    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, 2001)
    x = np.exp(-3 * t) * np.cos(2 * np.pi * rng.uniform(5, 15) * t) + 0.02 * rng.standard_normal(t.size)
    for a, b in ((300, 320), (701, 704), (1500, 1502)):  # flat tops of several samples
        x[a:b] = x[a]
    for prominence, distance in ((0.02, 1), (0.05, 7), (0.2, 40), (0.0, 3)):
        expected, _ = find_peaks(x, prominence=prominence, distance=distance)
        assert np.array_equal(_peaks(x, prominence, distance), expected), (prominence, distance)
