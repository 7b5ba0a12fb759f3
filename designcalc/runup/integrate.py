"""Adaptive event-located reference integrator of the segmented equation (S).

    m x'' + c x' + k_j x + a_j + s h_j = F(t)

(:mod:`designcalc.runup.model`).  There is no closed form for a chirp forcing, so the reference is
scipy's DOP853 at tight tolerance, run segment by segment: inside one call the right-hand side is
smooth (one segment j, one slip direction s); stage changes and velocity reversals (in segments
with friction) are terminal events located by scipy's event finder; a stick ends when F(t) leaves
the stick band, found by scanning F with ``scan_step`` and ``brentq``.  The rest decision and the
preload-bounce snap are the same rules as the fast integrator (:mod:`designcalc.runup.fast`) and
the foundation's exact solver (:mod:`designcalc.solvers.sdof_exact`); the time stepping and event
location are independent of them.

Accuracy: DOP853 with rtol = 1e-10 and atol = 1e-12·scale is accurate to better than 1e-8
relative over 10⁴ time units for the lightly damped cases here (checked by halving rtol in
``tests/test_runup_model.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..errors import SimulationError
from .fast import EV_RELEASE, EV_REVERSAL, EV_STAGE, EV_STICK
from .model import Segments


def _rest(x, F, seg: Segments):
    e = seg.edges
    jr = int(np.searchsorted(e, x, side="right"))
    jl = int(np.searchsorted(e, x, side="left"))
    if F - (seg.k[jr] * x + seg.a[jr]) - seg.h[jr] > 0.0:
        return 1, jr
    if F - (seg.k[jl] * x + seg.a[jl]) + seg.h[jl] < 0.0:
        return -1, jl
    return 0, jr


def _band(x, seg: Segments):
    e = seg.edges
    jr = int(np.searchsorted(e, x, side="right"))
    jl = int(np.searchsorted(e, x, side="left"))
    return seg.k[jl] * x + seg.a[jl] - seg.h[jl], seg.k[jr] * x + seg.a[jr] + seg.h[jr]


def _release(t0, t_end, x, seg, forcing, scan_step):
    """First time after t0 at which F leaves the stick band at x (inf if never before t_end)."""
    lower, upper = _band(x, seg)

    def out_of_band(tt):
        F = float(forcing(tt))
        return max(F - upper, lower - F)

    ta = t0
    while ta < t_end:
        tb = min(ta + scan_step, t_end)
        gb = out_of_band(tb)
        if gb > 0.0:
            ga = out_of_band(ta)
            if ga > 0.0:
                return ta
            tr = brentq(out_of_band, ta, tb, xtol=1e-14 * max(1.0, tb), rtol=4 * np.finfo(float).eps)
            while out_of_band(tr) <= 0.0:
                tr = np.nextafter(tr, math.inf)
            return tr
        ta = tb
    return math.inf


@dataclass(frozen=True)
class Trajectory:
    """Sampled solution of (S): time, x, x', slip state s, segment j; events (t, kind, x, j)."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    slip: np.ndarray
    segment: np.ndarray
    events: np.ndarray


