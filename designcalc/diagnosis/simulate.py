"""The one place where the diagnosis calls the simulation engine.

Every simulation of the diagnosis (baseline, candidate fits, Jacobians, held-out predictions)
goes through :func:`solve`, which calls the exact event-driven solver
:func:`designcalc.sdof.exact.run` (compiled with numba when available, so the whole diagnosis
runs at the compiled solver's speed).

A measured run becomes a simulation model here: the measured excitation (``torque`` column) is a
:class:`designcalc.elements.excitation.TorqueTable` (simplified to the knots needed within a tolerance, so
that a 2-s record does not become 2,560 forcing segments), and the initial state is the measured
state at the first sample at or after t = 0.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..elements.excitation import TorqueTable
from ..signals.measurement import Measurement, difference_noise
from ..sdof.model import SdofStepModel
from ..sdof import exact as sdof_exact
from . import chainrig
from .chainrig import ChainRig


#: event budget of one simulation: a 2-s rig record has fewer than 200 events; more means the
#: solver is caught in a degenerate event loop (the fit then treats the parameter point as a penalty)
MAX_EVENTS = 2000


def solve(model: SdofStepModel, samples: np.ndarray, t_end: float) -> np.ndarray:
    """Exact solution of ``model`` sampled at ``samples`` [s] (0 ≤ samples ≤ t_end).

    Calls :func:`designcalc.sdof.exact.run` with an event budget of :data:`MAX_EVENTS`;
    a run that exceeds it raises :class:`~designcalc.errors.SimulationError` (the fit treats it as
    a penalty). The foundation solver's degenerate event loops at rest on a stick-band edge
    (spurious zeros at τ ≈ 0, edge states within rounding) are fixed in the solver itself, so no
    perturbed retry is needed here.

    Returns
    -------
    ndarray (n, 4)
        θ [rad], θ̇ [rad/s], θ̈ [rad/s²], slip state (−1, 0, +1).
    """
    out, _ = sdof_exact.run(model, samples, t_end, max_events=MAX_EVENTS)
    return out


def simplify_polyline(t: np.ndarray, y: np.ndarray, tolerance: float) -> np.ndarray:
    """Indices of the knots of a piecewise-linear simplification of (t, y) (Douglas–Peucker).

    Every dropped sample lies within ``tolerance`` (vertical distance, unit of y) of the kept
    polyline. The first and last samples are always kept.
    """
    n = len(t)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        seg_t = t[a + 1:b]
        line = y[a] + (y[b] - y[a]) * (seg_t - t[a]) / (t[b] - t[a])
        dev = np.abs(y[a + 1:b] - line)
        i = int(np.argmax(dev))
        if dev[i] > tolerance:
            m = a + 1 + i
            keep[m] = True
            stack.append((a, m))
            stack.append((m, b))
    return np.nonzero(keep)[0]


@dataclass(frozen=True)
class PreparedRun:
    """A measured run and the nominal model set up to reproduce it.

    Attributes
    ----------
    measurement : Measurement
        The run.
    model : SdofStepModel
        The nominal model with the run's excitation and initial state; its time origin is
        ``t_start`` of the record.
    t_start : float
        Record time of the simulation's t = 0 [s] (the first sample at or after t = 0).
    index : ndarray of int
        Indices of the measurement samples that the simulation covers (t ≥ t_start).
    """

    measurement: Measurement
    model: SdofStepModel
    t_start: float
    index: np.ndarray

    @property
    def times(self) -> np.ndarray:
        """Simulation times of the covered samples [s] (starting at 0)."""
        return self.measurement.t[self.index] - self.t_start

    def with_model(self, model: SdofStepModel) -> "PreparedRun":
        return dataclasses.replace(self, model=model)


def prepare_run(nominal: SdofStepModel | ChainRig, measurement: Measurement) -> PreparedRun:
    """Set the nominal model up for one measured run (excitation and initial state).

    The excitation is the measured torque when the record has one (knots simplified within three
    times its sample-to-sample noise, or 1e-6 of its range for a clean signal, Douglas–Peucker:
    a sampled ramp becomes its corner knots), otherwise the case's excitation shifted to the
    record's time origin. The initial angle is the measured θ at
    ``t_start``; the initial velocity is the measured θ̇ there, or 0 when that is within three
    noise levels of rest (a rig released from rest). A chain rig (:mod:`.chainrig`) starts in
    static equilibrium under the measured torque at t = 0.
    """
    t = measurement.t
    first = int(np.searchsorted(t, 0.0, side="left"))
    if first >= len(t) - 2:
        first = 0
    t_start = float(t[first])
    index = np.arange(first, len(t))
    if measurement.torque is not None:
        T = measurement.torque
        tol = max(3.0 * difference_noise(T[-max(len(T) // 10, 8):]), 1e-6 * float(np.ptp(T)), 1e-9)
        knots = simplify_polyline(t, T, tol)
        excitation = TorqueTable(t[knots] - t_start, T[knots])
    else:
        excitation = TorqueTable(nominal.excitation.times - t_start, nominal.excitation.torques)
    if isinstance(nominal, ChainRig):  # released from rest: static state under the measured T(0)
        return PreparedRun(measurement=measurement, model=nominal.with_excitation(excitation), t_start=t_start,
                           index=index)
    omega = measurement.omega
    noise = difference_noise(omega[-max(len(omega) // 10, 8):])
    v0 = float(omega[first])
    if abs(v0) <= 3.0 * noise:
        v0 = 0.0
    model = dataclasses.replace(nominal, excitation=excitation, initial_angle=float(measurement.theta[first]),
                                initial_velocity=v0)
    return PreparedRun(measurement=measurement, model=model, t_start=t_start, index=index)


@dataclass(frozen=True)
class Simulated:
    """A simulation on a measured time base: record times [s] and θ, θ̇, θ̈, slip, damper torque
    (for a chain rig: of the measured inertia; slip is NaN, the damper torque the clutch's)."""

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    slip: np.ndarray
    damper_torque: np.ndarray

    def signal(self, name: str) -> np.ndarray:
        return getattr(self, name)


def simulate_run(run: PreparedRun, model: SdofStepModel | None = None, until: float | None = None,
                 with_torque: bool = True) -> Simulated:
    """Simulate ``model`` (default: the run's) on the run's samples up to record time ``until``
    (the damper torque, slow to evaluate in stick, only when ``with_torque``; else NaN)."""
    from ..sdof.response import damper_torque

    model = run.model if model is None else model
    tau = run.times
    if until is not None:
        tau = tau[tau <= until - run.t_start + 1e-12]
    t_end = float(tau[-1]) if len(tau) else 0.0
    if isinstance(model, ChainRig):
        theta, omega, alpha, torque = chainrig.simulate(model, tau, max(t_end, 1e-12))
        if not with_torque:
            torque = np.full_like(theta, np.nan)
        return Simulated(t=tau + run.t_start, theta=theta, omega=omega, alpha=alpha,
                         slip=np.full_like(theta, np.nan), damper_torque=torque)
    out = solve(model, tau, max(t_end, 1e-12))
    theta, omega, alpha, slip = out.T
    torque = damper_torque(model, tau, theta, omega, slip) if with_torque else np.full_like(theta, np.nan)
    return Simulated(t=tau + run.t_start, theta=theta, omega=omega, alpha=alpha, slip=slip,
                     damper_torque=torque)


def natural_period(model: SdofStepModel, theta_initial: float) -> float:
    """τ_n of the stage holding the initial angle [s] (Krak 2016, Eq. 14), or the record-free
    fallback 2π√(J/K_max) when that stage has no stiffness."""
    from ..sdof.metrics import normalization

    try:
        tau = normalization(model.damper, model.inertia, theta_initial).natural_period
    except ValueError:
        tau = math.nan
    if math.isfinite(tau) and tau > 0:
        return tau
    # the initial angle lies in a stage without stiffness (a clearance): the stiffest stage
    k = float(np.max(model.damper.segments.tk_k))
    return 2.0 * math.pi * math.sqrt(model.inertia / k)
