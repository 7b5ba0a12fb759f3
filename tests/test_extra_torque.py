"""Extra torque terms (designcalc/elements/extra_torque.py): the case tables, the friction terms
folded into the damper's H and the velocity terms of the located segments, each checked against
something independent: the test's own equations (np.interp of the case's breakpoints, an own
smooth ODE integrated with solve_ivp), a closed-form breakaway and an energy balance."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import simpson, solve_ivp

from designcalc.elements.excitation import TorqueTable
from designcalc.elements.extra_torque import TERMS, ExtraTerm
from designcalc.errors import InputError
from designcalc.sdof import exact
from designcalc.sdof.events import EV_RELEASE
from designcalc.sdof.model import SdofStepModel
from designcalc.sdof.response import run_step_response
from designcalc.files.cases import parse_case

from conftest import CASES, linear_damper

BASE = (CASES / "krak2016-single.toml").read_text()
DEG = math.pi / 180


def _krak():
    return parse_case(BASE).model


# ------------------------------------------------------------------ friction terms (folded into H)

def test_load_and_angle_friction_fold_into_h_exactly():
    """H'(θ) = H(θ) + μ|T_K(θ)| + c|θ| on a fine grid, with H and T_K interpolated by the test from
    the case file's own breakpoints (away from the jumps, where either limit is right)."""
    m = _krak()
    mu, c = 0.03, 40.0
    folded = m.with_extra_torque([ExtraTerm("load_friction", mu), ExtraTerm("angle_friction", c)])
    el = np.array([[-9.7, -960], [-6.7, -110], [-3.7, 0], [0.5, 0], [8, 300], [8, 500], [16, 1500]], float)
    hy = np.array([[-9.7, 40], [-3.7, 40], [-3.7, 0.6], [8, 0.6], [8, 20], [16, 20]], float)
    th = np.linspace(-12, 18, 3001) * DEG
    th = th[np.min(np.abs(th[:, None] - np.array([-3.7, 8.0]) * DEG), axis=1) > 1e-4]
    ex, ey = el[:, 0] * DEG, el[:, 1]
    # T_K extended with the end slopes, H held beyond its ends (the case format's rules)
    tk = np.interp(th, ex, ey)
    lo, hi = th < ex[0], th > ex[-1]
    tk[lo] = ey[0] + (th[lo] - ex[0]) * (ey[1] - ey[0]) / (ex[1] - ex[0])
    tk[hi] = ey[-1] + (th[hi] - ex[-1]) * (ey[-1] - ey[-2]) / (ex[-1] - ex[-2])
    # right-continuous jumps: np.interp takes the last of equal x, which is the right limit
    h = np.interp(th, hy[:, 0] * DEG, hy[:, 1])
    want = h + mu * np.abs(tk) + c * np.abs(th)
    got = folded.damper.hysteresis(th)
    assert np.max(np.abs(got - want)) < 1e-9
    assert np.array_equal(folded.damper.elastic_torques, m.damper.elastic_torques)
    assert not folded.velocity_dependent  # friction terms keep the closed-form solver


def test_stage_friction_adds_on_its_stage_only():
    m = _krak()
    folded = m.with_extra_torque([ExtraTerm("stage_friction", 7.0, stage="III+")])
    lo, hi = [(s.lower, s.upper) for s in m.damper.stages if s.short == "III+"][0]
    th = np.linspace(-12, 18, 1201) * DEG
    th = th[(np.abs(th - lo) > 1e-6) & (np.abs(th - hi) > 1e-6)]
    inside = (th > lo) & (th < hi)
    np.testing.assert_allclose(folded.damper.hysteresis(th) - m.damper.hysteresis(th), np.where(inside, 7.0, 0.0),
                               atol=1e-12)


