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
from scipy.optimize import brentq

from ..elements.damper import SegmentTable
from .model import RunupParams
from .slowflow import D_of_x, G_of_x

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


def friction_efficiency(x: float) -> float:
    """κ(x) of step 4b: the share of the steady-state friction reduction γa → γa − F_h that acts
    during a passage at x = ζ/√ᾱ (1 for slow sweeps, ≈ 0.91 for x → 0)."""
    return 1.0 - KAPPA_A * math.exp(-x / KAPPA_X)


def _load_regions() -> list[dict]:
    """The failure regions published by ``benchmarks/runup_error_map.py`` in the package data file
    ``designcalc/runup/formula_regions.json`` (regenerated with the map; review the diff)."""
    path = Path(__file__).resolve().parent / "formula_regions.json"
    return list(json.loads(path.read_text(encoding="utf-8"))["regions"])


#: Regions of the design grid where the error goal is not met; each a dict with ``ranges``
#: (parameter -> [lo, hi] or the direction string), ``max_abs_err_Emax``,
#: ``max_abs_err_Omega_p`` and ``message``.
FAILURE_REGIONS: list[dict] = _load_regions()


def _potential_pieces(seg: SegmentTable, mean_torque: float):
    """Per segment: equilibrium e_j and constant c_j of V(θ) = ½ k_j (θ − e_j)² + c_j, with V
    continuous and V(0) = 0 (V = ∫_0^θ (k x + a − γm) dx)."""
    n = seg.tk_k.size
    e = (mean_torque - seg.tk_a) / seg.tk_k
    c = np.zeros(n)
    j0 = int(np.searchsorted(seg.edges, 0.0, side="right"))
    c[j0] = -0.5 * seg.tk_k[j0] * e[j0] ** 2
    for j in range(j0 + 1, n):  # continuity at edges[j-1]
        b = seg.edges[j - 1]
        vb = 0.5 * seg.tk_k[j - 1] * (b - e[j - 1]) ** 2 + c[j - 1]
        c[j] = vb - 0.5 * seg.tk_k[j] * (b - e[j]) ** 2
    for j in range(j0 - 1, -1, -1):
        b = seg.edges[j]
        vb = 0.5 * seg.tk_k[j + 1] * (b - e[j + 1]) ** 2 + c[j + 1]
        c[j] = vb - 0.5 * seg.tk_k[j] * (b - e[j]) ** 2
    return e, c


def _V(theta, seg, e, c):
    j = np.searchsorted(seg.edges, theta, side="right")
    return 0.5 * seg.tk_k[j] * (theta - e[j]) ** 2 + c[j]


@dataclass(frozen=True)
class Backbone:
    """Free undamped oscillation of the damper about the mean load at half peak-to-peak ``A``."""

    amplitude: float
    theta_min: float
    theta_max: float
    frequency: float


def backbone(params: RunupParams, amplitude: float) -> Backbone:
    """ω_e(A) of step 3 (exact for the conservative piecewise-linear oscillator).

    Parameters
    ----------
    params : RunupParams
    amplitude : float
        Half peak-to-peak A [-] (> 0).
    """
    seg = params.segments
    e, c = _potential_pieces(seg, params.mean_torque)
    x_eq = params.static_angle()
    A = float(amplitude)

    def f(lo):
        return _V(lo + 2 * A, seg, e, c) - _V(lo, seg, e, c)

    a, b = x_eq - 2 * A, x_eq
    fa, fb = f(a), f(b)
    if fa * fb > 0:  # flat potential (preload gap): fall back to the symmetric orbit
        lo = x_eq - A
    else:
        lo = brentq(f, a, b, xtol=1e-13 * max(1.0, A))
    hi = lo + 2 * A
    Vtop = _V(hi, seg, e, c)
    # period: sum of harmonic arcs in each segment crossed
    pts = [lo] + [float(x) for x in seg.edges if lo < x < hi] + [hi]
    T = 0.0
    for p, q in zip(pts[:-1], pts[1:]):
        j = int(np.searchsorted(seg.edges, 0.5 * (p + q), side="right"))
        kj = seg.tk_k[j]
        R = math.sqrt(max(2.0 * (Vtop - c[j]) / kj, 0.0))
        if R == 0:
            continue
        s1 = min(max((q - e[j]) / R, -1.0), 1.0)
        s0 = min(max((p - e[j]) / R, -1.0), 1.0)
        T += (math.asin(s1) - math.asin(s0)) / math.sqrt(kj)
    T *= 2.0
    if not T > 0:  # an amplitude below the resolution of the potential: the small-amplitude limit
        k0 = float(seg.tk_k[int(np.searchsorted(seg.edges, x_eq, side="right"))])
        return Backbone(amplitude=A, theta_min=lo, theta_max=hi, frequency=math.sqrt(k0))
    return Backbone(amplitude=A, theta_min=lo, theta_max=hi, frequency=2 * math.pi / T)


