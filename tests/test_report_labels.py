"""Every number a person reads carries a human label (issue 26, items 2 and 3), read from the
visible text of rendered reports: every shipped case, and reports with ``--measured``, ``--fit``,
``--uncertainty`` and ``--measured-metrics``. A report fails on an internal key (a snake_case
identifier or a dotted case-file path), a "(s)" plural, a count printed as a float, a caret
exponent, a unit "-" printed after a dimensionless value, a provenance tag ("[FIX]") or an empty
table. The label table itself is complete for every metric key of the unit tables and every
mechanism of the diagnosis registry."""

from __future__ import annotations

import html as _html
import re
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from conftest import shipped_cases  # noqa: E402
from designcalc.files.cases import load_case  # noqa: E402
from designcalc.report import render_html  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = [str(p) for p in shipped_cases()]
#: shipped cases rendered in the fast run (one per model kind); the rest are marked slow (the set
#: takes about 3 minutes, the run-up start-up record alone 100 s)
FAST = ("krak2016-single", "datasheet-rig", "saleh2015-a1-3dof", "li2015-fig7-th005", "li2015-truck-sdof")

#: a symbol written with a subscript, not a key: one letter or a Greek name, one subscript of up to
#: four characters (T_c, K_III, Theta_0, omega_r, p_max, l_min)
SYMBOL = re.compile(r"(?:[A-Za-z]|alpha|beta|gamma|zeta|eta|theta|Theta|omega|Omega|tau|rho|phi|lambda|sigma|"
                    r"chi|Delta|delta)_[A-Za-z0-9]{1,4}\+?")
#: file names are kept as they are (the case file, a measured run)
FILE = re.compile(r"[\w.-]+\.(?:toml|csv|json|html|pdf|parquet|xlsx)\b")
SNAKE = re.compile(r"(?<![\w.\-/])[A-Za-z][A-Za-z0-9]*(?:_[A-Za-z0-9]+)+(?:\[\d*\])?(?![\w\-])")
DOTTED = re.compile(r"(?<![\w.\-/])[a-z][a-z_]+(?:\[\d*\])?(?:\.[A-Za-z_][A-Za-z0-9_]*(?:\[\d*\])?)+(?![\w\-])")
COUNT_WORDS = r"(?:impacts?|events?|runs?|periods?|samples?|simulations?|warnings?|cells?|tolerances?)"

PROBLEMS = {
    "a '(s)' plural": re.compile(r"\w\(s\)"),
    "a count printed as a float": re.compile(rf"\b\d+\.0+\s+{COUNT_WORDS}\b|\b{COUNT_WORDS}\s+\d+\.0+(?![\d.])"),
    "a caret exponent": re.compile(r"\^"),
    "a unit '-' after a dimensionless value": re.compile(r"\d\s+-(?=\s+±|\s*$|\s+\|)|±\s*[\d.]+\s+-(?=\s|$)"),
    "a provenance tag": re.compile(r"\[(?:FIX|DERIVED|RECON|SEED)\]"),
    "a doubled word": re.compile(r"\b(stage|operating stage) \1\b"),
}


def visible_text(markup: str) -> str:
    """The text a reader sees: tags stripped; scripts, styles, inline SVG and MathML, and images
    (their alt text is the LaTeX of an equation) left out; whitespace collapsed."""
    markup = re.sub(r"<(script|style|svg|math)\b.*?</\1>", " ", markup, flags=re.S)
    markup = re.sub(r"<img\b[^>]*>", " ", markup)
    markup = re.sub(r"<[^>]+>", " ", markup)
    return " ".join(_html.unescape(markup).split())


def internal_keys(text: str) -> list[str]:
    """snake_case identifiers and dotted case-file paths in ``text`` that are neither a symbol with
    a subscript nor a file name."""
    text = FILE.sub(" ", text)
    found = [m.group(0) for m in SNAKE.finditer(text) if not SYMBOL.fullmatch(m.group(0))]
    found += [m.group(0) for m in DOTTED.finditer(text)]
    return sorted(set(found))


