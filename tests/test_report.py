"""Design reports: HTML and PDF rendering, escaping, offline-ness, section registry, a real
browser's rendering (headless Chromium)."""

from __future__ import annotations

import base64
import html.parser
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from designcalc.files.cases import load_case, parse_case
from designcalc.cli import main

from conftest import shipped_cases

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "tests" / "fixtures" / "rig-single.toml"
SHIPPED = [str(p) for p in shipped_cases()]


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["report", str(FIXTURE), "--out", str(out)]) == 0
    return out


def _pdf_text(path: Path) -> tuple[int, str]:
    pypdf = pytest.importorskip("pypdf", reason="pypdf is in the dev extra")
    reader = pypdf.PdfReader(str(path))
    return len(reader.pages), "\n".join(page.extract_text() for page in reader.pages)


def test_report_writes_html_and_pdf(rendered):
    html = (rendered / "report.html").read_text(encoding="utf-8")
    assert html.startswith("<!DOCTYPE html>")
    n_pages, text = _pdf_text(rendered / "report.pdf")
    assert n_pages >= 2
    assert "test-rig-single" in text
    # a metric value as the report formats it: the natural period tau_n
    from designcalc.app import run
    from designcalc.report.render import fmt_quantity

    tau = run(load_case(FIXTURE)).output.metrics.natural_period
    shown = fmt_quantity(tau, "time")  # e.g. "100.3 ms"
    assert shown in html
    assert shown.split()[0] in text
    assert re.search(r"Page 2 of \d+", text), "page footer with page numbers"


def test_report_contents(rendered):
    html = (rendered / "report.html").read_text(encoding="utf-8").replace("\xa0", " ")
    case = load_case(FIXTURE)
    for expected in (case.sha256, "designcalc version", "(Krak 2016, Eq. 15)", "(Krak 2016, Eq. 18)",
                     "corrected", "Corrected from the paper", "(Krak 2016, Eq. 14)", "Saleh 2015, Eq. 10",
                     "P-P normalized θ̈", "References", "Quasi-static curve", "t(DS→SS)", "ms (t̄ = ",
                     "2.92 kg·m²", "flywheel inertia J"):
        assert expected in html, expected
    # sections of other model kinds are absent, not faked
    for absent in ('id="sizing"', 'id="modal"', 'id="runup"', 'id="diagnosis"'):
        assert absent not in html


