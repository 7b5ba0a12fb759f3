"""Fast fixed-grid RK4 integrator of the segmented start-up equation with located events.

Solves (see :mod:`designcalc.runup.model`)

    m x'' + c x' + k_j x + a_j + s (h_a,j + h_k,j x) = g_m + g_a cos(w0 t + q t²)       (S)

on the uniform grid t_i = i·dt, with the classical 4th-order Runge–Kutta step.  The right-hand
side is smooth inside a segment, so the RK4 order holds between events; the events are

* a stage change: x reaches an edge of the segment table (located as a root of the event
  function along the RK4 map y(τ) of the partial step, so the located state is consistent with
  the integrator: :func:`_locate`, safeguarded Newton from the root of the cubic Hermite
  interpolant through both ends of the step, about two RK4 evaluations per event);
* a velocity reversal in a segment with friction (h_j > 0): at θ' = 0 the rest decision (left and
  right limits of the restoring torque at preload edges) says reverse or stick;
* a release from stick: the forcing leaves the stick band (bisection on the analytic forcing);
* a vanishing bounce on a preload edge (an accumulation of events in finite time): stick on the
  edge once the excursion would be below ``snap``.

After an event the integration restarts from the event with a partial step to the next grid
point, so the output stays on the uniform grid.

Cost per grid step (the common case, no event): on a segment (S) is linear, so the RK4 step of
size dt is an affine map of (x, v) and the forcing values at the start, middle and end of the
step (:func:`_rk4_affine`, the same step written out: coefficients computed once per segment
and slip direction), and the forcing on the half grid comes from the exact phasor recurrence
of the chirp (:func:`_advance`, recomputed exactly every :data:`ANCHOR` half steps), so a step
needs no cosine.  Both differ from the stage-by-stage evaluation by rounding only (1e-13
relative over a record).  The nonlinear memory (slip direction s, segment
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
def _acc_f(f, x, v, rig, seg):
    """x'' of (S) on one segment under the forcing value f: rig = (m, c),
    seg = (k_j, a_j, s, h_a,j, h_k,j)."""
    m, c = rig[0], rig[1]
    kj, aj, s, ha, hk = seg
    return (f - c * v - kj * x - aj - s * (ha + hk * x)) / m


@njit
def _rk4_f(x, v, tau, rig, seg, f0, fh, f1):
    """One classical RK4 step (Kutta 1901; Hairer, Nørsett & Wanner, *Solving Ordinary
    Differential Equations I*, 2nd ed., §II.1, Table 1.2) of size tau from (x, v), with the
    forcing values f0, fh, f1 at the start, middle and end of the step; returns (x, v)."""
    h2 = 0.5 * tau
    k1x = v
    k1v = _acc_f(f0, x, v, rig, seg)
    k2x = v + h2 * k1v
    k2v = _acc_f(fh, x + h2 * k1x, v + h2 * k1v, rig, seg)
    k3x = v + h2 * k2v
    k3v = _acc_f(fh, x + h2 * k2x, v + h2 * k2v, rig, seg)
    k4x = v + tau * k3v
    k4v = _acc_f(f1, x + tau * k3x, v + tau * k3v, rig, seg)
    xn = x + tau / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
    vn = v + tau / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return xn, vn


@njit
def _rk4_affine(tau, rig, seg):
    """The classical RK4 step of size tau on one segment as an affine map.

    On a segment the right-hand side of (S) is linear, y' = J y + e₂ u(t)/m with y = (x, v),
    J = [[0, 1], [−κ, −γ]], κ = (k_j + s h_k,j)/m, γ = c/m and u = F(t) − a_j − s h_a,j.  Expanding
    the four stages of :func:`_rk4_f` gives exactly (A = τJ)

        y⁺ = R(A) y + τ/6 · [(I + A + A²/2 + A³/4) e₂ u₀ + (4I + 2A + A²/2) e₂ u_h + e₂ u₁] / m,

    R(A) = I + A + A²/2 + A³/6 + A⁴/24, the stability polynomial of RK4 (Hairer & Wanner,
    *Solving Ordinary Differential Equations II*, 2nd ed., §IV.2, Eq. 2.3), with u₀, u_h, u₁ at
    the start, middle and end of the step.  The x component does not depend on u₁.

    Returns
    -------
    tuple of float
        (p00, p01, p10, p11, w0x, whx, w0v, whv, w1v, cx, cv):
        x⁺ = p00 x + p01 v + w0x F₀ + whx F_h + cx,
        v⁺ = p10 x + p11 v + w0v F₀ + whv F_h + w1v F₁ + cv (F the forcing values [-]).
    """
    m, c = rig[0], rig[1]
    kj, aj, s, ha, hk = seg
    kap = (kj + s * hk) / m
    gam = c / m
    # A = τ J
    a01 = tau
    a10 = -tau * kap
    a11 = -tau * gam
    # A² = A·A, A³, A⁴ (a00 = 0)
    b00 = a01 * a10
    b01 = a01 * a11
    b10 = a11 * a10
    b11 = a10 * a01 + a11 * a11
    c00 = b01 * a10
    c01 = b00 * a01 + b01 * a11
    c10 = b11 * a10
    c11 = b10 * a01 + b11 * a11
    d00 = c01 * a10
    d01 = c00 * a01 + c01 * a11
    d10 = c11 * a10
    d11 = c10 * a01 + c11 * a11
    p00 = 1.0 + b00 / 2.0 + c00 / 6.0 + d00 / 24.0
    p01 = a01 + b01 / 2.0 + c01 / 6.0 + d01 / 24.0
    p10 = a10 + b10 / 2.0 + c10 / 6.0 + d10 / 24.0
    p11 = 1.0 + a11 + b11 / 2.0 + c11 / 6.0 + d11 / 24.0
    f = tau / (6.0 * m)
    w0x = f * (a01 + b01 / 2.0 + c01 / 4.0)
    w0v = f * (1.0 + a11 + b11 / 2.0 + c11 / 4.0)
    whx = f * (2.0 * a01 + b01 / 2.0)
    whv = f * (4.0 + 2.0 * a11 + b11 / 2.0)
    w1v = f
    ue = aj + s * ha
    cx = -(w0x + whx) * ue
    cv = -(w0v + whv + w1v) * ue
    return p00, p01, p10, p11, w0x, whx, w0v, whv, w1v, cx, cv


#: the forcing phasor is recomputed exactly every this many half steps (see :func:`_phasor`)
ANCHOR = 64


@njit
def _phasor(k, dh, chirp):
    """exp(iφ) at t = k·dh and exp(i(φ((k+1)dh) − φ(k·dh))) of the chirp phase φ = w0 t + q t²
    (as (cos, sin, cos, sin)); between anchors the half-grid phasors follow the exact recurrence
    z_{k+1} = z_k μ_k, μ_{k+1} = μ_k exp(2iq·dh²) (angle addition, Press et al., *Numerical
    Recipes*, 3rd ed., §5.4)."""
    w0, q = chirp[2], chirp[3]
    t = k * dh
    ph = w0 * t + q * t * t
    dph = dh * (w0 + q * dh * (2.0 * k + 1.0))
    return math.cos(ph), math.sin(ph), math.cos(dph), math.sin(dph)


@njit
def _g(kind, edge, s, x, v):
    """Event function: kind 0 = x − edge, kind 1 = s·v."""
    if kind == 0:
        return x - edge
    return s * v


@njit
def _dg(kind, s, v, a):
    """Rate of the event function along the motion: kind 0 → x' = v, kind 1 → s·v' = s·a."""
    if kind == 0:
        return v
    return s * a


@njit
def _hermite_root(ga_, da, gb, db, h):
    """Root σ ∈ (0, 1) of the cubic Hermite interpolant of g on a step of length h with the
    values ga_, gb and the slopes da, db [per unit time] at its ends (opposite signs of ga_, gb;
    Hermite basis h00 = 2σ³ − 3σ² + 1, h10 = σ³ − 2σ² + σ, h01 = −2σ³ + 3σ², h11 = σ³ − σ²,
    Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., §II.6):
    Newton from the regula-falsi point, which is kept when Newton leaves (0, 1)."""
    s0 = ga_ / (ga_ - gb)
    sg = s0
    for _ in range(8):
        s2 = sg * sg
        s3 = s2 * sg
        p = ((2.0 * s3 - 3.0 * s2 + 1.0) * ga_ + (s3 - 2.0 * s2 + sg) * h * da
             + (-2.0 * s3 + 3.0 * s2) * gb + (s3 - s2) * h * db)
        dp = ((6.0 * s2 - 6.0 * sg) * ga_ + (3.0 * s2 - 4.0 * sg + 1.0) * h * da
              + (-6.0 * s2 + 6.0 * sg) * gb + (3.0 * s2 - 2.0 * sg) * h * db)
        if dp == 0.0 or not math.isfinite(dp):
            return s0
        step = p / dp
        sg -= step
        if not (0.0 < sg < 1.0):
            return s0
        if abs(step) < 1e-13:
            break
    return sg


@njit
def _locate(t, x, v, tau_max, kind, edge, sgn_in, rig, seg, chirp, f0, xb, vb, fb):
    """Root τ in (0, tau_max] of the event function along the RK4 map y(τ) of the partial step
    from (t, x, v), when it has the 'inside' sign ``sgn_in`` just after τ = 0 and the opposite
    sign at tau_max, where the step gave (xb, vb); f0, fb are the forcing values at t and
    t + tau_max.

    Safeguarded Newton iteration (Press et al., *Numerical Recipes*, 3rd ed., §9.4) started at
    the root of the cubic Hermite interpolant of the event function through both ends of the
    step; the slope is the rate of the event function at the iterate (x' = v, v' = a), which is
    the τ-derivative of the RK4 map to O(τ⁴); an iterate leaving the bracket is replaced by
    bisection.  Stops when the Newton correction or the bracket is below
    1e-15·(1 + t) + 1e-14·tau_max.

    Returns
    -------
    tuple of float
        (τ, x(τ), v(τ), F(t + τ)): the located time and the RK4 state and forcing there.
    """
    s = seg[2]
    tol = 1e-15 * (1.0 + t) + 1e-14 * tau_max
    gb = _g(kind, edge, s, xb, vb)
    if gb * sgn_in > 0.0:  # the step and the map disagree by rounding: the crossing is at the end
        return tau_max, xb, vb, fb
    db = _dg(kind, s, vb, _acc_f(fb, xb, vb, rig, seg))
    ta = 0.0
    ga_ = _g(kind, edge, s, x, v)
    da = _dg(kind, s, v, _acc_f(f0, x, v, rig, seg))
    tb = tau_max
    xe, ve, fe = xb, vb, fb  # state at tb
    if ga_ * sgn_in <= 0.0:  # starts on the surface: find a point strictly inside
        found = False
        tt = 0.5 * tau_max
        for _ in range(60):
            fi = _force(t + tt, chirp)
            xi, vi = _rk4_f(x, v, tt, rig, seg, f0, _force(t + 0.5 * tt, chirp), fi)
            gi = _g(kind, edge, s, xi, vi)
            if gi * sgn_in > 0.0:
                ta = tt
                ga_ = gi
                da = _dg(kind, s, vi, _acc_f(fi, xi, vi, rig, seg))
                found = True
                break
            if gi * sgn_in < 0.0:  # crossed already before tt: tighten the far bracket
                tb = tt
                gb = gi
                db = _dg(kind, s, vi, _acc_f(fi, xi, vi, rig, seg))
                xe, ve, fe = xi, vi, fi
            tt *= 0.5
        if not found:
            return 0.0, x, v, f0
    tk = ta + _hermite_root(ga_, da, gb, db, tb - ta) * (tb - ta)
    for _ in range(100):
        fk = _force(t + tk, chirp)
        xk, vk = _rk4_f(x, v, tk, rig, seg, f0, _force(t + 0.5 * tk, chirp), fk)
        gk = _g(kind, edge, s, xk, vk)
        if gk == 0.0:
            return tk, xk, vk, fk
        if gk * sgn_in > 0.0:
            ta = tk
        else:
            tb = tk
            xe, ve, fe = xk, vk, fk
        if tb - ta <= tol:
            return tb, xe, ve, fe
        dk = _dg(kind, s, vk, _acc_f(fk, xk, vk, rig, seg))
        tn = tk - gk / dk if dk != 0.0 else math.nan
        if not (ta < tn < tb):
            tn = 0.5 * (ta + tb)
        elif abs(tn - tk) <= tol:
            return tk, xk, vk, fk
        tk = tn
    return tb, xe, ve, fe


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


@njit(inline="always")
def _advance(kz, zr, zi, mr, mi, rr, ri, dh, chirp):
    """The half-grid forcing phasor one half step on: z ← z μ, μ ← μ exp(2iq·dh²), or the exact
    values of :func:`_phasor` every :data:`ANCHOR` half steps (bounds the rounding drift to
    ~ANCHOR ulps); returns (k, z, μ) as (k, zr, zi, mr, mi)."""
    kz += 1
    if kz % ANCHOR == 0:
        zr, zi, mr, mi = _phasor(kz, dh, chirp)
        return kz, zr, zi, mr, mi
    return kz, zr * mr - zi * mi, zr * mi + zi * mr, mr * rr - mi * ri, mr * ri + mi * rr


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
    # forcing on the half grid k·dt/2 by the phasor recurrence (exact at the anchors)
    gm, ga = chirp[0], chirp[1]
    dh = 0.5 * dt
    kz = 0
    zr, zi, mr, mi = _phasor(0, dh, chirp)
    rr = math.cos(2.0 * chirp[3] * dh * dh)
    ri = math.sin(2.0 * chirp[3] * dh * dh)
    f0g = fhg = 0.0
    f1g = gm + ga * zr  # F at the grid point reached
    i_f = -1  # step whose grid forcing (f0g, fhg, f1g) is current
    on_grid = True  # t = i·dt (no event since the last grid point)
    fe = f1g  # F(t) when off the grid
    # per segment and slip direction (recomputed when they change): the right-hand side ``seg``,
    # friction, the edges that end the segment and the affine step coefficients ``co``
    cj = -1
    cs = 0
    seg = (tk_k[0], tk_a[0], 1.0, h_a[0], h_k[0])
    co = _rk4_affine(dt, mc, seg)
    friction = False
    e_up = math.inf
    e_dn = -math.inf
    i = 0  # index of the last grid point reached
    _keep(out, 0, x, v, s, j)
    r_out = 0  # row of ``out`` written last
    k_dec = decimation  # grid points to the next kept one
    while i < n_steps:
        if n_ev > max_events:
            return 1, out, events, n_ev
        t_next = (i + 1) * dt
        if i_f != i:
            f0g = f1g
            kz, zr, zi, mr, mi = _advance(kz, zr, zi, mr, mi, rr, ri, dh, chirp)
            fhg = gm + ga * zr
            kz, zr, zi, mr, mi = _advance(kz, zr, zi, mr, mi, rr, ri, dh, chirp)
            f1g = gm + ga * zr
            i_f = i
        kind = 0
        if s == 0:
            lower, upper = stick_band(x, edges, tk_a, tk_k, h_a, h_k)
            Fn = f1g
            if lower <= Fn <= upper:
                t = t_next
                v = 0.0
            else:
                level = upper if Fn > upper else lower
                excess = 1.0 if Fn > upper else -1.0
                t = _bisect_release(t, t_next, level, chirp)
                fe = _force(t, chirp)
                s, j = release_direction(x, fe, excess, edges, tk_a, tk_k, h_a, h_k)
                if record_events:
                    events, n_ev = record(events, n_ev, t, EV_RELEASE, x, j)
                else:
                    n_ev += 1
                if t >= t_next:
                    t = t_next
                else:
                    on_grid = False
                    continue
        else:
            tau = t_next - t
            # s enters (S) only through s·H: without H on the segment the step is independent of s
            s_key = s if (h_a[j] != 0.0 or h_k[j] != 0.0) else 0
            if j != cj or s_key != cs:
                cj = j
                cs = s_key
                seg = (tk_k[j], tk_a[j], float(s_key), h_a[j], h_k[j])
                co = _rk4_affine(dt, mc, seg)
                friction = h_a[j] > 0.0 or h_k[j] != 0.0
                e_up = edges[j] if j < n_edges else math.inf
                e_dn = edges[j - 1] if j > 0 else -math.inf
            if on_grid:
                # forcing part first: the state enters last (shorter dependency chain per step)
                xn = (co[4] * f0g + co[5] * fhg + co[9]) + (co[0] * x + co[1] * v)
                vn = (co[6] * f0g + co[7] * fhg + co[8] * f1g + co[10]) + (co[2] * x + co[3] * v)
                f_start = f0g
            else:
                f_start = fe
                xn, vn = _rk4_f(x, v, tau, mc, seg, fe, _force(t + 0.5 * tau, chirp), f1g)
            tau_ev = math.inf
            xe = ve = fev = 0.0
            # stage change upwards / downwards
            if xn > e_up:
                te, xl, vl, fl = _locate(t, x, v, tau, 0, e_up, -1.0, mc, seg, chirp, f_start, xn, vn, f1g)
                if te < tau_ev:
                    tau_ev, xe, ve, fev = te, xl, vl, fl
                    kind = 1
            if xn < e_dn:
                te, xl, vl, fl = _locate(t, x, v, tau, 0, e_dn, 1.0, mc, seg, chirp, f_start, xn, vn, f1g)
                if te < tau_ev:
                    tau_ev, xe, ve, fev = te, xl, vl, fl
                    kind = -1
            if friction and s * vn < 0.0:
                te, xl, vl, fl = _locate(t, x, v, tau, 1, 0.0, 1.0, mc, seg, chirp, f_start, xn, vn, f1g)
                if te < tau_ev:
                    tau_ev, xe, ve, fev = te, xl, vl, fl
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
                t = t + tau_ev
                Fe = fev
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
                    fe = Fe
                    on_grid = False
                    continue
                t = t_next
        on_grid = True
        i += 1
        k_dec -= 1
        if k_dec == 0:  # every decimation-th grid point (a counter: no integer division per step)
            r_out += 1
            _keep(out, r_out, x, v, s, j)
            k_dec = decimation
    return 0, out, events, n_ev
