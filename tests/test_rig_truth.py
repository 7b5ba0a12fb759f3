"""Validation of the independent truth simulator (tests/rig_truth.py).

The simulator is checked against closed forms, not against designcalc: the linear oscillator
(step and ramp), the Coulomb decay of 4H/K per cycle, the linear two-inertia arm (matrix
exponential), the static initial state at rest, and convergence in the velocity scale v_s, the
integrator tolerances and the width of the preload step. Then ONE cross-check against
designcalc's exact event-driven solver on nominal rigs: both must mean the same physics, within
a bound derived from the regularisation. Nothing here depends on the diagnosis outcome.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.linalg import expm

import rig_truth as rt

DEG = math.pi / 180


def linear_rig(K=7000.0, J=2.9, C=4.0, H=0.0, To=900.0, Tf=100.0, te=0.0, pre=0.0) -> rt.Rig:
    """T_K = K θ (one stage through θ = 0, no clearance), constant H."""
    return rt.Rig("lin", J, C, ((-1.0, -K), (1.0, K)), ((0.0, H),), To, Tf, te, pre, "test")


def sigma_floor(omega) -> float:
    """The smallest velocity noise of the scenarios: 0.4 % of max|ω| [rad/s]."""
    return 0.004 * float(np.max(np.abs(omega)))


# ----------------------------------------------------------------------------- closed forms
def linear_closed_form(rig: rt.Rig, t):
    """θ(t), ω(t) of J θ̈ + C θ̇ + K θ = T(t) from rest at θ_o = T_o/K under a ramp T_o → T_f over
    t_e (t_e = 0: a step): the step or ramp response of the damped oscillator, superposed."""
    K = rig.elastic[1][1]
    w = math.sqrt(K / rig.inertia)
    z = rig.damping / (2 * math.sqrt(K * rig.inertia))
    wd = w * math.sqrt(1 - z * z)
    dT = rig.final_torque - rig.initial_torque
    t = np.asarray(t, dtype=float)

    def step(s):  # unit step response and its derivative (x'' + 2ζωx' + ω²x = ω² 1(t))
        s = np.maximum(s, 0.0)
        e = np.exp(-z * w * s)
        x = 1 - e * (np.cos(wd * s) + z / math.sqrt(1 - z * z) * np.sin(wd * s))
        v = e * (w / math.sqrt(1 - z * z)) * np.sin(wd * s)
        return x, v

    def ramp(s):  # unit ramp response r(t) = ∫ step (0 before its start)
        s = np.maximum(s, 0.0)
        e = np.exp(-z * w * s)
        a, b = 2 * z / w, (2 * z * z - 1) / wd
        x = s - a + e * (a * np.cos(wd * s) + b * np.sin(wd * s))
        return x, step(s)[0]

    if rig.ramp_time == 0:
        x, v = step(t)
        return rig.initial_torque / K + dT / K * x, dT / K * v
    x1, v1 = ramp(t)
    x2, v2 = ramp(t - rig.ramp_time)
    te = rig.ramp_time
    return rig.initial_torque / K + dT / K * (x1 - x2) / te, dT / K * (v1 - v2) / te


@pytest.mark.parametrize("te", [0.0, 0.004])
def test_linear_oscillator_matches_the_exact_damped_solution(te):
    rig = linear_rig(te=te)
    t = np.arange(0, 2.0, rt.SAMPLE_PERIOD)
    sim = rt.simulate(rig, rt.Truth(), t)
    theta, omega = linear_closed_form(rig, t)
    amp = abs(rig.initial_torque - rig.final_torque) / rig.elastic[1][1]
    err_theta = np.max(np.abs(sim.theta - theta)) / amp
    err_omega = np.max(np.abs(sim.omega - omega)) / np.max(np.abs(omega))
    # measured 1.8e-7 of the amplitude at rtol = 1e-8 (1.5e-8 at 1e-9, 1.9e-9 at 1e-10: the
    # integrator's global error over 16 periods); the bound is 1e-6, and 1e-6 of max|ω| is 2.5e-4
    # of the smallest velocity noise of the scenarios
    assert err_theta < 1e-6 and err_omega < 1e-6, (err_theta, err_omega)


def test_coulomb_decay_is_4H_over_K_per_cycle_and_stops_in_the_stick_band():
    K, H, J = 7000.0, 20.0, 2.9
    rig = linear_rig(K=K, J=J, C=0.0, H=H, To=710.0, Tf=0.0)
    w = math.sqrt(K / J)
    theta_o = (rig.initial_torque - H) / K  # loading branch: K θ_o + H = T_o
    n_half = 0  # half-cycles until a reversal falls inside the stick band |θ| ≤ H/K
    while theta_o - 2 * n_half * H / K > H / K:
        n_half += 1
    t_peaks = np.arange(n_half + 1) * math.pi / w  # the exact reversal times (harmonic half-cycles)
    t_end = t_peaks[-1] + 0.3
    t = np.unique(np.concatenate([np.arange(0.0, t_end, rt.SAMPLE_PERIOD), t_peaks]))
    sim = rt.simulate(rig, rt.Truth(), t)
    peaks = sim.theta[np.searchsorted(t, t_peaks)]
    exact = np.array([(-1) ** k * (theta_o - 2 * k * H / K) for k in range(n_half + 1)])
    # The regularisation removes friction work H ∫(1 − tanh|θ̇|/v_s)|θ̇|dt = 2 H v_s² (π²/24)/|θ̈| per
    # reversal (θ̇ ≈ θ̈ (t − t_r) near it), an amplitude change of that over K·|A − H/K|; with the
    # time lag it is O(J H v_s²/(K² A²)) ~ 1e-15 rad here: the integrator's error (rtol 1e-8 of θ_o)
    # dominates. Bound: 1e-6 θ_o (measured 9e-8 θ_o; the decrement per cycle to 2.4e-7 of 4H/K).
    lost = 2 * H * rt.VELOCITY_SCALE ** 2 * quad(lambda u: u * (1 - math.tanh(u)), 0, 50)[0]
    reg_bound = n_half * lost / (K * (K * (abs(exact[-1]) - H / K) / J) * (abs(exact[-1]) - H / K))
    err = np.max(np.abs(peaks - exact))
    assert err < 1e-6 * theta_o + 10 * reg_bound, (err, reg_bound)
    decrement = np.abs(peaks[:-2]) - np.abs(peaks[2:])  # per cycle
    assert np.allclose(decrement, 4 * H / K, rtol=0, atol=2e-6 * theta_o), decrement / (4 * H / K)
    # at rest inside the stick band; afterwards it creeps toward 0 at most v_s·atanh(K|θ|/H)
    stop = exact[-1]
    assert abs(stop) <= H / K
    after = t > t_peaks[-1] + 0.05
    creep = rt.VELOCITY_SCALE * math.atanh(min(K * abs(stop) / H, 1 - 1e-12)) * (t_end - t_peaks[-1])
    assert np.max(np.abs(sim.theta[after] - stop)) < creep + 1e-6 * theta_o
    assert np.max(np.abs(sim.omega[after])) < 10 * rt.VELOCITY_SCALE


def test_two_inertia_arm_matches_the_matrix_exponential():
    K = 7000.0
    rig = linear_rig(K=K, C=4.0, To=900.0, Tf=100.0)
    truth = rt.Truth(arm=(0.6, 115.0, 0.02))
    t = np.arange(0.0, 0.5, rt.SAMPLE_PERIOD)
    sim = rt.simulate(rig, truth, t)
    a = sim.arm
    J_h, J_a, k_a, c_a, C = a["J_h"], a["J_a"], a["k_a"], a["c_a"], rig.damping
    # the arm tuning: the higher undamped mode of the linear pair is at 115 Hz
    w2 = np.linalg.eigvals(np.linalg.solve(np.diag([J_h, J_a]), [[K + k_a, -k_a], [-k_a, k_a]])).real
    assert math.sqrt(max(w2)) / (2 * math.pi) == pytest.approx(115.0, rel=1e-9)
    A = np.array([[0, 1, 0, 0],
                  [-(K + k_a) / J_h, -(C + c_a) / J_h, k_a / J_h, c_a / J_h],
                  [0, 0, 0, 1],
                  [k_a / J_a, c_a / J_a, -k_a / J_a, -c_a / J_a]])
    x_eq = np.array([rig.final_torque / K, 0, rig.final_torque / K + rig.final_torque / k_a, 0])
    x0 = np.array([rig.initial_torque / K, 0, rig.initial_torque / K + rig.initial_torque / k_a, 0])
    ex = np.array([x_eq + expm(A * s) @ (x0 - x_eq) for s in t])
    amp = (rig.initial_torque - rig.final_torque) / K
    # measured at rtol = 1e-8: θ 7e-8 of the amplitude, ω 1.1e-6 of max|ω| (1.3e-7 and 2e-8 at
    # rtol 1e-9 and 1e-10: the integrator's error, over 58 periods of the 115-Hz arm mode); bounds
    # 10x the measured, 1e-5 max|ω| is still 2.5e-3 of the smallest velocity noise
    assert np.max(np.abs(sim.theta - ex[:, 2])) < 1e-6 * amp  # the arm: what the sensor sees
    assert np.max(np.abs(sim.omega - ex[:, 3])) < 1e-5 * np.max(np.abs(ex[:, 3]))
    assert np.max(np.abs(sim.theta_hub - ex[:, 0])) < 1e-6 * amp


@pytest.mark.parametrize("name", ["A", "B"])
def test_the_static_initial_state_is_at_rest(name):
    rig = dataclasses.replace(rt.rig(name), pretrigger=0.2)
    truth = rt.Truth(coulomb_torque=5.0)
    theta_o = rt.static_equilibrium(rig, truth, rig.initial_torque)
    el = rt.Curve(rig.elastic, extend=True)
    hy = rt.Curve(rig.hysteresis, extend=False)
    # on the loading branch: T_K + H + T_c = T_o, the smallest such angle
    assert el(theta_o) + hy(theta_o) + 5.0 == pytest.approx(rig.initial_torque, abs=1e-9)
    grid = np.linspace(0, theta_o, 2000, endpoint=False)
    assert np.all(el.values(grid) + hy.values(grid) + 5.0 < rig.initial_torque)
    t = rt.sample_times(rig)
    sim = rt.simulate(rig, truth, t)
    pre = t < 0
    # the regularised friction (zero at θ̇ = 0) builds up at |θ̇| ~ v_s: the rig creeps at a few
    # v_s (measured 4.9 v_s = 0.002 σ on A and B), far below the noise floor
    assert np.max(np.abs(sim.omega[pre])) < 10 * rt.VELOCITY_SCALE
    assert np.max(np.abs(sim.omega[pre])) < 0.05 * sigma_floor(sim.omega)
    # it creeps forward by 7.6e-6 rad (4e-4°) in 0.2 s: < 10 v_s t, and < 0.1 of the angle
    # sensor's noise (0.2 % of a swing of ~0.35 rad)
    creep = np.max(np.abs(sim.theta[pre] - theta_o))
    assert creep < 10 * rt.VELOCITY_SCALE * rig.pretrigger
    assert creep < 0.1 * 0.002 * np.ptp(sim.theta)


@pytest.mark.parametrize("name,truth", [
    ("A", rt.Truth()),
    ("B", rt.Truth()),
    ("A", rt.Truth(stage_damping=8e-4, coulomb_torque=10.0)),
    ("B", rt.Truth(stribeck=(5.0, 15.0, 0.1))),
    ("A", rt.Truth(arm=(0.6, 115.0, 0.02))),
], ids=["A", "B", "A-stage+coulomb", "B-stribeck", "A-arm"])
def test_convergence_in_velocity_scale_tolerances_and_preload_width(name, truth):
    rig = dataclasses.replace(rt.rig(name), pretrigger=0.1)  # the creep at rest included
    t = rt.sample_times(rig)
    base = rt.simulate(rig, truth, t)
    sigma = sigma_floor(base.omega)
    d_vs = np.max(np.abs(rt.simulate(rig, truth, t, velocity_scale=rt.VELOCITY_SCALE / 2).omega - base.omega))
    d_tol = np.max(np.abs(rt.simulate(rig, truth, t, rtol=rt.RTOL / 2,
                                      atol=tuple(a / 2 for a in rt.ATOL)).omega - base.omega))
    d_w = np.max(np.abs(rt.simulate(rig, truth, t, width=rt.PRELOAD_WIDTH / 2).omega - base.omega))
    # measured (v_s = 1e-5 rad/s, 0.1 s at rest first): v_s/2 changes ω by 0.02-0.04 σ at most
    # (RMS 0.005 σ), the tolerances by 2e-5..3e-4 σ, the jump width by 4e-5..1.5e-2 σ (σ = 0.4 %
    # of max|ω|, the smallest noise of the scenarios). With v_s = 1e-4 the creep at rest before
    # the release made v_s/2 change ω by 0.26-0.47 σ: that is why v_s is 1e-5.
    assert d_vs < 0.1 * sigma, d_vs / sigma
    assert d_tol < 0.01 * sigma, d_tol / sigma
    assert d_w < 0.1 * sigma, d_w / sigma


# ----------------------------------------------------------------------------- curves, stages
def test_stage_labels_and_stiffness_scaling_follow_the_documented_convention():
    el = rt._deg(rt.KRAK_ELASTIC)
    labels = [s.label for s in rt.stages(el)]
    assert labels == ["III-", "II-", "I-", "0", "I+", "II+", "III+", "IV+"]
    # III+ × 1.1: pivot at its lower end (8°, 500 N·m), the end moves to 500 + 1.1·1000
    new = rt.scale_stage(el, "III+", 1.1)
    assert [a for a, _ in new] == [a for a, _ in el]
    assert new[-1][1] == pytest.approx(1600.0) and new[-2][1] == pytest.approx(500.0)
    # I+ × 0.9: slope about 0.5°, the preload keeps its 200 N·m and III+ its slope, shifted by −30
    new = rt.scale_stage(el, "I+", 0.9)
    assert [v for _, v in new] == pytest.approx([-960, -110, 0, 0, 270, 470, 1470])
    # I− × 1.2: pivot at its upper end (−3.7°, 0), the coast side beyond shifted by −22 N·m
    new = rt.scale_stage(el, "I-", 1.2)
    assert [v for _, v in new] == pytest.approx([-982, -132, 0, 0, 300, 500, 1500])
    with pytest.raises(ValueError):
        rt.scale_stage(el, "II+", 1.1)  # a preload is no stiffness


def test_curves_regularise_jumps_and_extend_end_slopes():
    el = rt.Curve(rt._deg(rt.KRAK_ELASTIC), extend=True)
    hy = rt.Curve(rt._deg(rt.KRAK_HYSTERESIS), extend=False)
    w = rt.PRELOAD_WIDTH
    k1, k3 = 300 / (7.5 * DEG), 1000 / (8 * DEG)
    assert el(8 * DEG - 40 * w) == pytest.approx(300.0 - k1 * 40 * w, abs=1e-9)  # the step is done
    assert el(8 * DEG + 40 * w) == pytest.approx(500.0 + k3 * 40 * w, abs=1e-9)  # within ±40 w
    assert el(8 * DEG) == pytest.approx(400.0)  # the middle of the smooth step
    assert el.slope(8 * DEG + 1e-3) == pytest.approx(k3) and el.slope(8 * DEG - 1e-3) == pytest.approx(k1)
    assert el(20 * DEG) == pytest.approx(1500 + 1000 * 4 / 8)  # the III+ slope extended
    assert el.slope(0.0) == 0.0  # the clearance
    assert hy(30 * DEG) == pytest.approx(20.0) and hy(-30 * DEG) == pytest.approx(40.0)  # held


# ----------------------------------------------------------------------------- the catalogue
def test_catalogue_names_families_and_quick_subset():
    full, quick = rt.scenarios("full"), rt.scenarios("quick")
    names = [s.name for s in full]
    assert len(names) == len(set(names))
    assert {s.name for s in quick} <= set(names)
    fam = {s.name.rsplit("/", 1)[0] for s in full}
    assert fam == {s.name.rsplit("/", 1)[0] for s in quick}  # one seed of every family
    for r in "AB":
        for m in rt.VOCABULARY:
            assert f"{r}/{m}/0" in names
        for e in rt.OUT_OF_VOCABULARY:
            assert f"{r}/{e}/0" in names
    assert sum(s.group == "none" and s.sensors == "vibrometer" for s in full) == 8
    groups = {s.group for s in full}
    assert groups == {"single", "none", "pair", "oov", "arm", "sensor"}


def test_a_record_has_the_rig_sensors():
    scn = next(s for s in rt.scenarios("quick") if s.name == "A/stage_damping/0")
    text, frame, truth = scn.build()
    assert list(frame.columns) == ["t", "theta", "omega", "torque"]
    assert np.allclose(np.diff(frame.t), rt.SAMPLE_PERIOD, rtol=0, atol=1e-12)
    assert frame.t.iloc[-1] - frame.t.iloc[0] == pytest.approx(rt.RECORD_LENGTH, abs=rt.SAMPLE_PERIOD)
    assert "[initial]" not in text and 'model = "sdof-step"' in text
    assert set(truth) >= {"stage_damping", "noise", "rig", "pretrigger"}
    sig = truth["noise"]["sigma_omega"]
    # the white noise is seen in the quiet tail: std of the second difference / √6
    tail = frame.omega.to_numpy()[-200:]
    assert np.std(np.diff(tail, 2)) / math.sqrt(6) == pytest.approx(sig, rel=0.2)
    angle = next(s for s in rt.scenarios("quick") if s.sensors == "angle").build()[1]
    assert list(angle.columns) == ["t", "theta", "torque"]
    velocity = next(s for s in rt.scenarios("quick") if s.sensors == "velocity").build()[1]
    assert list(velocity.columns) == ["t", "omega", "torque"]


@pytest.mark.slow
def test_every_scenario_builds_and_hidden_effects_are_detectable():
    for scn in rt.scenarios("full"):
        text, frame, truth = scn.build(detectability=True)
        assert np.all(np.isfinite(frame.to_numpy()))
        hidden = scn.mechanisms or scn.effect
        if hidden and scn.effect != "flexible_arm":
            # RMS ≥ 4 σ over the active record and a peak ≥ 10 σ (measured: RMS 4.3-52, peak 17-165)
            assert truth["detectability"] >= 4 and truth["detectability_peak"] >= 10, (scn.name, truth)
        elif scn.effect == "flexible_arm" and not scn.mechanisms:
            # the arm rings after the release and at every preload crossing: peak 8-16 σ
            assert truth["detectability_peak"] >= 5, (scn.name, truth)


# ----------------------------------------------------------------------------- the cross-check
@pytest.mark.parametrize("name,seed,pretrigger", [("A", 1, 0.0), ("B", 7, 0.1)])
def test_cross_check_against_designcalc_exact_solver(name, seed, pretrigger):
    """Truth and designcalc's exact solver mean the same physics (the only designcalc check).

    The regularised truth converges to the exact non-smooth model linearly in v_s and in the
    width w of the smoothed jumps (measured on 10 rigs: the difference to designcalc is
    2.1–2.2 × the change from v_s to v_s/2 where the creep at rest dominates, and it sits at a
    crossing of a hysteresis jump where w dominates), so the truth's error is about
    2·(|x(v_s) − x(v_s/2)| + |x(w) − x(w/2)|); the bound is 3·(...) (margin 1.5) plus 1e-3 σ for
    the integrator tolerance (2e-4 σ measured). With pre-trigger samples designcalc starts from
    the static state at t = 0 while the truth has crept for 0.1 s (about 4e-6 rad).
    """
    from designcalc.files.cases import parse_case
    from designcalc.sdof import exact

    rig = dataclasses.replace(rt.rig(name, np.random.default_rng(seed)), pretrigger=pretrigger)
    t = rt.sample_times(rig)
    k = t >= -1e-12
    model = parse_case(rt.case_text(rig)).model
    assert model.initial_state()[0] == pytest.approx(rt.static_equilibrium(rig, rt.Truth(), rig.initial_torque),
                                                     abs=1e-12)
    out, _ = exact.run(model, t[k], float(t[-1]))
    s1 = rt.simulate(rig, rt.Truth(), t)
    s_vs = rt.simulate(rig, rt.Truth(), t, velocity_scale=rt.VELOCITY_SCALE / 2)
    s_w = rt.simulate(rig, rt.Truth(), t, width=rt.PRELOAD_WIDTH / 2)
    sigma = sigma_floor(s1.omega)
    for attr, col, floor in (("omega", 1, 1e-3 * sigma), ("theta", 0, 1e-8)):
        x1, x_vs, x_w = (getattr(s, attr)[k] for s in (s1, s_vs, s_w))
        bound = 3 * (np.max(np.abs(x1 - x_vs)) + np.max(np.abs(x1 - x_w))) + floor
        diff = np.max(np.abs(x1 - out[:, col]))
        assert diff <= bound, (attr, diff, bound)
    # and the agreement is far below the noise: measured max 0.016 σ (0.064 σ after the creep)
    assert np.max(np.abs(s1.omega[k] - out[:, 1])) < 0.1 * sigma
