"""``designcalc diagnose --measured-metrics``: the diagnosis from published metrics (value ± σ per
metric, some held out), on metrics of an independent truth simulator (tests/rig_truth.py), and its
bad inputs."""

import json
import math

import numpy as np
import pytest

import rig_truth as rt
from designcalc.app import load_case, parse_case
from designcalc.cli import main
from designcalc.diagnosis.published import differenced_acceleration, simulation_of
from designcalc.sdof.metrics import contact_angles, step_metrics

from conftest import CASES

MEASURED = CASES / "krak2016-table4-measured.toml"


def test_differenced_acceleration_is_exact_on_a_parabola():
    tau = 1e-3
    t = np.arange(50) * tau
    theta = 3.0 + 2.0 * t - 0.5 * 40.0 * t ** 2  # θ̈ = −40 everywhere
    for scheme in ("forward-difference", "central-difference"):
        a = differenced_acceleration(theta, tau, scheme)
        assert a.shape == theta.shape and np.allclose(a, -40.0, rtol=1e-7)


def test_every_model_keeps_the_initial_angle():
    case = load_case(CASES / "krak2016-single.toml")
    sim = simulation_of(case.model, 0.3, 0.000781, "exact")
    import dataclasses

    stiffer = dataclasses.replace(case.model, damper=case.model.damper.scaled(hysteresis_scale=2.0))
    held = sim.hold_initial_angle(stiffer)
    d = held.damper
    assert held.initial_state()[0] == sim.theta_initial
    # the new initial torque is the loading branch of the changed damper at θ_o
    assert held.excitation.initial_torque == pytest.approx(
        float(d.elastic_torque(sim.theta_initial) + d.hysteresis(sim.theta_initial)), rel=1e-12)
    assert sim.metrics(held)["theta_bar_initial"] == pytest.approx(23.0, rel=1e-9)


def _truth_metrics_file(tmp_path, truth: rt.Truth, seed: int) -> tuple:
    """Metrics of rig B (not the rig the diagnosis was developed on) simulated by the independent
    truth, θ̈ by forward differences as Krak's rig computes it, each metric perturbed within a
    published-looking σ (2 % for P-P, 0.15 for times); P-P 1–3 and t̄(DS→SS) fitted, P-P 4 and
    t̄(SS→NI) held out."""
    rig = rt.rig("B")
    case_file = tmp_path / "nominal.toml"
    case_file.write_text(rt.case_text(rig))
    case = load_case(case_file)
    t = np.arange(0.0, 2.0, rt.SAMPLE_PERIOD)
    sim = rt.simulate(rig, truth, t)
    base = simulation_of(case.model, float(t[-1]), rt.SAMPLE_PERIOD, "forward-difference")
    alpha = differenced_acceleration(sim.theta, rt.SAMPLE_PERIOD, "forward-difference")
    m = step_metrics(sim.t, sim.theta, alpha, np.zeros_like(sim.theta), base.norm,
                     contact_angles(case.model.damper, float(sim.theta[-1]))).to_dict()
    rng = np.random.default_rng(seed)
    lines = ['[measurement]\nacceleration = "forward-difference"\n']
    for k in range(1, 5):  # the rigs of the truth simulator decay within 4-5 periods in 2 s
        v = m["p2p_alpha_norm"][k - 1]
        s = 0.02 * v
        lines.append(f'[[target]]\nmetric = "p2p_alpha_norm"\nindex = {k}\nvalue = {v + s * rng.normal(0, 0.5)!r}\n'
                     f'sigma = {s!r}\nheld_out = {"true" if k >= 4 else "false"}\n')
    for name, held in (("t_ds_ss", False), ("t_ss_ni", True)):
        assert m[name] is not None
        lines.append(f'[[target]]\nmetric = "{name}"\nvalue = {m[name] + 0.15 * rng.normal(0, 0.5)!r}\n'
                     f'sigma = 0.15\nheld_out = {"true" if held else "false"}\n')
    metrics_file = tmp_path / "metrics.toml"
    metrics_file.write_text("\n".join(lines))
    return case_file, metrics_file


