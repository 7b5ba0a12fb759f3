"""Is the residual of a fitted model noise, and what structure is left? (pure functions on arrays)

``analyse(runs, suspects=...) -> ResidualAnalysis`` takes, per measured run, the residual
r = simulated − measured of the fit signal on the active window, the white-noise level σ of the run
(estimated from the quiet tail) and what the model knows about the run (its impact times, the damper
stage and the impact regime per sample), and answers with numbers and sentences:

* **level**: ``rms_ratio`` = RMS(r/σ) pooled over the runs (1 for a perfect model);
* **whiteness**: the normalised autocorrelation ρ_k of r/σ at lags 1..m, m = min(50, n/10), the
  Ljung–Box statistic and its p-value, and the effective sample fraction n_eff/n by which to
  inflate least-squares standard errors (cov × n/n_eff);
* **spectral peak**: the Welch spectrum of r/σ divided by the white level 2Δt (white noise of
  level σ has unit level), its most significant peak and its significance;
* **findings**: the structure that is left, each a dict ``{"kind", "description", "suggestion",
  "evidence", "p_value", ...}`` written for an engineer: ``oscillation`` (frequency, damping,
  amplitude, whether the impacts excite it and what it probably is), ``drift`` (a slow trend),
  ``stage`` (the residual concentrated in one damper stage), ``regime`` (in one impact regime).

:func:`verdict` and :func:`verdict_sentence` say whether the (extended) model explains the record.

Notes
-----
Normalised residual z = r/σ per run; n samples in all, n_i per run; ρ_k is the pooled biased
estimator ρ_k = Σ_i Σ_t z̃_t z̃_(t+k) / Σ_i Σ_t z̃_t² of the per-run demeaned z̃ (no pair crosses two
runs), so that E ρ_k ≈ (1 − k/n) times the true autocorrelation.

**Ljung–Box** (Ljung & Box 1978): Q = n(n + 2) Σ_(k=1..m) ρ_k² / P_k with P_k the number of
lag-k pairs (P_k = n − k for one run, Σ_i (n_i − k) pooled), χ²_m under white noise; p = χ²_m.sf(Q).
It assumes a constant noise level: a white residual whose level changes over the record (5 × in
the first 0.3 s, a level that decays with the motion) has var ρ_k = Σ v_t²/(Σ v_t)², up to 4.5
times 1/n, and Ljung–Box calls it correlated in every record. The verdict therefore reads the
heteroscedasticity-consistent form (Diebold 1986; Lobato, Nankervis & Savin 2001), Q_r =
Σ ρ_k² / v_k with v_k = Σ_t z̃_t² z̃_(t+k)² / (Σ_t z̃_t²)², χ²_m as well, which equals Ljung–Box up to
(n + 2)/n for a constant level (``whiteness_p``; both are reported). The residual of a
least-squares fit is slightly less correlated than the errors, so the tests are slightly
conservative.

**Effective sample size** (Bayley & Hammersley 1946; the variance of a mean of correlated samples):
n_eff = n / τ,  τ = 1 + 2 Σ_(k=1..K) ρ_k  (with the biased ρ_k this is 1 + 2 Σ (1 − k/n) ρ_k of the
true correlation), bounded to n_eff/n ∈ [1/n, 1]. The truncation K is Geyer's initial monotone
sequence estimator (Geyer 1992): with the pair sums Γ_j = ρ_(2j) + ρ_(2j+1) (ρ_0 = 1), K = 2J + 1
where Γ_J is the last pair before the first Γ_j ≤ 0, each Γ_j replaced by min(Γ_j, Γ_(j−1)).
For least-squares parameters with smooth sensitivities (varying slowly against the correlation
length) the variance factor is the same τ (the residual's spectrum at low frequency over its white
level), hence cov × n/n_eff. White noise: ρ_k ~ N(0, 1/n), τ − 1 = 2ρ_1 + 2 Σ (positive pairs
before the first negative one), a geometric number (mean 1) of half-normal N(0, 2/n) terms: mean
2.26/√n, standard deviation 4.1/√n, so n_eff/n ≥ 1/(1 + 18.8/√n) in 99.9 % of records (0.73 for a
2-s record of 2,561 samples; checked by Monte Carlo). AR(1) with coefficient ρ: n_eff/n →
(1 − ρ)/(1 + ρ), with relative standard deviation at most √(2(2K + 1)/n), the truncated
rectangular lag window at zero frequency (Priestley 1981, Ch. 6: var f̂(0)/f(0)² ≈ (2/n) Σ_(|k|≤K) 1).

**Spectrum** (Welch 1967): Hann segments of 2^⌊log₂(n_med/4)⌋ samples (32 … 1024, n_med the
median run length; 512 for a 2-s record: 2.5 Hz), not overlapping, a linear trend removed per
segment. The *level* (the mean periodogram over σ²·2Δt: white noise has unit level) is reported;
significance is read on the *shape*, the mean of each segment's periodogram over its own white
level (its median over the M bins / ln 2). For white noise a Hann ordinate at 0 < f < f_Nyquist
is exponential and disjoint segments are independent (Percival & Walden 1993, Ch. 6), so the shape
ordinate is F(ν, d): ν = 2 × the number of segments (10 for a 2-s record), d = 2M (ln 2)² the
equivalent dof of the median (variance 1/(4M f(m)²)); Bonferroni over the M bins between DC and
Nyquist, p_M = min(1, M p). Measured: 0.3–0.7 of the nominal rate at 1e-3 … 4e-6 (conservative).
Why so: overlapping segments make the χ² law approximate and its far tail heavier (1.5 × the
nominal rate at 4e-6, measured); the plain level has a far heavier tail still when the residual's
level changes over the record (5 × the noise in the first 0.3 s gave "oscillations" at random
frequencies); and the shape does not depend on σ (a σ estimated 10 % low would make every bin
significant), the level being tested by ``rms_ratio``. A *peak* is a local maximum standing
:data:`PROMINENCE` (6 dB) above the higher of its two bases (topographic prominence): a red,
falling spectrum has significant bins but no peak. Up to :data:`MAX_OSCILLATIONS` peaks are
reported; a weaker one must lie outside f/1.4 … 1.4 f of each stronger one, above its Hann
side-lobes (−31 dB) and above :data:`SKIRT` = 20 × the stronger one's resonance curve
1/(1 + ((f² − f_p²)/(2ζ f_p²))²): a mode re-excited by periodic impacts shows as a comb of lines
at multiples of the impact rate under its resonance, about segment length / impact interval
(8 for 50-ms impacts) above the curve.

**Oscillation**: the residual is band-passed around the peak f_0 (Butterworth, order 2,
f_0/1.4 … 1.4 f_0; causal for the fits, so that the next impact's response does not leak
backwards; a linear filter maps a damped sinusoid onto one of the same frequency and decay, and
its gain |H| at s = −ζω_n + iω_d is divided out). A damped sinusoid e^(−ζω_n τ)(a cos ω_d τ +
b sin ω_d τ) is fitted by variable projection (Golub & Pereyra 1973: a, b per window by linear
least squares, f_d and ζ shared, bounded least squares from three starts of ζ) to the windows
between impacts, τ the time since the impact, from 3 periods after it (the filter's transient,
time constant 0.66 period, is down to 1 %) to half a period before the next; a window needs 2
periods left (gaps of 5.5 periods, 48 ms at 115 Hz). Standard errors from the Jacobian × n/n_eff
of the fit residual; ζ is reported when above 3 of them. ``excited_at_impacts``: the band mean
square (noise part removed) just after the impacts, [t_i, t_i + W_i), exceeds
:data:`EXCITATION_RATIO` × that just before, [t_i − W_i, t_i), W_i half the shorter gap around
t_i, at most two decay times, at least two periods (else the impact is not used): energy put in
at the impacts, not an oscillation that merely decays over the record. Otherwise (no impacts, or
not excited) the fit runs over each whole run (a decay over the record, or a steady oscillation).

**Drift**: per run, z = c_0 + c_1 (t − t̄) + e by least squares; the covariance of (c_0, c_1) is
the heteroscedasticity-consistent sandwich (White 1980) times n/n_eff of e (a slowly varying
regressor sees the low-frequency level of correlated errors); χ² = cᵀ V⁻¹ c ~ χ²_2, Bonferroni over
the runs.

**Stage / regime**: for each label, the mean square of z in the label against that over the other
labelled samples, F-distributed with (ν_in, ν_out) = n_eff/n × (n_in, n_out) degrees of freedom
under a homogeneous white residual; Bonferroni over the labels; a finding needs the RMS factor ≥
:data:`CONCENTRATION`, the label's own RMS above :data:`RMS_EXPLAINED` σ and at least
:data:`MIN_GROUP_SAMPLES` samples on each side. Only the most significant label is reported.

**Thresholds and the false-finding rate.** Every test is at the family-wise level :data:`ALPHA`
= 1e-3 (Bonferroni within each kind), so a white residual produces a finding with probability
below 4 × 1e-3 (four kinds). Measured on white 2-s records with impacts, stages and regimes: 0 of
the tests' 200 seeds; 3 of 2,000 records (0.15 %; "not explained" 0.2 %) and 1 of 1,000 pools of
three runs. Limits: a trend or offset in the residual makes n_eff small (the drift finding names
it); a residual concentrated in the first cycles is also concentrated in the stages and regimes
visited then (the finding gives the time span). Evidence words translate the corrected p-value on the diagnosis's ΔBIC scale
(2 ln B: above 6 "strong", above 10 "decisive"; Kass & Raftery 1995) through the largest Bayes
factor against the null that the p-value allows, B = 1/(−e p ln p) (Sellke, Bayarri & Berger
2001): p = 1e-3 gives B = 53, 2 ln B = 7.9, "strong"; below p ≈ 3e-4 (B > 148) "decisive".

**Verdict** (:func:`verdict`):

* ``explained``: ``rms_ratio`` ≤ :data:`RMS_EXPLAINED` = 1.3 and white (the robust Ljung–Box
  p > ALPHA, no significant spectral bin) and no finding. 1.3: σ is estimated from std(Δ²y)/√6
  over the final tenth of a 2-s record (256 samples), whose relative standard error is
  √(1.94/512) ≈ 6 % (the second differences are MA(2) with ρ_1 = −2/3, ρ_2 = 1/6); 1.3 is 5 of
  them above 1, so a perfect model is called explained, and a model error of RMS at most
  √(1.3² − 1) = 0.83 σ can hide in it.
  A white residual fails the other tests with probability below about 0.6 % (1e-3 Ljung–Box, 1e-3
  spectrum, 4e-3 findings).
* ``partially explained``: not explained, but the extended model removed more than
  :data:`PARTIAL_SHARE` = one half of the baseline's excess mean square (rms_ratio² − 1, the mean
  square of the model's own error in units of σ², the noise removed: its RMS fell by more than
  1 − 1/√2 = 29 %), and the baseline's excess was itself beyond the noise estimate's uncertainty
  (baseline rms_ratio > 1.3).
* ``not explained``: otherwise.

References
----------
Bayley, G. V. & Hammersley, J. M. (1946). J. R. Stat. Soc. Suppl. 8(2), 184–197 (effective sample size).
Diebold, F. X. (1986). Proc. Am. Stat. Assoc., Bus. Econ. Stat. Section, 323–328 (serial correlation
under ARCH).
Geyer, C. J. (1992). Practical Markov chain Monte Carlo. Statistical Science 7(4), 473–483.
Golub, G. H. & Pereyra, V. (1973). SIAM J. Numer. Anal. 10(2), 413–432 (variable projection).
Kass, R. E. & Raftery, A. E. (1995). Bayes factors. J. Am. Stat. Assoc. 90(430), 773–795.
Krak, M. (2016), Eq. 6 (corrected in the project's equations note §1): the torsion arm's first
flexural mode, f_1 ≈ 81.5 Hz·m / L_A for a steel arm with L_y/L_A = 0.1.
Ljung, G. M. & Box, G. E. P. (1978). Biometrika 65(2), 297–303.
Lobato, I., Nankervis, J. C. & Savin, N. E. (2001). Int. Econ. Rev. 42(1), 187–205 (modified Box–Pierce).
Percival, D. B. & Walden, A. T. (1993). Spectral Analysis for Physical Applications. Cambridge.
Priestley, M. B. (1981). Spectral Analysis and Time Series. Academic Press.
Sellke, T., Bayarri, M. J. & Berger, J. O. (2001). Am. Stat. 55(1), 62–71 (calibration of p values).
Welch, P. D. (1967). IEEE Trans. Audio Electroacoust. AU-15(2), 70–73.
White, H. (1980). Econometrica 48(4), 817–838 (heteroskedasticity-consistent covariance).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from scipy import optimize, signal, stats

from ..errors import InputError
from .mechanisms import hints

ALPHA = 1e-3  # family-wise significance level of every test (Bonferroni within a kind)
RMS_EXPLAINED = 1.3  # [-] residual RMS / σ at or below which the level is "at the noise"
#: the verdicts (``diagnosis.json`` ``verdict``: an interface contract other tools read,
#: docs/outputs.md); the diagnosis from published metrics uses the same words
EXPLAINED, PARTIALLY_EXPLAINED, NOT_EXPLAINED = "explained", "partially explained", "not explained"
PARTIAL_SHARE = 0.5  # [-] share of the baseline's excess mean square to remove for "partially"
PROMINENCE = 4.0  # [-] a spectral peak stands 6 dB above the higher of its two bases
MAX_OSCILLATIONS = 3  # distinct spectral peaks reported as oscillations
SIDELOBE = 10 ** (-3.1)  # [-] Hann side-lobe level (−31 dB): weaker secondary peaks are leakage
PROXIMITY = 0.15  # [-] relative distance within which a frequency "matches" a reference
CONCENTRATION = 2.0  # [-] RMS factor of a stage/regime over the others for a finding
MIN_GROUP_SAMPLES = 50  # samples needed on each side of a stage/regime comparison
EXCITATION_RATIO = 2.0  # [-] band mean square after impacts over elsewhere for "excited"
MAX_LAGS = 50  # Ljung–Box lags (at most n/10)
SKIP_PERIODS = 3.0  # periods left after an impact in a band-passed window (filter transient)
BAND = 1.4  # [-] band-pass f_0/BAND … BAND f_0 around a peak; peaks within it are one feature
FREQUENCY_SPAN = 0.15  # [-] the fitted frequency stays within ± 15 % of the spectral peak
SKIRT = 20.0  # [-] a weaker peak below 20 × a stronger resonance's skirt is part of it (comb lines)
ARM_FLEXURAL_COEFFICIENT = 81.5  # [Hz·m] f_1 · L_A of a steel arm, L_y/L_A = 0.1 (Krak 2016, Eq. 6)
SUSPECTS = ("arm_flexural_hz", "natural_frequency_hz")
REGIME_NAMES = {"DS": "double-sided impact (DS)", "SS": "single-sided impact (SS)", "NI": "no-impact (NI)"}


# ----------------------------------------------------------------------------------------------
# inputs and results


def _labels(x, n: int, name: str):
    if x is None:
        return None
    arr = np.asarray(x, dtype=object)
    if arr.shape != (n,):
        raise InputError(name, arr.shape, f"must hold one label per sample ({n})")
    return np.array([None if (v is None or (isinstance(v, float) and math.isnan(v)) or v == "")
                     else str(v) for v in arr], dtype=object)


@dataclass(frozen=True, eq=False)
class ResidualRun:
    """The residual of one run on its active window.

    Parameters
    ----------
    t : array
        Sample times [s], uniform (steps within 1 % of their median).
    residual : array
        Simulated − measured fit signal at ``t`` [unit].
    sigma : float
        White-noise level of the measured signal [unit], > 0.
    unit : str
        Unit of the signal, e.g. ``"rad/s"``.
    impact_times : array, optional
        Times of the model's impacts / stage changes [s] (may be empty).
    stage : array of str or None, optional
        Damper stage label per sample (``"III+"``, ``"I-"``, ``"clearance"``; None: unknown).
    regime : array of str or None, optional
        Impact regime per sample (``"DS"``, ``"SS"``, ``"NI"``; None: unknown).
    signal_rms : float, optional
        RMS of the measured signal about its final value [unit], for relative amplitudes.
    name : str, optional
        Name of the run in sentences (e.g. the file name).
    """

    t: np.ndarray
    residual: np.ndarray
    sigma: float
    unit: str = ""
    impact_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    stage: np.ndarray | None = None
    regime: np.ndarray | None = None
    signal_rms: float | None = None
    name: str = ""

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        r = np.asarray(self.residual, dtype=float)
        if t.ndim != 1 or len(t) < 16:
            raise InputError("t", t.shape, "must be a 1-D array of at least 16 samples")
        if r.shape != t.shape:
            raise InputError("residual", r.shape, f"must have the shape of t {t.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(r))):
            raise InputError("residual", "non-finite", "t and residual must be finite")
        steps = np.diff(t)
        dt = float(np.median(steps))
        if not dt > 0 or np.max(np.abs(steps - dt)) > 0.01 * dt:
            raise InputError("t", dt, "must be increasing and uniform (steps within 1 % of their median)")
        if not (math.isfinite(self.sigma) and self.sigma > 0):
            raise InputError("sigma", self.sigma, "must be a noise level > 0")
        imp = np.sort(np.asarray(self.impact_times, dtype=float).ravel())
        if not np.all(np.isfinite(imp)):
            raise InputError("impact_times", imp, "must be finite times [s]")
        if self.signal_rms is not None and not (math.isfinite(self.signal_rms) and self.signal_rms >= 0):
            raise InputError("signal_rms", self.signal_rms, "must be an RMS >= 0 or None")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "residual", r)
        object.__setattr__(self, "sigma", float(self.sigma))
        object.__setattr__(self, "impact_times", imp)
        object.__setattr__(self, "stage", _labels(self.stage, len(t), "stage"))
        object.__setattr__(self, "regime", _labels(self.regime, len(t), "regime"))

    @property
    def sample_period(self) -> float:
        """Δt [s]."""
        return float((self.t[-1] - self.t[0]) / (len(self.t) - 1))

    @property
    def normalised(self) -> np.ndarray:
        """z = residual / σ [-]."""
        return self.residual / self.sigma


@dataclass(frozen=True)
class SpectralPeak:
    """The most significant peak of the residual spectrum (else its most significant bin).

    ``level`` is the ordinate over the white level σ²·2Δt [-], ``shape_level`` the ordinate of the
    shape spectrum (segments over their own white level) whose F(ν, d) law gives ``p_value``
    (Bonferroni-corrected over ``bins``); ``prominent``: a peak, not a slope (module Notes)."""

    frequency_hz: float
    level: float
    shape_level: float
    p_value: float
    significant: bool
    prominent: bool
    prominence: float
    dof: float
    bins: int

    def to_json(self) -> dict:
        return {k: (float(v) if isinstance(v, (float, np.floating)) else v)
                for k, v in self.__dict__.items()}


@dataclass(frozen=True, eq=False)
class DampedSinusoidFit:
    """A damped sinusoid fitted to band-passed windows (see the module Notes).

    ``amplitudes`` at each window's onset (τ = 0) in the units of the fitted series, corrected for
    the band-pass gain; ``decaying`` when ζ exceeds 3 standard errors."""

    frequency_hz: float
    damping_ratio: float
    frequency_stderr: float
    damping_stderr: float
    amplitudes: np.ndarray
    n_samples: int

    @property
    def decaying(self) -> bool:
        return bool(self.damping_ratio > 1e-4 and self.damping_ratio > 3.0 * self.damping_stderr)


@dataclass(frozen=True, eq=False)
class ResidualAnalysis:
    """Level, whiteness, spectrum and findings of the normalised residual (see the module Notes).

    Attributes
    ----------
    rms_ratio : float
        RMS(residual/σ) pooled over the runs [-].
    rms_ratio_per_run : tuple of float
    lags, autocorrelation : arrays
        Lags 1..m and ρ_k [-].
    ljung_box_q, ljung_box_dof, ljung_box_p : float, int, float
        Ljung–Box statistic, lags m and p-value.
    whiteness_q, whiteness_p : float
        The heteroscedasticity-consistent portmanteau statistic over the same lags and its p-value
        (the whiteness test of the verdict; module Notes).
    effective_sample_fraction : float
        n_eff/n ∈ [1/n, 1] (multiply a least-squares covariance by its inverse).
    correlation_lags : int
        K, the last lag in the n_eff sum.
    frequency, spectrum_level, spectrum_shape : arrays
        Welch spectrum [Hz], its level over the white level and its shape (segments over their own
        white level, the spectrum the significance is read on) [-].
    spectrum_dof : float
    spectral_peak : SpectralPeak or None
    findings : list of dict
    """

    n_samples: int
    unit: str
    rms_ratio: float
    rms_ratio_per_run: tuple
    lags: np.ndarray
    autocorrelation: np.ndarray
    ljung_box_q: float
    ljung_box_dof: int
    ljung_box_p: float
    whiteness_q: float
    whiteness_p: float
    effective_sample_fraction: float
    correlation_lags: int
    frequency: np.ndarray
    spectrum_level: np.ndarray
    spectrum_shape: np.ndarray
    spectrum_dof: float
    spectral_peak: SpectralPeak | None
    findings: list

    @property
    def white(self) -> bool:
        """Robust Ljung–Box not significant at :data:`ALPHA` and no significant spectral bin."""
        peak = self.spectral_peak is not None and self.spectral_peak.significant
        return bool(self.whiteness_p > ALPHA and not peak)

    @property
    def excess_mean_square(self) -> float:
        """rms_ratio² − 1: the model's own mean-square error in units of σ² [-]."""
        return self.rms_ratio ** 2 - 1.0

    def to_json(self) -> dict:
        return {
            "n_samples": self.n_samples, "unit": self.unit, "rms_ratio": self.rms_ratio,
            "rms_ratio_per_run": list(self.rms_ratio_per_run), "white": self.white,
            "ljung_box": {"q": self.ljung_box_q, "dof": self.ljung_box_dof, "p_value": self.ljung_box_p,
                          "robust_q": self.whiteness_q, "robust_p_value": self.whiteness_p,
                          "autocorrelation_first_lags": [float(x) for x in self.autocorrelation[:10]]},
            "effective_sample_fraction": self.effective_sample_fraction, "correlation_lags": self.correlation_lags,
            "spectral_peak": None if self.spectral_peak is None else self.spectral_peak.to_json(),
            "findings": [dict(f) for f in self.findings],
            "thresholds": {"alpha": ALPHA, "rms_explained": RMS_EXPLAINED, "partial_share": PARTIAL_SHARE,
                           "prominence": PROMINENCE, "concentration": CONCENTRATION,
                           "excitation_ratio": EXCITATION_RATIO, "proximity": PROXIMITY},
        }

    def to_frame(self):
        """The findings as a :class:`pandas.DataFrame`, one row each."""
        import pandas as pd

        return pd.DataFrame([dict(f) for f in self.findings])

    def spectrum_frame(self):
        """The residual spectrum as a :class:`pandas.DataFrame` (``frequency_hz``, ``level``)."""
        import pandas as pd

        return pd.DataFrame({"frequency_hz": self.frequency, "level": self.spectrum_level,
                             "shape": self.spectrum_shape})


