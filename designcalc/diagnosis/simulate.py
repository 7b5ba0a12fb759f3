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
from ..signals.forcing import fit_forcing
from ..signals.measurement import Measurement, difference_noise
from ..sdof.model import SdofStepModel
from ..sdof import exact as sdof_exact
from . import chainrig
from .chainrig import ChainRig


#: samples of the initial torque plateau below which T(0) counts as unsettled (a nuisance)
MIN_PLATEAU = 16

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
    at_rest: bool = False
    velocity_offset: tuple[float, float] | None = None  # (value, stderr) [rad/s] of a measured ω
    unsettled_torque: float = 0.0  # [N·m] uncertainty of the forcing's T(0) without a plateau, else 0

    def theta_shift(self, model) -> float:
        """What to add to the measured θ to compare it with ``model`` [rad].

        A run released from rest starts at the model's own static equilibrium under the measured
        T(0) (:func:`designcalc.sdof.model.static_equilibrium`: it depends on the friction and
        the stiffness being fitted); the measured θ, integrated from the velocity from an assumed
        start or measured with an unknown zero, is anchored to that state: shifted by
        θ_model(0) − θ_measured(t_start). A run that starts in motion keeps its measured θ."""
        if not self.at_rest:
            return 0.0
        return float(model.initial_state()[0]) - float(self.measurement.theta[self.index[0]])

    @property
    def times(self) -> np.ndarray:
        """Simulation times of the covered samples [s] (starting at 0)."""
        return self.measurement.t[self.index] - self.t_start

    def with_model(self, model: SdofStepModel) -> "PreparedRun":
        return dataclasses.replace(self, model=model)


def prepare_run(nominal: SdofStepModel | ChainRig, measurement: Measurement) -> PreparedRun:
    """Set the nominal model up for one measured run (excitation and initial state).

    The excitation is the measured torque when the record has one, fitted by a continuous
    piecewise-linear function whose knots the data pay for against the torque noise
    (:func:`designcalc.signals.forcing.fit_forcing`: a noisy ramp becomes its corner knots and the
    noise is dropped; a clean record is simplified within 1e-6 of its range), otherwise the
    case's excitation shifted to the record's time origin.

    Initial state: a rig released from rest (the measured θ̇ at ``t_start`` within three noise
    levels of 0) starts in its own static equilibrium under the forcing's T(0) after quasi-static
    loading (``initial_angle = None``: every candidate model recomputes it with its own friction
    and stiffness, Krak 2016, Section 2, objective 4), and the measured θ is anchored to it
    (:meth:`PreparedRun.theta_shift`). A run that starts in motion starts at its measured θ and
    θ̇. A chain rig (:mod:`.chainrig`) starts in static equilibrium under the measured torque.

    Without a measured torque and with pre-trigger samples at rest, the simulation starts at the
    record's first sample, so that the release may come before or after the record's t = 0 (the
    trigger delay is a nuisance of the joint fit, :func:`.mechanisms.trigger_delay_nuisance`).

    The velocity offset of the sensor is estimated later, from the rest after the motion
    (:func:`designcalc.diagnosis.fit.make_problem`).
    """
    t = measurement.t
    first = int(np.searchsorted(t, 0.0, side="left"))
    if first >= len(t) - 2:
        first = 0
    omega = measurement.omega
    noise = difference_noise(omega[-max(len(omega) // 10, 8):])
    if (measurement.torque is None and first > 0 and not isinstance(nominal, ChainRig)
            and abs(float(omega[0])) <= 3.0 * noise):
        first = 0  # no measured torque: start at rest before the trigger, the release time is fitted
    t_start = float(t[first])
    index = np.arange(first, len(t))
    unsettled = 0.0
    if measurement.torque is not None:
        forcing = fit_forcing(t, measurement.torque)
        excitation = TorqueTable(forcing.times - t_start, forcing.torques)
        # the initial torque rests on a plateau before the first corner; a record that starts at
        # the release has none, and T(0) is known only to about the torque noise
        plateau = int(np.count_nonzero(t < forcing.times[1])) if len(forcing.times) > 2 else len(t)
        if plateau < MIN_PLATEAU:
            unsettled = float(forcing.sigma)
    else:
        excitation = TorqueTable(nominal.excitation.times - t_start, nominal.excitation.torques)
    if isinstance(nominal, ChainRig):  # released from rest: static state under the measured T(0)
        return PreparedRun(measurement=measurement, model=nominal.with_excitation(excitation), t_start=t_start,
                           index=index, at_rest=True)
    v0 = float(omega[first])
    if abs(v0) <= 3.0 * noise:
        model = dataclasses.replace(nominal, excitation=excitation, initial_angle=None, initial_velocity=0.0)
        return PreparedRun(measurement=measurement, model=model, t_start=t_start, index=index, at_rest=True,
                           unsettled_torque=unsettled)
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
    theta_shift: float = 0.0  # added to the measured θ to compare it with this simulation [rad]

    def signal(self, name: str) -> np.ndarray:
        return getattr(self, name)


def measured(run: PreparedRun, sim: Simulated, name: str) -> np.ndarray:
    """The measured signal ``name`` on the samples of ``sim``: θ anchored to the simulated model's
    initial state (:meth:`PreparedRun.theta_shift`), a measured ω without the sensor's offset
    (:attr:`PreparedRun.velocity_offset`)."""
    y = run.measurement.signal(name)[run.index[: len(sim.t)]]
    if name == "theta":
        return y + sim.theta_shift
    if name == "omega" and run.velocity_offset is not None:
        return y - run.velocity_offset[0]
    return y


def initial_twist(model) -> float:
    """Damper twist in the model's initial state [rad] (for a chain rig: of its clutch damper)."""
    if isinstance(model, ChainRig):
        return float(model.initial_angle)
    return float(model.initial_state()[0])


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
                         slip=np.full_like(theta, np.nan), damper_torque=torque, theta_shift=run.theta_shift(model))
    out = solve(model, tau, max(t_end, 1e-12))
    theta, omega, alpha, slip = out.T
    torque = damper_torque(model, tau, theta, omega, slip) if with_torque else np.full_like(theta, np.nan)
    return Simulated(t=tau + run.t_start, theta=theta, omega=omega, alpha=alpha, slip=slip,
                     damper_torque=torque, theta_shift=run.theta_shift(model))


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
