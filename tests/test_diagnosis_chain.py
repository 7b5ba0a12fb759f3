"""Model-discrepancy diagnosis of a multi-inertia chain case (the 3-inertia model with a compliant
spline, Saleh 2015, Fig. 5a): the hidden worn spline (``spline_compliance``), the null case, the
Saleh 2015 refined-model story on the chain, and the pieces (rig view, case patches, parallel
fits).

Parameter tolerance as in tests/test_diagnosis.py: |p̂ − p| ≤ 5 SE + 2 % of p. A chain rig starts
from its static state, which the candidate recomputes exactly, so the 2 % floor is generous here.
"""

import dataclasses
import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import diagnosis_synth as synth  # noqa: E402
from diagnosis_synth import check_recovered  # noqa: E402

from designcalc.files.cases import load_case, parse_case  # noqa: E402
from designcalc.cli import main  # noqa: E402
from designcalc.diagnosis import run_diagnosis  # noqa: E402
from designcalc.diagnosis import mechanisms as mech  # noqa: E402
from designcalc.app import case_from_document  # noqa: E402
from designcalc.app.diagnose import extended_case_text  # noqa: E402
from designcalc.diagnosis.chainrig import ChainRig, simulate  # noqa: E402
from designcalc.errors import InputError  # noqa: E402
from designcalc.files.measured import read_measured  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


# ------------------------------------------------------------------ pieces

def test_rig_view_of_the_saleh_case():
    rig = ChainRig.from_chain(load_case(ROOT / "cases" / "saleh2015-a1-3dof.toml").model)
    assert (rig.load, rig.measured, rig.clutch) == ("excitation", "arm", "clutch")
    assert rig.inertia == pytest.approx(2.67)
    assert rig.damping == pytest.approx(4.9)
    assert [c.name for c in rig.contacts] == ["spline"]
    # static state under T_o: the damper carries 1700 N·m on its loading branch T_K + H
    d = rig.damper
    assert float(d.elastic_torque(rig.initial_angle) + d.hysteresis(rig.initial_angle)) == pytest.approx(1700.0)
    # arm minus damper twist under T_f = 20 N·m: arm spring + spline contact + half the free play
    assert rig.angle_offset == pytest.approx(20 / 6e4 + 20 / 5e5 + math.radians(0.2), rel=1e-9)
    assert set(mech.absent(rig)) == {"quadratic_drag", "stribeck_friction"}  # no velocity-dependent law
    assert "spline_compliance" in mech.absent(parse_case(synth.case_text(synth.rig_parameters())).model)


def test_rig_view_refuses_what_it_cannot_diagnose():
    with pytest.raises(InputError) as e:
        ChainRig.from_chain(load_case(ROOT / "cases" / "li2015-truck-4dof.toml").model)
    assert e.value.field in ("loads", "couplings", "inertias")
    with pytest.raises(InputError) as e:
        ChainRig.from_chain(load_case(ROOT / "cases" / "saleh2015-a1-3dof.toml").model, "ground")
    assert e.value.field == "--inertia" and "arm" in str(e.value)


def test_chain_coulomb_torque_key_adds_to_the_hysteresis():
    text = (ROOT / "cases" / "saleh2015-a1-3dof.toml").read_text()
    plain = parse_case(text).model
    doc = tomllib.loads(text)
    next(c for c in doc["couplings"] if c["name"] == "clutch")["coulomb_torque"] = "7 N*m"
    from designcalc.files.toml import dumps

    fric = parse_case(dumps(doc)).model
    h0 = ChainRig.from_chain(plain).damper.hysteresis(np.radians([-13, -5, 0, 5, 13]))
    h1 = ChainRig.from_chain(fric).damper.hysteresis(np.radians([-13, -5, 0, 5, 13]))
    assert np.allclose(h1 - h0, 7.0)
    bad = dict(next(c for c in doc["couplings"] if c["name"] == "clutch"), coulomb_torque=-1.0)
    doc["couplings"] = [bad if c["name"] == "clutch" else c for c in doc["couplings"]]
    with pytest.raises(InputError) as e:
        parse_case(dumps(doc))
    assert "coulomb_torque" in e.value.field


