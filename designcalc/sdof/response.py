"""Run a step response of the single-inertia rig: ``run_step_response(model, ...) -> StepResponse``.

Methods:

* ``"exact"`` (default): closed-form segments between located events
  (:mod:`designcalc.sdof.exact`), exact to rounding (≈1e-12 rad). A model with Stribeck friction
  or quadratic drag has no closed form between events: the same event loop integrates its slip
  segments numerically (:mod:`designcalc.sdof.located`, Dormand–Prince 5(4) with the events located
  on its interpolant) and the response says ``method = "located"``.
* ``"reference"``: an independent check, scipy's DOP853 at rtol 1e-12 with every event located
  by scipy's event finder (:mod:`designcalc.sdof.reference`). Slower.
* ``"regularized"``: Krak 2016's own approach, the smoothed model of Eq. 19 integrated with a stiff
  solver; it creeps instead of sticking and converges to the exact solution as the regularizing
  factors grow.
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from ..elements.damper import ClutchDamper
from ..elements.excitation import forcing_at
from ..errors import InputError
from .metrics import contact_angles, normalization, step_metrics
from .results import Event, StepResponse, StepSummary, stick_intervals
from .model import SdofStepModel
from . import exact
from .events import EVENT_NAMES
from ..timegrid import sample_times

METHODS = ("exact", "reference", "regularized")


def damper_torque(model: SdofStepModel, t, theta, omega, slip) -> np.ndarray:
    """Torque transmitted by the damper [N·m] at the samples t [s], θ [rad], θ̇ [rad/s] with the
    slip state s ∈ {−1, 0, +1} of the exact solver.

    While slipping, T_K + H sgn(θ̇) + c_s K_D θ̇ (Krak 2016, Eq. 16; Saleh 2015, Eq. 11). While stuck
    the friction is set-valued: the total resisting torque equals T(t); the elastic part is T_K
    (clipped into [T_K−, T_K+] at a preload angle) and the friction part is shared between the
    damper hysteresis and the extra Coulomb torque in proportion to their limits (the breakaway
    torque T_s with a Stribeck term; the Stribeck and drag torques act to ground, not in the damper).
    """
    d = model.damper
    seg = d.segments
    return _damper_torque(np.asarray(t, dtype=float), np.asarray(theta, dtype=float),
                          np.asarray(omega, dtype=float), np.asarray(slip, dtype=float),
                          seg.edges, seg.tk_a, seg.tk_k, seg.h_a, seg.h_k, float(d.stage_damping),
                          float(model.breakaway_torque), model.excitation.times, model.excitation.torques)


@njit
def _damper_torque(t, theta, omega, slip, edges, tk_a, tk_k, h_a, h_k, stage_damping, coulomb,
                   times, torques):
    """:func:`damper_torque` on the segment table (:class:`~designcalc.elements.damper.SegmentTable`)
    and the forcing knots."""
    n = theta.shape[0]
    out = np.empty(n)
    for i in range(n):
        x = theta[i]
        j = np.searchsorted(edges, x, side="right")
        h = h_a[j] + h_k[j] * x
        if slip[i] == 0:
            T = forcing_at(t[i], times, torques)[0]
            jl = np.searchsorted(edges, x, side="left")
            lo = tk_a[jl] + tk_k[jl] * x
            hi = tk_a[j] + tk_k[j] * x
            elastic = min(max(T, lo), hi)
            share = h / max(h + coulomb, 1e-300) if h + coulomb > 0 else 0.0
            out[i] = elastic + (T - elastic) * share
        else:
            sgn = 1.0 if slip[i] > 0 else (-1.0 if slip[i] < 0 else slip[i])
            out[i] = tk_a[j] + tk_k[j] * x + h * sgn + stage_damping * tk_k[j] * omega[i]
    return out


def _events(damper: ClutchDamper, raw: np.ndarray) -> tuple[Event, ...]:
    seg = damper.segments
    out = []
    for time, kind, theta, _ in raw:
        stage = damper.stage_at(float(theta), above=True)
        out.append(Event(float(time), EVENT_NAMES[int(kind)], float(theta), stage.short, stage.datasheet_short))
    del seg
    return tuple(out)


def run_step_response(model: SdofStepModel, duration: float, sample_period: float,
                      method: str = "exact", displacement_regularization: float = 1e5,
                      velocity_regularization: float = 1e5) -> StepResponse:
    """Simulate the rig's response to its excitation (Krak 2016, Eq. 15).

    Parameters
    ----------
    model : SdofStepModel
        The rig.
    duration : float
        Simulated time from t = 0 [s].
    sample_period : float
        Output sample period τ_s [s] (Krak 2016 uses 0.781 ms).
    method : {'exact', 'reference', 'regularized'}
        Solver, see the module docstring.
    displacement_regularization, velocity_regularization : float
        γ [1/rad] and η [s/rad] of Krak 2016, Eq. 19 (``method='regularized'`` only).

    Returns
    -------
    StepResponse
    """
    if method not in METHODS:
        raise InputError("method", method, f"must be one of {METHODS}")
    if model.extra_torque and method != "exact":
        raise InputError("simulation.solver", method,
                         "a case with extra velocity terms ([[extra_torque]]: " + ", ".join(t.label for t in model.extra_torque)
                         + ") is solved by the exact solver's located segments only: use solver = 'exact'")
    t = sample_times(duration, sample_period)
    if method == "exact":
        out, raw_events = exact.run(model, t, duration)  # forwards a velocity-dependent model
        theta, omega, alpha, slip = out.T
        events = _events(model.damper, raw_events)
        method = solved_by(model)
    elif method == "reference":
        from . import reference  # scipy.integrate: imported when this method is used

        theta, omega, alpha, slip, raw_events = reference.run_event_located(model, t, duration)
        events = _events(model.damper, raw_events)
    else:
        from . import reference

        theta, omega, alpha = reference.run_regularized(
            model, t, duration, displacement_regularization, velocity_regularization)
        slip = np.full_like(theta, np.nan)
        events = ()
    excitation = model.excitation(t)
    if method == "regularized":
        torque = model.damper.regularized_torque(theta, omega, displacement_regularization,
                                                 velocity_regularization)
    else:
        torque = damper_torque(model, t, theta, omega, slip)
    metrics = _metrics(model, t, theta, alpha, torque)
    return StepResponse(model=model, method=method, t=t, theta=theta, omega=omega, alpha=alpha,
                        excitation=excitation, damper_torque=torque, slip=slip, events=events,
                        metrics=metrics)


def _metrics(model: SdofStepModel, t, theta, alpha, torque):
    norm = normalization(model.damper, model.inertia, float(theta[0]))
    contacts = contact_angles(model.damper, float(theta[-1]))
    return step_metrics(t, theta, alpha, torque, norm, contacts)


def step_summary(model: SdofStepModel, duration: float, sample_period: float) -> StepSummary:
    """The metrics of :func:`run_step_response` (method ``"exact"``), its event count and intervals
    at rest, without the time series and the event objects: what a sweep, a fit or a Monte Carlo
    point needs, at about a third of the cost (the solver, the damper torque and the metrics are
    compiled kernels).

    Parameters
    ----------
    model : SdofStepModel
        The rig.
    duration : float
        Simulated time from t = 0 [s].
    sample_period : float
        Output sample period τ_s [s].

    Returns
    -------
    StepSummary
        ``metrics``, ``n_events`` and ``stick_intervals`` identical to those of
        ``run_step_response(model, duration, sample_period)``.
    """
    t = sample_times(duration, sample_period)
    out, raw_events = exact.run(model, t, duration)
    theta, omega, alpha, slip = out.T
    torque = damper_torque(model, t, theta, omega, slip)
    rests = stick_intervals([(float(time), EVENT_NAMES[int(kind)]) for time, kind, _, _ in raw_events], float(t[-1]))
    return StepSummary(solved_by(model), _metrics(model, t, theta, alpha, torque), len(raw_events), rests)


def solved_by(model: SdofStepModel) -> str:
    """The method that :func:`designcalc.sdof.exact.run` uses for ``model``: ``"exact"``, or
    ``"located"`` (the same event loop with numerically integrated slip segments) for a model with
    Stribeck friction or quadratic drag."""
    return "located" if model.velocity_dependent else "exact"
