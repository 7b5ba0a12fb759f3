"""Validation of the single-inertia rig solvers against closed forms, energy and each other."""

import math

import numpy as np
import pytest

from designcalc.elements.excitation import TorqueTable
from designcalc.sdof.model import SdofStepModel, static_equilibrium
from designcalc.sdof.response import run_step_response

from conftest import DEG, linear_damper


def test_linear_oscillator_step_matches_closed_form():
    J, K, C = 2.0, 8000.0, 6.0
    T0, Tf = 400.0, 100.0
    model = SdofStepModel(J, C, linear_damper(K), TorqueTable.ramp(T0, Tf, 0.0))
    r = run_step_response(model, 1.0, 1e-4)
    wn = math.sqrt(K / J)
    zeta = C / (2 * math.sqrt(J * K))
    wd = wn * math.sqrt(1 - zeta ** 2)
    a = T0 / K - Tf / K
    exact = Tf / K + a * np.exp(-zeta * wn * r.t) * (np.cos(wd * r.t) + zeta * wn / wd * np.sin(wd * r.t))
    # closed-form segments: the only error is rounding, far below the required 1e-6 of the amplitude
    assert np.max(np.abs(r.theta - exact)) < 1e-9 * abs(a)
    assert r.theta[0] == pytest.approx(T0 / K)


def test_linear_oscillator_ramp_matches_reference():
    model = SdofStepModel(2.0, 6.0, linear_damper(8000.0), TorqueTable.ramp(400.0, 100.0, 0.004))
    a = run_step_response(model, 0.5, 2e-4, method="exact")
    b = run_step_response(model, 0.5, 2e-4, method="reference")
    # DOP853 at rtol 1e-12 is accurate to ~1e-11 rad here
    assert np.max(np.abs(a.theta - b.theta)) < 1e-9


def test_coulomb_decay_is_4H_over_K_per_cycle_and_stops_in_band():
    J, K, H = 1.0, 1000.0, 2.0
    model = SdofStepModel(J, 0.0, linear_damper(K, H), TorqueTable.ramp(0.0, 0.0, 0.0),
                          initial_angle=0.05)
    r = run_step_response(model, 2.0, 1e-4)
    rev = [e for e in r.events if e.kind in ("reversal", "stick")]
    maxima = [e.theta for e in rev if e.theta > 0]
    drops = np.diff(maxima)
    # exact: every full cycle loses 4H/K of amplitude (linear envelope)
    assert np.allclose(drops, -4 * H / K, rtol=1e-9)
    # rounding allowance: |θ_end| − H/K lies within ±9e-17 over 13 ulp-perturbed runs (J, θ0);
    # 1e-15 leaves a factor 10
    assert abs(r.theta[-1]) <= H / K + 1e-15
    assert r.events[-1].kind == "stick"
    assert r.stick_intervals[-1][1] == pytest.approx(2.0)


def _energy_terms(model, r):
    """Work in, kinetic, elastic, viscous and friction energies on the sampled solution.

    The friction work is ∫ (H(θ) + T_c) |dθ| with H integrated exactly in θ between samples (H is
    piecewise linear: its antiderivative is a continuous piecewise quadratic). A trapezoid rule in
    time on H(θ)|θ̇| would be first order where H jumps (H·|θ̇| jumps there), with an error up to
    ½·dt·Σ ΔH·|θ̇| that depends on where the samples fall."""
    from scipy.integrate import cumulative_trapezoid

    d = model.damper
    w_in = cumulative_trapezoid(r.excitation * r.omega, r.t, initial=0.0)
    kinetic = 0.5 * model.inertia * r.omega ** 2
    elastic = d.potential_energy(r.theta) - d.potential_energy(r.theta[0])
    viscous = cumulative_trapezoid((model.damping + d.stage_damping * d.stiffness(r.theta)) * r.omega ** 2, r.t, initial=0.0)
    s = d.segments  # H = h_a + h_k θ on segment j; F_j = h_a θ + ½ h_k θ² + c_j, continuous at the edges
    c = np.zeros(len(s.h_a))
    for i, e in enumerate(s.edges):
        c[i + 1] = c[i] + (s.h_a[i] - s.h_a[i + 1]) * e + 0.5 * (s.h_k[i] - s.h_k[i + 1]) * e * e
    j = s.index(r.theta)
    F = s.h_a[j] * r.theta + 0.5 * s.h_k[j] * r.theta ** 2 + c[j]
    step = np.abs(np.diff(F)) + model.coulomb_torque * np.abs(np.diff(r.theta))
    friction = np.concatenate([[0.0], np.cumsum(step)])
    return w_in, kinetic, elastic, viscous, friction


