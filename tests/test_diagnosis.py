"""Model-discrepancy diagnosis: hidden-effect tests (a truth model with one hidden mechanism,
vibrometer-like noise, θ from integrated noisy velocity; the diagnosis sees only the nominal case
and the CSV), the null case, the Krak 2016 Table 4 story, and the pieces.

Parameter tolerance: |p̂ − p| ≤ 5 SE + 2 % of p. The standard error from the Jacobian and the
estimated noise covers the noise; 5 SE leaves room for the estimator's nonlinearity (non-smooth
stick/impact dynamics) and the ±10 % uncertainty of the noise level estimated from 1/10 of the
record; the 2 % floor covers the error of the measured initial state (θ(0) from the record, the
velocity at t = 0 set to rest), which no candidate parameter absorbs exactly.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import diagnosis_synth as synth  # noqa: E402
from diagnosis_synth import check_recovered  # noqa: E402

from designcalc.files.cases import parse_case  # noqa: E402
from designcalc.cli import main  # noqa: E402
from designcalc.diagnosis import run_diagnosis  # noqa: E402
from designcalc.diagnosis.mechanisms.base import second_stage  # noqa: E402
from designcalc.diagnosis.envelope import stage_decay  # noqa: E402
from designcalc.signals.forcing import simplify_polyline  # noqa: E402
from designcalc.files.measured import read_measured  # noqa: E402


def diagnose(tmp_path, mechanism, noise, seed, duration=1.0, **kw):
    text, frame, truth = synth.scenario(seed, mechanism, noise, duration)
    csv = tmp_path / f"{mechanism}-{seed}.csv"
    frame.to_csv(csv, index=False)
    case = parse_case(text)
    result = run_diagnosis(case.model, [read_measured(csv)], **kw)
    return result, truth, text, csv


# ------------------------------------------------------------------ pieces

def test_stage_decay_separates_viscous_and_coulomb():
    # closed forms of §6 over full cycles: viscous A_k = A0 ρ^(2k), ρ = exp(−πζ/√(1−ζ²));
    # Coulomb A_k = A0 − k·4H/K (the regression is designcalc.signals.envelope.decrement_regression)
    zeta = 0.03
    A = 0.1 * np.exp(-2 * math.pi * zeta / math.sqrt(1 - zeta ** 2) * np.arange(8))
    f = stage_decay(A)
    assert f.damping_ratio == pytest.approx(zeta, rel=1e-9) and abs(f.intercept) < 1e-12 and f.law == "exponential"
    A = 0.1 - 0.004 * np.arange(8)
    f = stage_decay(A)
    assert f.friction_over_stiffness == pytest.approx(0.001, rel=1e-9) and abs(f.slope) < 1e-9 and f.law == "linear"
    assert stage_decay([0.1, 0.09]).law == "undetermined"
    # mixed: the full-cycle map A_(k+1) = ρ² A_k − (1+ρ)² H/K recovers both
    rho, hk = math.exp(-math.pi * 0.02 / math.sqrt(1 - 0.02 ** 2)), 2e-4
    A = [0.1]
    for _ in range(7):
        A.append(rho ** 2 * A[-1] - (1 + rho) ** 2 * hk)
    f = stage_decay(A)
    assert f.damping_ratio == pytest.approx(0.02, rel=1e-9) and f.friction_over_stiffness == pytest.approx(hk, rel=1e-9)


def test_simplify_polyline_within_tolerance():
    t = np.linspace(0, 1, 1001)
    y = np.interp(t, [0, 0.2, 0.21, 1], [5, 5, 1, 1]) + 1e-4 * np.sin(300 * t)
    keep = simplify_polyline(t, y, 1e-3)
    assert len(keep) < 20
    assert np.max(np.abs(np.interp(t, t[keep], y[keep]) - y)) <= 1e-3 + 1e-12


# ------------------------------------------------------------------ hidden effects (fast cases)

def test_hidden_stage_damping_found(tmp_path):
    result, truth, _, _ = diagnose(tmp_path, "stage_damping", 0.01, seed=11, duration=0.8, n_starts=1)
    check_recovered(result, "stage_damping", truth)
    ranking = result.ranking()
    # the registry's first stage (spline_compliance absent): the record is explained there, so the
    # second stage (hysteresis_asymmetry) and the discovered terms are never fitted
    assert {r["cause"] for r in ranking} == {m for m in synth.MECHANISMS if not second_stage(m)}


def test_null_case_returns_none(tmp_path):
    result, _, _, _ = diagnose(tmp_path, "none", 0.01, seed=12, duration=0.8, n_starts=1)
    assert result.cause == "none"
    assert result.gain == 0.0 and result.parameters() == {}
    assert "cause = none" in result.discrepancies[0]
    # the model is the truth: its error is the noise, which the noise-corrected error removes up
    # to the uncertainty of the noise level (σ from a tenth of the record, about ±10 %: a 10 %
    # low σ leaves sqrt(1 − 1/1.1²) = 0.42 of the error) and of Σr² = nσ² ± √(2n)σ²
    base = result.to_json()["baseline"]
    assert base["error_excess"] < 0.7 * base["error"]


@pytest.mark.slow
@pytest.mark.parametrize("mechanism", ["viscous_damping", "coulomb_friction", "hysteresis_level", "stiffness_error"])
@pytest.mark.parametrize("seed", [21, 22])
def test_hidden_mechanism_found(tmp_path, mechanism, seed):
    result, truth, _, _ = diagnose(tmp_path, mechanism, 0.01, seed=seed)
    check_recovered(result, mechanism, truth)


@pytest.mark.slow
@pytest.mark.parametrize("noise", synth.NOISE_LEVELS)
@pytest.mark.parametrize("seed", [31, 32, 33])
def test_no_false_discoveries(tmp_path, noise, seed):
    result, _, _, _ = diagnose(tmp_path, "none", noise, seed=seed)
    assert result.cause == "none", result.discrepancies[0]


# ------------------------------------------------------------------ the Krak 2016 Table 4 story

@pytest.mark.slow
def test_krak_table4_story(tmp_path):
    """Issue-2 example rig (J = 2.9 kg·m², C = 5.5 N·m·s/rad), truth with stage damping β = 0.04
    (c_s = β/ω_III): the baseline decays too slowly and reaches NI too late (Krak 2016, Table 4:
    SS→NI 15.16 predicted vs 11.53 measured); the diagnosis names stage_damping and the refined
    model (Saleh 2015, Eqs. 11-12) closes the gap."""
    import dataclasses

    p = synth.rig_parameters(None)
    nominal = synth.nominal_model(p)
    _, w = synth.reference(nominal)
    truth = dataclasses.replace(nominal, damper=dataclasses.replace(nominal.damper, stage_damping=0.04 / w))
    frame = synth.measure(truth, np.random.default_rng(4), 0.01, duration=2.0)
    csv = tmp_path / "krak.csv"
    frame.to_csv(csv, index=False)
    case = parse_case(synth.case_text(p))
    r = run_diagnosis(case.model, [read_measured(csv)])
    assert r.cause == "stage_damping"
    assert r.parameters()["stage_damping"]["value"] == pytest.approx(0.04 / w, rel=0.03)
    meas, base, ext = r.measured[0].metrics, r.baseline.signatures[0].metrics, r.extended.signatures[0].metrics
    # the baseline decays too slowly: it leaves the impact regimes later than the measurement
    assert base.t_ss_ni > meas.t_ss_ni
    assert abs(ext.t_ss_ni - meas.t_ss_ni) < 0.25 * abs(base.t_ss_ni - meas.t_ss_ni)
    assert any("faster than predicted" in s for s in r.discrepancies)
    assert r.gain >= 0.5


# ------------------------------------------------------------------ command line

def test_cli_contract(tmp_path):
    text, frame, truth = synth.scenario(41, "coulomb_friction", 0.01, 0.8)
    doc, out = synth.cli_diagnose(tmp_path, text, frame)
    for key in ("cause", "parameters", "ranking", "baseline", "extended", "gain", "discrepancies", "noise"):
        assert key in doc
    assert doc["cause"] == "coulomb_friction"
    assert set(doc["parameters"]["coulomb_torque"]) >= {"value", "stderr", "unit"}
    for row in doc["ranking"]:
        assert set(row) >= {"cause", "parameters", "score", "error"}
    for view in ("baseline", "extended"):
        assert set(doc[view]) >= {"error", "metrics"}
    assert doc["gain"] == pytest.approx(1 - doc["extended"]["error"] / doc["baseline"]["error"])
    assert doc["gain_excess"] == pytest.approx(1 - doc["extended"]["error_excess"] / doc["baseline"]["error_excess"])
    assert doc["gain_excess"] >= doc["gain"]
    assert doc["absent"] == {"spline_compliance": doc["absent"]["spline_compliance"]}
    html = (out / "diagnosis.html").read_text()
    assert "data:image/svg+xml;base64," in html and "src=\"http" not in html and "Coulomb friction" in html
    from test_report_labels import internal_keys, visible_text

    assert internal_keys(visible_text(html)) == []  # the diagnosis page names things by label too
    # the extended case runs with simulate and carries the fitted value
    ext = out / "extended_case.toml"
    ext_case = parse_case(ext.read_text())
    assert ext_case.model.coulomb_torque == pytest.approx(doc["parameters"]["coulomb_torque"]["value"])
    assert main(["simulate", str(ext), "--out", str(tmp_path / "sim")]) == 0


def test_cli_bad_input_exit_2(tmp_path, capsys):
    text, frame, _ = synth.scenario(42, "none", 0.01, 0.3)
    case = tmp_path / "case.toml"
    case.write_text(text)
    bad = frame.copy()
    bad.loc[10:40, "omega"] = np.nan
    csv = tmp_path / "bad.csv"
    bad.to_csv(csv, index=False)
    assert main(["diagnose", str(case), "--measured", str(csv), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "omega[" in err and "bad.csv" in err and len(err.strip().splitlines()) == 1
    short = frame.iloc[:80]
    short.to_csv(csv, index=False)
    assert main(["diagnose", str(case), "--measured", str(csv), "--out", str(tmp_path / "o")]) == 2
    assert "natural period" in capsys.readouterr().err
    assert main(["diagnose", str(case), "--measured", str(tmp_path / "nope.csv"), "--out", str(tmp_path / "o")]) == 2


def test_several_runs_hold_out_the_last(tmp_path):
    """Two load levels of one rig (Saleh 2015, Table 1 style); the last run is held out."""
    p1 = synth.rig_parameters(np.random.default_rng(51))
    p2 = dict(p1, T_o=p1["T_o"] + 150.0)
    files = []
    for n, p in enumerate((p1, p2)):
        truth, params = synth.hide(synth.nominal_model(p), "viscous_damping", np.random.default_rng(52))
        csv = tmp_path / f"run{n}.csv"
        synth.measure(truth, np.random.default_rng(53 + n), 0.01, duration=0.8).to_csv(csv, index=False)
        files.append(read_measured(csv))
    model = parse_case(synth.case_text(p1)).model
    r = run_diagnosis(model, files, causes=("viscous_damping", "coulomb_friction"), n_starts=1)
    assert r.problem.protocol == "runs"
    assert [w.run for w in r.problem.train] == [0] and [w.run for w in r.problem.holdout] == [1]
    check_recovered(r, "viscous_damping", params)
    assert len(r.to_json()["baseline"]["metrics"]) == 2


def test_fit_signal_theta_when_no_velocity(tmp_path):
    from designcalc.diagnosis.fit import make_problem
    from designcalc.diagnosis.simulate import prepare_run

    text, frame, _ = synth.scenario(61, "none", 0.01, 0.5)
    csv = tmp_path / "theta.csv"
    frame[["t", "theta", "torque"]].to_csv(csv, index=False)
    m = read_measured(csv)
    assert m.measured == ("theta",) and "omega" in m.derived
    problem = make_problem([prepare_run(parse_case(text).model, m)])
    assert problem.signal == "theta" and problem.protocol == "window"


@pytest.mark.parametrize("cause", [m for m in synth.MECHANISMS if m != "none"])
def test_extended_case_expresses_each_mechanism(cause):
    """The case patch of every candidate, written to TOML and read back, builds the same model as
    the candidate's ``build`` (so ``designcalc simulate`` runs exactly the extended model)."""

    from designcalc.diagnosis import mechanisms as mech
    from designcalc.app.diagnose import extended_case_text

    p = synth.rig_parameters(np.random.default_rng(71))
    text = synth.case_text(p).replace("elastic_scale", "hysteresis_scale = 1.5\nelastic_scale")
    case = parse_case(text)
    model = case.model
    k, w = synth.reference(model)
    ctx = mech.Context(k, w, 1000.0, ("III+", "I+", "I-"), hysteresis_scale=1.5)
    cand = next(c for c in mech.candidates(model, ctx, (cause,)))
    value = np.array([p.lower + 0.37 * (p.upper - p.lower) for p in cand.parameters])
    out = extended_case_text(parse_case(text), cand.case_patch(value), cause,
                             {p.name: {"value": float(v), "stderr": 0.0, "unit": p.unit}
                              for p, v in zip(cand.parameters, value)}, ["m.csv"])
    back = parse_case(out).model
    want = cand.build(model, value)
    assert back.inertia == want.inertia and back.damping == pytest.approx(want.damping, rel=1e-12)
    assert back.coulomb_torque == pytest.approx(want.coulomb_torque, rel=1e-12)
    assert back.damper.stage_damping == pytest.approx(want.damper.stage_damping, rel=1e-12)
    assert np.allclose(back.damper.elastic_torques, want.damper.elastic_torques, rtol=1e-12)
    assert np.allclose(back.damper.hysteresis_torques, want.damper.hysteresis_torques, rtol=1e-12)
    assert np.array_equal(back.excitation.torques, model.excitation.torques)  # the case's own excitation


