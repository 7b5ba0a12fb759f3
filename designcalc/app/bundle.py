"""The results bundle of a case: everything its report shows, computed by one call before rendering.

:func:`compute` runs each analysis the report shows once (:func:`designcalc.app.run`: the step
response, the rig sizing, the modal analysis, the run-up, as they apply to the case), derives what
the sections show beyond the results once (the initial state as simulated, the damper curves, the step
response's equations with their citations and its operating-point checks:
:mod:`.damper`, :mod:`.step_report`; the modal, run-up, start-up and sizing data:
:mod:`.report_data`), diagnoses the measured records given (:mod:`.diagnose`) and holds the
documents of other verbs given to the report (``fit.json``, the tolerance study's
``summary.json`` and its regime map). The report renders a :class:`ReportBundle` and computes
nothing (:mod:`designcalc.report`, ``docs/architecture.md``); the command line's headline reads its
results; from Python::

    from designcalc import load_case, run_all
    bundle = run_all(load_case("cases/krak2016-single.toml"))
    bundle.results["simulate"].metrics["t_ss_ni"]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping

from .analyses import ANALYSES, run

#: the parts of a bundle in the order :func:`compute` makes them (its ``progress`` labels)
PARTS = ("simulate", "size", "modal", "runup", "diagnosis", "metrics diagnosis")


@dataclass(frozen=True)
class ReportBundle:
    """Everything a case's report shows (:func:`compute`); None (or empty) where a part does not apply.

    Attributes
    ----------
    case : designcalc.files.cases.Case
        The case.
    options : Mapping
        The report options it was computed with (see :func:`compute`).
    results : Mapping[str, Result]
        analysis name -> :class:`~designcalc.app.results.Result` of each analysis the report shows.
    damper : designcalc.app.damper.DamperReport or None
        The clutch damper of the case's model (``.damper``): curves, stages, operating points.
    step : designcalc.app.step_report.StepReport or None
        What the report shows of an ``sdof-step`` response beyond its result.
    sizing, modal, runup, startup : dict or None
        Report data of the rig sizing, the modal analysis of a chain, the run-up of a
        ``runup-sdof`` case and the start-up of a chain (:mod:`designcalc.app.report_data`).
    diagnosis : designcalc.app.diagnose.CaseDiagnosis or None
        The diagnosis against the measured records (option ``measured``).
    metrics_diagnoses : tuple of (str, MetricCaseDiagnosis)
        Per measured-metrics file (option ``measured_metrics``), its diagnosis.
    fit, uncertainty : dict or None
        The ``fit.json`` of ``designcalc fit`` and the ``summary.json`` of ``designcalc uncertainty``.
    uncertainty_map : RegimeMap, str or None
        The regime map of the tolerance study, or why there is none.
    """

    case: Any
    options: Mapping = field(default_factory=dict)
    results: Mapping = field(default_factory=dict)
    damper: Any = None
    step: Any = None
    sizing: dict | None = None
    modal: dict | None = None
    runup: dict | None = None
    startup: dict | None = None
    diagnosis: Any = None
    metrics_diagnoses: tuple = ()
    fit: dict | None = None
    uncertainty: dict | None = None
    uncertainty_map: Any = None


def shown_analyses(case) -> tuple[str, ...]:
    """The analyses the report of ``case`` shows, as they apply to it (:meth:`Analysis.applies`):
    the step response of an ``sdof-step`` case, the sizing of a ``rig-sizing`` case or of an
    ``sdof-step`` case with ``[rig]``, the modal analysis of a chain and the run-up of a
    ``runup-sdof`` case or of a chain with a start-up drive."""
    kind = case.info.model
    wanted = {"simulate": kind == "sdof-step", "size": True, "modal": kind == "chain",
              "runup": kind in ("runup-sdof", "chain")}
    return tuple(name for name, shown in wanted.items() if shown and ANALYSES[name].applies(case))


def compute(case, options: Mapping | None = None, progress: Callable | None = None) -> ReportBundle:
    """The :class:`ReportBundle` of ``case``: every analysis, derived quantity and document its
    report shows, each computed once.

    Parameters
    ----------
    case : designcalc.files.cases.Case
        The case (:func:`designcalc.app.load_case`).
    options : Mapping, optional
        Report options, as ``designcalc report`` takes them: ``measured``, the measured runs to
        diagnose (:class:`designcalc.signals.measurement.Measurement` objects already read:
        :func:`designcalc.app.diagnose.read_runs`); ``diagnosis``, the keyword arguments of
        :func:`designcalc.app.diagnose.diagnose_case` (the record options of ``designcalc
        diagnose``; default: its defaults); ``measured_metrics``, measured-metrics files to diagnose
        from published metrics, with ``measured_metrics_specs`` the files already read
        (:func:`designcalc.app.diagnose.read_metrics_file`); ``fit``, the ``fit.json`` document of
        ``designcalc fit``; ``uncertainty``, the ``summary.json`` document of ``designcalc
        uncertainty``, with ``uncertainty_map`` its regime map.
    progress : callable, optional
        ``progress(done, total, label)`` before each part of :data:`PARTS` is computed.

    Returns
    -------
    ReportBundle
    """
    from .damper import damper_report_data
    from .report_data import modal_report_data, runup_report_data, sizing_report_data, startup_report_data

    options = dict(options or {})

    def step(k: int) -> None:
        if progress is not None:
            progress(k, len(PARTS), PARTS[k])

    results = {}
    for name in shown_analyses(case):
        step(PARTS.index(name))
        results[name] = run(case, name)
    model, kind = case.model, case.info.model
    step_data = operating = None
    if "simulate" in results:
        from .step_report import step_report_data

        sim = results["simulate"].output
        # the state the simulation started from (θ_o: the static equilibrium under T_o it solved)
        initial_state = (sim.metrics.theta_initial, float(model.initial_velocity))
        step_data = step_report_data(case, sim, initial_state)
        operating = [(initial_state[0], model.excitation.initial_torque, "initial (θ_o, T_o)"),
                     (sim.metrics.theta_final, model.excitation.final_torque, "final (θ_f, T_f)")]
    damper = _damper_of(model)
    sizing = None
    if "size" in results:
        design = results["size"].output
        sizing = sizing_report_data(design.problem, design=design)
    modal = modal_report_data(model, states=results["modal"].output) if "modal" in results else None
    runup = startup = None
    if "runup" in results:
        if kind == "runup-sdof":
            runup = runup_report_data(model, analysis=results["runup"].output)
        else:
            startup = startup_report_data(results["runup"].output)
    diagnosis = None
    if options.get("measured") is not None and kind in ("sdof-step", "chain"):
        from .diagnose import diagnose_case

        step(PARTS.index("diagnosis"))
        runs = list(options["measured"])
        diagnosis = diagnose_case(case, [r.source for r in runs], runs=runs, **options.get("diagnosis", {}))
    metrics = ()
    files = options.get("measured_metrics")
    if files:
        from .diagnose import diagnose_metrics_case

        step(PARTS.index("metrics diagnosis"))
        specs = options.get("measured_metrics_specs") or [None] * len(files)
        metrics = tuple((path, diagnose_metrics_case(case, path, spec=spec)) for path, spec in zip(files, specs))
    return ReportBundle(
        case=case, options=MappingProxyType(options), results=MappingProxyType(results),
        damper=None if damper is None else damper_report_data(damper, operating or ()),
        step=step_data, sizing=sizing, modal=modal, runup=runup, startup=startup, diagnosis=diagnosis,
        metrics_diagnoses=metrics, fit=options.get("fit"), uncertainty=options.get("uncertainty"),
        uncertainty_map=options.get("uncertainty_map"))


def _damper_of(model):
    """The clutch damper of a model (its ``.damper``), or None."""
    from ..elements.damper import ClutchDamper

    damper = getattr(model, "damper", None)
    return damper if isinstance(damper, ClutchDamper) else None
