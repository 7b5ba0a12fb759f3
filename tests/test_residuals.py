"""Residual analysis (designcalc.diagnosis.residuals): synthetic residuals with known structure.

Records like the rig's: 2 s sampled at τ_s = 0.781 ms (2,561 samples, Nyquist 640 Hz), white
velocity noise σ; every random series comes from a seeded numpy generator. Tolerances are derived
in the comments (and in the module Notes) from the sampling distributions of the estimators.
"""

import json
import math

import numpy as np
import pytest
from scipy import signal

from designcalc.diagnosis.residuals import (ALPHA, RMS_EXPLAINED, ResidualRun, analyse, effective_sample_fraction,
                                            autocorrelation, verdict, verdict_sentence)
from designcalc.errors import InputError

DT = 0.781e-3  # [s] Krak 2016 sampling period
N = 2561  # a 2-s record
T = np.arange(N) * DT
SIGMA = 0.02  # [rad/s] white velocity noise
SIGNAL_RMS = 1.0  # [rad/s] RMS of the measured velocity about its final value
IMPACTS = np.array([0.1, 0.45, 0.8, 1.15, 1.5])  # [s] model impacts, 0.35 s apart
STAGE = np.where(T < 0.3, "III+", np.where(T < 0.7, "II+", np.where(T < 1.2, "I-", "clearance"))).astype(object)
REGIME = np.where(T < 0.4, "DS", np.where(T < 0.9, "SS", "NI")).astype(object)
SUSPECTS = {"natural_frequency_hz": 10.0}


def run(residual, impacts=IMPACTS, stage=STAGE, regime=REGIME, sigma=SIGMA, t=T):
    return ResidualRun(t=t, residual=residual, sigma=sigma, unit="rad/s", impact_times=impacts, stage=stage,
                       regime=regime, signal_rms=SIGNAL_RMS)


def white(rng, n=N, scale=SIGMA):
    return scale * rng.standard_normal(n)


def ringing(t, impacts, frequency, zeta, amplitude):
    """Damped sine started at each impact: A e^(−ζω_n τ) sin(ω_d τ), ω_d = 2π f."""
    y = np.zeros_like(t)
    wd = 2 * math.pi * frequency
    decay = zeta * wd / math.sqrt(1 - zeta ** 2)
    for ti in impacts:
        tau = t - ti
        on = tau >= 0
        y[on] += amplitude * np.exp(-decay * tau[on]) * np.sin(wd * tau[on])
    return y


# ---------------------------------------------------------------------------------------------
# white noise


def test_white_noise_is_explained():
    a = analyse([run(white(np.random.default_rng(1)))], suspects=SUSPECTS)
    assert a.findings == []
    assert verdict(a) == "explained"
    assert verdict_sentence(a).startswith("explained")
    # RMS of n unit normals: standard deviation 1/√(2n) = 0.014; 5 of them
    assert abs(a.rms_ratio - 1) < 5 / math.sqrt(2 * N)
    assert a.ljung_box_p > ALPHA and a.whiteness_p > ALPHA and a.ljung_box_dof == 50
    # n_eff/n: τ − 1 has mean 2.26/√n and standard deviation 4.1/√n (module Notes), so
    # n_eff/n ≥ 1/(1 + 18.8/√n) = 0.73 in 99.9 % of records; the estimator is bounded by 1
    assert 1 / (1 + 18.8 / math.sqrt(N)) <= a.effective_sample_fraction <= 1.0
    assert not a.spectral_peak.significant
    json.dumps(a.to_json())


def test_false_finding_rate_of_white_noise_is_below_one_percent():
    """200 seeds of white 2-s records carrying impacts, stages and regimes: every test of every
    kind runs. Each kind is at the family-wise level 1e-3, so the expected rate is below 4e-3 for
    findings and 6e-3 for a verdict other than "explained" (module Notes); ≤ 1 % is 2 of 200."""
    with_findings, not_explained, fractions = 0, 0, []
    for seed in range(200):
        a = analyse([run(white(np.random.default_rng(1000 + seed)))], suspects=SUSPECTS)
        with_findings += bool(a.findings)
        not_explained += verdict(a) != "explained"
        fractions.append(a.effective_sample_fraction)
    assert with_findings <= 2
    assert not_explained <= 2
    # mean of n_eff/n: 1 − 2.26/√n for the unbounded estimator (the bound at 1 raises it), with a
    # standard error 4.1/√n/√200 of the mean; 4 standard errors of margin
    assert 1 - 2.26 / math.sqrt(N) - 4 * 4.1 / math.sqrt(N) / math.sqrt(200) <= np.mean(fractions) <= 1.0


