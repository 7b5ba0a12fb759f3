"""Reference solutions of the single-inertia equation with scipy, for independent checks.

* :func:`integrate_events`: the event-located reference of the segmented equation (S) of
  :mod:`designcalc.sdof.events` for any forcing. Between events the right-hand side is smooth (one
  segment of the damper, one slip direction), so DOP853 at a tight tolerance is accurate to
  ~1e-11 rad; stage transitions and velocity reversals are located by scipy's event finder, and
  what happens at each event is decided by the shared event core (:mod:`designcalc.sdof.events`),
  the same functions the exact solver and the run-up RK4 integrator use. The time stepping and the
  event location are independent of the closed-form segments of :mod:`designcalc.sdof.exact`.
  :func:`run_event_located` applies it to a step-response rig; the run-up model applies it with a
  chirp forcing (:func:`designcalc.runup.simulate.integrate_params`).
* :func:`run_regularized`: Krak 2016's approach, the smoothed model of Eq. 19 with tanh steps,
  integrated with an implicit stiff solver (Radau). It cannot stick (it creeps at a speed of order
  (T − T_K)/(H η)) and converges to the exact solution as γ and η grow.

A forcing is an object with ``value(t)`` [N·m], ``next_knot(t)`` (the next time where it has a
kink, or inf) and ``leave_time(t0, t_end, lower, upper)`` (the first time it leaves a torque band
and the side, ``(inf, 0)`` if never): :class:`designcalc.elements.excitation.TorqueTable` (exact,
piecewise linear) or :class:`SmoothForcing` (any smooth function, the band scanned).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..errors import SimulationError
from .events import (EV_RELEASE, EV_STAGE, EV_STICK, about_to_reverse, after_reversal, after_stage_change,
                     breakaway_table, record, release_direction, rest_decision, segment_of, stick_band,
                     velocity_torque)
from .model import equation_of_motion


@dataclass(frozen=True)
class SmoothForcing:
    """A smooth forcing F(t) [N·m] given as a function (vectorized), for :func:`integrate_events`.

    Parameters
    ----------
    function : callable
        F(t) [N·m].
    scan_step : float
        Step [s] for scanning F for a release from stick (at most a tenth of its shortest period);
        each bracketed crossing is polished with Brent's method to machine precision.
    """

    function: Callable
    scan_step: float

    def value(self, t: float) -> float:
        return float(self.function(t))

    def next_knot(self, t: float) -> float:
        return math.inf

    def leave_time(self, t0: float, t_end: float, lower: float, upper: float) -> tuple[float, int]:
        """First time after t0 at which F leaves [lower, upper] strictly, and the side (+1 above,
        −1 below); (inf, 0) when it stays inside up to t_end."""

        def out_of_band(tt):
            F = float(self.function(tt))
            return max(F - upper, lower - F)

        ta = t0
        while ta < t_end:
            tb = min(ta + self.scan_step, t_end)
            gb = out_of_band(tb)
            if gb > 0.0:
                if out_of_band(ta) > 0.0:
                    tr = ta
                else:
                    tr = brentq(out_of_band, ta, tb, xtol=1e-14 * max(1.0, tb), rtol=4 * np.finfo(float).eps)
                    while out_of_band(tr) <= 0.0:
                        tr = float(np.nextafter(tr, math.inf))
                return tr, (1 if float(self.function(tr)) > upper else -1)
            ta = tb
        return math.inf, 0


@dataclass(frozen=True)
class Trajectory:
    """Sampled solution of (S): time [s], x [rad], x' [rad/s], x'' [rad/s²], slip state s, segment
    j; events (t, kind, x, j) with the kinds of :data:`designcalc.sdof.events.EVENT_NAMES`."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    slip: np.ndarray
    segment: np.ndarray
    events: np.ndarray


