r"""Closed-form estimate of Emax and Ωp of the start-up model — **this project's formula**.

This is NOT Li 2015's Eq. 15 (lost from the paper text, no public copy found).  It is built here
on the linear passage-through-resonance theory (Markert & Seidler 2001, as Li 2015 says of its own
formula) and an equivalent linearisation of the two-stage damper, and its error is mapped against
numerical integration over the design grid by ``benchmarks/runup_error_map.py`` (see
``docs/runup.md``).  Everything below refers to the dimensionless [RECON] model of
:mod:`designcalc.runup.model` (stage-II natural frequency 1, unit inertia).

Derivation
----------
1. *Linear oscillator* θ'' + 2ζθ' + ω²θ = γa cos ψ, Ω = ω ± ᾱ t.  In units of its own
   natural frequency (t' = ωt, ᾱ' = ᾱ/ω², ζ' = ζ/ω) the slow flow (:mod:`.slowflow`) gives
   Emax = (γa/ω²) G(x)/√ᾱ' with x = ζ'/√ᾱ' = ζ/√ᾱ (x is invariant under the rescaling), i.e.

       Emax = γa G(x) / (ω √ᾱ),      Ωp = ω r(ζ') ± D(x) √ᾱ,      r(ζ') = √(1 − 2ζ'²),

   where G, D are the universal curves (exact closed form through the Faddeeva function,
   :func:`.slowflow.slow_flow_magnitude`) and r is the steady-state displacement-resonance factor
   that the first-order slow flow omits (it matters for ζ ≳ 0.05 at small ᾱ).
2. *Second-order sweep correction* (empirical, this project): direct integration of the linear
   model shows Emax(run-up) ≈ (1 − 0.20√ᾱ) and Emax(run-down) ≈ (1 + 0.25√ᾱ) times step 1
   (the first-order slow flow has no up/down difference; the difference is O(√ᾱ) and reaches
   ≈ 8 % at ᾱ = 0.03).  Factor ``k_dir = 1 + c_dir √ᾱ``.
3. *Equivalent stiffness* ω_e(A): the frequency of the undamped free oscillation of the
   two-stage damper about the mean load γm, at half peak-to-peak amplitude A.  The orbit
   [θ−, θ+ = θ− + 2A] has equal potential V(θ−) = V(θ+) with V = ∫(T1 + T2 − γm) dθ; inside each
   segment j the motion is harmonic about e_j (k_j e_j + a_j = γm), so the period is the exact sum
   of arcsine arcs 2 Σ_j [arcsin((q − e_j)/R_j) − arcsin((p − e_j)/R_j)]/√k_j with
   R_j² = 2(V(θ+) − V(e_j))/k_j.  For the Fig. 7 setting (γm = ηφ: mean at the stage bound),
   as long as the orbit stays above −φ, this is the bilinear ω_e = 2√η/(1+√η) of the notes;
   larger amplitudes reach the opposite stage II and stiffen the oscillation.
4. *Hysteresis* as a reduction of the forcing (energy balance over one cycle at resonance):
   π γa A = 2π ζ ω_e A² + W_h(A), W_h = 2 Th · (length of [θ−, θ+] with |θ| > φ), so the
   friction acts like an opposing first-harmonic force F_h(A) = W_h/(πA): F_h = 2Th/π when only
   the stage-II+ side is reached (the notes' [RECON] value), → 4Th/π when both sides are.
   (4b) During a passage the forcing reduction is not complete: the slow flow with a constant
   friction force, dC/du = −(x+iu)C − (r/2)C/|C| − i/2 (r = F_h/γa), gives
   max|C| = (1 − κ r) G(x) with κ(x) = 1 − 0.092 e^{−x} (fit, |error| < 0.5 % for r ≤ 0.6;
   κ → 1 for slow sweeps, 0.91 for x → 0).
5. *Backbone drift* (this project, calibrated): while the envelope grows from ≈ 0 to A the
   resonance moves by Δω = ω_e(A) − ω_e(0) (hardening when the amplitude reaches the opposite
   stage II).  Over a passage of duration ≈ c/√ᾱ (c = 3) the excitation sweeps at ᾱ relative to a
   resonance that itself moves by Δω, so to first order the effective sweep rate is
   ᾱ(1 ∓ Δω/(c√ᾱ)) (− run-up, + run-down); the exponential form
   ᾱ_e = ᾱ exp(∓Δω/(c√ᾱ)) keeps it positive for large drifts (it was better on the error map
   than the clipped linear form and than 1/(1 ± ·)), and x_e = ζ/√ᾱ_e.
   A run-up of a hardening damper "rides" the backbone (slower relative sweep, larger Emax), a
   run-down meets it faster.  The estimate is capped at the steady-state backbone peak
   (γa − κF_h)/(2ζω_e√(1−ζ_e²)).
6. *Combination* (fixed point in A, a few iterations):

       A = min( k_dir G(x_e) (γa − κ(x_e) F_h(A)) / (ω_e(A) √ᾱ_e),  A_ss(A) ),   Emax = A,
       Ωp = ω_e(A) r(ζ/ω_e(A)) ± D(x_e) √ᾱ_e.

   The preload Tp enters through V (step 3); γm through the equilibrium and the orbit.  For
   η = 1 (linear stiffness) Δω = 0 and step 5 does nothing.

Validity and error
------------------
Goal: median |error| ≤ 3 % and max ≤ 10 % for Emax, ≤ 2 % for Ωp over η ∈ [0.1, 1], Th ∈ [0, 0.1]
(γa = 0.2), ᾱ ∈ [1e-4, 3e-2], ζ ∈ [0.01, 0.1], run-up and run-down.  Where the error map shows it
is not met, the region is published in :data:`FAILURE_REGIONS` (module
the package data file ``designcalc/runup/formula_regions.json``, written by
``benchmarks/runup_error_map.py``) and :func:`formula` returns a warning for cases inside it.

References
----------
.. [1] M. Markert, M. Seidler, Int. J. Solids Struct. 38, 1975–1992, 2001.
.. [2] L. Li, R. Singh, SAE Int. J. Passeng. Cars - Mech. Syst. 8(2), 2015 (Li 2015; Eq. 15 lost).
.. [3] ``notes/equations.md`` §5 (the [RECON] equivalent-linear starting point).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._jit import njit
from .model import RunupParams
from .slowflow import _d_value, _g_value, curve_tables

#: Second-order sweep correction k_dir = 1 + c √ᾱ (fitted to direct integration, linear model).
SWEEP_CORRECTION = {"up": -0.20, "down": 0.25}

#: Friction efficiency κ(x) = 1 − KAPPA_A exp(−x / KAPPA_X): fit (|error| < 0.5 %) to the
#: maximum of the slow flow with a constant first-harmonic friction force,
#: dC/du = −(x+iu)C − (r/2) C/|C| − i/2, r = F_h/γa, for r ≤ 0.6 (``tests/test_runup_formula.py``).
KAPPA_A = 0.092
KAPPA_X = 1.0

#: Step 5: the backbone drifts by Δω = ω_e(Emax) − ω_e(0) during a passage that lasts about
#: BACKBONE_DRIFT_C/√ᾱ; calibrated on the error map (2, 3 and 4 tried; 3 is best).
BACKBONE_DRIFT_C = 3.0


@njit
def _pymax(a, b):
    """max(a, b) with Python's rule (the first argument unless the second is larger)."""
    return b if b > a else a


