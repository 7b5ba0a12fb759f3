"""The linear passage-through-resonance reference: limits, closed form vs ODE, direct integration."""

import math

import numpy as np
import pytest
from scipy.special import fresnel

from designcalc.runup.model import RunupParams
from designcalc.runup.simulate import run_runup
from designcalc.runup.slowflow import (D_UNDAMPED, G_UNDAMPED, D_of_x, G_of_x, slow_flow_magnitude,
                                       slow_flow_peak, slow_sweep_limit, universal_curves)


def test_undamped_limits_from_fresnel():
    # x = 0: |B(u)| = ½|∫_{-∞}^u e^{is²/2} ds| = ½√π |C(v)+½ + i(S(v)+½)|, v = u/√π
    v = np.linspace(0.5, 2.0, 150001)
    S, C = fresnel(v)
    mag = 0.5 * math.sqrt(math.pi) * np.hypot(C + 0.5, S + 0.5)
    i = np.argmax(mag)
    pk = slow_flow_peak(0.0)
    assert pk.G == pytest.approx(mag[i], abs=1e-8)
    assert pk.D == pytest.approx(v[i] * math.sqrt(math.pi), abs=1e-4)
    assert pk.G == pytest.approx(G_UNDAMPED, abs=5e-5)  # notes §5: 1.4672
    assert pk.D == pytest.approx(D_UNDAMPED, abs=5e-4)  # notes §5: 2.1575
    assert slow_flow_magnitude(200.0, 0.0) == pytest.approx(math.sqrt(math.pi / 2), rel=1e-3)


@pytest.mark.parametrize("x", [0.0, 0.05, 0.3, 1.0, 3.0])
def test_closed_form_matches_slow_flow_ode(x):
    a = slow_flow_peak(x, "closed")
    b = slow_flow_peak(x, "ode")
    assert a.G == pytest.approx(b.G, rel=1e-7)
    assert a.D == pytest.approx(b.D, abs=1e-5)


@pytest.mark.parametrize("x", [5.0, 10.0, 30.0])
def test_slow_sweep_limits(x):
    pk, lim = slow_flow_peak(x), slow_sweep_limit(x)
    assert pk.G == pytest.approx(lim.G, rel=2.0 / x ** 4)  # G = 1/(2x)(1 + O(x⁻⁴))
    assert pk.D == pytest.approx(lim.D, rel=2.0 / x ** 2)  # D = 2/x (delay 2/(ζ ω_n))


def test_interpolated_curves():
    xs, G, D = universal_curves()
    assert np.all(np.diff(G) < 0) and G[0] == pytest.approx(G_UNDAMPED, abs=5e-5)
    for x in (0.0007, 0.02, 0.4, 2.5, 20.0):
        pk = slow_flow_peak(x)
        assert G_of_x(x) == pytest.approx(pk.G, rel=1e-5)
        assert D_of_x(x) == pytest.approx(pk.D, rel=1e-4)
    assert G_of_x(100.0) == pytest.approx(0.005, rel=1e-6)


@pytest.mark.parametrize("direction", ["up", "down"])
@pytest.mark.parametrize("zeta,alpha", [(0.01, 1e-4), (0.03, 1e-3), (0.01, 1e-3)])
def test_linear_runup_within_one_percent_of_slow_flow(direction, zeta, alpha):
    # direct integration of the full linear equation (η = 1, no preload, no hysteresis);
    # the first-order slow flow neglects O(√ᾱ) terms (run-up lower, run-down higher, ≈ 0.2 √ᾱ)
    # and the non-resonant e^{-iψ} part, so 1 % holds for ᾱ ≤ 1e-3
    lo, hi = 0.2, 1.8
    p = RunupParams(zeta=zeta, stiffness_ratio=1.0, transition=1.0, preload=0.0, hysteresis=0.0,
                    mean_torque=0.5, alternating_torque=0.2, sweep_rate=alpha, direction=direction,
                    start_frequency=lo if direction == "up" else hi,
                    end_frequency=hi if direction == "up" else lo)
    r = run_runup(p, record_events=False)
    x = zeta / math.sqrt(alpha)
    assert r.Emax * math.sqrt(alpha) / 0.2 == pytest.approx(G_of_x(x), rel=0.01)
    # Ωp: the slow flow gives ±D√ᾱ; with the steady-state factor √(1−2ζ²) the peak frequency is
    # within 1e-3 (the envelope is flat at its maximum, so Ωp is the less precise metric)
    sign = 1 if direction == "up" else -1
    assert r.Omega_p == pytest.approx(math.sqrt(1 - 2 * zeta ** 2) + sign * D_of_x(x) * math.sqrt(alpha), abs=2e-3)
    assert not r.peak.in_edge