def test_several_runs_are_pooled():
    rng = np.random.default_rng(7)
    a = analyse([run(white(rng)), run(white(rng, scale=3 * SIGMA), sigma=3 * SIGMA)], suspects=SUSPECTS)
    assert a.n_samples == 2 * N and len(a.rms_ratio_per_run) == 2
    assert verdict(a) == "explained"
    assert a.spectrum_dof == 20  # 5 non-overlapping 512-sample segments per run, 2 dof each


# ---------------------------------------------------------------------------------------------
# correlated noise


def test_ar1_noise_effective_sample_fraction_and_verdict():
    """AR(1), ρ = 0.8, on 8 records (4 load levels twice): n_eff/n → (1 − ρ)/(1 + ρ) = 1/9.

    Tolerance: the truncated estimator's relative standard deviation is at most √(2(2K + 1)/n)
    (rectangular lag window at f = 0, Priestley 1981; 0.065 here), 4 of them, plus the truncation
    bias 2 Σ_(k>K) ρ^k / τ = 2 ρ^(K+1) / ((1 − ρ) τ)."""
    rho = 0.8
    rng = np.random.default_rng(3)
    marginal = SIGMA  # σ given as the marginal level: the RMS is at the noise, only whiteness fails
    runs = []
    for _ in range(8):
        e = rng.standard_normal(N + 200) * marginal * math.sqrt(1 - rho ** 2)
        runs.append(run(signal.lfilter([1.0], [1.0, -rho], e)[200:]))
    a = analyse(runs, suspects=SUSPECTS)
    expected = (1 - rho) / (1 + rho)
    k, n = a.correlation_lags, a.n_samples
    tau = (1 + rho) / (1 - rho)
    tol = 4 * math.sqrt(2 * (2 * k + 1) / n) + 2 * rho ** (k + 1) / ((1 - rho) * tau)
    assert abs(a.effective_sample_fraction / expected - 1) <= tol
    assert tol < 0.35
    assert a.ljung_box_p < 1e-12 and abs(a.autocorrelation[0] - rho) < 0.05
    assert abs(a.rms_ratio - 1) < 0.1
    assert verdict(a) == "not explained"
    assert "correlated" in verdict_sentence(a)
    # a red spectrum: significant low-frequency bins but no peak, so no oscillation finding
    assert not [f for f in a.findings if f["kind"] == "oscillation"]
    assert a.spectral_peak.significant and not a.spectral_peak.prominent


def test_effective_sample_fraction_is_bounded():
    x = np.cumsum(np.random.default_rng(0).standard_normal(500))  # random walk: τ of the order of n
    rho, _ = autocorrelation([x])
    frac, k = effective_sample_fraction(rho, len(x))
    assert 1 / len(x) <= frac < 0.05 and k > 10
    alternating = np.tile([1.0, -1.0], 200)  # negative correlation: n_eff > n is bounded to n
    rho, _ = autocorrelation([alternating])
    assert effective_sample_fraction(rho, 400)[0] == 1.0


# ---------------------------------------------------------------------------------------------
# oscillations


def _ringing_analysis(suspects):
    rng = np.random.default_rng(11)
    r = white(rng) + ringing(T, IMPACTS, 115.0, 0.02, 15 * SIGMA)
    return analyse([run(r)], suspects=suspects)


