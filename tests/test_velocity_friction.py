"""Velocity-dependent friction of the single-inertia rig: Stribeck friction with stiction and
quadratic drag (``SdofStepModel.static_friction_torque``, ``stribeck_velocity``,
``stribeck_exponent``, ``quadratic_drag``), solved by ``designcalc.sdof.exact.run``: its event
loop with the slip segments integrated by the compiled Dormand–Prince segment
(``designcalc.sdof.located``); the DOP853 path ``sdof.reference.run_event_located`` is the
reference (``tests/test_located_solver.py`` compares the two). Each test checks against something
independent of the located path: the exact closed-form solver, an energy balance, the first-order
averaging result, a closed-form breakaway, an own smooth ODE with solve_ivp, tolerance refinement,
and the command line.

Run ``python -m pytest -q -s tests/test_velocity_friction.py`` to see the figures quoted in
docs/case-format.md ("Velocity-dependent friction and quadratic drag").
"""

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import simpson, solve_ivp

from designcalc.elements.excitation import TorqueTable
from designcalc.errors import InputError
from designcalc.sdof import exact, reference
from designcalc.sdof.events import EV_RELEASE, EV_REVERSAL, EV_STICK
from designcalc.sdof.model import SdofStepModel
from designcalc.sdof.response import run_step_response
from designcalc.timegrid import sample_times

from conftest import CASES, linear_damper

BASE = (CASES / "krak2016-single.toml").read_text()


def _krak_model():
    """The shipped krak2016-single rig (52 events: stage changes, reversals, sticks, releases)."""
    import tomllib

    from designcalc.app import case_from_document

    return case_from_document(tomllib.loads(BASE)).model


def _events_of(raw, kind):
    return raw[raw[:, 1] == kind]


# (a) ------------------------------------------------------------------------------------------

def test_equal_levels_and_no_drag_equal_the_exact_solver():
    """T_s = T_c and c_q = 0: the model takes the located path (a Stribeck term is given, so every
    slip segment is integrated numerically) and must reproduce the closed-form solver. The bound
    is derived from the located path itself: its change between step tolerances 1e-10 (the
    default) and 1e-12 bounds its error at 1e-10 (a 5th-order method: the 1e-12 error is smaller
    by about 100^(5/6)), with a factor 2 of margin."""
    m = _krak_model()
    m_eq = dataclasses.replace(m, static_friction_torque=m.coulomb_torque, stribeck_velocity=0.1)
    assert not m.velocity_dependent and m_eq.velocity_dependent
    t_end = 2.5
    t = sample_times(t_end, 0.781e-3)
    out_x, ev_x = exact.run(m, t, t_end)
    out_l, ev_l = exact.run(m_eq, t, t_end)  # located segments, step tolerance 1e-10
    th12 = exact.run(m_eq, t, t_end, located_rtol=1e-12)[0][:, 0]
    change = float(np.max(np.abs(th12 - out_l[:, 0])))
    bound = 2.0 * max(change, 1e-12)
    err = float(np.max(np.abs(out_l[:, 0] - out_x[:, 0])))
    print(f"\n(a) krak2016-single, T_s = T_c: max |theta_located - theta_exact| = {err:.2e} rad "
          f"(located change rtol 1e-10 -> 1e-12: {change:.2e} rad); events {len(ev_l)} = {len(ev_x)}")
    assert err <= bound and err < 1e-8
    assert len(ev_l) == len(ev_x)
    assert np.array_equal(ev_l[:, 1], ev_x[:, 1]) and np.array_equal(ev_l[:, 3], ev_x[:, 3])
    assert np.max(np.abs(ev_l[:, 0] - ev_x[:, 0])) < 1e-8
    np.testing.assert_array_equal(out_l[:, 3], out_x[:, 3])
    # the step response (method label, metrics) through the same entry
    r = run_step_response(m_eq, t_end, 0.781e-3)
    r0 = run_step_response(m, t_end, 0.781e-3)
    assert r.method == "located" and r0.method == "exact"
    assert r.metrics.t_ds_ss == pytest.approx(r0.metrics.t_ds_ss, abs=1e-6)
    assert r.metrics.t_ss_ni == pytest.approx(r0.metrics.t_ss_ni, abs=1e-6)


