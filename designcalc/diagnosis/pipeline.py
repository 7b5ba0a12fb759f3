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
    """Refuse a case whose model the diagnosis does not support (``sdof-step`` and ``chain``
    step-response rigs are supported)."""
    diagnosis_model(case)


def diagnosis_model(case, inertia: str | None = None):
    """The model the diagnosis fits: the case's :class:`~designcalc.sdof.SdofStepModel`, or a
    chain case as a :class:`~.chainrig.ChainRig` measured on ``inertia`` (default: the inertia
    carrying the applied torque)."""
    from ..chain.model import ChainModel
    from ..sdof import SdofStepModel
    from .chainrig import ChainRig

    if isinstance(case.model, SdofStepModel):
        if inertia is not None:
            raise InputError("--inertia", inertia, "only a chain case has several inertias to choose from")
        return case.model
    if isinstance(case.model, ChainModel):
        return ChainRig.from_chain(case.model, inertia)
    raise InputError("case.model", case.info.model, "diagnose supports the sdof-step and chain models")


def case_values(case, model) -> tuple[float, float]:
    """The case's own hysteresis scale [-] and (chain) clutch coulomb_torque [N·m], which the
    extended case multiplies or adds to."""
    from .chainrig import ChainRig

    if isinstance(model, ChainRig):
        entry = next(c for c in case.validated.couplings if c.name == model.clutch)
        return float(entry.damper.hysteresis_scale), float(entry.coulomb_torque or 0.0)
    return float(case.validated.damper.hysteresis_scale), 0.0


def read_runs(case, files, geometry=None, inertia: str | None = None) -> list:
    """Read the measured files of ``case``'s rig (:func:`designcalc.measured.read_measured`, with
    the case's natural period and initial angle for the checks). Bad data raises
    :class:`~designcalc.errors.InputError` naming the file."""
    from ..measured import read_measured
    from .simulate import natural_period

    from .chainrig import ChainRig

    model = diagnosis_model(case, inertia)
    theta0, _ = model.initial_state()  # of the measured inertia
    tau_n = natural_period(model, model.initial_angle if isinstance(model, ChainRig) else theta0)
    runs = []
    for f in files:
        try:
            runs.append(read_measured(f, natural_period=tau_n, initial_angle=theta0, geometry=geometry))
        except InputError as exc:
            raise (exc if exc.source else exc.with_source(str(f))) from None
    return runs


def diagnose_case(case, files, *, signal: str = "auto", holdout: str = "auto", train_fraction: float = 0.6,
                  starts: int = 2, geometry=None, runs=None, inertia: str | None = None) -> CaseDiagnosis:
    """Run the diagnosis of ``case`` on the measured ``files`` (see ``docs/diagnosis.md``);
    ``runs`` are the files already read by :func:`read_runs` (else they are read here);
    ``inertia`` names the measured inertia of a chain case."""
    from .. import __version__
    from .casewrite import extended_case_text
    from .core import run_diagnosis

    files = [str(f) for f in files]
    model = diagnosis_model(case, inertia)
    if runs is None:
        runs = read_runs(case, files, geometry, inertia)
    if signal != "auto":
        for r in runs:
            if signal not in r.measured:
                raise InputError("--signal", signal, f"{r.source} has no measured {signal} column")
    hs, tc = case_values(case, model)
    result = run_diagnosis(model, runs, signal=signal, holdout=holdout, train_fraction=train_fraction,
                           n_starts=starts, hysteresis_scale=hs, coulomb_torque=tc)
    doc = {"case_id": case.id, "case_sha256": case.sha256, "designcalc_version": __version__}
    doc.update(result.to_json())
    text = None
    if result.cause != "none":
        text = extended_case_text(case.document, result.case_patch(), result.cause, result.parameters(),
                                  list(files))
    doc["extended_case"] = "extended_case.toml" if text is not None else None
    return CaseDiagnosis(result=result, document=doc, extended_case=text, files=tuple(files))
