"""Fast fixed-grid RK4 integrator of the segmented start-up equation with located events.

Solves (see :mod:`designcalc.runup.model`)

    m x'' + c x' + k_j x + a_j + s h_j = g_m + g_a cos(w0 t + q t²)                    (S)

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
j) is explicit loop state.

Accuracy (tolerance rationale): for a lightly damped oscillator the RK4 amplitude error per step
is h⁶/144 (|R(ih)| = 1 − h⁶/144 + …, h = ω dt), and amplitude errors decay as e^{−ζt}, so the
relative error of Emax is ≈ (h⁶/144)/(ζ h) = h⁵/(144 ζ).  With 60 steps per shortest period
(h = 0.105) and ζ = 0.01 this is 9e-6; tests compare with the adaptive reference
(:mod:`designcalc.runup.integrate`).

Limitations: an excursion into a neighbouring segment that starts and ends within one step (a
dwell shorter than dt) is not seen; with ≥ 60 steps per period this only happens for bounces of
vanishing amplitude, which the snap rule handles.

The functions use only floats, ints and NumPy arrays; they are compiled with numba when it is
available (``NUMBA = True``) and otherwise run as plain Python with identical arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

EV_STAGE = 1
EV_REVERSAL = 2
EV_STICK = 3
EV_RELEASE = 4
EVENT_NAMES = {EV_STAGE: "stage", EV_REVERSAL: "reversal", EV_STICK: "stick", EV_RELEASE: "release"}


def _force(t, gm, ga, w0, q):
    return gm + ga * math.cos(w0 * t + q * t * t)


def _acc(t, x, v, m, c, kj, aj, sh, gm, ga, w0, q):
    return (_force(t, gm, ga, w0, q) - c * v - kj * x - aj - sh) / m


def _rk4(t, x, v, tau, m, c, kj, aj, sh, gm, ga, w0, q):
    """One classical RK4 step of size tau from (t, x, v); returns (x, v)."""
    h2 = 0.5 * tau
    k1x = v
    k1v = _acc(t, x, v, m, c, kj, aj, sh, gm, ga, w0, q)
    k2x = v + h2 * k1v
    k2v = _acc(t + h2, x + h2 * k1x, v + h2 * k1v, m, c, kj, aj, sh, gm, ga, w0, q)
    k3x = v + h2 * k2v
    k3v = _acc(t + h2, x + h2 * k2x, v + h2 * k2v, m, c, kj, aj, sh, gm, ga, w0, q)
    k4x = v + tau * k3v
    k4v = _acc(t + tau, x + tau * k3x, v + tau * k3v, m, c, kj, aj, sh, gm, ga, w0, q)
    xn = x + tau / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
    vn = v + tau / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return xn, vn


def _g(kind, edge, s, x, v):
    """Event function: kind 0 = x − edge, kind 1 = s·v."""
    if kind == 0:
        return x - edge
    return s * v


def _locate(t, x, v, tau_max, kind, edge, sgn_in, m, c, kj, aj, sh, s, gm, ga, w0, q):
    """Root τ in (0, tau_max] of the event function along the RK4 map, when it has the 'inside'
    sign ``sgn_in`` just after τ = 0 and the opposite sign at tau_max (Illinois method)."""
    xb, vb = _rk4(t, x, v, tau_max, m, c, kj, aj, sh, gm, ga, w0, q)
    gb = _g(kind, edge, s, xb, vb)
    ta = 0.0
    ga_ = _g(kind, edge, s, x, v)
    if ga_ * sgn_in <= 0.0:  # starts on the surface: find a point strictly inside
        found = False
        tt = 0.5 * tau_max
        for _ in range(60):
            xi, vi = _rk4(t, x, v, tt, m, c, kj, aj, sh, gm, ga, w0, q)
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
        xm, vm = _rk4(t, x, v, tm, m, c, kj, aj, sh, gm, ga, w0, q)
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


def rest_decision(x, F, edges, k, a, h):
    """Motion from rest at angle x under forcing F: (+1, segment) up, (−1, segment) down or
    (0, segment) stick, with the left and right limits of k x + a ± h at an edge (preload)."""
    jr = np.searchsorted(edges, x, side="right")
    jl = np.searchsorted(edges, x, side="left")
    up = F - (k[jr] * x + a[jr]) - h[jr]
    if up > 0.0:
        return 1, jr
    down = F - (k[jl] * x + a[jl]) + h[jl]
    if down < 0.0:
        return -1, jl
    return 0, jr


def _band(x, edges, k, a, h):
    jr = np.searchsorted(edges, x, side="right")
    jl = np.searchsorted(edges, x, side="left")
    return k[jl] * x + a[jl] - h[jl], k[jr] * x + a[jr] + h[jr]


def _bisect_release(t0, t1, level, gm, ga, w0, q):
    """Time in (t0, t1] where F crosses ``level`` (F − level changes sign), by bisection."""
    f0 = _force(t0, gm, ga, w0, q) - level
    lo, hi = t0, t1
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        fm = _force(mid, gm, ga, w0, q) - level
        if fm * f0 > 0.0:
            lo = mid
        else:
            hi = mid
    return hi


def _grow(arr, n_needed):
    if n_needed <= arr.shape[0]:
        return arr
    new = np.empty((max(2 * arr.shape[0], n_needed), arr.shape[1]))
    new[: arr.shape[0]] = arr
    return new


def _record(events, n_ev, t, kind, x, j):
    """Store event number ``n_ev`` (1-based): time, kind, angle, segment after; grows the array."""
    events = _grow(events, n_ev)
    events[n_ev - 1, 0] = t
    events[n_ev - 1, 1] = kind
    events[n_ev - 1, 2] = x
    events[n_ev - 1, 3] = j
    return events


def integrate_chirp(m, c, edges, k, a, h, gm, ga, w0, q, x0, v0, t_end, n_steps, decimation,
                    snap, max_events, record_events):
    """Integrate (S) from t = 0 to ``t_end`` on ``n_steps`` equal steps.

    Parameters
    ----------
    m, c : float
        Inertia [kg·m² or -] and viscous coefficient [N·m·s/rad or -].
    edges, k, a, h : ndarray
        Segment table (:class:`designcalc.runup.model.Segments`).
    gm, ga, w0, q : float
        Forcing g_m + g_a cos(w0 t + q t²): mean [-], amplitude [-], start frequency [rad/time],
        q = ±ᾱ/2 [rad/time²].
    x0, v0 : float
        Initial state.
    t_end : float
        End time.
    n_steps : int
        Number of grid steps (dt = t_end/n_steps).
    decimation : int
        Keep every ``decimation``-th grid point in the output.
    snap : float
        Preload-bounce excursion below which the inertia sticks on the edge.
    max_events : int
        Abort (status 1) when more events than this occur.
    record_events : bool
        Store the events (time, kind, x, segment after); otherwise only count them.

    Returns
    -------
    tuple
        (status, out, events, n_events, emax_raw): ``out`` (n_out, 4) holds x, v, s, j at the
        kept grid points t = i·decimation·dt; status 0 = success, 1 = too many events.
    """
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
        s, j = rest_decision(x, _force(0.0, gm, ga, w0, q), edges, k, a, h)
    i = 0  # index of the last grid point reached
    out[0, 0] = x
    out[0, 1] = v
    out[0, 2] = s
    out[0, 3] = j
    while i < n_steps:
        if n_ev > max_events:
            return 1, out, events, n_ev
        t_next = (i + 1) * dt
        kind = 0
        if s == 0:
            lower, upper = _band(x, edges, k, a, h)
            Fn = _force(t_next, gm, ga, w0, q)
            if lower <= Fn <= upper:
                t = t_next
                v = 0.0
            else:
                level = upper if Fn > upper else lower
                tr = _bisect_release(t, t_next, level, gm, ga, w0, q)
                t = tr
                s, j = rest_decision(x, _force(t, gm, ga, w0, q), edges, k, a, h)
                if s == 0:  # numerically still in the band at the located time: go on
                    s = 1 if Fn > upper else -1
                    if s > 0:
                        j = np.searchsorted(edges, x, side="right")
                    else:
                        j = np.searchsorted(edges, x, side="left")
                n_ev += 1
                if record_events:
                    events = _record(events, n_ev, t, EV_RELEASE, x, j)
                if t >= t_next:
                    t = t_next
                else:
                    continue
        else:
            tau = t_next - t
            kj = k[j]
            aj = a[j]
            sh = s * h[j]
            xn, vn = _rk4(t, x, v, tau, m, c, kj, aj, sh, gm, ga, w0, q)
            tau_ev = math.inf
            # stage change upwards / downwards
            if j < n_edges and xn > edges[j]:
                te = _locate(t, x, v, tau, 0, edges[j], -1.0, m, c, kj, aj, sh, s, gm, ga, w0, q)
                if te < tau_ev:
                    tau_ev = te
                    kind = 1
            if j > 0 and xn < edges[j - 1]:
                te = _locate(t, x, v, tau, 0, edges[j - 1], 1.0, m, c, kj, aj, sh, s, gm, ga, w0, q)
                if te < tau_ev:
                    tau_ev = te
                    kind = -1
            if h[j] > 0.0 and s * vn < 0.0:
                te = _locate(t, x, v, tau, 1, 0.0, 1.0, m, c, kj, aj, sh, s, gm, ga, w0, q)
                if te < tau_ev:
                    tau_ev = te
                    kind = 2
            if kind == 0:
                t = t_next
                x = xn
                v = vn
                if h[j] == 0.0:
                    if v > 0.0:
                        s = 1
                    elif v < 0.0:
                        s = -1
            else:
                xe, ve = _rk4(t, x, v, tau_ev, m, c, kj, aj, sh, gm, ga, w0, q)
                t = t + tau_ev
                Fe = _force(t, gm, ga, w0, q)
                n_ev += 1
                if kind == 2:
                    x = xe
                    v = 0.0
                    s, j = rest_decision(x, Fe, edges, k, a, h)
                    ev_kind = EV_REVERSAL if s != 0 else EV_STICK
                else:
                    d = 1 if kind == 1 else -1
                    x = edges[j] if d > 0 else edges[j - 1]
                    v = ve
                    j_old = j
                    j = j + d
                    ev_kind = EV_STAGE
                    if d * v <= 0.0:
                        v = 0.0
                        s, j = rest_decision(x, Fe, edges, k, a, h)
                    else:
                        s = d
                        f_new = Fe - (k[j] * x + a[j]) - d * h[j]
                        f_back = Fe - (k[j_old] * x + a[j_old]) + d * h[j_old]
                        if d * f_new < 0.0 and d * f_back > 0.0 and m * v * v < 2.0 * snap * abs(f_new):
                            v = 0.0
                            s = 0
                            j = np.searchsorted(edges, x, side="right")
                            ev_kind = EV_STICK
                if record_events:
                    events = _record(events, n_ev, t, ev_kind, x, j)
                if t < t_next:
                    continue
                t = t_next
        i += 1
        if i % decimation == 0:
            r = i // decimation
            out[r, 0] = x
            out[r, 1] = v
            out[r, 2] = s
            out[r, 3] = j
    return 0, out, events, n_ev


NUMBA = False
try:  # pragma: no cover - depends on the environment
    import numba

    _force = numba.njit(cache=True, inline="always")(_force)
    _acc = numba.njit(cache=True, inline="always")(_acc)
    _rk4 = numba.njit(cache=True)(_rk4)
    _g = numba.njit(cache=True)(_g)
    _locate = numba.njit(cache=True)(_locate)
    rest_decision = numba.njit(cache=True)(rest_decision)
    _band = numba.njit(cache=True)(_band)
    _bisect_release = numba.njit(cache=True)(_bisect_release)
    _grow = numba.njit(cache=True)(_grow)
    _record = numba.njit(cache=True)(_record)
    integrate_chirp = numba.njit(cache=True)(integrate_chirp)
    NUMBA = True
except ImportError:  # plain Python fallback, identical arithmetic
    pass
