"""The event core of the single-inertia equation with dry friction: one copy of every decision.

Every integrator of the segmented single-inertia equation

    J x'' + (C + c_s K_j) x' + K_j x + a_j + s (h_a,j + h_k,j x) = F(t)                     (S)

(Krak 2016, Eq. 15 with the damper of Eqs. 16–18 on segment j of its segment table; the run-up
model of Li 2015, Eqs. 8–14 [RECON], is the same equation with a chirp forcing) uses the
functions of this module for what happens *at* an event, whatever it uses between events (closed
form: :mod:`designcalc.sdof.exact`; DOP853: :mod:`designcalc.sdof.reference`; fixed-grid RK4:
:mod:`designcalc.runup.rk4`):

* :func:`rest_decision`: at rest at angle x under the forcing F, does the inertia slip up, slip
  down or stick? (left and right limits of T_K and H at a preload angle; a net torque within
  rounding of the torques involved is zero);
* :func:`stick_band`: the admissible torque band [T_K−(x) − H−(x), T_K+(x) + H+(x)] of a stuck
  inertia, which a release leaves;
* :func:`release_direction`: the slip direction after the forcing has left the band;
* :func:`after_stage_change`: the state after the inertia reaches a segment edge (it goes on,
  stops there and decides from rest, or sticks on a preload edge after a vanishing bounce);
* :func:`after_reversal`: the state after a velocity zero (reverse or stick);
* :func:`record`: the event record (time, kind, angle, segment after the event);
* :func:`velocity_torque` and :func:`breakaway_table`: the optional velocity-dependent friction
  (Stribeck friction with stiction, quadratic drag; :class:`designcalc.sdof.model.SdofStepModel`).

Velocity-dependent friction. With a Stribeck term the friction of slip at speed v is
T_c + (T_s − T_c)·exp(−(|v|/v_s)^δ), which tends to the breakaway torque T_s as v → 0, and quadratic
drag c_q v|v| vanishes there. Every decision of this module is taken at rest or at a vanishing
speed (a rest decision, the stick band, a release, a turning point, a vanishing bounce), so an
integrator with these terms passes the segment table of the friction *at zero speed*,
:func:`breakaway_table` (``h_a`` raised by T_s − T_c), to these functions, and adds
:func:`velocity_torque` to the slip equation between events. The stick band is then
[T_K − H − T_s, T_K + H + T_s] and stick-slip can occur. Without the terms both tables are the
same and nothing changes. (At a turning point the speed is below 1e-9 |θ̈|, where the table at zero
speed errs by less than (T_s − T_c)·(1e-9 |θ̈|/v_s)^δ.)

The nonlinear memory (slip direction s ∈ {−1, 0, +1}, segment j) is explicit state of the caller's
loop, passed in and returned; nothing here keeps state. The segment table is
(``edges``, ``tk_a``, ``tk_k``, ``h_a``, ``h_k``) of :class:`designcalc.elements.damper.SegmentTable`
(segment j covers [edges[j−1], edges[j]); T_K = tk_a + tk_k x, H = h_a + h_k x there).

The functions use only floats, ints and NumPy arrays; they are compiled with numba when it is
available (:mod:`designcalc._jit`) and otherwise run as plain Python with identical arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

EV_STAGE = 1
EV_REVERSAL = 2
EV_STICK = 3
EV_RELEASE = 4

#: event kind -> name (``events.csv``)
EVENT_NAMES = {EV_STAGE: "stage", EV_REVERSAL: "reversal", EV_STICK: "stick", EV_RELEASE: "release"}


@njit
def segment_of(edges, x, s):
    """Segment index of angle x [rad] for a motion in direction s: at an edge the segment above for
    s ≥ 0, the segment below for s < 0."""
    if s < 0:
        return np.searchsorted(edges, x, side="left")
    return np.searchsorted(edges, x, side="right")


@njit
def stick_band(x, edges, tk_a, tk_k, h_a, h_k):
    """(lower, upper) torque [N·m] that holds an inertia at rest at x: T_K−(x) − H−(x) and
    T_K+(x) + H+(x) (left and right limits; they differ at a preload angle, which holds the rig
    inside the jump)."""
    jr = np.searchsorted(edges, x, side="right")
    jl = np.searchsorted(edges, x, side="left")
    upper = tk_a[jr] + tk_k[jr] * x + h_a[jr] + h_k[jr] * x
    lower = tk_a[jl] + tk_k[jl] * x - (h_a[jl] + h_k[jl] * x)
    return lower, upper


@njit
def rest_decision(x, T, edges, tk_a, tk_k, h_a, h_k):
    """Motion from rest at angle x [rad] under torque T [N·m]: (+1, segment) up, (−1, segment)
    down, or (0, segment) stick (Krak 2016, Eq. 16 with the set-valued sgn at zero velocity).

    Uses the left and right limits of T_K and H at x (preload jumps). A net torque within 1e-12 of
    the torques involved is zero: the rig is in equilibrium (an initial state computed as
    T_K + H = T_o, or read back from a file, sits on the band edge).
    """
    jr = np.searchsorted(edges, x, side="right")
    jl = np.searchsorted(edges, x, side="left")
    tkr = tk_a[jr] + tk_k[jr] * x
    hr = h_a[jr] + h_k[jr] * x
    tol = 1e-12 * (abs(T) + abs(tkr) + abs(hr))
    up = T - tkr - hr
    if up > tol:
        return 1, jr
    down = T - (tk_a[jl] + tk_k[jl] * x) + (h_a[jl] + h_k[jl] * x)
    if down < -tol:
        return -1, jl
    return 0, jr


@njit
def release_direction(x, T, excess, edges, tk_a, tk_k, h_a, h_k):
    """(s, segment) at a located release: the rest decision under T, or, when rounding at the
    located time still puts T inside the band, the direction of the excess (±1, the side of the
    band the forcing leaves)."""
    s, j = rest_decision(x, T, edges, tk_a, tk_k, h_a, h_k)
    if s == 0:
        s = 1 if excess > 0 else -1
        j = segment_of(edges, x, s)
    return s, j


@njit
def about_to_reverse(x, v, s, j, T, J, C, c_s, tk_a, tk_k, h_a, h_k):
    """True when the motion (direction s, speed v along s) has stopped or decelerates and would
    stop within 1 ns: the velocity is then rounding noise around a turning point (e.g. a turning
    point exactly on an edge) and the state is treated as at rest. The error is below
    J v²/|F| < 1e-9 s · |v|."""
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
    f_new = T - (tk_a[j] + tk_k[j] * x) - s * (h_a[j] + h_k[j] * x)
    f_old_back = T - (tk_a[j_old] + tk_k[j_old] * x) + s * (h_a[j_old] + h_k[j_old] * x)
    return s * f_new < 0.0 and s * f_old_back > 0.0 and J * v * v < 2.0 * snap * abs(f_new)


@njit
def after_stage_change(x, v, s, j_old, T, J, C, c_s, snap, edges, tk_a, tk_k, h_a, h_k):
    """State after the inertia, moving in direction s with speed v [rad/s], reaches the edge x of
    segment j_old under torque T [N·m].

    Returns (v, s, j): it goes on into the next segment; or it is at a turning point there
    (:func:`about_to_reverse`) and the rest decision says where it goes; or the crossing is a
    vanishing bounce on a preload edge (:func:`trapped_on_edge`) and it sticks (s = 0).
    """
    j = j_old + s
    if about_to_reverse(x, v, s, j, T, J, C, c_s, tk_a, tk_k, h_a, h_k):
        s_new, j_new = rest_decision(x, T, edges, tk_a, tk_k, h_a, h_k)
        return 0.0, s_new, j_new
    if trapped_on_edge(x, v, s, j, j_old, T, J, snap, tk_a, tk_k, h_a, h_k):
        return 0.0, 0, np.searchsorted(edges, x, side="right")
    return v, s, j


@njit
def after_reversal(x, T, edges, tk_a, tk_k, h_a, h_k):
    """(s, segment, event kind) after a velocity zero at x under T: the rest decision, recorded as
    a reversal when the inertia moves on and as a stick when it stays."""
    s, j = rest_decision(x, T, edges, tk_a, tk_k, h_a, h_k)
    return s, j, (EV_REVERSAL if s != 0 else EV_STICK)


@njit
def _grow(arr, n_needed):
    if n_needed <= arr.shape[0]:
        return arr
    new = np.empty((max(2 * arr.shape[0], n_needed), arr.shape[1]))
    new[: arr.shape[0]] = arr
    return new


@njit
def record(events, n_ev, t, kind, x, j):
    """Append the event (t [s], kind, x [rad], segment j after the event) as row ``n_ev``, growing
    the array when full; returns (events, n_ev + 1)."""
    events = _grow(events, n_ev + 1)
    events[n_ev, 0] = t
    events[n_ev, 1] = kind
    events[n_ev, 2] = x
    events[n_ev, 3] = j
    return events, n_ev + 1


def event_record(n_initial: int = 64) -> np.ndarray:
    """An empty event array for :func:`record` (rows: time, kind, angle, segment)."""
    return np.empty((max(int(n_initial), 1), 4))


@njit
def velocity_torque(v, s, excess, v_s, delta, c_q):
    """Velocity-dependent resisting torque [N·m] in slip direction s at speed v [rad/s]:
    s·(T_s − T_c)·exp(−(|v|/v_s)^δ) (the Stribeck excess over the kinetic level T_c, ``excess`` =
    T_s − T_c [N·m], v_s [rad/s]) plus the quadratic drag c_q v|v| (c_q [N·m·s²/rad²]); it enters the
    slip equation as J x'' = ... − velocity_torque(x', s, ...)."""
    r = 0.0
    if excess != 0.0:
        r = s * excess * math.exp(-((abs(v) / v_s) ** delta))
    if c_q != 0.0:
        r += c_q * v * abs(v)
    return r


def breakaway_table(table, excess: float):
    """The segment table (edges, tk_a, tk_k, h_a, h_k) of the friction at zero speed: ``h_a``
    raised by the Stribeck excess T_s − T_c [N·m] (the table itself when it is 0)."""
    if excess == 0.0:
        return table
    edges, tk_a, tk_k, h_a, h_k = table
    return edges, tk_a, tk_k, h_a + excess, h_k
