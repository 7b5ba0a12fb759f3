"""Envelope, instantaneous frequency, FREEVIB and decay regression on analytic signals."""

import math

import numpy as np
import pytest

from designcalc.errors import InputError
from designcalc.signals.envelope import decay_regression, envelope_peak, freevib, hilbert_envelope


def am_fm(t):
    A = 1.0 + 0.5 * np.sin(0.05 * t)
    phase = 1.0 * t + 0.001 * t ** 2 + 0.3
    return A, phase, A * np.cos(phase), 1.0 + 0.002 * t


def test_am_fm_interior_and_edges():
    t = np.arange(0.0, 200.0, 0.05)
    A, _, x, w = am_fm(t)
    env = hilbert_envelope(t, x, mean="none", reference_frequency=1.0)
    err = np.abs(env.envelope - A)
    # interior: the analytic-signal envelope of a slowly modulated tone is exact up to the
    # Bedrosian error of the modulation, ~1e-4 here
    assert err[env.valid].max() < 5e-4
    assert np.abs(env.frequency - w)[env.valid].max() < 5e-4
    # the record edges: with linear-prediction padding the artefact stays ~1e-3 ...
    assert err.max() < 5e-3
    # ... while the plain FFT transform is off by tens of per cent there
    raw = hilbert_envelope(t, x, mean="none", reference_frequency=1.0, pad=False)
    assert np.abs(raw.envelope - A).max() > 0.1
    assert not env.valid[0] and not env.valid[-1] and env.valid[len(t) // 2]


def test_mean_removal_and_band_limit():
    t = np.arange(0.0, 300.0, 0.05)
    A, _, x, _ = am_fm(t)
    offset = 2.0 + 0.3 * np.tanh((t - 150) / 40)  # slowly drifting quasi-static part
    for mean in ("extrema", "lowpass"):
        env = hilbert_envelope(t, x + offset, mean=mean, reference_frequency=1.0)
        assert np.abs(env.envelope - A)[env.valid].max() < 0.02, mean
    # band-limiting around the excited order removes a 3rd harmonic
    y = np.cos(t) + 0.3 * np.cos(3 * t)
    env = hilbert_envelope(t, y, mean="none", band=(0.5, 1.6), reference_frequency=1.0)
    assert np.abs(env.envelope - 1.0)[env.valid].max() < 0.02


def test_peak_and_edge_warning():
    t = np.arange(0.0, 200.0, 0.05)
    A = np.exp(-((t - 100) / 20) ** 2) + 0.1
    x = A * np.cos(t)
    pk = envelope_peak(hilbert_envelope(t, x, mean="none", reference_frequency=1.0),
                       excitation_frequency=0.5 + 0.0 * t)
    assert pk.value == pytest.approx(1.1, rel=1e-3)
    assert pk.time == pytest.approx(100, abs=0.05)
    assert pk.frequency == 0.5 and not pk.in_edge and pk.warnings == ()
    # a growing record: the maximum is at the end edge -> warning
    x2 = (0.1 + t / 200) * np.cos(t)
    pk2 = envelope_peak(hilbert_envelope(t, x2, mean="none", reference_frequency=1.0))
    assert pk2.in_edge and "edge" in pk2.warnings[0]


def test_bad_signal():
    with pytest.raises(InputError):
        hilbert_envelope(np.arange(10.0), np.zeros(10))
    with pytest.raises(InputError):
        hilbert_envelope(np.arange(100.0), np.zeros(99))
    with pytest.raises(InputError):
        hilbert_envelope(np.arange(100.0), np.zeros(100), mean="median")


def coulomb_viscous_decay(zeta, h_over_k, x0, t):
    """Exact free decay of x'' + 2ζx' + x + (H/K) sgn x' = 0 from rest at x0 (ω_n = 1)."""
    wd = math.sqrt(1 - zeta ** 2)
    x = np.empty_like(t)
    t0, xs = 0.0, x0
    half = math.pi / wd
    while True:
        s = -1.0 if xs > 0 else 1.0  # direction of motion
        e = -s * h_over_k  # equilibrium of this half cycle
        if abs(xs) <= h_over_k:  # sticks
            x[t >= t0] = xs
            break
        sel = (t >= t0) & (t < t0 + half)
        tau = t[sel] - t0
        x[sel] = e + (xs - e) * np.exp(-zeta * tau) * (np.cos(wd * tau) + zeta / wd * np.sin(wd * tau))
        xs = e + (xs - e) * (-math.exp(-zeta * half))
        t0 += half
        if t0 > t[-1]:
            break
    return x


@pytest.mark.parametrize("zeta,hk", [(0.02, 0.0), (0.0, 0.01), (0.015, 0.008)])
def test_decay_regression_separates_viscous_and_coulomb(zeta, hk):
    t = np.arange(0.0, 150.0, 0.01)
    x = coulomb_viscous_decay(zeta, hk, 1.0, t) + 0.3  # an offset must not matter
    reg = decay_regression(t, x, stiffness=200.0)
    # the half-cycle map is exact, the extrema are refined parabolically (error ~ dt² ~ 1e-4
    # of the swing): 2 % of ζ and 2e-4 rad in H/K
    assert reg.zeta == pytest.approx(zeta, abs=max(0.02 * zeta, 3e-4))
    assert reg.friction_ratio == pytest.approx(hk, abs=2e-4)
    assert reg.friction_torque == pytest.approx(200.0 * reg.friction_ratio)
    assert reg.natural_frequency == pytest.approx(math.sqrt(1 - zeta ** 2), rel=1e-3)


def test_decay_regression_needs_cycles():
    t = np.arange(0.0, 3.0, 0.01)
    with pytest.raises(InputError):
        decay_regression(t, np.cos(t))


def test_freevib_viscous():
    zeta = 0.02
    t = np.arange(0.0, 120.0, 0.02)
    wd = math.sqrt(1 - zeta ** 2)
    x = np.exp(-zeta * t) * np.cos(wd * t)
    fv = freevib(t, x)
    inner = fv.valid & (t > 20) & (t < 100)
    # FREEVIB is exact for viscous decay up to the smoothing/differentiation error
    assert np.median(fv.damping_ratio[inner]) == pytest.approx(zeta, rel=0.02)
    assert np.median(fv.natural_frequency[inner]) == pytest.approx(1.0, rel=2e-3)


def test_decay_regression_with_measurement_noise():
    rng = np.random.default_rng(42)
    t = np.arange(0.0, 150.0, 0.01)
    x = coulomb_viscous_decay(0.015, 0.008, 1.0, t) + 1e-3 * rng.standard_normal(t.size)
    reg = decay_regression(t, x, prominence=0.01, min_swing=0.05)
    # noise of 1e-3 on swings of 0.05..2 biases each extremum by ~1e-3: ζ within 10 %, H/K
    # within 1e-3 rad
    assert reg.zeta == pytest.approx(0.015, rel=0.1)
    assert reg.friction_ratio == pytest.approx(0.008, abs=1e-3)
    assert reg.r_squared > 0.9
