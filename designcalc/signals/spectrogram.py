"""Short-time Fourier transform of a uniformly sampled response (Li 2015, Fig. 3c-d: the
spectrogram of the clutch relative velocity), with scipy's ``ShortTimeFFT``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import ShortTimeFFT
from scipy.signal.windows import hann

from ..errors import InputError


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