def friction_force(params: RunupParams, bb: Backbone) -> float:
    """F_h(A) = W_h/(πA) of step 4, W_h = 2 Th · |[θ−, θ+] ∩ {|θ| > φ}| [-]."""
    phi = params.transition
    lo, hi = bb.theta_min, bb.theta_max
    length = max(0.0, hi - max(lo, phi)) + max(0.0, min(hi, -phi) - lo)
    return 2.0 * params.hysteresis * length / (math.pi * bb.amplitude)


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
        ok = True
        for key, rng in reg.get("ranges", {}).items():
            v = vals.get(key)
            if isinstance(rng, str):
                ok &= v == rng
            else:
                ok &= v is not None and rng[0] <= v <= rng[1]
        if ok:
            out.append(reg["message"])
    return out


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
    za, ga = params.zeta, params.alternating_torque
    ab = params.sweep_rate
    sq = math.sqrt(ab)
    x = za / sq
    G = float(G_of_x(x))
    kdir = 1.0 + SWEEP_CORRECTION[params.direction] * sq
    warns: list[str] = []
    # start from the linear estimate with the stiffness at the mean
    w0 = math.sqrt(params.linear_stiffness_at_mean())
    A = kdir * G * ga / (w0 * sq)
    it = 0
    bb = backbone(params, A)
    Fh = friction_force(params, bb)
    a_small = backbone(params, 1e-3 * max(A, 1e-6)).frequency  # ω_e at vanishing amplitude
    x_eff, sq_eff = x, sq
    for it in range(1, max_iter + 1):
        bb = backbone(params, A)
        # step 6: backbone drift during the passage -> effective sweep rate
        drift = params.sign * (bb.frequency - a_small) / (BACKBONE_DRIFT_C * sq)
        ratio = math.exp(-min(max(drift, -5.0), 5.0))
        sq_eff = sq * math.sqrt(ratio)
        x_eff = za / sq_eff
        Fh = friction_efficiency(x_eff) * friction_force(params, bb)
        A_new = kdir * float(G_of_x(x_eff)) * max(ga - Fh, 0.0) / (bb.frequency * sq_eff)
        ze = za / bb.frequency
        # without viscous damping the steady-state peak is unbounded (friction alone limits it)
        A_ss = (max(ga - Fh, 0.0) / (2.0 * za * bb.frequency * math.sqrt(max(1.0 - ze * ze, 1e-12)))
                if za > 0 else math.inf)
        A_new = min(A_new, A_ss)  # never above the steady-state peak on the backbone
        if A_new <= 0:
            A_new = 1e-3 * A
        if abs(A_new - A) <= 1e-10 * A:
            A = A_new
            break
        A = 0.5 * (A + A_new)
    bb = backbone(params, A)
    Fh = friction_efficiency(x_eff) * friction_force(params, bb)
    G = float(G_of_x(x_eff))
    D = float(D_of_x(x_eff))
    if Fh >= ga:
        warns.append(f"hysteresis force F_h = {Fh:.4g} >= gamma_a = {ga:.4g}: friction stops the "
                     "resonant growth; the estimate is not meaningful")
    we = bb.frequency
    zeta_e = za / we
    r = math.sqrt(max(1.0 - 2.0 * zeta_e ** 2, 0.0))
    Wp = we * r + params.sign * D * sq_eff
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
    return FormulaResult(Emax=A, Omega_p=Wp, x=x_eff, G=G, D=D, omega_e=we, friction_force=Fh,
                         sweep_factor=kdir, iterations=it, warnings=tuple(warns))