def test_a_stuck_rig_breaks_away_at_the_load_friction_level():
    """A rig at rest in a linear stage under a torque rising at 10 N·m/s slips when T exceeds
    T_K + H + μ|T_K| at its angle: t = (K θ_o (1 + μ) + H)/rate (closed form)."""
    K, H, mu, rate = 2000.0, 5.0, 0.05, 10.0
    theta0 = 0.05
    base = SdofStepModel(0.5, 0.0, linear_damper(K, H), TorqueTable.ramp(K * theta0, K * theta0 + rate * 10.0, 10.0),
                         initial_angle=theta0)
    m = base.with_extra_torque([ExtraTerm("load_friction", mu)])
    t = np.linspace(0.0, 4.0, 4001)
    _, ev = exact.run(m, t, 4.0)
    releases = ev[ev[:, 1] == EV_RELEASE]
    want = (mu * K * theta0 + H) / rate
    assert len(releases) and abs(releases[0, 0] - want) < 1e-9


# ------------------------------------------------------------------ velocity terms (located)

J_OSC, K_OSC = 0.5, 200.0


def _phi(term: ExtraTerm, x, v, stage=(-np.inf, np.inf)):
    """The test's own basis functions (module docstring of extra_torque), for θ̇ of one sign."""
    if term.term == "cubic_damping":
        return v ** 3
    if term.term == "load_damping":
        return v * np.abs(K_OSC * x)
    if term.term == "angle_damping":
        return v * np.abs(x)
    if term.term == "stage_viscous":
        return v * ((x >= stage[0]) & (x < stage[1]))
    return np.sign(v) * (1.0 - np.exp(-np.abs(v) / term.velocity))


VELOCITY_TERMS = [ExtraTerm("cubic_damping", 0.002), ExtraTerm("load_damping", 2e-3), ExtraTerm("angle_damping", 3.0),
                  ExtraTerm("friction_rise", 1.5, velocity=0.5)]


@pytest.mark.parametrize("term", VELOCITY_TERMS, ids=lambda t: t.term)
def test_velocity_term_half_swing_matches_an_own_ode(term):
    """A linear oscillator released from 0.2 rad at rest, no friction: the first half swing (slip
    only, θ̇ < 0) against the test's own smooth ODE J θ̈ = −K θ − c φ(θ, θ̇) (solve_ivp DOP853 at rtol
    1e-12), to 1e-9 rad; the velocity zero to 1e-8 s."""
    m = SdofStepModel(J_OSC, 0.0, linear_damper(K_OSC, 0.0), TorqueTable.ramp(0.0, 0.0, 0.0),
                      initial_angle=0.2).with_extra_torque([term])
    assert m.velocity_dependent
    t = np.linspace(0.0, 0.3, 3001)
    out, ev = exact.run(m, t, 0.3)

    def rhs(tt, y):
        return [y[1], (-K_OSC * y[0] - term.coefficient * _phi(term, y[0], y[1])) / J_OSC]

    def zero(tt, y):
        return y[1] if tt > 1e-6 else -1.0

    zero.terminal, zero.direction = True, 1
    sol = solve_ivp(rhs, (0.0, 0.3), [0.2, 0.0], method="DOP853", rtol=1e-12, atol=1e-14, events=zero,
                    dense_output=True)
    t_stop = float(sol.t_events[0][0])
    first = ev[ev[:, 1] != 1][0]  # the first reversal or stick (stage edges do not count)
    assert abs(first[0] - t_stop) < 1e-8
    sel = (t > 1e-6) & (t < t_stop)
    assert np.max(np.abs(out[sel, 0] - sol.sol(t[sel])[0])) < 1e-9


def test_stage_viscous_acts_on_its_stage_only():
    """krak2016-single with a viscous term on stage III+ (where the release starts): at every slip
    sample the torque the equation of motion leaves, T(t) − J θ̈ − C θ̇ − T_K(θ) − H(θ) sgn θ̇, is
    30 N·m·s/rad × θ̇ inside III+ and 0 outside (T_K and H from the damper's curves)."""
    m = _krak()
    lo, hi = [(s.lower, s.upper) for s in m.damper.stages if s.short == "III+"][0]
    ext = m.with_extra_torque([ExtraTerm("stage_viscous", 30.0, stage="III+")])
    t = np.linspace(0.0, 1.0, 10001)
    b, _ = exact.run(ext, t, 1.0)
    x, v, acc, slip = b.T
    sel = (slip != 0) & (np.abs(x - lo) > 1e-7) & (np.abs(x - hi) > 1e-7)
    left = (m.excitation(t) - m.inertia * acc - m.damping * v - m.damper.elastic_torque(x)
            - m.damper.hysteresis(x) * slip)[sel]
    inside = ((x >= lo) & (x < hi))[sel]
    want = np.where(inside, 30.0 * v[sel], 0.0)
    assert inside.any() and (~inside).any()
    assert np.max(np.abs(left - want)) < 1e-9 * np.max(np.abs(m.excitation(t)))


