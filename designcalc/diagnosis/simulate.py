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
from ..signals.acquisition import OVERSAMPLE, ChannelChain, apply_chain
from ..signals.forcing import fit_forcing, level_plateaus
from ..signals.measurement import Measurement, difference_noise
from ..signals.noise import fit_noise
from ..sdof.model import SdofStepModel
from ..sdof import exact as sdof_exact
from .chainrig import ChainRig
from .sdofrig import as_rig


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
    #: (knots on the initial plateau, standard error [N·m]) and the same of the final plateau, or None
    torque_plateaus: tuple = (None, None)
    torque_gain_uncertainty: float = 0.0  # [-] relative standard uncertainty of the torque gain (0: known)
    start_angle_bound: float = 0.0  # [rad] > 0: a run in motion whose start angle is a nuisance
    forcing_note: str = ""  # how the forcing was made (for the document)

    def theta_shift(self, model) -> float:
        """What to add to the measured θ to compare it with ``model`` [rad].

        A run released from rest starts at the model's own static equilibrium under the measured
        T(0) (:func:`designcalc.sdof.model.static_equilibrium`: it depends on the friction and
        the stiffness being fitted); the measured θ, integrated from the velocity from an assumed
        start or measured with an unknown zero, is anchored to that state: shifted by
        θ_model(0) − θ_measured(t_start). A run that starts in motion keeps its measured θ."""
        if not self.at_rest:
            if self.start_angle_bound > 0 and getattr(model, "initial_angle", None) is not None:
                return float(model.initial_angle) - float(self.measurement.theta[self.index[0]])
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
    tail = omega[-max(len(omega) // 10, 8):]
    # the noise level of the at-rest test: the white estimate, or the tail's spread (a filtered
    # velocity's second differences read low)
    noise = max(difference_noise(tail), float(np.std(tail - np.mean(tail))))
    rig = as_rig(nominal)
    if (measurement.torque is None and first > 0 and not rig.starts_at_static_rest
            and abs(float(omega[0])) <= 3.0 * noise):
        first = 0  # no measured torque: start at rest before the trigger, the release time is fitted
    t_start = float(t[first])
    index = np.arange(first, len(t))
    unsettled = 0.0
    plateaus = (None, None)
    note = ""
    gain_u = 0.0
    if measurement.torque is not None:
        excitation, unsettled, plateaus, note = _forcing(measurement, t_start)
        chain = _channel(measurement, "torque")
        gain_u = chain.gain_uncertainty if chain is not None else 0.0
    else:
        excitation = TorqueTable(nominal.excitation.times - t_start, nominal.excitation.torques)
    common = dict(torque_plateaus=plateaus, torque_gain_uncertainty=gain_u, forcing_note=note)
    if rig.starts_at_static_rest:  # released from rest: static state under the measured T(0)
        return PreparedRun(measurement=measurement, model=rig.with_excitation(excitation), t_start=t_start,
                           index=index, at_rest=True, **common)
    v0 = float(omega[first])
    if abs(v0) <= 3.0 * noise:
        model = dataclasses.replace(nominal, excitation=excitation, initial_angle=None, initial_velocity=0.0)
        return PreparedRun(measurement=measurement, model=model, t_start=t_start, index=index, at_rest=True,
                           unsettled_torque=unsettled, **common)
    model = dataclasses.replace(nominal, excitation=excitation, initial_angle=float(measurement.theta[first]),
                                initial_velocity=v0)
    # in motion at the first sample: an angle integrated from the velocity has an unknown constant
    bound = 0.0
    if "theta" not in measurement.measured:
        bound = 0.25 * float(np.ptp(measurement.theta[index])) + 1e-4
    return PreparedRun(measurement=measurement, model=model, t_start=t_start, index=index,
                       start_angle_bound=bound, **common)


def _channel(measurement: Measurement, name: str) -> ChannelChain | None:
    """The acquisition chain of channel ``name`` as given, or None (no metadata)."""
    acq = measurement.acquisition
    if acq is None or name not in acq.channels:
        return None
    return acq.channels[name]


def _forcing(measurement: Measurement, t_start: float):
    """The forcing of a run from its measured torque, on the torque's own time base.

    The reading is divided by the transducer's known gain, fitted with free knots
    (:func:`designcalc.signals.forcing.fit_forcing`), its initial and final plateaus held flat
    (:func:`~designcalc.signals.forcing.level_plateaus`: T(0) is the pre-trigger mean), and the
    noise of the load cell modelled from the plateaus' residual
    (:func:`designcalc.signals.noise.fit_noise`): a coloured (filtered) torque is refitted with its
    long-run noise level, so that correlated noise does not buy knots, and the plateau levels'
    standard errors are σ_LR/√n. A filtered or delayed torque channel has its knots moved earlier
    by the chain's low-frequency group delay
    (:meth:`~designcalc.signals.acquisition.ChannelChain.group_delay`: exact for a ramp away from
    its corners; the rounding of the corners by the filter is not undone).

    Returns (TorqueTable, unsettled T(0) uncertainty [N·m], plateaus, note)."""
    tt = np.asarray(measurement.torque_t, dtype=float)
    y = np.asarray(measurement.torque, dtype=float)
    chain = _channel(measurement, "torque")
    if chain is not None and chain.gain != 1.0:
        y = y / chain.gain
    forcing = fit_forcing(tt, y)
    forcing, plat = level_plateaus(forcing, tt, y, min_samples=MIN_PLATEAU)
    noise = None
    if forcing.method != "douglas-peucker" and (plat.initial_samples or plat.final_samples):
        resid = y - forcing.evaluate(tt)
        segs = [resid[:plat.initial_samples], resid[len(resid) - plat.final_samples:]]
        noise = fit_noise([g for g in segs if len(g) >= 8], white_sd=forcing.sigma)
        if not noise.white:  # correlated noise: judge the knots against its long-run level
            forcing = fit_forcing(tt, y, sigma=noise.long_run_sd)
            forcing, plat = level_plateaus(forcing, tt, y, min_samples=MIN_PLATEAU)
    times = forcing.times
    note = f"{forcing.method}, {forcing.n_knots} knots"
    if chain is not None and chain.filtered:
        lag = chain.group_delay(float(np.median(np.diff(tt))))
        times = times - lag
        note += f", moved {lag * 1e3:.3g} ms earlier (the torque channel's group delay)"
    excitation = TorqueTable(times - t_start, forcing.torques)
    unsettled = 0.0
    plateau = int(np.count_nonzero(tt < forcing.times[1])) if len(forcing.times) > 2 else len(tt)
    if plateau < MIN_PLATEAU:
        unsettled = float(forcing.sigma)
    plateaus = (None, None)
    if noise is not None:
        lr = noise.long_run_sd
        m = forcing.n_knots
        initial = (2, lr / math.sqrt(plat.initial_samples)) if plat.initial_samples and m > 2 else None
        final = ((m if m == 2 else 2), lr / math.sqrt(plat.final_samples)) if plat.final_samples else None
        plateaus = (initial, final)
        note += f"; torque noise {noise.to_dict()['model']}, long-run level {lr:.3g} N*m"
    return excitation, unsettled, plateaus, note


def signal_chain(measurement: Measurement, name: str) -> ChannelChain | None:
    """The acquisition chain that a measured signal ``name`` (theta, omega, alpha) went through, or
    None when it is the plain signal (no metadata, or no filter, delay or gain): the signal's own
    channel, else the channel it was derived from (θ integrated from ω or converted from u̇, ω
    from u̇, α differentiated from ω)."""
    acq = measurement.acquisition
    if acq is None:
        return None
    order = {"theta": ("theta", "u_dot", "omega"), "omega": ("omega", "u_dot", "theta"),
             "alpha": ("alpha", "omega", "u_dot")}[name]
    for ch in order:
        if ch in acq.channels:
            c = acq.channels[ch]
            return c if (c.filtered or c.gain != 1.0) else None
    return None


def _through_chains(measurement: Measurement, simulate, tau: np.ndarray):
    """``simulate(times) -> (θ, θ̇, θ̈, x)`` sampled at ``tau`` and read through the channels'
    chains (:func:`signal_chain`): an analog (butterworth) filter on a grid :data:`OVERSAMPLE`
    times finer, decimated to ``tau``; FIR, delay and gain at the channel's rate. Returns the
    four arrays at ``tau``."""
    chains = [signal_chain(measurement, n) for n in ("theta", "omega", "alpha")]
    if all(c is None for c in chains) or len(tau) < 2:
        return simulate(tau)
    dt = float(tau[1] - tau[0])
    analog = any(c is not None and c.filter == "butterworth" for c in chains)
    k = OVERSAMPLE if analog else 1
    fine = tau[0] + (dt / k) * np.arange((len(tau) - 1) * k + 1)
    out = list(simulate(fine))
    for i, c in enumerate(chains):
        y = np.asarray(out[i])
        if c is None:
            out[i] = y[::k]
        elif c.filter == "butterworth":  # the analog filter on the fine grid, then delay and gain
            y = apply_chain(dataclasses.replace(c, gain=1.0, delay=0.0), fine, y, dt / k)[::k]
            out[i] = apply_chain(dataclasses.replace(c, filter="none", order=0, cutoff=math.nan), tau, y, dt)
        else:
            out[i] = apply_chain(c, tau, y[::k], dt)
    out[3] = np.asarray(out[3])[::k]
    return tuple(out)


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
    return as_rig(model).initial_twist()


def simulate_run(run: PreparedRun, model: SdofStepModel | None = None, until: float | None = None,
                 with_torque: bool = True) -> Simulated:
    """Simulate ``model`` (default: the run's) on the run's samples up to record time ``until``
    (the damper torque, slow to evaluate in stick, only when ``with_torque``; else NaN)."""
    model = run.model if model is None else model
    tau = run.times
    if until is not None:
        tau = tau[tau <= until - run.t_start + 1e-12]
    t_end = float(tau[-1]) if len(tau) else 0.0
    m = run.measurement
    theta, omega, alpha, slip, torque = as_rig(model).sample(lambda f: _through_chains(m, f, tau), tau, t_end,
                                                            with_torque)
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
