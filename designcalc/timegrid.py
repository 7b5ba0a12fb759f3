"""Output time grids shared by every simulation."""

from __future__ import annotations

import numpy as np

from .errors import InputError


def check_time_grid(duration: float, sample_period: float, max_samples: int) -> None:
    """Refuse a ``[simulation]`` time grid that is empty, inverted or too large (field named)."""
    if not duration > 0:
        raise InputError("simulation.duration", duration, "must be > 0 s")
    if not 0 < sample_period <= duration:
        raise InputError("simulation.sample_period", sample_period,
                         f"must be > 0 s and <= duration ({duration} s)")
    if duration / sample_period > max_samples:
        raise InputError("simulation.sample_period", sample_period,
                         f"gives more than {max_samples:,} samples")


def sample_times(duration: float, sample_period: float) -> np.ndarray:
    """Uniform output times 0, τ_s, 2τ_s, ... ≤ duration [s], after checking both values.

    Parameters
    ----------
    duration : float
        Simulated time from t = 0 [s], > 0.
    sample_period : float
        Output sample period τ_s [s], in (0, duration].
    """
    check_time_grid(duration, sample_period, 50_000_000)
    n = int(np.floor(duration / sample_period * (1 + 1e-12))) + 1
    return np.arange(n) * sample_period