def test_models_without_the_terms_are_unchanged():
    m = _krak_model()
    assert m.static_friction_torque is None and m.quadratic_drag == 0.0 and not m.velocity_dependent
    assert m.breakaway_torque == m.coulomb_torque


# (b) ------------------------------------------------------------------------------------------

J_OSC, K_OSC = 0.5, 200.0  # ω = 20 rad/s, period 0.314 s


def _oscillator(cq, theta0=0.2, hysteresis=0.0, **kw):
    """A linear oscillator J θ'' + c_q θ'|θ'| + K θ = 0 released from θ0 at rest (T = 0)."""
    return SdofStepModel(J_OSC, 0.0, linear_damper(K_OSC, hysteresis), TorqueTable.ramp(0.0, 0.0, 0.0),
                         initial_angle=theta0, initial_velocity=0.0, quadratic_drag=cq, **kw)


def test_quadratic_drag_energy_balance():
    """½Jω² + ½Kθ² at t minus at 0 equals −∫ c_q |θ'|³ dt (the drag power c_q θ'|θ'|·θ'); the
    integral by Simpson's rule on a fine grid (its own error ~1e-10 of the integral)."""
    cq = 0.02
    m = _oscillator(cq)
    t_end = 1.0
    t = np.linspace(0.0, t_end, 200_001)
    out, _ = exact.run(m, t, t_end)
    x, v = out[:, 0], out[:, 1]
    energy = 0.5 * J_OSC * v ** 2 + 0.5 * K_OSC * x ** 2
    dissipated = simpson(cq * np.abs(v) ** 3, x=t)
    balance = (energy[-1] - energy[0]) + dissipated
    rel = abs(balance) / dissipated
    print(f"\n(b) energy balance, c_q = {cq} N*m*s^2/rad^2, 1 s: dissipated {dissipated:.6f} J "
          f"({dissipated / energy[0]:.1%} of E0), balance error {balance:.2e} J (relative {rel:.1e})")
    assert dissipated > 0.05 * energy[0]
    assert rel < 1e-8


def test_quadratic_drag_free_decay_matches_averaging():
    """First-order averaging of J θ'' + c_q θ'|θ'| + K θ = 0 with θ = A cos φ, θ' = −Aω sin φ,
    ω² = K/J: over a half cycle (φ from 0 to π, time π/ω) the energy E = ½KA² changes by

        ΔE = −∫ c_q |θ'|³ dt = −c_q A³ω³ (1/ω) ∫_0^π sin³φ dφ = −(4/3) c_q A³ ω²,

    and ΔE = K A ΔA gives ΔA = −(4/3) c_q A² ω²/K = −(4/3)(c_q/J) A² per half cycle (c_q/J has the
    unit 1/rad). Neglected terms are of relative order ε = (c_q/J) A; the turning points (the
    reversal events) give the amplitudes A_n, and the relative deviation of ΔA from the formula
    must be O(ε): below 2ε and halving with ε."""
    devs = []
    for cq in (2e-4, 1e-4):
        m = _oscillator(cq, theta0=0.2)
        t_end = 3.2  # ~20 half cycles
        _, raw = exact.run(m, np.array([0.0, t_end]), t_end)
        amps = np.concatenate([[0.2], np.abs(_events_of(raw, EV_REVERSAL)[:, 2])])
        dA = np.diff(amps)
        predicted = -(4.0 / 3.0) * (cq / J_OSC) * amps[:-1] ** 2
        dev = float(np.max(np.abs(dA / predicted - 1.0)))
        eps = cq / J_OSC * 0.2
        devs.append(dev)
        print(f"\n(b) free decay c_q = {cq:g}: {len(dA)} half cycles, A {amps[0]:.4f} -> {amps[-1]:.4f} rad, "
              f"max |dA/dA_avg - 1| = {dev:.2e} (eps = c_q A/J = {eps:.1e})")
        assert len(dA) >= 18
        assert dev < 2 * eps
    assert devs[1] < 0.6 * devs[0]  # first order: the deviation halves with the damping


