"""The moving-average noise model of a channel behind an FIR filter alone
(:mod:`designcalc.signals.noise`): exact whitening by the banded Cholesky factor of the window's
correlation, the white floor after the filter by maximum likelihood, the long-run level, and an
FIR-filtered DAQ record of the independent generator called ``explained``.

The filter is the generator's own 16-tap decimation low-pass (tests/daq_truth.py): an even-length
linear-phase FIR, so its spectrum has an exact zero at the Nyquist frequency, which no AR model of
moderate order whitens (the AR(24) the chain gave before left the 50-lag whiteness test at
p < 1e-30 on a correct model).
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import toeplitz

sys.path.insert(0, str(Path(__file__).parent))
import daq_truth as dq  # noqa: E402

from designcalc.signals import noise as N  # noqa: E402
from designcalc.signals.acquisition import ChannelChain, noise_autocorrelation  # noqa: E402

TAPS = np.array(dq.fir_lowpass())
RHO = noise_autocorrelation(ChannelChain(filter="fir", taps=tuple(TAPS)), 1e-3)
SEEDS = range(8)


def _record(rng, n=3000, floor_sd=0.0, scale=2.0):
    """White noise through the FIR at the channel's rate (as daq_truth.acquire), plus white noise
    after it of standard deviation ``floor_sd`` [unit]."""
    w = rng.standard_normal(n + len(TAPS) - 1)
    x = scale * np.convolve(w, TAPS, mode="valid")[:n]
    return x + floor_sd * rng.standard_normal(n)


def test_the_chain_gives_a_moving_average_of_the_filters_length():
    nm = N.fit_noise([_record(np.random.default_rng(0))[:400]], autocorrelation=RHO)
    assert nm.moving_average and not nm.white and nm.order == len(TAPS) - 1 and nm.dropped == 0
    assert nm.to_dict()["model"] == f"MA({len(TAPS) - 1})" and nm.to_dict()["coefficients"] == []
    assert len(nm.to_dict()["autocorrelation"]) == len(TAPS) - 1


def test_whitening_is_exact_for_the_model_covariance():
    """L^-1 (R + eps I) L^-T = I to rounding, for every window length (the Cholesky factor)."""
    rho = tuple(float(c) for c in RHO[1:len(TAPS)])
    for n, eps in ((40, 1e-10), (257, 1e-4)):
        nm = N.NoiseModel((), 1.0, 1.0, "", autocorrelation=rho, floor=eps)
        cov = toeplitz(np.concatenate([[1.0 + eps], rho, np.zeros(n - len(rho) - 1)]))
        w = np.column_stack([nm.whiten(c) for c in cov.T])  # L^-1 Σ
        w = np.column_stack([nm.whiten(c) for c in w])  # L^-1 (L^-1 Σ)^T = L^-1 Σ L^-T
        assert np.max(np.abs(w - np.eye(n))) < 1e-6


def test_the_whitened_filtered_noise_is_white():
    """Whitened by the model fitted on 600 noise samples, the rest of a record passes the 50-lag
    Ljung-Box test at the diagnosis's level 1e-3 on every seed, with unit variance (5 % on
    2100 samples is 3.2 standard errors of a variance estimate)."""
    for seed in SEEDS:
        x = _record(np.random.default_rng(seed))
        nm = N.fit_noise([x[:300], x[2700:]], autocorrelation=RHO)
        e = nm.whiten(x[500:2600]) / nm.innovation_sd
        assert N._whiteness_p([e], 50) > 1e-3, seed
        assert abs(np.std(e) - 1.0) < 0.05 + 1.0 / math.sqrt(300), seed


def test_a_floor_of_1e_6_would_leave_the_nyquist_zero_unwhitened():
    """Why MA_FLOOR is small: with eps = 1e-6 the whitened noise has a spectral dip at the filter's
    zero, which the pooled 50-lag test rejects; with MA_FLOOR it does not."""
    rho = tuple(float(c) for c in RHO[1:len(TAPS)])
    xs = [_record(np.random.default_rng(100 + s))[500:2500] for s in range(6)]
    coarse = N.NoiseModel((), 1.0, 1.0, "", autocorrelation=rho, floor=1e-6)
    fine = N.NoiseModel((), 1.0, 1.0, "", autocorrelation=rho, floor=N.MA_FLOOR)
    assert N._whiteness_p([coarse.whiten(x) for x in xs], 50) < 1e-3
    assert N._whiteness_p([fine.whiten(x) for x in xs], 50) > 1e-3


@pytest.mark.parametrize("floor_sd", [0.02, 0.2])
def test_a_white_floor_after_the_filter_is_estimated(floor_sd):
    """White noise after the filter (an ADC's own noise) of variance eps * sigma^2: recovered within
    a factor 1.5 from 600 noise samples, and the rest of the record is whitened."""
    true_eps = floor_sd ** 2 / (4.0 * float(np.sum(TAPS ** 2)))
    for seed in SEEDS:
        x = _record(np.random.default_rng(seed), floor_sd=floor_sd)
        nm = N.fit_noise([x[:300], x[2700:]], autocorrelation=RHO)
        assert true_eps / 1.5 < nm.floor < 1.5 * true_eps, (seed, nm.floor, true_eps)
        assert N._whiteness_p([nm.whiten(x[500:2600]) / nm.innovation_sd], 50) > 1e-3, seed


def test_a_given_quantisation_floor_is_the_least_floor():
    """A floor declared by the channel (quantisation q/sqrt(12) = 0.5) bounds eps from below, as a
    share of the filtered noise's variance (the segments' variance minus the floor's), even when
    the samples alone would not ask for it."""
    x = _record(np.random.default_rng(3))[:600]
    nm = N.fit_noise([x], autocorrelation=RHO, floor_sd=0.5)
    free = N.fit_noise([x], autocorrelation=RHO)
    sd2 = float(np.mean(N._detrend(x) ** 2))
    assert nm.floor >= 0.25 / (sd2 - 0.25) * (1 - 1e-12) > 100 * free.floor


def test_long_run_level_is_the_standard_error_of_a_mean():
    """long_run_sd / sqrt(n) equals the exact standard deviation of the mean of n samples of the
    model's covariance, sqrt(1^T Σ 1)/n, for n much longer than the filter."""
    rho = tuple(float(c) for c in RHO[1:len(TAPS)])
    nm = N.NoiseModel((), 1.7, 1.7 * math.sqrt(1 + 1e-3), "", autocorrelation=rho, floor=1e-3)
    n = 20000
    sigma = 1.7 ** 2 * toeplitz(np.concatenate([[1.0 + 1e-3], rho, np.zeros(40)]))
    # 1^T Σ 1 for the n x n Toeplitz matrix, without forming it: n γ0 + 2 Σ_k (n − k) γ_k
    g = sigma[0]
    total = n * g[0] + 2.0 * sum((n - k) * g[k] for k in range(1, len(rho) + 1))
    assert nm.long_run_sd / math.sqrt(n) == pytest.approx(math.sqrt(total) / n, rel=1e-3)


@pytest.mark.parametrize("name", ["C/fir/none/0", pytest.param("A/fir/hysteresis_level/0", marks=pytest.mark.slow)])
def test_an_fir_filtered_record_is_explained(tmp_path, name):
    """FIR-filtered velocity and torque of the independent generator, the taps in the sidecar: the
    hidden cause exactly (none, or the hysteresis level), verdict explained (neither was with the
    AR model of the chain), the noise model MA(15)."""
    from daq_diagnose import diagnose_scenario

    doc, _, truth = diagnose_scenario(tmp_path, name)
    assert sorted(c for c in doc["causes"] if c != "none") == sorted(truth["causes"])
    assert doc["verdict"] == "explained"
    assert doc["noise"]["per_run"][0]["model"] == f"MA({len(TAPS) - 1})"