def test_energy_balance_on_the_example_damper(example_model):
    r = run_step_response(example_model, 0.6, 2e-6)
    w_in, kinetic, elastic, viscous, friction = _energy_terms(example_model, r)
    residual = w_in - (kinetic + elastic + viscous + friction)
    scale = np.max(np.abs(elastic))
    # The solution is exact, so the residual is quadrature error only. With the friction work
    # integrated exactly in θ it is O(dt²): residual / scale = 1.1e-7, 2.7e-8, 4.5e-9, 1.1e-9 at
    # dt = 20, 10, 4, 2 µs. Bound ×10 at dt = 2 µs. (The old trapezoid-in-time friction gave
    # 4.5e-6, 5.6e-6, 1.8e-6 at dt = 4, 2, 1 µs: first order at the 8° jump of H, with a worst
    # case of 1.06e-5 against the old bound of 1e-5.)
    assert np.max(np.abs(residual)) < 1e-8 * scale


def test_regularized_converges_to_exact():
    # two-stage damper with clearance, no preload; check on 0.15 s (before any long stick)
    from designcalc.elements.damper import ClutchDamper

    dm = ClutchDamper.from_breakpoints([[-0.1, -600.0], [-0.01, 0.0], [0.01, 0.0], [0.1, 900.0]],
                                       [[0.0, 8.0]])
    model = SdofStepModel(1.5, 1.0, dm, TorqueTable.ramp(600.0, 50.0, 0.002))
    exact = run_step_response(model, 0.15, 1e-4)
    errors = []
    for eta in (1e1, 1e2, 1e3):
        reg = run_step_response(model, 0.15, 1e-4, method="regularized",
                                displacement_regularization=1e4, velocity_regularization=eta)
        errors.append(np.max(np.abs(reg.theta - exact.theta)))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 2e-3 * np.ptp(exact.theta)


def test_initial_equilibrium_on_loading_branch(example_damper):
    theta = static_equilibrium(example_damper, 1200.0)
    assert example_damper.elastic_torque(theta) + example_damper.hysteresis(theta) == pytest.approx(1200.0)
    # inside the preload jump the rig rests on the preload angle
    assert static_equilibrium(example_damper, 300.0) == pytest.approx(8 * DEG)
    theta_c = static_equilibrium(example_damper, -500.0)
    assert example_damper.elastic_torque(theta_c) - example_damper.hysteresis(theta_c) == pytest.approx(-500.0)


def test_stick_at_preload_terminates(example_damper):
    # final torque inside the preload band: the rig bounces on the 8° preload and sticks there
    model = SdofStepModel(2.9, 0.0, example_damper, TorqueTable.ramp(1200.0, 300.0, 0.004))
    r = run_step_response(model, 3.0, 1e-3)
    assert r.events[-1].kind == "stick"
    assert abs(r.theta[-1] - 8 * DEG) < 1e-9


def test_exact_and_reference_agree_on_example(example_model):
    a = run_step_response(example_model, 2.0, 7.81e-4)
    b = run_step_response(example_model, 2.0, 7.81e-4, method="reference")
    assert np.max(np.abs(a.theta - b.theta)) < 1e-8
    assert [e.kind for e in a.events] == [e.kind for e in b.events]


@pytest.mark.parametrize("C", [9.013091501705025e-266, 1e-300, 1e-13])
def test_vanishing_damping_in_a_clearance_gives_the_undamped_response(C):
    """Found by hypothesis: in a zero-stiffness clearance stage with C = 9e-266 the exponential
    form of the segment solution (P1 = F0/C) overflowed to NaN. C/J below 1e-12 /s is now the
    undamped segment; the response equals the C = 0 one."""
    import numpy as np

    from designcalc.elements.damper import ClutchDamper
    from designcalc.elements.excitation import TorqueTable
    from designcalc.sdof.model import SdofStepModel
    from designcalc.sdof.response import run_step_response

    a = np.radians([-1.1, -0.1, 0.1, 1.1, 2.1])
    d = ClutchDamper(a, np.array([-10.0, 0.0, 0.0, 10.0, 20.0]), a, np.zeros(5))

    def theta(c):
        m = SdofStepModel(inertia=1.0, damping=c, damper=d, excitation=TorqueTable(np.array([0.0, 0.0]),
                                                                                    np.array([0.0, 1.0])))
        return run_step_response(m, 0.6, 2e-4).theta

    ref = theta(0.0)
    got = theta(C)
    assert np.all(np.isfinite(got))
    assert np.max(np.abs(got - ref)) < 1e-12