# (c) ------------------------------------------------------------------------------------------

J_ST, K_ST, TC, TS, VS = 0.1, 50.0, 2.0, 5.0, 0.05
RATE = 4.0  # N·m/s: a slow ramp of the torque


def _stribeck_rig(cq=0.0, hysteresis=0.0, ramp=(0.0, 20.0, 5.0), **kw):
    return SdofStepModel(J_ST, 0.01, linear_damper(K_ST, hysteresis), TorqueTable.ramp(*ramp),
                         coulomb_torque=TC, static_friction_torque=TS, stribeck_velocity=VS,
                         quadratic_drag=cq, **kw)


def test_stuck_rig_breaks_away_at_the_static_level_then_stick_slips():
    """Stuck at θ = 0 under a torque rising at 4 N·m/s: it breaks away when |T − T_K| reaches
    T_s + H, at t = (T_s + H)/rate exactly (the stick band is found in closed form), not at the kinetic
    level T_c + H; after every later stick it breaks away again when |T − K θ_stick| = T_s + H.
    While slipping the acceleration is that of the kinetic level with the Stribeck excess."""
    H = 1.0
    m = _stribeck_rig(hysteresis=H, ramp=(0.0, 20.0, 5.0))
    assert m.initial_state() == (0.0, 0.0)  # T_o = 0 is inside the band
    t_end = 5.0
    t = sample_times(t_end, 1e-4)
    out, raw = exact.run(m, t, t_end)
    rel = _events_of(raw, EV_RELEASE)
    t_b = (TS + H) / RATE
    print(f"\n(c) breakaway at {rel[0, 0]:.15f} s, closed form (T_s + H)/rate = {t_b:.15f} s; "
          f"{len(rel)} releases, {len(_events_of(raw, EV_STICK))} sticks (stick-slip)")
    assert rel[0, 0] == pytest.approx(t_b, abs=1e-12)
    assert rel[0, 0] > (TC + H) / RATE + 0.5  # not at the kinetic level
    assert len(rel) >= 3 and len(_events_of(raw, EV_STICK)) >= 2  # stick-slip
    for tr, _, xr, _ in rel:
        T = RATE * tr
        assert abs(T - K_ST * xr) == pytest.approx(TS + H, abs=1e-9)
    # in slip: J α = T − C ω − K θ − s (H + T_c) − s (T_s − T_c) exp(−(ω/v_s)²)
    x, v, a, s = out.T
    sl = s != 0
    T = np.minimum(RATE * t, 20.0)
    expect = (T - 0.01 * v - K_ST * x - s * (H + TC) - s * (TS - TC) * np.exp(-(v / VS) ** 2)) / J_ST
    assert np.max(np.abs(a[sl] - expect[sl])) < 1e-9 * np.max(np.abs(a))
    assert np.all(v[~sl] == 0.0)


def test_slip_only_half_swing_matches_an_own_solve_ivp():
    """Released from rest at θ = 0 under a constant 30 N·m (> T_s), the rig swings up through the
    Stribeck region at both ends of the swing; up to the first velocity zero the motion is one
    smooth ODE, integrated here on its own (solve_ivp, Radau and DOP853 would both do):
    J θ'' = T − C θ' − K θ − T_c − (T_s − T_c) exp(−(θ'/v_s)^δ) − c_q θ'², δ = 1.5."""
    cq, delta, T = 0.01, 1.5, 30.0
    m = _stribeck_rig(cq=cq, ramp=(T, T, 0.0), initial_angle=0.0, stribeck_exponent=delta)
    t_end = 0.2
    t = sample_times(t_end, 1e-4)
    out, raw = exact.run(m, t, t_end)
    t_stop = raw[np.isin(raw[:, 1], (EV_REVERSAL, EV_STICK))][0, 0]  # (a stage event at the breakpoint 1 rad)

    def rhs(_, y):
        w = y[1]
        return [w, (T - 0.01 * w - K_ST * y[0] - TC - (TS - TC) * math.exp(-(abs(w) / VS) ** delta)
                    - cq * w * abs(w)) / J_ST]

    def stop(_, y):
        return y[1]

    stop.terminal, stop.direction = True, -1
    own = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-15, events=stop,
                    dense_output=True)
    t_own = float(own.t_events[0][0])
    sel = t < t_stop
    err = float(np.max(np.abs(own.sol(t[sel])[0] - out[sel, 0])))
    print(f"\n(c) slip-only half swing: velocity zero at {t_stop:.12f} s (own ODE {t_own:.12f} s), "
          f"max |theta - theta_own| = {err:.2e} rad over {int(sel.sum())} samples")
    assert np.all(out[sel, 3] == 1)
    assert abs(t_stop - t_own) < 1e-9
    assert err < 1e-10