def test_velocity_terms_energy_balance():
    """½Jθ̇² + ½Kθ² at t minus at 0 equals −∫ Σ c φ θ̇ dt (Simpson on a fine grid) with every
    velocity term at once, over 1 s of a free oscillation (several reversals)."""
    terms = VELOCITY_TERMS
    m = SdofStepModel(J_OSC, 0.0, linear_damper(K_OSC, 0.0), TorqueTable.ramp(0.0, 0.0, 0.0),
                      initial_angle=0.2).with_extra_torque(terms)
    t = np.linspace(0.0, 1.0, 200_001)
    out, _ = exact.run(m, t, 1.0)
    x, v = out[:, 0], out[:, 1]
    energy = 0.5 * J_OSC * v ** 2 + 0.5 * K_OSC * x ** 2
    power = sum(term.coefficient * _phi(term, x, v) * v for term in terms)
    dissipated = simpson(power, x=t)
    err = energy[-1] - energy[0] + dissipated
    print(f"\nvelocity terms energy balance: dissipated {dissipated:.6f} J of {energy[0]:.6f} J, error {err:.2e} J")
    assert dissipated > 0.2 * energy[0]
    assert abs(err) < 1e-6 * energy[0]


# ------------------------------------------------------------------ case files and solvers

EXTRA = """
[[extra_torque]]
term = "load_friction"
coefficient = 0.02

[[extra_torque]]
term = "load_damping"
coefficient = "1e-4 s/rad"

[[extra_torque]]
term = "stage_viscous"
stage = "III+"
coefficient = "0.5 N*m*s/rad"

[[extra_torque]]
term = "friction_rise"
coefficient = "2 N*m"
velocity = "30 deg/s"
"""


def test_case_tables_build_the_model():
    m = parse_case(BASE + EXTRA).model
    assert [t.term for t in m.extra_torque] == ["load_damping", "stage_viscous", "friction_rise"]
    assert m.extra_torque[2].velocity == pytest.approx(30 * DEG)
    want = _krak().with_extra_torque([ExtraTerm("load_friction", 0.02)])
    np.testing.assert_array_equal(m.damper.hysteresis_torques, want.damper.hysteresis_torques)
    r = run_step_response(m, 2.5, 0.781e-3)
    assert r.method == "located"
    with pytest.raises(InputError, match="simulation.solver"):
        run_step_response(m, 2.5, 0.781e-3, method="reference")
    assert set(TERMS) == {"load_friction", "angle_friction", "stage_friction", "cubic_damping", "load_damping",
                          "angle_damping", "stage_viscous", "friction_rise"}


@pytest.mark.parametrize("old, new, field", [
    ('coefficient = "1e-4 s/rad"', 'coefficient = "1e-4 s"', "extra_torque[1].coefficient"),
    ('term = "load_damping"', 'term = "load_dampin"', "extra_torque[1].term"),
    ('stage = "III+"', 'stage = "IX+"', "extra_torque[2].stage"),
    ('coefficient = 0.02', 'coefficient = -0.02', "extra_torque[0].coefficient"),
    ('velocity = "30 deg/s"\n', '', "extra_torque[3].velocity"),
    ('coefficient = "2 N*m"', 'coefficient = "2 N*m/rad"', "extra_torque[3].coefficient"),
])
def test_bad_tables_are_refused_in_one_line(tmp_path, old, new, field):
    path = tmp_path / "bad.toml"
    path.write_text(BASE + EXTRA.replace(old, new))
    proc = subprocess.run([sys.executable, "-m", "designcalc", "simulate", str(path), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert field in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