@njit
def _pymin(a, b):
    """min(a, b) with Python's rule (the first argument unless the second is smaller)."""
    return b if b < a else a


@njit
def _pow2(x):
    """x ** 2 as CPython and numpy evaluate it for a scalar: libm ``pow(x, 2.0)``, not x·x.

    The two differ in the last bit for about one x in a thousand, and the orbit period of
    :func:`_orbit` (arcsines near ±1) amplifies one bit of V to ~1e-8 in ω_e; the backbone is
    therefore computed with the squares of its original numpy implementation. The exponent is
    written 2 + 0·x so that the compiler cannot fold pow(x, 2) into x·x (it is NaN for x = ±∞,
    which are then squared directly).
    """
    y = math.pow(x, 2.0 + 0.0 * x)
    if y != y and x == x:
        return x * x
    return y


@njit
def _kappa(x, kappa_a, kappa_x):
    """κ(x) = 1 − κ_a exp(−x/κ_x) of step 4b [-] (kernel of :func:`friction_efficiency`)."""
    return 1.0 - kappa_a * math.exp(-x / kappa_x)


def friction_efficiency(x: float) -> float:
    """κ(x) of step 4b: the share of the steady-state friction reduction γa → γa − F_h that acts
    during a passage at x = ζ/√ᾱ (1 for slow sweeps, ≈ 0.91 for x → 0).

    This project's fit (module docstring, step 4b; |error| < 0.5 % for r = F_h/γa ≤ 0.6, x ≥ 0)
    [-]."""
    return _kappa(float(x), KAPPA_A, KAPPA_X)


