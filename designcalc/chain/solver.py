"""Event-segmented integration of a torsional chain: the exact fast path and the DOP853 reference.

Between events every element stays in one mode, so the chain is linear, ẏ = A y + B u(t)
(:func:`designcalc.chain.kernels.mode_system`). The events of every active nonlinearity end a
segment (:func:`designcalc.chain.kernels.event_rows`):

* clutch damper slipping (s = ±1): the relative angle reaches the lower or upper edge of its
  segment (a stage change, Krak 2016, Eq. 17), or the relative velocity reaches zero (reversal
  or stick);
* clutch damper stuck (s = 0, a rigid link): the constraint torque λ leaves the band
  [T_K−(δ) − H−(δ), T_K+(δ) + H+(δ)] (release in the direction of the excess);
* clearance contact or gear mesh: δ reaches ±b/2 (contact closes or opens);
* input knots (kinks of a torque table or of a speed profile) end a segment.

The mode is explicit loop state. After every event the stuck set is made consistent: every
clutch damper at rest is tentatively stuck, the constraint torques are solved from the KKT
system, and the one most outside its band is released in the direction of the excess, until all
remaining stuck elements are inside their bands (the multi-DOF form of the SDOF rest decision of
:mod:`designcalc.sdof.exact`). A bounce on a preload edge whose relative speed has fallen
below ``v_snap`` [rad/s] is treated as a rest on the edge (it would otherwise accumulate events).

The model tables (:func:`_tables`), the mode's linear system, the event functions and these mode
decisions (:func:`~designcalc.chain.kernels.start_mode`, :func:`~designcalc.chain.kernels.next_mode`:
:func:`~designcalc.chain.kernels.apply_event` and :func:`~designcalc.chain.kernels.make_consistent`)
live once, in :mod:`designcalc.chain.kernels`, and both integration paths call them, as the
single-inertia exact and reference solvers share :mod:`designcalc.sdof.events`. The paths differ
only in how a linear segment is integrated:

* the exact fast path (``method = "expm"``, :func:`designcalc.chain.kernels.run_expm`, compiled)
  steps it with the matrix exponential of the mode (A, B and Aⁱ/i! computed once per mode and
  cached), detects and locates the events on the exact Taylor polynomial of every event function
  and samples the output on the way;
* the reference (:class:`_Runner`, ``method = "DOP853"`` or another scipy method) integrates it
  with scipy's ``solve_ivp`` at a tight tolerance and its event finder, plus a search for the
  crossings inside a step that the endpoint sign test missed. Energy bookkeeping: the input work W
  (loads and prescribed motions) and the dissipation D (viscous, contact damping, stage damping,
  hysteresis) are integrated as two extra states, so that KE + V − (KE + V)(0) = W − D can be
  checked to the integration tolerance.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..errors import InputError, SimulationError
from ..timegrid import sample_times
from . import kernels
from .elements import AppliedTorque, ClearanceContact, ClutchDamperCoupling
from .model import ChainModel
from .metrics import chain_metrics
from .results import ChainEvent, ChainResponse


#: a clutch damper at rest within this distance [rad] of a preload angle rests on the preload (its
#: stick band is the preload's): a hub bouncing on a preload edge under a torque inside the jump
#: (for example the arm mode forcing the hub through the spline) otherwise chatters with
#: penetrations of ~1e-10 rad and never reaches the snap speed; 1e-9 rad is 6e-8°, far below any
#: physical resolution
EDGE_SNAP = 1e-9

#: the expm fast path takes at most this many steps in one linear segment (a segment needing more
#: is a time-scale disproportion, reported instead of stepping for minutes)
MAX_SEGMENT_STEPS = 2_000_000

#: modes kept in the fast path's mode cache (their A, B, forces and Taylor matrices)
MODE_CACHE = 256


class _Runner:
    """The DOP853 reference path (any scipy ``solve_ivp`` method): the model, the mode's linear
    system and every mode decision are the fast path's (:mod:`designcalc.chain.kernels` on the
    tables of :func:`_tables`: :func:`~designcalc.chain.kernels.mode_slot` for A, B and the element
    forces, :func:`~designcalc.chain.kernels.event_rows` and
    :func:`~designcalc.chain.kernels.event_vectors` for the event functions,
    :func:`~designcalc.chain.kernels.start_mode` and :func:`~designcalc.chain.kernels.next_mode`
    after every segment); only the integration is this class's own: scipy integrates each
    segment with its event functions, a crossing inside a step that the endpoint sign test missed
    is searched for (:meth:`missed_event`), and the input work W and dissipation D ride along as
    two extra states."""

    def __init__(self, model: ChainModel, rtol: float, atol: float, method: str, v_snap: float,
                 track_energy: bool):
        self.m = model
        self.rtol, self.atol, self.method = rtol, atol, method
        self.v_snap = v_snap
        self.track = track_energy
        self.G = model.kinematics
        self.f, self.p = model.free, model.prescribed
        self.nf, self.np = len(self.f), len(self.p)
        self.tab, self.geo, self.cache = _tables(model)
        ne = len(model.couplings)
        self.ne = ne
        self.rows = np.zeros((3 * ne + 2, 6), dtype=np.int64)
        self.rowf = np.zeros(3 * ne + 2)
        self.evf = np.empty((64, 2))
        self.evi = np.empty((64, 3), dtype=np.int64)
        self.nev = 0
        self._fired_now = set()

    def reserve(self):
        """Room in the event buffers for one more mode decision (at most 11 events per element)."""
        need = self.nev + 16 * self.ne + 16
        if need > len(self.evf):
            cap = 2 * need
            evf, evi = np.empty((cap, 2)), np.empty((cap, 3), dtype=np.int64)
            evf[:self.nev], evi[:self.nev] = self.evf[:self.nev], self.evi[:self.nev]
            self.evf, self.evi = evf, evi

    # ---------------------------------------------------------------- one segment
    def functions(self):
        """The current mode's segment: A, B, F_y, F_u, the right-hand side (with W and D), the
        event functions, their specs (quantity, offset, direction, row) and a vectorized
        evaluator of all event functions."""
        mj, ms, tab = self.mj, self.ms, self.tab
        kind, par, seg = tab[0], tab[1], tab[2]
        slot = kernels.mode_slot(mj, ms, tab, self.cache)
        A, B, F_y, F_u = (self.cache[i][slot].copy() for i in (2, 3, 4, 5))
        nf, np_ = self.nf, self.np
        m = self.m
        ne = self.ne
        cvec = np.zeros(ne)
        fric = []
        for e in range(ne):
            if kind[e] == kernels.K_CLUTCH and ms[e] == 0:
                continue  # a stuck clutch damper dissipates nothing (a rigid link)
            _, c, _, s, ha, hk = kernels.element_law(e, mj, ms, kind, par, seg)
            cvec[e] = c
            if s != 0:
                fric.append((e, s, ha, hk))
        G, f, p = self.G, self.f, self.p
        track = self.track
        n_all = len(m.inertias)

        uf = m.input_function(self._t0)
        self._uf = uf

        # z = (q_f, q̇_f, q_p, q̇_p, q̈_p, Q_f, 1) = (y, u); one matrix gives ẏ and the two
        # quadratic forms of the input power and the dissipation
        nu = m.n_inputs
        nz = 2 * nf + nu
        Sq = np.zeros((n_all, nz))
        Sv = np.zeros((n_all, nz))
        Sq[f, np.arange(nf)] = 1.0
        Sv[f, nf + np.arange(nf)] = 1.0
        Sq[p, 2 * nf + np.arange(np_)] = 1.0
        Sv[p, 2 * nf + np_ + np.arange(np_)] = 1.0
        Gq, Gv = G @ Sq, G @ Sv
        Fz = np.hstack([F_y, F_u])
        W_in = np.zeros((nz, nz))
        W_in[nf + np.arange(nf), 2 * nf + 3 * np_ + np.arange(nf)] = 1.0  # Q_f · q̇_f
        W_in += Sv[p].T @ G[:, p].T @ Fz                                   # driver power
        W_d = (Gv.T * cvec) @ Gv
        one = np.zeros(nz)
        one[-1] = 1.0
        for e, s, ha, hk in fric:  # s (h_a + h_k δ) δ̇
            W_d += s * (ha * np.outer(one, Gv[e]) + hk * np.outer(Gq[e], Gv[e]))
        R = np.vstack([np.hstack([A, B]), W_in, W_d]) if track else np.hstack([A, B])
        n2 = 2 * nf
        zero2 = np.zeros(2)

        def rhs(t, yy):
            z = np.concatenate((yy[:n2], uf(t)))
            r = R @ z
            if not track:
                return np.concatenate((r, zero2))
            return np.concatenate((r[:n2], r[n2:].reshape(2, nz) @ z))

        # the event functions g = quantity − offset of the mode (the kernels' rows)
        rows, rowf = self.rows, self.rowf
        nr = kernels.event_rows(mj, ms, self._y0, uf(self._t0), EDGE_SNAP, tab, self.geo, nf, np_, rows, rowf)
        gy, gu = kernels.event_vectors(rows, nr, F_y, F_u, tab[6], tab[7], nf, np_)
        offs = rowf[:nr].copy()
        specs = [(int(rows[r, 0]), float(offs[r]), int(rows[r, 2]), r) for r in range(nr)]

        def make(r):
            g_y, g_u, off = gy[r], gu[r], float(offs[r])

            def fun(t, yy):
                return float(g_y @ yy[:n2] + g_u @ uf(t)) - off

            fun.terminal = True
            fun.direction = int(rows[r, 2])
            return fun

        def values(Y, U):
            """Event functions at many points: Y (2nf+2, n), U (n_u, n) -> (n_events, n)."""
            return gy @ Y[:n2] + gu @ U - offs[:, None]

        events = [make(r) for r in range(nr)]
        return (A, B, F_y, F_u), rhs, events, specs, values

    def missed_event(self, sol, specs, values, t0, t1):
        """A crossing that scipy's endpoint sign test missed (a double crossing inside one step,
        e.g. a contact that opens and closes again within a step): the event functions are
        evaluated at three interior points of every step. Returns (time, event row) or None."""
        if not specs:
            return None
        ts = sol.t
        if len(ts) < 2:
            return None
        frac = np.array([0.25, 0.5, 0.75])
        pts = (ts[:-1, None] + np.diff(ts)[:, None] * frac[None, :]).ravel()
        pts = np.concatenate([pts, ts[1:]])
        pts = np.sort(pts[(pts > t0) & (pts <= t1)])
        if len(pts) == 0:
            return None
        Y = sol.sol(pts)
        U = self.m.inputs_many(pts)
        vals = values(Y, U)
        best = None
        for r, (qty, off, direction, tag) in enumerate(specs):
            tol = 1e-10 * (abs(off) + 1e-3) if qty != kernels.Q_DDOT else 1e-9 + 10 * abs(off)
            bad = np.nonzero(direction * vals[r] > tol)[0]
            if len(bad) == 0:
                continue
            n = int(bad[0])
            if n == len(pts) - 1 and pts[n] >= t1 and tag in self._fired_now:
                continue  # the located event itself
            lo = pts[n - 1] if n > 0 else t0
            hi = pts[n]

            def g(x, r=r):
                yy = sol.sol(x)
                return direction * values(yy[:, None], self._uf(float(x))[:, None])[r, 0]

            # the crossing lies in (lo, hi]: bracket it on a fine grid. A function that starts a
            # rounding error on the event side (left there by the previous located event) but
            # moves away first is bracketed from its minimum; one that never leaves the event
            # side fires at once.
            xs = np.linspace(lo, hi, 33)
            gs = np.array([g(x) for x in xs])
            i = int(np.nonzero(gs > tol)[0][0]) if np.any(gs > tol) else len(xs) - 1
            jmin = int(np.argmin(gs[:i])) if i > 0 else 0
            if i > 0 and gs[jmin] < 0:
                tr = brentq(g, xs[jmin], xs[i], xtol=1e-15, rtol=4 * np.finfo(float).eps)
            else:
                tr = lo
            if best is None or tr < best[0]:
                best = (tr, tag)
        if best is not None and best[0] >= t1 * (1 - 1e-15) and best[1] in self._fired_now:
            return None
        return best

    # ---------------------------------------------------------------- main loop
    def run(self, t_end, samples, max_events):
        m = self.m
        nf, np_ = self.nf, self.np
        tab, cache = self.tab, self.cache
        theta0, omega0, y0, self.mj, self.ms = _initial(m)
        mj, ms = self.mj, self.ms
        was_stuck = np.zeros(self.ne, dtype=np.bool_)
        y = np.concatenate([y0, [0.0, 0.0]])
        # clutch dampers at rest start tentatively stuck (only their sticks are events)
        self.reserve()
        self.nev = kernels.start_mode(y, m.inputs(0.0), mj, ms, was_stuck, EDGE_SNAP, tab, cache, nf, np_,
                                      self.evf, self.evi, 0)
        knots = np.unique(np.concatenate([m.knots[(m.knots > 0) & (m.knots < t_end)], [t_end]]))
        ns = len(samples)
        n_all = len(m.inertias)
        theta = np.zeros((n_all, ns))
        omega = np.zeros((n_all, ns))
        alpha = np.zeros((n_all, ns))
        force = np.zeros((len(m.couplings), ns))
        energy = np.zeros((2, ns))
        k = 0
        t = 0.0
        stall = 0
        scale = np.concatenate([np.full(nf, self.atol), np.full(nf, self.atol * 1e3), [1e-9, 1e-9]])
        while t < t_end:
            if self.nev > max_events:
                raise SimulationError(f"more than {max_events} events before t = {t:.6g} s")
            t_lim = float(knots[np.searchsorted(knots, t, side="right")])
            self._t0, self._y0 = t, y
            (A, B, F_y, F_u), rhs, evs, specs, values = self.functions()
            with np.errstate(all="ignore"), warnings.catch_warnings():
                # a degenerate input (a speed step over 1e-300 s) overflows inside the step-size
                # control; its failure is reported below in one line, not as numpy warnings
                warnings.simplefilter("ignore", RuntimeWarning)
                sol = solve_ivp(rhs, (t, t_lim), y, method=self.method, rtol=self.rtol, atol=scale,
                                events=evs or None, dense_output=True)
            if not sol.success:
                raise SimulationError(f"chain solver failed at t = {t:.6g} s: {sol.message}")
            t1 = float(sol.t[-1])
            fired = []
            if sol.status == 1:  # stopped by a terminal event: every recorded root is at t1
                fired = [r for r, te in enumerate(sol.t_events) if len(te)]
            self._fired_now = set(fired)
            missed = self.missed_event(sol, specs, values, t, t1)
            if missed is not None:
                t1, r = missed
                fired = [r]
            final = not fired and t_lim >= t_end
            while k < ns and (samples[k] < t1 or (final and samples[k] <= t_end)):
                yy = sol.sol(samples[k])
                u = self._uf(samples[k])
                yq = yy[:2 * nf]
                q, v = m.full_state(yq, u)
                theta[:, k], omega[:, k] = q, v
                acc = A @ yq + B @ u
                alpha[self.f, k] = acc[nf:]
                alpha[self.p, k] = u[2 * np_:3 * np_]
                force[:, k] = F_y @ yq + F_u @ u
                energy[:, k] = yy[2 * nf:]
                k += 1
            y = sol.sol(t1).copy() if fired and t1 < sol.t[-1] else sol.y[:, -1].copy()
            stall = stall + 1 if t1 <= t else 0
            if stall > 50:
                raise SimulationError(f"chain solver stalled at t = {t:.6g} s (events repeat without progress)")
            t = t1 if fired else t_lim
            # the mode after the located events, or after an input knot (may release a stick)
            self.reserve()
            self.nev = kernels.next_mode(t, t_end, np.array(fired, dtype=np.int64), len(fired), self.rows, y,
                                         m.inputs(t), mj, ms, was_stuck, EDGE_SNAP, self.v_snap, tab, cache,
                                         nf, np_, self.evf, self.evi, self.nev)
        while k < ns:
            u = m.inputs(samples[k])
            q, v = m.full_state(y[:2 * nf], u)
            theta[:, k], omega[:, k] = q, v
            k += 1
        raw = _raw_events(m, self.evf[:self.nev], self.evi[:self.nev])
        return theta, omega, alpha, force, energy, raw, (theta0, omega0)


def _tables(model: ChainModel):
    """The chain as the compiled kernels see it (:mod:`designcalc.chain.kernels`): element kinds,
    laws and segment tables (``tab``), geometry for the event offsets (``geo``) and an empty mode
    cache (``cache``); all SI."""
    G = model.kinematics
    f, p = model.free, model.prescribed
    nf = len(f)
    nu = model.n_inputs
    cs = model.couplings
    ne = len(cs)
    kind = np.zeros(ne, dtype=np.int64)
    par = np.zeros((ne, 3))
    nedge = np.zeros(ne, dtype=np.int64)
    npre = np.zeros(ne, dtype=np.int64)
    clutch = [e for e, c in enumerate(cs) if isinstance(c, ClutchDamperCoupling)]
    smax = max([len(cs[e].damper.segments.edges) for e in clutch], default=0) + 1
    pmax = max([len(cs[e].preload_angles) for e in clutch], default=0) + 1
    seg = np.zeros((ne, 5, smax))
    pre = np.zeros((ne, pmax))
    radix = 1
    for e, c in enumerate(cs):
        if isinstance(c, ClutchDamperCoupling):
            sg = c.damper.segments
            kind[e] = kernels.K_CLUTCH
            par[e, 2] = c.damper.stage_damping
            n = len(sg.edges)
            nedge[e] = n
            seg[e, 0, :n + 1], seg[e, 1, :n + 1] = sg.tk_a, sg.tk_k
            seg[e, 2, :n + 1], seg[e, 3, :n + 1] = sg.h_a, sg.h_k
            seg[e, 4, :n] = sg.edges
            pa = c.preload_angles
            npre[e] = len(pa)
            pre[e, :len(pa)] = pa
            radix *= 3 * (n + 1)
        elif isinstance(c, ClearanceContact):
            kind[e] = kernels.K_CONTACT
            par[e] = (c.stiffness, c.damping, c.half_gap)
            radix *= 3
        else:
            law = c.law(0)
            par[e, 0], par[e, 1] = law.k, law.c
    M = np.ascontiguousarray(np.diag(model.mass_matrix))
    tab = (kind, par, seg, nedge, pre, npre, np.ascontiguousarray(G[:, f]), np.ascontiguousarray(G[:, p]), M)
    names = model.names
    geo = (np.array([names.index(c.a) for c in cs], dtype=np.int64),
           np.array([names.index(c.b) for c in cs], dtype=np.int64),
           np.array([max(c.radius_a, c.radius_b) for c in cs], dtype=float),
           np.asarray(f, dtype=np.int64), np.asarray(p, dtype=np.int64))
    cap = int(min(radix, MODE_CACHE))
    n = 2 * nf
    cache = (np.zeros(cap, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros((cap, n, n)),
             np.zeros((cap, n, nu)), np.zeros((cap, ne, n)), np.zeros((cap, ne, nu)),
             np.zeros((cap, kernels.TAYLOR_TERMS + 1, n, n)), np.zeros(cap))
    return tab, geo, cache


def _input_pieces(model: ChainModel, breaks: np.ndarray) -> np.ndarray:
    """Quadratic pieces of u(t) between the breakpoints: UC[i] = (C0, C1, C2) with
    u = C0 + C1 τ + C2 τ², τ = t − breaks[i], from u at τ = H/4, H/2, 3H/4 of each piece (exact for
    the fast path's inputs: piecewise-linear torque tables, drags, ground, driven inertias without
    firing fluctuation, whose angle is piecewise quadratic)."""
    t0, H = breaks[:-1], np.diff(breaks)
    d = H / 4.0
    U = model.inputs_many(np.concatenate([t0 + d, t0 + 2 * d, t0 + 3 * d]))  # (nu, 3 n)
    n = len(t0)
    ua, ub, uc = U[:, :n].T, U[:, n:2 * n].T, U[:, 2 * n:].T
    tb = (2 * d)[:, None]
    c2 = (ua - 2.0 * ub + uc) / (2.0 * (d * d)[:, None])
    c1 = (uc - ua) / (2.0 * d[:, None]) - 2.0 * c2 * tb
    c0 = ub - c1 * tb - c2 * tb * tb
    return np.ascontiguousarray(np.stack([c0, c1, c2], axis=1))


def _stage_names(model: ChainModel, e: int, deltas: np.ndarray, above: np.ndarray) -> list[str]:
    """``stage_at(δ, above).short`` of clutch damper e at many δ [rad]."""
    stages = [st for st in model.couplings[e].damper.stages if not st.preload]
    lo = np.array([st.lower for st in stages])
    hi = np.array([st.upper for st in stages])
    d, a = deltas[:, None], above[:, None]
    inside = ((lo < d) & (d < hi)) | (a & (d == lo)) | (~a & (d == hi))
    return [stages[int(i)].short for i in np.argmax(inside, axis=1)]


def _initial(model: ChainModel):
    """θ(0), θ̇(0) of all inertias, y(0) = (q_f, q̇_f) and the initial mode as the kernels' arrays
    (``mj`` the segment of a clutch damper, ``ms`` its slip direction or a contact's side)."""
    theta0, omega0 = model.initial_state()
    f = model.free
    y = np.ascontiguousarray(np.concatenate([theta0[f], omega0[f]]))
    mode = model.initial_mode(theta0, omega0)
    ne = len(model.couplings)
    mj = np.zeros(ne, dtype=np.int64)
    ms = np.zeros(ne, dtype=np.int64)
    for e, md in enumerate(mode):
        if isinstance(md, tuple):
            mj[e], ms[e] = md
        else:
            ms[e] = md
    return theta0, omega0, y, mj, ms


def _raw_events(model: ChainModel, evf: np.ndarray, evi: np.ndarray) -> list[tuple]:
    """The recorded events (the kernels' ``record``: time, δ; kind, element, aux) as
    (time [s], kind, element, δ, state) with the stage name of a clutch damper (above the angle
    for aux > 0) or the side of a contact."""
    nev = len(evf)
    state = [""] * nev
    for e in set(evi[:, 1].tolist()):
        sel = np.nonzero(evi[:, 1] == e)[0]
        if isinstance(model.couplings[e], ClutchDamperCoupling):
            names = _stage_names(model, e, evf[sel, 1], evi[sel, 2] > 0)
        else:
            names = ["drive" if a > 0 else "coast" for a in evi[sel, 2]]
        for i, nm in zip(sel, names):
            state[i] = nm
    return [(float(t), kernels.EVENT_KINDS[int(kd)], int(e), float(d), st)
            for (t, d), (kd, e, _), st in zip(evf.tolist(), evi.tolist(), state)]


def _integrate_expm(model: ChainModel, samples: np.ndarray, t_end: float, v_snap: float, max_events: int):
    """The exact fast path: the compiled event loop :func:`designcalc.chain.kernels.run_expm`."""
    theta0, omega0, y, mj, ms = _initial(model)
    ne = len(model.couplings)
    tab, geo, cache = _tables(model)
    knots = model.knots
    breaks = np.unique(np.concatenate([[0.0], knots[(knots > 0) & (knots < t_end)], [t_end]]))
    UC = _input_pieces(model, breaks)
    ns = len(samples)
    n_all = len(model.inertias)
    theta, omega = np.zeros((n_all, ns)), np.zeros((n_all, ns))
    alpha, force = np.zeros((n_all, ns)), np.zeros((ne, ns))
    cap = max_events + 8 * ne + 16
    evf = np.empty((cap, 2))
    evi = np.empty((cap, 3), dtype=np.int64)
    status, tt, k, nev = kernels.run_expm(y, mj, ms, np.zeros(ne, dtype=np.bool_), tab, cache, geo, breaks, UC,
                                          float(t_end), samples, EDGE_SNAP, v_snap, max_events,
                                          MAX_SEGMENT_STEPS, theta, omega, alpha, force, evf, evi, 0)
    if status == kernels.TOO_MANY_EVENTS:
        raise SimulationError(f"more than {max_events} events before t = {tt:.6g} s")
    if status == kernels.TOO_MANY_STEPS:
        raise SimulationError(f"chain solver: a linear segment needs {tt:.3g} steps of its fastest mode, more "
                              f"than {MAX_SEGMENT_STEPS:.0e}")
    if status == kernels.STALLED:
        raise SimulationError(f"chain solver stalled at t = {tt:.6g} s (events repeat without progress)")
    if k < ns:  # samples after t_end: the final state
        U = model.inputs_many(samples[k:])
        for kk in range(k, ns):
            q, v = model.full_state(y, U[:, kk - k])
            theta[:, kk], omega[:, kk] = q, v
    raw = _raw_events(model, evf[:nev], evi[:nev])
    return theta, omega, alpha, force, np.zeros((2, ns)), raw, (theta0, omega0)


def integrate_at(model: ChainModel, samples: np.ndarray, t_end: float, *, method: str = "expm",
                 rtol: float = 1e-10, atol: float = 1e-12, v_snap: float = 1e-9, max_events: int = 200_000,
                 track_energy: bool = False):
    """Integrate from t = 0 to ``t_end`` and sample at arbitrary increasing ``samples`` [s]
    (the engine of :func:`simulate_chain`, for callers with their own time base such as the
    diagnosis' measured samples). Options as :func:`simulate_chain` (``method`` "expm" or a
    scipy method, not "auto").

    Returns
    -------
    tuple
        θ, θ̇, θ̈ (n_inertias, n), coupling forces (n_couplings, n), energy accumulators (2, n),
        raw events, and the initial state (θ(0), θ̇(0)).
    """
    samples = np.ascontiguousarray(samples, dtype=float)
    if method == "expm":
        return _integrate_expm(model, samples, t_end, v_snap, max_events)
    runner = _Runner(model, rtol, atol, method, v_snap, track_energy)
    return runner.run(t_end, samples, max_events)


def simulate_chain(model: ChainModel, duration: float, sample_period: float, rtol: float = 1e-10,
                   atol: float = 1e-12, method: str = "DOP853", v_snap: float = 1e-9,
                   max_events: int = 200_000, track_energy: bool = True) -> ChainResponse:
    """Simulate a chain from t = 0 to ``duration``.

    Parameters
    ----------
    model : ChainModel
        The chain.
    duration : float
        Simulated time [s].
    sample_period : float
        Output sample period [s].
    rtol, atol : float
        Integration tolerances [-] and [rad] (velocities use 1e3·atol [rad/s]).
    method : str
        scipy ``solve_ivp`` method between events; DOP853 (explicit, 8th order) is the reference.
        "Radau" or "LSODA" help when very stiff contacts make DOP853 slow. "expm" is the fast
        path: exact matrix-exponential propagation of each linear segment (inputs must be
        polynomial in time between knots: no firing fluctuation), no energy bookkeeping.
        "auto" (the case files' default) takes expm when the inputs allow it, else DOP853.
    v_snap : float
        Relative speed [rad/s] below which a bounce on a preload edge is a rest.
    max_events : int
        Abort when more events occur.
    track_energy : bool
        Integrate input work and dissipation (for the energy balance).

    Returns
    -------
    ChainResponse
    """
    t = sample_times(duration, sample_period)
    if method == "auto":
        method = "expm" if model.polynomial_inputs else "DOP853"
    if method == "expm":
        track_energy = False  # the exact propagation carries no energy accumulators
        if not model.polynomial_inputs:
            raise InputError("simulation.solver", "expm", "the exact fast path needs polynomial inputs: a driven "
                             "inertia with a firing fluctuation needs DOP853")
    theta, omega, alpha, force, energy, raw, (theta0, omega0) = integrate_at(
        model, t, duration, method=method, rtol=rtol, atol=atol, v_snap=v_snap, max_events=max_events,
        track_energy=track_energy)
    events = [ChainEvent(time=float(time), kind=_KIND[kind], element=model.couplings[e].name,
                         delta=float(d), state=state) for time, kind, e, d, state in raw]
    # output torque: transmitted to b, r_b F
    torques = force * np.array([c.radius_b for c in model.couplings])[:, None]
    loads = np.array([ld.table(t) if isinstance(ld, AppliedTorque) else np.full(len(t), ld(0.0))
                      for ld in model.loads]).reshape(len(model.loads), len(t))
    resp = ChainResponse(model=model, method=method, t=t, theta=theta, omega=omega, alpha=alpha,
                         coupling_torque=torques, coupling_force=force, load_torque=loads,
                         work_in=energy[0] if track_energy else np.full(len(t), np.nan),
                         dissipated=energy[1] if track_energy else np.full(len(t), np.nan),
                         events=tuple(events), metrics=None)
    return resp.with_metrics(chain_metrics(resp))


_KIND = {"stage": "stage", "reversal": "reversal", "stick": "stick", "release": "release",
         "close": "contact_close", "open": "contact_open"}


__all__ = ["simulate_chain", "integrate_at"]