def case_words(case) -> list[str]:
    """The designer's own words in a case file, printed as written: its title, source and notes
    and the names of its inertias, couplings and loads."""
    words = [case.info.title, case.info.source, case.info.notes]
    for table in ("inertias", "couplings", "loads"):
        words += [e.get("name") for e in case.document.get(table) or () if isinstance(e, dict)]
    return sorted({" ".join(str(w).split()) for w in words if w}, key=len, reverse=True)


def label_problems(markup: str, case=None) -> list[str]:
    """What a report a designer forwards must not contain (see the module docstring); the
    designer's own words of ``case`` (:func:`case_words`) are not checked."""
    text = visible_text(markup)
    for w in case_words(case) if case is not None else ():
        text = re.sub(rf"(?<![\w-]){re.escape(w)}(?![\w-])", " ", text)
    out = [f"internal key: {k!r}" for k in internal_keys(text)]
    for name, rx in PROBLEMS.items():
        for m in list(rx.finditer(text))[:3]:
            out.append(f"{name}: {text[max(0, m.start() - 50):m.end() + 20]!r}")
    for m in re.finditer(r"<table\b[^>]*>.*?</table>", markup, flags=re.S):
        body = re.search(r"<tbody>(.*?)</tbody>", m.group(0), flags=re.S)
        if body is not None and not re.search(r"<td\b", body.group(1)):
            out.append(f"an empty table: {visible_text(m.group(0))[:80]!r}")
    return out


# ------------------------------------------------------------------------------ the checker itself
def test_the_checker_finds_what_the_issue_lists():
    bad = ("<p>inertia.J 3 kg·m²; rig (default) —; coulomb_friction; 1 measured run(s); t_ss_ni; "
           "p2p_alpha_norm_p7; impacts 8.000; 2.369×10^−4 rad; 1.429 - ± 0.021 -; [FIX] printed as</p>"
           "<table><thead><tr><th>a</th></tr></thead><tbody></tbody></table>")
    found = "\n".join(label_problems(bad))
    for expected in ("'inertia.J'", "'coulomb_friction'", "'t_ss_ni'", "'p2p_alpha_norm_p7'", "(s)", "float",
                     "caret", "unit '-'", "provenance", "empty table"):
        assert expected in found, expected
    good = ("<p>flywheel inertia J 3 kg·m²; T_c = 2 N·m, K_III+, θ_0+, p_max; case file krak2016-single.toml; "
            "1 measured run; impacts 8; 2.369×10⁻⁴ rad; 1.429 ± 0.021</p><style>a_b { }</style>"
            "<img alt='\\theta_{0}^{2}' src='data:image/svg+xml;base64,AA'>")
    assert label_problems(good) == []


# ------------------------------------------------------------------------------ the label table
def test_every_metric_key_and_mechanism_has_a_label():
    from designcalc.diagnosis.mechanisms import NUISANCES, REGISTRY
    from designcalc.files import output_units
    from designcalc.labels import mechanism_label, metric_label, nuisance_label

    keys = set()
    for output in ("metrics-sdof-step", "metrics-chain"):
        keys |= set(output_units.sweep_units(output))
        for pattern in output_units.table(output):
            keys.add(re.split(r"[.\[]", pattern)[0])
    missing = sorted(k for k in keys if metric_label(k) == k and k not in ("start", "end"))
    assert missing == [], f"metric keys without a label in designcalc/labels.json: {missing}"
    assert metric_label("p2p_alpha_norm_p7").endswith("in period 7")
    assert [m for m in REGISTRY if mechanism_label(m) == m] == []
    assert [n for n in NUISANCES if nuisance_label(n) == n] == []


