"""The compiled kernels of the run-up formula and of the nonlinear slow flow reproduce the numpy /
scipy computations they replace (same arithmetic, so the same numbers), compiled or not."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from designcalc import _jit
from designcalc.runup import averaged, formula as F
from designcalc.runup.model import RunupParams
from designcalc.runup.slowflow import D_of_x, G_of_x, universal_curves

FIG7 = RunupParams(zeta=0.03, stiffness_ratio=1.0, transition=1.0, preload=0.0, hysteresis=0.05,
                   mean_torque=1.0, alternating_torque=0.2, sweep_rate=0.001, direction="up",
                   start_frequency=0.2, end_frequency=1.8)


def _forms(kernel):
    """The kernel's Python function and, with numba, its compiled form."""
    return [kernel.py_func] + ([kernel.dispatcher()] if _jit.COMPILED else [])


def _cases():
    rng = np.random.default_rng(7)
    out = [FIG7]
    for _ in range(6):
        eta = float(rng.uniform(0.1, 1.0))
        phi = float(rng.uniform(0.5, 2.0))
        out.append(dataclasses.replace(FIG7, stiffness_ratio=eta, transition=phi,
                                       mean_torque=eta * phi * float(rng.uniform(0.0, 1.5)),
                                       preload=float(rng.choice([0.0, 0.05])),
                                       hysteresis=float(rng.uniform(0.0, 0.1))))
    return out


def _reference_backbone(p, A):
    """The numpy / scipy.optimize.brentq form of step 3 (numpy scalar squares, scipy's Brent)."""
    seg = p.segments
    n = seg.tk_k.size
    e = (p.mean_torque - seg.tk_a) / seg.tk_k
    c = np.zeros(n)
    j0 = int(np.searchsorted(seg.edges, 0.0, side="right"))
    c[j0] = -0.5 * seg.tk_k[j0] * e[j0] ** 2
    for j in range(j0 + 1, n):
        b = seg.edges[j - 1]
        c[j] = 0.5 * seg.tk_k[j - 1] * (b - e[j - 1]) ** 2 + c[j - 1] - 0.5 * seg.tk_k[j] * (b - e[j]) ** 2
    for j in range(j0 - 1, -1, -1):
        b = seg.edges[j]
        c[j] = 0.5 * seg.tk_k[j + 1] * (b - e[j + 1]) ** 2 + c[j + 1] - 0.5 * seg.tk_k[j] * (b - e[j]) ** 2

    def V(th):
        j = np.searchsorted(seg.edges, th, side="right")
        return 0.5 * seg.tk_k[j] * (th - e[j]) ** 2 + c[j]

    def f(lo):
        return V(lo + 2 * A) - V(lo)

    x_eq = p.static_angle()
    a, b = x_eq - 2 * A, x_eq
    lo = x_eq - A if f(a) * f(b) > 0 else brentq(f, a, b, xtol=1e-13 * max(1.0, A))
    hi = lo + 2 * A
    pts = [lo] + [float(x) for x in seg.edges if lo < x < hi] + [hi]
    T = 0.0
    for p0, q0 in zip(pts[:-1], pts[1:]):
        j = int(np.searchsorted(seg.edges, 0.5 * (p0 + q0), side="right"))
        R = math.sqrt(max(2.0 * (V(hi) - c[j]) / seg.tk_k[j], 0.0))
        if R > 0:
            s1 = min(max((q0 - e[j]) / R, -1.0), 1.0)
            s0 = min(max((p0 - e[j]) / R, -1.0), 1.0)
            T += (math.asin(s1) - math.asin(s0)) / math.sqrt(seg.tk_k[j])
    return lo, 2 * math.pi / (2.0 * T)


def test_backbone_is_the_numpy_brentq_computation():
    # the orbit period is ill-conditioned (arcsines near ±1: one bit of V is ~1e-8 in ω_e), so
    # only the same arithmetic gives the same backbone; these are equal to the last bit
    for p in _cases():
        for A in (0.05, 0.3, 0.9, 1.7, 2.8356511799999997, 7.0, 40.0):
            lo, w = _reference_backbone(p, A)
            bb = F.backbone(p, A)
            assert bb.theta_min == lo and bb.frequency == pytest.approx(w, rel=1e-15, abs=0)
            for orbit in _forms(F._orbit):
                assert orbit(*F._segment_arrays(p), A) == (bb.theta_min, bb.theta_max, bb.frequency)


def test_backbone_table_equals_backbone_and_friction_force():
    p = _cases()[3]
    amps = np.geomspace(1e-3, 20.0, 37)
    w, f = F.backbone_table(p, amps)
    for a, wi, fi in zip(amps, w, f):
        bb = F.backbone(p, float(a))
        assert wi == bb.frequency and fi == F.friction_force(p, bb)


def test_pow2_is_the_libm_square():
    x = np.random.default_rng(1).uniform(-10.0, 10.0, 2000)
    # numpy's scalar power (libm pow) differs from x*x in the last bit for some of these
    ref = [float(np.float64(v) ** 2) for v in x]
    assert ref != list(x * x)
    for pow2 in _forms(F._pow2):
        assert [pow2(float(v)) for v in x] == ref and pow2(-math.inf) == math.inf