def _load_regions() -> list[dict]:
    """The failure regions published by ``benchmarks/runup_error_map.py`` in the package data file
    ``designcalc/runup/formula_regions.json`` (regenerated with the map; review the diff)."""
    path = Path(__file__).resolve().parent / "formula_regions.json"
    return list(json.loads(path.read_text(encoding="utf-8"))["regions"])


#: Regions of the design grid where the error goal is not met; each a dict with ``ranges``
#: (parameter -> [lo, hi] or the direction string), ``max_abs_err_Emax``,
#: ``max_abs_err_Omega_p`` and ``message``.
FAILURE_REGIONS: list[dict] = _load_regions()


#: scipy.optimize.brentq's defaults, kept by :func:`_orbit_low_end`: rtol = 4 eps, 100 iterations
BRENT_RTOL = 4.0 * float(np.finfo(float).eps)
BRENT_MAXITER = 100


@njit
def _segment_index(edges, theta):
    """Segment holding θ: the number of edges ≤ θ (``numpy.searchsorted(edges, θ, 'right')``)."""
    j = 0
    while j < edges.size and edges[j] <= theta:
        j += 1
    return j


@njit
def _pieces(edges, tk_k, tk_a, mean_torque):
    """Per segment: equilibrium e_j and constant c_j of V(θ) = ½ k_j (θ − e_j)² + c_j, with V
    continuous and V(0) = 0 (V = ∫_0^θ (k x + a − γm) dx; step 3 of the module docstring) [-].

    ``edges, tk_k, tk_a``: the arrays of the case's segment table
    (:class:`designcalc.elements.damper.SegmentTable`); ``mean_torque``: γm.
    """
    n = tk_k.size
    e = np.empty(n)
    for j in range(n):
        e[j] = (mean_torque - tk_a[j]) / tk_k[j]
    c = np.zeros(n)
    j0 = _segment_index(edges, 0.0)
    c[j0] = -0.5 * tk_k[j0] * _pow2(e[j0])
    for j in range(j0 + 1, n):  # continuity at edges[j-1]
        b = edges[j - 1]
        vb = 0.5 * tk_k[j - 1] * _pow2(b - e[j - 1]) + c[j - 1]
        c[j] = vb - 0.5 * tk_k[j] * _pow2(b - e[j])
    for j in range(j0 - 1, -1, -1):
        b = edges[j]
        vb = 0.5 * tk_k[j + 1] * _pow2(b - e[j + 1]) + c[j + 1]
        c[j] = vb - 0.5 * tk_k[j] * _pow2(b - e[j])
    return e, c


@njit
def _potential(theta, edges, tk_k, e, c):
    """V(θ) = ½ k_j (θ − e_j)² + c_j on the segment j holding θ (step 3) [-]."""
    j = _segment_index(edges, theta)
    return 0.5 * tk_k[j] * _pow2(theta - e[j]) + c[j]


