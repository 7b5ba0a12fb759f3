"""A report a designer forwards unchanged (issue 16, item 5), read from the rendered HTML and PDF
text: the page-1 results summary and provenance, time in ms with t̄ alongside, inputs the analysis
does not use left out, stage-form inputs shown as given, complete references, sensible units.
The patterns no shipped case's report may contain are checked for every shipped case in
tests/test_report.py (test_every_shipped_case_renders)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from designcalc.cli import main
from designcalc.files.cases import load_case

from test_report import _pdf_text, forwarding_problems, html_text

ROOT = Path(__file__).resolve().parents[1]
FLAGSHIP = ROOT / "cases" / "krak2016-single.toml"
DATASHEET = ROOT / "cases" / "datasheet-damper.toml"


@pytest.fixture(scope="module")
def flagship(tmp_path_factory):
    out = tmp_path_factory.mktemp("flagship")
    assert main(["report", str(FLAGSHIP), "--out", str(out)]) == 0
    return _norm(html_text((out / "report.html").read_text(encoding="utf-8"))), out / "report.pdf"


def _norm(text: str) -> str:
    """Whitespace collapsed (PDF text breaks lines inside table cells)."""
    return " ".join(text.split())


def _page_text(pdf: Path, page: int) -> str:
    pypdf = pytest.importorskip("pypdf", reason="pypdf is in the dev extra")
    return _norm(pypdf.PdfReader(str(pdf)).pages[page].extract_text())


def test_page_one_carries_the_results_summary_and_provenance(flagship):
    from designcalc.app import run
    from designcalc.report.render import fmt_quantity

    _, pdf = flagship
    page1 = _page_text(pdf, 0)
    m = run(load_case(FLAGSHIP)).output.metrics
    for expected in ("Results summary", "Provenance", load_case(FLAGSHIP).sha256[:16],
                     fmt_quantity(m.natural_period, "time"),                    # τ_n
                     f"{m.theta_bar_initial:.2f}",                              # θ̄_o
                     fmt_quantity(m.t_ds_ss * m.natural_period, "time"),        # DS→SS in ms
                     f"{m.t_ds_ss:.3f}",                                         # ... and in t̄
                     fmt_quantity(m.t_ss_ni * m.natural_period, "time"),
                     "peak damper torque", "P-P damper torque", "PASS", "Eq. 1a", "Eq. 2b"):
        assert _norm(expected) in page1, expected
    assert "FAIL" not in page1


def test_regime_times_in_ms_with_normalized_time_alongside(flagship):
    text, _ = flagship
    assert re.search(r"regime transition DS → SS t\(DS→SS\) \d+\.\d ms \(t̄ = \d+\.\d+\)", text)
    assert "Response regimes in time and normalized time" in text
    # the time-history figure: ms on the x axis, t̄ on a second axis
    from designcalc.app import run
    from designcalc.report.sections.step import time_history_figure

    fig = time_history_figure(run(load_case(FLAGSHIP)).output)
    bottom = fig.axes[2]
    assert bottom.get_xlabel() == "time t [ms]"
    labels = [a.get_xlabel() for a in fig.axes[0].child_axes]
    assert any("t̄ = t/τ_n" in lab for lab in labels)


def test_exact_solver_report_leaves_out_the_regularization_factors(flagship):
    text, _ = flagship
    assert "regularization" not in text
    assert "stage_stiffness_scale" not in text  # an empty default list: no empty table


def test_regularized_solver_report_keeps_them(tmp_path):
    from designcalc.report import render_html

    doc = FLAGSHIP.read_text().replace('[simulation]', '[simulation]\nsolver = "regularized"')
    path = tmp_path / "reg.toml"
    path.write_text(doc)
    from designcalc.report.sections.inputs import inputs_section

    rows = [r[0] for r in inputs_section(load_case(path)).blocks[0].rows]
    from designcalc.labels import path_label

    assert path_label("simulation.displacement_regularization") in rows
    del render_html  # the full report of a regularized case is covered by the solver tests


def test_references_are_complete(flagship):
    text, pdf = flagship
    assert "Journal of Sound and Vibration" in text
    assert "doi:10.4271/2015-01-2189" in text and "doi:10.4271/2015-01-2180" in text
    n_pages, pdf_text = _pdf_text(pdf)
    assert "Journal of Sound and Vibration" in _norm(pdf_text)
    assert forwarding_problems(text) == [] and forwarding_problems(pdf_text) == []


def test_stage_form_inputs_as_given(tmp_path):
    assert main(["report", str(DATASHEET), "--out", str(tmp_path)]) == 0
    text = _norm(html_text((tmp_path / "report.html").read_text(encoding="utf-8")))
    pdf_text = _norm(_pdf_text(tmp_path / "report.pdf")[1])
    # hysteresis_convention = "loop-width": the file's 2H as given, the amplitude H used
    assert re.search(r"drive stage 2: hysteresis 40 N·m \(loop width 2H\) H = 20\.000 N·m", text)
    assert "loop width 2H" in pdf_text
    # the clearance is a pair of angles, not a breakpoint table
    assert re.search(r"clearance angle \(free play\) -3\.7 deg, 0\.5 deg −3\.7000 deg, 0\.50000 deg", text)
    assert "clearance angle (free play): breakpoints" not in text


def test_counts_and_units_print_as_a_designer_expects():
    from designcalc.report.render import friendly as _friendly

    def friendly(*args):  # the number and its unit are joined by a non-breaking space
        return _friendly(*args).replace("\xa0", " ")

    assert friendly(840, "") == "840"
    assert friendly(200e9, "Pa") == "200.0 GPa"
    assert friendly(690e3, "Pa") == "690.0 kPa"
    assert friendly(2.5e6, "Pa") == "2.500 MPa"
