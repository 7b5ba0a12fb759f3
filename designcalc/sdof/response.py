"""Run a step response of the single-inertia rig: ``run_step_response(model, ...) -> StepResponse``.

Methods:

* ``"exact"`` (default): closed-form segments between located events
  (:mod:`designcalc.sdof.exact`), exact to rounding (≈1e-12 rad).
* ``"reference"``: an independent check, scipy's DOP853 at rtol 1e-12 with every event located
  by scipy's event finder (:mod:`designcalc.sdof.reference`). Slower.
* ``"regularized"``: Krak 2016's own approach, the smoothed model of Eq. 19 integrated with a stiff
  solver; it creeps instead of sticking and converges to the exact solution as the regularizing
  factors grow.
"""

from __future__ import annotations

import numpy as np

from ..elements.damper import ClutchDamper
from ..errors import InputError
from .metrics import contact_angles, normalization, step_metrics
from .results import Event, StepResponse
from .model import SdofStepModel
from . import exact
from .events import EVENT_NAMES
from ..timegrid import sample_times

METHODS = ("exact", "reference", "regularized")


def damper_torque(model: SdofStepModel, t, theta, omega, slip) -> np.ndarray:
    """Torque transmitted by the damper [N·m].

    While slipping, T_K + H sgn(θ̇) + c_s K_D θ̇ (Krak 2016, Eq. 16; Saleh 2015, Eq. 11). While stuck
    the friction is set-valued: the total resisting torque equals T(t); the elastic part is T_K
    (clipped into [T_K−, T_K+] at a preload angle) and the friction part is shared between the
    damper hysteresis and the extra Coulomb torque in proportion to their limits.
    """
    d = model.damper
    tk = d.elastic_torque(theta)
    h = d.hysteresis(theta)
    out = tk + h * np.sign(slip) + d.stage_damping * d.stiffness(theta) * omega
    stuck = slip == 0
    if np.any(stuck):
        T = model.excitation(t[stuck])
        th = theta[stuck]
        lo, hi = d.elastic_limits(th)
        elastic = np.clip(T, lo, hi)
        hs = d.hysteresis(th)
        share = np.where(hs + model.coulomb_torque > 0, hs / np.maximum(hs + model.coulomb_torque, 1e-300), 0.0)
        out[stuck] = elastic + (T - elastic) * share
    return out


def _events(damper: ClutchDamper, raw: np.ndarray) -> tuple[Event, ...]:
    seg = damper.segments
    out = []
    for time, kind, theta, _ in raw:
        stage = damper.stage_at(float(theta), above=True).short
        out.append(Event(float(time), EVENT_NAMES[int(kind)], float(theta), stage))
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
    t = sample_times(duration, sample_period)
    if method == "exact":
        out, raw_events = exact.run(model, t, duration)
        theta, omega, alpha, slip = out.T
        events = _events(model.damper, raw_events)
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
    theta0 = float(theta[0])
    norm = normalization(model.damper, model.inertia, theta0)
    contacts = contact_angles(model.damper, float(theta[-1]))
    metrics = step_metrics(t, theta, alpha, torque, norm, contacts)
    return StepResponse(model=model, method=method, t=t, theta=theta, omega=omega, alpha=alpha,
                        excitation=excitation, damper_torque=torque, slip=slip, events=events,
                        metrics=metrics)
