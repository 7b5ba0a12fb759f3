"""Validation and property tests of the chain model and its event-segmented solver."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import eigh

from designcalc.chain import (AppliedTorque, ChainModel, ClearanceContact, ClutchDamperCoupling, DragTorque,
                              GearMesh, Inertia, Spring, ViscousDamper, reduce_rigid, simulate_chain)
from designcalc.elements.damper import ClutchDamper
from designcalc.elements.excitation import TorqueTable
from designcalc.sdof.model import SdofStepModel
from designcalc.sdof.response import run_step_response

DEG = math.pi / 180


def saleh_like_damper():
    """The A1 reconstruction of cases/saleh2015-a1-3dof.toml (pre-damper, preload, hysteresis)."""
    el = [(-14, -3550.3), (-12, -1805.3), (-2, -60), (-2, -10), (2, 10), (2, 60), (12, 1805.3), (14, 3550.3)]
    hy = [(-12, 0), (-12, 40), (-2, 40), (-2, 0), (2, 0), (2, 40), (12, 40), (12, 0)]
    return ClutchDamper.from_breakpoints([(a * DEG, t) for a, t in el], [(a * DEG, t) for a, t in hy])


def three_dof(k12=6e4, k23=5e5, backlash=0.4 * DEG, damper=None, T0=1700.0, T1=20.0, ramp=2e-3):
    damper = damper or saleh_like_damper()
    return ChainModel(
        inertias=(Inertia("arm", 2.6), Inertia("shaft", 0.05), Inertia("hub", 0.02), Inertia("ground", kind="ground")),
        couplings=(Spring("arm_shaft", "arm", "shaft", k12, 2.2),
                   ClearanceContact("spline", "shaft", "hub", k23, 8.0, backlash),
                   ClutchDamperCoupling("clutch", "hub", "ground", damper),
                   ViscousDamper("bearing", "hub", "ground", 4.9)),
        loads=(AppliedTorque("excitation", "arm", TorqueTable.ramp(T0, T1, ramp)),),
        backlash_side="drive")


@pytest.mark.parametrize("method", ["DOP853", "expm"])
def test_zero_backlash_single_stage_equals_modal_superposition(method):
    """A linear chain (zero backlash, one clutch stage, no hysteresis, proportional damping
    C = b K) driven by a step torque from rest: the event-segmented nonlinear solver must equal
    the classical modal superposition q = Σ φ_i φ_iᵀ F / ω_i² (1 − e^{−ζω t}(cos ω_d t +
    ζ/√(1−ζ²) sin ω_d t)).

    The third mode (951 Hz, ζ = 0.6) has died out after ~1 ms, and from then on DOP853's step
    is limited by stability (h·ω₃ ≈ 6), not by accuracy. At the step nodes its remnant is
    ~5e-12 rad, but the dense output at the sample times amplifies it 100-1000x, and where the
    samples fall relative to the steps depends on the rounding (CPU, BLAS, numpy SIMD). At the
    default rtol 1e-10 / atol 1e-12 the error against the modal solution is 2.7e-8 of the peak
    here (1.9e-7 on the issue's Xeon). Over 320 runs with the inertias and stiffnesses perturbed
    by a few ulps (emulating another CPU's rounding) the median is 2e-8 and the worst 1.6e-6.
    A tighter rtol does not help (rtol 1e-11 … 1e-13 at atol 1e-12 have the same spread): the
    remnant follows atol. So the check of the full state runs the reference at rtol 1e-13 /
    atol 1e-16, which is not slower (the step is stability-limited). At the default tolerances
    the two modes DOP853 resolves are checked on their own."""
    b = 2e-4  # C = b K [s]
    k_clutch = 1.0e4
    damper = ClutchDamper.from_breakpoints([(-1.0, -k_clutch), (1.0, k_clutch)], [(0.0, 0.0)], stage_damping=b)
    J = np.array([2.6, 0.05, 0.02])
    k12, k23 = 6e4, 5e5
    T = 500.0
    model = ChainModel(
        inertias=(Inertia("arm", J[0]), Inertia("shaft", J[1]), Inertia("hub", J[2]), Inertia("ground", kind="ground")),
        couplings=(Spring("arm_shaft", "arm", "shaft", k12, b * k12),
                   ClearanceContact("spline", "shaft", "hub", k23, b * k23, 0.0),
                   ClutchDamperCoupling("clutch", "hub", "ground", damper)),
        loads=(AppliedTorque("step", "arm", TorqueTable(np.array([0.0, 0.0]), np.array([0.0, T]))),),
        initial_angles=(0.0, 0.0, 0.0, 0.0), initial_velocities=(0.0, 0.0, 0.0, 0.0))
    # rtol/atol are used by DOP853 only (expm propagates each segment exactly)
    r = simulate_chain(model, 0.25, 5e-4, method=method, rtol=1e-13, atol=1e-16)
    M = np.diag(J)
    K = np.array([[k12, -k12, 0], [-k12, k12 + k23, -k23], [0, -k23, k23 + k_clutch]])
    w2, phi = eigh(K, M)
    w = np.sqrt(w2)
    F = np.array([T, 0.0, 0.0])
    t = r.t
    q = np.zeros((3, len(t)))
    for i in range(3):
        z = b * w[i] / 2
        wd = w[i] * math.sqrt(1 - z * z)
        resp = 1 - np.exp(-z * w[i] * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
        q += np.outer(phi[:, i], phi[:, i] @ F / w2[i] * resp)
    err = np.max(np.abs(r.theta[:3] - q))
    # err / peak over 280 ulp-perturbed runs (see the docstring): DOP853 at rtol 1e-13 / atol
    # 1e-16: median 1.4e-10, worst 6.1e-9 (the tail is heavy: the worst is 40x the median), so
    # 1e-7 leaves a factor 16. expm: exact up to rounding, worst 8.2e-14 of 20 runs; 1e-12 leaves
    # a factor 12.
    bound = {"DOP853": 1e-7, "expm": 1e-12}[method]
    assert err < bound * np.max(np.abs(q))
    if method == "DOP853":
        # The default tolerances, projected on the two modes DOP853 resolves (8.97 Hz, 160 Hz):
        # P = Φ₁₂Φ₁₂ᵀM. The 951 Hz dense-output noise is left out (it reaches 1.6e-6 of the peak,
        # see the docstring). Resolved-mode error / peak over 320 ulp-perturbed runs: median
        # 6e-11, worst 3.9e-9 (5.7e-10 unperturbed); bound ×10.
        rd = simulate_chain(model, 0.25, 5e-4, method=method)
        P = phi[:, :2] @ phi[:, :2].T @ M
        assert np.max(np.abs(P @ (rd.theta[:3] - q))) < 4e-8 * np.max(np.abs(q))


def test_energy_balance_with_backlash_hysteresis_and_stick():
    """KE + V − (KE + V)(0) = W_in − D along a run with spline impacts, stage changes, stick and
    slip: the residual is integration error only (rtol 1e-10) — below 1e-8 of the energy scale."""
    r = simulate_chain(three_dof(), 0.25, 2e-4)
    kinds = {e.kind for e in r.events}
    assert {"contact_open", "contact_close", "stage", "stick", "release"} <= kinds
    en = r.energy()
    scale = max(np.max(en["kinetic"]), np.max(en["potential"]))
    assert np.max(np.abs(en["residual"])) < 1e-8 * scale
    assert np.all(np.diff(en["dissipated"]) >= -1e-9 * scale)  # dissipation never decreases


def test_energy_balance_with_driven_motion_and_gears():
    """A driven flywheel, a clutch damper with hysteresis and a gear mesh with backlash: the work
    the prescribed motion does equals KE + V + D (to integration tolerance)."""
    from designcalc.chain import SpeedProfile

    damper = ClutchDamper.from_breakpoints([(-0.05, -10.0), (0.0, 0.0), (0.05, 12.0), (0.1, 200.0)],
                                           [(0.0, 0.5), (0.05, 0.5), (0.05, 3.0)])
    prof = SpeedProfile([0.0, 0.3], [0.0, 40.0], order=2, amplitude=0.02)
    model = ChainModel(
        inertias=(Inertia("flywheel", kind="driven", motion=prof), Inertia("hub", 0.02), Inertia("gear", 0.004)),
        couplings=(ClutchDamperCoupling("clutch", "flywheel", "hub", damper),
                   GearMesh("mesh", "hub", "gear", 2e7, 100.0, 1e-4, radius_a=0.03, radius_b=0.05)),
        loads=(DragTorque("drag", "gear", 0.1),))
    r = simulate_chain(model, 0.4, 2e-4)
    en = r.energy()
    scale = max(np.max(en["kinetic"]), np.max(np.abs(en["work_in"])))
    assert np.max(np.abs(en["residual"])) < 1e-7 * scale
    assert any(e.kind == "contact_open" for e in r.events)


def test_stuck_clutch_is_a_rigid_link_inside_its_band():
    """While a clutch damper is stuck its relative velocity is zero and its constraint torque lies
    in [T_K − H, T_K + H] (set-valued Coulomb friction, Krak 2016 Eq. 16)."""
    r = simulate_chain(three_dof(), 0.25, 2e-4)
    d, dd = r.relative("clutch")
    e = r.coupling_index("clutch")
    checked = 0
    for iv in r.stick_intervals:
        sel = (r.t > iv["start"] + 1e-6) & (r.t < iv["end"] - 1e-6)
        if not np.any(sel):
            continue
        checked += 1
        assert np.max(np.abs(dd[sel])) < 1e-8
        x = float(d[sel][0])
        lo, hi = r.model.couplings[e].band(x)
        tq = r.coupling_torque[e][sel]
        assert np.all(tq >= lo - 1e-6 * abs(lo)) and np.all(tq <= hi + 1e-6 * abs(hi))
    assert checked >= 2


@pytest.mark.parametrize("method", ["DOP853", "expm"])
def test_rigid_spline_limit_reproduces_sdof_step_response(method):
    """Lumping J1, J2, J3 through rigid arm and spline couplings (Saleh 2015, Fig. 5b) gives the
    single-inertia rig; the chain solver must reproduce the foundation's exact SDOF solution
    (closed-form segments, ~1e-12 rad) including stick, release and preload events. Tolerance
    1e-8 rad: DOP853 at rtol 1e-10 on angles of ~0.2 rad."""
    chain = three_dof()
    sdof_chain = reduce_rigid(chain, ["arm_shaft", "spline"], keep="hub")
    assert len(sdof_chain.free) == 1
    assert sdof_chain.inertia("hub").inertia == pytest.approx(2.67)
    sdof = SdofStepModel(inertia=2.67, damping=4.9, damper=saleh_like_damper(),
                         excitation=TorqueTable.ramp(1700.0, 20.0, 2e-3))
    exact = run_step_response(sdof, 0.6, 2e-4, "exact")
    r = simulate_chain(sdof_chain, 0.6, 2e-4, method=method)
    hub = r.inertia_index("hub")
    # measured: DOP853 5.7e-11 rad and 6.0e-9 rad/s, expm 2.2e-12 and 1.2e-10, with no spread
    # over 16 ulp-perturbed runs (the step is accuracy-limited here): factors ≥ 170
    assert np.max(np.abs(r.theta[hub] - exact.theta)) < 1e-8
    assert np.max(np.abs(r.omega[hub] - exact.omega)) < 1e-6
    stick_exact = [e.time for e in exact.events if e.kind == "stick"]
    stick_chain = [e.time for e in r.events if e.kind == "stick" and e.time > 0]
    assert len(stick_chain) == len(stick_exact)
    assert np.allclose(stick_chain, stick_exact, atol=1e-8)
    # In these 0.6 s there is no stick after t = 0, so the two lists above are empty. The check
    # that has teeth is the whole sequence: release, stage and reversal events (the chain also
    # records the initial stick at t = 0). Times differ by 1.0e-11 s (DOP853) and 7e-13 s (expm),
    # with no spread over 16 ulp-perturbed runs: 1e-8 leaves a factor 1000.
    ev_exact = [(e.kind, e.time) for e in exact.events]
    ev_chain = [(e.kind, e.time) for e in r.events if e.time > 0]
    assert [k for k, _ in ev_chain] == [k for k, _ in ev_exact]
    assert np.allclose([t for _, t in ev_chain], [t for _, t in ev_exact], rtol=0, atol=1e-8)


@pytest.mark.slow
def test_stiff_spline_converges_to_the_rigid_limit():
    """With the arm and spline stiffness raised and the backlash removed the 3DOF response of the
    hub approaches the SDOF one (first 0.15 s): the deviation falls with the stiffness."""
    sdof = SdofStepModel(inertia=2.67, damping=4.9, damper=saleh_like_damper(),
                         excitation=TorqueTable.ramp(1700.0, 20.0, 2e-3))
    exact = run_step_response(sdof, 0.15, 2e-4, "exact")
    errs = []
    for scale in (1.0, 10.0):
        r = simulate_chain(three_dof(k12=6e4 * scale, k23=5e5 * scale, backlash=0.0), 0.15, 2e-4, rtol=1e-9)
        errs.append(np.max(np.abs(r.theta[r.inertia_index("hub")] - exact.theta)))
    assert errs[1] < 0.5 * errs[0]


def test_static_state_shifts_upstream_inertias_through_the_backlash():
    """Saleh 2015, Eq. 9: loaded from zero, J1 and J2 are rotated through the backlash: the spline
    relative angle is b/2 + T_o/K23 and the arm spring carries T_o."""
    m = three_dof()
    th, _ = m.initial_state()
    assert th[1] - th[2] == pytest.approx(0.2 * DEG + 1700.0 / 5e5, rel=1e-12)
    assert th[0] - th[1] == pytest.approx(1700.0 / 6e4, rel=1e-12)


def test_sdof_reduction_of_the_4dof_powertrain():
    """Li 2015, Eq. 7: lumping the transmission with the hub gives
    I_eq = I1 + I2 + I3 (R2/R3)² + I4 (R2 R3'/(R3 R4))² and reflected drags
    T_eq = T_d1 + T_d2 R2/R3 + T_d3 R2 R3'/(R3 R4); the SDOF stage-I frequency √(K_I/I_eq)/2π is
    within 1 % of the 4DOF one (the transmission modes are > 200 Hz)."""
    from designcalc.files.cases import load_case
    from designcalc.chain.modal import modal_analysis

    case = load_case("cases/li2015-truck-4dof.toml")
    m = case.model
    red = reduce_rigid(m, ["input_shaft", "headset", "unloaded_pair"], keep="hub")
    I1, I2, I3, I4 = 0.02, 0.008, 0.03, 0.004
    R2, R3, R3p, R4 = 0.03, 0.06, 0.035, 0.07
    I_eq = I1 + I2 + I3 * (R2 / R3) ** 2 + I4 * (R2 * R3p / (R3 * R4)) ** 2
    assert red.inertia("hub").inertia == pytest.approx(I_eq, rel=1e-12)
    T_eq = sum(ld.torque for ld in red.loads)
    assert T_eq == pytest.approx(0.5 + 1.0 * R2 / R3 + 0.2 * R2 * R3p / (R3 * R4), rel=1e-12)
    f4 = modal_analysis(m)[0].frequencies_hz[0]
    f1 = modal_analysis(red)[0].frequencies_hz[0]
    assert f4 == pytest.approx(12.0, abs=1e-3)
    assert f1 == pytest.approx(f4, rel=0.01)
    assert f1 > f4  # lumping removes compliance


def test_speed_profile_derivatives_are_consistent():
    """ω and α of the run-up profile with a varying firing amplitude are the derivatives of θ
    (central differences; across a knot the speed is continuous, α may jump, so α is checked only
    off the knots)."""
    from designcalc.chain import SpeedProfile

    p = SpeedProfile([0, 0.2, 0.4, 1.0], [0, 20.9, 41.9, 167.6], 2, 0.0,
                     amplitude_times=[0, 0.2, 0.4, 0.7, 1.0], amplitudes=np.radians([0, 2.5, 1.5, 0.35, 0.1]))
    # Off the knots the central difference is O(h²). At a knot α jumps (by 103 rad/s² at 0.4 s),
    # so there the difference is first order: error Δα·h/4, 2.6e-5 rad/s at h = 1e-6, which is
    # 0.63 of the 4.1e-5 tolerance. At h = 1e-7 it is 2.6e-6 (worst ratio 0.063, a factor 16).
    # Rounding, ε·|θ|/h ≤ 2e-7 rad/s for ω and ε·|ω|/h ≤ 4e-7 rad/s² for α (worst α ratio 1.1e-3),
    # stays far below both tolerances.
    h = 1e-7
    for t in (0.1, 0.2, 0.3, 0.4, 0.55, 0.7, 0.9, 1.0, 1.1):  # knots included: ω must be continuous
        th, w, a = p(t)
        assert w == pytest.approx((p(t + h)[0] - p(t - h)[0]) / (2 * h), rel=1e-6, abs=1e-6)
        if t not in (0.2, 0.4, 0.7, 1.0):
            assert a == pytest.approx((p(t + h)[1] - p(t - h)[1]) / (2 * h), rel=1e-5, abs=1e-4)


def test_refined_damping_decays_faster():
    """Saleh 2015, Fig. 10: the refined model (β = 0.02) dissipates more than the hysteresis-only
    model, so the late clutch-torque swing is smaller and the dissipated energy larger."""
    from designcalc.files.cases import load_case

    out = {}
    for name in ("saleh2015-a1-3dof", "saleh2015-a1-3dof-refined"):
        m = load_case(f"cases/{name}.toml").model
        r = simulate_chain(m, 0.4, 2e-4)
        late = r.t > 0.25
        out[name] = (np.ptp(r.coupling_torque[r.coupling_index("clutch")][late]), r.dissipated[-1])
    base, refined = out["saleh2015-a1-3dof"], out["saleh2015-a1-3dof-refined"]
    assert refined[0] < base[0]
    assert refined[1] > base[1]


@pytest.mark.slow
def test_stiff_transmission_converges_to_the_li_sdof():
    """Li 2015, Eq. 7: with zero backlash and the shaft and mesh stiffness raised, the 4DOF clutch
    relative angle approaches the lumped SDOF one (first 0.45 s of the run-up)."""
    import dataclasses

    from designcalc.files.cases import load_case

    m = load_case("cases/li2015-truck-4dof.toml").model
    red = reduce_rigid(m, ["input_shaft", "headset", "unloaded_pair"], keep="hub")
    d_sdof, _ = simulate_chain(red, 0.45, 2e-4).relative("clutch")
    errs = []
    for scale in (1.0, 10.0):
        cs = []
        for c in m.couplings:
            if isinstance(c, (Spring, ClearanceContact)):
                c = dataclasses.replace(c, stiffness=c.stiffness * scale)
            if isinstance(c, ClearanceContact):
                c = dataclasses.replace(c, backlash=0.0)
            cs.append(c)
        r = simulate_chain(dataclasses.replace(m, couplings=tuple(cs)), 0.45, 2e-4, rtol=1e-9)
        d4, _ = r.relative("clutch")
        errs.append(np.max(np.abs(d4 - d_sdof)) / np.ptp(d_sdof))
    assert errs[1] < errs[0]
    assert errs[1] < 0.1


def test_two_clutch_dampers_in_series_stick_together():
    """Two hysteretic dampers in series (two simultaneous rigid-link constraints in the KKT
    system): the energy balance holds and the chain comes to rest with both stuck, each carrying
    the applied torque (static equilibrium of a series chain)."""
    d1 = ClutchDamper.from_breakpoints([(-0.2, -400.0), (0.2, 400.0)], [(0.0, 6.0)])
    d2 = ClutchDamper.from_breakpoints([(-0.2, -1000.0), (0.2, 1000.0)], [(0.0, 4.0)])
    model = ChainModel(
        inertias=(Inertia("ground", kind="ground"), Inertia("mid", 0.05), Inertia("end", 0.2)),
        couplings=(ClutchDamperCoupling("c1", "mid", "ground", d1), ClutchDamperCoupling("c2", "end", "mid", d2),
                   ViscousDamper("loss", "end", "ground", 0.05)),
        loads=(AppliedTorque("T", "end", TorqueTable.ramp(0.0, 60.0, 0.01)),),
        initial_angles=(0.0, 0.0, 0.0), initial_velocities=(0.0, 0.0, 0.0))
    r = simulate_chain(model, 2.0, 1e-3)
    en = r.energy()
    scale = max(np.max(en["kinetic"]), np.max(en["potential"]))
    assert np.max(np.abs(en["residual"])) < 1e-8 * scale
    stuck_at_end = {iv["element"] for iv in r.stick_intervals if iv["end"] == r.t[-1]}
    assert stuck_at_end == {"c1", "c2"}
    # each carries T: the torque on its inertia b (ground for c1, mid for c2) is +60 N·m
    assert r.coupling_torque[0][-1] == pytest.approx(60.0, rel=1e-9)
    assert r.coupling_torque[1][-1] == pytest.approx(60.0, rel=1e-9)
    # and the relative angles are inside the friction bands of the static load
    for e, d in ((0, d1), (1, d2)):
        x = float((r.model.kinematics[e] @ r.theta)[-1])
        assert abs(float(d.elastic_torque(x)) - 60.0) <= float(d.hysteresis(x)) + 1e-9


def test_fast_path_equals_reference_solver():
    """The exact matrix-exponential fast path and the DOP853 reference give the same event
    sequence (to 2e-8 s) and trajectories (1e-8 rad: the reference's integration error) on the
    3DOF rig with spline rattle, stage changes, stick and release."""
    m = three_dof()
    a = simulate_chain(m, 0.3, 2e-4)
    b = simulate_chain(m, 0.3, 2e-4, method="expm")
    assert [(e.kind, e.element) for e in a.events] == [(e.kind, e.element) for e in b.events]
    # rtol=0: allclose's default rtol 1e-5 would allow 1.9e-6 s at t = 0.19 s. The event times of
    # DOP853 at rtol 1e-10 differ from the exact expm ones by at most 1.9e-9 s (a stick at 0.189 s;
    # 5.0e-10 s at rtol 1e-12). The spread over 16 ulp-perturbed runs is nil; bound ×10.
    assert np.allclose([e.time for e in a.events], [e.time for e in b.events], rtol=0, atol=2e-8)
    # measured 1.6e-10 rad (6.7e-11 at rtol 1e-12), no spread over 16 ulp-perturbed runs: factor 60
    assert np.max(np.abs(a.theta - b.theta)) < 1e-8
    assert np.all(np.isnan(b.dissipated))  # no energy bookkeeping on the fast path


def test_fast_path_refuses_non_polynomial_inputs():
    from designcalc.chain import SpeedProfile
    from designcalc.errors import InputError

    prof = SpeedProfile([0.0, 0.3], [0.0, 40.0], order=2, amplitude=0.02)
    model = ChainModel(inertias=(Inertia("f", kind="driven", motion=prof), Inertia("hub", 0.02)),
                       couplings=(Spring("k", "f", "hub", 100.0, 0.1),))
    with pytest.raises(InputError, match="simulation.solver"):
        simulate_chain(model, 0.1, 1e-3, method="expm")
    assert simulate_chain(model.__class__(inertias=(Inertia("f", kind="driven", motion=SpeedProfile([0.0, 0.3], [0.0, 40.0])),
                                                    Inertia("hub", 0.02)), couplings=model.couplings),
                          0.1, 1e-3, method="expm").t[-1] == pytest.approx(0.1)


def _random_chain(seed: int) -> ChainModel:
    """A 3DOF chain with random inertias, stiffnesses, backlash, a random multi-stage damper with
    preloads, hysteresis and stage damping, and a random ramp torque (seeded)."""
    rng = np.random.default_rng(seed)
    J = rng.uniform(0.02, 1.0, 3)
    a1 = rng.uniform(0.01, 0.05)
    a2 = a1 + rng.uniform(0.02, 0.1)
    k1, k2, k3 = rng.uniform(50, 500), rng.uniform(1000, 5000), rng.uniform(10000, 30000)
    pre = rng.uniform(0, 20)
    T1 = k1 * a1
    T2 = T1 + pre + k2 * (a2 - a1)
    T3 = T2 + k3 * 0.05
    el = [(-a2 - 0.05, -T3), (-a2, -T2), (-a1, -T1 - pre), (-a1, -T1), (a1, T1), (a1, T1 + pre), (a2, T2),
          (a2 + 0.05, T3)]
    H = rng.uniform(0, 0.3 * T1 + 5)
    d = ClutchDamper.from_breakpoints(el, [(-a1, H * rng.uniform(0, 1)), (a1, H)], stage_damping=rng.uniform(0, 1e-3))
    return ChainModel(
        inertias=(Inertia("j1", J[0]), Inertia("j2", J[1]), Inertia("j3", J[2]), Inertia("g", kind="ground")),
        couplings=(Spring("s", "j1", "j2", rng.uniform(2e3, 2e4), rng.uniform(0, 2)),
                   ClearanceContact("c", "j2", "j3", rng.uniform(2e3, 2e4), rng.uniform(0, 2), rng.uniform(0, 0.02)),
                   ClutchDamperCoupling("d", "j3", "g", d), ViscousDamper("v", "j3", "g", rng.uniform(0, 1))),
        loads=(AppliedTorque("T", "j1", TorqueTable.ramp(rng.uniform(-1, 1) * T2, rng.uniform(-1, 1) * T2,
                                                         rng.uniform(0, 0.02))),),
        backlash_side="drive")


def test_random_chains_energy_balance_and_fast_path_property():
    """Property (hypothesis over seeds): for random chains with backlash, preloads, hysteresis and
    stage damping, the energy residual stays below 1e-7 of the energy scale (observed ≤ 2e-9), and
    the fast path reproduces the reference's event sequence and angles (1e-7 rad; observed ≤ 3e-10)."""
    from hypothesis import given, settings, strategies as st

    @settings(max_examples=8, deadline=None, derandomize=True)  # reproducible in CI
    @given(st.integers(0, 2 ** 31 - 1))
    def check(seed):
        m = _random_chain(seed)
        r = simulate_chain(m, 0.3, 5e-4)
        en = r.energy()
        scale = max(np.max(en["kinetic"]), np.max(en["potential"]), 1e-9)
        assert np.max(np.abs(en["residual"])) < 1e-7 * scale
        f = simulate_chain(m, 0.3, 5e-4, method="expm")
        assert [(e.kind, e.element) for e in r.events] == [(e.kind, e.element) for e in f.events]
        assert np.max(np.abs(r.theta - f.theta)) < 1e-7

    check()


def test_hub_held_on_a_preload_edge_rests_instead_of_chattering(monkeypatch):
    """Saleh rig with a worn spline, 2 s: after the motion the hub sits on the 2° preload edge
    (T_f = 20 N·m lies inside the preload jump 10 … 60 + H) while the arm mode still forces it
    through the spline. Without the edge rest (EDGE_SNAP = 0) the hub bounces on the edge with
    ~1e-10 rad penetrations thousands of times; with it the solver sticks it on the preload."""
    import dataclasses
    import math

    from designcalc.files.cases import load_case
    from designcalc.chain import solver as chain_solver
    from designcalc.errors import SimulationError

    model = load_case("cases/saleh2015-a1-3dof.toml").model
    spline = next(c for c in model.couplings if c.name == "spline")
    worn = model.replace_coupling("spline", dataclasses.replace(spline, stiffness=1.5e5,
                                                                 backlash=math.radians(1.2)))
    r = chain_solver.simulate_chain(worn, 2.0, 1e-3, method="expm", max_events=2000)
    assert len(r.events) < 600
    assert r.events[-1].kind in ("stick", "release", "stage")
    monkeypatch.setattr(chain_solver, "EDGE_SNAP", 0.0)
    with pytest.raises(SimulationError):
        chain_solver.simulate_chain(worn, 2.0, 1e-3, method="expm", max_events=2000)
