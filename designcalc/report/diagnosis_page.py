"""The ``diagnosis.html`` page of ``designcalc diagnose``.

Self-contained: plots are rendered with matplotlib (Agg) to SVG and embedded as data URIs; the
page is rendered from ``templates/diagnosis.html.j2`` by the reports' one jinja2 environment
(:func:`designcalc.report.render.environment`: autoescape, ``StrictUndefined``, the unit filters)
with the one bibliography. The template only formats: every number arrives computed. The page
records the designcalc version, the case-file hash and the references.
"""

from __future__ import annotations

from .._version import __version__
from .figures import svg_data_uri
from .references import resolve
from .render import environment
from .sections.diagnosis import REFERENCES, figures, metric_rows

TEMPLATE = "diagnosis.html.j2"


def render_html(diagnosis) -> str:
    """The ``diagnosis.html`` page of a :class:`designcalc.app.diagnose.CaseDiagnosis` (its result,
    its ``diagnosis.json`` document and the case)."""
    result, doc, case = diagnosis.result, diagnosis.document, diagnosis.case
    ctx = {
        "version": __version__,
        "case_id": case.id,
        "case_sha256": case.sha256,
        "case_path": str(case.path) if case.path else "",
        "cause": doc["cause"],
        "causes": doc["causes"],
        "verdict": doc["verdict"],
        "unexplained": doc["unexplained"],
        "nuisance": doc["nuisance"],
        "parameters": doc["parameters"],
        "gain": doc["gain"],
        "discrepancies": doc["discrepancies"],
        "remaining": doc["remaining_discrepancies"],
        "ranking": doc["ranking"],
        "baseline": doc["baseline"],
        "extended": doc["extended"],
        "noise": doc["noise"],
        "protocol": doc["protocol"],
        "absent": doc["absent"],
        "warnings": doc["warnings"],
        "runs": doc["measured"]["runs"],
        "metric_rows": metric_rows(diagnosis),
        "plots": [{"title": title, "uri": svg_data_uri(fig)} for title, fig in figures(diagnosis)],
        "references": resolve(REFERENCES),
    }
    return environment().get_template(TEMPLATE).render(**ctx)