def integrate_events(rig, table, forcing, start, samples, *, rtol: float = 1e-12, atol=None,
                     reversals: str = "all", max_events: int = 200_000, velocity_friction=None) -> Trajectory:
    """Event-located DOP853 solution of (S) sampled at ``samples`` (see the module docstring).

    Parameters
    ----------
    rig : tuple of float
        (J [kg·m²], C [N·m·s/rad], c_s [s], snap [rad]) as for :func:`designcalc.sdof.exact.solve`.
    table : tuple of ndarray
        (edges, tk_a, tk_k, h_a, h_k), the segment table (``h_a`` with any extra friction).
    forcing : TorqueTable or SmoothForcing
        The forcing (see the module docstring).
    start : tuple of float
        (x(0) [rad], x'(0) [rad/s], t_end [s]).
    samples : ndarray
        Sorted output times in [0, t_end] [s].
    rtol : float
        Relative tolerance of DOP853.
    atol : tuple of float, optional
        Absolute tolerances (angle [rad], velocity [rad/s]); default 1e-14 and 1e-12 times the
        larger of |x(0)|, the largest edge and 1e-6 rad.
    reversals : {'all', 'friction'}
        Which velocity zeros are events: every one (the step response: each is recorded, as the
        exact solver does) or only those in a segment with friction (the run-up integrators: where
        H = 0 a velocity zero changes nothing and is not an event; the edges behind the motion are
        then watched as well).
    max_events : int
        Event budget; more raises :class:`~designcalc.errors.SimulationError`.
    velocity_friction : tuple of float, optional
        (T_s − T_c [N·m], v_s [rad/s], δ, c_q [N·m·s²/rad²]): Stribeck friction and quadratic drag
        (:attr:`designcalc.sdof.model.SdofStepModel.velocity_friction`). The slip equation gets
        −:func:`~designcalc.sdof.events.velocity_torque`; the decisions of the event core take the
        friction at zero speed (:func:`~designcalc.sdof.events.breakaway_table`). None: the
        equation (S) as it is.
    """
    J, C, c_s, snap = rig
    if velocity_friction is not None:
        excess, v_s, delta, c_q = (float(z) for z in velocity_friction)
        # the decisions at rest see the breakaway level; the slip equation keeps ``table``
        edges, tk_a, tk_k, h_a, h_k = breakaway_table(table, excess)
    else:
        edges, tk_a, tk_k, h_a, h_k = table
    x, v, t_end = (float(z) for z in start)
    samples = np.asarray(samples, dtype=float)
    ns = len(samples)
    out = np.zeros((ns, 5))
    events = np.empty((64, 4))
    n_ev = 0
    k = 0
    t = 0.0
    scale = max(abs(x), float(np.max(np.abs(edges))) if len(edges) else 1.0, 1e-6)
    atol = (1e-14 * scale, 1e-12 * scale) if atol is None else tuple(atol)
    if v > 0:
        s, j = 1, int(segment_of(edges, x, 1))
    elif v < 0:
        s, j = -1, int(segment_of(edges, x, -1))
    else:
        s, j = rest_decision(x, forcing.value(0.0), edges, tk_a, tk_k, h_a, h_k)
        s, j = int(s), int(j)
    stall = 0
    while t < t_end:
        if n_ev > max_events:
            raise SimulationError(f"reference solver: more than {max_events} events before t = {t:.6g} s")
        if s == 0:
            lower, upper = stick_band(x, edges, tk_a, tk_k, h_a, h_k)
            tr, side = forcing.leave_time(t, t_end, lower, upper)
            t1 = min(tr, t_end)
            while k < ns and (samples[k] < t1 or (tr >= t_end and samples[k] <= t_end)):
                out[k] = (x, 0.0, 0.0, 0.0, j)
                k += 1
            if tr >= t_end:
                break
            t = tr
            s, j = release_direction(x, forcing.value(t), side, edges, tk_a, tk_k, h_a, h_k)
            s, j = int(s), int(j)
            v = 0.0
            events, n_ev = record(events, n_ev, t, EV_RELEASE, x, j)
            continue
        t_lim = min(forcing.next_knot(t), t_end)
        friction = h_a[j] != 0.0 or h_k[j] != 0.0
        watch_velocity = reversals == "all" or friction
        ev_funcs, tags = [], []
        if watch_velocity:
            def ev_velocity(tt, y):
                return y[1]

            ev_velocity.terminal = True
            ev_velocity.direction = -s
            ev_funcs.append(ev_velocity)
            tags.append(("velocity", 0))
        for d in (1, -1):
            if watch_velocity and d != s:
                continue  # the motion reverses (an event) before it can reach the edge behind it
            if (d > 0 and j < len(edges)) or (d < 0 and j > 0):
                edge = float(edges[j] if d > 0 else edges[j - 1])

                def ev_edge(tt, y, edge=edge):
                    return y[0] - edge

                ev_edge.edge = edge
                ev_edge.terminal = True
                ev_edge.direction = d
                ev_funcs.append(ev_edge)
                tags.append(("stage", d))

        if velocity_friction is None:
            def rhs(tt, y, j=j, s=s):
                return [y[1], equation_of_motion(y[0], y[1], forcing.value(tt), j, s, J, C, c_s, table)]
        else:
            def rhs(tt, y, j=j, s=s):
                return [y[1], equation_of_motion(y[0], y[1], forcing.value(tt), j, s, J, C, c_s, table)
                        - velocity_torque(float(y[1]), s, excess, v_s, delta, c_q) / J]

        sol = solve_ivp(rhs, (t, t_lim), [x, v], method="DOP853", rtol=rtol, atol=list(atol),
                        events=ev_funcs or None, dense_output=True)
        if not sol.success:
            raise SimulationError(f"reference solver failed at t = {t}: {sol.message}")
        t1 = float(sol.t[-1])
        hit = None
        if sol.status == 1:
            fired = [(float(sol.t_events[i][0]), tag) for i, tag in enumerate(tags) if len(sol.t_events[i])]
            # the earliest; at equal times a stage change before a velocity zero
            hit = min(fired, key=lambda e: (e[0], e[1][0] != "stage"))[1]
        missed = _missed_edge(sol, t, t1, [(tag[1], fn.edge) for tag, fn in zip(tags, ev_funcs) if tag[0] == "stage"],
                              include_end=hit is None or hit[0] != "stage")
        if missed is not None:  # an excursion beyond an edge that began and ended inside one step
            t1, hit = missed
            sol_y = sol.sol(t1)
            sol = _Truncated(sol, t1, sol_y)
        final = hit is None and t_lim >= t_end
        while k < ns and (samples[k] < t1 or (final and samples[k] <= t_end)):
            y = sol.sol(samples[k])
            out[k] = (y[0], y[1], rhs(samples[k], y)[1], s, j)
            k += 1
        stall = stall + 1 if t1 <= t else 0
        if stall > 50:
            raise SimulationError(f"reference solver stalled at t = {t:.6g} s (events repeat without progress)")
        x, v = float(sol.y[0, -1]), float(sol.y[1, -1])
        t = t1
        F = forcing.value(t)
        if hit is None:  # a forcing knot or the end: the motion may be at a turning point there
            t = t_lim
            F = forcing.value(t)
            if about_to_reverse(x, v, s, j, F, J, C, c_s, tk_a, tk_k, h_a, h_k):
                v = 0.0
                s, j = rest_decision(x, F, edges, tk_a, tk_k, h_a, h_k)
                s, j = int(s), int(j)
                if s == 0:
                    events, n_ev = record(events, n_ev, t, EV_STICK, x, j)
        elif hit[0] == "stage":
            d = hit[1]
            x = float(edges[j] if d > 0 else edges[j - 1])
            events, n_ev = record(events, n_ev, t, EV_STAGE, x, j + d)
            v, s, j = after_stage_change(x, v, d, j, F, J, C, c_s, snap, edges, tk_a, tk_k, h_a, h_k)
            v, s, j = float(v), int(s), int(j)
            if s == 0:
                events, n_ev = record(events, n_ev, t, EV_STICK, x, j)
        else:
            v = 0.0
            s, j, kind = after_reversal(x, F, edges, tk_a, tk_k, h_a, h_k)
            s, j = int(s), int(j)
            events, n_ev = record(events, n_ev, t, kind, x, j)
    while k < ns:
        out[k] = (x, v, 0.0, s, j)
        k += 1
    return Trajectory(t=samples, x=out[:, 0], v=out[:, 1], a=out[:, 2], slip=out[:, 3], segment=out[:, 4],
                      events=events[:n_ev].copy())


