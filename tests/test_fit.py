"""``designcalc fit``: recovery of known parameters, design limits met and impossible ones
reported, the fitted case round trip, executors, and bad target files (exit 2, field named)."""

import json

import numpy as np
import pytest

from designcalc.app import case_from_document, load_case, run
from designcalc.cli import main
from designcalc.files.paths import resolve, set_value
from designcalc.optimize import covariance

from conftest import CASES

CASE = CASES / "krak2016-single.toml"
TRUE = {"damper.hysteresis_scale": 1.3, "inertia.J": 3.2}


def _variant_metrics():
    base = load_case(CASE)
    doc = base.document
    for path, value in TRUE.items():
        doc = set_value(doc, resolve(base, path), value)
    return run(case_from_document(doc)).metrics


def _targets_text(m, generations=15):
    lines = ['[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2.5\n',
             '[[free]]\npath = "inertia.J"\nlower = "2 kg*m^2"\nupper = 4.0\nscale = "log"\n']
    for k in range(1, 7):
        lines.append(f'[[target]]\nmetric = "p2p_alpha_norm"\nindex = {k}\nvalue = {m["p2p_alpha_norm"][k - 1]!r}\n')
    lines.append(f'[[target]]\nmetric = "natural_period"\nvalue = "{m["natural_period"] * 1e3!r} ms"\n')
    lines.append(f'[[target]]\nmetric = "t_ss_ni"\nvalue = {m["t_ss_ni"]!r}\nsigma = 0.2\n')
    lines.append(f"[fit]\ngenerations = {generations}\n")
    return "\n".join(lines)


@pytest.fixture(scope="module")
def variant_fit(tmp_path_factory):
    d = tmp_path_factory.mktemp("fit")
    targets = d / "targets.toml"
    targets.write_text(_targets_text(_variant_metrics()))
    before = CASE.read_bytes(), targets.read_bytes()
    assert main(["fit", str(CASE), "--targets", str(targets), "--out", str(d / "out"), "--seed", "3"]) == 0
    assert (CASE.read_bytes(), targets.read_bytes()) == before  # inputs never modified
    return d, json.loads((d / "out" / "fit.json").read_text())


def test_fit_recovers_known_parameters(variant_fit):
    _, doc = variant_fit
    assert doc["status"] == "met"
    for path, true in TRUE.items():
        p = doc["parameters"][path]
        assert p["identifiable"] and p["stderr"] > 0
        # the targets are exact (noise-free), so the fit must land well inside its standard error
        assert abs(p["value"] - true) < max(3 * p["stderr"], 1e-3 * true), (path, p)
        assert abs(p["value"] - true) / true < 0.01
    assert all(t["met"] for t in doc["targets"].values())
    assert doc["targets"]["natural_period"]["unit"] == "s"
    corr = np.array(doc["correlations"]["matrix"], dtype=float)
    assert corr.shape == (2, 2) and np.allclose(np.diag(corr), 1.0) and abs(corr[0, 1]) <= 1.0
    hist = doc["convergence"]["history"]
    assert hist == sorted(hist, reverse=True)  # the best objective never gets worse
    for key in ("parameters", "correlations", "targets", "status", "conflicts", "robustness", "convergence"):
        assert key in doc