@njit
def _orbit_gap(lo, two_a, edges, tk_k, e, c):
    """V(θ− + 2A) − V(θ−): zero at the low end θ− of the orbit of amplitude A (step 3) [-]."""
    return _potential(lo + two_a, edges, tk_k, e, c) - _potential(lo, edges, tk_k, e, c)


@njit
def _orbit_low_end(xa, xb, fpre, fcur, xtol, rtol, maxiter, two_a, edges, tk_k, e, c):
    """Root of :func:`_orbit_gap` in [xa, xb] (values fpre, fcur there, of opposite signs).

    Brent's method (Brent 1973, ch. 4) step for step as ``scipy.optimize.brentq`` (its C
    implementation, Zeros/brentq.c): the same iterates, so the same root for the same ``xtol``,
    ``rtol`` and ``maxiter``. Raises RuntimeError when it does not converge in ``maxiter``
    iterations and ValueError on a NaN value, as brentq does.
    """
    xpre, xcur = xa, xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    for _ in range(maxiter):
        if fpre != 0 and fcur != 0 and ((fpre < 0) != (fcur < 0)):
            xblk = xpre
            fblk = fpre
            spre = xcur - xpre
            scur = spre
        if abs(fblk) < abs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate (inverse quadratic)
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            lim = abs(spre)
            alt = 3 * abs(sbis) - delta
            if alt < lim:
                lim = alt
            if 2 * abs(stry) < lim:  # good short step
                spre = scur
                scur = stry
            else:  # bisect
                spre = sbis
                scur = sbis
        else:  # bisect
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = _orbit_gap(xcur, two_a, edges, tk_k, e, c)
        if fcur != fcur:
            raise ValueError("backbone: the potential difference is NaN")
    raise RuntimeError("backbone: the orbit end did not converge (Brent, 100 iterations)")


@njit
def _orbit(edges, tk_k, e, c, x_eq, amplitude):
    """(θ−, θ+, ω_e) of the free undamped orbit of half peak-to-peak A (step 3) [-].

    Exact for the conservative piecewise-linear oscillator (V of :func:`_potential`): the ends
    satisfy V(θ−) = V(θ− + 2A) (found by :func:`_orbit_low_end` to xtol = 1e-13 max(1, A) in
    [x_eq − 2A, x_eq]) and the period is the sum of the harmonic arcs of the segments crossed.
    Valid for every A > 0; a flat potential (preload gap, no sign change) gives the symmetric
    orbit about x_eq, a period below the resolution of V the small-amplitude limit √k(x_eq).
    """
    A = amplitude
    two_a = 2 * A
    a, b = x_eq - two_a, x_eq
    fa = _orbit_gap(a, two_a, edges, tk_k, e, c)
    fb = _orbit_gap(b, two_a, edges, tk_k, e, c)
    if fa != fa or fb != fb:
        raise ValueError("backbone: the potential difference is NaN")
    if fa * fb > 0 or (fa != 0 and fb != 0 and (fa < 0) == (fb < 0)):
        lo = x_eq - A  # flat potential (preload gap): fall back to the symmetric orbit
    else:
        lo = _orbit_low_end(a, b, fa, fb, 1e-13 * _pymax(1.0, A), BRENT_RTOL, BRENT_MAXITER,
                            two_a, edges, tk_k, e, c)
    hi = lo + two_a
    v_top = _potential(hi, edges, tk_k, e, c)
    # period: sum of harmonic arcs in each segment crossed, between lo, the edges inside, hi
    T = 0.0
    p = lo
    for m in range(edges.size + 1):
        if m < edges.size:
            q = edges[m]
            if not (lo < q < hi):
                continue
        else:
            q = hi
        j = _segment_index(edges, 0.5 * (p + q))
        kj = tk_k[j]
        R = math.sqrt(_pymax(2.0 * (v_top - c[j]) / kj, 0.0))
        if R != 0:
            s1 = _pymin(_pymax((q - e[j]) / R, -1.0), 1.0)
            s0 = _pymin(_pymax((p - e[j]) / R, -1.0), 1.0)
            T += (math.asin(s1) - math.asin(s0)) / math.sqrt(kj)
        p = q
    T *= 2.0
    if not T > 0:  # an amplitude below the resolution of the potential: the small-amplitude limit
        return lo, hi, math.sqrt(tk_k[_segment_index(edges, x_eq)])
    return lo, hi, 2 * math.pi / T


