"""Which sections a report has, in which order: one explicit list (:data:`SECTIONS`).

A section is a pure render ``section(bundle) -> Section | None`` of the case's results bundle
(:class:`designcalc.app.bundle.ReportBundle`, made before rendering by one call,
:func:`designcalc.app.bundle.compute`); it returns None when its part of the bundle is None (no
damper, another model kind, no measured data). A section computes nothing: a number it needs and
the bundle lacks is added to the bundle. To add a section, write its module in
:mod:`designcalc.report.sections`, add what it shows to the bundle and list it here
(``docs/architecture.md``).
"""

from __future__ import annotations

from typing import Any, Callable

from .blocks import Section
from .sections import (damper, diagnosis, fit, metrics_diagnosis, modal, runup, sizing, startup, step,
                       uncertainty)


def report_bundle(subject, options: dict | None = None):
    """The results bundle the sections render: ``subject`` itself when it is a
    :class:`designcalc.app.bundle.ReportBundle`, else the bundle of the case ``subject`` computed
    with the report ``options`` by the one call :func:`designcalc.app.bundle.compute` (the entry
    points given a case: :func:`designcalc.report.render_html`, :func:`designcalc.report.write_report`)."""
    from ..app.bundle import ReportBundle, compute

    return subject if isinstance(subject, ReportBundle) else compute(subject, options)


#: what sections see, by the name it had: the bundle of a case, ``ReportContext(case, options={...})``
ReportContext = report_bundle


#: (key, section function) in report order
SECTIONS: tuple[tuple[str, Callable[[Any], Section | None]], ...] = (
    ("damper", damper.section),
    ("model", step.model_section),
    ("results", step.results_section),
    ("sizing", sizing.section),
    ("modal", modal.section),
    ("runup", runup.section),
    ("startup", startup.section),
    ("fit", fit.section),
    ("uncertainty", uncertainty.section),
    ("diagnosis", diagnosis.section),
    ("metrics_diagnosis", metrics_diagnosis.section),
)


def build_sections(bundle, progress=None) -> list[Section]:
    """The sections that apply to the case of ``bundle`` (a :class:`designcalc.app.bundle.ReportBundle`),
    in order; ``progress(done, total, name)`` before each section is rendered."""
    out = []
    for k, (name, build) in enumerate(SECTIONS):
        if progress is not None:
            progress(k, len(SECTIONS), name)
        section = build(bundle)
        if section is not None:
            out.append(section)
    return out
