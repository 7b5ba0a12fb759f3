"""Reference solutions of the single-inertia rig with scipy, for independent checks.

* :func:`run_event_located`: between events the right-hand side is smooth (one segment of the
  damper, one slip direction), so DOP853 at rtol = 1e-12 is accurate to ~1e-11 rad; stage
  transitions and velocity reversals are located by scipy's event finder, sticking and release use
  the same rules as the exact solver. This is independent of the closed-form segment solutions of
  :mod:`designcalc.solvers.sdof_exact`.
* :func:`run_regularized`: Krak 2016's approach, the smoothed model of Eq. 19 with tanh steps,
  integrated with an implicit stiff solver (Radau). It cannot stick (it creeps at a speed of order
  (T − T_K)/(H η)) and converges to the exact solution as γ and η grow.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import SimulationError
from .sdof_exact import (EV_RELEASE, EV_REVERSAL, EV_STAGE, EV_STICK, forcing_at, release_time,
                         rest_decision, trapped_on_edge, about_to_reverse)


def run_event_located(model, samples, t_end, rtol=1e-12, max_events=200_000, snap=1e-12):
    """Event-located DOP853 solution sampled at ``samples`` [s].

    Returns
    -------
    (theta, omega, alpha, slip, events) : ndarrays; events rows are (time, kind, θ, segment).
    """
    seg = model.damper.segments
    edges, tk_a, tk_k = seg.edges, seg.tk_a, seg.tk_k
    h_a = seg.h_a + model.coulomb_torque
    h_k = seg.h_k
    times, torques = model.excitation.times, model.excitation.torques
    J, C, cs = model.inertia, model.damping, model.damper.stage_damping
    x, v = model.initial_state()
    ns = len(samples)
    out = np.zeros((ns, 4))
    events = []
    k = 0
    t = 0.0
    scale = max(abs(x), float(np.max(np.abs(edges))), 1e-6)
    atol = 1e-14 * scale
    if v > 0:
        s, j = 1, int(np.searchsorted(edges, x, side="right"))
    elif v < 0:
        s, j = -1, int(np.searchsorted(edges, x, side="left"))
    else:
        s, j = rest_decision(x, forcing_at(0.0, times, torques)[0], edges, tk_a, tk_k, h_a, h_k)
        j = int(j)

    def rhs_factory(j, s):
        a0, a1 = tk_a[j] + s * h_a[j], tk_k[j] + s * h_k[j]
        ce = C + cs * tk_k[j]

        def rhs(tt, y):
            T = forcing_at(tt, times, torques)[0]
            return [y[1], (T - ce * y[1] - a0 - a1 * y[0]) / J]

        return rhs

    while t < t_end:
        if len(events) > max_events:
            raise SimulationError(f"reference solver: more than {max_events} events")
        if s == 0:
            tr, s_new, j_new = release_time(t, x, t_end, times, torques, edges, tk_a, tk_k, h_a, h_k)
            t1 = min(tr, t_end)
            while k < ns and (samples[k] < t1 or (t1 >= t_end and samples[k] <= t_end)):
                out[k] = (x, 0.0, 0.0, 0.0)
                k += 1
            if tr >= t_end:
                break
            t, s, j, v = tr, int(s_new), int(j_new), 0.0
            events.append((t, EV_RELEASE, x, j))
            continue
        _, _, t_knot = forcing_at(t, times, torques)
        t_lim = min(t_knot, t_end)
        rhs = rhs_factory(j, s)
        evs = []

        def ev_velocity(tt, y):
            return y[1]

        ev_velocity.terminal = True
        ev_velocity.direction = -s
        evs.append(ev_velocity)
        edge = None
        if s > 0 and j < len(edges):
            edge = edges[j]
        elif s < 0 and j > 0:
            edge = edges[j - 1]
        if edge is not None:
            def ev_edge(tt, y, edge=edge):
                return y[0] - edge

            ev_edge.terminal = True
            ev_edge.direction = s
            evs.append(ev_edge)
        sol = solve_ivp(rhs, (t, t_lim), [x, v], method="DOP853", rtol=rtol, atol=[atol, atol * 100],
                        events=evs, dense_output=True)
        if not sol.success:
            raise SimulationError(f"reference solver failed at t = {t}: {sol.message}")
        t1 = float(sol.t[-1])
        hit_v = len(sol.t_events[0]) > 0
        hit_e = len(sol.t_events) > 1 and len(sol.t_events[1]) > 0
        final = not hit_v and not hit_e and t_lim >= t_end
        while k < ns and (samples[k] < t1 or (final and samples[k] <= t_end)):
            y = sol.sol(samples[k])
            out[k] = (y[0], y[1], rhs(samples[k], y)[1], s)
            k += 1
        x, v = float(sol.y[0, -1]), float(sol.y[1, -1])
        t = t1
        if hit_e and (not hit_v or sol.t_events[1][0] <= sol.t_events[0][0]):
            x = edge
            j_old, j = j, j + s
            events.append((t, EV_STAGE, x, j))
            T = forcing_at(t, times, torques)[0]
            if about_to_reverse(x, v, s, j, T, J, C, cs, tk_a, tk_k, h_a, h_k):
                v = 0.0
                s, j = rest_decision(x, T, edges, tk_a, tk_k, h_a, h_k)
                s, j = int(s), int(j)
            elif trapped_on_edge(x, v, s, j, j_old, T, J, snap, tk_a, tk_k, h_a, h_k):
                v, s, j = 0.0, 0, int(np.searchsorted(edges, x, side="right"))
            if s == 0:
                events.append((t, EV_STICK, x, j))
        elif hit_v:
            v = 0.0
            T = forcing_at(t, times, torques)[0]
            s, j = rest_decision(x, T, edges, tk_a, tk_k, h_a, h_k)
            s, j = int(s), int(j)
            events.append((t, EV_REVERSAL if s != 0 else EV_STICK, x, j))
        else:
            t = t_lim
            if about_to_reverse(x, v, s, j, forcing_at(t, times, torques)[0], J, C, cs, tk_a, tk_k, h_a, h_k):
                v = 0.0
                s, j = rest_decision(x, forcing_at(t, times, torques)[0], edges, tk_a, tk_k, h_a, h_k)
                s, j = int(s), int(j)
                if s == 0:
                    events.append((t, EV_STICK, x, j))
    while k < ns:
        out[k] = (x, v, 0.0, s)
        k += 1
    ev = np.array(events, dtype=float).reshape(-1, 4)
    return out[:, 0], out[:, 1], out[:, 2], out[:, 3], ev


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