@njit
def _friction(lo, hi, amplitude, phi, th):
    """F_h(A) = W_h/(πA) of step 4, W_h = 2 Th · |[θ−, θ+] ∩ {|θ| > φ}| [-]."""
    length = _pymax(0.0, hi - _pymax(lo, phi)) + _pymax(0.0, _pymin(hi, -phi) - lo)
    return 2.0 * th * length / (math.pi * amplitude)


@njit
def _backbone_table(edges, tk_k, e, c, x_eq, phi, th, amplitudes):
    """ω_e(A) and F_h(A) (steps 3–4) at every amplitude of the 1-D array ``amplitudes`` [-]."""
    n = amplitudes.size
    w = np.empty(n)
    f = np.empty(n)
    for i in range(n):
        lo, hi, wi = _orbit(edges, tk_k, e, c, x_eq, amplitudes[i])
        w[i] = wi
        f[i] = _friction(lo, hi, amplitudes[i], phi, th)
    return w, f


@dataclass(frozen=True)
class Backbone:
    """Free undamped oscillation of the damper about the mean load at half peak-to-peak ``A``."""

    amplitude: float
    theta_min: float
    theta_max: float
    frequency: float


def _segment_arrays(params: RunupParams):
    """(edges, tk_k, e, c, x_eq) of the case: its segment table, potential pieces and the static
    angle under γm (step 3)."""
    seg = params.segments
    edges = np.ascontiguousarray(seg.edges, dtype=float)
    tk_k = np.ascontiguousarray(seg.tk_k, dtype=float)
    e, c = _pieces(edges, tk_k, np.ascontiguousarray(seg.tk_a, dtype=float), float(params.mean_torque))
    return edges, tk_k, e, c, float(params.static_angle())


def backbone(params: RunupParams, amplitude: float) -> Backbone:
    """ω_e(A) of step 3 (exact for the conservative piecewise-linear oscillator).

    Parameters
    ----------
    params : RunupParams
    amplitude : float
        Half peak-to-peak A [-] (> 0).

    Returns
    -------
    Backbone
        The orbit ends θ−, θ+ [-] and the frequency ω_e [-] (module docstring, step 3).
    """
    A = float(amplitude)
    lo, hi, w = _orbit(*_segment_arrays(params), A)
    return Backbone(amplitude=A, theta_min=float(lo), theta_max=float(hi), frequency=float(w))


def backbone_table(params: RunupParams, amplitudes) -> tuple[np.ndarray, np.ndarray]:
    """ω_e(A) [-] (step 3) and F_h(A) [-] (step 4) at each amplitude of ``amplitudes`` (> 0):
    ``backbone(params, A).frequency`` and ``friction_force(params, backbone(params, A))`` in one
    compiled loop."""
    amps = np.ascontiguousarray(amplitudes, dtype=float).ravel()
    return _backbone_table(*_segment_arrays(params), float(params.transition),
                           float(params.hysteresis), amps)


def friction_force(params: RunupParams, bb: Backbone) -> float:
    """F_h(A) = W_h/(πA) of step 4, W_h = 2 Th · |[θ−, θ+] ∩ {|θ| > φ}| [-]."""
    return _friction(float(bb.theta_min), float(bb.theta_max), float(bb.amplitude),
                     float(params.transition), float(params.hysteresis))


