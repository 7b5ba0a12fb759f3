"""Property tests over random valid damper curves (hypothesis)."""

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from designcalc.elements.damper import ClutchDamper
from designcalc.elements.excitation import TorqueTable
from designcalc.sdof.model import SdofStepModel
from designcalc.sdof.response import run_step_response

DEG = np.pi / 180


@st.composite
def dampers(draw):
    """Random monotone damper: clearance (possibly zero-width), 1–3 stages a side, optional preload."""
    clearance = draw(st.sampled_from([0.0, 0.1, 0.5, 1.0, 2.0])) * DEG
    # coast side, built outward from the clearance
    th, T = -clearance, 0.0
    coast = [(th, T)]
    for _ in range(draw(st.integers(1, 3))):
        th -= draw(st.floats(1.0, 6.0)) * DEG
        T -= draw(st.floats(10.0, 800.0))
        coast.append((th, T))
    drive = [(clearance, 0.0)] if clearance > 0 else []
    th, T = clearance, 0.0
    for i in range(draw(st.integers(1, 3))):
        th += draw(st.floats(1.0, 6.0)) * DEG
        T += draw(st.floats(10.0, 800.0))
        drive.append((th, T))
        if i == 0 and draw(st.booleans()):  # a preload jump after the first drive stage
            T += draw(st.floats(5.0, 300.0))
            drive.append((th, T))
    th += draw(st.floats(1.0, 6.0)) * DEG  # never end on a jump
    T += draw(st.floats(10.0, 800.0))
    drive.append((th, T))
    pts = sorted(coast, key=lambda p: p[0]) + drive
    if clearance == 0:
        pts = sorted(coast, key=lambda p: p[0])[:-1] + [(0.0, 0.0)] + drive
    h_angles = sorted({p[0] for p in pts})
    h = [[a, draw(st.floats(0.0, 40.0))] for a in h_angles]
    return ClutchDamper.from_breakpoints(pts, h)


@st.composite
def models(draw):
    d = draw(dampers())
    J = draw(st.floats(0.3, 5.0))
    C = draw(st.floats(0.0, 10.0))
    top = float(d.elastic_torques[-1])
    T0 = draw(st.floats(0.0, 1.5 * top))
    Tf = draw(st.floats(-0.2 * top, 0.8 * top))
    te = draw(st.one_of(st.just(0.0), st.floats(1e-4, 0.01)))
    return SdofStepModel(J, C, d, TorqueTable.ramp(T0, Tf, te))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models())
def test_no_nan_and_no_energy_created_after_the_ramp(model):
    r = run_step_response(model, 0.6, 2e-4)
    assert np.all(np.isfinite(r.theta)) and np.all(np.isfinite(r.omega))
    after = r.t >= model.excitation.times[-1]
    Tf = model.excitation.final_torque
    kinetic = 0.5 * model.inertia * r.omega ** 2
    potential = model.damper.potential_energy(r.theta) - Tf * r.theta
    energy = (kinetic + potential)[after]
    # With constant forcing the mechanical energy can only decrease. Tolerance 1e-7 of the energies
    # exchanged: nearly-zero segment stiffnesses (a hysteresis slope in a clearance) leave a
    # closed-form rounding of ~1e-8 relative; a wrong event rule creates energy at 1e-3 or more.
    scale = np.max(kinetic) + np.max(np.abs(potential)) + 1e-12
    # Plus the rounding floor of V itself. potential_energy accumulates the exact segment
    # integrals from the leftmost knot and shifts them so that V(0) = 0, so its absolute error
    # is ~ε·max|V(knot)| over the whole table. Hypothesis seed 5 (--hypothesis-seed=5, no example
    # database) found two such examples, both with T0 = 2e-39 N·m (motion energy ~1e-81 J), where
    # the 1e-7·scale tolerance is only 1e-19 J: an "increase" of 2⁻⁵⁶ J = 0.18·ε·max|V| (table
    # ±2°, max|V| = 0.35 J) and one of 3·2⁻⁵¹ J = 0.07·ε·max|V| (table −11.5°…10°, max|V| = 91 J).
    # Allowance 10·ε·max|V|, a factor ≥ 55 over both. It is < 1e-11 J for any damper of the
    # strategy, so for non-degenerate examples 1e-7·scale is the bound.
    knots = np.unique(np.concatenate([[0.0], model.damper.segments.edges]))
    v_round = np.finfo(float).eps * np.max(np.abs(model.damper.potential_energy(knots)))
    assert np.all(np.diff(energy) <= 1e-7 * scale + 10 * v_round)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models())
def test_exact_and_reference_agree(model):
    # Known limit of the reference (not of the exact solver): a torque step at the rounding level
    # of the torque scale (seen: 2.2e-16 N*m on an undamped, frictionless linear spring at rest on
    # a breakpoint) leaves an oscillation of ~1e-19 rad across the breakpoint that scipy's event
    # finder cannot step past ("stalled", an honest SimulationError). Such steps are skipped here.
    T = model.excitation.torques
    assume(T[0] == T[-1] or abs(T[-1] - T[0]) > 1e-9 * max(abs(float(model.damper.elastic_torques[-1])), 1.0))
    a = run_step_response(model, 0.2, 5e-4)
    b = run_step_response(model, 0.2, 5e-4, method="reference")
    scale = max(np.ptp(a.theta), 1e-6)
    # both locate every event; DOP853 at rtol 1e-12 is good to ~1e-10 of the swing
    assert np.max(np.abs(a.theta - b.theta)) < 1e-7 * scale + 1e-12
