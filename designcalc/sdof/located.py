"""Compiled event-located slip segments for friction that depends on velocity.

With Stribeck friction or quadratic drag (:class:`designcalc.sdof.model.SdofStepModel`,
``velocity_dependent``) the slip equation between events,

    J x'' = T(t) − (C + c_s K_j) x' − T_K,j(x) − s [H_j(x) + T_c] − V(x', s)                  (S')

(Krak 2016, Eq. 15 on segment j of the damper's segment table with Saleh 2015's stage damping
c_s K_j (Eq. 11), plus the velocity torque V of :func:`designcalc.sdof.events.velocity_torque`:
the Stribeck excess s (T_s − T_c) exp(−(|x'|/v_s)^δ) and the drag c_q x'|x'|, and the extra velocity
terms of :mod:`designcalc.elements.extra_torque`, which vanish at x' = 0), has no closed form.
:func:`slip_segment` integrates one slip segment of (S') with the Dormand–Prince 5(4) pair
(Dormand & Prince 1980; the coefficients of Hairer, Nørsett & Wanner, *Solving ODEs I*, Table II.5.2)
under error-per-step control, and locates the events of the segment on the quintic Hermite
interpolant of each accepted step (x, x', x'' at both ends: error O(h⁶)):

* a velocity reversal: s·x' falls to zero (a decelerating zero, as the closed form's
  ``first_zero(direction=s)``);
* a stage transition: x reaches the next edge in the direction of motion (x is monotone in a
  slip segment);
* a forcing knot or the end (steps are clipped there: T(t) is linear in between).

It has the contract of the closed-form :func:`designcalc.sdof.exact._slip_segment` (same arguments
plus the velocity terms, same returns), so the exact solver's one event loop
(:func:`designcalc.sdof.exact.solve`) and the shared event core (:mod:`designcalc.sdof.events`)
decide what happens at every event, for both kinds of segment. The segment table passed in is the
table at zero speed (:func:`~designcalc.sdof.events.breakaway_table`: ``h_a`` raised by the excess
T_s − T_c); the slip equation takes the excess off again and adds V.

Validity: any J > 0, C ≥ 0, c_s ≥ 0, T_s ≥ 0, v_s > 0, δ > 0, c_q ≥ 0 and a piecewise-linear
T(t). The step error is held below ``rtol``·|y| + ``atol`` per step; the solution's accuracy is
checked against the DOP853 reference at rtol 1e-12 in ``tests/test_located_solver.py``.

Only floats, ints and NumPy arrays; compiled with numba when available (:mod:`designcalc._jit`).
"""

from __future__ import annotations

import math

from .._jit import njit
from ..elements.excitation import forcing_at
from .events import EV_REVERSAL, EV_STAGE, velocity_torque

#: accepted plus rejected steps of one run (all its slip segments) beyond which the integration
#: gives up (status −1: time scales out of proportion; a 2-s rig record takes a few thousand, and
#: the budget costs about 2 s compiled)
MAX_STEPS = 5_000_000

# Dormand–Prince 5(4) (Hairer, Nørsett & Wanner, Table II.5.2); B = the 5th-order weights
# (= row 7, FSAL), E = B − B̂ (the error estimate's weights)
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0
B1, B3, B4, B5, B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
C2, C3, C4, C5 = 0.2, 0.3, 0.8, 8.0 / 9.0
E1, E3, E4, E5, E6, E7 = (71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0,
                          22.0 / 525.0, -1.0 / 40.0)


