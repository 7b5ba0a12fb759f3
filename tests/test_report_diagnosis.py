"""The report's diagnosis section: present with --measured (with its cause, figures, tables,
fitted parameters and the cited equation of the winning mechanism), absent without it, and bad
measured data refused before anything is written."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import diagnosis_synth as synth  # noqa: E402

from designcalc.cli import main  # noqa: E402


def report_with_measured(d: Path, text: str, frame) -> Path:
    """Write the case and one measured run (run1.csv) under ``d`` and run ``designcalc report``
    with ``--measured``; returns the output directory."""
    case = d / "rig.toml"
    case.write_text(text, encoding="utf-8")
    csv = d / "run1.csv"
    frame.to_csv(csv, index=False)
    out = d / "out"
    assert main(["report", str(case), "--out", str(out), "--measured", str(csv)]) == 0
    return out


@pytest.fixture(scope="module")
def measured_report(tmp_path_factory):
    text, frame, truth = synth.scenario(11, "stage_damping", 0.01, 0.8)
    return report_with_measured(tmp_path_factory.mktemp("report-diag"), text, frame), truth


def test_report_with_measured_has_the_diagnosis_section(measured_report):
    out, truth = measured_report
    html = (out / "report.html").read_text(encoding="utf-8")
    assert 'id="diagnosis"' in html
    for expected in ("Model-discrepancy diagnosis", "cause: stage damping", "Findings", "1 measured run (",
                     "Overlay and residuals, run1.csv: measured", "Ranking of the candidate mechanisms",
                     "Fitted parameters of stage damping", "Standard error", "Saleh 2015, Eqs. 11–12",
                     "Kass &amp; Raftery 1995", "Held-out error"):
        assert expected in html, expected
    # the ranking lists every first-stage candidate and the baseline (the record is explained in
    # the first stage: the second stage is not fitted)
    from designcalc.diagnosis.mechanisms.base import second_stage

    from designcalc.labels import mechanism_label

    for cause in synth.MECHANISMS:  # the registry's vocabulary for a single inertia, with none
        if cause != "none":  # a ranking row starts with the mechanism's label (a variant adds its stage)
            assert (f'<td class="">{mechanism_label(cause)}' in html) != second_stage(cause), cause
    # the diagnosis section sits after the step-response results
    assert html.index('id="diagnosis"') > html.index('id="results"')
    pypdf = pytest.importorskip("pypdf", reason="pypdf is in the dev extra")
    reader = pypdf.PdfReader(str(out / "report.pdf"))
    text = "\n".join(p.extract_text() for p in reader.pages)
    assert "Model-discrepancy diagnosis" in text and "stage damping" in text


def test_report_bad_measured_file_exits_2(tmp_path, capsys):
    text, frame, _ = synth.scenario(11, "none", 0.01, 0.8)
    case = tmp_path / "rig.toml"
    case.write_text(text, encoding="utf-8")
    csv = tmp_path / "bad.csv"
    frame.iloc[:30].to_csv(csv, index=False)  # far shorter than one natural period
    out = tmp_path / "out"
    assert main(["report", str(case), "--out", str(out), "--measured", str(csv)]) == 2
    assert "bad.csv" in capsys.readouterr().err
    assert not (out / "report.html").exists()


@pytest.mark.slow
def test_chain_case_report_with_measured_names_the_worn_spline(tmp_path):
    """``designcalc report`` on the 3-inertia chain case with a measured run of a worn spline:
    the diagnosis section names ``spline_compliance`` with its cited equation (Saleh 2015, Eq. 6)
    and the fitted contact stiffness and free play."""
    text, frame, _ = synth.chain_scenario(7, "spline_compliance", 0.01)
    out = report_with_measured(tmp_path, text, frame)
    html = (out / "report.html").read_text(encoding="utf-8")
    for expected in ('id="diagnosis"', "cause: spline compliance and free play", "Saleh 2015, Eq. 6",
                     "spline contact stiffness K", "spline free play b", "Ranking of the candidate mechanisms"):
        assert expected in html, expected
    assert (out / "report.pdf").stat().st_size > 10_000
