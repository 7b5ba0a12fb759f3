"""Which sections a report has, in which order: one explicit list (:data:`SECTIONS`).

A section is a function ``section(ctx) -> Section | None`` (``ctx`` a :class:`ReportContext`) that
returns None when it does not apply to the case (no damper, another model kind, no measured
data). Sections get their numbers from the application layer through the context
(:meth:`ReportContext.result`, :meth:`ReportContext.diagnosis`), which runs each analysis once per
report. To add a section, write its module in :mod:`designcalc.report.sections` and add it here
(``docs/architecture.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from .blocks import Section
from .sections import (damper, diagnosis, fit, metrics_diagnosis, modal, runup, sizing, startup, step,
                       uncertainty)


@dataclass
class ReportContext:
    """What sections see: the case, the report options and a cache shared by the sections of one
    report (so that a simulation run for one section is reused by the others).

    Attributes
    ----------
    case : designcalc.files.cases.Case
        The case.
    options : dict
        Report options from the command line: ``measured``, the measured runs for the diagnosis
        section (:class:`designcalc.signals.measurement.Measurement` objects already read);
        ``diagnosis``, the keyword arguments of :func:`designcalc.app.diagnose.diagnose_case` from
        the record options (``--signal``, ``--vibrometer``, ``--inertia``, ``--per-record``, ...,
        as ``designcalc diagnose`` takes them; default: its defaults);
        ``fit``, the ``fit.json`` document of ``designcalc fit`` for the fit section;
        ``measured_metrics``, measured-metrics files for the diagnosis from published metrics
        (``measured_metrics_specs``: the files already read); ``uncertainty``, the ``summary.json``
        document of ``designcalc uncertainty`` for the tolerance section.
    """

    case: Any
    options: dict = field(default_factory=dict)
    cache: dict = field(default_factory=dict)

    def cached(self, key: str, compute: Callable[[], Any]) -> Any:
        if key not in self.cache:
            self.cache[key] = compute()
        return self.cache[key]

    def applies(self, analysis: str) -> bool:
        """True when the analysis applies to the case (its model kind and what the analysis needs
        of it, e.g. the ``[rig]`` of an ``sdof-step`` case for ``size``, a start-up drive of a
        chain for ``runup``: :meth:`designcalc.app.analyses.Analysis.refusal`)."""
        from ..app.analyses import ANALYSES

        return ANALYSES[analysis].applies(self.case)

    def result(self, analysis: str | None = None):
        """The case's :class:`~designcalc.app.results.Result` of an analysis (default: its own),
        computed once per report."""
        from ..app import run

        return self.cached(f"result:{analysis}", lambda: run(self.case, analysis))

    def results(self) -> dict:
        """``{analysis: Result}`` of the analyses the sections computed so far."""
        return {key.split(":", 1)[1]: value for key, value in self.cache.items()
                if key.startswith("result:") and key != "result:None"}

    def diagnosis(self):
        """The diagnosis of the case against the measured runs of the ``measured`` option
        (:func:`designcalc.app.diagnose.diagnose_case`), computed once per report."""
        from ..app.diagnose import diagnose_case

        runs = list(self.options["measured"])
        given = self.options.get("diagnosis", {})
        return self.cached("diagnosis", lambda: diagnose_case(self.case, [r.source for r in runs], runs=runs, **given))


#: (key, section function) in report order
SECTIONS: tuple[tuple[str, Callable[[ReportContext], Section | None]], ...] = (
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


def build_sections(ctx: ReportContext, progress=None) -> list[Section]:
    """The sections that apply to ``ctx.case``, in order; ``progress(done, total, name)`` before
    each section is built."""
    out = []
    for k, (name, build) in enumerate(SECTIONS):
        if progress is not None:
            progress(k, len(SECTIONS), name)
        section = build(ctx)
        if section is not None:
            out.append(section)
    return out