def test_ringing_after_impacts_is_an_arm_mode():
    """115-Hz ringing, ζ = 0.02, amplitude 15 σ after each impact: the damped-sinusoid fit over the
    five windows between impacts (about 2,200 samples) has standard errors of 0.023 Hz and 2e-4 in
    ζ; the issue's tolerances (2 %, 30 %) are far wider. One window's amplitude is known to about
    √(2/n_d) σ, n_d ≈ 90 samples within a decay time: 0.15 σ, 1 % of 15 σ; 20 % is generous."""
    a = _ringing_analysis(SUSPECTS)
    osc = [f for f in a.findings if f["kind"] == "oscillation"]
    assert len(osc) == 1
    o = osc[0]
    assert abs(o["frequency_hz"] / 115.0 - 1) < 0.02
    assert abs(o["damping_ratio"] / 0.02 - 1) < 0.30
    assert o["excited_at_impacts"] is True
    assert abs(o["amplitude"] / (15 * SIGMA) - 1) < 0.2  # initial amplitude, 15 σ
    assert abs(o["amplitude_relative"] - 15 * SIGMA / SIGNAL_RMS) < 0.2 * 15 * SIGMA / SIGNAL_RMS
    assert "arm" in o["suggestion"] and "Krak 2016, Eq. 6" in o["suggestion"]
    assert "saleh2015-a1-3dof.toml" in o["suggestion"]
    assert "Hz" in o["description"] and "rad/s" in o["description"] and o["evidence"] == "decisive"
    assert abs(a.spectral_peak.frequency_hz - 115) < 2.5  # within one 2.5-Hz bin
    assert verdict(a) == "not explained"
    assert not [f for f in a.findings if f["kind"] != "oscillation"]
    json.dumps(a.to_json())


def test_ringing_matches_the_arm_geometry():
    """The case's arm geometry gives 110 Hz (Krak 2016, Eq. 6): 115 Hz is within 15 % of it."""
    (o,) = _ringing_analysis({"natural_frequency_hz": 10.0, "arm_flexural_hz": 110.0}).findings
    assert "of the torsion arm's first flexural mode computed from the case's arm geometry" in o["suggestion"]
    far = _ringing_analysis({"natural_frequency_hz": 10.0, "arm_flexural_hz": 200.0}).findings[0]
    assert "other compliant parts" in far["suggestion"]


def test_ringing_between_dense_impacts_on_a_large_model_error():
    """The baseline's case: impacts every 50 ms (DS) then every 100 ms (SS), the 115-Hz ringing re-excited
    at each, on a decaying 10-Hz error of 60 σ. Two oscillations, not the comb lines of the periodic
    impacts (80 Hz, 40 Hz): the natural-frequency error and the arm mode. Windows of 5.75 periods
    leave 2.25 periods each for the fit; tolerances as above."""
    rng = np.random.default_rng(21)
    impacts = np.concatenate([np.arange(0.05, 0.6, 0.05), np.arange(0.6, 1.3, 0.1)])
    r = white(rng) + ringing(T, impacts, 115.0, 0.02, 15 * SIGMA) + ringing(T, [0.0], 10.0, 0.02, 60 * SIGMA)
    a = analyse([run(r, impacts=impacts, stage=None, regime=None)], suspects=SUSPECTS)
    low, arm = sorted((f for f in a.findings if f["kind"] == "oscillation"), key=lambda f: f["frequency_hz"])
    assert abs(low["frequency_hz"] / 10.0 - 1) < 0.02 and "natural frequency" in low["suggestion"]
    assert abs(arm["frequency_hz"] / 115.0 - 1) < 0.02 and abs(arm["damping_ratio"] / 0.02 - 1) < 0.3
    assert arm["excited_at_impacts"] is True and "arm" in arm["suggestion"]
    assert len(a.findings) == 2


def test_steady_hum_is_not_excited_by_impacts():
    rng = np.random.default_rng(5)
    r = white(rng) + 3 * SIGMA * np.sin(2 * math.pi * 50.0 * T + 0.3)
    a = analyse([run(r)], suspects=SUSPECTS)
    (o,) = [f for f in a.findings if f["kind"] == "oscillation"]
    assert abs(o["frequency_hz"] - 50.0) < 0.1
    assert o["excited_at_impacts"] is False and o["damping_ratio"] is None
    assert abs(o["amplitude"] / (3 * SIGMA) - 1) < 0.1
    assert "mains" in o["suggestion"]


def test_oscillation_at_the_natural_frequency_blames_the_model():
    """A decaying 10-Hz error over the record (the model's frequency/decay is off), with impacts every
    50 ms (too close for windows): the fit over the whole run gives the decay."""
    rng = np.random.default_rng(9)
    r = white(rng) + ringing(T, [0.0], 10.2, 0.03, 8 * SIGMA)
    a = analyse([run(r, impacts=np.arange(0.0, 1.0, 0.05))], suspects=SUSPECTS)
    (o,) = [f for f in a.findings if f["kind"] == "oscillation"]
    assert abs(o["frequency_hz"] / 10.2 - 1) < 0.02
    assert o["damping_ratio"] is not None and abs(o["damping_ratio"] / 0.03 - 1) < 0.3
    assert abs(o["amplitude"] / (8 * SIGMA) - 1) < 0.2  # at the start of the record
    assert o["excited_at_impacts"] is False  # decays over the record; impacts too dense to tell
    assert "natural frequency" in o["suggestion"] and "stiffness" in o["suggestion"]