def test_pretrigger_samples_and_measured_initial_state(tmp_path):
    """A record with 50 ms of pre-trigger rest (t < 0): the simulation starts at the sample t = 0
    from the model's own static equilibrium under the measured T(0), the measured angle anchored
    to it (here they agree: the truth starts there too), and the nominal model then reproduces the
    noiseless truth exactly (same solver, the measured torque as excitation)."""
    import pandas as pd

    from designcalc.diagnosis.simulate import prepare_run, simulate_run

    text, clean, _ = synth.scenario(81, "none", 0.0, 0.5)
    n_pre = 64
    pre = pd.DataFrame({"t": -synth.SAMPLE_PERIOD * np.arange(n_pre, 0, -1), "theta": clean.theta[0],
                        "omega": 0.0, "torque": clean.torque[0]})
    csv = tmp_path / "pre.csv"
    pd.concat([pre, clean]).to_csv(csv, index=False)
    run = prepare_run(parse_case(text).model, read_measured(csv))
    assert run.t_start == 0.0 and run.index[0] == n_pre
    assert run.at_rest and run.model.initial_angle is None and run.model.initial_velocity == 0.0
    assert run.model.initial_state()[0] == pytest.approx(clean.theta[0], rel=1e-12)
    assert abs(run.theta_shift(run.model)) < 1e-12
    sim = simulate_run(run, with_torque=False)
    # identical arithmetic up to the excitation's knot simplification (flat parts only): 1e-9 rad/s
    assert np.max(np.abs(sim.omega - clean.omega.to_numpy())) < 1e-9