def test_path_labels_and_the_rule_for_indexed_paths():
    from designcalc.labels import path_label, plural, stage_label

    assert path_label("inertia.J") == "flywheel inertia J"
    assert path_label("excitation.initial_torque") == "initial torque T_o"
    assert path_label("couplings[1].damping", {"couplings": [{"name": "a"}, {"name": "clutch"}]}) == \
        "coupling clutch: viscous damping"
    assert path_label("couplings[1].damping") == "coupling 2: viscous damping"
    assert path_label("damper.drive[0].stiffness") == "drive stage 1: stiffness"
    assert path_label("damper.stage_stiffness_scale[2]") == "stage stiffness scale factors, no. 3"
    assert stage_label("stage 2 drive") == "stage 2, drive"
    assert (plural(1, "run"), plural(3, "tolerance")) == ("1 run", "3 tolerances")


def test_one_number_format():
    from designcalc.report.render import NBSP, format_value

    assert format_value(2.369e-4, "rad") == f"2.369×10⁻⁴{NBSP}rad"
    assert format_value(8.0, None, count=True) == "8" and format_value(8, "-") == "8"
    assert format_value(1.429, "-") == "1.429"
    assert format_value(16.0, "deg") == f"16.00{NBSP}deg"


def test_every_shipped_case_in_the_label_table_has_its_paths():
    """Every input path of every shipped case has a label (a new schema field needs one)."""
    from designcalc.files.fields import walk_fields
    from designcalc.labels import path_label

    missing = set()
    for p in SHIPPED:
        case = load_case(p)
        missing |= {f.path for f in walk_fields(case.validated, case.document) if path_label(f.path) == f.path}
    assert sorted(missing) == []


# ------------------------------------------------------------------------------ rendered reports
def _shipped_params():
    out = []
    for p in SHIPPED:
        marks = () if Path(p).stem in FAST else (pytest.mark.slow,)
        out.append(pytest.param(p, id=Path(p).stem, marks=marks))
    return out


@pytest.mark.parametrize("path", _shipped_params())
def test_shipped_case_report_has_human_labels(path):
    case = load_case(path)
    assert label_problems(render_html(case), case) == []


@pytest.fixture(scope="module")
def measured_report(tmp_path_factory):
    import diagnosis_synth as synth
    from designcalc.app.diagnose import read_runs
    from designcalc.files.cases import load_case as load

    d = tmp_path_factory.mktemp("labels-measured")
    text, frame, _ = synth.scenario(41, "coulomb_friction", 0.01, 0.8)
    (d / "rig.toml").write_text(text, encoding="utf-8")
    frame.to_csv(d / "run1.csv", index=False)
    case = load(d / "rig.toml")
    return render_html(case, {"measured": read_runs(case, [d / "run1.csv"])})


def test_report_with_measured_has_human_labels(measured_report):
    assert label_problems(measured_report) == []
    assert "Coulomb friction" in visible_text(measured_report)


@pytest.mark.slow
def test_report_with_uncertainty_has_human_labels(tmp_path):
    pytest.importorskip("SALib", reason="SALib computes the Sobol' indices (a core dependency)")
    pytest.importorskip("pyarrow", reason="pyarrow writes samples.parquet (a core dependency)")
    import io

    from designcalc.cli.report import read_regime_map
    from designcalc.uncertainty import parse_limit, parse_tolerance, run_uncertainty

    text = (ROOT / "tests" / "fixtures" / "rig-single.toml").read_text(encoding="utf-8")
    case_path = tmp_path / "short.toml"
    case_path.write_text(text.replace('duration = "1.5 s"', 'duration = "0.4 s"'), encoding="utf-8")
    case = load_case(case_path)
    tols = ["inertia.J=normal:2.92 kg*m^2:0.15", "damper.hysteresis_scale=uniform:0.7:1.3"]
    run_uncertainty(case, [parse_tolerance(t) for t in tols], tmp_path / "study", 8, seed=7, jobs=1,
                    limits=[parse_limit("t_ds_ss>1.5")], progress=False, stream=io.StringIO())
    import json

    doc = json.loads((tmp_path / "study" / "summary.json").read_text())
    markup = render_html(case, {"uncertainty": doc, "uncertainty_map": read_regime_map(tmp_path / "study", case, doc)})
    assert label_problems(markup) == []
    assert "2 tolerances" in visible_text(markup)


