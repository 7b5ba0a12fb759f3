"""Compiled core of the chain solver: the model's mode logic, and the exact fast path (``method = "expm"``).

The chain between events is linear, ẏ = A y + B u(t) (Saleh 2015, Eq. 1 and Li 2015, Eqs. 1–4 in
the [RECON] forms of ``equations.md`` §3–4; a stuck clutch damper a rigid link with the KKT
constraint torque of Krak 2016, Eq. 16), and the inputs are quadratic in time between knots, so
the augmented state z = (y, 1, τ, τ²/2) obeys ż = Ā z and z(t_k + x) = Σ Āⁱ z_k xⁱ/i! exactly.
Everything the solver does per step and per event runs here, on plain arrays (the tables of
``designcalc.chain.solver._tables``).

The mode logic, shared by both integration paths (the fast path below and the scipy/DOP853
reference ``designcalc.chain.solver._Runner``, which integrates the same segments differently):

* :func:`mode_system`: A, B and the element forces F = F_y y + F_u u of one mode (the KKT system
  of the stuck clutch dampers, the only construction of a mode's linear system), computed once
  per mode and kept in a mode cache (:func:`mode_slot`) with the Taylor matrices Aⁱ/i! and the
  fastest rate of the mode;
* :func:`event_rows`, :func:`event_vectors`: the event functions of a mode (stage edges, velocity
  zero, stick band, contact closing and opening), each linear in the state;
* :func:`start_mode`, :func:`next_mode`: the mode at t = 0 and after a segment: the located events
  applied (:func:`apply_event`) and the stuck set made consistent (:func:`make_consistent`, with
  :func:`band` and :func:`project`: the multi-DOF form of the SDOF rest decision of
  :mod:`designcalc.sdof.exact`).

The fast path: :func:`run_expm`, the event loop, stepping each linear segment with
Φ = expm(Ā h) (:func:`segment`), detecting crossings at the step ends and inside steps (cubic
Hermite of g and ġ), locating them by Brent's method on the exact Taylor polynomial, sampling the
output on the way, and deciding the next mode with :func:`next_mode`.

Modes are explicit state: ``mj[e]`` the segment of a clutch damper, ``ms[e]`` its slip direction
s ∈ {−1, 0, +1} (0 stuck) or a contact's side (−1 coast, 0 open, +1 drive). Units are SI
throughout (rad, rad/s, N·m, s; a gear mesh's δ in m and F in N). The functions take only floats,
ints and NumPy arrays, so they run compiled by numba (:mod:`designcalc._jit`) or as plain Python
with identical arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

#: element kinds of the tables
K_AFFINE, K_CLUTCH, K_CONTACT = 0, 1, 2
#: event quantities (g = quantity − offset): relative angle δ, relative speed δ̇, stuck torque λ
Q_DELTA, Q_DDOT, Q_LAM = 0, 1, 2
#: event tags
T_STAGE, T_VELOCITY, T_RELEASE, T_CLOSE, T_OPEN = 1, 2, 3, 4, 5
#: recorded event kinds (names in ``EVENT_KINDS``)
E_STAGE, E_REVERSAL, E_STICK, E_RELEASE, E_CLOSE, E_OPEN = 1, 2, 3, 4, 5, 6
EVENT_KINDS = {E_STAGE: "stage", E_REVERSAL: "reversal", E_STICK: "stick", E_RELEASE: "release",
               E_CLOSE: "close", E_OPEN: "open"}
#: status codes of :func:`run_expm`
OK, TOO_MANY_EVENTS, TOO_MANY_STEPS, STALLED = 0, 1, 2, 3
#: Taylor terms inside one step: (h ρ)^K/K! < 2e-18 for h ρ ≤ π/6
TAYLOR_TERMS = 16


# ------------------------------------------------------------------------------ linear algebra
@njit
def solve_small(M, R):
    """X with M X = R by Gaussian elimination with partial pivoting (M (n, n), R (n, m));
    returns (X, ok), ok False for a singular M."""
    n = M.shape[0]
    m = R.shape[1]
    a = M.copy()
    b = R.copy()
    for col in range(n):
        p = col
        best = abs(a[col, col])
        for r in range(col + 1, n):
            if abs(a[r, col]) > best:
                best = abs(a[r, col])
                p = r
        if best == 0.0:
            return b, False
        if p != col:
            for c in range(n):
                tmp = a[col, c]
                a[col, c] = a[p, c]
                a[p, c] = tmp
            for c in range(m):
                tmp = b[col, c]
                b[col, c] = b[p, c]
                b[p, c] = tmp
        piv = a[col, col]
        for r in range(col + 1, n):
            f = a[r, col] / piv
            if f != 0.0:
                for c in range(col, n):
                    a[r, c] -= f * a[col, c]
                for c in range(m):
                    b[r, c] -= f * b[col, c]
    for col in range(n - 1, -1, -1):
        piv = a[col, col]
        for c in range(m):
            acc = b[col, c]
            for k in range(col + 1, n):
                acc -= a[col, k] * b[k, c]
            b[col, c] = acc / piv
    return b, True


# ------------------------------------------------------------------------------ element laws
@njit
def element_law(e, mj, ms, kind, par, seg):
    """(k, c, f0, s, h_a, h_k) of element e in its mode: F = k δ + c δ̇ + f0 + s (h_a + h_k δ)
    (the piecewise-affine law of :mod:`designcalc.chain.elements`: a clutch damper's segment
    (Krak 2016, Eqs. 16–18, stage damping c_s K_D of Saleh 2015, Eq. 11), a clearance contact
    K (δ ∓ b/2) + C δ̇ when closed (Saleh 2015, Eq. 6), a spring or viscous damper k δ + c δ̇)."""
    if kind[e] == K_CLUTCH:
        j = mj[e]
        kj = seg[e, 1, j]
        return kj, par[e, 2] * kj, seg[e, 0, j], float(ms[e]), seg[e, 2, j], seg[e, 3, j]
    if kind[e] == K_CONTACT:
        side = ms[e]
        if side == 0:
            return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        return par[e, 0], par[e, 1], -side * par[e, 0] * par[e, 2], 0.0, 0.0, 0.0
    return par[e, 0], par[e, 1], 0.0, 0.0, 0.0, 0.0


@njit
def mode_system(mj, ms, kind, par, seg, Gf, Gp, mass, nu):
    """The linear system of one mode: ẏ = A y + B u, element forces F = F_y y + F_u u [N·m or N]
    (the stuck clutch dampers' rows hold their constraint torques λ = L_y y + L_u u).

    With y = (q_f, q̇_f) and u = (q_p, q̇_p, q̈_p, Q_f, 1), the free inertias obey
    M q̈_f = −G_fᵀ F + Q_f (Saleh 2015, Eq. 1; Li 2015, Eqs. 1–4), and a stuck clutch damper is a
    rigid link whose torque is solved from the KKT system (Krak 2016, Eq. 16, set-valued friction)

        [M  G_sᵀ] [q̈_f]   [r(q, q̇, t)]
        [G_s  0 ] [ λ ] = [−G_sp q̈_p ].
    """
    ne, nf = Gf.shape
    npres = Gp.shape[1]
    n = 2 * nf
    Fy = np.zeros((ne, n))
    Fu = np.zeros((ne, nu))
    nstuck = 0
    for e in range(ne):
        if kind[e] == K_CLUTCH and ms[e] == 0:
            nstuck += 1
            continue
        k, c, f0, s, ha, hk = element_law(e, mj, ms, kind, par, seg)
        kk = k + s * hk
        for i in range(nf):
            Fy[e, i] = kk * Gf[e, i]
            Fy[e, nf + i] = c * Gf[e, i]
        for i in range(npres):
            Fu[e, i] = kk * Gp[e, i]
            Fu[e, npres + i] = c * Gp[e, i]
        Fu[e, nu - 1] = f0 + s * ha
    stuck = np.empty(nstuck, dtype=np.int64)
    m = 0
    for e in range(ne):
        if kind[e] == K_CLUTCH and ms[e] == 0:
            stuck[m] = e
            m += 1
    nk = nf + nstuck
    kkt = np.zeros((nk, nk))
    rhs = np.zeros((nk, n + nu))
    for i in range(nf):
        kkt[i, i] = mass[i]
        for c in range(n):  # r = −G_fᵀ F + Q_f
            acc = 0.0
            for e in range(ne):
                acc -= Gf[e, i] * Fy[e, c]
            rhs[i, c] = acc
        for c in range(nu):
            acc = 0.0
            for e in range(ne):
                acc -= Gf[e, i] * Fu[e, c]
            rhs[i, n + c] = acc
        rhs[i, n + 3 * npres + i] += 1.0
    for m in range(nstuck):
        e = stuck[m]
        for i in range(nf):
            kkt[i, nf + m] = Gf[e, i]
            kkt[nf + m, i] = Gf[e, i]
        for i in range(npres):
            rhs[nf + m, n + 2 * npres + i] = -Gp[e, i]
    sol, _ = solve_small(kkt, rhs)
    A = np.zeros((n, n))
    B = np.zeros((n, nu))
    for i in range(nf):
        A[i, nf + i] = 1.0
        for c in range(n):
            A[nf + i, c] = sol[i, c]
        for c in range(nu):
            B[nf + i, c] = sol[i, n + c]
    for m in range(nstuck):
        e = stuck[m]
        for c in range(n):
            Fy[e, c] = sol[nf + m, c]
        for c in range(nu):
            Fu[e, c] = sol[nf + m, n + c]
    return A, B, Fy, Fu


@njit
def mode_key(mj, ms, kind, nedge):
    """An integer naming a mode (mixed radix over the elements)."""
    key = 0
    for e in range(kind.shape[0]):
        if kind[e] == K_CLUTCH:
            key = key * (3 * (nedge[e] + 1)) + 3 * mj[e] + ms[e] + 1
        elif kind[e] == K_CONTACT:
            key = key * 3 + ms[e] + 1
    return key


@njit
def mode_slot(mj, ms, tab, cache):
    """Slot of the current mode in the mode cache, filled on first use: A, B, F_y, F_u, the Taylor
    matrices Aⁱ/i! (i ≤ TAYLOR_TERMS) and the fastest rate max |eig A| [rad/s] of the mode. A full
    cache is overwritten round robin (it only saves recomputation)."""
    kind, par, seg, nedge, pre, npre, Gf, Gp, mass = tab
    nu = 3 * Gp.shape[1] + Gf.shape[1] + 1
    keys, count, Ac, Bc, Fyc, Fuc, Tac, wmax = cache
    key = mode_key(mj, ms, kind, nedge)
    cap = keys.shape[0]
    filled = min(count[0], cap)
    for i in range(filled):
        if keys[i] == key:
            return i
    slot = count[0] % cap
    count[0] += 1
    A, B, Fy, Fu = mode_system(mj, ms, kind, par, seg, Gf, Gp, mass, nu)
    keys[slot] = key
    Ac[slot] = A
    Bc[slot] = B
    Fyc[slot] = Fy
    Fuc[slot] = Fu
    n = A.shape[0]
    Tac[slot, 0] = np.eye(n)
    for i in range(1, TAYLOR_TERMS + 1):
        Tac[slot, i] = (A @ Tac[slot, i - 1]) / i
    ev = np.abs(np.linalg.eigvals(A.astype(np.complex128)))
    wmax[slot] = float(np.max(ev)) if ev.size > 0 and np.max(ev) > 0 else 0.0
    return slot


# ------------------------------------------------------------------------------ small helpers
@njit
def relative(e, Gf, Gp, y, u, nf, npres, order):
    """δ_e (order 0) or δ̇_e (order 1) from y = (q_f, q̇_f) and u (Li 2015, Eqs. 1–4: δ = R_a θ_a − R_b θ_b)."""
    acc = 0.0
    for i in range(nf):
        acc += Gf[e, i] * y[order * nf + i]
    for i in range(npres):
        acc += Gp[e, i] * u[order * npres + i]
    return acc


@njit
def search(edges, n, x, right):
    """np.searchsorted(edges[:n], x, side="right" if right else "left")."""
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        if edges[mid] < x or (right and edges[mid] == x):
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit
def band(e, delta, snap, seg, nedge, pre, npre):
    """Admissible stuck torque [lower, upper] [N·m] of clutch damper e at δ [rad]: the left and
    right limits [T_K−(δ) − H−(δ), T_K+(δ) + H+(δ)] (Krak 2016, Eq. 16), at the preload angle
    within ``snap`` [rad] of δ (``ClutchDamperCoupling.band``)."""
    if snap > 0.0 and npre[e] > 0:
        k = 0
        for i in range(1, npre[e]):
            if abs(pre[e, i] - delta) < abs(pre[e, k] - delta):
                k = i
        if abs(pre[e, k] - delta) <= snap:
            delta = pre[e, k]
    jr = search(seg[e, 4], nedge[e], delta, True)
    jl = search(seg[e, 4], nedge[e], delta, False)
    lo = seg[e, 0, jl] + seg[e, 1, jl] * delta - (seg[e, 2, jl] + seg[e, 3, jl] * delta)
    hi = seg[e, 0, jr] + seg[e, 1, jr] * delta + (seg[e, 2, jr] + seg[e, 3, jr] * delta)
    return lo, hi


@njit
def record(evf, evi, nev, t, kind, e, delta, aux):
    """Append an event (time [s], kind, element, δ, aux: +1/−1 stage side or contact side)."""
    if nev < evf.shape[0]:
        evf[nev, 0] = t
        evf[nev, 1] = delta
        evi[nev, 0] = kind
        evi[nev, 1] = e
        evi[nev, 2] = aux
    return nev + 1


@njit
def project(mj, ms, y, u, tab, nf, npres):
    """Set the relative velocity of every stuck clutch damper exactly to zero (M-orthogonal
    projection of q̇_f, M⁻¹ G_sᵀ (G_s M⁻¹ G_sᵀ)⁻¹ G_s q̇; the located velocity zero is exact only
    to the event tolerance)."""
    kind, par, seg, nedge, pre, npre, Gf, Gp, mass = tab
    ne = kind.shape[0]
    ns = 0
    for e in range(ne):
        if kind[e] == K_CLUTCH and ms[e] == 0:
            ns += 1
    if ns == 0:
        return
    idx = np.empty(ns, dtype=np.int64)
    m = 0
    for e in range(ne):
        if kind[e] == K_CLUTCH and ms[e] == 0:
            idx[m] = e
            m += 1
    S = np.zeros((ns, ns))
    r = np.zeros((ns, 1))
    for a in range(ns):
        r[a, 0] = relative(idx[a], Gf, Gp, y, u, nf, npres, 1)
        for b in range(ns):
            acc = 0.0
            for i in range(nf):
                acc += Gf[idx[a], i] * Gf[idx[b], i] / mass[i]
            S[a, b] = acc
    x, ok = solve_small(S, r)
    if not ok:
        return
    for i in range(nf):
        acc = 0.0
        for a in range(ns):
            acc += Gf[idx[a], i] * x[a, 0]
        y[nf + i] -= acc / mass[i]


@njit
def make_consistent(t, y, u, mj, ms, was_stuck, snap, tab, cache, nf, npres, evf, evi, nev):
    """Release stuck clutch dampers whose constraint torque is outside its band (in place on the
    mode; returns the event count). Every clutch damper at rest is tentatively stuck; the KKT
    torques λ are solved and the one most outside its band (Krak 2016, Eq. 16) is released in the
    direction of the excess, until all remaining stuck elements are inside their bands; then the
    stuck relative velocities are projected to zero."""
    kind, par, seg, nedge, pre, npre, Gf, Gp, mass = tab
    nu = 3 * Gp.shape[1] + Gf.shape[1] + 1
    ne = kind.shape[0]
    nclutch = 0
    for e in range(ne):
        if kind[e] == K_CLUTCH:
            nclutch += 1
    for _ in range(4 * nclutch + 4):
        any_stuck = False
        for e in range(ne):
            if kind[e] == K_CLUTCH and ms[e] == 0:
                any_stuck = True
        if not any_stuck:
            break
        slot = mode_slot(mj, ms, tab, cache)
        Fy, Fu = cache[4][slot], cache[5][slot]
        worst, excess, direction = -1, 0.0, 0
        for e in range(ne):
            if not (kind[e] == K_CLUTCH and ms[e] == 0):
                continue
            lam = 0.0
            for c in range(2 * nf):
                lam += Fy[e, c] * y[c]
            for c in range(nu):
                lam += Fu[e, c] * u[c]
            lo, hi = band(e, relative(e, Gf, Gp, y, u, nf, npres, 0), snap, seg, nedge, pre, npre)
            scale = max(abs(lo), abs(hi), 1.0) * 1e-12
            if lam > hi + scale and lam - hi > excess:
                worst, excess, direction = e, lam - hi, 1
            elif lam < lo - scale and lo - lam > excess:
                worst, excess, direction = e, lo - lam, -1
        if worst < 0:
            break
        d = relative(worst, Gf, Gp, y, u, nf, npres, 0)
        mj[worst] = search(seg[worst, 4], nedge[worst], d, direction >= 0)
        ms[worst] = direction
        nev = record(evf, evi, nev, t, E_RELEASE if was_stuck[worst] else E_REVERSAL, worst, d, 1)
        was_stuck[worst] = False
    any_stuck = False
    for e in range(ne):
        if kind[e] == K_CLUTCH and ms[e] == 0:
            any_stuck = True
            if not was_stuck[e]:
                nev = record(evf, evi, nev, t, E_STICK, e, relative(e, Gf, Gp, y, u, nf, npres, 0), 1)
                was_stuck[e] = True
    if any_stuck:  # zero relative velocity exactly (also removes drift at knots)
        project(mj, ms, y, u, tab, nf, npres)
    return nev


@njit
def set_row(rows, r, qty, e, direction, tag, tag_e, side):
    """One event row: (quantity, element, direction, tag, tag element, tag side)."""
    rows[r, 0], rows[r, 1], rows[r, 2] = qty, e, direction
    rows[r, 3], rows[r, 4], rows[r, 5] = tag, tag_e, side


@njit
def event_rows(mj, ms, y, u, snap, tab, geo, nf, npres, rows, rowf):
    """The event functions g = quantity − offset of the current mode (returns their number):
    ``rows[r] = (quantity, element, direction, tag, tag element, tag side)``, ``rowf[r] = offset``.

    * a slipping clutch damper: the relative angle reaches the lower or upper edge of its segment
      (a stage change, Krak 2016, Eq. 17) or the relative velocity reaches zero;
    * a stuck clutch damper: its constraint torque leaves the band (Krak 2016, Eq. 16);
    * a clearance contact: δ reaches ±b/2 (Saleh 2015, Eq. 6: closes or opens).

    The offsets put every function strictly on its pre-event side at the segment start (a function
    left at zero by the previous event would otherwise fire again on rounding noise): 1e-12 of
    the element's coordinate and speed scales."""
    kind, par, seg, nedge, pre, npre, Gf, Gp, mass = tab
    ia, ib, rad, free, pres = geo
    ne = kind.shape[0]
    nall = free.shape[0] + pres.shape[0]
    q0 = np.empty(nall)
    v0 = np.empty(nall)
    for i in range(nf):
        q0[free[i]] = y[i]
        v0[free[i]] = y[nf + i]
    for i in range(npres):
        q0[pres[i]] = u[i]
        v0[pres[i]] = u[npres + i]
    nr = 0
    for e in range(ne):
        if kind[e] != K_CLUTCH:
            continue
        r = rad[e]
        ed = 1e-12 * r * (1.0 + max(abs(q0[ia[e]]), abs(q0[ib[e]])))
        ev = 1e-12 * r * (1.0 + max(abs(v0[ia[e]]), abs(v0[ib[e]])))
        j, s = mj[e], ms[e]
        if s == 0:
            lo, hi = band(e, relative(e, Gf, Gp, y, u, nf, npres, 0), snap, seg, nedge, pre, npre)
            margin = 2e-12 * max(abs(lo), abs(hi), 1.0)  # make_consistent tolerates 1e-12
            set_row(rows, nr, Q_LAM, e, 1, T_RELEASE, e, 1)
            rowf[nr] = hi + margin
            set_row(rows, nr + 1, Q_LAM, e, -1, T_RELEASE, e, -1)
            rowf[nr + 1] = lo - margin
            nr += 2
            continue
        if j < nedge[e]:
            set_row(rows, nr, Q_DELTA, e, 1, T_STAGE, e, 1)
            rowf[nr] = seg[e, 4, j] + ed
            nr += 1
        if j > 0:
            set_row(rows, nr, Q_DELTA, e, -1, T_STAGE, e, -1)
            rowf[nr] = seg[e, 4, j - 1] - ed
            nr += 1
        set_row(rows, nr, Q_DDOT, e, -s, T_VELOCITY, e, -s)
        rowf[nr] = -s * ev
        nr += 1
    for e in range(ne):
        if kind[e] != K_CONTACT:
            continue
        h = par[e, 2]
        ed = 1e-12 * rad[e] * (1.0 + max(abs(q0[ia[e]]), abs(q0[ib[e]])))
        if ms[e] == 0:
            set_row(rows, nr, Q_DELTA, e, 1, T_CLOSE, e, 1)
            rowf[nr] = h + ed
            set_row(rows, nr + 1, Q_DELTA, e, -1, T_CLOSE, e, -1)
            rowf[nr + 1] = -h - ed
            nr += 2
        elif ms[e] == 1:
            set_row(rows, nr, Q_DELTA, e, -1, T_OPEN, e, 1)
            rowf[nr] = h - ed
            nr += 1
        else:
            set_row(rows, nr, Q_DELTA, e, 1, T_OPEN, e, -1)
            rowf[nr] = -h + ed
            nr += 1
    return nr


@njit
def event_vectors(rows, nr, Fy, Fu, Gf, Gp, nf, npres):
    """The event quantities of rows[:nr] as linear maps of the state: quantity_r = gy[r]·y + gu[r]·u
    (δ_e and δ̇_e from the kinematics, Li 2015, Eqs. 1–4; a stuck torque λ_e from the mode's force
    rows F_y, F_u); the event function is g_r = quantity_r − rowf[r], signed by rows[r, 2]."""
    n = 2 * nf
    nu = Fu.shape[1]
    gy = np.zeros((nr, n))
    gu = np.zeros((nr, nu))
    for r in range(nr):
        qty, e = rows[r, 0], rows[r, 1]
        if qty == Q_DELTA:
            for i in range(nf):
                gy[r, i] = Gf[e, i]
            for i in range(npres):
                gu[r, i] = Gp[e, i]
        elif qty == Q_DDOT:
            for i in range(nf):
                gy[r, nf + i] = Gf[e, i]
            for i in range(npres):
                gu[r, npres + i] = Gp[e, i]
        else:
            for i in range(n):
                gy[r, i] = Fy[e, i]
            for c in range(nu):
                gu[r, c] = Fu[e, c]
    return gy, gu


@njit
def apply_event(t, tag, e, side, y, u, mj, ms, was_stuck, v_snap, tab, nf, npres, evf, evi, nev):
    """The mode after a located event of element e (returns the event count):
    a stage change moves the clutch damper to the next segment (a rest on a preload edge reached
    slower than ``v_snap`` [rad/s] becomes a stick), a velocity zero makes it tentatively stuck
    (decided by :func:`make_consistent`), a release sets the slip direction, a contact closes or
    opens (a zero-gap contact opening on one side closes on the other)."""
    kind, par, seg, nedge, pre, npre, Gf, Gp, mass = tab
    d = relative(e, Gf, Gp, y, u, nf, npres, 0)
    if tag == T_STAGE:
        j = mj[e]
        mj[e] = j + side
        nev = record(evf, evi, nev, t, E_STAGE, e, d, side)
        x = seg[e, 4, j if side > 0 else j - 1]
        jl = search(seg[e, 4], nedge[e], x, False)
        jr = search(seg[e, 4], nedge[e], x, True)
        if seg[e, 0, jl] + seg[e, 1, jl] * x != seg[e, 0, jr] + seg[e, 1, jr] * x \
                and abs(relative(e, Gf, Gp, y, u, nf, npres, 1)) < v_snap:
            ms[e] = 0
            was_stuck[e] = False
    elif tag == T_VELOCITY:
        ms[e] = 0
        was_stuck[e] = False
    elif tag == T_RELEASE:
        mj[e] = search(seg[e, 4], nedge[e], d, side >= 0)
        ms[e] = side
        nev = record(evf, evi, nev, t, E_RELEASE, e, d, 1)
        was_stuck[e] = False
    elif tag == T_CLOSE:
        ms[e] = side
        nev = record(evf, evi, nev, t, E_CLOSE, e, d, side)
    elif tag == T_OPEN:
        ms[e] = 0
        nev = record(evf, evi, nev, t, E_OPEN, e, d, side)
        if par[e, 2] == 0.0:
            ms[e] = -side
            nev = record(evf, evi, nev, t, E_CLOSE, e, d, -side)
    return nev


@njit
def start_mode(y, u, mj, ms, was_stuck, snap, tab, cache, nf, npres, evf, evi, nev):
    """The mode at t = 0 (returns the event count): every clutch damper at rest is tentatively
    stuck and :func:`make_consistent` decides; only the sticks are recorded (a release at t = 0
    is the initial slip direction, not an event)."""
    first = nev
    nev = make_consistent(0.0, y, u, mj, ms, was_stuck, snap, tab, cache, nf, npres, evf, evi, nev)
    kept = first
    for m in range(first, nev):
        if evi[m, 0] == E_STICK:
            evf[kept] = evf[m]
            evi[kept] = evi[m]
            kept += 1
    return kept


@njit
def next_mode(t, t_end, fired, nfired, rows, y, u, mj, ms, was_stuck, snap, v_snap, tab, cache, nf, npres,
              evf, evi, nev):
    """The mode after a segment that ended at t [s] (returns the event count), in place on the
    mode and on y (the stuck relative velocities projected to zero). ``fired[:nfired]`` are the
    event rows located at t (:func:`event_rows` of the segment's mode): each is applied
    (:func:`apply_event`) and the stuck set is made consistent (:func:`make_consistent`). Without
    a located event the segment ended at an input knot (a jump of the prescribed acceleration or of
    a load) and only the consistency is checked, unless t is the end of the run."""
    if nfired == 0:
        if t < t_end:
            nev = make_consistent(t, y, u, mj, ms, was_stuck, snap, tab, cache, nf, npres, evf, evi, nev)
        return nev
    for i in range(nfired):
        r = fired[i]
        nev = apply_event(t, rows[r, 3], rows[r, 4], rows[r, 5], y, u, mj, ms, was_stuck, v_snap, tab, nf,
                          npres, evf, evi, nev)
    return make_consistent(t, y, u, mj, ms, was_stuck, snap, tab, cache, nf, npres, evf, evi, nev)


@njit
def inputs_at(t, knots, UC, out):
    """u(t) from the quadratic input pieces: on [knots[i], knots[i+1]) u = C0 + C1 τ + C2 τ²,
    τ = t − knots[i] (right-continuous at the knots; the last piece extends beyond)."""
    i = search(knots, knots.shape[0], t, True) - 1
    i = max(0, min(i, UC.shape[0] - 1))
    tau = t - knots[i]
    for c in range(out.shape[0]):
        out[c] = UC[i, 0, c] + UC[i, 1, c] * tau + UC[i, 2, c] * tau * tau
    return i


# ------------------------------------------------------------------------------ one segment
@njit
def poly_at(coef, x):
    """Σ coef[i] xⁱ (Horner)."""
    acc = 0.0
    for i in range(coef.shape[0] - 1, -1, -1):
        acc = acc * x + coef[i]
    return acc


@njit
def brent(coef, xa, xb, xtol, rtol):
    """Root of the polynomial Σ coef[i] xⁱ in [xa, xb] (a sign change) by Brent's method
    (scipy's brentq algorithm, 100 iterations at most)."""
    xpre, xcur = xa, xb
    xblk, fblk, spre, scur = 0.0, 0.0, 0.0, 0.0
    fpre = poly_at(coef, xpre)
    fcur = poly_at(coef, xcur)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    for _ in range(100):
        if fpre != 0.0 and fcur != 0.0 and ((fpre < 0.0) != (fcur < 0.0)):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry
            else:
                spre, scur = sbis, sbis
        else:
            spre, scur = sbis, sbis
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = poly_at(coef, xcur)
    return xcur


@njit
def taylor(Ta, X, z, n, V):
    """V[i] = Āⁱ z / i! (i ≤ K) for the augmented Ā = [[A, b], [0, N]] of a segment: Ta[i] = Aⁱ/i!,
    X[i] the top right block of Āⁱ/i!, N the shift of (1, τ, τ²/2); z(t_k + x) = Σ V[i] xⁱ."""
    K = Ta.shape[0] - 1
    for i in range(K + 1):
        for r in range(n):
            acc = 0.0
            for c in range(n):
                acc += Ta[i, r, c] * z[c]
            for c in range(3):
                acc += X[i, r, c] * z[n + c]
            V[i, r] = acc
        for c in range(3):
            V[i, n + c] = 0.0
    V[0, n], V[0, n + 1], V[0, n + 2] = z[n], z[n + 1], z[n + 2]
    V[1, n + 1], V[1, n + 2] = z[n], z[n + 1]
    V[2, n + 2] = 0.5 * z[n]


@njit
def state_from(V, x, n, yout):
    """y = Σ V[i, :n] xⁱ (Horner over the Taylor terms)."""
    K = V.shape[0] - 1
    for r in range(n):
        acc = 0.0
        for i in range(K, -1, -1):
            acc = acc * x + V[i, r]
        yout[r] = acc


@njit
def write_sample(k, ts, t0, y, c0, c1, c2, A, B, Fy, Fu, free, pres, nf, npres, theta, omega, alpha, force, u):
    """Output sample k: θ, θ̇ of all inertias, θ̈ (A y + B u for the free ones), element forces."""
    tau = ts - t0
    for c in range(u.shape[0]):
        u[c] = c0[c] + c1[c] * tau + c2[c] * tau * tau
    n = 2 * nf
    for i in range(nf):
        theta[free[i], k] = y[i]
        omega[free[i], k] = y[nf + i]
        acc = 0.0
        for c in range(n):
            acc += A[nf + i, c] * y[c]
        for c in range(u.shape[0]):
            acc += B[nf + i, c] * u[c]
        alpha[free[i], k] = acc
    for i in range(npres):
        theta[pres[i], k] = u[i]
        omega[pres[i], k] = u[npres + i]
        alpha[pres[i], k] = u[2 * npres + i]
    for e in range(Fy.shape[0]):
        acc = 0.0
        for c in range(n):
            acc += Fy[e, c] * y[c]
        for c in range(u.shape[0]):
            acc += Fu[e, c] * u[c]
        force[e, k] = acc


_S7 = np.linspace(0.0, 1.0, 9)[1:-1]
#: cubic Hermite basis (h00, h10, h01, h11) at 7 interior points of a step (grazing double crossings)
HERMITE = np.ascontiguousarray(np.array([2 * _S7 ** 3 - 3 * _S7 ** 2 + 1, _S7 ** 3 - 2 * _S7 ** 2 + _S7,
                                         -2 * _S7 ** 3 + 3 * _S7 ** 2, _S7 ** 3 - _S7 ** 2]))


#: |h10|, |h11| ≤ 4/27 on [0, 1] and h00 + h01 = 1: the Hermite cubic stays below
#: max(g0, g1) + HERMITE_BOUND (|d0| + |d1|), so no interior point needs testing when that is ≤ 0
HERMITE_BOUND = 4.0 / 27.0 * (1.0 + 1e-12)


@njit
def segment(t0, t_lim, final, t_end, y, c0, c1, c2, A, B, Fy, Fu, Ta, wmax, rows, rowf, nr, tab, geo,
            nf, npres, samples, k, theta, omega, alpha, force, hermite, max_steps, out):
    """Exact propagation of one linear segment from (t0, y) up to the first event or t_lim,
    sampling the output on the way (the fast path's inner loop).

    The inputs are u = c0 + c1 τ + c2 τ² (τ = t − t0) on the segment, so z = (y, 1, τ, τ²/2) obeys
    ż = Ā z exactly and z(t_k + h) = Φ z_k with Φ = expm(Ā h) = Σ Āⁱ hⁱ/i!. The step is h = T_min/12
    (T_min the shortest period of the mode, h ρ ≤ π/6 so that 17 Taylor terms are exact to
    rounding). Every event function is linear in z; a crossing is detected by the sign at the step
    ends, or inside a step by the cubic Hermite interpolant of g and ġ (a grazing double
    crossing), and located by Brent's method on the exact Taylor polynomial of g.

    Returns (status, t1, tag row or −1, k); ``out`` holds y(t1).
    """
    kind, par, seg, nedge, pre, npre, Gf, Gp, mass = tab
    nu = 3 * Gp.shape[1] + Gf.shape[1] + 1
    ia, ib, rad, free, pres = geo
    n = 2 * nf
    nz = n + 3
    K = Ta.shape[0] - 1
    H = t_lim - t0
    h = min(H, 2 * np.pi / wmax / 12.0 if wmax > 0 else H, 1e-3)
    if H / h > max_steps:
        return TOO_MANY_STEPS, H / h, -1, k
    nsteps = max(1, int(math.ceil(H / h)))
    h = H / nsteps
    # the input columns of Ā and the top right blocks X[i] of Āⁱ/i!
    bc = np.zeros((n, 3))
    for r in range(n):
        a0 = a1 = a2 = 0.0
        for c in range(nu):
            a0 += B[r, c] * c0[c]
            a1 += B[r, c] * c1[c]
            a2 += B[r, c] * c2[c]
        bc[r, 0], bc[r, 1], bc[r, 2] = a0, a1, 2.0 * a2
    X = np.zeros((K + 1, n, 3))
    for i in range(1, K + 1):
        for r in range(n):
            for c in range(3):
                acc = 0.0
                for m in range(n):
                    acc += A[r, m] * X[i - 1, m, c]
                if i == 1:
                    acc += bc[r, c]
                elif i == 2 and c < 2:
                    acc += bc[r, c + 1]
                elif i == 3 and c == 0:
                    acc += 0.5 * bc[r, 2]
                X[i, r, c] = acc / i
    # Φ = Σ Āⁱ hⁱ/i!
    Phi = np.zeros((nz, nz))
    hp = 1.0
    for i in range(K + 1):
        for r in range(n):
            for c in range(n):
                Phi[r, c] += hp * Ta[i, r, c]
            for c in range(3):
                Phi[r, n + c] += hp * X[i, r, c]
        hp *= h
    Phi[n, n] = Phi[n + 1, n + 1] = Phi[n + 2, n + 2] = 1.0
    Phi[n + 1, n] = h
    Phi[n + 2, n + 1] = h
    Phi[n + 2, n] = 0.5 * h * h
    # event rows ḡ·z and their derivatives ḡ·Ā z (g = a_y·y + a_u·u − offset), signed by direction
    Gb = np.zeros((nr, nz))
    GA = np.zeros((nr, nz))
    gy, gu = event_vectors(rows, nr, Fy, Fu, Gf, Gp, nf, npres)
    for r in range(nr):
        direction = rows[r, 2]
        for c in range(n):
            Gb[r, c] = gy[r, c]
        a0 = a1 = a2 = 0.0
        for c in range(nu):
            a0 += gu[r, c] * c0[c]
            a1 += gu[r, c] * c1[c]
            a2 += gu[r, c] * c2[c]
        Gb[r, n] = a0 - rowf[r]
        Gb[r, n + 1] = a1
        Gb[r, n + 2] = 2.0 * a2
        for c in range(nz):
            Gb[r, c] *= direction
    for r in range(nr):
        for c in range(n):
            acc = 0.0
            for m in range(n):
                acc += Gb[r, m] * A[m, c]
            GA[r, c] = acc
        for c in range(3):
            acc = 0.0
            for m in range(n):
                acc += Gb[r, m] * bc[m, c]
            GA[r, n + c] = acc
        GA[r, n] += Gb[r, n + 1]
        GA[r, n + 1] += Gb[r, n + 2]
    z = np.empty(nz)
    for i in range(n):
        z[i] = y[i]
    z[n], z[n + 1], z[n + 2] = 1.0, 0.0, 0.0
    zn = np.empty(nz)
    g0 = np.empty(nr)
    d0 = np.empty(nr)
    g1 = np.empty(nr)
    d1 = np.empty(nr)
    for r in range(nr):
        a, b = 0.0, 0.0
        for c in range(nz):
            a += Gb[r, c] * z[c]
            b += GA[r, c] * z[c]
        g0[r], d0[r] = a, b * h
    V = np.empty((K + 1, nz))
    coef = np.empty(K + 1)
    xs = np.linspace(0.0, h, 33)
    yy = np.empty(n)
    u = np.empty(nu)
    ns = samples.shape[0]
    found_x, found_r = -1.0, -1
    kstep = 0
    while kstep < nsteps:
        for r in range(nz):
            acc = 0.0
            for c in range(nz):
                acc += Phi[r, c] * z[c]
            zn[r] = acc
        flagged = False
        for r in range(nr):
            a, b = 0.0, 0.0
            for c in range(nz):
                a += Gb[r, c] * zn[c]
                b += GA[r, c] * zn[c]
            g1[r], d1[r] = a, b * h
            if a > 0:
                flagged = True
            elif not flagged and max(g0[r], a) + HERMITE_BOUND * (abs(d0[r]) + abs(d1[r])) > 0:
                for q in range(hermite.shape[1]):
                    if g0[r] * hermite[0, q] + d0[r] * hermite[1, q] + g1[r] * hermite[2, q] \
                            + d1[r] * hermite[3, q] > 0:
                        flagged = True
                        break
        tk = t0 + kstep * h
        have_v = False
        if flagged:
            taylor(Ta, X, z, n, V)
            have_v = True
            for r in range(nr):
                hit = g1[r] > 0
                if not hit:
                    for q in range(hermite.shape[1]):
                        if g0[r] * hermite[0, q] + d0[r] * hermite[1, q] + g1[r] * hermite[2, q] \
                                + d1[r] * hermite[3, q] > 0:
                            hit = True
                            break
                if not hit:
                    continue
                for i in range(K + 1):  # g_r(x) as a polynomial in x
                    acc = 0.0
                    for c in range(nz):
                        acc += V[i, c] * Gb[r, c]
                    coef[i] = acc
                if g1[r] > 0:
                    lo, hi = 0.0, h
                else:  # bracket the interior crossing on the exact solution
                    p = -1
                    for q in range(33):
                        if poly_at(coef, xs[q]) > 0:
                            p = q
                            break
                    if p < 0:
                        continue
                    lo, hi = (xs[p - 1], xs[p]) if p > 0 else (0.0, 0.0)
                if poly_at(coef, lo) > 0:
                    x = lo
                elif poly_at(coef, hi) <= 0:  # rounding of the polynomial at the bracket end
                    x = hi
                else:
                    x = brent(coef, lo, hi, 1e-15, 4 * 2.220446049250313e-16)
                if found_r < 0 or x < found_x:
                    found_x, found_r = x, r
        t_next = t0 + (kstep + 1) * h
        t_stop = t0 + kstep * h + found_x if found_r >= 0 else t_next
        # samples of this step: before the event, or before the next step's start
        while k < ns and samples[k] < t_stop and (found_r >= 0 or samples[k] < t_next):
            if not have_v:
                taylor(Ta, X, z, n, V)
                have_v = True
            state_from(V, samples[k] - tk, n, yy)
            write_sample(k, samples[k], t0, yy, c0, c1, c2, A, B, Fy, Fu, free, pres, nf, npres,
                         theta, omega, alpha, force, u)
            k += 1
        if found_r >= 0:
            state_from(V, found_x, n, out)
            return OK, t_stop, found_r, k
        for r in range(nz):
            z[r] = zn[r]
        for r in range(nr):
            g0[r], d0[r] = g1[r], d1[r]
        kstep += 1
    # no event: the segment ends at t_lim (the end of the run when ``final``)
    tk = t0 + nsteps * h
    taylor(Ta, X, z, n, V)
    while k < ns and (samples[k] < t_lim or (final and samples[k] <= t_end)):
        state_from(V, samples[k] - tk, n, yy)
        write_sample(k, samples[k], t0, yy, c0, c1, c2, A, B, Fy, Fu, free, pres, nf, npres,
                     theta, omega, alpha, force, u)
        k += 1
    state_from(V, t_lim - tk, n, out)
    return OK, t_lim, -1, k


# ------------------------------------------------------------------------------ the event loop
@njit(eager=True)
def run_expm(y, mj, ms, was_stuck, tab, cache, geo, knots, UC, t_end, samples, snap, v_snap, max_events,
             max_steps, theta, omega, alpha, force, evf, evi, nev):
    """The fast path's event loop from t = 0 (state y, initial mode) to
    ``t_end`` [s]: one :func:`segment` per linear piece, then the mode after the located event
    (:func:`apply_event`, :func:`make_consistent`) or after an input knot.

    Returns (status, time [s] or step count of a failure, samples written, events recorded); y
    holds the final state."""
    kind, par, seg, nedge, pre, npre, Gf, Gp, mass = tab
    nu = 3 * Gp.shape[1] + Gf.shape[1] + 1
    nf = Gf.shape[1]
    npres = Gp.shape[1]
    ne = kind.shape[0]
    rows = np.zeros((3 * ne + 2, 6), dtype=np.int64)
    rowf = np.zeros(3 * ne + 2)
    u = np.empty(nu)
    c0 = np.empty(nu)
    c1 = np.empty(nu)
    c2 = np.empty(nu)
    y1 = np.empty(2 * nf)
    # clutch dampers at rest start tentatively stuck (only their sticks are events)
    inputs_at(0.0, knots, UC, u)
    nev = start_mode(y, u, mj, ms, was_stuck, snap, tab, cache, nf, npres, evf, evi, nev)
    fired = np.zeros(1, dtype=np.int64)
    k = 0
    t = 0.0
    stall = 0
    hermite = HERMITE
    while t < t_end:
        if nev > max_events:
            return TOO_MANY_EVENTS, t, k, nev
        t_lim = knots[search(knots, knots.shape[0], t, True)]
        i = inputs_at(t, knots, UC, u)
        tau = t - knots[i]
        for c in range(nu):  # the input piece in τ = t' − t
            c0[c] = UC[i, 0, c] + UC[i, 1, c] * tau + UC[i, 2, c] * tau * tau
            c1[c] = UC[i, 1, c] + 2.0 * UC[i, 2, c] * tau
            c2[c] = UC[i, 2, c]
        slot = mode_slot(mj, ms, tab, cache)
        nr = event_rows(mj, ms, y, u, snap, tab, geo, nf, npres, rows, rowf)
        final = t_lim >= t_end
        status, t1, r, k = segment(t, t_lim, final, t_end, y, c0, c1, c2, cache[2][slot], cache[3][slot],
                                   cache[4][slot], cache[5][slot], cache[6][slot], cache[7][slot], rows, rowf,
                                   nr, tab, geo, nf, npres, samples, k, theta, omega, alpha, force, hermite,
                                   max_steps, y1)
        if status != OK:
            return status, t1, k, nev
        for c in range(2 * nf):
            y[c] = y1[c]
        stall = stall + 1 if t1 <= t else 0
        if stall > 50:
            return STALLED, t, k, nev
        t = t1
        inputs_at(t, knots, UC, u)
        fired[0] = r
        nev = next_mode(t, t_end, fired, 0 if r < 0 else 1, rows, y, u, mj, ms, was_stuck, snap, v_snap, tab,
                        cache, nf, npres, evf, evi, nev)
    return OK, t, k, nev