def test_fitted_case_reproduces_achieved_metrics(variant_fit, tmp_path):
    d, doc = variant_fit
    fitted = d / "out" / "fitted_case.toml"
    assert main(["simulate", str(fitted), "--out", str(tmp_path)]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["case_id"] == "krak2016-single-fitted"
    for k in range(1, 7):
        assert m["p2p_alpha_norm"][k - 1] == pytest.approx(doc["targets"][f"p2p_alpha_norm[{k}]"]["achieved"], rel=1e-9)
    assert m["t_ss_ni"] == pytest.approx(doc["targets"]["t_ss_ni"]["achieved"], rel=1e-9)


def test_design_limit_met(tmp_path):
    targets = tmp_path / "limits.toml"
    targets.write_text('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 3.0\n'
                       '[[target]]\nmetric = "t_ss_ni"\nmax = 10.0\n'
                       '[[target]]\nmetric = "p2p_torque"\nindex = 1\nmax = "1.95 kN*m"\n[fit]\ngenerations = 12\n')
    assert main(["fit", str(CASE), "--targets", str(targets), "--out", str(tmp_path / "o")]) == 0
    doc = json.loads((tmp_path / "o" / "fit.json").read_text())
    assert doc["status"] == "met" and not doc["conflicts"]
    fitted = load_case(tmp_path / "o" / "fitted_case.toml")
    m = run(fitted).metrics
    assert m["t_ss_ni"] <= 10.0 and m["p2p_torque"][0] <= 1950.0
    assert load_case(CASE).validated.damper.hysteresis_scale == 1.0  # the base case is unchanged


def test_impossible_limit_reported_not_met(tmp_path, capsys):
    targets = tmp_path / "limits.toml"
    targets.write_text('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 3.0\n'
                       '[[target]]\nmetric = "t_ss_ni"\nmax = 1.0\n[fit]\ngenerations = 8\n')
    assert main(["fit", str(CASE), "--targets", str(targets), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "target[0].max" in err[0] and "cannot be met" in err[0]
    doc = json.loads((tmp_path / "o" / "fit.json").read_text())
    assert doc["status"] == "infeasible"
    t = doc["targets"]["t_ss_ni"]
    assert t["met"] is False and t["achieved"] > 1.0 and t["residual"] > 0
    (c,) = doc["conflicts"]
    assert c["targets"] == ["t_ss_ni"] and c["gap"] == pytest.approx(t["achieved"] - 1.0, rel=1e-6)


def test_conflicting_limits_named_as_a_pair(tmp_path):
    # more hysteresis ends the impacts earlier but raises the first swing's torque: the two limits
    # pull the only free parameter in opposite directions
    targets = tmp_path / "limits.toml"
    targets.write_text('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 3.0\n'
                       '[[target]]\nmetric = "t_ss_ni"\nmax = 9.0\n'
                       '[[target]]\nmetric = "t_ds_ss"\nmin = 4.5\n[fit]\ngenerations = 8\n')
    code = main(["fit", str(CASE), "--targets", str(targets), "--out", str(tmp_path / "o")])
    doc = json.loads((tmp_path / "o" / "fit.json").read_text())
    if doc["status"] == "met":  # the pair is compatible after all: the exit code must say success
        assert code == 0
        return
    assert code == 2 and doc["conflicts"]
    assert any(len(c["targets"]) == 2 for c in doc["conflicts"]) or any(
        "within the bounds" in c["message"] for c in doc["conflicts"])


@pytest.mark.parametrize("text, field", [
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n[[target]]\nmetric = "t_nope"\nvalue = 1\n',
     "target[0].metric"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n'
     '[[target]]\nmetric = "p2p_alpha_norm"\nindex = 99\nvalue = 1\n', "target[0].index"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n'
     '[[target]]\nmetric = "p2p_alpha_norm"\nvalue = 1\n', "target[0].index"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n'
     '[[target]]\nmetric = "t_ss_ni"\nindex = 1\nvalue = 1\n', "target[0].index"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n'
     '[[target]]\nmetric = "t_ss_ni"\nvalue = 1\nsigma = 0\n', "target[0].sigma"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n'
     '[[target]]\nmetric = "t_ss_ni"\nvalue = 1\nsigma = -2\n', "target[0].sigma"),
    ('[[free]]\npath = "damper.nope"\nlower = 0.5\nupper = 2\n[[target]]\nmetric = "t_ss_ni"\nvalue = 1\n',
     "free[0].path"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 2\nupper = 0.5\n[[target]]\nmetric = "t_ss_ni"\nvalue = 1\n',
     "free[0].upper"),
    ('[[free]]\npath = "inertia.J"\nlower = "2 N*m"\nupper = 4\n[[target]]\nmetric = "t_ss_ni"\nvalue = 1\n',
     "free[0].lower"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0\nupper = 2\nscale = "log"\n'
     '[[target]]\nmetric = "t_ss_ni"\nvalue = 1\n', "free[0].lower"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n'
     '[[target]]\nmetric = "t_ss_ni"\nvalue = 1\nmax = 3\n', "target[0]"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n'
     '[[target]]\nmetric = "t_ss_ni"\nvalu = 1\n', "target[0].valu"),
    ('[[target]]\nmetric = "t_ss_ni"\nvalue = 1\n', "free"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n', "target"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n'
     '[[target]]\nmetric = "t_ss_ni"\nmin = 0\n', "target[0].sigma"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n'
     '[[target]]\nmetric = "natural_period"\nvalue = "3 N*m"\n', "target[0].value"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n'
     '[[target]]\nmetric = "t_ss_ni"\nvalue = 1\nanalysis = "runup"\n', "target[0].analysis"),
    ('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2\n[fit]\ngenerations = 0\n'
     '[[target]]\nmetric = "t_ss_ni"\nvalue = 1\n', "fit.generations"),
    ("[[free]\n", "(file)"),
    ('[[free]]\npath = "damper.elastic[5].torque"\nlower = 400\nupper = 600\nalso = ["damper.elastic[6].angle"]\n'
     '[[target]]\nmetric = "t_ss_ni"\nvalue = 1\n', "free[0].also[0]"),
    ('[[free]]\npath = "damper.elastic[5].torque"\nlower = 400\nupper = 600\nalso = ["damper.elastic[5].torque"]\n'
     '[[target]]\nmetric = "t_ss_ni"\nvalue = 1\n', "free[0].also[0]"),
    ('[[free]]\npath = "damper.elastic[5].torque"\nlower = 400\nupper = 600\nalso = ["damper.elastic[6].torque"]\n'
     '[[free]]\npath = "damper.elastic[6].torque"\nlower = 1000\nupper = 2000\n'
     '[[target]]\nmetric = "t_ss_ni"\nvalue = 1\n', "free[1].path"),
])
def test_bad_target_files_exit_2_naming_the_field(tmp_path, capsys, text, field):
    targets = tmp_path / "t.toml"
    targets.write_text(text)
    out = tmp_path / "o"
    assert main(["fit", str(CASE), "--targets", str(targets), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"field '{field}'" in err[0] and "Traceback" not in err[0], err
    assert not out.exists()  # refused before the output directory is touched


def test_tied_values_move_by_the_same_change(tmp_path):
    targets = tmp_path / "tie.toml"
    targets.write_text('[[free]]\npath = "damper.elastic[5].torque"\nlower = 450\nupper = 650\n'
                       'also = ["damper.elastic[6].torque"]\n[[target]]\nmetric = "t_ss_ni"\nvalue = 14.0\nsigma = 0.1\n'
                       '[fit]\ngenerations = 3\n')
    assert main(["fit", str(CASE), "--targets", str(targets), "--out", str(tmp_path / "o")]) == 0
    doc = json.loads((tmp_path / "o" / "fit.json").read_text())
    fitted = load_case(tmp_path / "o" / "fitted_case.toml").model.damper
    base = load_case(CASE).model.damper
    change = doc["parameters"]["damper.elastic[5].torque"]["value"] - 500.0
    assert doc["parameters"]["damper.elastic[5].torque"]["also"] == ["damper.elastic[6].torque"]
    assert fitted.elastic_torques[5] - base.elastic_torques[5] == pytest.approx(change, abs=1e-9)
    assert fitted.elastic_torques[6] - base.elastic_torques[6] == pytest.approx(change, abs=1e-9)  # K_III kept


def test_covariance_of_a_linear_model():
    # r = (A x - y)/σ: cov = (AᵀA)⁻¹ exactly; a column of zeros is not identifiable
    a = np.array([[1.0, 0.0, 0.0], [1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [3.0, 1.0, 0.0]])
    cov = covariance(a)
    ref = np.linalg.inv(a[:, :2].T @ a[:, :2])
    assert np.allclose(cov.stderr[:2], np.sqrt(np.diag(ref)), rtol=1e-10)
    assert list(cov.identifiable) == [True, True, False] and np.isnan(cov.stderr[2])
    assert cov.correlation[0, 1] == pytest.approx(ref[0, 1] / np.sqrt(ref[0, 0] * ref[1, 1]), rel=1e-10)


@pytest.mark.slow
def test_processes_give_the_serial_result(tmp_path):
    targets = tmp_path / "targets.toml"
    targets.write_text(_targets_text(_variant_metrics(), generations=4))
    docs = []
    for jobs in ("1", "2"):
        assert main(["fit", str(CASE), "--targets", str(targets), "--out", str(tmp_path / jobs), "--jobs", jobs,
                     "--seed", "11"]) == 0
        docs.append(json.loads((tmp_path / jobs / "fit.json").read_text()))
    for path in TRUE:
        assert docs[0]["parameters"][path]["value"] == docs[1]["parameters"][path]["value"]
    assert docs[0]["convergence"]["history"] == docs[1]["convergence"]["history"]


PREDICTED = {"p2p": [880, 592, 445, 321, 256, 208], "t_ds_ss": 2.98, "t_ss_ni": 15.16}


@pytest.mark.parametrize("name", ["krak2016-table4", "krak2016-table4-alt"])
def test_table4_cases_reproduce_the_predicted_row_within_10_percent(name):
    m = run(load_case(CASES / f"{name}.toml")).metrics
    assert m["theta_bar_initial"] == pytest.approx(23.0, abs=0.01)
    assert m["natural_period"] == pytest.approx(0.100, rel=1e-3)
    assert [r["regime"] for r in m["regimes"]] == ["DS", "SS", "NI"]
    for got, want in zip(m["p2p_alpha_norm"][:6], PREDICTED["p2p"]):
        assert abs(got / want - 1) < 0.10, (got, want)
    for key in ("t_ds_ss", "t_ss_ni"):
        assert abs(m[key] / PREDICTED[key] - 1) < 0.10, (key, m[key])


@pytest.mark.slow
def test_fit_from_the_shipped_table4_targets(tmp_path):
    out = tmp_path / "fit"
    assert main(["fit", str(CASES / "krak2016-table4.toml"), "--targets", str(CASES / "krak2016-table4-predicted.toml"),
                 "--out", str(out), "--seed", "1"]) == 0
    doc = json.loads((out / "fit.json").read_text())
    assert doc["status"] in ("met", "not_met")
    start = sum(((t["start"] - t["value"]) / t["sigma"]) ** 2 for t in doc["targets"].values())
    assert doc["chi2"] <= start  # the case's own values are in the first generation
    for name, t in doc["targets"].items():
        assert abs(t["achieved"] / t["value"] - 1) < 0.10, (name, t)


def test_dask_gives_the_serial_result(tmp_path):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is in the dev extra")
    targets = tmp_path / "targets.toml"
    targets.write_text('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2.5\n'
                       '[[target]]\nmetric = "t_ss_ni"\nvalue = 13.0\nsigma = 0.1\n[fit]\ngenerations = 3\n')
    assert main(["fit", str(CASE), "--targets", str(targets), "--out", str(tmp_path / "serial"), "--seed", "4"]) == 0
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        assert main(["fit", str(CASE), "--targets", str(targets), "--out", str(tmp_path / "dask"), "--seed", "4",
                     "--dask-scheduler", cluster.scheduler_address]) == 0
    a, b = (json.loads((tmp_path / d / "fit.json").read_text()) for d in ("serial", "dask"))
    assert a["parameters"] == b["parameters"] and a["convergence"]["history"] == b["convergence"]["history"]
    assert b["executor"].startswith("dask.distributed at ")


def test_fit_to_a_modal_frequency_of_a_chain(tmp_path):
    # the spline stiffness that puts the third mode of the drive stage I (99 % of its strain energy
    # in the spline) at 800 Hz: a target of the modal analysis, addressed by the state's label
    chain = CASES / "saleh2015-a1-3dof.toml"
    targets = tmp_path / "modal.toml"
    targets.write_text('[[free]]\npath = "couplings.spline.stiffness"\nlower = 1e5\nupper = 3e6\nscale = "log"\n'
                       '[[target]]\nanalysis = "modal"\nmetric = "states.stage_I_drive.frequencies_hz"\nindex = 3\n'
                       'value = "0.8 kHz"\nsigma = 2\n[fit]\ngenerations = 10\n')
    assert main(["fit", str(chain), "--targets", str(targets), "--out", str(tmp_path / "o")]) == 0
    doc = json.loads((tmp_path / "o" / "fit.json").read_text())
    t = doc["targets"]["states.stage_I_drive.frequencies_hz[3]"]
    assert t["unit"] == "Hz" and t["met"] and abs(t["achieved"] - 800.0) < 0.5
    modal = run(load_case(tmp_path / "o" / "fitted_case.toml"), "modal").metrics
    assert modal["states"][0]["frequencies_hz"][2] == pytest.approx(t["achieved"], rel=1e-9)


def test_search_reports_progress_per_generation():
    from designcalc.optimize import global_search

    seen = []
    res = global_search(lambda u: float(np.sum((u - 0.3) ** 2)), 2, seed=1, population=6, generations=5,
                        progress=lambda k, best: seen.append((k, best)))
    assert [k for k, _ in seen] == list(range(1, len(seen) + 1)) and 1 <= len(seen) <= 5
    assert all(b1 >= b2 for (_, b1), (_, b2) in zip(seen, seen[1:]))
    assert np.allclose(res.x, 0.3, atol=1e-3)


def _hysteresis_variant_metrics():
    base = load_case(CASE)
    doc = set_value(base.document, resolve(base, "damper.hysteresis_scale"), 1.3)
    return run(case_from_document(doc)).metrics


def test_held_out_targets_are_checked_not_fitted(tmp_path, capsys):
    """Issue 26 item 7: held_out = true was ignored by fit (the target was fitted). A held-out target
    is predicted by the fitted case and reported, not fitted: a wrong held-out value neither pulls
    the fit nor decides its status."""
    m = _hysteresis_variant_metrics()
    lines = ['[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2.5\n']
    for k in range(1, 5):
        lines.append(f'[[target]]\nmetric = "p2p_alpha_norm"\nindex = {k}\nvalue = {m["p2p_alpha_norm"][k - 1]!r}\n')
    lines.append(f'[[target]]\nmetric = "p2p_alpha_norm"\nindex = 5\nvalue = {m["p2p_alpha_norm"][4]!r}\n'
                 'held_out = true\n')
    lines.append(f'[[target]]\nmetric = "p2p_alpha_norm"\nindex = 6\nvalue = {3 * m["p2p_alpha_norm"][5]!r}\n'
                 'held_out = true\nname = "wrong P-P 6"\n')
    lines.append("[fit]\ngenerations = 8\n")
    targets = tmp_path / "targets.toml"
    targets.write_text("\n".join(lines))
    assert main(["fit", str(CASE), "--targets", str(targets), "--out", str(tmp_path / "out"), "--seed", "1"]) == 0
    out = capsys.readouterr().out
    doc = json.loads((tmp_path / "out" / "fit.json").read_text())
    assert abs(doc["parameters"]["damper.hysteresis_scale"]["value"] - 1.3) < 0.01  # not pulled by P-P 6
    assert doc["status"] == "met"  # the fitted targets; the held-out ones are a check
    t = doc["targets"]
    assert [name for name, x in t.items() if x["held_out"]] == ["p2p_alpha_norm[5]", "wrong P-P 6"]
    assert t["p2p_alpha_norm[5]"]["met"] and not t["wrong P-P 6"]["met"]
    assert doc["chi2_held_out"] > 100 and doc["chi2"] < 1
    assert "held out" in out and "1 of 2" in out, out


@pytest.mark.parametrize("text, field", [
    ('[[target]]\nmetric = "t_ss_ni"\nmax = 10\nheld_out = true\n', "target"),      # nothing left to fit
    ('[[target]]\nmetric = "t_ss_ni"\nmax = 10\nweight = 2\n', "target[0].weight"),  # an unknown key
])
def test_targets_file_all_held_out_or_unknown_key_refused(tmp_path, capsys, text, field):
    targets = tmp_path / "t.toml"
    targets.write_text('[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2.5\n' + text)
    assert main(["fit", str(CASE), "--targets", str(targets), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"field '{field}'" in err[0], err
    assert not (tmp_path / "o").exists()