@njit
def term_torque(x, v, s, j, edges, tk_a, tk_k, terms):
    """Σ c φ(θ, θ̇) [N·m] of the extra velocity terms (rows code, c, p1, p2 of
    :func:`designcalc.elements.extra_torque.velocity_array`) at angle x [rad], speed v [rad/s] in slip
    direction s on segment j; each vanishes at v = 0. A stage term counts on the segments whose
    middle lies in its stage [p1, p2) (stage edges are segment edges)."""
    r = 0.0
    for i in range(terms.shape[0]):
        code = terms[i, 0]
        c = terms[i, 1]
        if code == 1.0:
            r += c * v * v * v
        elif code == 2.0:
            r += c * v * abs(tk_a[j] + tk_k[j] * x)
        elif code == 3.0:
            r += c * v * abs(x)
        elif code == 4.0:
            n = edges.shape[0]
            if j == 0:
                mid = edges[0] - 1.0
            elif j == n:
                mid = edges[n - 1] + 1.0
            else:
                mid = 0.5 * (edges[j - 1] + edges[j])
            if terms[i, 2] <= mid < terms[i, 3]:
                r += c * v
        else:
            r += c * s * (1.0 - math.exp(-abs(v) / terms[i, 2]))
    return r


@njit
def acceleration(x, v, tt, s, j, T0, F1, t0, rig, table, vf, terms):
    """x'' [rad/s²] of the slip equation (S') at angle x [rad], speed v [rad/s], time tt [s] in slip
    direction s on segment j, with the forcing T0 + F1 (tt − t0) [N·m] (linear up to the next knot)
    and the extra velocity terms ``terms`` (:func:`term_torque`)."""
    J, C, c_s = rig[0], rig[1], rig[2]
    edges, tk_a, tk_k, h_a, h_k = table
    excess, v_s, delta, c_q = vf[0], vf[1], vf[2], vf[3]
    friction = s * (h_a[j] - excess + h_k[j] * x) + velocity_torque(v, s, excess, v_s, delta, c_q)
    if terms.shape[0] > 0:
        friction += term_torque(x, v, s, j, edges, tk_a, tk_k, terms)
    return (T0 + F1 * (tt - t0) - (C + c_s * tk_k[j]) * v - tk_a[j] - tk_k[j] * x - friction) / J


@njit
def hermite(x0, v0, a0, x1, v1, a1, h, u):
    """(x, x') at u ∈ [0, 1] of the quintic Hermite interpolant of a step of length h [s] with
    angle, speed and acceleration (x0, v0, a0) at its start and (x1, v1, a1) at its end."""
    u2 = u * u
    u3 = u2 * u
    u4 = u3 * u
    u5 = u4 * u
    h0 = 1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5
    h1 = u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5
    h2 = 0.5 * u2 - 1.5 * u3 + 1.5 * u4 - 0.5 * u5
    h4 = -4.0 * u3 + 7.0 * u4 - 3.0 * u5
    h5 = 0.5 * u3 - u4 + 0.5 * u5
    d0 = -30.0 * u2 + 60.0 * u3 - 30.0 * u4
    d1 = 1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4
    d2 = u - 4.5 * u2 + 6.0 * u3 - 2.5 * u4
    d4 = -12.0 * u2 + 28.0 * u3 - 15.0 * u4
    d5 = 1.5 * u2 - 4.0 * u3 + 2.5 * u4
    hh = h * h
    x = x0 * h0 + h * v0 * h1 + hh * a0 * h2 + x1 * (1.0 - h0) + h * v1 * h4 + hh * a1 * h5
    v = (x0 * d0 + h * v0 * d1 + hh * a0 * d2 - x1 * d0 + h * v1 * d4 + hh * a1 * d5) / h
    return x, v


@njit
def _crossing(x0, v0, a0, x1, v1, a1, h, d, target, s, lo, hi):
    """u in (lo, hi] where g(u) = s·(y(u) − target) falls to 0 on the interpolant, y = x (d = 0) or
    x' (d = 1), given g(lo) ≥ 0 ≥ g(hi) (Illinois false position; the bracket shrinks to rounding).
    Returns the right end of the final bracket (the side at or past the event)."""
    ya = s * (hermite(x0, v0, a0, x1, v1, a1, h, lo)[d] - target)
    yb = s * (hermite(x0, v0, a0, x1, v1, a1, h, hi)[d] - target)
    side = 0
    for _ in range(200):
        if hi - lo <= 4e-16 * hi:
            break
        if ya > yb:
            u = hi - yb * (hi - lo) / (yb - ya)
        else:
            u = 0.5 * (lo + hi)
        if not (lo < u < hi):
            u = 0.5 * (lo + hi)
        yu = s * (hermite(x0, v0, a0, x1, v1, a1, h, u)[d] - target)
        if yu > 0.0:
            lo, ya = u, yu
            if side == 1:
                yb *= 0.5
            side = 1
        else:
            hi, yb = u, yu
            if side == -1:
                ya *= 0.5
            side = -1
    return hi