class _Refs(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.urls: list[tuple[str, str, str]] = []
        self.tags: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for name, value in attrs:
            if name in ("src", "href", "xlink:href", "action", "poster", "data", "srcset") and value:
                self.urls.append((tag, name, value))


def _network_refs(markup: str) -> list:
    parser = _Refs()
    parser.feed(markup)
    bad = [u for u in parser.urls if not (u[2].startswith("data:") or u[2].startswith("#"))]
    bad += re.findall(r"url\(\s*['\"]?(?!data:|#)[^)]*\)", markup)
    bad += re.findall(r"@import", markup)
    return bad


def test_report_has_no_network_references(rendered):
    markup = (rendered / "report.html").read_text(encoding="utf-8")
    assert _network_refs(markup) == []
    parser = _Refs()
    parser.feed(markup)
    assert "script" not in parser.tags and "link" not in parser.tags
    # the embedded SVGs (figures, equations) only reference themselves
    uris = [u[2] for u in parser.urls if u[2].startswith("data:image/svg+xml;base64,")]
    assert len(uris) >= 8
    for uri in uris:
        svg = base64.b64decode(uri.split(",", 1)[1]).decode("utf-8")
        refs = re.findall(r'(?:xlink:)?href="([^"]*)"', svg)
        assert all(r.startswith("#") for r in refs), refs[:3]
        # only namespace names (xmlns) may spell an address: no DTD, no RDF resources
        stripped = re.sub(r'xmlns(:\w+)?="[^"]*"', "", svg)
        assert not re.search(r"https?://", stripped), re.findall(r"https?://[^\"' >]*", stripped)[:3]
    # plain-text citations may contain addresses; attributes may not
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", markup)


def _case_text(title: str) -> str:
    text = FIXTURE.read_text(encoding="utf-8")
    text = re.sub(r'^title = .*$', lambda m: "title = " + json.dumps(title), text, flags=re.M)
    return text.replace('duration = "1.5 s"', 'duration = "0.4 s"')


def test_title_with_script_is_escaped():
    from designcalc.report import render_html

    case = parse_case(_case_text("<script>alert('x')</script> & co"))
    markup = render_html(case)
    assert "<script>" not in markup
    assert "&lt;script&gt;alert(" in markup
    assert "&amp; co" in markup


def test_templates_are_strict():
    import jinja2

    from designcalc.report.render import environment

    with pytest.raises(jinja2.UndefinedError):
        environment().from_string("{{ missing.value }}").render()
    assert environment().from_string("{{ x }}").render(x="<b>") == "&lt;b&gt;"


def test_number_filters():
    from designcalc.report.render import NBSP, fmt_quantity, significant

    assert fmt_quantity(0.13962634015954636, "angle") == f"8.000{NBSP}deg"
    assert fmt_quantity(0.1003, "time") == f"100.3{NBSP}ms"
    assert fmt_quantity(11459.155902616463, "stiffness") == f"200.0{NBSP}N·m/deg"
    assert fmt_quantity(None, "torque") == "—"
    assert fmt_quantity(float("nan"), "torque") == "—"
    assert significant(-0.012345, 3) == "−0.0123"
    assert significant(9.99996, 4) == "10.00"
    assert significant(2.5e-7, 3) == "2.50×10⁻⁷"


def test_generic_parts_work_for_any_model_kind(monkeypatch):
    """A model kind the report knows nothing about still gets title, inputs and references."""
    from designcalc.files.cases import MODEL_LOADERS, common, register_model
    from designcalc.report import render_html

    class ToyTable(common.Table):
        length: common.Length
        count: int = 3

    class ToyDocument(common.Table):
        case: common.CaseInfo
        toy: ToyTable

    monkeypatch.setitem(MODEL_LOADERS, "toy-test", MODEL_LOADERS.get("toy-test"))
    register_model("toy-test", ToyDocument)(lambda doc: object())
    case = parse_case('[case]\nid = "toy"\ntitle = "Toy"\nmodel = "toy-test"\nsource = "test"\n'
                      '[toy]\nlength = "250 mm"\n')
    markup = render_html(case).replace("\xa0", " ")
    # a path the label table does not know is printed as it is (tests/test_report_labels.py finds it)
    assert "toy.length" in markup and "250.00 mm" in markup and "toy.count" in markup
    assert 'id="results"' not in markup and 'id="damper"' not in markup
    assert case.sha256 in markup


#: what a report forwarded to a customer must not contain (issue 16): internal names of the code
#: and of the project's notes, placeholder tables, counts printed as floats, absurd units
NOT_FORWARDABLE = {
    "relation key": re.compile(r"\beq\d+(_\w+)?\b|\bstiffness_III\b|\btotal_inertia\b"),
    "source file": re.compile(r"\b\w+\.py\b"),
    "module path": re.compile(r"\bdesigncalc\.\w+"),
    "project notes": re.compile(r"equations\.md|\bnotes [0-9]|notes/"),
    "placeholder table heading": re.compile(r"\bitem [0-9]\b"),
    "count printed as a float": re.compile(r"\bevents \d+\.0\b"),
    "unit prefix too small": re.compile(r"×10[⁰¹²³⁴⁵⁶⁷⁸⁹]+\s?kPa"),
}


def forwarding_problems(text: str) -> list[str]:
    """The NOT_FORWARDABLE patterns found in a report's text, with the match."""
    return [f"{name}: {m.group(0)!r}" for name, rx in NOT_FORWARDABLE.items() for m in [rx.search(text)] if m]


def html_text(markup: str) -> str:
    """The visible text of report HTML (figures and styles removed)."""
    markup = re.sub(r"<(svg|style)\b.*?</\1>", " ", markup, flags=re.S)
    markup = re.sub(r"<img [^>]*>", " ", markup)
    return html.unescape(re.sub(r"<[^>]+>", " ", markup))


@pytest.mark.parametrize("path", SHIPPED, ids=[Path(p).stem for p in SHIPPED])
def test_every_shipped_case_renders(path, tmp_path):
    assert main(["report", path, "--out", str(tmp_path)]) == 0
    n_pages, text = _pdf_text(tmp_path / "report.pdf")
    assert n_pages >= 2
    assert load_case(path).id in text
    # a report a designer forwards unchanged (issue 16): in the HTML and in the PDF
    markup = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert forwarding_problems(html_text(markup)) == []
    assert forwarding_problems(text) == []
    refs = re.findall(r'<li id="ref-([^"]+)"><strong>([^<]+)</strong>', markup)
    for what in (0, 1):  # neither a key nor a short name twice
        names = [r[what] for r in refs]
        assert len(names) == len(set(names)), f"a reference printed twice: {names}"


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def test_report_renders_in_headless_chromium(rendered, tmp_path):
    exe = _chromium()
    if exe is None:
        # CI installs it (scripts/install-system-deps.sh); a developer machine may not have it
        pytest.skip("chromium is not installed (run scripts/install-system-deps.sh)")
    from PIL import Image

    shot = tmp_path / "shot.png"
    profile = tmp_path / "profile"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars",
           f"--user-data-dir={profile}", "--window-size=1100,1600", f"--screenshot={shot}",
           (rendered / "report.html").as_uri()]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180,
                          env={**os.environ, "HOME": str(tmp_path)})
    assert shot.exists(), proc.stderr[-2000:]
    image = Image.open(shot).convert("L")
    assert image.size == (1100, 1600)
    import numpy as np

    pixels = np.asarray(image)
    dark = float(np.mean(pixels < 200))
    assert dark > 0.01, "screenshot is (nearly) blank"
    assert len(np.unique(pixels)) > 20, "screenshot has almost no tones: nothing rendered"


