"""The application layer: a case in, a result out, and the documents made from it.

* :func:`load_case`, :func:`parse_case`, :func:`case_from_document`: read and validate a case
  (:mod:`designcalc.files.cases`);
* :func:`run`: the one dispatcher from a case (and an analysis) to a :class:`Result`
  (:mod:`.analyses`, :mod:`.results`); :func:`sweep_row`, :func:`sweep_rows`: its scalar metrics for sweep points;
* :func:`diagnose_case`: the model-discrepancy diagnosis of a case against measured runs, with
  its ``diagnosis.json`` document and the extended case (:mod:`.diagnose`).
* :func:`designcalc.app.bundle.compute` (``designcalc.run_all``): the results bundle of a case's
  report, everything its report shows computed once (:mod:`.bundle`; the report data made from the
  core's results: :mod:`.report_data`, :mod:`.step_report`, :mod:`.damper`).

The command line, sweeps and reports call this layer and never each other.
"""

from ..files.cases import Case, case_from_document, load_case, parse_case
from .analyses import ANALYSES, DEFAULT_ANALYSIS, analyses_for, has_batch, run, sweep_row, sweep_rows
from .results import Result

__all__ = ["Case", "load_case", "parse_case", "case_from_document", "run", "Result", "ANALYSES",
           "DEFAULT_ANALYSIS", "analyses_for", "sweep_row", "sweep_rows", "has_batch"]
