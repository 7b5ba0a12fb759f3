"""The noise model of a measured channel: white, or coloured (an autoregressive process).

A channel sampled after an anti-alias filter (a Butterworth at fs/2.56, a 1-kHz low-pass on a
10-kHz channel, a decimation FIR) carries coloured noise: neighbouring samples are correlated, the
second-difference estimate std(Δ²y)/√6 reads low (it assumes white noise), and a χ² of raw
residuals counts correlated samples as independent. This module estimates the noise's
autocorrelation as an autoregressive model from samples where the record holds only noise (the
quiet tail, the pre-trigger rest) and whitens residuals with it:

    x_k = Σ_{j=1}^{p} φ_j x_{k−j} + e_k,   e_k white with standard deviation σ_e,

so that e_k = x_k − Σ φ_j x_{k−j} (the prediction error filter A(z) = 1 − Σ φ_j z^{−j}) is white:
the whitened residual gives the Gaussian likelihood of the coloured noise (conditional on the
first p samples of each window), hence χ², BIC, standard errors and the residual tests.

Noise behind an FIR filter alone (a sigma-delta decimation filter) is a moving average of white
noise: its autocorrelation ρ_k vanishes beyond the filter's length q, and its spectrum has the
filter's stop-band zeros, which no AR model of moderate order whitens (its prediction-error
filter must invert a spectrum that reaches zero). When the acquisition chain gives that
autocorrelation, the noise is whitened exactly instead [4]: with R the n × n banded Toeplitz
correlation matrix of a window (ρ_0 … ρ_q, plus a white floor ε, the quantisation noise
q²/12 over σ² and at least :data:`MA_FLOOR`), R = L Lᵀ (banded Cholesky) and e = L⁻¹ x has
covariance σ² I: the exact Gaussian likelihood of the window, no sample dropped.

* :func:`fit_noise` — white when a portmanteau test cannot reject whiteness, else AR(p) by the
  Yule–Walker equations (Levinson–Durbin) with p chosen by AIC;
* :class:`NoiseModel` — φ, σ_e, the marginal σ and the long-run standard deviation;
* :meth:`NoiseModel.whiten` — the prediction-error filter applied to a residual series.

References
----------
.. [1] G. E. P. Box, G. M. Jenkins, G. C. Reinsel, *Time Series Analysis*, 4th ed., Wiley, 2008,
   §3.2 (Yule–Walker), §7.1 (conditional likelihood of an AR process).
.. [2] G. M. Ljung, G. E. P. Box, "On a measure of lack of fit in time series models",
   Biometrika 65(2), 297–303, 1978.
.. [3] N. Levinson, "The Wiener RMS error criterion in filter design and prediction",
   J. Math. Phys. 25, 261–278, 1947.
.. [4] P. J. Brockwell, R. A. Davis, *Time Series: Theory and Methods*, 2nd ed., Springer, 1991,
   §5.2 and §8.7 (the innovations algorithm: the Cholesky factor of the covariance of a moving
   average, and the exact Gaussian likelihood it gives).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: largest AR order tried [-] (a 4th-order Butterworth at fs/2.56 needs 4–8; a 10× oversampled
#: 1-kHz low-pass about 10)
MAX_ORDER = 16
#: family-wise level of the whiteness test of the noise samples [-]
WHITE_LEVEL = 1e-3
#: lags of the whiteness test [-]
WHITE_LAGS = 20
#: fewest noise samples for an AR fit [-]
MIN_SAMPLES = 64
#: least white floor ε added to the correlation of a moving-average noise model [-]: keeps the
#: Cholesky factor positive definite for a filter with zeros on the unit circle (an even-length
#: linear-phase FIR has one at the Nyquist frequency). Small because the floor must stay below the
#: stop band: with 1e-6 the whitened noise of the 16-tap decimation filter of the tests keeps a dip
#: near Nyquist that the 50-lag whiteness test rejects (p ≈ 1e-6), with 1e-9 it does not
#: (tests/test_noise_ma.py). A real white floor after the filter is estimated (:func:`fit_noise`).
MA_FLOOR = 1e-10
#: the floors ε tried when the floor is estimated from the noise samples [-]
MA_FLOORS = tuple(float(v) for v in np.geomspace(MA_FLOOR, 1.0, 21))


@dataclass(frozen=True)
class NoiseModel:
    """Noise of one channel: ``coefficients`` φ_1 … φ_p (empty for white noise), innovation
    standard deviation σ_e, marginal standard deviation σ_x and ``method`` (a sentence).

    All standard deviations in the channel's unit. ``sigma`` is the scale the residuals are
    divided by: σ_e (the whitened residual is then of unit variance).

    A moving-average model (noise behind an FIR filter, module docstring) has no coefficients but
    its ``autocorrelation`` ρ_1 … ρ_q [-] of the filtered noise and the white ``floor`` ε [-]
    after the filter (covariance σ_e² (R + ε I)); its residuals are whitened exactly (banded
    Cholesky) and σ_x = σ_e √(1 + ε)."""

    coefficients: tuple[float, ...]
    innovation_sd: float
    marginal_sd: float
    method: str
    n_samples: int = 0
    autocorrelation: tuple[float, ...] = ()
    floor: float = 0.0

    @property
    def order(self) -> int:
        """p of AR(p), or q of MA(q) [-]."""
        return len(self.coefficients) or len(self.autocorrelation)

    @property
    def moving_average(self) -> bool:
        return bool(self.autocorrelation)

    @property
    def dropped(self) -> int:
        """Leading samples of a window that :meth:`whiten` drops [-] (p for AR(p), else 0)."""
        return len(self.coefficients)

    @property
    def white(self) -> bool:
        return not self.coefficients and not self.autocorrelation

    @property
    def long_run_sd(self) -> float:
        """The standard deviation that sets the standard error of a mean, se = long_run_sd / √n
        (the spectral density at zero frequency): σ_e / |1 − Σ φ_j| for AR, σ_e √(1 + 2 Σ ρ_k + ε)
        for MA."""
        if self.autocorrelation:
            s = 1.0 + 2.0 * float(np.sum(self.autocorrelation)) + self.floor
            return self.innovation_sd * math.sqrt(max(s, 1e-12))
        s = 1.0 - float(np.sum(self.coefficients))
        return self.innovation_sd / max(abs(s), 1e-6)

    def whiten(self, x: np.ndarray) -> np.ndarray:
        """AR(p): e_k = x_k − Σ φ_j x_{k−j} for k ≥ p (the first p samples are dropped: the
        conditional likelihood [1]). MA(q): e = L⁻¹ x with L L^T the window's correlation matrix
        (module docstring; exact, nothing dropped). ``x`` unchanged for white noise."""
        x = np.asarray(x, dtype=float)
        if self.autocorrelation:
            if len(x) == 0:
                return x.copy()
            from scipy.linalg import solve_banded

            q = len(self.autocorrelation)
            return solve_banded((q, 0), _ma_factor(self.autocorrelation, self.floor, len(x)), x)
        p = self.order
        if p == 0:
            return x
        if len(x) <= p:
            return np.zeros(0)
        e = x[p:].copy()
        for j, phi in enumerate(self.coefficients, start=1):
            e -= phi * x[p - j: len(x) - j]
        return e

    def to_dict(self) -> dict:
        kind = "white" if self.white else (f"MA({self.order})" if self.autocorrelation else f"AR({self.order})")
        return {"model": kind, "order": self.order,
                "coefficients": [float(c) for c in self.coefficients],
                "autocorrelation": [float(c) for c in self.autocorrelation],
                "innovation_level": float(self.innovation_sd), "marginal_level": float(self.marginal_sd),
                "samples": int(self.n_samples), "method": self.method}


@lru_cache(maxsize=32)
def _ma_factor(rho: tuple, floor: float, n: int) -> np.ndarray:
    """Lower banded Cholesky factor (scipy ``cholesky_banded`` layout, shape (q + 1, n)) of the
    n × n Toeplitz matrix with diagonals 1 + ε, ρ_1 … ρ_q [-] (cached: every fit evaluation of a
    window reuses it)."""
    from scipy.linalg import cholesky_banded

    q = len(rho)
    ab = np.zeros((q + 1, n))
    ab[0] = 1.0 + floor
    for k in range(1, q + 1):
        ab[k, : n - k] = rho[k - 1]
    out = cholesky_banded(ab, lower=True)
    out.flags.writeable = False
    return out


def _ma_floor(segments, rho: tuple, least: float) -> tuple[float, float]:
    """The white floor ε ≥ ``least`` [-] and the innovation variance σ² [unit²] of an MA noise
    model, by maximum likelihood on the noise segments: the exact Gaussian log-likelihood of each
    segment with covariance σ² (R + ε I), R the Toeplitz correlation of ``rho``, through its
    Cholesky factor [4], σ² profiled; ε searched on the grid :data:`MA_FLOORS` and refined in
    log ε (bounded Brent) around the best grid point. A channel whose DAQ adds white noise after
    its FIR filter (an ADC's own noise, an undeclared quantisation) gets that floor, a clean one
    the least (a few ε at most, which whitens alike)."""
    from scipy.linalg import solve_banded
    from scipy.optimize import minimize_scalar

    q = len(rho)
    segs = [np.asarray(x, dtype=float) for x in segments if len(x) > q + 1]
    if not segs:
        return least, 0.0

    def profile(eps: float) -> tuple[float, float]:
        ss, logdet, n = 0.0, 0.0, 0
        for x in segs:
            fac = _ma_factor(rho, eps, len(x))
            e = solve_banded((q, 0), fac, x)
            ss += float(np.dot(e, e))
            logdet += 2.0 * float(np.sum(np.log(fac[0])))
            n += len(x)
        var = ss / n
        return -0.5 * n * math.log(max(var, 1e-300)) - 0.5 * logdet, var

    lo = math.log10(least)
    grid = sorted({lo} | {math.log10(e) for e in MA_FLOORS if e > least})
    lls = [profile(10.0 ** g)[0] for g in grid]
    i = int(np.argmax(lls))
    if 0 < i < len(grid) - 1 or (i == len(grid) - 1 and len(grid) > 1):
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        res = minimize_scalar(lambda g: -profile(10.0 ** g)[0], bounds=(a, b), method="bounded",
                              options={"xatol": 0.02})
        g = float(res.x) if -res.fun > lls[i] else grid[i]
    else:
        g = grid[i]
    eps = max(10.0 ** g, least)
    return eps, profile(eps)[1]


def _autocovariance(segments, max_lag: int) -> tuple[np.ndarray, int]:
    """Pooled biased autocovariance γ_0 … γ_max_lag of mean-removed segments, and the sample count."""
    gam = np.zeros(max_lag + 1)
    n = 0
    for x in segments:
        x = np.asarray(x, dtype=float)
        m = len(x)
        for k in range(min(max_lag, m - 1) + 1):
            gam[k] += float(np.dot(x[: m - k], x[k:]))
        n += m
    return gam / max(n, 1), n


def levinson(gamma: np.ndarray, order: int) -> tuple[list[np.ndarray], np.ndarray]:
    """Levinson–Durbin recursion [3]: the Yule–Walker AR coefficients of every order 0 … ``order``
    from the autocovariance γ and the innovation variances of each order."""
    phis = [np.zeros(0)]
    var = np.empty(order + 1)
    var[0] = gamma[0]
    phi = np.zeros(0)
    for p in range(1, order + 1):
        if var[p - 1] <= 0:
            var[p:] = var[p - 1]
            phis += [phi] * (order + 1 - p)
            break
        k = (gamma[p] - float(np.dot(phi, gamma[p - 1:0:-1]))) / var[p - 1]
        phi = np.concatenate([phi - k * phi[::-1], [k]])
        var[p] = var[p - 1] * (1.0 - k * k)
        phis.append(phi)
    return phis, var


def _whiteness_p(segments, lags: int) -> float:
    """Ljung–Box p-value [2] of the pooled segments over ``lags`` lags."""
    from scipy.stats import chi2

    gam, n = _autocovariance(segments, lags)
    if gam[0] <= 0 or n <= lags + 2:
        return 1.0
    rho = gam[1:] / gam[0]
    q = n * (n + 2) * float(np.sum(rho ** 2 / (n - np.arange(1, lags + 1))))
    return float(chi2.sf(q, lags))


def _detrend(x: np.ndarray) -> np.ndarray:
    """A noise segment without its mean and linear trend (a slowly settling rig or a drifting
    offset is not noise)."""
    x = np.asarray(x, dtype=float)
    if len(x) < 3:
        return x - float(np.mean(x))
    k = np.arange(len(x), dtype=float)
    c = np.polyfit(k, x, 1)
    return x - np.polyval(c, k)


def fit_noise(segments, *, white_sd: float | None = None, max_order: int = MAX_ORDER,
              coloured: bool = False, autocorrelation: np.ndarray | None = None,
              floor_sd: float = 0.0) -> NoiseModel:
    """The noise model of a channel from segments that hold only noise [unit of the channel].

    Parameters
    ----------
    segments : sequence of ndarray
        Noise-only stretches of the channel (the quiet tail, the pre-trigger rest), each
        detrended (mean and linear trend removed) before use.
    white_sd : float, optional
        The white-noise level to report when the segments are white (e.g. the second-difference
        estimate that tolerates slow motion); default the segments' standard deviation.
    max_order : int
        Largest AR order tried.
    coloured : bool
        The channel is known to be filtered (its acquisition chain says so): the AR order is chosen
        by BIC (order 0 allowed) without the whiteness test first, which has little power on a few
        hundred samples of noise behind a filter at fs/2.56 (lag-one correlation about 0.15).
    autocorrelation : ndarray, optional
        The noise's autocorrelation ρ_0 = 1, ρ_1, … known from the acquisition chain
        (:func:`designcalc.signals.acquisition.noise_autocorrelation`): the AR model is then fitted
        to it exactly (no estimation error), the order the smallest whose innovation variance is
        within 0.2 % of the largest order's, and only the level is taken from the segments. When
        it is exactly zero beyond a lag q (an FIR filter: a finite sum; a Butterworth's decays but
        never vanishes), the model is MA(q), whitened exactly.
    floor_sd : float
        Standard deviation of white noise added after the filter (quantisation, q/√12) [unit of
        the channel]: the least floor of the MA model, ε ≥ floor_sd²/σ_e² (and ≥ :data:`MA_FLOOR`).

    Returns
    -------
    NoiseModel
        White (no coefficients) when the Ljung–Box test over :data:`WHITE_LAGS` lags does not
        reject whiteness at :data:`WHITE_LEVEL`, or when fewer than :data:`MIN_SAMPLES` samples
        are given; else AR(p), p ≤ ``max_order`` minimising AIC = n ln σ_p² + 2p (AIC, not BIC: an
        order too low leaves correlation in the whitened residual, one too high costs little).

    Notes
    -----
    Valid for stationary noise whose autocorrelation decays within a few dozen samples (the
    noise of a channel behind a low-pass filter whose cutoff is at least a tenth of the sample
    rate). A slowly moving signal left in a segment looks like low-frequency noise: the segments
    must come from where the model is at rest. Box, Jenkins & Reinsel 2008, §3.2 and §7.1.
    """
    segs = [_detrend(s) for s in segments if len(s) >= 8]
    n = int(sum(len(s) for s in segs))
    sd = float(np.sqrt(np.mean(np.concatenate(segs) ** 2))) if segs else 0.0
    level = float(white_sd) if white_sd is not None and white_sd > 0 else sd
    if n < MIN_SAMPLES or sd <= 0:
        return NoiseModel((), level, level, "white (too few noise samples to test the colour)", n)
    if autocorrelation is not None:
        rho = np.asarray(autocorrelation, dtype=float)
        support = np.nonzero(rho != 0.0)[0]
        q = int(support[-1]) if len(support) else 0
        if 0 < q < len(rho) - 1:  # exactly zero beyond q: noise behind an FIR filter (a finite sum)
            r = tuple(float(c) for c in rho[1: q + 1] / rho[0])
            fl2 = float(floor_sd) ** 2  # [unit²], relative to the filtered noise σ_e² = σ_x² − floor²
            least = fl2 / (sd * sd - fl2) if sd * sd > 2.0 * fl2 else 1.0
            eps, var = _ma_floor(segs, r, max(least, MA_FLOOR))
            return NoiseModel((), math.sqrt(var), math.sqrt(var * (1.0 + eps)), f"MA({q}) from the acquisition chain's noise autocorrelation (white sensor "
                              f"noise through its FIR filter; white floor {eps:.2g} of it), level from {n} noise "
                              "samples; residuals whitened exactly by the Cholesky factor of their correlation", n,
                              autocorrelation=r, floor=eps)
        order = int(min(max(max_order, 24), len(rho) - 1))
        phis, var = levinson(rho, order)
        p = int(np.argmax(var <= var[-1] * 1.002))
        if p == 0:
            return NoiseModel((), sd, sd, f"white (the acquisition chain leaves the noise white; {n} noise samples)", n)
        return NoiseModel(tuple(float(c) for c in phis[p]), sd * math.sqrt(float(var[p])), sd,
                          f"AR({p}) from the acquisition chain's noise autocorrelation (white sensor noise through "
                          f"its filter), level from {n} noise samples; residuals whitened by its prediction-error filter", n)
    p_white = _whiteness_p(segs, WHITE_LAGS)
    if p_white > WHITE_LEVEL and not coloured:
        return NoiseModel((), level, level, f"white (Ljung-Box p = {p_white:.2g} on {n} noise samples)", n)
    order = int(min(max_order, max(1, n // 20)))
    gam, _ = _autocovariance(segs, order)
    phis, var = levinson(gam, order)
    aic = [n * math.log(max(v, 1e-300)) + 2.0 * p for p, v in enumerate(var)]
    p = int(np.argmin(aic)) if coloured else int(np.argmin(aic[1:])) + 1
    why = "the channel is filtered" if coloured else f"white rejected, Ljung-Box p = {p_white:.1e}"
    if p == 0:
        return NoiseModel((), sd, sd, f"white (AR order 0 by AIC on {n} noise samples; {why})", n)
    phi = tuple(float(c) for c in phis[p])
    sd_e = math.sqrt(max(float(var[p]), 1e-300))
    f50 = median_frequency(phi)
    if not coloured and f50 < SLOW_MOTION:
        # the "noise" is a slow swing of a rig not yet at rest (a filter's noise is flat up to its
        # cutoff, a tenth of the sample rate or more): keep the white estimate that tolerates it
        return NoiseModel((), level, level, f"white (the noise samples hold a slow motion, half their power below "
                                            f"{f50:.3f} of the sample rate; second-difference level)", n)
    return NoiseModel(phi, sd_e, sd, f"AR({p}) by Yule-Walker on {n} noise samples ({why}); residuals "
                                     "whitened by its prediction-error filter", n)


#: an AR noise model with half its power below this fraction of the sample rate [-] is a slow
#: motion, not a filtered sensor's noise (flat up to a cutoff of at least fs/20)
SLOW_MOTION = 0.02


def median_frequency(coefficients) -> float:
    """The frequency below which half the power of the AR process lies, as a fraction of the
    sample rate [-] (0 … 0.5): S(f) ∝ 1/|1 − Σ φ_j e^(−2πi f j)|² integrated on a 1,024-point grid."""
    f = np.linspace(0.0, 0.5, 1025)
    j = np.arange(1, len(coefficients) + 1)
    a = 1.0 - np.exp(-2j * np.pi * np.outer(f, j)) @ np.asarray(coefficients, dtype=float)
    psd = 1.0 / np.maximum(np.abs(a) ** 2, 1e-300)
    c = np.cumsum(psd)
    return float(f[int(np.searchsorted(c, 0.5 * c[-1]))])


__all__ = ["NoiseModel", "fit_noise", "levinson"]