def test_plotting_and_pdf_stacks_are_imported_lazily():
    code = ("import sys, designcalc.cli as c; c._register_verbs(); import designcalc.report, designcalc.sweep; "
            "print(','.join(m for m in ('matplotlib', 'weasyprint', 'ziamath', 'openpyxl', 'distributed') "
            "if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.stdout.strip() == ""


def test_equations_follow_the_model_actually_simulated():
    """Terms the case uses appear with their citations; terms it does not use are absent."""
    from designcalc.report import render_html

    base = _case_text("Variant")
    plain = render_html(parse_case(base))
    c_from_zeta = '<span class="cite">(Krak 2016, Section 6)</span>'
    assert c_from_zeta in plain  # C from zeta
    assert "Eq. 19a–b" not in plain and "Eq. 16; Saleh 2015, Eq. 11" not in plain and "T_c = " not in plain
    assert 'class="mark mark-derived"' in plain  # the initial static equilibrium
    variant = (base.replace("zeta = 0.015", "C = 5.0")
               .replace("[simulation]", "[friction]\ncoulomb_torque = \"2 N*m\"\n\n[initial]\ntheta = \"9 deg\"\n\n[simulation]")
               .replace('hysteresis = [', 'stage_damping = "0.5 ms"\nhysteresis = [')
               .replace('duration = "0.4 s"', 'duration = "0.15 s"')
               .replace('sample_period = "0.781 ms"', 'sample_period = "0.781 ms"\nsolver = "regularized"\n'
                        'displacement_regularization = 2e4\nvelocity_regularization = 2e4'))
    markup = render_html(parse_case(variant)).replace("\xa0", " ")
    assert "Eq. 19a–b" in markup and "(Krak 2016, Eq. 16; Saleh 2015, Eq. 11)" in markup
    assert "T_c = 2 N·m" in markup
    assert c_from_zeta not in markup  # C is given directly
    assert 'class="mark mark-derived"' not in markup  # the initial angle is given


def test_status_marks_render():
    from designcalc.report.equations import equation
    from designcalc.report.render import environment

    block = equation(r"E_{max} \approx G(x)", "equivalent-linear estimate", "Li 2015, Eq. 15", "RECON",
                     "not the authors' form")
    markup = environment().from_string('{% import "blocks.html.j2" as b %}{{ b.render(block) }}').render(block=block)
    assert "reconstructed" in markup and "(Li 2015, Eq. 15)" in markup and "not the authors&#39; form" in markup
    assert "[RECON]" not in markup  # the provenance tag stays in docs/equations.md
    assert 'src="data:image/svg+xml;base64,' in markup


def test_report_progress_names_each_section():
    from designcalc.report import SECTIONS, report_document

    calls = []
    report_document(load_case(Path(__file__).parents[1] / "cases" / "li2015-fig7-th005.toml"),
                    progress=lambda *c: calls.append(c))
    assert [c[2] for c in calls] == [name for name, _ in SECTIONS]
    assert [c[0] for c in calls] == list(range(len(SECTIONS))) and {c[1] for c in calls} == {len(SECTIONS)}
