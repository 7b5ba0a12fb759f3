"""Exact event-driven solver of the single-inertia rig with dry friction (Krak 2016, Eq. 15).

    J θ'' + C θ' + T_K(θ) + [H(θ) + T_c] sgn(θ') + c_s K_D(θ) θ' = T(t)

with T_K and H piecewise linear (:class:`designcalc.elements.damper.ClutchDamper`), T(t) piecewise linear
(:class:`designcalc.elements.excitation.TorqueTable`), an optional constant extra friction T_c and the
stage-proportional damping c_s of Saleh 2015 (Eq. 11).

Between events the equation is linear and solved in closed form
(:mod:`designcalc.sdof.closed_form`). The events are

* a stage transition: θ reaches an edge of the segment table (a breakpoint of T_K or H);
* a velocity reversal: θ' = 0, where the inertia either reverses or sticks;
* a stick: at θ' = 0 the inertia stays at rest while T_K(θ)−H(θ) ≤ T(t) ≤ T_K(θ)+H(θ) (at a preload
  angle the band is [T_K−(θ) − H−(θ), T_K+(θ) + H+(θ)]: the preload holds it);
* a release: T(t) leaves the stick band (found in closed form, T is piecewise linear);
* a forcing knot (the ramp starts or ends).

The nonlinear memory (slip direction s ∈ {−1, 0, +1}, active segment j) is explicit loop state,
never an attribute changed inside a right-hand side; what happens at each event is decided by the
shared event core (:mod:`designcalc.sdof.events`), the same functions the reference and the run-up
integrators use.

A trajectory that bounces on a preload edge with vanishing amplitude (an accumulation of events in
finite time when friction acts there) is set to stick on the edge once the excursion beyond it
would be below ``snap`` [rad]; the error this makes is below ``snap``.

The functions use only floats, ints and NumPy arrays; they are compiled with numba when it is
available (:mod:`designcalc._jit`) and otherwise run as plain Python with identical arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..elements.excitation import forcing_at, leave_time
from ..errors import OutOfProportionError, SimulationError
from .closed_form import (MAX_ZEROS, evaluate_derivative, evaluate_state, first_zero, root_in,
                          segment_coefficients, state_coefficients)
from .events import (EV_RELEASE, EV_REVERSAL, EV_STAGE, EV_STICK, EVENT_NAMES, about_to_reverse,  # noqa: F401
                     after_reversal, after_stage_change, breakaway_table, record, rest_decision, segment_of,
                     stick_band)
from .located import slip_segment as located_segment


#: ``vf`` of :func:`solve` for a model without velocity-dependent friction (closed-form segments)
NO_VELOCITY_TERMS = (0.0, 1.0, 2.0, 0.0, 0.0, 1e-14, 1e-12, 1e-4)

#: natural periods of the stiffest segment per run above which a velocity-dependent model is
#: refused before it is integrated (its steps would exceed :data:`designcalc.sdof.located.MAX_STEPS`);
#: a 2-s rig record with a 1 kHz stopper has 2,000
MAX_PERIODS = 100_000

_OUT_OF_PROPORTION = ("a segment's natural period is below the resolution of the record "
                      "(inertia and stiffness out of proportion); check inertia.J and the damper curve")

#: relative step tolerance of the located slip segments (tests/test_located_solver.py: the solution
#: then agrees with the DOP853 reference at rtol 1e-12 to about 1e-9 of the motion)
LOCATED_RTOL = 1e-10


@njit
def _fill_rest(out, k, samples, x, t1, final):
    """Samples at rest at x up to t1 (and t1 itself when ``final``): θ = x, θ̇ = θ̈ = 0, stuck."""
    ns = samples.shape[0]
    while k < ns and (samples[k] < t1 or (final and samples[k] <= t1)):
        out[k, 0] = x
        out[k, 1] = 0.0
        out[k, 2] = 0.0
        out[k, 3] = 0.0
        k += 1
    return k


@njit
def _slip_segment(t, x, v, s, j, k, out, samples, rig, table, forcing, t_end, work):
    """Integrate one closed-form segment from (t, x, v) in slip direction s on segment j up to the
    next event (Krak 2016, Eq. 15 on one linear piece), sampling it on the way.

    Returns (kind, t1, x1, v1, edge, k): kind is EV_STAGE (the edge ``edge`` is reached),
    EV_REVERSAL (θ̇ = 0) or 0 (a forcing knot or the end).
    """
    J, C, c_s, k_zero, _ = rig
    edges, tk_a, tk_k, h_a, h_k = table
    times, torques = forcing
    ns = samples.shape[0]
    T0, F1, t_knot = forcing_at(t, times, torques)
    K = tk_k[j] + s * h_k[j]
    Ce = C + c_s * tk_k[j]
    F0 = T0 - tk_a[j] - s * h_a[j]
    c = segment_coefficients(J, Ce, K, F0, F1, x, v, k_zero)
    t_lim = min(t_knot, t_end)
    tau_lim = t_lim - t
    tau_v = first_zero(c, 1, 0.0, tau_lim, work, s)
    if tau_v < 0.0:  # time scales out of proportion (see closed_form.first_zero)
        return -1, t, x, v, 0.0, k
    tau_c = min(tau_v, tau_lim)
    # stage transition in the direction of motion (θ is monotone until the reversal)
    tau_e = math.inf
    edge = 0.0
    if s > 0 and j < edges.shape[0]:
        edge = edges[j]
        if evaluate_derivative(c, 0, tau_c) >= edge:
            tau_e = root_in(c, edge, 0.0, tau_c)
    elif s < 0 and j > 0:
        edge = edges[j - 1]
        if evaluate_derivative(c, 0, tau_c) <= edge:
            tau_e = root_in(c, edge, 0.0, tau_c)
    if tau_e <= tau_c:
        kind = EV_STAGE
        tau = tau_e
    elif tau_v <= tau_lim:
        kind = EV_REVERSAL
        tau = tau_v
    else:
        kind = 0  # knot or end
        tau = tau_lim
    t1 = t + tau
    final = kind == 0 and t_lim >= t_end
    if k < ns and (samples[k] < t1 or (final and samples[k] <= t_end)):
        hc = state_coefficients(c)
        while k < ns and (samples[k] < t1 or (final and samples[k] <= t_end)):
            xs, vs, acc = evaluate_state(c, hc, samples[k] - t)
            out[k, 0] = xs
            out[k, 1] = vs
            out[k, 2] = acc
            out[k, 3] = s
            k += 1
    if kind == 0:
        t1 = t_lim
    return kind, t1, evaluate_derivative(c, 0, tau), evaluate_derivative(c, 1, tau), edge, k


@njit
def solve(rig, table, forcing, start, samples, max_events, vf, terms):
    """Integrate the single-inertia rig exactly from t = 0 and sample the solution.

    Parameters
    ----------
    rig : tuple of float
        (J [kg·m²], C [N·m·s/rad], c_s [s], k_zero [N·m/rad], snap [rad]): inertia, viscous damping
        to ground, stage-proportional damping time constant (Saleh 2015, Eq. 11), the segment
        stiffness treated as zero, and the preload-bounce excursion below which the inertia
        sticks on the edge.
    table : tuple of ndarray
        (edges, tk_a, tk_k, h_a, h_k): the damper's segment table
        (:class:`designcalc.elements.damper.SegmentTable`); ``h_a`` includes any extra constant
        friction.
    forcing : tuple of ndarray
        (times [s], torques [N·m]): the piecewise-linear excitation's knots.
    start : tuple of float
        (θ(0) [rad], θ̇(0) [rad/s], t_end [s]).
    samples : ndarray
        Sorted output times in [0, t_end] [s].
    max_events : int
        Abort (status 1) when more events than this occur.
    vf : tuple of float
        Velocity-dependent friction (T_s − T_c [N·m], v_s [rad/s], δ, c_q [N·m·s²/rad²], rtol,
        atol of θ [rad], atol of θ̇ [rad/s], first step [s]). When rtol > 0 the
        slip segments are integrated by :func:`designcalc.sdof.located.slip_segment`
        (Dormand–Prince 5(4), events located on its interpolant) and ``table`` must be the table at
        zero speed (:func:`~designcalc.sdof.events.breakaway_table`); every event decision is the
        same. :data:`NO_VELOCITY_TERMS`: closed-form segments only.
    terms : ndarray (n, 4)
        Extra velocity terms of the located segments
        (:func:`designcalc.elements.extra_torque.velocity_array`; shape (0, 4) without any).

    Returns
    -------
    tuple
        (status, out, events, n_events): ``out`` is (n_samples, 4) with θ, θ', θ'', slip state
        (−1, 0, +1); ``events`` is (n_events, 4) with time, kind, θ, segment after the event.
        status 0 = success, 1 = too many events, 2 = time scales out of proportion (a segment's
        period is below the resolution of the record).
    """
    J, C, c_s, _, snap = rig
    edges, tk_a, tk_k, h_a, h_k = table
    times, torques = forcing
    x0, v0, t_end = start
    ns = samples.shape[0]
    out = np.zeros((ns, 4))
    events = np.empty((64, 4))
    n_ev = 0
    work = np.empty(MAX_ZEROS)
    located = vf[4] > 0.0
    step = np.zeros(2)  # the located segments' step size and step count, carried between segments
    t = 0.0
    x = x0
    v = v0
    k = 0  # next sample to fill
    if v > 0.0:
        s = 1
        j = segment_of(edges, x, 1)
    elif v < 0.0:
        s = -1
        j = segment_of(edges, x, -1)
    else:
        s, j = rest_decision(x, forcing_at(t, times, torques)[0], edges, tk_a, tk_k, h_a, h_k)

    while t < t_end:
        if n_ev + 2 > max_events:
            return 1, out, events, n_ev
        if s == 0:
            lower, upper = stick_band(x, edges, tk_a, tk_k, h_a, h_k)
            tr, s_new = leave_time(t, t_end, lower, upper, times, torques)
            k = _fill_rest(out, k, samples, x, min(tr, t_end), tr >= t_end)
            if tr >= t_end:
                t = t_end
                break
            t = tr
            s = s_new
            j = segment_of(edges, x, s)
            v = 0.0
            events, n_ev = record(events, n_ev, t, EV_RELEASE, x, j)
            continue
        if located:
            kind, t, xn, vn, edge, k = located_segment(t, x, v, s, j, k, out, samples, rig, table, forcing,
                                                       t_end, vf, terms, step)
        else:
            kind, t, xn, vn, edge, k = _slip_segment(t, x, v, s, j, k, out, samples, rig, table, forcing,
                                                      t_end, work)
        if kind < 0:
            return 2, out, events, n_ev
        T = forcing_at(t, times, torques)[0]
        if kind == 0:  # a forcing knot: the motion may be at a turning point there
            x = xn
            v = vn
            if about_to_reverse(x, v, s, j, T, J, C, c_s, tk_a, tk_k, h_a, h_k):
                v = 0.0
                s, j = rest_decision(x, T, edges, tk_a, tk_k, h_a, h_k)
                if s == 0:
                    events, n_ev = record(events, n_ev, t, EV_STICK, x, j)
        elif kind == EV_STAGE:
            x = edge
            events, n_ev = record(events, n_ev, t, EV_STAGE, x, j + s)
            v, s, j = after_stage_change(x, vn, s, j, T, J, C, c_s, snap, edges, tk_a, tk_k, h_a, h_k)
            if s == 0:
                events, n_ev = record(events, n_ev, t, EV_STICK, x, j)
        else:  # velocity zero
            x = xn
            v = 0.0
            s, j, ev_kind = after_reversal(x, T, edges, tk_a, tk_k, h_a, h_k)
            events, n_ev = record(events, n_ev, t, ev_kind, x, j)
    while k < ns:  # samples at exactly t_end after a stick
        out[k, 0] = x
        out[k, 1] = v
        out[k, 2] = 0.0
        out[k, 3] = s
        k += 1
    return 0, out, events, n_ev


def run(model, samples, t_end, snap=1e-12, max_events=1_000_000, located_rtol=LOCATED_RTOL):
    """Solve a :class:`designcalc.sdof.model.SdofStepModel` exactly; see :func:`solve`.

    Parameters
    ----------
    model : SdofStepModel
        The rig.
    samples : ndarray
        Sorted output times in [0, t_end] [s].
    t_end : float
        End time [s].
    snap : float
        Preload-bounce excursion [rad] below which the inertia sticks on a preload edge.
    max_events : int
        Event budget; more raises :class:`~designcalc.errors.SimulationError`.
    located_rtol : float
        Step tolerance of the located slip segments of a velocity-dependent model (see Notes).

    Returns
    -------
    (out, events) : (ndarray (n, 4), ndarray (m, 4))
        Samples of θ [rad], θ̇ [rad/s], θ̈ [rad/s²], slip state; events (time, kind, θ, segment).

    Notes
    -----
    A model with velocity-dependent terms (Stribeck friction, quadratic drag:
    ``model.velocity_dependent``) has no closed-form slip segments; they are integrated by the
    compiled event-located Dormand–Prince segment (:mod:`designcalc.sdof.located`, step tolerance
    :data:`LOCATED_RTOL`) inside the same event loop, with the same outputs. The DOP853 path
    :func:`designcalc.sdof.reference.run_event_located` is its independent reference.
    """
    seg = model.damper.segments
    x0, v0 = model.initial_state()
    k_ref = max(float(np.max(np.abs(seg.tk_k))), 1.0)
    # A segment stiffness K is treated as zero when its period is so long that over the whole
    # run ω·t_end < 1e-4: neglecting it errs by ~(ω t)²/2 < 1e-8 of the motion, while keeping it
    # would cancel a particular solution F0/K against the homogeneous part (rounding ~eps/(ωt)²).
    k_zero = max(1e-12 * k_ref, float(model.inertia) * (1e-4 / max(float(t_end), 1e-12)) ** 2)
    rig = (float(model.inertia), float(model.damping), float(model.damper.stage_damping), k_zero, float(snap))
    table = (seg.edges, seg.tk_a, seg.tk_k, seg.h_a + model.coulomb_torque, seg.h_k)
    vf = NO_VELOCITY_TERMS
    terms = model.velocity_terms
    if model.velocity_dependent:
        excess, v_s, delta, c_q = model.velocity_friction
        table = breakaway_table(table, excess)
        # absolute tolerances: 1e-13 of the angle scale, and of the speed scale ω·θ at the
        # stiffest segment's natural frequency; the first step a fiftieth of that period
        scale = max(abs(x0), float(np.max(np.abs(seg.edges))) if seg.edges.size else 0.0, 1e-6)
        k_max = max(float(np.max(np.abs(seg.tk_k) + np.abs(seg.h_k))), k_zero)
        omega = math.sqrt(k_max / float(model.inertia))
        if omega * float(t_end) > 2.0 * math.pi * MAX_PERIODS:
            raise OutOfProportionError(_OUT_OF_PROPORTION)
        vf = (excess, v_s, delta, c_q, float(located_rtol), 1e-13 * scale, 1e-13 * scale * omega,
              0.02 * 2.0 * math.pi / omega)
    forcing = (model.excitation.times, model.excitation.torques)
    status, out, events, n_ev = solve(rig, table, forcing, (float(x0), float(v0), float(t_end)),
                                      np.ascontiguousarray(samples, dtype=float), int(max_events), vf, terms)
    if status == 1:
        raise SimulationError(f"more than {max_events} events before t = {t_end} s; "
                              "the motion chatters (check friction at preload angles)")
    if status == 2:
        raise OutOfProportionError(_OUT_OF_PROPORTION)
    return out, events[:n_ev].copy()
