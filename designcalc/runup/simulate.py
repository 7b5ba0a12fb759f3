"""Run a start-up case: integrate, then measure the transient envelope.

:func:`run_runup` integrates :class:`designcalc.runup.model.RunupParams` with the fast RK4
integrator (:mod:`designcalc.runup.rk4`, default) or the adaptive event-located reference
(:func:`designcalc.sdof.reference.integrate_events` with the chirp forcing) and returns a frozen :class:`RunupResult` holding the
trajectory, the Hilbert envelope E(t) of θ about its mean, the instantaneous frequency, Emax and
Ωp (:mod:`designcalc.signals.envelope`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import InputError, SimulationError
from ..signals.envelope import EnvelopePeak, envelope_peak, hilbert_envelope
from ..sdof.events import EVENT_NAMES
from ..sdof.reference import SmoothForcing, Trajectory, integrate_events
from .rk4 import integrate_chirp
from .model import RunupParams

METHODS = ("fast", "reference")

#: preload-bounce excursion [-] below which the inertia sticks on the edge (see the event core)
SNAP = 1e-12
#: event budget of one integration
MAX_EVENTS = 5_000_000


@dataclass(frozen=True)
class RunupResult:
    """Result of :func:`run_runup`.

    Attributes
    ----------
    params : RunupParams
    method : str
        'fast' (fixed-grid RK4 with located events) or 'reference' (adaptive DOP853).
    t, theta, theta_dot : ndarray
        Dimensionless time, angle and velocity [-].
    slip, segment : ndarray
        Slip state (−1, 0, +1) and segment (0 = stage II−, 1 = stage I, 2 = stage II+).
    excitation_frequency : ndarray
        Ω(t) = Ω0 ± ᾱ t [-].
    envelope, frequency, mean : ndarray
        Hilbert envelope E(t) of θ − mean, instantaneous frequency of θ, the removed mean [-].
    peak : EnvelopePeak
        Emax, the time of the maximum, Ωp = Ω(t_p), edge warning.
    n_events : int
        Number of located events (stage changes, reversals in friction, sticks, releases).
    events : ndarray (n, 4)
        (t, kind, θ, segment) when recorded (kinds: :data:`designcalc.sdof.events.EVENT_NAMES`).
    """

    params: RunupParams
    method: str
    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    slip: np.ndarray
    segment: np.ndarray
    excitation_frequency: np.ndarray
    envelope: np.ndarray
    frequency: np.ndarray
    mean: np.ndarray
    peak: EnvelopePeak
    n_events: int
    events: np.ndarray

    @property
    def Emax(self) -> float:
        return self.peak.value

    @property
    def Omega_p(self) -> float:
        return self.peak.frequency

    def to_dataframe(self) -> pd.DataFrame:
        """The ``timeseries.csv`` columns t, theta, envelope, frequency."""
        return pd.DataFrame({"t": self.t, "theta": self.theta, "envelope": self.envelope,
                             "frequency": self.frequency})

    def events_dataframe(self) -> pd.DataFrame:
        return pd.DataFrame({"t": self.events[:, 0],
                             "kind": [EVENT_NAMES.get(int(k), "?") for k in self.events[:, 1]],
                             "theta": self.events[:, 2], "segment": self.events[:, 3].astype(int)})


#: at most this many output samples (about 1 GiB with the envelope's work arrays)
MAX_SAMPLES = 2_000_000


def time_grid(params: RunupParams, steps_per_period: int = 64, decimation: int = 1) -> tuple[int, float]:
    """(n_steps, dt) of the uniform grid: ``steps_per_period`` steps per shortest period.

    The shortest period is 2π/max(Ω0, Ω_end, 1) (stage II has ω = 1). A record that would need
    more than :data:`MAX_SAMPLES` output samples (every ``decimation``-th step) is refused naming
    the sweep rate.
    """
    w = max(params.start_frequency, params.end_frequency, 1.0)
    T = params.duration
    n = max(int(math.ceil(T * w * steps_per_period / (2 * math.pi))), 16)
    if n // max(int(decimation), 1) + 1 > MAX_SAMPLES:
        slowest = params.sweep_rate * (n // max(int(decimation), 1) + 1) / MAX_SAMPLES
        raise InputError(f"{params.prefix}.sweep_rate", params.sweep_rate,
                         f"the sweep from {params.start_frequency:g} to {params.end_frequency:g} lasts {T:.3g} time "
                         f"units and needs {n // max(int(decimation), 1) + 1:.3g} samples at {steps_per_period} steps "
                         f"per period, more than {MAX_SAMPLES:.0e} (about 1 GiB): use a sweep rate of at least "
                         f"{slowest:.2g}")
    return n, T / n


def integrate_params(params: RunupParams, method: str = "fast", steps_per_period: int = 64,
                     decimation: int = 1, record_events: bool = True, rtol: float = 1e-10):
    """Integrate a start-up case; returns (Trajectory, n_events)."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}")
    seg = params.segments
    x0, v0 = params.initial_state()
    n, dt = time_grid(params, steps_per_period, decimation)
    q = params.sign * 0.5 * params.sweep_rate
    table = (seg.edges, seg.tk_a, seg.tk_k, seg.h_a, seg.h_k)
    if method == "fast":
        chirp = (float(params.mean_torque), float(params.alternating_torque), float(params.start_frequency),
                 float(q))
        status, out, ev, n_ev = integrate_chirp((1.0, params.damping, SNAP), table, chirp,
                                                (float(x0), float(v0), float(params.duration)),
                                                (int(n), int(decimation)), MAX_EVENTS, bool(record_events))
        if status != 0:
            raise SimulationError(f"run-up: more than {MAX_EVENTS:.0e} events (chattering at a preload edge?)")
        t = np.arange(out.shape[0]) * dt * decimation
        traj = Trajectory(t=t, x=out[:, 0].copy(), v=out[:, 1].copy(), a=np.full(len(t), np.nan),
                          slip=out[:, 2].copy(), segment=out[:, 3].copy(),
                          events=ev[:n_ev].copy() if record_events else np.empty((0, 4)))
        return traj, int(n_ev)
    samples = np.arange(n // decimation + 1) * dt * decimation
    samples[-1] = min(samples[-1], params.duration)
    scale = max(abs(x0), float(np.max(np.abs(seg.edges))), 1e-6)
    traj = integrate_events((1.0, params.damping, 0.0, SNAP), table, SmoothForcing(params.forcing, dt),
                            (x0, v0, params.duration), samples, rtol=rtol, atol=(1e-12 * scale, 1e-11 * scale),
                            reversals="friction", max_events=MAX_EVENTS)
    return traj, len(traj.events)


def run_runup(params: RunupParams, method: str = "fast", steps_per_period: int = 64,
              decimation: int = 1, record_events: bool = True, rtol: float = 1e-10,
              edge_periods: float = 1.0) -> RunupResult:
    """Integrate a start-up case and measure E(t), Emax and Ωp.

    Parameters
    ----------
    params : RunupParams
        The case.
    method : str
        'fast' (default) or 'reference'.
    steps_per_period : int
        Grid steps per shortest period (the RK4 step of 'fast', the sampling of both).
    decimation : int
        Keep every n-th grid point.
    edge_periods : float
        Width of the record-edge regions, in periods (see
        :func:`designcalc.signals.envelope.hilbert_envelope`), where the Hilbert envelope is
        distrusted; Emax is the maximum outside them, with a warning when it sits on their
        border.

    Notes
    -----
    The envelope is taken of θ minus its local mean (midpoint of the spline envelopes through
    the extrema, :func:`designcalc.signals.envelope.hilbert_envelope`), Emax = max E,
    Ωp = Ω(t at Emax) (Li 2015, "Illustrative design studies").  Two alternatives were rejected
    by the linear check against the slow-flow curve: a moving average over one excitation period
    leaks the free vibration at ω_n ≠ Ω after the passage (sinc(πω/Ω)), and a low-pass filter's
    transient is longer than the record at large ᾱ (both biased Emax by 5–13 %).
    """
    traj, n_ev = integrate_params(params, method, steps_per_period, decimation, record_events, rtol)
    omega = params.frequency(traj.t)
    env = hilbert_envelope(traj.t, traj.x, mean="extrema", reference_frequency=omega,
                           edge_periods=edge_periods)
    peak = envelope_peak(env, excitation_frequency=omega)
    return RunupResult(params=params, method=method, t=traj.t, theta=traj.x, theta_dot=traj.v,
                       slip=traj.slip, segment=traj.segment, excitation_frequency=omega,
                       envelope=env.envelope, frequency=env.frequency, mean=env.mean, peak=peak,
                       n_events=n_ev, events=traj.events)