# (d) ------------------------------------------------------------------------------------------

def test_convergence_under_tolerance_refinement():
    """The krak2016-single rig with T_c = 2, T_s = 5 N·m, v_s = 0.15 rad/s and c_q = 0.5
    N·m·s²/rad²: against rtol 1e-13 the error falls with rtol and is below 1e-9 rad at the default
    1e-12; the event sequence does not change."""
    m = dataclasses.replace(_krak_model(), coulomb_torque=2.0, static_friction_torque=5.0,
                            stribeck_velocity=0.15, quadratic_drag=0.5)
    t_end = 2.5
    t = sample_times(t_end, 0.781e-3)
    th_ref, *_, ev_ref = reference.run_event_located(m, t, t_end, rtol=1e-13)
    errs = []
    for rtol in (1e-8, 1e-10, 1e-12):
        th, *_, ev = reference.run_event_located(m, t, t_end, rtol=rtol)
        errs.append(float(np.max(np.abs(th - th_ref))))
        assert np.array_equal(ev[:, 1], ev_ref[:, 1])
    print(f"\n(d) krak2016-single + Stribeck + drag ({len(ev_ref)} events): max |theta - theta(1e-13)| "
          + ", ".join(f"rtol {r:g}: {e:.1e} rad" for r, e in zip((1e-8, 1e-10, 1e-12), errs)))
    assert errs[0] > errs[1] > errs[2] or errs[2] < 1e-11
    assert errs[2] < 1e-9


# validation ------------------------------------------------------------------------------------

@pytest.mark.parametrize("kw, field", [
    (dict(static_friction_torque=1.0, stribeck_velocity=0.1), "friction.static_friction_torque"),
    (dict(static_friction_torque=5.0), "friction.stribeck_velocity"),
    (dict(static_friction_torque=5.0, stribeck_velocity=0.0), "friction.stribeck_velocity"),
    (dict(stribeck_velocity=0.1), "friction.stribeck_velocity"),
    (dict(static_friction_torque=5.0, stribeck_velocity=0.1, stribeck_exponent=0.1), "friction.stribeck_exponent"),
    (dict(quadratic_drag=-1.0), "friction.quadratic_drag"),
    (dict(quadratic_drag=math.nan), "friction.quadratic_drag"),
])
def test_bad_parameters_are_refused_naming_the_field(kw, field):
    with pytest.raises(InputError) as exc:
        SdofStepModel(J_ST, 0.0, linear_damper(K_ST), TorqueTable.ramp(0.0, 1.0, 0.1), coulomb_torque=TC, **kw)
    assert exc.value.field == field


# (e) ------------------------------------------------------------------------------------------

KEYS_CASE = BASE + (
    '\n[friction]\ncoulomb_torque = "2 N*m"\nstatic_friction_torque = "5 N*m"\n'
    'stribeck_velocity = "0.15 rad/s"\nstribeck_exponent = 2\nquadratic_drag = "0.5 N*m*s^2/rad^2"\n')