@dataclass(frozen=True)
class _Truncated:
    """A solve_ivp solution cut at an event found between its steps: the dense output and the
    state at the cut as the last column of ``y``."""

    sol: Callable
    y: np.ndarray

    def __init__(self, solution, t_cut: float, y_cut):
        object.__setattr__(self, "sol", solution.sol)
        object.__setattr__(self, "y", np.asarray(y_cut, dtype=float).reshape(-1, 1))


_INTERIOR = np.array([0.25, 0.5, 0.75])


def _missed_edge(sol, t0: float, t1: float, edges: list, include_end: bool = True):
    """(time, ("stage", d)) of the first crossing of a watched edge up to t1 that scipy's endpoint
    sign test missed: an excursion beyond the edge that begins and ends inside one step (a grazing
    double crossing), or that is still under way at t1 when a velocity zero cut the step there (the
    top of the excursion); found on the dense output at three interior points of every step and at
    t1 (``include_end``; not when the event at t1 is the edge crossing itself), polished with
    Brent's method. None when there is none. ``edges`` are (direction, angle) pairs."""
    if not edges or len(sol.t) < 2:
        return None
    ts = np.asarray(sol.t, dtype=float)
    pts = np.concatenate([ts, (ts[:-1, None] + np.diff(ts)[:, None] * _INTERIOR[None, :]).ravel()])
    pts = np.unique(pts[(pts >= t0) & ((pts <= t1) if include_end else (pts < t1))])
    if len(pts) < 2:
        return None
    x = sol.sol(pts)[0]
    best = None
    for d, edge in edges:
        g = d * (x - edge)
        above = np.nonzero(g > 4 * np.finfo(float).eps * max(abs(edge), 1e-6))[0]
        if not len(above) or above[0] == 0:
            continue
        i = int(above[0])
        root = brentq(lambda tt: d * (float(sol.sol(tt)[0]) - edge), float(pts[i - 1]), float(pts[i]),
                      xtol=1e-15, rtol=4 * np.finfo(float).eps)
        if best is None or root < best[0]:
            best = (root, ("stage", d))
    return best


