"""The one dispatcher from a case to its result: ``run(case, analysis=None, **options)``.

Every model kind has a default analysis (``sdof-step`` and ``chain``: ``simulate``; ``runup-sdof``:
``runup``; ``rig-sizing``: ``size``) and may have others (``modal`` for ``chain`` and
``sdof-step``). :data:`ANALYSES` lists them; the command line, sweeps, reports and the public API
(:func:`designcalc.run`) all go through :func:`run`, never through each other.

To add an analysis, write ``compute(case, **options) -> core result``, a :class:`Result` subclass
that turns it into documents (:mod:`designcalc.app.results`), and register both in
:data:`ANALYSES` (``docs/architecture.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from ..errors import InputError, OutOfProportionError
from .results import (ChainResult, ModalResult, Result, RunupResult, SizingResult, StartupResult, StepResult,
                      runup_row)


#: model kind -> the methods of its ``simulate`` analysis (``--method``; default: the case's
#: ``[simulation] solver``) and what each is
SIMULATE_METHODS = {
    "sdof-step": {"exact": "piecewise closed-form solution", "reference": "event-located ODE integration",
                  "regularized": "Krak 2016, Eq. 19"},
    "chain": {"exact": "matrix-exponential fast path: exact between events, no energy balance, polynomial "
                       "inputs only", "reference": "event-located DOP853 with the energy balance"},
}


def check_method(case, method: str | None) -> None:
    """Refuse a ``simulate`` method that does not apply to the case (:data:`SIMULATE_METHODS`; a
    chain's ``exact`` needs polynomial inputs), naming ``--method``; called before anything is
    computed or written."""
    if method is None or case.info.model not in SIMULATE_METHODS:
        return
    kind = case.info.model
    allowed = SIMULATE_METHODS[kind]
    if method not in allowed:
        others = "; ".join(f"{k} cases take {' | '.join(v)}" for k, v in SIMULATE_METHODS.items() if k != kind)
        raise InputError("--method", method, f"a {kind} case takes --method {' | '.join(allowed)}, or none "
                                             f"(the case's [simulation] solver); {others}")
    if kind == "chain" and method == "exact" and not case.model.polynomial_inputs:
        raise InputError("--method", method, "the chain's exact fast path (matrix exponential) needs polynomial "
                                             "inputs; a driven inertia with a firing fluctuation needs "
                                             "--method reference (DOP853), or omit --method")


def out_of_proportion(case) -> InputError:
    """The refusal of a single-inertia case whose stiffest damper segment has a natural period
    below the resolution of the record (the exact solver's :class:`OutOfProportionError`), naming
    the case file, the field that puts it out of proportion, its value and the range that keeps the
    period at or above the resolution.

    The stiffest segment k = max(|dT_K/dθ| + |dH/dθ|) [N·m/rad] and J [kg·m²] have the period
    P = 2π √(J/k) [s]; the resolution is the sample step τ_s (and, for velocity-dependent friction,
    t_end / :data:`designcalc.sdof.exact.MAX_PERIODS`). P ≥ resolution needs J ≥ k (res/2π)², or an
    elastic curve softer by J/(k (res/2π)²) (``damper.elastic_scale``: named when the scale is not 1
    and the unscaled curve would keep P ≥ resolution). The range is sufficient: the solver resolves
    periods down to about a tenth of it."""
    import math

    import numpy as np

    from ..sdof.exact import MAX_PERIODS

    model, sim = case.model, case.validated.simulation
    seg = model.damper.segments
    k = float(np.max(np.abs(seg.tk_k) + np.abs(seg.h_k)))
    inertia = float(model.inertia)
    resolution = float(sim.sample_period)
    if getattr(model, "velocity_dependent", False):
        resolution = max(resolution, float(sim.duration) / MAX_PERIODS)
    period = 2.0 * math.pi * math.sqrt(inertia / k)
    j_min = k * (resolution / (2.0 * math.pi)) ** 2
    why = (f"the stiffest damper stage ({k:.4g} N·m/rad) and J = {inertia:.4g} kg·m² have a natural period "
           f"2π√(J/k) = {period:.3g} s, below the record's resolution {resolution:.3g} s")
    scale = float(case.validated.damper.elastic_scale)
    source = str(case.path) if case.path else None
    if scale != 1.0 and inertia >= j_min / scale:
        raw = case.document.get("damper", {}).get("elastic_scale", scale)
        return InputError("damper.elastic_scale", raw, f"{why}; allowed: at most about {scale * inertia / j_min:.3g} "
                          "for this inertia", source)
    raw = case.document.get("inertia", {}).get("J", inertia)
    return InputError("inertia.J", raw, f"{why}; allowed: at least {j_min:.3g} kg·m² for this damper and record "
                      "(or a softer damper)", source)


def _simulate_step(case, method: str | None = None):
    from ..sdof.response import run_step_response

    sim = case.validated.simulation
    check_method(case, method)
    try:
        return run_step_response(case.model, sim.duration, sim.sample_period, method or sim.solver,
                                 sim.displacement_regularization, sim.velocity_regularization)
    except OutOfProportionError:
        raise out_of_proportion(case) from None


def _step_summary(case):
    sim = case.validated.simulation
    if sim.solver != "exact":
        return None
    from ..sdof.response import step_summary

    try:
        return step_summary(case.model, sim.duration, sim.sample_period)
    except OutOfProportionError:
        raise out_of_proportion(case) from None


def _simulate_chain(case, method: str | None = None):
    from ..chain.solver import simulate_chain

    sim = case.validated.simulation
    check_method(case, method)
    solver = {"reference": "DOP853", "exact": "expm", None: sim.solver}[method]
    return simulate_chain(case.model, sim.duration, sim.sample_period, rtol=sim.rtol, atol=sim.atol,
                          method=solver, max_events=sim.max_events)


def _runup(case, method: str = "fast"):
    from ..runup.analysis import analyse_runup

    if method not in ("fast", "reference"):
        raise InputError("--method", method, "must be fast or reference")
    return analyse_runup(case.model, method=method)


def _startup(case, method: str = "fast"):
    """The dimensional run-up of a chain start-up case (Li 2015, Eq. 7; :mod:`designcalc.runup.startup`):
    ``fast`` runs the case's solver (the exact fast path when its inputs allow), ``reference`` DOP853."""
    from ..runup.startup import analyse_startup

    if method not in ("fast", "reference"):
        raise InputError("--method", method, "must be fast or reference")
    sim = case.validated.simulation
    solver = "DOP853" if method == "reference" else sim.solver
    return analyse_startup(case.model, sim.duration, sim.sample_period, method=solver, rtol=sim.rtol,
                           atol=sim.atol, max_events=sim.max_events)


def _has_startup_drive(case) -> InputError | None:
    """The run-up of a chain needs a start-up drive: a driven flywheel with a firing order driving a
    clutch damper (:func:`designcalc.runup.startup.find_drive`, whose refusal names the field)."""
    from ..runup.startup import find_drive

    try:
        find_drive(case.model)
    except InputError as exc:
        return exc
    return None


def _runup_rows(cases: list) -> list:
    from ..runup.analysis import analyse_many

    return [doc if isinstance(doc, BaseException) else runup_row(doc)
            for doc in analyse_many([c.model for c in cases])]


def _size(case):
    from ..sizing.design import design_rig

    return design_rig(case.model)


def _size_step(case):
    """The rig of an ``sdof-step`` case's ``[rig]`` table, with the case's ``[damper]``."""
    from ..files.cases.sdof import step_rig_problem
    from ..sizing.design import design_rig

    return design_rig(step_rig_problem(case.validated, case.model.damper))


def _has_rig(case) -> InputError | None:
    if getattr(case.validated, "rig", None) is None:
        return InputError("rig", None, "the 'size' analysis needs a [rig] table (the sizing inputs, "
                          "docs/sizing.md) in an sdof-step case", str(case.path or ""))
    return None


def _modal(case):
    from ..chain.modal import analyse_model

    return analyse_model(case.model)


@dataclass(frozen=True)
class Analysis:
    """One analysis: its name, the model kinds it applies to, the core computation and the
    :class:`Result` class of each model kind."""

    name: str
    compute: dict[str, Callable[..., Any]]
    result: dict[str, type[Result]]
    description: str
    #: model kind -> a function computing the analysis' output without its time series (what the
    #: metrics document and the sweep row need; None when it cannot for this case):
    #: ``run(case, name, summary=True)``
    summary: dict[str, Callable[..., Any]] = field(default_factory=dict)
    #: model kind -> a function computing the rows of a list of cases at once (one compiled batch
    #: call), each the row of :attr:`row` or an exception; kinds not listed are done case by case
    batch: dict[str, Callable[[list], list]] = field(default_factory=dict)
    #: model kind -> a check of the case (None when the analysis applies, else the InputError to
    #: raise), for kinds where the analysis needs more than the model kind (``size`` of an
    #: ``sdof-step`` case: its ``[rig]``; ``runup`` of a ``chain``: a start-up drive)
    requires: dict[str, Callable[[Any], InputError | None]] = field(default_factory=dict)

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(self.compute)

    def refusal(self, case) -> InputError | None:
        """Why the analysis does not apply to this case (its model kind, what it needs of the case),
        or None when it does: the one check of the application layer, the CLI and the report."""
        kind = case.info.model
        if kind not in self.compute:
            return InputError("case.model", kind, f"the '{self.name}' analysis needs a case with model = "
                              + " or ".join(f'"{k}"' for k in self.kinds))
        if kind in self.requires:
            return self.requires[kind](case)
        return None

    def applies(self, case) -> bool:
        """True when the analysis applies to this case (:meth:`refusal` is None)."""
        return self.refusal(case) is None


#: analysis name -> Analysis
ANALYSES: dict[str, Analysis] = {
    "simulate": Analysis("simulate", {"sdof-step": _simulate_step, "chain": _simulate_chain},
                         {"sdof-step": StepResult, "chain": ChainResult},
                         "time series, events and metrics of a step response or a chain",
                         summary={"sdof-step": _step_summary}),
    "runup": Analysis("runup", {"runup-sdof": _runup, "chain": _startup},
                      {"runup-sdof": RunupResult, "chain": StartupResult},
                      "run-up transient, envelope, Emax/Omega_p and the formula (dimensionless model, or a "
                      "chain start-up in engineering units through Li 2015, Eq. 7)",
                      batch={"runup-sdof": _runup_rows}, requires={"chain": _has_startup_drive}),
    "size": Analysis("size", {"rig-sizing": _size, "sdof-step": _size_step},
                     {"rig-sizing": SizingResult, "sdof-step": SizingResult},
                     "symbolic rig sizing and its design checks", requires={"sdof-step": _has_rig}),
    "modal": Analysis("modal", {"chain": _modal, "sdof-step": _modal},
                      {"chain": ModalResult, "sdof-step": ModalResult},
                      "linearized modes per clutch-damper stage"),
}

#: model kind -> its default analysis
DEFAULT_ANALYSIS = {"sdof-step": "simulate", "chain": "simulate", "runup-sdof": "runup", "rig-sizing": "size"}


def analyses_for(kind: str) -> list[str]:
    """Names of the analyses that apply to a model kind (the default first)."""
    names = [n for n, a in ANALYSES.items() if kind in a.kinds]
    default = DEFAULT_ANALYSIS.get(kind)
    return sorted(names, key=lambda n: n != default)


def run(case, analysis: str | None = None, summary: bool = False, **options) -> Result:
    """Run an analysis of a case and return its :class:`~designcalc.app.results.Result`.

    Parameters
    ----------
    case : designcalc.files.cases.Case
        A loaded case (:func:`designcalc.load_case`).
    analysis : str, optional
        ``"simulate"``, ``"runup"``, ``"size"`` or ``"modal"``; default: the model kind's own
        (:data:`DEFAULT_ANALYSIS`).
    summary : bool
        Compute only what the metrics document and the sweep row need (no time series) where the
        analysis has such a path (the exact step solver); the result's ``metrics`` and
        ``sweep_row()`` are those of the full result, its time-series methods are absent.
    **options
        Options of the analysis: ``method`` for ``simulate`` (``exact``, ``reference``,
        ``regularized`` for a single-inertia case; ``exact``, ``reference`` for a chain) and for
        ``runup`` (``fast``, ``reference``).

    Raises
    ------
    InputError
        The analysis does not apply to the case's model kind, or an option is not allowed.
    """
    kind = case.info.model
    name = analysis or DEFAULT_ANALYSIS.get(kind)
    if name not in ANALYSES:
        raise InputError("analysis", name, f"must be one of {sorted(ANALYSES)}")
    spec = ANALYSES[name]
    if (refused := spec.refusal(case)) is not None:
        raise refused
    options = {k: v for k, v in options.items() if v is not None}
    output = None
    if summary and not options and kind in spec.summary:
        output = spec.summary[kind](case)
    if output is None:
        output = spec.compute[kind](case, **options)
    return spec.result[kind](case=case, analysis=name, output=output)


def _sweep_analysis(kind: str) -> Analysis:
    if kind not in DEFAULT_ANALYSIS:
        raise InputError("case.model", kind, f"sweeps are available for the models {sorted(DEFAULT_ANALYSIS)}")
    return ANALYSES[DEFAULT_ANALYSIS[kind]]


def sweep_row(case) -> dict:
    """The sweep row of a case: the scalar metrics of its default analysis,
    ``run(case, summary=True).sweep_row()`` (the exact step solver without time series: about a
    third of the cost of the full result, the same row)."""
    _sweep_analysis(case.info.model)
    return run(case, summary=True).sweep_row()


def has_batch(kind: str) -> bool:
    """Whether the default analysis of a model kind computes many sweep rows in one batch call."""
    return kind in _sweep_analysis(kind).batch


def sweep_rows(cases: list) -> list:
    """:func:`sweep_row` of each case, in order, with the exception in place of the row of a case
    that fails (the others are still computed). Cases of a model kind with a batch path go through
    it together (one compiled call); the others one by one."""
    out: list = [None] * len(cases)
    groups: dict[str, list[int]] = {}
    for i, case in enumerate(cases):
        groups.setdefault(case.info.model, []).append(i)
    for kind, idx in groups.items():
        batch = _sweep_analysis(kind).batch.get(kind)
        if batch is not None and len(idx) > 1:
            try:
                for i, row in zip(idx, batch([cases[i] for i in idx])):
                    out[i] = row
                continue
            except Exception:  # isolate the failing case: fall back to one by one
                pass
        for i in idx:
            try:
                out[i] = sweep_row(cases[i])
            except Exception as exc:
                out[i] = exc
    return out


def sweep_units(kind: str) -> dict:
    """SI unit of each sweep column of a model kind's default analysis
    (:attr:`designcalc.app.results.Result.SWEEP_UNITS`)."""
    return dict(_sweep_analysis(kind).result[kind].SWEEP_UNITS)
