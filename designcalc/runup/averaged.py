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

from .formula import backbone, friction_force
from .model import RunupParams


@dataclass(frozen=True)
class AveragedEstimate:
    """Emax [-] and Ωp [-] from (AV), and the time of the maximum [-]."""

    Emax: float
    Omega_p: float
    t_p: float


def _tables(params: RunupParams, a_max: float):
    A = np.geomspace(1e-3, a_max, 120)
    w = np.empty_like(A)
    f = np.empty_like(A)
    for i, a in enumerate(A):
        bb = backbone(params, float(a))
        w[i] = bb.frequency
        f[i] = friction_force(params, bb)
    return np.log(A), w * w, f


def _nsf_rhs(t, br, bi, ph, logA, wt, fh, za, ga, w0, q):
    amp = math.sqrt(br * br + bi * bi)
    la = math.log(min(max(amp, math.exp(logA[0])), math.exp(logA[-1])))
    w = np.interp(la, logA, wt)
    F = np.interp(la, logA, fh)
    d = w0 * t + q * t * t - ph
    c, sn = math.cos(d), math.sin(d)
    dbr = -za * br + 0.5 * ga / w * sn
    dbi = -za * bi - 0.5 * ga / w * c
    if amp > 1e-12:
        dbr -= F / (2 * w) * br / amp
        dbi -= F / (2 * w) * bi / amp
    return dbr, dbi, w


def _nsf_rk4(logA, wt, fh, za, ga, w0, q, T, n, br, bi):
    """Fixed-step RK4 of (NSF); returns (max |b|, time of the maximum)."""
    h = T / n
    ph = 0.0
    t = 0.0
    best = math.sqrt(br * br + bi * bi)
    tbest = 0.0
    m_prev2 = best
    m_prev = best
    for i in range(n):
        k1r, k1i, k1p = _nsf_rhs(t, br, bi, ph, logA, wt, fh, za, ga, w0, q)
        k2r, k2i, k2p = _nsf_rhs(t + 0.5 * h, br + 0.5 * h * k1r, bi + 0.5 * h * k1i, ph + 0.5 * h * k1p,
                                 logA, wt, fh, za, ga, w0, q)
        k3r, k3i, k3p = _nsf_rhs(t + 0.5 * h, br + 0.5 * h * k2r, bi + 0.5 * h * k2i, ph + 0.5 * h * k2p,
                                 logA, wt, fh, za, ga, w0, q)
        k4r, k4i, k4p = _nsf_rhs(t + h, br + h * k3r, bi + h * k3i, ph + h * k3p,
                                 logA, wt, fh, za, ga, w0, q)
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


try:  # pragma: no cover - environment dependent
    import numba

    _nsf_rhs = numba.njit(cache=True)(_nsf_rhs)
    _nsf_rk4 = numba.njit(cache=True)(_nsf_rk4)
except ImportError:
    pass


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
