"""Time-frequency analysis and the pre-damper stiffness sweep (Li 2015, Figs. 3 and 5).

* :func:`spectrogram`: short-time Fourier transform of a uniformly sampled response with scipy's
  ``ShortTimeFFT`` (Li 2015, Fig. 3c-d: spectrogram of the clutch relative velocity).
* :func:`scale_stage_stiffness`: a clutch damper whose stage-I (pre-damper) stiffness is
  multiplied by a factor, K_I = ε K_I,ref (Li 2015, Fig. 5 varies the pre-damper stiffness with a
  factor from 0 to 2; the other stages keep their slopes and are shifted in torque).
* :func:`predamper_sweep`: the clutch transient metric Δω_pp and δ_rattle of every mesh as
  functions of that factor (definitions in :mod:`designcalc.chain.metrics`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.signal import ShortTimeFFT
from scipy.signal.windows import hann

from ..damper import ClutchDamper
from ..errors import InputError
from .elements import ClearanceContact, ClutchDamperCoupling
from .metrics import clutch_transient_metric, rattle_metrics


@dataclass(frozen=True)
class Spectrogram:
    """|STFT| of a signal: ``magnitude[f, t]`` [signal unit], ``frequencies`` [Hz], ``times`` [s]."""

    frequencies: np.ndarray
    times: np.ndarray
    magnitude: np.ndarray

    def peak_frequency(self) -> np.ndarray:
        """Frequency of the largest magnitude in each time slice [Hz]."""
        return self.frequencies[np.argmax(self.magnitude, axis=0)]


def spectrogram(t: np.ndarray, signal: np.ndarray, window_duration: float = 0.1,
                overlap: float = 0.9) -> Spectrogram:
    """Short-time Fourier transform magnitude of a uniformly sampled signal.

    Parameters
    ----------
    t : ndarray
        Uniform sample times [s].
    signal : ndarray
        Samples (any unit, e.g. a relative velocity [rad/s]).
    window_duration : float
        Hann window length [s]; the frequency resolution is about 1/window_duration [Hz].
    overlap : float
        Window overlap fraction in [0, 1).

    Returns
    -------
    Spectrogram
        Amplitude-scaled magnitude (a sine of amplitude a gives a peak ≈ a), frequencies [Hz] and
        window-centre times [s] inside the record.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(signal, dtype=float)
    if t.ndim != 1 or t.shape != x.shape or len(t) < 4:
        raise InputError("signal", len(x), "needs matching 1-D time and signal arrays (>= 4 samples)")
    dt = float(np.median(np.diff(t)))
    if not np.allclose(np.diff(t), dt, rtol=1e-6, atol=0):
        raise InputError("t", "non-uniform", "the spectrogram needs uniformly sampled data")
    n = int(round(window_duration / dt))
    if n < 4 or n > len(t):
        raise InputError("window_duration", window_duration, f"must span 4 to {len(t)} samples")
    if not 0 <= overlap < 1:
        raise InputError("overlap", overlap, "must be in [0, 1)")
    hop = max(1, int(round(n * (1 - overlap))))
    win = hann(n, sym=False)
    sft = ShortTimeFFT(win, hop=hop, fs=1.0 / dt, scale_to="magnitude")
    S = sft.stft(x - np.mean(x))
    times = sft.t(len(x)) + t[0]
    lo, hi = sft.lower_border_end[1], sft.upper_border_begin(len(x))[1]
    mag = 2.0 * np.abs(S[:, lo:hi])  # one-sided amplitude
    return Spectrogram(frequencies=sft.f, times=times[lo:hi], magnitude=mag)


