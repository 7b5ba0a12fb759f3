"""Diagnosis of a case against measured files: read the runs, diagnose, assemble the document.

Shared by ``designcalc diagnose`` (:mod:`designcalc.cli.diagnose`) and the report's diagnosis
section (``designcalc report CASE --measured FILE.csv``, :mod:`designcalc.diagnosis_report`), so
both give the same cause, parameters and numbers for the same inputs.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError


@dataclass(frozen=True)
class CaseDiagnosis:
    """A diagnosis with its ``diagnosis.json`` document and the extended case text (or None)."""

    result: object  # DiagnosisResult
    document: dict
    extended_case: str | None
    files: tuple[str, ...]


def check_model(case) -> None:
    """Refuse a case whose model the diagnosis does not support (only ``sdof-step``)."""
    from ..sdof import SdofStepModel

    if not isinstance(case.model, SdofStepModel):
        raise InputError("case.model", case.info.model, "diagnose supports the sdof-step model")


def read_runs(case, files, geometry=None) -> list:
    """Read the measured files of ``case``'s rig (:func:`designcalc.measured.read_measured`, with
    the case's natural period and initial angle for the checks). Bad data raises
    :class:`~designcalc.errors.InputError` naming the file."""
    from ..measured import read_measured
    from .simulate import natural_period

    check_model(case)
    theta0, _ = case.model.initial_state()
    tau_n = natural_period(case.model, theta0)
    runs = []
    for f in files:
        try:
            runs.append(read_measured(f, natural_period=tau_n, initial_angle=theta0, geometry=geometry))
        except InputError as exc:
            raise (exc if exc.source else exc.with_source(str(f))) from None
    return runs


def diagnose_case(case, files, *, signal: str = "auto", holdout: str = "auto", train_fraction: float = 0.6,
                  starts: int = 2, geometry=None, runs=None) -> CaseDiagnosis:
    """Run the diagnosis of ``case`` on the measured ``files`` (see ``docs/diagnosis.md``);
    ``runs`` are the files already read by :func:`read_runs` (else they are read here)."""
    from .. import __version__
    from .casewrite import extended_case_text
    from .core import run_diagnosis

    files = [str(f) for f in files]
    if runs is None:
        runs = read_runs(case, files, geometry)
    if signal != "auto":
        for r in runs:
            if signal not in r.measured:
                raise InputError("--signal", signal, f"{r.source} has no measured {signal} column")
    hs = float(case.validated.damper.hysteresis_scale)
    result = run_diagnosis(case.model, runs, signal=signal, holdout=holdout, train_fraction=train_fraction,
                           n_starts=starts, hysteresis_scale=hs)
    doc = {"case_id": case.id, "case_sha256": case.sha256, "designcalc_version": __version__}
    doc.update(result.to_json())
    text = None
    if result.cause != "none":
        text = extended_case_text(case.document, result.case_patch(), result.cause, result.parameters(),
                                  list(files))
    doc["extended_case"] = "extended_case.toml" if text is not None else None
    return CaseDiagnosis(result=result, document=doc, extended_case=text, files=tuple(files))
