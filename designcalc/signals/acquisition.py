"""The acquisition chain of a measured record: what a data-acquisition system did to each channel.

A rig record is not the rig's motion: each channel went through a sensor (white noise, a
quantisation step, a calibration gain), an anti-alias filter and a sampler, possibly with a delay.
The diagnosis compares the model with the record *through the same chain* (the simulated signal is
filtered, delayed and scaled as the channel was) instead of comparing the raw model with a filtered
record.

* :class:`ChannelChain` — one channel's chain: filter (``none``, ``butterworth`` order/cutoff, or
  ``fir`` taps), delay, sensor noise, quantisation step, gain and its uncertainty;
* :class:`Acquisition` — the chains of a record's channels and the vibrometer geometry, with where
  they were given (a case's ``[measurement]`` table, a sidecar ``RUN.meta.toml``, file metadata);
* :func:`apply_chain` — a channel's chain applied to a signal known at (fine) times.

Plain data and arrays; no file access (the files layer parses the TOML tables into these:
:mod:`designcalc.files.acquisition`). All quantities SI.

References
----------
.. [1] S. Butterworth, "On the theory of filter amplifiers", Wireless Engineer 7, 536–541, 1930.
.. [2] A. V. Oppenheim, R. W. Schafer, *Discrete-Time Signal Processing*, 3rd ed., Pearson, 2010,
   §7.1 (the bilinear transform); G. F. Franklin, J. D. Powell, M. Workman, *Digital Control of
   Dynamic Systems*, 3rd ed., 1998, §6.3 (the first-order-hold equivalent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..errors import InputError

#: filter kinds of a channel
FILTERS = ("none", "butterworth", "fir")
#: channels that may carry a chain
CHANNELS = ("theta", "omega", "alpha", "torque", "u_dot")
MAX_ORDER = 8
MAX_TAPS = 512
MAX_DELAY = 0.1  # [s]
#: the simulation is evaluated this many times per sample period of the channel before an
#: analog (butterworth) filter is applied to it (exactly, to the linear interpolant of the fine
#: samples)
OVERSAMPLE = 4


@dataclass(frozen=True)
class ChannelChain:
    """The acquisition chain of one channel (all SI).

    Parameters
    ----------
    filter : str
        ``"none"``, ``"butterworth"`` (an analog low-pass before the sampler: the anti-alias
        filter) or ``"fir"`` (a causal digital filter at the channel's sample rate: a decimation
        filter).
    order : int
        Butterworth order [-], 1 … 8.
    cutoff : float
        Butterworth −3 dB frequency [Hz], > 0 and below the channel's Nyquist frequency (checked
        by :meth:`check_rate`).
    taps : tuple of float
        FIR coefficients [-] (1 … 512, finite, non-zero sum), y[k] = Σ_j b_j x[k − j].
    delay : float
        Pure delay of the channel [s], 0 ≤ delay < 0.1: the sample stamped t holds the signal at
        t − delay.
    noise : float or None
        The sensor's white-noise standard deviation before the filter [unit of the channel, SI],
        or None (estimated from the record).
    resolution : float or None
        Quantisation step of the channel [unit of the channel, SI] (an angle encoder), or None.
    gain : float
        Calibration: reading = gain × true value [-], > 0 (default 1).
    gain_uncertainty : float
        Relative standard uncertainty of the gain [-], ≥ 0 (0: known; for the torque channel a
        positive value makes the diagnosis fit the nuisance ``torque_gain`` with this prior).
    """

    filter: str = "none"
    order: int = 0
    cutoff: float = math.nan
    taps: tuple[float, ...] = ()
    delay: float = 0.0
    noise: float | None = None
    resolution: float | None = None
    gain: float = 1.0
    gain_uncertainty: float = 0.0
    where: str = "measurement"  # the field prefix named in errors, e.g. "measurement.omega"

    def __post_init__(self):
        w = self.where
        if self.filter not in FILTERS:
            raise InputError(f"{w}.filter", self.filter, f"must be one of {', '.join(FILTERS)}")
        if self.filter == "butterworth":
            if isinstance(self.order, bool) or not isinstance(self.order, (int, np.integer)) \
                    or not 1 <= int(self.order) <= MAX_ORDER:
                raise InputError(f"{w}.order", self.order, f"a butterworth filter needs an integer order 1..{MAX_ORDER}")
            if not (math.isfinite(self.cutoff) and self.cutoff > 0):
                raise InputError(f"{w}.cutoff", self.cutoff, "a butterworth filter needs a cutoff frequency > 0 Hz")
        if self.filter == "fir":
            taps = np.asarray(self.taps, dtype=float)
            if taps.ndim != 1 or not 1 <= len(taps) <= MAX_TAPS or not np.all(np.isfinite(taps)):
                raise InputError(f"{w}.taps", list(self.taps)[:5], f"a fir filter needs 1..{MAX_TAPS} finite coefficients")
            if abs(float(np.sum(taps))) < 1e-12:
                raise InputError(f"{w}.taps", list(self.taps)[:5], "the coefficients must not sum to 0 (a low-pass "
                                                                   "decimation filter passes DC)")
            object.__setattr__(self, "taps", tuple(float(x) for x in taps))
        if not (math.isfinite(self.delay) and 0.0 <= self.delay < MAX_DELAY):
            raise InputError(f"{w}.delay", self.delay, f"a delay 0 <= delay < {MAX_DELAY:g} s")
        for name in ("noise", "resolution"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise InputError(f"{w}.{name}", v, "a value > 0 in the channel's unit, or absent")
        if not (math.isfinite(self.gain) and self.gain > 0):
            raise InputError(f"{w}.gain", self.gain, "a calibration factor > 0 (reading = gain x true value)")
        if not (math.isfinite(self.gain_uncertainty) and 0.0 <= self.gain_uncertainty <= 0.5):
            raise InputError(f"{w}.gain_uncertainty", self.gain_uncertainty,
                             "a relative standard uncertainty 0..0.5 (e.g. 0.01 for 1 %)")

    @property
    def filtered(self) -> bool:
        """True when the channel went through a filter or a delay (its noise is not white, or
        the model must be shifted)."""
        return self.filter != "none" or self.delay > 0.0

    def check_rate(self, sample_period: float, source: str | None = None) -> None:
        """Refuse a butterworth cutoff at or above the Nyquist frequency of a channel sampled every
        ``sample_period`` [s] (an anti-alias filter below Nyquist is the point of it)."""
        if self.filter == "butterworth":
            nyquist = 0.5 / sample_period
            if not self.cutoff < nyquist:
                raise InputError(f"{self.where}.cutoff", self.cutoff,
                                 f"must be below the channel's Nyquist frequency {nyquist:.6g} Hz "
                                 f"(sampled every {sample_period:.6g} s)", source)

    def group_delay(self, sample_period: float) -> float:
        """Low-frequency group delay of the chain [s]: the delay plus the filter's (a Butterworth
        filter's Σ 1/(ω_c sin θ_k) over its poles, an FIR's Σ j b_j / Σ b_j sample periods)."""
        d = self.delay
        if self.filter == "butterworth":
            n = int(self.order)
            wc = 2.0 * math.pi * self.cutoff
            # poles s_k = ω_c exp(iπ(2k + n − 1)/(2n)); group delay at DC = Σ −1/Re(s_k) · ... :
            # τ(0) = Σ_k (−Re s_k)/|s_k|² = Σ_k sin((2k − 1)π/(2n)) / ω_c
            d += sum(math.sin((2 * k - 1) * math.pi / (2 * n)) for k in range(1, n + 1)) / wc
        elif self.filter == "fir":
            b = np.asarray(self.taps)
            d += float(np.sum(np.arange(len(b)) * b) / np.sum(b)) * sample_period
        return d


@dataclass(frozen=True)
class VibrometerSetup:
    """Vibrometer geometry of one record as given (Krak 2016, Fig. 4 and Eqs. 11–12): laser radius
    L_uo [m] > 0, arm angles φ_o and φ_f [rad], and optionally the final damper angle θ_f [rad]
    (None: the static angle under T_f, resolved with the case's model)."""

    laser_radius: float
    initial_arm_angle: float
    final_arm_angle: float
    final_angle: float | None = None
    where: str = "measurement.vibrometer"

    def __post_init__(self):
        if not (math.isfinite(self.laser_radius) and self.laser_radius > 0):
            raise InputError(f"{self.where}.laser_radius", self.laser_radius, "must be a length > 0 m")
        for name in ("initial_arm_angle", "final_arm_angle"):
            v = getattr(self, name)
            if not (math.isfinite(v) and abs(v) < 0.5 * math.pi):
                raise InputError(f"{self.where}.{name}", v, "must be a finite angle within +-90 deg")
        if self.final_angle is not None and not math.isfinite(self.final_angle):
            raise InputError(f"{self.where}.final_angle", self.final_angle, "must be a finite angle")


@dataclass(frozen=True)
class Acquisition:
    """The acquisition chains of a record's channels and its vibrometer geometry.

    Parameters
    ----------
    channels : dict
        Channel name (:data:`CHANNELS`) -> :class:`ChannelChain`; an absent channel has the
        default chain (no filter, no delay, noise estimated, gain 1).
    vibrometer : VibrometerSetup or None
        The geometry of a raw ``u_dot`` channel.
    sources : tuple of str
        Where the keys came from, e.g. ``("case [measurement]", "RUN.meta.toml")``.
    """

    channels: dict = field(default_factory=dict)
    vibrometer: VibrometerSetup | None = None
    sources: tuple[str, ...] = ()

    def channel(self, name: str) -> ChannelChain:
        """The chain of channel ``name`` (the default chain when none was given)."""
        return self.channels.get(name) or ChannelChain(where=f"measurement.{name}")

    def merged(self, other: "Acquisition") -> "Acquisition":
        """``self`` with ``other``'s channels and geometry taking precedence (a sidecar over the
        case's table)."""
        chans = dict(self.channels)
        chans.update(other.channels)
        return Acquisition(channels=chans, vibrometer=other.vibrometer or self.vibrometer,
                           sources=self.sources + other.sources)

    @property
    def empty(self) -> bool:
        """True when no channel chain and no vibrometer geometry is given."""
        return not self.channels and self.vibrometer is None


@lru_cache(maxsize=64)
def _butter_sos(order: int, cutoff: float, fs: float) -> np.ndarray:
    """Second-order sections of an analog Butterworth low-pass of ``order`` and −3 dB frequency
    ``cutoff`` [Hz] [1], discretised exactly for a piecewise-linear input at the sample rate ``fs``
    [Hz] (the first-order hold, ``scipy.signal.cont2discrete(..., method="foh")``: what the analog
    filter does to the linear interpolant of the samples, within 1e-3 of a ramp's height of
    ``scipy.signal.lsim``, tests/test_diagnosis_daq.py)."""
    from scipy.signal import butter, cont2discrete, ss2zpk, zpk2sos, zpk2ss

    z, p, k = butter(int(order), 2.0 * math.pi * float(cutoff), btype="low", analog=True, output="zpk")
    a, b, c, d = zpk2ss(z, p, k)
    ad, bd, cd, dd, _ = cont2discrete((a, b, c, d), 1.0 / float(fs), method="foh")
    zd, pd, kd = ss2zpk(ad, bd, cd, dd)
    return zpk2sos(zd, pd, kd)


def apply_chain(chain: ChannelChain, t: np.ndarray, y: np.ndarray, sample_period: float,
                *, initial: float | None = None) -> np.ndarray:
    """The channel's reading of a signal ``y`` known at times ``t`` [s] (uniform, the start at
    rest at ``initial``, default y[0]): gain × (filter ∘ delay)(y) [unit of y].

    A butterworth filter is the analog anti-alias filter: ``t`` should be at least
    :data:`OVERSAMPLE` points per channel sample period (the caller decimates after); its digital
    equivalent at the rate of ``t`` (bilinear, prewarped) starts in its steady state under
    ``initial``. An FIR filter runs at the channel's rate: ``t`` must be the channel's samples
    (sample period ``sample_period``); the samples before the first are taken as ``initial``. A
    delay shifts the signal by linear interpolation (constant ``initial`` before t[0]). Quantisation
    is not applied (it is part of the noise model, a step q adds q²/12 of variance)."""
    from scipy.signal import sosfilt, sosfilt_zi

    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    y0 = float(y[0]) if initial is None else float(initial)
    if chain.delay > 0.0:
        y = np.interp(t - chain.delay, t, y, left=y0)
    if chain.filter == "butterworth":
        dt = float(t[1] - t[0]) if len(t) > 1 else sample_period
        sos = _butter_sos(chain.order, chain.cutoff, 1.0 / dt)
        y, _ = sosfilt(sos, y, zi=sosfilt_zi(sos) * y0)
    elif chain.filter == "fir":
        b = np.asarray(chain.taps, dtype=float)
        padded = np.concatenate([np.full(len(b) - 1, y0), y])
        y = np.convolve(padded, b, mode="valid")  # y[k] = Σ_j b_j x[k − j], x before t[0] = initial
    return chain.gain * y if chain.gain != 1.0 else y


def noise_autocorrelation(chain: ChannelChain, sample_period: float, lags: int = 64) -> np.ndarray | None:
    """Autocorrelation ρ_0 … ρ_lags [-] of white sensor noise read through ``chain`` at the
    channel's sample period [s], or None for a chain without a filter (white noise).

    The sensor noise is white before the filter; the butterworth filter acts on it at
    :data:`OVERSAMPLE` times the channel's rate (the analog filter's digital equivalent, as the
    simulation is filtered), the sampler keeps every OVERSAMPLE-th value and an FIR filter acts at
    the channel's rate:

        R_s[k] = Σ_j h[j] h[j + K k]   (h the impulse response at the fine rate, K = OVERSAMPLE),
        R[k] = Σ_{i,l} b_i b_l R_s[k + i − l]   (the FIR's taps b),

    normalised by R[0]. Valid when the noise is white well beyond the cutoff (a sensor's
    broadband noise ahead of the anti-alias filter)."""
    if chain.filter == "none":
        return None
    k = OVERSAMPLE if chain.filter == "butterworth" else 1
    if chain.filter == "butterworth":
        from scipy.signal import sosfilt

        sos = _butter_sos(chain.order, chain.cutoff, k / sample_period)
        n = 64 * k * 64
        imp = np.zeros(n)
        imp[0] = 1.0
        h = sosfilt(sos, imp)
        rs = np.array([float(np.dot(h[: n - k * j], h[k * j:])) for j in range(lags + 1)])
    else:
        rs = np.zeros(lags + 1)
        rs[0] = 1.0
    if chain.filter == "fir":
        b = np.asarray(chain.taps, dtype=float)
        full = np.convolve(b, b[::-1])  # Σ_i b_i b_{i+m}, m = −(L−1) … L−1
        L = len(b)
        r_two = np.concatenate([rs[:0:-1], rs])  # R_s[−lags … lags]
        out = np.zeros(lags + 1)
        for lag in range(lags + 1):
            acc = 0.0
            for m_i, c in enumerate(full):
                m = m_i - (L - 1)
                j = lag + m
                if abs(j) <= lags:
                    acc += c * r_two[j + lags]
            out[lag] = acc
        rs = out
    return rs / rs[0]


__all__ = ["noise_autocorrelation", "Acquisition", "ChannelChain", "VibrometerSetup", "apply_chain", "FILTERS", "CHANNELS", "OVERSAMPLE"]