def _simulate(tmp_path, text):
    case = tmp_path / "case.toml"
    case.write_text(text)
    return subprocess.run([sys.executable, "-m", "designcalc", "simulate", str(case), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True)


def test_case_file_with_the_keys_runs_through_simulate(tmp_path):
    import json

    import pandas as pd

    proc = _simulate(tmp_path, KEYS_CASE)
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["method"] == "located"
    ts = pd.read_csv(tmp_path / "out" / "timeseries.csv")
    events = pd.read_csv(tmp_path / "out" / "events.csv")
    assert len(ts) == 3202 and len(events) == metrics["n_events"] > 0
    # the same solution as the API on the same model
    m = dataclasses.replace(_krak_model(), coulomb_torque=2.0, static_friction_torque=5.0,
                            stribeck_velocity=0.15, quadratic_drag=0.5)
    r = run_step_response(m, 2.5, 0.781e-3)
    assert np.max(np.abs(ts["theta [rad]"].to_numpy() - r.theta)) < 1e-12


@pytest.mark.parametrize("old, new, field", [
    ('stribeck_velocity = "0.15 rad/s"', 'stribeck_velocity = "0.15 Hz"', "friction.stribeck_velocity"),
    ('stribeck_velocity = "0.15 rad/s"', 'stribeck_velocity = "0.15"', "friction.stribeck_velocity"),
    ('stribeck_velocity = "0.15 rad/s"', 'stribeck_velocity = "-0.15 rad/s"', "friction.stribeck_velocity"),
    ('stribeck_velocity = "0.15 rad/s"', '', "friction.stribeck_velocity"),
    ('static_friction_torque = "5 N*m"', 'static_friction_torque = "1 N*m"', "friction.static_friction_torque"),
    ('static_friction_torque = "5 N*m"', 'static_friction_torque = "5 N*m/rad"', "friction.static_friction_torque"),
    ('"0.5 N*m*s^2/rad^2"', '"0.5 N*m*s^2/rad"', "friction.quadratic_drag"),
    ('"0.5 N*m*s^2/rad^2"', '"0.5 N*m*s^2"', "friction.quadratic_drag"),
    ('"0.5 N*m*s^2/rad^2"', '"-0.5 N*m*s^2/rad^2"', "friction.quadratic_drag"),
    ('stribeck_exponent = 2', 'stribeck_exponent = 20', "friction.stribeck_exponent"),
])
def test_bad_values_are_refused_in_one_line(tmp_path, old, new, field):
    assert old in KEYS_CASE
    proc = _simulate(tmp_path, KEYS_CASE.replace(old, new))
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and f"'{field}'" in lines[0], lines


def test_regularized_solver_includes_the_terms():
    """The regularized model (Krak 2016, Eq. 19, the friction sign smoothed by tanh(η θ')) carries
    the Stribeck excess and the drag too: on the slip-only half swing it follows the event-located
    solution up to the velocity zero (where it would creep instead of reversing cleanly)."""
    m = _stribeck_rig(cq=0.01, ramp=(30.0, 30.0, 0.0), initial_angle=0.0, stribeck_exponent=1.5)
    r = run_step_response(m, 0.2, 1e-4, method="regularized")
    e = run_step_response(m, 0.2, 1e-4)
    t_stop = next(ev.time for ev in e.events if ev.kind in ("reversal", "stick"))
    sel = r.t < t_stop
    err = float(np.max(np.abs(r.theta[sel] - e.theta[sel])))
    # without the terms the swing is visibly different (the check has teeth)
    m0 = dataclasses.replace(m, static_friction_torque=None, stribeck_velocity=None, quadratic_drag=0.0)
    r0 = run_step_response(m0, 0.2, 1e-4, method="regularized")
    print(f"\n(regularized) slip-only half swing: max |theta_reg - theta_event| = {err:.1e} rad "
          f"(without the terms {np.max(np.abs(r0.theta[sel] - e.theta[sel])):.1e} rad)")
    assert err < 1e-4 * np.max(np.abs(e.theta[sel]))
    assert np.max(np.abs(r0.theta[sel] - e.theta[sel])) > 100 * err