@dataclass(frozen=True)
class FormulaResult:
    """Estimate of :func:`formula`: Emax [-], Ωp [-], the equivalent quantities and warnings."""

    Emax: float
    Omega_p: float
    x: float  # effective ζ/√ᾱ_e (step 5)
    G: float
    D: float
    omega_e: float
    friction_force: float
    sweep_factor: float
    iterations: int
    warnings: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict:
        return {"Emax": self.Emax, "Omega_p": self.Omega_p, "x": self.x, "G": self.G,
                "D": self.D, "omega_e": self.omega_e, "friction_force": self.friction_force,
                "sweep_factor": self.sweep_factor, "iterations": self.iterations,
                "warnings": list(self.warnings)}


def in_failure_region(params: RunupParams, regions: list[dict] | None = None) -> list[str]:
    """Messages of the published failure regions that contain ``params``."""
    regions = FAILURE_REGIONS if regions is None else regions
    vals = {"stiffness_ratio": params.stiffness_ratio, "hysteresis": params.hysteresis,
            "sweep_rate": params.sweep_rate, "zeta": params.zeta, "direction": params.direction}
    out = []
    for reg in regions:
        for key, rng in reg.get("ranges", {}).items():  # stop at the first range that excludes it
            v = vals.get(key)
            if isinstance(rng, str):
                if v != rng:
                    break
            elif v is None or not rng[0] <= v <= rng[1]:
                break
        else:
            out.append(reg["message"])
    return out


@njit
def _formula_kernel(edges, tk_k, e, c, x_eq, k_mean, phi, th, za, ga, ab, sign, c_dir, kappa_a,
                    kappa_x, drift_c, max_iter, x0, x1, x_top, g0, g1, g_tail, d0, d1, d_tail,
                    breaks, coef_g, coef_d):
    """Steps 1–6 of the module docstring (the fixed point in A) on the case's arrays.

    ``edges, tk_k, e, c, x_eq``: segment table, potential pieces and static angle
    (:func:`_segment_arrays`); ``k_mean`` the stiffness at the mean, ``phi`` φ, ``th`` Th, ``za``
    ζ, ``ga`` γa, ``ab`` ᾱ, ``sign`` ±1 (run-up / run-down), ``c_dir`` the step-2 coefficient,
    ``kappa_a, kappa_x`` the step-4b fit, ``drift_c`` the step-5 constant (all [-]); the rest
    the tables of :func:`designcalc.runup.slowflow.curve_tables`.  Valid for the model's
    parameter domain (ζ ≥ 0, ᾱ > 0, γa > 0); the error goal holds on the mapped grid only.

    Returns
    -------
    tuple
        (Emax, Ωp, x_e, G(x_e), D(x_e), ω_e, κF_h, k_dir, iterations) [-].
    """
    sq = math.sqrt(ab)
    x = za / sq
    G = _g_value(x, x0, x1, x_top, g0, g1, g_tail, breaks, coef_g)
    kdir = 1.0 + c_dir * sq
    # start from the linear estimate with the stiffness at the mean
    w0 = math.sqrt(k_mean)
    A = kdir * G * ga / (w0 * sq)
    it = 0
    # ω_e at vanishing amplitude
    a_small = _orbit(edges, tk_k, e, c, x_eq, 1e-3 * _pymax(A, 1e-6))[2]
    x_eff, sq_eff = x, sq
    for it in range(1, max_iter + 1):
        lo, hi, w = _orbit(edges, tk_k, e, c, x_eq, A)
        # step 5: backbone drift during the passage -> effective sweep rate
        drift = sign * (w - a_small) / (drift_c * sq)
        ratio = math.exp(-_pymin(_pymax(drift, -5.0), 5.0))
        sq_eff = sq * math.sqrt(ratio)
        x_eff = za / sq_eff
        Fh = _kappa(x_eff, kappa_a, kappa_x) * _friction(lo, hi, A, phi, th)
        G = _g_value(x_eff, x0, x1, x_top, g0, g1, g_tail, breaks, coef_g)
        A_new = kdir * G * _pymax(ga - Fh, 0.0) / (w * sq_eff)
        ze = za / w
        # without viscous damping the steady-state peak is unbounded (friction alone limits it)
        if za > 0:
            A_ss = _pymax(ga - Fh, 0.0) / (2.0 * za * w * math.sqrt(_pymax(1.0 - ze * ze, 1e-12)))
        else:
            A_ss = math.inf
        A_new = _pymin(A_new, A_ss)  # never above the steady-state peak on the backbone
        if A_new <= 0:
            A_new = 1e-3 * A
        if abs(A_new - A) <= 1e-10 * A:
            A = A_new
            break
        A = 0.5 * (A + A_new)
    lo, hi, we = _orbit(edges, tk_k, e, c, x_eq, A)
    Fh = _kappa(x_eff, kappa_a, kappa_x) * _friction(lo, hi, A, phi, th)
    G = _g_value(x_eff, x0, x1, x_top, g0, g1, g_tail, breaks, coef_g)
    D = _d_value(x_eff, x0, x1, x_top, d0, d1, d_tail, breaks, coef_d)
    zeta_e = za / we
    r = math.sqrt(_pymax(1.0 - 2.0 * _pow2(zeta_e), 0.0))
    Wp = we * r + sign * D * sq_eff
    return A, Wp, x_eff, G, D, we, Fh, kdir, it