# ----------------------------------------------------------------------------------------------
# whiteness


def pooled_autocovariance(series: Sequence[np.ndarray], *, square: bool = False
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Σ over series of Σ_t x̃_t x̃_(t+k) (x̃ demeaned per series; with ``square`` x̃_t² instead of
    x̃_t) and the pair counts P_k, k ≥ 0."""
    nmax = max(len(x) for x in series)
    c = np.zeros(nmax)
    pairs = np.zeros(nmax)
    for x in series:
        x = np.asarray(x, dtype=float) - float(np.mean(x))
        x = x ** 2 if square else x
        n = len(x)
        nfft = 1 << int(math.ceil(math.log2(2 * n)))
        spec = np.fft.rfft(x, nfft)
        c[:n] += np.fft.irfft(spec * np.conj(spec), nfft)[:n]
        pairs[:n] += n - np.arange(n)
    return c, pairs


def autocorrelation(series: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Pooled biased autocorrelation ρ_k, k = 0..max n − 1, and the pair counts P_k (module Notes)."""
    c, pairs = pooled_autocovariance(series)
    rho = c / c[0] if c[0] > 0 else np.zeros_like(c)
    return rho, pairs


def ljung_box(rho: np.ndarray, pairs: np.ndarray, lags: int) -> tuple[float, float]:
    """Ljung–Box Q over lags 1..``lags`` and its χ²_lags p-value (Ljung & Box 1978; pooled)."""
    n = pairs[0]
    k = np.arange(1, lags + 1)
    q = float(n * (n + 2.0) * np.sum(rho[k] ** 2 / pairs[k]))
    return q, float(stats.chi2.sf(q, lags))


def robust_ljung_box(series: Sequence[np.ndarray], rho: np.ndarray, lags: int) -> tuple[float, float]:
    """Q_r = Σ_k ρ_k² / v_k, v_k = Σ_t x̃_t² x̃_(t+k)² / (Σ_t x̃_t²)², and its χ²_lags p-value.

    The portmanteau statistic with heteroscedasticity-consistent variances of ρ_k (Diebold 1986;
    Lobato, Nankervis & Savin 2001); equal to Ljung–Box up to (n + 2)/n for a homoscedastic series."""
    c2, _ = pooled_autocovariance(series, square=True)
    c0 = sum(float(np.sum((np.asarray(x) - np.mean(x)) ** 2)) for x in series)
    k = np.arange(1, lags + 1)
    if c0 <= 0:
        return 0.0, 1.0
    v = c2[k] / c0 ** 2
    q = float(np.sum(np.where(v > 0, rho[k] ** 2 / np.maximum(v, 1e-300), 0.0)))
    return q, float(stats.chi2.sf(q, lags))


def effective_sample_fraction(rho: np.ndarray, n: int) -> tuple[float, int]:
    """n_eff/n = 1/τ, τ = 1 + 2 Σ_(k ≤ K) ρ_k with Geyer's initial monotone sequence, and K.

    ``rho`` the biased autocorrelation from lag 0 (Bayley & Hammersley 1946; Geyer 1992);
    bounded to [1/n, 1]."""
    npairs = (len(rho) - 1) // 2
    if npairs < 1:
        return 1.0, 0
    gam = rho[0:2 * npairs:2] + rho[1:2 * npairs + 1:2]
    total, prev, last = gam[0], gam[0], 1
    for j in range(1, len(gam)):
        g = gam[j]
        if g <= 0:
            break
        g = min(g, prev)
        total += g
        prev = g
        last = 2 * j + 1
    tau = -1.0 + 2.0 * total
    return float(min(1.0, max(1.0 / n, 1.0 / tau)) if tau > 0 else 1.0), int(last)


def _fraction(x: np.ndarray) -> float:
    rho, _ = autocorrelation([x])
    return effective_sample_fraction(rho, len(x))[0]


# ----------------------------------------------------------------------------------------------
# spectrum


def segment_length(lengths: Sequence[int]) -> int:
    """Welch segment: 2^⌊log₂(n_med/4)⌋ samples, 32 … 1024 (0 when the runs are too short)."""
    nmed = float(np.median(lengths))
    if nmed < 32:
        return 0
    return int(min(1024, max(32, 2 ** int(math.floor(math.log2(max(nmed / 4.0, 1.0)))))))


def residual_spectrum(series: Sequence[np.ndarray], sample_period: float
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Welch spectrum of normalised residuals: frequency [Hz], level over the white level 2Δt [-],
    shape (each segment over its own median level) [-] and the χ² dof ν (module Notes)."""
    nper = segment_length([len(x) for x in series])
    if nper == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0), 0.0
    win = signal.get_window("hann", nper)
    levels = []
    for x in series:
        nb = len(x) // nper
        if nb:
            seg = signal.detrend(np.asarray(x[: nb * nper]).reshape(nb, nper), axis=1, type="linear")
            levels.append(np.abs(np.fft.rfft(seg * win, axis=1)) ** 2 / np.sum(win ** 2))
    lev = np.concatenate(levels)
    white = np.median(lev[:, 1:-1], axis=1) / math.log(2.0)  # median of an exponential of mean v: v ln 2
    shape = np.where(white[:, None] > 0, lev / np.maximum(white, 1e-300)[:, None], 0.0)
    return (np.fft.rfftfreq(nper, sample_period), lev.mean(axis=0), shape.mean(axis=0),
            2.0 * len(lev))


def _peaks(level: np.ndarray, shape: np.ndarray, dof: float) -> tuple[list[dict], SpectralPeak | None, int]:
    """Significant prominent peaks of the shape (strongest first), the reported peak and its bin."""
    m = len(shape) - 2  # bins 1..m: DC and Nyquist left out
    if m < 3:
        return [], None, 0
    inner = shape[1:m + 1]
    level_dof = 2.0 * m * math.log(2.0) ** 2  # of each segment's median white level (module Notes)
    pvals = np.minimum(1.0, m * stats.f.sf(inner, dof, level_dof))
    idx, props = signal.find_peaks(np.log(np.maximum(inner, 1e-300)), prominence=0.0)
    prom = dict(zip(idx.tolist(), np.exp(props["prominences"]).tolist()))
    peaks = sorted((dict(bin=i + 1, level=float(level[i + 1]), shape=float(inner[i]), p=float(pvals[i]),
                         prominence=pr) for i, pr in prom.items() if pr >= PROMINENCE and pvals[i] < ALPHA),
                   key=lambda d: -d["shape"])
    kept: list[dict] = []
    for pk in peaks:
        if not kept or (pk["shape"] >= SIDELOBE * kept[0]["shape"]
                        and all(max(pk["bin"], q["bin"]) > BAND * min(pk["bin"], q["bin"]) for q in kept)):
            kept.append(pk)
    kept = kept[:MAX_OSCILLATIONS]
    b = kept[0]["bin"] if kept else int(np.argmax(inner)) + 1
    pr = prom.get(b - 1, 1.0)
    return kept, SpectralPeak(frequency_hz=float("nan"), level=float(level[b]), shape_level=float(shape[b]),
                              p_value=float(pvals[b - 1]), significant=bool(pvals[b - 1] < ALPHA),
                              prominent=bool(pr >= PROMINENCE), prominence=float(pr), dof=float(dof), bins=m), b


def _interpolate_peak(freq: np.ndarray, level: np.ndarray, b: int) -> float:
    """Peak frequency by a parabola through the log levels of bins b−1, b, b+1 [Hz]."""
    if b < 1 or b + 1 >= len(level):
        return float(freq[b])
    y0, y1, y2 = np.log(np.maximum(level[b - 1:b + 2], 1e-300))
    den = y0 - 2 * y1 + y2
    shift = 0.5 * (y0 - y2) / den if den < 0 else 0.0
    return float(freq[b] + max(-0.5, min(0.5, shift)) * (freq[1] - freq[0]))


# ----------------------------------------------------------------------------------------------
# damped sinusoid


def _columns(tau: np.ndarray, fd: float, zeta: float) -> np.ndarray:
    wd = 2.0 * math.pi * fd
    decay = zeta * wd / math.sqrt(1.0 - zeta ** 2)
    env = np.exp(-decay * tau)
    return np.column_stack((env * np.cos(wd * tau), env * np.sin(wd * tau)))


def fit_damped_sinusoid(segments: Sequence[tuple[np.ndarray, np.ndarray]], frequency_hz: float, *,
                        damped: bool = True, frequency_span: float = FREQUENCY_SPAN,
                        gain=None) -> DampedSinusoidFit | None:
    """Fit y = e^(−ζω_n τ)(a_j cos ω_d τ + b_j sin ω_d τ) to windows j by variable projection.

    Parameters
    ----------
    segments : sequence of (tau, y)
        Time since each window's onset [s] and the series (one amplitude and phase per window).
    frequency_hz : float
        Start of the damped frequency f_d = ω_d/2π [Hz]; bounded to ± ``frequency_span`` of it.
    damped : bool
        Fit ζ (bounded to [0, 0.5]); else ζ = 0 (a steady sinusoid).
    gain : callable, optional
        Amplitude gain g(f_d, ζ) [-] of a filter applied to y, to correct the amplitudes.

    Notes
    -----
    Golub & Pereyra (1973): for (f_d, ζ) the per-window (a_j, b_j) solve a linear least-squares
    problem; the projected residual is minimised by :func:`scipy.optimize.least_squares` from
    ζ ∈ {0.005, 0.03, 0.15}. Standard errors from its Jacobian, × n/n_eff of the fit residual.
    """
    segs = [(np.asarray(a, float), np.asarray(b, float)) for a, b in segments if len(a) >= 8]
    n = sum(len(a) for a, _ in segs)
    if not segs or n < 2 * len(segs) + 4:
        return None
    f0 = float(frequency_hz)
    fscale, zscale = 0.01 * f0, 0.01

    def unpack(u):
        return f0 + fscale * u[0], (zscale * u[1] if damped else 0.0)

    def solve(u):
        fd, zeta = unpack(u)
        out, amps = [], []
        for tau, y in segs:
            a = _columns(tau, fd, zeta)
            coef, *_ = np.linalg.lstsq(a, y, rcond=None)
            out.append(y - a @ coef)
            amps.append(math.hypot(coef[0], coef[1]))
        return np.concatenate(out), np.array(amps)

    span = frequency_span * f0 / fscale
    lo, hi = ([-span, 0.0], [span, 0.5 / zscale]) if damped else ([-span], [span])
    best = None
    for z0 in ((0.005, 0.03, 0.15) if damped else (0.0,)):
        u0 = [0.0, z0 / zscale] if damped else [0.0]
        res = optimize.least_squares(lambda u: solve(u)[0] if damped else solve([u[0], 0.0])[0], u0,
                                     bounds=(lo, hi), method="trf", x_scale=1.0)
        if best is None or res.cost < best.cost:
            best = res
    u = best.x if damped else np.array([best.x[0], 0.0])
    resid, amps = solve(u)
    fd, zeta = unpack(u)
    k = len(best.x)
    dof = max(n - k - 2 * len(segs), 1)
    s2 = float(np.sum(resid ** 2)) / dof
    frac = max(_fraction(resid), 1.0 / n)
    jac = best.jac
    try:
        cov = np.linalg.inv(jac.T @ jac) * s2 / frac
        se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        se = np.full(k, np.inf)
    g = float(gain(fd, zeta)) if gain is not None else 1.0
    return DampedSinusoidFit(frequency_hz=float(fd), damping_ratio=float(zeta),
                             frequency_stderr=float(se[0] * fscale),
                             damping_stderr=float(se[1] * zscale) if damped else 0.0,
                             amplitudes=amps / max(g, 1e-12), n_samples=int(n))


# ----------------------------------------------------------------------------------------------
# findings


def _q(x: float, unit: str = "") -> str:
    """3 significant digits with the unit."""
    if x is None or not math.isfinite(x):
        return "n/a"
    s = f"{x:.3g}"
    if "e" in s:
        mant, exp = s.split("e")
        s = f"{mant}e{int(exp)}"
    return f"{s} {unit}".strip()


def evidence(p: float) -> str:
    """Words for a corrected p-value [-] on the ΔBIC scale, 2 ln B with B = 1/(−e p ln p) (Notes)."""
    if p <= 0:
        return "decisive"
    two_ln_b = -2.0 * math.log(-math.e * p * math.log(p)) if p < 1 / math.e else 0.0
    return "decisive" if two_ln_b > 10 else "strong" if two_ln_b > 6 else "positive" if two_ln_b > 2 else "weak"


def _p_txt(p: float) -> str:
    return "p < 1e-12" if p < 1e-12 else f"p = {p:.1e}"


def _bandpass(f0: float, dt: float):
    nyq = 0.5 / dt
    lo, hi = f0 / BAND, f0 * BAND
    if hi >= 0.95 * nyq:
        return signal.butter(2, lo, btype="highpass", fs=1.0 / dt, output="sos")
    return signal.butter(2, [lo, hi], btype="bandpass", fs=1.0 / dt, output="sos")


def _filter_gain(sos, dt: float):
    """Amplitude gain |H(e^(s Δt))| of the causal filter for the damped sinusoid of frequency f_d and
    damping ζ (s = −ζω_n + iω_d: a decaying input sits closer to the filter's poles, its gain is
    above |H(iω)|), and the variance of unit white noise after the zero-phase filter (power |H|⁴)."""
    w, h = signal.sosfreqz(sos, worN=8192, fs=1.0 / dt)
    band_noise = float(np.trapezoid(np.abs(h) ** 4, w) * 2.0 * dt)

    def gain(fd, zeta=0.0):
        wd = 2.0 * math.pi * fd
        zinv = np.exp(-complex(-zeta * wd / math.sqrt(1.0 - zeta ** 2), wd) * dt)
        num = sos[:, 0] + sos[:, 1] * zinv + sos[:, 2] * zinv ** 2
        den = sos[:, 3] + sos[:, 4] * zinv + sos[:, 5] * zinv ** 2
        return float(abs(np.prod(num / den)))

    return gain, band_noise


def _listing(phrases, conjunction: str) -> str:
    """``"a, b and c"``: the phrases joined (the mechanisms' hints, :func:`.mechanisms.hints`)."""
    phrases = list(phrases)
    if not phrases:
        return "no registered mechanism"
    return phrases[0] if len(phrases) == 1 else f"{', '.join(phrases[:-1])} {conjunction} {phrases[-1]}"


def _suggestion(f: float, excited: bool, suspects: dict) -> str:
    fn = suspects.get("natural_frequency_hz")
    arm = suspects.get("arm_flexural_hz")
    arm_eq = (f"the torsion arm's first flexural mode (Krak 2016, Eq. 6: f_1 ≈ "
              f"{ARM_FLEXURAL_COEFFICIENT:g} Hz·m / L_A for a steel arm with L_y/L_A = 0.1, which puts "
              f"{_q(f, 'Hz')} at an arm length L_A ≈ {ARM_FLEXURAL_COEFFICIENT / f:.2f} m)")
    chain = ("model the arm as a second inertia coupled by its bending stiffness with a chain case "
             "(cases/saleh2015-a1-3dof.toml)")
    if arm and abs(f / arm - 1.0) <= PROXIMITY:
        return (f"{_q(f, 'Hz')} is within {abs(f / arm - 1) * 100:.0f} % of the torsion arm's first flexural "
                f"mode computed from the case's arm geometry ({_q(arm, 'Hz')}, Krak 2016, Eq. 6): the arm is "
                f"not rigid at this frequency; {chain}.")
    if fn:
        for h in (1, 2, 3):
            if abs(f / (h * fn) - 1.0) <= PROXIMITY:
                if h == 1:
                    return (f"the residual oscillates at the rig's own natural frequency ({_q(f, 'Hz')} against "
                            f"{_q(fn, 'Hz')}): the model's natural frequency or its decay is off (the stiffness "
                            f"of the stage the motion is in, the inertia, or the damping); the candidate "
                            f"mechanisms {_listing(hints('natural_frequency'), 'and')} address it.")
                return (f"{_q(f, 'Hz')} is {h} times the rig's natural frequency ({_q(fn, 'Hz')}): a harmonic "
                        f"of the rig's own motion, which the impacts make non-sinusoidal; the model's impact "
                        f"timing is off (the stage stiffness, the clearance or the preload).")
    mains = next((m for m in (50.0, 60.0) for k in range(1, 9) if abs(f / (k * m) - 1.0) <= 0.02), None)
    if not excited:
        txt = ("a steady oscillation not tied to the model's impacts: an external disturbance "
               "(the mains at 50/60 Hz and its harmonics, a pump, the compressed-air supply) or a sensor "
               "artefact; check the raw record and the instrument chain")
        if mains:
            txt += f" ({_q(f, 'Hz')}: the {mains:.0f}-Hz mains or a harmonic of it, mains hum is likely)"
        return txt + "."
    if fn is None or f > 1.5 * fn:
        txt = f"an unmodelled structural mode excited by the impacts, e.g. {arm_eq}; {chain}"
        if arm:
            txt += (f"; the case's arm geometry gives {_q(arm, 'Hz')} ({(f / arm - 1) * 100:+.0f} %), so look "
                    f"also at other compliant parts (the spline shaft, the hub, the fixture)")
        return txt + "."
    return (f"an oscillation excited by the impacts at {f / fn:.2f} times the natural frequency: an "
            f"unmodelled compliance or second mode (the spline contact, a compliant shaft); a chain case "
            f"(cases/saleh2015-a1-3dof.toml) can model it.")


def _in_skirt(f: float, shape: float, primary: dict, resolution: float) -> bool:
    """Whether a weaker peak at f [Hz] is the skirt of a stronger oscillation: its shape level is
    below :data:`SKIRT` times that of the primary's resonance there, 1/(1 + ((f² − f_p²)/(2ζ f_p²))²)
    (ζ at least the spectral resolution's half-bandwidth Δf/(2 f_p))."""
    fp = primary["frequency_hz"]
    zeta = max(primary["damping_ratio"] or 0.0, resolution / (2.0 * fp))
    skirt = 1.0 / (1.0 + ((f ** 2 - fp ** 2) / (2.0 * zeta * fp ** 2)) ** 2)
    return shape <= SKIRT * primary["spectral_shape"] * skirt


def _oscillation(f0: float, peak: dict, runs: Sequence[ResidualRun], dt: float, suspects: dict,
                 unit: str) -> dict:
    sos = _bandpass(f0, dt)
    gain, band_noise = _filter_gain(sos, dt)
    period = 1.0 / f0
    skip = SKIP_PERIODS * period
    bands = [signal.sosfiltfilt(sos, r.normalised) for r in runs]  # zero phase: energy in time
    causal = [signal.sosfilt(sos, r.normalised) for r in runs]  # for the fits: nothing leaks backwards
    # windows between impacts
    win_segs, win_meta = [], []
    for i, (r, zc) in enumerate(zip(runs, causal)):
        imp = r.impact_times[(r.impact_times >= r.t[0]) & (r.impact_times < r.t[-1])]
        for j, ti in enumerate(imp):
            end = (imp[j + 1] - 0.5 * period) if j + 1 < len(imp) else r.t[-1]
            sel = (r.t >= ti + skip) & (r.t <= end)
            if end - ti - skip >= 2 * period and np.count_nonzero(sel) >= 8:
                win_segs.append((r.t[sel] - ti, zc[sel]))
                win_meta.append(i)
    fit_w = fit_damped_sinusoid(win_segs, f0, damped=True, gain=gain) if win_segs else None
    # energy just after each impact against just before it
    ms_in = ms_out = n_in = n_out = 0.0
    for r, zb in zip(runs, bands):
        imp = r.impact_times[(r.impact_times >= r.t[0]) & (r.impact_times < r.t[-1])]
        edges = np.concatenate(([r.t[0]], imp, [r.t[-1]]))
        after = np.zeros(len(r.t), dtype=bool)
        before = np.zeros(len(r.t), dtype=bool)
        for j, ti in enumerate(imp):
            w = 0.5 * min(ti - edges[j], edges[j + 2] - ti)
            if fit_w is not None and fit_w.decaying:
                w = min(w, 2.0 / (fit_w.damping_ratio * 2.0 * math.pi * fit_w.frequency_hz))
            if w >= 2.0 * period:
                after |= (r.t >= ti) & (r.t < ti + w)
                before |= (r.t >= ti - w) & (r.t < ti)
        before &= ~after
        ms_in, n_in = ms_in + float(np.sum(zb[after] ** 2)), n_in + np.count_nonzero(after)
        ms_out, n_out = ms_out + float(np.sum(zb[before] ** 2)), n_out + np.count_nonzero(before)
    ex_in = ms_in / n_in - band_noise if n_in else 0.0
    ex_out = ms_out / n_out - band_noise if n_out else 0.0
    excited = bool(n_in >= 10 and n_out >= 10 and ex_in > 0 and ex_in > EXCITATION_RATIO * max(ex_out, 0.0))
    concentration = ex_in / ex_out if ex_out > 0 else float("inf")
    if excited and fit_w is not None:
        fit, decay_where, amp_where = fit_w, "after each impact", "after an impact"
        used = win_meta
    else:  # one window per run: a decay over the record, or a steady oscillation
        segs, used = [], []
        for i, (r, zc) in enumerate(zip(runs, causal)):
            sel = r.t >= r.t[0] + skip
            if np.count_nonzero(sel) >= 8:
                segs.append((r.t[sel] - r.t[0], zc[sel]))
                used.append(i)
        fit = fit_damped_sinusoid(segs, f0, damped=True, gain=gain) if segs else None
        if fit is not None and not fit.decaying:
            fit = fit_damped_sinusoid(segs, f0, damped=False, gain=gain)
        decay_where, amp_where = "over the record", "at the start of the record"
    sig = np.array([runs[i].sigma for i in used]) if fit is not None else np.array([runs[0].sigma])
    srms = [runs[i].signal_rms for i in used] if fit is not None else [runs[0].signal_rms]
    freq = fit.frequency_hz if fit is not None else f0
    if fit is not None and abs(freq / f0 - 1.0) > 0.99 * FREQUENCY_SPAN:  # at its bound: keep the spectrum's
        freq = f0
    zeta = fit.damping_ratio if (fit is not None and fit.decaying) else None
    amps_z = fit.amplitudes if fit is not None else np.array([math.sqrt(2 * max(peak["level"], 0.0))])
    amp_z = float(np.median(amps_z))
    amp = float(np.median(amps_z * sig))
    rel_list = [a * s / rm for a, s, rm in zip(amps_z, sig, srms) if rm]
    rel = float(np.median(rel_list)) if rel_list else None
    fn = suspects.get("natural_frequency_hz")
    parts = [f"the residual oscillates at {_q(freq, 'Hz')}"]
    if fn:
        parts[0] += f" ({freq / fn:.2f} times the rig's natural frequency of {_q(fn, 'Hz')})"
    if zeta is not None:
        parts.append(f"decaying with damping ratio {zeta:.3g} {decay_where}")
    else:
        parts.append("without a measurable decay")
    amp_txt = f"amplitude {_q(amp, unit)} {amp_where if zeta is not None else ''}".rstrip()
    amp_txt += f" ({amp_z:.3g} σ" + (f", {rel * 100:.2g} % of the signal RMS)" if rel is not None else ")")
    parts.append(amp_txt)
    if excited:
        parts.append("the model's impacts excite it (band energy just after them "
                     + (f"{_q(concentration)} times that just before)" if math.isfinite(concentration)
                        else "well above that just before)"))
    elif n_in:
        parts.append("the model's impacts do not excite it"
                     + (f" (band energy just after them {_q(concentration)} times that just before)"
                        if math.isfinite(concentration) else ""))
    elif len(np.concatenate([r.impact_times for r in runs])):
        parts.append("the impacts are too close together to tell whether they excite it")
    suggestion = _suggestion(freq, excited, suspects)
    desc = "; ".join(parts) + f"; spectral level {_q(peak['level'])} times the white noise level, " \
        f"evidence {evidence(peak['p'])} ({_p_txt(peak['p'])}). Probable cause: {suggestion}"
    return {"kind": "oscillation", "description": desc[0].upper() + desc[1:], "suggestion": suggestion,
            "evidence": evidence(peak["p"]), "p_value": float(peak["p"]), "frequency_hz": float(freq),
            "frequency_stderr_hz": None if fit is None else float(fit.frequency_stderr),
            "damping_ratio": None if zeta is None else float(zeta),
            "damping_ratio_stderr": None if zeta is None else float(fit.damping_stderr),
            "amplitude": amp, "amplitude_sigma": amp_z, "amplitude_relative": rel, "unit": unit,
            "excited_at_impacts": excited,
            "impact_concentration": float(concentration) if n_in and math.isfinite(concentration) else None,
            "spectral_level": float(peak["level"]), "spectral_shape": float(peak["shape"])}


def _per_second(unit: str) -> str:
    return {"rad": "rad/s", "rad/s": "rad/s²", "rad/s^2": "rad/s³", "rad/s²": "rad/s³"}.get(unit, f"{unit}/s")


DRIFT_CAUSES = {
    "rad/s": "a velocity offset or a slow drift of the vibrometer (check its zero; Krak 2016 corrects with the "
             "quiet tail of the record), or a slowly varying torque the model lacks",
    "rad": "an angle drift: a velocity offset integrated, or a wrong final angle (static stiffness, preload or "
           "the final torque)"}


def _drifts(runs: Sequence[ResidualRun], unit: str) -> list[dict]:
    out = []
    nr = len(runs)
    for i, r in enumerate(runs):
        z = r.normalised
        x = r.t - float(np.mean(r.t))
        X = np.column_stack((np.ones_like(x), x))
        xtx_inv = np.linalg.inv(X.T @ X)
        c = xtx_inv @ (X.T @ z)
        e = z - X @ c
        lam = 1.0 / max(_fraction(e), 1.0 / len(z))
        meat = (X * (e ** 2)[:, None]).T @ X  # White (1980) sandwich
        v = lam * xtx_inv @ meat @ xtx_inv
        try:
            chi2 = float(c @ np.linalg.solve(v, c))
        except np.linalg.LinAlgError:
            continue
        p = min(1.0, nr * float(stats.chi2.sf(chi2, 2)))
        if p >= ALPHA:
            continue
        duration = float(r.t[-1] - r.t[0])
        rate, offset = float(c[1] * r.sigma), float(c[0] * r.sigma)
        change = rate * duration
        rel = f", {abs(change) / r.signal_rms * 100:.2g} % of the signal RMS" if r.signal_rms else ""
        pre = f"{r.name}: " if r.name else (f"run {i + 1}: " if nr > 1 else "")
        cause = DRIFT_CAUSES.get(unit, "a sensor offset or drift, or a slowly varying load the model lacks")
        trend = (f"drifts by {_q(change, unit)} over the {duration:.2g}-s record (rate "
                 f"{_q(rate, _per_second(unit))}, a change of {abs(c[1] * duration):.2g} σ{rel})")
        level = f"is offset by {_q(offset, unit)} ({abs(c[0]):.2g} σ)"
        what = f"{level} and {trend}" if abs(offset) >= 0.5 * abs(change) else f"{trend}, mean offset {_q(offset, unit)}"
        desc = (f"{pre}the residual {what}, evidence {evidence(p)} ({_p_txt(p)}). Probable cause: {cause}.")
        out.append({"kind": "drift", "description": desc[0].upper() + desc[1:], "suggestion": cause + ".",
                    "evidence": evidence(p), "p_value": p, "run": i, "rate": rate, "rate_unit": _per_second(unit),
                    "offset": offset, "change": change, "unit": unit})
    return out


def _concentration(runs: Sequence[ResidualRun], attr: str, fraction: float) -> dict | None:
    zs, labs, ts = [], [], []
    for r in runs:
        lab = getattr(r, attr)
        if lab is None:
            continue
        keep = np.array([v is not None for v in lab])
        zs.append(r.normalised[keep])
        labs.append(lab[keep])
        ts.append(r.t[keep])
    if not zs:
        return None
    z, lab, t = np.concatenate(zs), np.concatenate(labs), np.concatenate(ts)
    names = sorted(set(lab.tolist()))
    if len(names) < 2:
        return None
    best = None
    for s in names:
        inside = lab == s
        n_in, n_out = int(np.count_nonzero(inside)), int(np.count_nonzero(~inside))
        if n_in < MIN_GROUP_SAMPLES or n_out < MIN_GROUP_SAMPLES:
            continue
        ms_in, ms_out = float(np.mean(z[inside] ** 2)), float(np.mean(z[~inside] ** 2))
        if ms_out <= 0:
            continue
        ratio = ms_in / ms_out
        p = min(1.0, len(names) * float(stats.f.sf(ratio, max(n_in * fraction, 1.0),
                                                        max(n_out * fraction, 1.0))))
        if (p < ALPHA and math.sqrt(ratio) >= CONCENTRATION and math.sqrt(ms_in) > RMS_EXPLAINED
                and (best is None or p < best["p_value"])):
            best = {"label": s, "p_value": p, "rms_ratio": math.sqrt(ms_in), "rms_ratio_others": math.sqrt(ms_out),
                    "factor": math.sqrt(ratio), "n_samples": n_in, "share": n_in / len(z),
                    "t_first": float(np.min(t[inside])), "t_last": float(np.max(t[inside]))}
    return best


REGIME_CAUSES = {
    "DS": "the impacts on both sides (contact lost and regained at the stage-I/II transitions) are modelled "
          "poorly: the stage stiffness near the transitions, a compliant contact (spline_compliance) or impact "
          "damping",
    "SS": "the drive-side impacts are modelled poorly: the stage-II stiffness or preload, a compliant contact "
          "(spline_compliance)",
    "NI": "the motion without impacts is modelled poorly: the stiffness and damping of the stage it settles in "
          "(stiffness_error, stage_damping), or a friction that stops the motion (coulomb_friction)"}


def _label_finding(kind: str, b: dict) -> dict:
    """A ``stage`` or ``regime`` finding from the best label of :func:`_concentration`."""
    s = b["label"]
    if kind == "stage":
        what, others = (f"stage {s}" if s != "clearance" else "the clearance"), "stages"
        sug = (f"the model of {what} is off: {_listing(hints('stage', stage=s), 'or')}" if s != "clearance" else
               "the model of the clearance is off: its width, the preloads at its ends, or friction in it")
    else:
        what, others = f"the {REGIME_NAMES.get(s, s)} regime", "regimes"
        sug = REGIME_CAUSES.get(s, f"the motion in regime {s} is modelled poorly")
    desc = (f"the residual is concentrated in {what}: RMS {b['rms_ratio']:.3g} σ there against "
            f"{b['rms_ratio_others']:.3g} σ in the other {others} (factor {b['factor']:.2g}; {b['n_samples']} "
            f"samples, {b['share'] * 100:.2g} % of the record, t = {b['t_first']:.3g}–{b['t_last']:.3g} s), "
            f"evidence {evidence(b['p_value'])} ({_p_txt(b['p_value'])}). Probable cause: {sug}.")
    return {"kind": kind, "description": desc[0].upper() + desc[1:], "suggestion": sug + ".",
            "evidence": evidence(b["p_value"]), "p_value": b["p_value"], kind: s,
            **{k: b[k] for k in ("rms_ratio", "rms_ratio_others", "factor", "n_samples", "t_first", "t_last")}}


# ----------------------------------------------------------------------------------------------
# analysis and verdict


def analyse(runs: Sequence[ResidualRun], *, suspects: dict | None = None) -> ResidualAnalysis:
    """Level, whiteness, spectral peak and findings of the residuals of one model (module Notes).

    Parameters
    ----------
    runs : sequence of ResidualRun
        One per measured run, on its active window; same sampling period (within 1 %) and unit.
    suspects : dict, optional
        Reference frequencies [Hz]: ``arm_flexural_hz`` (the torsion arm's first flexural mode from
        the case's arm geometry, Krak 2016, Eq. 6), ``natural_frequency_hz`` (the rig's f_n).

    Returns
    -------
    ResidualAnalysis
    """
    runs = tuple(runs)
    if not runs:
        raise InputError("runs", runs, "needs at least one run")
    suspects = dict(suspects or {})
    unknown = set(suspects) - set(SUSPECTS)
    if unknown:
        raise InputError("suspects", sorted(unknown), f"known keys: {', '.join(SUSPECTS)}")
    for k, v in suspects.items():
        if v is not None and not (math.isfinite(v) and v > 0):
            raise InputError(f"suspects.{k}", v, "must be a frequency > 0 Hz or None")
    dt = runs[0].sample_period
    for r in runs[1:]:
        if abs(r.sample_period / dt - 1.0) > 0.01:
            raise InputError("runs.t", r.sample_period, f"all runs need the sampling period {dt:.6g} s (1 %)")
    units = {r.unit for r in runs}
    if len(units) > 1:
        raise InputError("runs.unit", sorted(units), "all runs must have the same unit")
    unit = runs[0].unit
    zs = [r.normalised for r in runs]
    n = sum(len(z) for z in zs)
    rms = math.sqrt(sum(float(np.sum(z ** 2)) for z in zs) / n)
    per_run = tuple(float(np.sqrt(np.mean(z ** 2))) for z in zs)
    # whiteness
    rho, pairs = autocorrelation(zs)
    m = max(1, min(MAX_LAGS, min(len(z) for z in zs) // 10))
    q, p_lb = ljung_box(rho, pairs, m)
    q_r, p_r = robust_ljung_box(zs, rho, m)
    frac, k_last = effective_sample_fraction(rho, n)
    # spectrum and oscillations
    freq, level, shape, dof = residual_spectrum(zs, dt)
    findings: list[dict] = []
    peak = None
    if len(level):
        kept, peak, b = _peaks(level, shape, dof)
        if peak is not None:
            peak = dataclasses.replace(peak, frequency_hz=_interpolate_peak(freq, shape, b))
            for pk in kept:
                f0 = _interpolate_peak(freq, shape, pk["bin"])
                if not any(_in_skirt(f0, pk["shape"], o, freq[1]) for o in findings):
                    findings.append(_oscillation(f0, pk, runs, dt, suspects, unit))
    findings += _drifts(runs, unit)
    for attr in ("stage", "regime"):
        best = _concentration(runs, attr, frac)
        if best is not None:
            findings.append(_label_finding(attr, best))
    return ResidualAnalysis(
        n_samples=n, unit=unit, rms_ratio=rms, rms_ratio_per_run=per_run,
        lags=np.arange(1, m + 1), autocorrelation=rho[1:m + 1].copy(), ljung_box_q=q, ljung_box_dof=m,
        ljung_box_p=p_lb, whiteness_q=q_r, whiteness_p=p_r, effective_sample_fraction=frac, correlation_lags=k_last,
        frequency=freq, spectrum_level=level, spectrum_shape=shape, spectrum_dof=float(dof), spectral_peak=peak,
        findings=findings)


def _explained(a: ResidualAnalysis) -> bool:
    return a.rms_ratio <= RMS_EXPLAINED and a.white and not a.findings


def removed_share(extended: ResidualAnalysis, baseline: ResidualAnalysis) -> float | None:
    """Share of the baseline's excess mean square (rms_ratio² − 1) that the extension removes [-];
    None when the baseline has no excess beyond the noise estimate's uncertainty (rms ≤ 1.3 σ)."""
    if baseline.rms_ratio <= RMS_EXPLAINED:
        return None
    return 1.0 - max(extended.excess_mean_square, 0.0) / baseline.excess_mean_square


def verdict(extended: ResidualAnalysis, baseline: ResidualAnalysis | None = None) -> str:
    """``"explained"``, ``"partially explained"`` or ``"not explained"`` (rule in the module Notes)."""
    if _explained(extended):
        return EXPLAINED
    share = removed_share(extended, baseline) if baseline is not None else None
    if share is not None and share > PARTIAL_SHARE:
        return PARTIALLY_EXPLAINED
    return NOT_EXPLAINED


def _short(f: dict) -> str:
    if f["kind"] == "oscillation":
        z = f" (damping ratio {f['damping_ratio']:.3f})" if f.get("damping_ratio") is not None else ""
        at = ", excited at the impacts" if f["excited_at_impacts"] else ""
        return f"an oscillation at {_q(f['frequency_hz'], 'Hz')}{z}{at}"
    if f["kind"] == "drift":
        if abs(f["offset"]) >= 0.5 * abs(f["change"]):
            return f"an offset of {_q(f['offset'], f['unit'])}"
        return f"a drift of {_q(f['rate'], f['rate_unit'])}"
    if f["kind"] == "stage":
        return f"a residual concentrated in stage {f['stage']} ({f['factor']:.2g} times the others)"
    return f"a residual concentrated in the {f['regime']} regime ({f['factor']:.2g} times the others)"


def verdict_sentence(extended: ResidualAnalysis, baseline: ResidualAnalysis | None = None) -> str:
    """The verdict in words, with the figures it rests on."""
    v = verdict(extended, baseline)
    a = extended
    if v == "explained":
        return (f"explained: the residual is at the noise level (RMS {a.rms_ratio:.2f} σ) and white "
                f"(portmanteau p = {a.whiteness_p:.2g} over {a.ljung_box_dof} lags, no spectral peak, "
                f"no structure left).")
    issues = []
    if a.rms_ratio > RMS_EXPLAINED:
        issues.append(f"the residual RMS is {a.rms_ratio:.2f} σ (above {RMS_EXPLAINED} σ)")
    if a.whiteness_p <= ALPHA:
        issues.append(f"the residual is correlated (portmanteau {_p_txt(a.whiteness_p)}, effective sample "
                      f"fraction {a.effective_sample_fraction:.2g})")
    pk = a.spectral_peak
    if pk is not None and pk.significant:
        issues.append(f"its spectrum is {_q(pk.level)} times the white level at {_q(pk.frequency_hz, 'Hz')}"
                      + ("" if pk.prominent else " (broadband, no distinct peak)"))
    if a.findings:
        issues.append("what is left: " + "; ".join(_short(f) for f in a.findings))
    body = "; ".join(issues) if issues else "the residual is not at the noise level"
    if v == "partially explained":
        share = removed_share(extended, baseline)
        return (f"partially explained: the extended model removes {share * 100:.0f} % of the baseline's "
                f"mean-square error beyond the noise (residual RMS {baseline.rms_ratio:.2f} σ → "
                f"{a.rms_ratio:.2f} σ), but {body}.")
    extra = ""
    if baseline is not None:
        share = removed_share(extended, baseline)
        extra = (f" (residual RMS {baseline.rms_ratio:.2f} σ → {a.rms_ratio:.2f} σ"
                 + (f", {share * 100:.0f} % of the baseline's excess removed" if share is not None else "") + ")")
    return f"not explained{extra}: {body}."


__all__ = ["ResidualRun", "ResidualAnalysis", "SpectralPeak", "DampedSinusoidFit", "analyse", "verdict",
           "verdict_sentence", "removed_share", "autocorrelation", "ljung_box", "effective_sample_fraction",
           "residual_spectrum", "fit_damped_sinusoid", "evidence", "ALPHA", "RMS_EXPLAINED", "PARTIAL_SHARE"]
