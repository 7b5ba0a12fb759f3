"""Batched compiled sweep (designcalc.runup.batch) against the scalar path and the reference."""

import numpy as np
import pytest

from designcalc.runup.model import RunupParams
from designcalc.runup.simulate import run_runup
from designcalc.runup.batch import _ar_extend, _bitrev, _fft, _hilbert_imag, _twiddles, sweep_emax
from designcalc.signals.envelope import _ar_extend as ar_extend_np

BASE = dict(zeta=0.03, stiffness_ratio=1.0, transition=1.0, preload=0.0, hysteresis=0.05,
            mean_torque=1.0, alternating_torque=0.2, sweep_rate=0.02, direction="up",
            start_frequency=0.2, end_frequency=1.8)

CASES = [
    dict(),                                                            # friction in stage II
    dict(stiffness_ratio=0.3, mean_torque=0.3, hysteresis=0.08),       # bilinear, sticks
    dict(stiffness_ratio=0.6, mean_torque=0.6, hysteresis=0.0, sweep_rate=0.03),  # no friction
    dict(stiffness_ratio=0.5, preload=0.02, mean_torque=0.4, hysteresis=0.02,
         direction="down", start_frequency=1.6, end_frequency=0.3),     # preload, run-down
]


def _params(kw):
    return RunupParams(**{**BASE, **kw})


def test_fft_matches_numpy():
    rng = np.random.default_rng(1)
    nmax = 1 << 12
    twr, twi = _twiddles(nmax)
    for n in (2, 64, 1024):
        z = rng.normal(size=n) + 1j * rng.normal(size=n)
        re, im = z.real.copy(), z.imag.copy()
        _fft(re, im, twr, twi, nmax, False)
        assert np.allclose(re + 1j * im, np.fft.fft(z), rtol=0, atol=1e-11 * n)
        _fft(re, im, twr, twi, nmax, True)
        assert np.allclose((re + 1j * im) / n, z, rtol=0, atol=1e-12 * n)


def test_hilbert_matches_scipy():
    """The real-input Hilbert transform (two half-length FFTs, bit-reversed packing) is
    scipy.signal.hilbert's imaginary part to rounding."""
    from scipy.signal import hilbert

    rng = np.random.default_rng(2)
    nmax = 1 << 13
    twr, twi = _twiddles(nmax)
    rev = _bitrev(nmax)
    for n in (4, 8, 32, 512, 2048, 8192):
        y = rng.normal(size=n)
        out = np.empty(n)
        _hilbert_imag(y, twr, twi, rev, nmax, out)
        assert np.allclose(out, hilbert(y).imag, rtol=0, atol=1e-13 * np.sqrt(n))


def test_ar_extension_matches_numpy():
    t = np.arange(600) * 0.1
    x = (1 + 0.01 * t) * np.sin(1.3 * t) + 0.05 * np.sin(2.6 * t + 0.3)
    # a little broadband content keeps the 12×12 normal equations well conditioned (a record of
    # exactly two sinusoids has rank 4 and its coefficients depend on the summation order)
    x = x + 1e-3 * np.random.default_rng(0).normal(size=x.size)
    out = np.empty(200)
    assert _ar_extend(x, 200, out)
    ref = ar_extend_np(x, 600, 200, 12)
    # both solve the same 12×12 normal equations; they differ by summation order only
    assert np.allclose(out, ref, rtol=0, atol=1e-8 * np.abs(x).max())


@pytest.mark.parametrize("kw", CASES)
def test_batched_equals_scalar_fast_path(kw):
    """Same integrator and the same envelope definition: agreement to rounding (the FFT, the
    eigenvalue solver and summation order differ; 1e-7 leaves room for the cancellation in
    the mean removal)."""
    p = _params(kw)
    r = run_runup(p, steps_per_period=32, record_events=False)
    out = sweep_emax([p], 32)[0]
    assert out[0] == pytest.approx(r.Emax, rel=1e-7)
    assert out[1] == pytest.approx(r.peak.time, rel=1e-6, abs=1e-6)
    assert out[2] == pytest.approx(r.Omega_p, rel=1e-7)
    assert bool(out[3]) == r.peak.in_edge
    assert int(out[4]) == r.n_events


def test_batch_is_order_independent_and_matches_single():
    ps = [_params(kw) for kw in CASES]
    many = sweep_emax(ps, 32)
    for i, p in enumerate(ps):
        assert np.array_equal(sweep_emax([p], 32)[0], many[i])


@pytest.mark.parametrize("kw", CASES[:3])
def test_batched_agrees_with_reference(kw):
    """Emax of the batched fast path against the adaptive event-located DOP853 reference with the
    same envelope: RK4 at 32 steps per shortest period gives ~1e-6 (module docstring of
    designcalc.runup.rk4: h⁵/(144ζ)); 2e-5 is the batch kernel's accuracy goal."""
    p = _params(kw)
    ref = run_runup(p, method="reference", steps_per_period=32, record_events=False)
    out = sweep_emax([p], 32)[0]
    assert abs(out[0] / ref.Emax - 1.0) < 2e-5
    assert abs(out[2] / ref.Omega_p - 1.0) < 1e-3
