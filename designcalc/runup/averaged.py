"""Nonlinear slow-flow estimate of Emax and Ωp for the start-up model (semi-analytic).

A companion of the closed-form :mod:`designcalc.runup.formula` (it integrates one small ODE, so
it is not a closed form).  It generalises the linear slow flow of :mod:`.slowflow` to the
equivalent frequency ω_e(A) and first-harmonic friction force F_h(A) of the formula (steps 3–4):
with θ ≈ Re(b e^{iφ}), φ' = ω_e(|b|) (the oscillator's own phase, so a free vibration keeps |b|),
first-order averaging of the [RECON] model gives

    b' = −ζ b − (F_h(|b|)/(2ω_e)) b/|b| − (i γa/(2ω_e)) e^{i(ψ − φ)},    φ' = ω_e(|b|)     (NSF)

(for ω_e = 1, F_h = 0 this is the slow flow (SF) of notes §5).  (NSF) follows the amplitude-
dependent backbone during the passage, so it contains the hardening asymmetry between run-up and
run-down (the late jump of a slow run-down) and the build-up of the friction losses, which the
closed form cannot.  Emax = max |b|, Ωp = Ω(t) at the maximum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit

from .formula import backbone_table
from .model import RunupParams


@dataclass(frozen=True)
class AveragedEstimate:
    """Emax [-] and Ωp [-] from (AV), and the time of the maximum [-]."""

    Emax: float
    Omega_p: float
    t_p: float


def _tables(params: RunupParams, a_max: float):
    """The (NSF) coefficient tables on 120 log-spaced amplitudes A ∈ [1e-3, a_max] [-]: log A,
    ω_e(A)² (step 3 of :mod:`.formula`) and F_h(A) (step 4), by the compiled
    :func:`.formula.backbone_table`."""
    A = np.geomspace(1e-3, a_max, 120)
    w, f = backbone_table(params, A)
    return np.log(A), w * w, f


@njit
def _slopes(xp, fp):
    """(fp[j+1] − fp[j]) / (xp[j+1] − xp[j]) for every interval j: the slopes numpy.interp
    computes on the fly (the same expression, so the same values)."""
    out = np.empty(xp.size - 1)
    for j in range(xp.size - 1):
        out[j] = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    return out


@njit
def _nsf_rk4(logA, wt, fh, za, ga, w0, q, T, n, br, bi):
    """Fixed-step RK4 of (NSF) over [0, T] in n steps from b(0) = br + i bi [-].

    (NSF) is the first-order averaged equation of the module docstring (Li 2015 [RECON] model,
    notes §5 for ω_e = 1, F_h = 0); ω_e and F_h are interpolated linearly in log |b| on the
    tables (``logA``, ``wt``, ``fh``) with |b| clipped to the table, which is valid for any state.
    Returns (max |b|, time of the maximum) [-]; the maximum is refined by the parabola through
    the three grid values around it.
    """
    h = T / n
    ph = 0.0
    t = 0.0
    na = logA.size
    a_lo = math.exp(logA[0])
    a_hi = math.exp(logA[-1])
    inv_step = (na - 1) / (logA[-1] - logA[0])
    slope_w = _slopes(logA, wt)
    slope_f = _slopes(logA, fh)

    def interp(x, fp, slope, j):
        # numpy.interp(x, logA, fp) inside the interval j (logA[j] < x < logA[j+1]): numpy's
        # arithmetic, including its retry from the right end when the left one gives NaN
        res = slope[j] * (x - logA[j]) + fp[j]
        if res != res:
            res = slope[j] * (x - logA[j + 1]) + fp[j + 1]
            if res != res and fp[j] == fp[j + 1]:
                res = fp[j]
        return res

    def lookup(la):
        # (numpy.interp(la, logA, wt), numpy.interp(la, logA, fh)) with one interval search:
        # logA is the log of a geometric grid (nearly uniform), so the interval is guessed from
        # the mean spacing and corrected to numpy's (the last j with logA[j] <= la)
        if la != la:
            return la, la
        if la < logA[0]:
            return wt[0], fh[0]
        if la > logA[na - 1]:
            return wt[na - 1], fh[na - 1]
        j = int((la - logA[0]) * inv_step)
        if j > na - 1:
            j = na - 1
        if j < 0:
            j = 0
        while j > 0 and logA[j] > la:
            j -= 1
        while j < na - 1 and logA[j + 1] <= la:
            j += 1
        if j == na - 1 or logA[j] == la:
            return wt[j], fh[j]
        return interp(la, wt, slope_w, j), interp(la, fh, slope_f, j)

    def rhs(t, br, bi, ph):
        # right-hand side of (NSF): (d Re b/dt, d Im b/dt, dφ/dt = ω_e)
        amp = math.sqrt(br * br + bi * bi)
        la = math.log(min(max(amp, a_lo), a_hi))
        w, F = lookup(la)
        d = w0 * t + q * t * t - ph
        c, sn = math.cos(d), math.sin(d)
        dbr = -za * br + 0.5 * ga / w * sn
        dbi = -za * bi - 0.5 * ga / w * c
        if amp > 1e-12:
            dbr -= F / (2 * w) * br / amp
            dbi -= F / (2 * w) * bi / amp
        return dbr, dbi, w

    best = math.sqrt(br * br + bi * bi)
    tbest = 0.0
    m_prev2 = best
    m_prev = best
    for i in range(n):
        k1r, k1i, k1p = rhs(t, br, bi, ph)
        k2r, k2i, k2p = rhs(t + 0.5 * h, br + 0.5 * h * k1r, bi + 0.5 * h * k1i, ph + 0.5 * h * k1p)
        k3r, k3i, k3p = rhs(t + 0.5 * h, br + 0.5 * h * k2r, bi + 0.5 * h * k2i, ph + 0.5 * h * k2p)
        k4r, k4i, k4p = rhs(t + h, br + h * k3r, bi + h * k3i, ph + h * k3p)
        br += h / 6.0 * (k1r + 2 * k2r + 2 * k3r + k4r)
        bi += h / 6.0 * (k1i + 2 * k2i + 2 * k3i + k4i)
        ph += h / 6.0 * (k1p + 2 * k2p + 2 * k3p + k4p)
        t = (i + 1) * h
        m = math.sqrt(br * br + bi * bi)
        if m_prev > best and m_prev >= m and m_prev >= m_prev2:
            den = m_prev2 - 2 * m_prev + m
            dd = 0.5 * (m_prev2 - m) / den if den < 0 else 0.0
            best = m_prev - 0.25 * (m_prev2 - m) * dd
            tbest = t - h + dd * h
        elif m > best and i == n - 1:
            best = m
            tbest = t
        m_prev2 = m_prev
        m_prev = m
    return best, tbest


def averaged_estimate(params: RunupParams, step: float = 0.1) -> AveragedEstimate:
    """Integrate (NSF) over the case's frequency window; see the module docstring.

    Parameters
    ----------
    params : RunupParams
    step : float
        RK4 step [-]: the forcing term rotates at |Ω − ω_e| ≤ 2, so 0.1 resolves it with ~30
        steps per turn (the maximum converges to ~1e-6; checked against step/2 in the tests).
    """
    za, ga = params.zeta, params.alternating_torque
    a_cap = max(4.0 * ga / max(2 * za * 0.3, 1e-6), 10.0)
    logA, w2, fh = _tables(params, a_cap)
    wt = np.sqrt(w2)
    w0 = params.start_frequency
    q = 0.5 * params.sign * params.sweep_rate
    la0 = math.log(min(max(ga, 1e-3), a_cap))
    w = float(np.interp(la0, logA, wt))
    b0 = -0.5j * ga / w / complex(za, w0 - w)  # quasi-steady start, ψ(0) = φ(0) = 0
    T = params.duration
    n = max(int(math.ceil(T / step)), 100)
    best, tbest = _nsf_rk4(logA, wt, fh, float(za), float(ga), float(w0), float(q), float(T), n,
                           float(b0.real), float(b0.imag))
    return AveragedEstimate(Emax=float(best), Omega_p=float(params.frequency(tbest)), t_p=float(tbest))
