"""``designcalc fit``: fit a case's parameters to metric targets, or design to limits.

* :mod:`.problem`: a point of the fit (free values written by parameter path, the case run by the
  application layer, each target's metric read);
* :mod:`.solve`: the seeded global search, the uncertainty and robustness of the optimum, the
  conflicts of limits that cannot be met, the ``fit.json`` document;
* :mod:`.executors`: serial, local processes or a dask cluster;
* :func:`fit_file`: everything the verb does, from a case and a target file to the documents.

The target file format is :mod:`designcalc.files.targets` (``docs/fit.md``).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from ..app.targets import load_targets
from ..files.toml import dumps
from .executors import point_mapper
from .problem import Evaluator
from .solve import FitResult, fit_case

OUTPUTS = ("fit.json", "fitted_case.toml")


@dataclass(frozen=True)
class CaseFit:
    """A fit with its ``fit.json`` document and the fitted case's TOML text."""

    case: object
    result: FitResult
    document: dict
    fitted_case: str


def fit_file(case, targets_path: str | Path, seed: int = 0, jobs: int | None = None,
             dask_scheduler: str | None = None, spec=None, progress=None) -> CaseFit:
    """Fit ``case`` to the target file at ``targets_path`` (already checked ``spec`` may be
    given) and build the outputs; ``progress(generation, best)`` after each generation."""
    spec = spec or load_targets(case, targets_path)
    with point_mapper(jobs, dask_scheduler) as (mapper, executor):
        result = fit_case(case, spec, seed=seed, mapper=mapper, executor=executor, progress=progress)
    sha = hashlib.sha256(Path(targets_path).read_bytes()).hexdigest()
    doc = result.document(case, str(targets_path), sha)
    return CaseFit(case, result, doc, fitted_case_text(case, result, str(targets_path)))


def fitted_case_text(case, result: FitResult, targets_file: str) -> str:
    """TOML of the fitted case: the case file with the fitted values (SI) written by parameter path,
    ``[case] id`` suffixed ``-fitted`` and a note of where the values came from."""
    ev = Evaluator(case.document, result.spec.free, result.spec.targets)
    doc = ev.document_at(result.values)
    info = doc.setdefault("case", {})
    info["id"] = f"{info.get('id', 'case')}-fitted"
    info["title"] = f"{info.get('title', '')} (fitted)".strip()
    fitted = "; ".join(f"{f.text} = {v:.6g} {f.unit}".rstrip() for f, v in zip(result.spec.free, result.values))
    note = f"designcalc fit: {fitted} (status {result.status}, targets {targets_file}, seed {result.seed})"
    info["notes"] = (info.get("notes", "") + "\n" + note).strip()
    header = (f"Fitted case written by designcalc fit (status: {result.status}).\n"
              f"Fitted values (SI): {fitted}.\nTargets: {targets_file}; seed {result.seed}.")
    return dumps(doc, header)


__all__ = ["fit_file", "load_targets", "fit_case", "fitted_case_text", "CaseFit", "FitResult", "OUTPUTS"]