@pytest.mark.slow
def test_stage_damping_named_from_metrics_of_an_independent_rig(tmp_path):
    rig = rt.rig("B")
    k_o, w_o = rt.reference(rig)
    truth = rt.Truth(stage_damping=2 * 0.02 / w_o)  # ζ = 0.02 more in the reference stage
    case_file, metrics_file = _truth_metrics_file(tmp_path, truth, seed=5)
    out = tmp_path / "out"
    assert main(["diagnose", str(case_file), "--measured-metrics", str(metrics_file), "--out", str(out)]) == 0
    doc = json.loads((out / "diagnosis.json").read_text())
    assert doc["causes"] and doc["causes"][0] in ("stage_damping", "viscous_damping"), doc["ranking"][:3]
    assert doc["gain"] > 0.5
    assert (out / "extended_case.toml").exists() and (out / "diagnosis.html").exists()
    ext = parse_case((out / "extended_case.toml").read_text())
    assert ext.model.initial_state()[0] == pytest.approx(load_case(case_file).model.initial_state()[0], rel=1e-9)


@pytest.mark.slow
def test_nominal_rig_names_no_cause(tmp_path):
    case_file, metrics_file = _truth_metrics_file(tmp_path, rt.Truth(), seed=8)
    out = tmp_path / "out"
    assert main(["diagnose", str(case_file), "--measured-metrics", str(metrics_file), "--out", str(out)]) == 0
    doc = json.loads((out / "diagnosis.json").read_text())
    assert doc["causes"] == [] and doc["cause"] == "none"
    assert not (out / "extended_case.toml").exists()
    assert all(abs(r["baseline_residual"]) < 3 for r in doc["targets"])


@pytest.mark.parametrize("text, field", [
    ('[[target]]\nmetric = "t_ss_ni"\nvalue = 11.5\nsigma = 0.5\n[[target]]\nmetric = "t_ds_ss"\nvalue = 3\n'
     'sigma = 0.5\n', "target"),
    ('[[target]]\nmetric = "t_ss_ni"\nvalue = 11.5\nsigma = 0.5\nheld_out = true\n', "target"),
    ('[[target]]\nmetric = "t_ss_ni"\nmax = 11.5\nheld_out = true\n[[target]]\nmetric = "t_ds_ss"\nvalue = 3\n'
     'sigma = 0.5\n', "target[0]"),
    ('[[target]]\nmetric = "t_ss_ni"\nvalue = 11.5\nheld_out = true\n[[target]]\nmetric = "t_ds_ss"\nvalue = 3\n'
     'sigma = 0.5\n', "target[0].sigma"),
    ('[[free]]\npath = "inertia.J"\nlower = 1\nupper = 2\n[[target]]\nmetric = "t_ss_ni"\nvalue = 1\nsigma = 1\n',
     "free"),
    ('[measurement]\nacceleration = "backward"\n[[target]]\nmetric = "t_ss_ni"\nvalue = 1\nsigma = 1\n', 
     "measurement.acceleration"),
    ('[[target]]\nmetric = "p2p_alpha_norm"\nindex = 40\nvalue = 1\nsigma = 1\nheld_out = true\n'
     '[[target]]\nmetric = "t_ds_ss"\nvalue = 3\nsigma = 0.5\n', "target[0].index"),
])
def test_bad_metrics_files_exit_2(tmp_path, capsys, text, field):
    f = tmp_path / "m.toml"
    f.write_text(text)
    out = tmp_path / "o"
    assert main(["diagnose", str(CASES / "krak2016-single.toml"), "--measured-metrics", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"field '{field}'" in err[0], err
    assert not out.exists()


def test_records_and_metrics_are_exclusive(tmp_path, capsys):
    assert main(["diagnose", str(CASES / "krak2016-single.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "--measured" in capsys.readouterr().err
    csv = tmp_path / "r.csv"
    csv.write_text("t,omega\n0,0\n")
    assert main(["diagnose", str(CASES / "krak2016-single.toml"), "--measured", str(csv), "--measured-metrics",
                 str(MEASURED), "--out", str(tmp_path / "o")]) == 2


def test_chain_case_refused(tmp_path, capsys):
    assert main(["diagnose", str(CASES / "saleh2015-a1-3dof.toml"), "--measured-metrics", str(MEASURED),
                 "--out", str(tmp_path / "o")]) == 2
    assert "sdof-step" in capsys.readouterr().err


def test_measured_row_of_table4_is_the_paper_s():
    import tomllib

    doc = tomllib.loads(MEASURED.read_text())
    values = [(t["value"], t["sigma"]) for t in doc["target"]]
    assert values == [(802, 35), (660, 19), (541, 18), (413, 9), (342, 14), (243, 15), (2.94, 0.59), (11.53, 0.50)]
    assert [t.get("held_out", False) for t in doc["target"]] == [False] * 4 + [True, True, False, True]
    assert math.isclose(doc["target"][7]["value"], 11.53)