def scale_stage_stiffness(damper: ClutchDamper, factor: float, stage: int = 1) -> ClutchDamper:
    """The damper with the stiffness of stage ``stage`` (default I, the pre-damper) multiplied by
    ``factor`` [-] ≥ 0 on both sides; breakpoint angles are kept, T_K(0) is kept, and the outer
    stages keep their slopes (their torques shift by the change at the stage-I ends)."""
    if not (np.isfinite(factor) and factor >= 0):
        raise InputError("factor", factor, "must be >= 0")
    x = damper.elastic_angles
    y = damper.elastic_torques
    # pieces between consecutive breakpoints that belong to the stage
    new = y.astype(float).copy()
    slopes = np.zeros(len(x) - 1)
    for i in range(len(x) - 1):
        if x[i + 1] > x[i]:
            mid = 0.5 * (x[i] + x[i + 1])
            st = damper.stage_at(mid)
            k = (y[i + 1] - y[i]) / (x[i + 1] - x[i])
            slopes[i] = k * factor if st.number == stage else k
    jumps = np.where(np.diff(x) == 0, np.diff(y), 0.0)
    # re-integrate from the breakpoint closest to 0, keeping its torque (value at 0 kept)
    i0 = int(np.argmin(np.abs(x)))
    y0 = float(damper.elastic_torque(0.0)) if x[0] <= 0 <= x[-1] else float(y[i0])
    # anchor: torque at angle 0 via the piece holding 0
    anchor_x = 0.0 if x[0] <= 0 <= x[-1] else float(x[i0])
    out = np.empty_like(new)
    # find piece p with x[p] <= anchor < x[p+1]
    p = int(np.clip(np.searchsorted(x, anchor_x, side="right") - 1, 0, len(x) - 2))
    out[p] = y0 - slopes[p] * (anchor_x - x[p]) if x[p + 1] > x[p] else y[p]
    for i in range(p, len(x) - 1):
        out[i + 1] = out[i] + (slopes[i] * (x[i + 1] - x[i]) if x[i + 1] > x[i] else jumps[i])
    for i in range(p - 1, -1, -1):
        out[i] = out[i + 1] - (slopes[i] * (x[i + 1] - x[i]) if x[i + 1] > x[i] else jumps[i])
    return dataclasses.replace(damper, elastic_torques=out)


@dataclass(frozen=True)
class SweepPoint:
    """One point of :func:`predamper_sweep`."""

    factor: float
    clutch_metric: float
    rattle_percent: dict


def predamper_sweep(model, factors, clutch: str | None = None, duration: float = 1.5,
                    sample_period: float = 2e-4, start: float = 0.0, end: float | None = None,
                    **solver_options) -> list[SweepPoint]:
    """Clutch transient metric Δω_pp [rad/s] and δ_rattle [%] of every mesh versus the pre-damper
    stiffness factor (Li 2015, Fig. 5), each from a full nonlinear simulation.

    Parameters
    ----------
    model : ChainModel
    factors : iterable of float
        Pre-damper stiffness factors ε [-] (Li 2015 uses 0 to 2).
    clutch : str, optional
        Clutch-damper coupling to vary (default: the first).
    duration, sample_period : float
        Simulation length and sampling [s].
    start, end : float
        Metric window [s].
    """
    from .solver import simulate_chain

    names = [c.name for c in model.couplings if isinstance(c, ClutchDamperCoupling)]
    if not names:
        raise InputError("clutch", None, "the chain has no clutch damper")
    clutch = clutch or names[0]
    if clutch not in names:
        raise InputError("clutch", clutch, f"must be one of {names}")
    el = [c for c in model.couplings if c.name == clutch][0]
    meshes = [c.name for c in model.couplings if isinstance(c, ClearanceContact)]
    out = []
    for f in factors:
        varied = model.replace_coupling(clutch, dataclasses.replace(el, damper=scale_stage_stiffness(el.damper, f)))
        r = simulate_chain(varied, duration, sample_period, **solver_options)
        out.append(SweepPoint(factor=float(f), clutch_metric=clutch_transient_metric(r, clutch, start, end),
                              rattle_percent={m: rattle_metrics(r, m, start, end).contact_lost_share_percent
                                              for m in meshes}))
    return out
