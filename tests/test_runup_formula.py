"""This project's Emax/Ωp formula: its building blocks against independent results."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from designcalc.runup.formula import (FAILURE_REGIONS, backbone, formula, friction_efficiency,
                                      friction_force, in_failure_region)
from designcalc.runup.model import RunupParams
from designcalc.runup.slowflow import G_of_x

FIG7 = RunupParams(zeta=0.03, stiffness_ratio=1.0, transition=1.0, preload=0.0, hysteresis=0.05,
                   mean_torque=1.0, alternating_torque=0.2, sweep_rate=0.001, direction="up",
                   start_frequency=0.2, end_frequency=1.8)


def test_backbone_linear_and_bilinear():
    assert backbone(FIG7, 0.5).frequency == pytest.approx(1.0, rel=1e-12)
    for eta in (0.1, 0.4, 0.7):
        p = dataclasses.replace(FIG7, stiffness_ratio=eta, mean_torque=eta * 1.0)
        # mean at the stage bound, no excursion beyond −φ: bilinear ω = 2√η/(1+√η) (notes §5)
        A = 0.3
        # (the orbit ends are found by brentq to 1e-13: frequency to ~1e-8)
        assert backbone(p, A).frequency == pytest.approx(2 * math.sqrt(eta) / (1 + math.sqrt(eta)), rel=1e-7)
        # larger amplitudes reach the opposite stage II: stiffening towards 1
        w = [backbone(p, a).frequency for a in (1.5, 3.0, 10.0, 100.0)]
        assert np.all(np.diff(w) > 0) and w[-1] < 1.0 and w[-1] > 0.97


def test_backbone_against_integrated_free_oscillation():
    # independent check: integrate the conservative oscillator and measure its period
    p = dataclasses.replace(FIG7, stiffness_ratio=0.3, mean_torque=0.3, preload=0.05, hysteresis=0.0)
    bb = backbone(p, 2.0)

    def rhs(t, y):
        return [y[1], p.mean_torque - float(p.restoring(y[0]))]

    def top(t, y):
        return y[1]

    top.direction = -1
    sol = solve_ivp(rhs, (0, 60), [bb.theta_max, 0.0], events=top, rtol=1e-11, atol=1e-12,
                    max_step=0.01)
    tops = sol.t_events[0]
    assert 2 * math.pi / np.mean(np.diff(tops)) == pytest.approx(bb.frequency, rel=1e-4)
    assert sol.y_events[0][0][0] == pytest.approx(bb.theta_max, abs=1e-5)


def test_friction_force_one_and_two_sides():
    small = backbone(FIG7, 0.8)  # only stage II+ reached
    assert friction_force(FIG7, small) == pytest.approx(2 * 0.05 / math.pi)
    big = backbone(FIG7, 50.0)  # both sides, mostly beyond ±φ
    assert friction_force(FIG7, big) == pytest.approx(4 * 0.05 / math.pi, rel=0.05)


@pytest.mark.parametrize("x", [0.05, 0.3, 1.0, 3.0])
@pytest.mark.parametrize("r", [0.2, 0.45])
def test_friction_efficiency_against_friction_slow_flow(x, r):
    def rhs(u, y):
        c = y[0] + 1j * y[1]
        d = -(x + 1j * u) * c - 0.5 * r * c / (abs(c) + 1e-12) - 0.5j
        return [d.real, d.imag]

    c0 = -0.5j / (x - 15j)
    sol = solve_ivp(rhs, (-15, 15), [c0.real, c0.imag], rtol=1e-9, atol=1e-12, dense_output=True)
    u = np.linspace(-5, 15, 8001)
    gmax = np.hypot(*sol.sol(u)).max()
    # the κ(x) fit is within 0.5 % of the friction slow flow (r up to 0.6). The 0.5 % is the fit's
    # stated accuracy, a model error. At x = 1, r = 0.45 the fit is off by 0.4991 % (ratio 0.998)
    # by construction, and that is deterministic. This reference's own error is ~1e-9 absolute
    # (RK45 at rtol 1e-9 vs DOP853 at 1e-12: 1e-11; grid maximum vs continuous maximum: 8e-10),
    # 1/2800 of the 2.3e-6 slack.
    assert gmax == pytest.approx((1 - friction_efficiency(x) * r) * G_of_x(x), rel=0.005)


def test_formula_linear_limit_is_the_slow_flow_curve():
    p = dataclasses.replace(FIG7, hysteresis=0.0, sweep_rate=1e-4)
    f = formula(p)
    x = 0.03 / 0.01
    assert f.Emax == pytest.approx((1 - 0.2 * 0.01) * 0.2 * G_of_x(x) / 0.01, rel=1e-9)
    assert f.omega_e == pytest.approx(1.0)


def test_formula_fig7_cases_and_warnings():
    f = formula(FIG7)
    assert f.Emax == pytest.approx(2.45, rel=0.05)  # numerical 2.451 (tests/test_runup_cli.py case)
    assert not any("outside" in w for w in f.warnings)
    out = formula(dataclasses.replace(FIG7, sweep_rate=0.1))
    assert any("runup.sweep_rate" in w for w in out.warnings)


def test_failure_regions_warn():
    assert FAILURE_REGIONS, "the error map publishes where the goal is not met"
    reg = FAILURE_REGIONS[0]["ranges"]
    p = dataclasses.replace(FIG7, direction=reg["direction"],
                            start_frequency=0.1 if reg["direction"] == "up" else 2.0,
                            end_frequency=2.0 if reg["direction"] == "up" else 0.1,
                            stiffness_ratio=float(np.mean(reg["stiffness_ratio"])),
                            mean_torque=float(np.mean(reg["stiffness_ratio"])),
                            hysteresis=float(np.mean(reg["hysteresis"])),
                            zeta=float(np.mean(reg["zeta"])),
                            sweep_rate=float(np.sqrt(reg["sweep_rate"][0] * reg["sweep_rate"][1])))
    msgs = in_failure_region(p)
    assert msgs and msgs[0] in formula(p).warnings


def test_nonlinear_slow_flow_reduces_to_the_linear_curve():
    from designcalc.runup.averaged import averaged_estimate
    from designcalc.runup.slowflow import D_of_x

    p = dataclasses.replace(FIG7, hysteresis=0.0, sweep_rate=1e-3, start_frequency=0.1,
                            end_frequency=2.0)
    a = averaged_estimate(p)
    x = 0.03 / math.sqrt(1e-3)
    # (NSF) with ω_e = 1, F_h = 0 is (SF): the quasi-steady start at Ω0 = 0.1 and the RK4 step
    # leave < 1e-3 relative
    assert a.Emax == pytest.approx(0.2 * G_of_x(x) / math.sqrt(1e-3), rel=1e-3)
    assert a.Omega_p == pytest.approx(1 + D_of_x(x) * math.sqrt(1e-3), abs=2e-3)
    b = averaged_estimate(p, step=0.05)
    assert a.Emax == pytest.approx(b.Emax, rel=1e-6)


def test_nonlinear_slow_flow_hardening_asymmetry():
    from designcalc.runup.averaged import averaged_estimate

    # η = 0.4, slow sweep, light damping: the amplitude reaches the opposite stage II (hardening);
    # the error map's numerical Emax is 8.73 (run-up) vs 4.45 (run-down); the nonlinear slow flow
    # gives 8.78 / 4.48; the closed form sees the asymmetry only through its backbone-drift step
    # (10.2 / 4.2; without that step 7.58 / 7.64)
    up = dataclasses.replace(FIG7, stiffness_ratio=0.4, mean_torque=0.4, hysteresis=0.0, zeta=0.01,
                             sweep_rate=4e-4, start_frequency=0.1, end_frequency=2.0)
    down = dataclasses.replace(up, direction="down", start_frequency=2.0, end_frequency=0.1)
    a_up, a_down = averaged_estimate(up), averaged_estimate(down)
    assert a_up.Emax == pytest.approx(8.73, rel=0.02)
    assert a_down.Emax == pytest.approx(4.45, rel=0.02)
    assert formula(up).Emax > 1.5 * formula(down).Emax