@pytest.mark.slow
def test_report_with_fit_has_human_labels(tmp_path):
    import json

    from output_samples import run_sample
    from test_fit import CASE

    files = run_sample("fit", tmp_path)
    doc = json.loads(files["fit.json"][0].read_text())
    assert label_problems(render_html(load_case(CASE), {"fit": doc})) == []


@pytest.mark.slow
def test_report_with_measured_metrics_has_human_labels(tmp_path):
    from designcalc.app.diagnose import read_metrics_file

    from output_samples import run_sample

    run_sample("diagnose-metrics", tmp_path)
    case = load_case(ROOT / "cases" / "krak2016-single.toml")
    metrics = tmp_path / "metrics.toml"
    markup = render_html(case, {"measured_metrics_specs": [read_metrics_file(case, metrics)],
                                "measured_metrics": [metrics]})
    assert label_problems(markup) == []


def test_spreadsheet_headers_carry_the_labels_as_notes(tmp_path):
    """The ``results`` sheet of ``sweep.xlsx``: the header cell keeps the key and unit (as the CSV)
    and carries the human label as its note."""
    openpyxl = pytest.importorskip("openpyxl", reason="openpyxl writes sweep.xlsx (a core dependency)")
    from designcalc.cli import main

    assert main(["sweep", str(ROOT / "cases" / "krak2016-single.toml"), "--vary", "inertia.J=2.5:3.5:2",
                 "--out", str(tmp_path), "--jobs", "1"]) == 0
    ws = openpyxl.load_workbook(tmp_path / "sweep.xlsx")["results"]
    notes = {c.value: c.comment.text if c.comment else None for c in ws[1]}
    assert notes["inertia.J [kg*m^2]"] == "flywheel inertia J"
    assert notes["t_ss_ni [t/tau_n]"].startswith("transition SS → NI")
    assert notes["n_impacts [-]"] == "impacts"


def test_mechanism_labels_of_combinations_and_variants():
    from designcalc.labels import mechanism_label

    assert mechanism_label("coulomb_friction+stage_damping") == "Coulomb friction + stage damping"
    assert mechanism_label("stiffness_error[III+]+stribeck_friction") == \
        "stage stiffness error (III+) + Stribeck friction"
    assert mechanism_label("stiffness_error[stage 2 drive]") == "stage stiffness error (stage 2, drive)"


@pytest.mark.parametrize("n, bins, labelled", [(40, 2, True), (4000, 10, False)])
def test_regime_map_labels_only_where_they_fit(n, bins, labelled):
    """Few wide cells carry their "observed/runs" labels; many narrow ones with long labels
    (hundreds of runs a cell) get none, and the runs per cell come in a table instead."""
    import numpy as np
    import pandas as pd

    from designcalc.report.blocks import Figure, Table
    from designcalc.report.sections.uncertainty import regime_map_figures
    from designcalc.uncertainty.regime_map import regime_map

    rng = np.random.default_rng(3)
    x, y = rng.uniform(size=n), rng.uniform(size=n)
    t_ds, t_ni = 2.0 * x, 2.0 * x + 3.0 * y
    samples = pd.DataFrame({"inertia.J [kg*m^2]": 2.5 + x, "damper.hysteresis_scale [-]": y, "status": "ok",
                            "natural_period [s]": 0.1, "t_ds_ss [t/tau_n]": t_ds, "t_ss_ni [t/tau_n]": t_ni,
                            "t_ds_ss_s [s]": 0.1 * t_ds, "t_ss_ni_s [s]": 0.1 * t_ni})
    m = regime_map(samples, "inertia.J", "damper.hysteresis_scale", record_end_s=1.0, bins=bins)
    blocks = regime_map_figures(m)
    tables = [b for b in blocks if isinstance(b, Table)]
    assert isinstance(blocks[0], Figure) and (tables == []) == labelled
    if not labelled:
        assert len(tables[0].rows) == bins * bins and sum(r[2] for r in tables[0].rows) == n
        assert "listed in the table below" in blocks[0].caption