def formula(params: RunupParams, max_iter: int = 60) -> FormulaResult:
    """This project's closed-form Emax and Ωp estimate (see the module docstring, steps 1–6).

    Parameters
    ----------
    params : RunupParams
        The case (dimensionless [RECON] model).
    max_iter : int
        Fixed-point iterations in A (under-relaxed; converges in < 20 for the design grid).

    Returns
    -------
    FormulaResult
        Emax [-] and Ωp [-] with warnings: the case is outside the mapped grid, inside a
        published failure region, or friction exceeds the forcing (F_h ≥ γa: no resonant growth).
    """
    za, ga = float(params.zeta), float(params.alternating_torque)
    edges, tk_k, e, c, x_eq = _segment_arrays(params)
    A, Wp, x_eff, G, D, we, Fh, kdir, it = _formula_kernel(
        edges, tk_k, e, c, x_eq, float(params.linear_stiffness_at_mean()),
        float(params.transition), float(params.hysteresis), za, ga, float(params.sweep_rate),
        float(params.sign), float(SWEEP_CORRECTION[params.direction]), float(KAPPA_A),
        float(KAPPA_X), float(BACKBONE_DRIFT_C), int(max_iter), *curve_tables())
    warns: list[str] = []
    if Fh >= ga:
        warns.append(f"hysteresis force F_h = {Fh:.4g} >= gamma_a = {ga:.4g}: friction stops the "
                     "resonant growth; the estimate is not meaningful")
    grid = {"stiffness_ratio": (0.1, 1.0), "hysteresis": (0.0, 0.1), "sweep_rate": (1e-4, 3e-2),
            "zeta": (0.01, 0.1)}
    for key, (lo, hi) in grid.items():
        v = getattr(params, key)
        if not (lo * (1 - 1e-9) <= v <= hi * (1 + 1e-9)):
            warns.append(f"runup.{key} = {v:g} is outside the mapped range [{lo:g}, {hi:g}] of the "
                         "formula's error map")
    if abs(params.alternating_torque - 0.2) > 1e-12 or abs(params.mean_torque - params.stiffness_ratio * params.transition) > 1e-12 or params.preload != 0:
        warns.append("the error map covers gamma_a = 0.2, gamma_m = eta*phi, Tp = 0 only; the "
                     "formula is applied outside it")
    warns.extend(in_failure_region(params))
    return FormulaResult(Emax=float(A), Omega_p=float(Wp), x=float(x_eff), G=float(G), D=float(D),
                         omega_e=float(we), friction_force=float(Fh), sweep_factor=float(kdir),
                         iterations=int(it), warnings=tuple(warns))