@pytest.mark.parametrize("cause", [m for m in synth.CHAIN_MECHANISMS if m != "none"])
def test_chain_extended_case_expresses_each_mechanism(cause):
    """The chain case patch of every candidate, written to TOML and read back, builds the same
    chain as the candidate's ``build``."""
    text = synth.chain_case_text(np.random.default_rng(3))
    doc = tomllib.loads(text)
    clutch = next(c for c in doc["couplings"] if c["name"] == "clutch")
    clutch.update(beta=0.01, beta_stage="III")  # replaced by a fitted c_s
    from designcalc.files.toml import dumps

    text = dumps(doc)
    rig = synth.chain_rig(text)
    k = float(rig.damper.stiffness(rig.initial_angle))
    ctx = mech.Context(k, math.sqrt(k / rig.inertia), 1600.0, ("III+", "III-"))
    cand = next(c for c in mech.candidates(rig, ctx, (cause,)))
    value = np.array([p.lower + 0.37 * (p.upper - p.lower) for p in cand.parameters])
    params = {p.name: {"value": float(v), "stderr": 0.0, "unit": p.unit} for p, v in zip(cand.parameters, value)}
    out = extended_case_text(case_from_document(doc), mech.case_patch(cand, rig, value), cause, params, ["m.csv"])
    back = ChainRig.from_chain(parse_case(out).model)
    want = cand.build(rig, value)
    assert [type(c) for c in back.chain.couplings] == [type(c) for c in want.chain.couplings]
    for a, b in zip(back.chain.couplings, want.chain.couplings):
        for f in dataclasses.fields(a):
            x, y = getattr(a, f.name), getattr(b, f.name)
            if f.name == "damper":
                assert x.stage_damping == pytest.approx(y.stage_damping, rel=1e-12)
                assert np.allclose(x.elastic_torques, y.elastic_torques, rtol=1e-12)
                assert np.allclose(x.hysteresis_torques, y.hysteresis_torques, rtol=1e-12)
            elif isinstance(x, float):
                assert x == pytest.approx(y, rel=1e-12), (a.name, f.name)
    assert np.array_equal(back.excitation.torques, rig.excitation.torques)


def test_chain_viscous_candidate_adds_a_coupling_when_the_case_has_none():
    doc = tomllib.loads((ROOT / "cases" / "saleh2015-a1-3dof.toml").read_text())
    doc["couplings"] = [c for c in doc["couplings"] if c["name"] != "bearing"]
    from designcalc.files.toml import dumps

    rig = synth.chain_rig(dumps(doc))
    assert rig.damping == 0.0
    ctx = mech.Context(1e4, math.sqrt(1e4 / rig.inertia), 1680.0, ("III+",))
    cand = mech.candidates(rig, ctx, ("viscous_damping",))[0]
    out = extended_case_text(case_from_document(doc), cand.case_patch(np.array([3.0])), "viscous_damping",
                             {"damping": {"value": 3.0, "stderr": 0.0, "unit": "N·m·s/rad"}}, ["m.csv"])
    back = ChainRig.from_chain(parse_case(out).model)
    assert back.damping == pytest.approx(3.0) == cand.build(rig, np.array([3.0])).damping


def test_parallel_fits_equal_serial_fits(tmp_path):
    text, frame, _ = synth.scenario(81, "viscous_damping", 0.01, 0.6)
    csv = tmp_path / "m.csv"
    frame.to_csv(csv, index=False)
    model = parse_case(text).model
    runs = [read_measured(csv)]
    kw = dict(causes=("viscous_damping", "coulomb_friction", "hysteresis_level"), n_starts=1)
    calls = {1: [], 2: []}
    a = run_diagnosis(model, runs, workers=1, progress=lambda *c: calls[1].append(c), **kw).to_json()
    b = run_diagnosis(model, runs, workers=2, progress=lambda *c: calls[2].append(c), **kw).to_json()
    assert a == b
    for got in calls.values():  # a bar: fits done never decrease and end at the planned total
        done = [c[0] for c in got]
        assert done == sorted(done) and got[-1][0] == got[-1][1] >= 3
        assert {"viscous_damping", "coulomb_friction", "hysteresis_level"} <= {c[2] for c in got}


# ------------------------------------------------------------------ hidden effects on the chain

def _diagnose_chain(tmp_path, mechanism, noise, seed):
    text, frame, truth = synth.chain_scenario(seed, mechanism, noise)
    csv = tmp_path / f"{mechanism}-{seed}.csv"
    frame.to_csv(csv, index=False)
    return run_diagnosis(synth.chain_rig(text), [read_measured(csv)], n_starts=1), truth, text, csv


@pytest.mark.slow
def test_hidden_worn_spline_found_via_cli(tmp_path):
    """A worn spline (softer contact, three times the free play) hidden in the 3-inertia rig:
    ``designcalc diagnose`` on the nominal chain case names ``spline_compliance``, recovers the
    contact stiffness and the free play, and writes an extended case that ``simulate`` runs."""
    text, frame, truth = synth.chain_scenario(7, "spline_compliance", 0.01)
    doc, out = synth.cli_diagnose(tmp_path, text, frame)
    # every mechanism but the velocity-dependent ones (the chain solver has no such law) applies
    assert doc["cause"] == "spline_compliance" and set(doc["absent"]) == {"quadratic_drag", "stribeck_friction"}
    assert doc["gain"] >= 0.5
    for name, value in truth.items():
        p = doc["parameters"][name]
        assert abs(p["value"] - value) <= 5 * p["stderr"] + 0.02 * value, (name, p, value)
    ext = out / "extended_case.toml"
    rig = ChainRig.from_chain(parse_case(ext.read_text()).model)
    assert rig.coupling("spline").stiffness == pytest.approx(doc["parameters"]["spline_stiffness"]["value"])
    assert rig.coupling("spline").backlash == pytest.approx(doc["parameters"]["spline_backlash"]["value"])
    assert main(["simulate", str(ext), "--out", str(tmp_path / "sim")]) == 0