def test_universal_curves_are_the_pchip_interpolants():
    xs, G, D = universal_curves()
    fg = PchipInterpolator(np.log(xs[1:]), np.log(G[1:]))
    fd = PchipInterpolator(np.log(xs[1:]), D[1:])
    x = np.concatenate([[0.0, 5e-4, xs[1]], np.geomspace(1.1e-3, 29.9, 400), xs[1:], [30.0, 31.0, 1e3]])
    g_ref = np.where(x <= xs[1], np.interp(x, xs[:2], G[:2]), np.exp(fg(np.log(np.clip(x, xs[1], xs[-1])))))
    g_ref = np.where(x > xs[-1], 0.5 / np.maximum(x, 1e-300) * (G[-1] * 2 * xs[-1]), g_ref)
    d_ref = np.where(x <= xs[1], np.interp(x, xs[:2], D[:2]), fd(np.log(np.clip(x, xs[1], xs[-1]))))
    d_ref = np.where(x > xs[-1], D[-1] * xs[-1] / np.maximum(x, 1e-300), d_ref)
    # (numpy's vectorised log/exp may round differently from libm's in the last bit)
    np.testing.assert_allclose(G_of_x(x), g_ref, rtol=1e-15, atol=0)
    np.testing.assert_allclose(D_of_x(x), d_ref, rtol=1e-14, atol=0)
    assert all(G_of_x(float(v)) == g for v, g in zip(x, G_of_x(x)))
    from designcalc.runup import slowflow
    tabs = slowflow.curve_tables()
    for values in _forms(slowflow._curve_values):
        g = values(x, np.empty_like(x), 0, *tabs[:6], tabs[9], tabs[10])
        d = values(x, np.empty_like(x), 1, *tabs[:3], *tabs[6:9], tabs[9], tabs[11])
        assert np.array_equal(g, G_of_x(x)) and np.array_equal(d, D_of_x(x))
    assert isinstance(G_of_x(0.3), float) and G_of_x(np.float64(0.3)) == G_of_x(0.3)
    assert G_of_x(np.array([[0.1, 0.2]])).shape == (1, 2)


def _reference_rk4(logA, wt, fh, za, ga, w0, q, T, n, br, bi):
    """(NSF) by RK4 with numpy.interp in the right-hand side (the form the kernel replaces)."""
    def rhs(t, br, bi, ph):
        amp = math.sqrt(br * br + bi * bi)
        la = math.log(min(max(amp, math.exp(logA[0])), math.exp(logA[-1])))
        w = np.interp(la, logA, wt)
        F_ = np.interp(la, logA, fh)
        d = w0 * t + q * t * t - ph
        c, sn = math.cos(d), math.sin(d)
        dbr = -za * br + 0.5 * ga / w * sn
        dbi = -za * bi - 0.5 * ga / w * c
        if amp > 1e-12:
            dbr -= F_ / (2 * w) * br / amp
            dbi -= F_ / (2 * w) * bi / amp
        return dbr, dbi, w

    h, ph, t = T / n, 0.0, 0.0
    best = m_prev2 = m_prev = math.sqrt(br * br + bi * bi)
    tbest = 0.0
    for i in range(n):
        k1 = rhs(t, br, bi, ph)
        k2 = rhs(t + 0.5 * h, br + 0.5 * h * k1[0], bi + 0.5 * h * k1[1], ph + 0.5 * h * k1[2])
        k3 = rhs(t + 0.5 * h, br + 0.5 * h * k2[0], bi + 0.5 * h * k2[1], ph + 0.5 * h * k2[2])
        k4 = rhs(t + h, br + h * k3[0], bi + h * k3[1], ph + h * k3[2])
        br += h / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        bi += h / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        ph += h / 6.0 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        t = (i + 1) * h
        m = math.sqrt(br * br + bi * bi)
        if m_prev > best and m_prev >= m and m_prev >= m_prev2:  # parabola through the grid maximum
            den = m_prev2 - 2 * m_prev + m
            dd = 0.5 * (m_prev2 - m) / den if den < 0 else 0.0
            best, tbest = m_prev - 0.25 * (m_prev2 - m) * dd, t - h + dd * h
        elif m > best and i == n - 1:
            best, tbest = m, t
        m_prev2, m_prev = m_prev, m
    return best, tbest


@pytest.mark.parametrize("direction", ["up", "down"])
def test_slow_flow_kernel_is_the_numpy_interp_integration(direction):
    p = dataclasses.replace(FIG7, stiffness_ratio=0.4, mean_torque=0.4, sweep_rate=0.02,
                            direction=direction,
                            start_frequency=0.6 if direction == "up" else 1.4,
                            end_frequency=1.4 if direction == "up" else 0.6)
    logA, w2, fh = averaged._tables(p, 10.0)
    wt = np.sqrt(w2)
    args = (logA, wt, fh, 0.03, 0.2, p.start_frequency, 0.5 * p.sign * p.sweep_rate, 40.0, 400, 0.3, -0.1)
    ref = _reference_rk4(*args)
    assert ref[1] > 0  # a maximum inside the window
    for rk4 in _forms(averaged._nsf_rk4):
        assert rk4(*args) == ref
