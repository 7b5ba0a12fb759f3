"""The results bundle: one call computes what a case's report shows; the report then only renders."""

from pathlib import Path

import pytest

from designcalc.app import load_case

CASES = Path(__file__).resolve().parents[1] / "cases"


def test_one_call_computes_every_analysis_the_report_shows_once(monkeypatch):
    """An sdof-step case with its rig: the step response and the sizing, each run once, the damper
    curves, the step response's equations and checks; the rendering runs nothing and solves no static
    equilibrium."""
    pytest.importorskip("matplotlib", reason="the report's figures need matplotlib")
    import dataclasses

    import designcalc
    import designcalc.app.analyses as analyses
    import designcalc.app.bundle as bundle_module
    import designcalc.sdof.model as sdof_model
    from designcalc.report import render_html

    case = load_case(CASES / "datasheet-rig.toml")
    runs, solved = [], []
    real_run, real_equilibrium = analyses.run, sdof_model.static_equilibrium
    counted = lambda *a, **k: runs.append(a[1]) or real_run(*a, **k)  # noqa: E731
    monkeypatch.setattr(analyses, "run", counted)
    monkeypatch.setattr(bundle_module, "run", counted)
    monkeypatch.setattr(sdof_model, "static_equilibrium", lambda *a, **k: solved.append(1) or real_equilibrium(*a, **k))
    bundle = designcalc.run_all(case)
    assert sorted(runs) == ["simulate", "size"] and sorted(bundle.results) == ["simulate", "size"]
    assert len(solved) == 1  # by the simulation (SdofStepModel.initial_state); the report reuses its θ_o
    assert bundle.damper is not None and bundle.sizing is not None and bundle.modal is None
    assert [e["citation"] for e in bundle.step.equations][:2] == ["Krak 2016, Eq. 15", "Krak 2016, Eq. 16"]
    assert bundle.step.initial_angle == bundle.results["simulate"].metrics["theta_initial"]
    assert len(bundle.step.operating_checks) == 4
    with pytest.raises(dataclasses.FrozenInstanceError):
        bundle.step = None
    del runs[:], solved[:]
    html = render_html(bundle)
    assert runs == [] and solved == []  # the report renders the bundle, it computes nothing
    assert "Step response" in html and "Step-response rig sizing" in html


def test_report_options_become_bundle_parts():
    """The documents of other verbs given to the report are held by the bundle as given."""
    from designcalc.app.bundle import compute

    case = load_case(CASES / "li2015-fig7-th005.toml")
    doc = {"format": "designcalc-fit"}
    bundle = compute(case, {"fit": doc})
    assert bundle.fit is doc and bundle.uncertainty is None and bundle.diagnosis is None
    assert sorted(bundle.results) == ["runup"] and bundle.runup is not None and bundle.startup is None


def test_the_python_api_exports_run_all_lazily():
    import subprocess
    import sys

    code = "import sys, designcalc; print('designcalc.app' in sys.modules); designcalc.run_all; print('designcalc.app.bundle' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parents[1]).stdout.split()
    assert out == ["False", "True"]
