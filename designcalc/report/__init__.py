"""Design reports of a case: ``report.html`` (self-contained, offline) and ``report.pdf``; and the
``diagnosis.html`` page of ``designcalc diagnose`` (:mod:`.diagnosis_page`).

One stack: every section is a module of :mod:`.sections` listed in :mod:`.registry`, renders the
case's results bundle (:class:`designcalc.app.bundle.ReportBundle`, computed before rendering by one
call, :func:`designcalc.app.bundle.compute`; the report computes nothing), is built from the blocks of
:mod:`.blocks` and rendered by the one jinja2 environment of :mod:`.render` from the package's
templates, with the one bibliography of :mod:`.references`. The PDF is the HTML laid out for paper
by WeasyPrint, with running headers, footers and page numbers from the CSS ``@page`` rules.

Layering: this package sits above the application layer and imports of it only the bundle (to make
it when given a case); matplotlib, ziamath and WeasyPrint are imported lazily, only when a report is
made.
"""

from __future__ import annotations

from pathlib import Path

from .blocks import (Check, Checklist, Column, Equation, Figure, Paragraph, Section, Table,  # noqa: F401
                     Value)
from .references import resolve
from .registry import SECTIONS, ReportContext, build_sections, report_bundle  # noqa: F401
from .render import environment
from .sections.inputs import inputs_section, title_block

REPORT_FILES = ("report.html", "report.pdf")


def report_document(subject, options: dict | None = None, progress=None, context=None) -> dict:
    """Everything the template needs (the templates only format), rendered from the results bundle.

    ``subject`` is a :class:`designcalc.app.bundle.ReportBundle`, or a case whose bundle is computed
    first with the report ``options`` (:func:`designcalc.app.bundle.compute`; ``measured``:
    measured runs for the diagnosis section, ...); ``context``, a bundle of the case already
    computed, is used instead; ``progress(done, total, label)`` is called as each section is
    rendered."""
    bundle = report_bundle(context if context is not None else subject, options)
    case = bundle.case
    sections = [inputs_section(case)] + build_sections(bundle, progress)
    refs = []
    for s in sections:
        refs.extend(s.references)
    return {"title": title_block(case), "sections": sections, "references": resolve(refs)}


def render_html(subject, options: dict | None = None, progress=None, context=None) -> str:
    """The report of a results bundle (or of a case, its bundle computed first) as one
    self-contained HTML document (str); arguments as for :func:`report_document`."""
    return environment().get_template("report.html.j2").render(**report_document(subject, options, progress, context))


def html_to_pdf(html: str) -> bytes:
    """Lay out report HTML for print with WeasyPrint; no network access (every resource is a
    ``data:`` URI, and other URLs are refused)."""
    import logging

    import weasyprint
    from weasyprint.urls import URLFetcher

    logger = logging.getLogger("weasyprint")
    if not any(isinstance(f, _FontSubsetNotice) for f in logger.filters):
        logger.addFilter(_FontSubsetNotice())

    # only data: URIs may be fetched, and a failed fetch is an error, not a silent blank
    fetcher = URLFetcher(allowed_protocols={"data"}, fail_on_errors=True)
    return weasyprint.HTML(string=html, url_fetcher=fetcher).write_pdf()


class _FontSubsetNotice:
    """Drop WeasyPrint's notice that it subsets fonts with fontTools rather than HarfBuzz (it
    repeats for every font and says nothing about the report); other messages pass."""

    def filter(self, record) -> bool:
        return "instead of HarfBuzz-Subset" not in record.getMessage()


def metrics_diagnosis_page(diagnosis) -> str:
    """The ``diagnosis.html`` page of ``designcalc diagnose --measured-metrics``: the report's title
    block and its metric-diagnosis section (:mod:`.sections.metrics_diagnosis`) of a
    :class:`designcalc.app.diagnose.MetricCaseDiagnosis`."""
    from .sections.metrics_diagnosis import metrics_section

    section = metrics_section(diagnosis.document)
    return environment().get_template("report.html.j2").render(
        title=title_block(diagnosis.case), sections=[section], references=resolve(section.references))


def write_report(subject, out_dir: str | Path, options: dict | None = None, progress=None,
                 context=None) -> tuple[Path, Path]:
    """Write ``report.html`` and ``report.pdf`` of a results bundle (or of a case, its bundle
    computed first with ``options``) into ``out_dir`` (atomically); ``progress(done, total,
    label)`` as each section is rendered and before the PDF layout; ``context`` as for
    :func:`report_document`."""
    from ..files.outputs import atomic_write_bytes, atomic_write_text

    out_dir = Path(out_dir)
    steps = len(SECTIONS) + 1

    def step(done: int, total: int, label: str) -> None:
        if progress is not None:
            progress(done, steps, label)

    html = render_html(subject, options, step, context)
    step(len(SECTIONS), steps, "PDF layout")
    pdf = html_to_pdf(html)
    step(steps, steps, "done")
    html_path = atomic_write_text(out_dir / "report.html", html)
    pdf_path = atomic_write_bytes(out_dir / "report.pdf", pdf)
    return html_path, pdf_path
