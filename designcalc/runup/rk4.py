"""Fast fixed-grid RK4 integrator of the segmented start-up equation with located events.

Solves (see :mod:`designcalc.runup.model`)

    m x'' + c x' + k_j x + a_j + s (h_a,j + h_k,j x) = g_m + g_a cos(w0 t + q t²)       (S)

on the uniform grid t_i = i·dt, with the classical 4th-order Runge–Kutta step.  The right-hand
side is smooth inside a segment, so the RK4 order holds between events; the events are

* a stage change: x reaches an edge of the segment table (located by an Illinois root search on
  the RK4 map y(τ) of the partial step, so the located state is consistent with the integrator);
* a velocity reversal in a segment with friction (h_j > 0): at θ' = 0 the rest decision (left and
  right limits of the restoring torque at preload edges) says reverse or stick;
* a release from stick: the forcing leaves the stick band (bisection on the analytic forcing);
* a vanishing bounce on a preload edge (an accumulation of events in finite time): stick on the
  edge once the excursion would be below ``snap``.

After an event the integration restarts from the event with a partial step to the next grid
point, so the output stays on the uniform grid.  The nonlinear memory (slip direction s, segment
j) is explicit loop state; what happens at each event (rest decision, release direction, stage
change, reversal, the event record) is decided by the shared event core
(:mod:`designcalc.sdof.events`), the same functions the exact step solver and the references use.

Accuracy (tolerance rationale): for a lightly damped oscillator the RK4 amplitude error per step
is h⁶/144 (|R(ih)| = 1 − h⁶/144 + …, h = ω dt), and amplitude errors decay as e^{−ζt}, so the
relative error of Emax is ≈ (h⁶/144)/(ζ h) = h⁵/(144 ζ).  With 60 steps per shortest period
(h = 0.105) and ζ = 0.01 this is 9e-6; tests compare with the adaptive reference
(:func:`designcalc.sdof.reference.integrate_events`).

Limitations: an excursion into a neighbouring segment that starts and ends within one step (a
dwell shorter than dt) is not seen; with ≥ 60 steps per period this only happens for bounces of
vanishing amplitude, which the snap rule handles.

The functions use only floats, ints and NumPy arrays; they are compiled with numba when it is
available (:mod:`designcalc._jit`) and otherwise run as plain Python with identical arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import COMPILED as NUMBA  # noqa: F401  (re-exported: is the kernel compiled?)
from .._jit import njit
from ..sdof.events import (EV_RELEASE, EV_REVERSAL, EV_STAGE, EV_STICK, EVENT_NAMES,  # noqa: F401
                           after_reversal, after_stage_change, record, release_direction, rest_decision,
                           stick_band)


@njit(inline="always")
def _force(t, chirp):
    gm, ga, w0, q = chirp
    return gm + ga * math.cos(w0 * t + q * t * t)


@njit(inline="always")
def _acc(t, x, v, rig, seg, chirp):
    """x'' of (S) on one segment: rig = (m, c), seg = (k_j, a_j, s, h_a,j, h_k,j)."""
    m, c = rig[0], rig[1]
    kj, aj, s, ha, hk = seg
    return (_force(t, chirp) - c * v - kj * x - aj - s * (ha + hk * x)) / m


@njit
def _rk4(t, x, v, tau, rig, seg, chirp):
    """One classical RK4 step of size tau from (t, x, v); returns (x, v)."""
    h2 = 0.5 * tau
    k1x = v
    k1v = _acc(t, x, v, rig, seg, chirp)
    k2x = v + h2 * k1v
    k2v = _acc(t + h2, x + h2 * k1x, v + h2 * k1v, rig, seg, chirp)
    k3x = v + h2 * k2v
    k3v = _acc(t + h2, x + h2 * k2x, v + h2 * k2v, rig, seg, chirp)
    k4x = v + tau * k3v
    k4v = _acc(t + tau, x + tau * k3x, v + tau * k3v, rig, seg, chirp)
    xn = x + tau / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
    vn = v + tau / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return xn, vn


@njit
def _g(kind, edge, s, x, v):
    """Event function: kind 0 = x − edge, kind 1 = s·v."""
    if kind == 0:
        return x - edge
    return s * v


@njit
def _locate(t, x, v, tau_max, kind, edge, sgn_in, rig, seg, chirp):
    """Root τ in (0, tau_max] of the event function along the RK4 map, when it has the 'inside'
    sign ``sgn_in`` just after τ = 0 and the opposite sign at tau_max (Illinois method)."""
    s = seg[2]
    xb, vb = _rk4(t, x, v, tau_max, rig, seg, chirp)
    gb = _g(kind, edge, s, xb, vb)
    ta = 0.0
    ga_ = _g(kind, edge, s, x, v)
    if ga_ * sgn_in <= 0.0:  # starts on the surface: find a point strictly inside
        found = False
        tt = 0.5 * tau_max
        for _ in range(60):
            xi, vi = _rk4(t, x, v, tt, rig, seg, chirp)
            gi = _g(kind, edge, s, xi, vi)
            if gi * sgn_in > 0.0:
                ta = tt
                ga_ = gi
                found = True
                break
            tb_try = tt
            tt *= 0.5
            if gi * sgn_in < 0.0:  # crossed already before tt: tighten the far bracket
                tau_max = tb_try
                gb = gi
        if not found:
            return 0.0
    tb = tau_max
    side = 0
    for _ in range(100):
        tm = (ta * gb - tb * ga_) / (gb - ga_)
        if not (ta < tm < tb):
            tm = 0.5 * (ta + tb)
        xm, vm = _rk4(t, x, v, tm, rig, seg, chirp)
        gm_ = _g(kind, edge, s, xm, vm)
        if gm_ * sgn_in > 0.0:
            ta = tm
            ga_ = gm_
            if side == -1:
                gb *= 0.5
            side = -1
        else:
            tb = tm
            gb = gm_
            if side == 1:
                ga_ *= 0.5
            side = 1
        if tb - ta <= 1e-15 * (1.0 + t) + 1e-14 * tau_max or gm_ == 0.0:
            break
    return tb


@njit
def _bisect_release(t0, t1, level, chirp):
    """Time in (t0, t1] where F crosses ``level`` (F − level changes sign), by bisection."""
    f0 = _force(t0, chirp) - level
    lo, hi = t0, t1
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        fm = _force(mid, chirp) - level
        if fm * f0 > 0.0:
            lo = mid
        else:
            hi = mid
    return hi


@njit
def _keep(out, r, x, v, s, j):
    out[r, 0] = x
    out[r, 1] = v
    out[r, 2] = s
    out[r, 3] = j


@njit
def integrate_chirp(rig, table, chirp, start, grid, max_events, record_events):
    """Integrate (S) from t = 0 to ``t_end`` on ``n_steps`` equal steps.

    Parameters
    ----------
    rig : tuple of float
        (m [kg·m² or -], c [N·m·s/rad or -], snap [rad or -]): inertia, viscous coefficient and
        the preload-bounce excursion below which the inertia sticks on the edge.
    table : tuple of ndarray
        (edges, tk_a, tk_k, h_a, h_k): the damper's segment table
        (:class:`designcalc.elements.damper.SegmentTable`).
    chirp : tuple of float
        (g_m, g_a, w0, q): forcing g_m + g_a cos(w0 t + q t²), mean [-], amplitude [-], start
        frequency [rad/time], q = ±ᾱ/2 [rad/time²].
    start : tuple of float
        (x(0), x'(0), t_end).
    grid : tuple of int
        (n_steps, decimation): dt = t_end/n_steps; every ``decimation``-th grid point is kept.
    max_events : int
        Abort (status 1) when more events than this occur.
    record_events : bool
        Store the events (time, kind, x, segment after); otherwise only count them.

    Returns
    -------
    tuple
        (status, out, events, n_events): ``out`` (n_out, 4) holds x, v, s, j at the kept grid
        points t = i·decimation·dt; status 0 = success, 1 = too many events.
    """
    m, c, snap = rig
    edges, tk_a, tk_k, h_a, h_k = table
    x0, v0, t_end = start
    n_steps, decimation = grid
    mc = (m, c)
    dt = t_end / n_steps
    n_out = n_steps // decimation + 1
    out = np.zeros((n_out, 4))
    events = np.empty((64 if record_events else 1, 4))
    n_ev = 0
    n_edges = edges.shape[0]
    t = 0.0
    x = x0
    v = v0
    if v > 0.0:
        s = 1
        j = np.searchsorted(edges, x, side="right")
    elif v < 0.0:
        s = -1
        j = np.searchsorted(edges, x, side="left")
    else:
        s, j = rest_decision(x, _force(0.0, chirp), edges, tk_a, tk_k, h_a, h_k)
    i = 0  # index of the last grid point reached
    _keep(out, 0, x, v, s, j)
    while i < n_steps:
        if n_ev > max_events:
            return 1, out, events, n_ev
        t_next = (i + 1) * dt
        kind = 0
        if s == 0:
            lower, upper = stick_band(x, edges, tk_a, tk_k, h_a, h_k)
            Fn = _force(t_next, chirp)
            if lower <= Fn <= upper:
                t = t_next
                v = 0.0
            else:
                level = upper if Fn > upper else lower
                excess = 1.0 if Fn > upper else -1.0
                t = _bisect_release(t, t_next, level, chirp)
                s, j = release_direction(x, _force(t, chirp), excess, edges, tk_a, tk_k, h_a, h_k)
                if record_events:
                    events, n_ev = record(events, n_ev, t, EV_RELEASE, x, j)
                else:
                    n_ev += 1
                if t >= t_next:
                    t = t_next
                else:
                    continue
        else:
            tau = t_next - t
            seg = (tk_k[j], tk_a[j], float(s), h_a[j], h_k[j])
            xn, vn = _rk4(t, x, v, tau, mc, seg, chirp)
            tau_ev = math.inf
            friction = h_a[j] > 0.0 or h_k[j] != 0.0
            # stage change upwards / downwards
            if j < n_edges and xn > edges[j]:
                te = _locate(t, x, v, tau, 0, edges[j], -1.0, mc, seg, chirp)
                if te < tau_ev:
                    tau_ev = te
                    kind = 1
            if j > 0 and xn < edges[j - 1]:
                te = _locate(t, x, v, tau, 0, edges[j - 1], 1.0, mc, seg, chirp)
                if te < tau_ev:
                    tau_ev = te
                    kind = -1
            if friction and s * vn < 0.0:
                te = _locate(t, x, v, tau, 1, 0.0, 1.0, mc, seg, chirp)
                if te < tau_ev:
                    tau_ev = te
                    kind = 2
            if kind == 0:
                t = t_next
                x = xn
                v = vn
                if not friction:  # a velocity zero without friction is not an event
                    if v > 0.0:
                        s = 1
                    elif v < 0.0:
                        s = -1
            else:
                xe, ve = _rk4(t, x, v, tau_ev, mc, seg, chirp)
                t = t + tau_ev
                Fe = _force(t, chirp)
                if kind == 2:
                    x = xe
                    v = 0.0
                    s, j, ev_kind = after_reversal(x, Fe, edges, tk_a, tk_k, h_a, h_k)
                    if record_events:
                        events, n_ev = record(events, n_ev, t, ev_kind, x, j)
                    else:
                        n_ev += 1
                else:
                    d = 1 if kind == 1 else -1
                    x = edges[j] if d > 0 else edges[j - 1]
                    if record_events:
                        events, n_ev = record(events, n_ev, t, EV_STAGE, x, j + d)
                    else:
                        n_ev += 1
                    v, s, j = after_stage_change(x, ve, d, j, Fe, m, c, 0.0, snap, edges, tk_a, tk_k,
                                                 h_a, h_k)
                    if s == 0:
                        if record_events:
                            events, n_ev = record(events, n_ev, t, EV_STICK, x, j)
                        else:
                            n_ev += 1
                if t < t_next:
                    continue
                t = t_next
        i += 1
        if i % decimation == 0:
            _keep(out, i // decimation, x, v, s, j)
    return 0, out, events, n_ev