@njit
def slip_segment(t, x, v, s, j, k, out, samples, rig, table, forcing, t_end, vf, terms, work):
    """Integrate one slip segment of (S') from (t [s], x [rad], v [rad/s]) in slip direction s on
    segment j to its next event, sampling it on the way (``out[k:]``: θ, θ̇, θ̈, s).

    ``rig`` = (J [kg·m²], C [N·m·s/rad], c_s [s], k_zero, snap); ``table`` = the segment table at
    zero speed; ``forcing`` = (knot times [s], torques [N·m]); ``vf`` = (T_s − T_c [N·m], v_s [rad/s],
    δ, c_q [N·m·s²/rad²], rtol, atol of θ [rad], atol of θ̇ [rad/s], first step [s]); ``terms`` =
    the extra velocity terms (:func:`term_torque`; shape (0, 4) without any); ``work``
    carries the step size [s] and the steps taken so far from one segment to the next.

    Returns (kind, t1, x1, v1, edge, k) as the closed-form segment does: kind EV_STAGE (the edge
    ``edge`` [rad] is reached), EV_REVERSAL (θ̇ = 0), 0 (a forcing knot or the end) or −1 (more than
    :data:`MAX_STEPS` steps in the run, or a step below the resolution of t).
    """
    edges = table[0]
    times, torques = forcing
    rtol, atol_x, atol_v = vf[4], vf[5], vf[6]
    ns = samples.shape[0]
    T0, F1, t_knot = forcing_at(t, times, torques)
    t_seg = t  # the forcing is T0 + F1 (tt − t_seg) up to the next knot
    t_lim = min(t_knot, t_end)
    final = t_lim >= t_end
    edge = 0.0
    has_edge = False
    if s > 0 and j < edges.shape[0]:
        edge = edges[j]
        has_edge = True
    elif s < 0 and j > 0:
        edge = edges[j - 1]
        has_edge = True
    h = work[0]
    if not h > 0.0:
        h = vf[7]
    a = acceleration(x, v, t, s, j, T0, F1, t_seg, rig, table, vf, terms)
    while True:
        if t >= t_lim:
            return 0, t_lim, x, v, edge, k
        work[1] += 1.0
        if work[1] > MAX_STEPS:
            return -1, t, x, v, edge, k
        last = h >= t_lim - t
        if last:
            h = t_lim - t
        if t + h <= t:
            return -1, t, x, v, edge, k
        # one Dormand–Prince step of y = (x, x'), y' = (x', x'')
        k1x, k1v = v, a
        x2, v2 = x + h * A21 * k1x, v + h * A21 * k1v
        k2x, k2v = v2, acceleration(x2, v2, t + C2 * h, s, j, T0, F1, t_seg, rig, table, vf, terms)
        x3 = x + h * (A31 * k1x + A32 * k2x)
        v3 = v + h * (A31 * k1v + A32 * k2v)
        k3x, k3v = v3, acceleration(x3, v3, t + C3 * h, s, j, T0, F1, t_seg, rig, table, vf, terms)
        x4 = x + h * (A41 * k1x + A42 * k2x + A43 * k3x)
        v4 = v + h * (A41 * k1v + A42 * k2v + A43 * k3v)
        k4x, k4v = v4, acceleration(x4, v4, t + C4 * h, s, j, T0, F1, t_seg, rig, table, vf, terms)
        x5 = x + h * (A51 * k1x + A52 * k2x + A53 * k3x + A54 * k4x)
        v5 = v + h * (A51 * k1v + A52 * k2v + A53 * k3v + A54 * k4v)
        k5x, k5v = v5, acceleration(x5, v5, t + C5 * h, s, j, T0, F1, t_seg, rig, table, vf, terms)
        x6 = x + h * (A61 * k1x + A62 * k2x + A63 * k3x + A64 * k4x + A65 * k5x)
        v6 = v + h * (A61 * k1v + A62 * k2v + A63 * k3v + A64 * k4v + A65 * k5v)
        k6x, k6v = v6, acceleration(x6, v6, t + h, s, j, T0, F1, t_seg, rig, table, vf, terms)
        xn = x + h * (B1 * k1x + B3 * k3x + B4 * k4x + B5 * k5x + B6 * k6x)
        vn = v + h * (B1 * k1v + B3 * k3v + B4 * k4v + B5 * k5v + B6 * k6v)
        tn = t_lim if last else t + h
        an = acceleration(xn, vn, tn, s, j, T0, F1, t_seg, rig, table, vf, terms)
        ex = h * (E1 * k1x + E3 * k3x + E4 * k4x + E5 * k5x + E6 * k6x + E7 * vn)
        ev = h * (E1 * k1v + E3 * k3v + E4 * k4v + E5 * k5v + E6 * k6v + E7 * an)
        sx = atol_x + rtol * max(abs(x), abs(xn))
        sv = atol_v + rtol * max(abs(v), abs(vn))
        err = math.sqrt(0.5 * ((ex / sx) ** 2 + (ev / sv) ** 2))
        if not err <= 1.0:  # rejected (or NaN): shrink and retry
            h *= max(0.2, 0.9 * err ** -0.2) if err < 1e300 else 0.2
            continue
        # accepted: does the step contain a decelerating velocity zero or the next edge?
        kind = 0
        u_end = 1.0
        if s * vn <= 0.0:
            kind = EV_REVERSAL
        elif min(s * v, s * vn) <= h * (abs(a) + abs(an)):
            # the speed may dip to zero inside the step and recover (the end does not show it);
            # above this bound the interpolant's speed cannot reach zero
            for i in range(1, 8):
                if s * hermite(x, v, a, xn, vn, an, h, i / 8.0)[1] <= 0.0:
                    kind = EV_REVERSAL
                    break
        if kind == EV_REVERSAL:
            lo = 0.0
            hi = 1.0
            for i in range(1, 9):  # the first eighth whose end is at or past the zero
                if s * hermite(x, v, a, xn, vn, an, h, i / 8.0)[1] <= 0.0:
                    hi = i / 8.0
                    break
                lo = i / 8.0
            u_end = _crossing(x, v, a, xn, vn, an, h, 1, 0.0, s, lo, hi)
        if has_edge and s * (hermite(x, v, a, xn, vn, an, h, u_end)[0] - edge) >= 0.0:
            kind = EV_STAGE
            u_end = _crossing(x, v, a, xn, vn, an, h, 0, edge, -s, 0.0, u_end)
        t1 = t + u_end * h if kind != 0 else tn
        done = kind != 0 or last
        stop_final = final and kind == 0 and last
        while k < ns and (samples[k] < t1 or (stop_final and samples[k] <= t_end)):
            u = (samples[k] - t) / h
            xs, vs = hermite(x, v, a, xn, vn, an, h, u)
            out[k, 0] = xs
            out[k, 1] = vs
            out[k, 2] = acceleration(xs, vs, samples[k], s, j, T0, F1, t_seg, rig, table, vf, terms)
            out[k, 3] = s
            k += 1
        if kind != 0:
            x1, v1 = hermite(x, v, a, xn, vn, an, h, u_end)
            work[0] = h
            return kind, t1, x1, v1, edge, k
        x, v, a, t = xn, vn, an, tn
        h *= min(5.0, 0.9 * err ** -0.2) if err > 0.0 else 5.0
        if not last:
            work[0] = h
        if done:
            return 0, t_lim, x, v, edge, k