@pytest.mark.slow
def test_chain_null_case_returns_none(tmp_path):
    r, _, _, _ = _diagnose_chain(tmp_path, "none", 0.01, 11)
    assert r.cause == "none", r.discrepancies
    assert r.gain == 0.0


@pytest.mark.slow
def test_saleh_refined_story_on_the_chain(tmp_path):
    """Saleh 2015 ("Development of a refined nonlinear model"): measurements made by the refined
    3DOF model (β = 0.02, cases/saleh2015-a1-3dof-refined.toml) diagnosed with the quasi-static
    3DOF case: the cause is ``stage_damping`` with c_s = β/ω₁ of the refined case."""
    truth = ChainRig.from_chain(load_case(ROOT / "cases" / "saleh2015-a1-3dof-refined.toml").model)
    frame = synth.measure_chain(truth, np.random.default_rng(5), 0.005)
    csv = tmp_path / "refined.csv"
    frame.to_csv(csv, index=False)
    nominal = ChainRig.from_chain(load_case(ROOT / "cases" / "saleh2015-a1-3dof.toml").model)
    r = run_diagnosis(nominal, [read_measured(csv)], n_starts=1)
    check_recovered(r, "stage_damping", {"stage_damping": truth.damper.stage_damping})
    assert any("faster than predicted" in s for s in r.discrepancies)


def test_chain_simulation_matches_the_reference_solver():
    """The diagnosis' chain simulation (exact fast path at measured sample times) equals the
    event-located DOP853 reference on the Saleh case."""
    from designcalc.chain.solver import simulate_chain

    model = load_case(ROOT / "cases" / "saleh2015-a1-3dof.toml").model
    rig = ChainRig.from_chain(model)
    t = np.arange(0, 513) * synth.SAMPLE_PERIOD
    theta, omega, _, torque = simulate(rig, t, float(t[-1]))
    ref = simulate_chain(model, float(t[-1]), synth.SAMPLE_PERIOD, method="DOP853", track_energy=False)
    i = model.names.index("arm")
    assert np.max(np.abs(theta - ref.theta[i])) < 1e-8
    assert np.max(np.abs(omega - ref.omega[i])) < 1e-5 * np.max(np.abs(ref.omega[i]))


def test_cli_refuses_chains_it_cannot_diagnose(tmp_path, capsys):
    """A run-up chain (driven flywheel, drag loads) and --inertia on an sdof-step case exit 2 with
    the field named, before anything is written."""
    text, frame, _ = synth.scenario(42, "none", 0.01, 0.3)
    csv = tmp_path / "m.csv"
    frame.to_csv(csv, index=False)
    out = tmp_path / "o"
    li = ROOT / "cases" / "li2015-truck-4dof.toml"
    assert main(["diagnose", str(li), "--measured", str(csv), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "loads" in err and len(err.strip().splitlines()) == 1
    case = tmp_path / "case.toml"
    case.write_text(text)
    assert main(["diagnose", str(case), "--measured", str(csv), "--out", str(out), "--inertia", "arm"]) == 2
    assert "--inertia" in capsys.readouterr().err
    saleh = ROOT / "cases" / "saleh2015-a1-3dof.toml"
    assert main(["diagnose", str(saleh), "--measured", str(csv), "--out", str(out), "--inertia", "ground"]) == 2
    assert "free inertia" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_chain_load_levels_hold_out_the_last_run(tmp_path):
    """Two load levels of the 3-inertia rig (Saleh 2015, Table 1 style: release from 1400 and
    1700 N·m) with the same worn spline: the first run is fitted, the second held out, and the
    spline parameters are shared."""
    import tomllib

    from designcalc.files.toml import dumps

    base = tomllib.loads((ROOT / "cases" / "saleh2015-a1-3dof.toml").read_text())
    runs = []
    truth = None
    for n, T_o in enumerate((1400.0, 1700.0)):
        doc = dict(base, loads=[dict(base["loads"][0], initial_torque=T_o)])
        rig = synth.chain_rig(dumps(doc))
        truth, params = synth.hide_chain(rig, "spline_compliance", np.random.default_rng(91))
        csv = tmp_path / f"run{n}.csv"
        synth.measure_chain(truth, np.random.default_rng(92 + n), 0.01).to_csv(csv, index=False)
        runs.append(read_measured(csv))
    nominal = ChainRig.from_chain(load_case(ROOT / "cases" / "saleh2015-a1-3dof.toml").model)
    r = run_diagnosis(nominal, runs, causes=("spline_compliance", "stiffness_error", "hysteresis_level"),
                      n_starts=1)
    assert r.problem.protocol == "runs"
    assert [w.run for w in r.problem.train] == [0] and [w.run for w in r.problem.holdout] == [1]
    check_recovered(r, "spline_compliance", params)
    assert len(r.to_json()["baseline"]["metrics"]) == 2