def run_event_located(model, samples, t_end, rtol=1e-12, max_events=200_000, snap=1e-12):
    """Event-located DOP853 solution of a :class:`designcalc.sdof.model.SdofStepModel` sampled at
    ``samples`` [s] (:func:`integrate_events` with every velocity zero an event), with the model's
    Stribeck friction and quadratic drag when it has them (``velocity_friction``).

    Returns
    -------
    (theta, omega, alpha, slip, events) : ndarrays; events rows are (time, kind, θ, segment).
    """
    seg = model.damper.segments
    rig = (float(model.inertia), float(model.damping), float(model.damper.stage_damping), float(snap))
    table = (seg.edges, seg.tk_a, seg.tk_k, seg.h_a + model.coulomb_torque, seg.h_k)
    x0, v0 = model.initial_state()
    scale = max(abs(x0), float(np.max(np.abs(seg.edges))), 1e-6)
    tr = integrate_events(rig, table, model.excitation, (x0, v0, t_end), samples, rtol=rtol,
                          atol=(1e-14 * scale, 1e-12 * scale), reversals="all", max_events=max_events,
                          velocity_friction=model.velocity_friction if model.velocity_dependent else None)
    return tr.x, tr.v, tr.a, tr.slip, tr.events


def run_regularized(model, samples, t_end, displacement_regularization=1e5, velocity_regularization=1e5,
                    method="Radau", rtol=1e-8, atol=None, max_step=math.inf):
    """Integrate the regularized model (Krak 2016, Eqs. 15–19) and sample it.

    Parameters
    ----------
    displacement_regularization : float
        γ [1/rad] in Ξ(θ) ≈ ½(tanh(γθ) + 1) (Eq. 19a).
    velocity_regularization : float
        η [s/rad] in Ψ(θ̇) ≈ tanh(ηθ̇) (Eq. 19b).
    method : str
        scipy ``solve_ivp`` method; the default Radau handles the stiffness that large factors
        create. ``"RK45"`` with rtol 1e-6 is the baseline a user would write.

    Returns
    -------
    (theta, omega, alpha) : ndarrays [rad], [rad/s], [rad/s²].
    """
    d = model.damper
    J, C, Tc = model.inertia, model.damping, model.coulomb_torque
    gam, eta = displacement_regularization, velocity_regularization
    exc = model.excitation
    x0, v0 = model.initial_state()
    scale = max(abs(x0), 1e-6)
    if atol is None:
        atol = 1e-12 * scale

    if model.velocity_dependent:  # Stribeck excess and quadratic drag, the sign regularized as T_c's
        excess, v_s, delta, c_q = model.velocity_friction

        def accel(tt, x, v):
            T = exc(tt)
            extra = excess * np.exp(-(np.abs(v) / v_s) ** delta) * np.tanh(eta * v) + c_q * v * np.abs(v)
            return (T - C * v - d.regularized_torque(x, v, gam, eta) - Tc * np.tanh(eta * v) - extra) / J
    else:
        def accel(tt, x, v):
            T = exc(tt)
            return (T - C * v - d.regularized_torque(x, v, gam, eta) - Tc * np.tanh(eta * v)) / J

    def rhs(tt, y):
        return np.array([y[1], accel(tt, y[0], y[1])])

    knots = np.unique(np.clip(np.concatenate([[0.0], exc.times, [t_end]]), 0.0, t_end))
    theta = np.empty(len(samples))
    omega = np.empty(len(samples))
    y = np.array([x0, v0], dtype=float)
    for a, b in zip(knots[:-1], knots[1:]):  # integrate between forcing knots (kinks in T)
        if b <= a:
            continue
        sol = solve_ivp(rhs, (a, b), y, method=method, rtol=rtol, atol=atol, dense_output=True,
                        max_step=max_step)
        if not sol.success:
            raise SimulationError(f"regularized solver failed at t = {a}: {sol.message}")
        sel = (samples >= a) & ((samples < b) | ((b >= t_end) & (samples <= b)))
        if np.any(sel):
            ys = sol.sol(samples[sel])
            theta[sel], omega[sel] = ys[0], ys[1]
        y = sol.y[:, -1]
    alpha = accel(samples, theta, omega)
    return theta, omega, alpha
