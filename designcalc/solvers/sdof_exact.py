"""Exact event-driven solver of the single-inertia rig with dry friction (Krak 2016, Eq. 15).

    J θ'' + C θ' + T_K(θ) + [H(θ) + T_c] sgn(θ') + c_s K_D(θ) θ' = T(t)

with T_K and H piecewise linear (:class:`designcalc.damper.ClutchDamper`), T(t) piecewise linear
(:class:`designcalc.excitation.TorqueTable`), an optional constant extra friction T_c and the
stage-proportional damping c_s of Saleh 2015 (Eq. 11).

Between events the equation is linear and solved in closed form
(:mod:`designcalc.solvers.closed_form`). The events are

* a stage transition: θ reaches an edge of the segment table (a breakpoint of T_K or H);
* a velocity reversal: θ' = 0, where the inertia either reverses or sticks;
* a stick: at θ' = 0 the inertia stays at rest while T_K(θ)−H(θ) ≤ T(t) ≤ T_K(θ)+H(θ) (at a preload
  angle the band is [T_K−(θ) − H−(θ), T_K+(θ) + H+(θ)]: the preload holds it);
* a release: T(t) leaves the stick band (found in closed form, T is piecewise linear);
* a forcing knot (the ramp starts or ends).

The nonlinear memory (slip direction s ∈ {−1, 0, +1}, active segment j) is explicit loop state,
never an attribute changed inside a right-hand side.

A trajectory that bounces on a preload edge with vanishing amplitude (an accumulation of events in
finite time when friction acts there) is set to stick on the edge once the excursion beyond it
would be below ``snap`` [rad]; the error this makes is below ``snap``.

The functions use only floats, ints and NumPy arrays; :func:`run` compiles them with numba when
it is available (the fast-integration issue) and otherwise runs them as plain Python with
identical arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit
from .closed_form import (
    MAX_ZEROS,
    evaluate_derivative,
    evaluate_state,
    first_zero,
    root_in,
    segment_coefficients,
    state_coefficients,
)

EV_STAGE = 1
EV_REVERSAL = 2
EV_STICK = 3
EV_RELEASE = 4

EVENT_NAMES = {EV_STAGE: "stage", EV_REVERSAL: "reversal", EV_STICK: "stick", EV_RELEASE: "release"}


@njit
def forcing_at(t, times, torques):
    """(T, dT/dt, time of the next knot) of the piecewise-linear forcing at t (right-continuous)."""
    n = times.shape[0]
    i = np.searchsorted(times, t, side="right") - 1
    if i < 0:
        return torques[0], 0.0, times[0]
    if i >= n - 1:
        return torques[n - 1], 0.0, math.inf
    slope = (torques[i + 1] - torques[i]) / (times[i + 1] - times[i])
    return torques[i] + slope * (t - times[i]), slope, times[i + 1]


@njit
def _tk(tk_a, tk_k, j, x):
    return tk_a[j] + tk_k[j] * x


@njit
def about_to_reverse(x, v, s, j, T, J, C, c_s, tk_a, tk_k, h_a, h_k):
    """True when the motion (direction s, speed v ≥ 0 along s) decelerates and would stop within
    1 ns: the velocity is then rounding noise around a turning point (e.g. a turning point exactly
    on an edge) and the state is treated as at rest. The error is below J v²/|F| < 1e-9 s · |v|."""
    if s * v <= 0.0:
        return True
    a = (T - (C + c_s * tk_k[j]) * v - tk_a[j] - tk_k[j] * x - s * (h_a[j] + h_k[j] * x)) / J
    return s * a < 0.0 and abs(v) < 1e-9 * abs(a)


@njit
def trapped_on_edge(x, v, s, j, j_old, T, J, snap, tk_a, tk_k, h_a, h_k):
    """True when a crossing of the edge x (from segment j_old into j, direction s, speed v) is a
    bounce of vanishing amplitude: the torque pushes back on both sides of the edge and the
    excursion beyond it, J v²/(2|F|), is below ``snap`` [rad]. The inertia then sticks on the edge
    (the error is below ``snap``); without this rule friction at a preload angle accumulates
    infinitely many bounces in finite time."""
    f_new = T - _tk(tk_a, tk_k, j, x) - s * (h_a[j] + h_k[j] * x)
    f_old_back = T - _tk(tk_a, tk_k, j_old, x) + s * (h_a[j_old] + h_k[j_old] * x)
    return s * f_new < 0.0 and s * f_old_back > 0.0 and J * v * v < 2.0 * snap * abs(f_new)


@njit
def rest_decision(x, T, edges, tk_a, tk_k, h_a, h_k):
    """Motion from rest at angle x under torque T: (+1, segment) up, (−1, segment) down, or
    (0, segment) stick. Uses the left and right limits of T_K and H at x (preload jumps)."""
    jr = np.searchsorted(edges, x, side="right")
    jl = np.searchsorted(edges, x, side="left")
    tkr = tk_a[jr] + tk_k[jr] * x
    hr = h_a[jr] + h_k[jr] * x
    # a net torque within rounding of the torques involved is zero: the rig is in equilibrium
    # (an initial state computed as T_K + H = T_o, or read back from a file, sits on the band edge)
    tol = 1e-12 * (abs(T) + abs(tkr) + abs(hr))
    up = T - tkr - hr
    if up > tol:
        return 1, jr
    down = T - (tk_a[jl] + tk_k[jl] * x) + (h_a[jl] + h_k[jl] * x)
    if down < -tol:
        return -1, jl
    return 0, jr


@njit
def _past(tr, T0, slope, ta, limit, side):
    """Smallest step beyond tr (doubling from one ulp) at which T leaves the band strictly.

    Rounding can put T(tr) exactly on the band limit; the release must start with a net torque in
    the direction of the slip, so tr is nudged forward until side·(T(tr) − limit) > 0.
    """
    delta = max(abs(tr), 1e-300) * 2.220446049250313e-16
    while side * (T0 + slope * (tr - ta) - limit) <= 0.0:
        tr += delta
        delta *= 2.0
    return tr


@njit
def release_time(t0, x, t_end, times, torques, edges, tk_a, tk_k, h_a, h_k):
    """First time ≥ t0 at which T(t) leaves the stick band at x, and the slip direction.

    Returns (t_release, direction, segment); t_release = inf when the inertia stays stuck.
    """
    jr = np.searchsorted(edges, x, side="right")
    jl = np.searchsorted(edges, x, side="left")
    upper = tk_a[jr] + tk_k[jr] * x + h_a[jr] + h_k[jr] * x
    lower = tk_a[jl] + tk_k[jl] * x - (h_a[jl] + h_k[jl] * x)
    n = times.shape[0]
    for i in range(n - 1):
        ta = times[i]
        tb = times[i + 1]
        if tb <= t0 or ta > t_end:
            continue
        if tb == ta:  # a step at ta
            if ta > t0:
                if torques[i + 1] > upper:
                    return ta, 1, jr
                if torques[i + 1] < lower:
                    return ta, -1, jl
            continue
        slope = (torques[i + 1] - torques[i]) / (tb - ta)
        start = max(ta, t0)
        if slope > 0.0 and torques[i + 1] > upper:
            tr = ta + (upper - torques[i]) / slope
            tr = _past(max(tr, start), torques[i], slope, ta, upper, 1.0)
            return tr, 1, jr
        if slope < 0.0 and torques[i + 1] < lower:
            tr = ta + (lower - torques[i]) / slope
            tr = _past(max(tr, start), torques[i], slope, ta, lower, -1.0)
            return tr, -1, jl
    return math.inf, 0, jr


@njit
def _grow(arr, n_needed):
    if n_needed <= arr.shape[0]:
        return arr
    new = np.empty((max(2 * arr.shape[0], n_needed), arr.shape[1]))
    new[: arr.shape[0]] = arr
    return new


@njit
def _record(events, n_ev, t, kind, x, j):
    """Append the event (t, kind, x, segment j), growing the array when full."""
    events = _grow(events, n_ev + 1)
    events[n_ev, 0] = t
    events[n_ev, 1] = kind
    events[n_ev, 2] = x
    events[n_ev, 3] = j
    return events, n_ev + 1


@njit
def solve(J, C, c_s, edges, tk_a, tk_k, h_a, h_k, times, torques, x0, v0, t_end, samples,
          k_zero, snap, max_events):
    """Integrate from t = 0 to ``t_end`` and sample the solution at ``samples``.

    Parameters
    ----------
    J, C : float
        Inertia [kg·m²] and viscous damping to ground [N·m·s/rad].
    c_s : float
        Stage-proportional damping time constant [s] (Saleh 2015, Eq. 11).
    edges, tk_a, tk_k, h_a, h_k : ndarray
        Segment table (:class:`designcalc.damper.SegmentTable`); ``h_a`` includes any extra
        constant friction.
    times, torques : ndarray
        Forcing knots [s], [N·m].
    x0, v0 : float
        Initial angle [rad] and velocity [rad/s] at t = 0.
    t_end : float
        End time [s].
    samples : ndarray
        Sorted output times in [0, t_end] [s].
    k_zero : float
        Stiffness treated as zero [N·m/rad].
    snap : float
        Preload-bounce excursion below which the inertia is set to stick on the edge [rad].
    max_events : int
        Abort (status 1) when more events than this occur.

    Returns
    -------
    tuple
        (status, out, events, n_events): ``out`` is (n_samples, 4) with θ, θ', θ'', slip state
        (−1, 0, +1); ``events`` is (n_events, 4) with time, kind, θ, segment after the event.
        status 0 = success, 1 = too many events.
    """
    ns = samples.shape[0]
    out = np.zeros((ns, 4))
    events = np.empty((64, 4))
    n_ev = 0
    work = np.empty(MAX_ZEROS)
    n_edges = edges.shape[0]

    t = 0.0
    x = x0
    v = v0
    k = 0  # next sample to fill
    T0, F1, t_knot = forcing_at(t, times, torques)
    if v > 0.0:
        s = 1
        j = np.searchsorted(edges, x, side="right")
    elif v < 0.0:
        s = -1
        j = np.searchsorted(edges, x, side="left")
    else:
        s, j = rest_decision(x, T0, edges, tk_a, tk_k, h_a, h_k)

    while t < t_end:
        if n_ev + 2 > max_events:
            return 1, out, events, n_ev
        if s == 0:
            tr, s_new, j_new = release_time(t, x, t_end, times, torques, edges, tk_a, tk_k, h_a, h_k)
            t1 = min(tr, t_end)
            while k < ns and (samples[k] < t1 or (t1 >= t_end and samples[k] <= t_end)):
                out[k, 0] = x
                out[k, 1] = 0.0
                out[k, 2] = 0.0
                out[k, 3] = 0.0
                k += 1
            if tr >= t_end:
                t = t_end
                break
            t = tr
            s = s_new
            j = j_new
            v = 0.0
            events, n_ev = _record(events, n_ev, t, EV_RELEASE, x, j)
            continue

        T0, F1, t_knot = forcing_at(t, times, torques)
        K = tk_k[j] + s * h_k[j]
        Ce = C + c_s * tk_k[j]
        F0 = T0 - tk_a[j] - s * h_a[j]
        c = segment_coefficients(J, Ce, K, F0, F1, x, v, k_zero)
        t_lim = min(t_knot, t_end)
        tau_lim = t_lim - t
        tau_v = first_zero(c, 1, 0.0, tau_lim, work, s)
        tau_c = min(tau_v, tau_lim)
        # stage transition in the direction of motion (θ is monotone until the reversal)
        tau_e = math.inf
        edge = 0.0
        if s > 0 and j < n_edges:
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
        xn = evaluate_derivative(c, 0, tau)
        vn = evaluate_derivative(c, 1, tau)
        if kind == 0:
            t = t_lim
            x = xn
            v = vn
            T0, F1, t_knot = forcing_at(t, times, torques)
            if about_to_reverse(x, v, s, j, T0, J, C, c_s, tk_a, tk_k, h_a, h_k):
                v = 0.0
                T0, F1, t_knot = forcing_at(t, times, torques)
                s, j = rest_decision(x, T0, edges, tk_a, tk_k, h_a, h_k)
                if s == 0:
                    events, n_ev = _record(events, n_ev, t, EV_STICK, x, j)
            continue
        t = t1
        if kind == EV_STAGE:
            x = edge
            v = vn
            j_old = j
            j = j + s
            events, n_ev = _record(events, n_ev, t, EV_STAGE, x, j)
            T0, F1, t_knot = forcing_at(t, times, torques)
            if about_to_reverse(x, v, s, j, T0, J, C, c_s, tk_a, tk_k, h_a, h_k):
                v = 0.0
                s, j = rest_decision(x, T0, edges, tk_a, tk_k, h_a, h_k)
            elif trapped_on_edge(x, v, s, j, j_old, T0, J, snap, tk_a, tk_k, h_a, h_k):
                v = 0.0
                s = 0
                j = np.searchsorted(edges, x, side="right")
            if s == 0:
                events, n_ev = _record(events, n_ev, t, EV_STICK, x, j)
        else:  # velocity reversal
            x = xn
            v = 0.0
            T0, F1, t_knot = forcing_at(t, times, torques)
            s_new, j = rest_decision(x, T0, edges, tk_a, tk_k, h_a, h_k)
            events, n_ev = _record(events, n_ev, t, EV_REVERSAL if s_new != 0 else EV_STICK, x, j)
            s = s_new
    while k < ns:  # samples at exactly t_end after a stick
        out[k, 0] = x
        out[k, 1] = v
        out[k, 2] = 0.0
        out[k, 3] = s
        k += 1
    return 0, out, events, n_ev


def run(model, samples, t_end, snap=1e-12, max_events=1_000_000):
    """Solve a :class:`designcalc.sdof.SdofStepModel` exactly; see :func:`solve`.

    Returns
    -------
    (out, events) : (ndarray (n, 4), ndarray (m, 4))
        Samples of θ [rad], θ̇ [rad/s], θ̈ [rad/s²], slip state; events (time, kind, θ, segment).
    """
    from ..errors import SimulationError

    seg = model.damper.segments
    x0, v0 = model.initial_state()
    k_ref = max(float(np.max(np.abs(seg.tk_k))), 1.0)
    # A segment stiffness K is treated as zero when its period is so long that over the whole
    # run ω·t_end < 1e-4: neglecting it errs by ~(ω t)²/2 < 1e-8 of the motion, while keeping it
    # would cancel a particular solution F0/K against the homogeneous part (rounding ~eps/(ωt)²).
    k_zero = max(1e-12 * k_ref, float(model.inertia) * (1e-4 / max(float(t_end), 1e-12)) ** 2)
    status, out, events, n_ev = solve(
        float(model.inertia), float(model.damping), float(model.damper.stage_damping),
        seg.edges, seg.tk_a, seg.tk_k, seg.h_a + model.coulomb_torque, seg.h_k,
        model.excitation.times, model.excitation.torques, float(x0), float(v0), float(t_end),
        np.ascontiguousarray(samples, dtype=float), k_zero, snap, max_events)
    if status != 0:
        raise SimulationError(f"more than {max_events} events before t = {t_end} s; "
                              "the motion chatters (check friction at preload angles)")
    return out, events[:n_ev].copy()