# ---------------------------------------------------------------------------------------------
# drift, stage, regime


def test_linear_drift():
    """Drift from −1 σ to +1 σ over the record: rate σ/s. The slope's standard error is
    σ √(12/n)/T_record = 0.034 σ/s; 5 of them."""
    rng = np.random.default_rng(4)
    rate = SIGMA / 1.0
    r = white(rng) + rate * (T - T.mean())
    a = analyse([run(r)], suspects=SUSPECTS)
    (d,) = [f for f in a.findings if f["kind"] == "drift"]
    assert abs(d["rate"] - rate) < 5 * 0.034 * SIGMA
    assert d["rate_unit"] == "rad/s²" and "rad/s" in d["description"]
    assert not [f for f in a.findings if f["kind"] == "oscillation"]
    assert verdict(a) == "not explained"


@pytest.mark.parametrize("attr, label", [("stage", "III+"), ("regime", "DS")])
def test_residual_concentrated_in_one_label(attr, label):
    """Residual 5× larger where the label holds: the RMS factor has a relative standard error
    about 1/√(2 n_in) ≈ 4 % (n_in ≥ 384 samples); a tolerance of 1 (20 %)."""
    rng = np.random.default_rng(6)
    labels = STAGE if attr == "stage" else REGIME
    r = white(rng) * np.where(labels == label, 5.0, 1.0)
    kw = {"stage": STAGE, "regime": None} if attr == "stage" else {"stage": None, "regime": REGIME}
    a = analyse([run(r, **kw)], suspects=SUSPECTS)
    (f,) = [f for f in a.findings if f["kind"] == attr]
    assert f[attr] == label and abs(f["factor"] - 5.0) < 1.0
    assert f["rms_ratio"] > 4 and "σ" in f["description"]
    assert not [f for f in a.findings if f["kind"] in ("drift", "oscillation")]  # no collateral findings
    # white but heteroscedastic: Ljung-Box (constant level) rejects, its robust form does not
    assert a.ljung_box_p < ALPHA < a.whiteness_p
    json.dumps(a.to_json())


# ---------------------------------------------------------------------------------------------
# verdict


def test_partially_explained():
    """Baseline: a large decaying 10-Hz error (RMS ≈ 4 σ); extended: a broadband residual at 1.6 σ.
    Excess mean square 15 → 1.56: 90 % removed, more than half, but not at the noise level."""
    rng = np.random.default_rng(8)
    base = analyse([run(white(rng) + ringing(T, [0.0], 10.0, 0.01, 7 * SIGMA))], suspects=SUSPECTS)
    ext = analyse([run(white(rng, scale=1.6 * SIGMA))], suspects=SUSPECTS)
    assert base.rms_ratio > 3 and abs(ext.rms_ratio - 1.6) < 0.05
    assert verdict(ext, base) == "partially explained"
    assert verdict(ext) == "not explained" and verdict(base, base) == "not explained"
    s = verdict_sentence(ext, base)
    assert s.startswith("partially explained") and "%" in s and "σ" in s
    # a baseline already at the noise level has no excess to share: not "partially"
    quiet = analyse([run(white(rng, scale=1.2 * SIGMA))], suspects=SUSPECTS)
    assert verdict(ext, quiet) == "not explained"


def test_explained_needs_the_noise_level():
    a = analyse([run(white(np.random.default_rng(2), scale=1.5 * SIGMA))], suspects=SUSPECTS)
    assert a.rms_ratio > RMS_EXPLAINED and a.white and verdict(a) == "not explained"


def test_bad_input_raises():
    rng = np.random.default_rng(0)
    t = T.copy()
    t[100] += 0.5 * DT
    with pytest.raises(InputError):
        run(white(rng), t=t)
    with pytest.raises(InputError):
        run(white(rng), sigma=0.0)
    with pytest.raises(InputError):
        analyse([run(white(rng))], suspects={"arm_hz": 100.0})
    with pytest.raises(InputError):
        analyse([run(white(rng)), run(white(rng)[:1000], stage=None, regime=None, t=np.arange(1000) * 2 * DT)])