def run_reference(m: float, c: float, seg: Segments, forcing, x0: float, v0: float, t_end: float,
                  samples: np.ndarray, scan_step: float, rtol: float = 1e-10, snap: float = 1e-12,
                  max_events: int = 2_000_000) -> Trajectory:
    """Event-located DOP853 solution of (S) sampled at ``samples``.

    Parameters
    ----------
    m : float
        Inertia [kg·m²] (1 in the dimensionless model).
    c : float
        Viscous coefficient [N·m·s/rad] (2ζ dimensionless).
    seg : Segments
        Segment table of the damper.
    forcing : callable
        F(t) [N·m], vectorized.
    x0, v0 : float
        Initial angle [rad] and velocity [rad/s].
    t_end : float
        End time [s].
    samples : ndarray
        Sorted output times in [0, t_end].
    scan_step : float
        Step for scanning F(t) for a release from stick (≤ a tenth of the shortest forcing period).
    rtol : float
        Relative tolerance of DOP853.
    snap : float
        Preload-bounce excursion below which the inertia sticks on the edge [rad].
    """
    edges, k, a, h = seg.edges, seg.k, seg.a, seg.h
    # an edge is an event only where the right-hand side changes there
    active = np.array([(k[i] != k[i + 1]) or (a[i] != a[i + 1]) or (h[i] != h[i + 1])
                       for i in range(len(edges))], dtype=bool)
    ns = len(samples)
    out = np.zeros((ns, 4))
    events: list[tuple] = []
    idx = 0
    t, x, v = 0.0, float(x0), float(v0)
    scale = max(abs(x), float(np.max(np.abs(edges))) if len(edges) else 1.0, 1e-6)
    atol = 1e-12 * scale
    if v > 0:
        s, j = 1, seg.index(x, "right")
    elif v < 0:
        s, j = -1, seg.index(x, "left")
    else:
        s, j = _rest(x, float(forcing(0.0)), seg)

    def rhs_for(j, s):
        kj, aj, sh = float(k[j]), float(a[j]), float(s * h[j])

        def rhs(tt, y):
            return [y[1], (forcing(tt) - c * y[1] - kj * y[0] - aj - sh) / m]

        return rhs

    while t < t_end:
        if len(events) > max_events:
            raise SimulationError(f"reference run-up solver: more than {max_events} events")
        if s == 0:
            tr = _release(t, t_end, x, seg, forcing, scan_step)
            t1 = min(tr, t_end)
            while idx < ns and (samples[idx] < t1 or (t1 >= t_end and samples[idx] <= t_end)):
                out[idx] = (x, 0.0, 0.0, j)
                idx += 1
            if tr >= t_end:
                break
            t = tr
            s, j = _rest(x, float(forcing(t)), seg)
            if s == 0:  # rounding at the located time
                lower, upper = _band(x, seg)
                s = 1 if float(forcing(t)) > upper else -1
                j = seg.index(x, "right" if s > 0 else "left")
            v = 0.0
            events.append((t, EV_RELEASE, x, j))
            continue
        evs = []
        edge_lo = edges[j - 1] if (j > 0 and active[j - 1]) else None
        edge_hi = edges[j] if (j < len(edges) and active[j]) else None
        if edge_hi is not None:
            def ev_hi(tt, y, e=edge_hi):
                return y[0] - e
            ev_hi.terminal = True
            ev_hi.direction = 1
            evs.append(("hi", ev_hi))
        if edge_lo is not None:
            def ev_lo(tt, y, e=edge_lo):
                return y[0] - e
            ev_lo.terminal = True
            ev_lo.direction = -1
            evs.append(("lo", ev_lo))
        if h[j] > 0:
            def ev_v(tt, y):
                return y[1]
            ev_v.terminal = True
            ev_v.direction = -s
            evs.append(("v", ev_v))
        rhs = rhs_for(j, s)
        sol = solve_ivp(rhs, (t, t_end), [x, v], method="DOP853", rtol=rtol,
                        atol=[atol, atol * 10], events=[e for _, e in evs] or None,
                        dense_output=True)
        if not sol.success:
            raise SimulationError(f"reference run-up solver failed at t = {t}: {sol.message}")
        t1 = float(sol.t[-1])
        hit = None
        if sol.status == 1:
            times = [(sol.t_events[i][0], name) for i, (name, _) in enumerate(evs)
                     if len(sol.t_events[i]) and sol.t_events[i][0] > t]
            if not times:  # an event exactly at the start point (e.g. starting on an edge):
                # process it now; the rest decision at the edge picks a consistent direction
                times = [(sol.t_events[i][0], name) for i, (name, _) in enumerate(evs)
                         if len(sol.t_events[i])]
            hit = min(times)[1]
        final = hit is None
        while idx < ns and (samples[idx] < t1 or (final and samples[idx] <= t_end)):
            y = sol.sol(samples[idx])
            out[idx] = (y[0], y[1], s, j)
            idx += 1
        x, v = float(sol.y[0, -1]), float(sol.y[1, -1])
        t = t1
        if hit is None:
            break
        F = float(forcing(t))
        if hit == "v":
            v = 0.0
            s, j = _rest(x, F, seg)
            events.append((t, EV_REVERSAL if s != 0 else EV_STICK, x, j))
            continue
        d = 1 if hit == "hi" else -1
        x = float(edges[j] if d > 0 else edges[j - 1])
        j_old, j = j, j + d
        kind = EV_STAGE
        if d * v <= 0:
            v = 0.0
            s, j = _rest(x, F, seg)
        else:
            s = d
            f_new = F - (k[j] * x + a[j]) - d * h[j]
            f_back = F - (k[j_old] * x + a[j_old]) + d * h[j_old]
            if d * f_new < 0 and d * f_back > 0 and m * v * v < 2.0 * snap * abs(f_new):
                v, s, j = 0.0, 0, seg.index(x, "right")
                kind = EV_STICK
        events.append((t, kind, x, j))
    while idx < ns:
        out[idx] = (x, v, s, j)
        idx += 1
    ev = np.array(events, dtype=float).reshape(-1, 4)
    return Trajectory(t=np.asarray(samples, dtype=float), x=out[:, 0], v=out[:, 1], slip=out[:, 2],
                      segment=out[:, 3], events=ev)
