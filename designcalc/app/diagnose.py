"""Diagnosis of a case against measured files: read the runs, diagnose, assemble the document.

Shared by ``designcalc diagnose`` (:mod:`designcalc.cli.diagnose`) and the report's diagnosis
section (``designcalc report CASE --measured FILE.csv``, :mod:`designcalc.report.sections.diagnosis`),
so both give the same cause, parameters and numbers for the same inputs. The extended case is
the nominal case file with the winning mechanism written in the case format
(:func:`extended_case_text`).
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..files.toml import dumps


@dataclass(frozen=True)
class CaseDiagnosis:
    """A diagnosis of a case with its ``diagnosis.json`` document and the extended case text (or
    None when no cause is named)."""

    case: object  # designcalc.files.cases.Case
    result: object  # designcalc.diagnosis.core.DiagnosisResult
    document: dict
    extended_case: str | None
    files: tuple[str, ...]
    views: tuple["RunView", ...]  # per measured run, what the pages compare (:func:`run_views`)
    record_lines: tuple[str, ...]  # per record diagnosed alone, its line (:func:`record_line`)
    equations: tuple[tuple[str, str, str, str, str], ...]  # (cause, *mechanism_equation(cause)) per named cause


@dataclass(frozen=True)
class RunView:
    """One measured run of a diagnosis as the pages compare it: the metrics of the record and of the
    baseline and extended models, the models' taken through the record's own differentiation
    (:func:`designcalc.diagnosis.discrepancy.as_measured_signature`), and the P-P of normalized θ̈
    that the record's noise gives alone (:func:`designcalc.diagnosis.discrepancy.p2p_noise`)."""

    measured: object  # designcalc.sdof.metrics.StepMetrics
    baseline: object
    extended: object
    noise_p2p: float
    baseline_residual: object  # ndarray: baseline minus measured fit signal on the model's samples
    extended_residual: object  # ndarray: extended minus measured (None when no cause is named)


def run_views(result) -> tuple[RunView, ...]:
    """The :class:`RunView` of each measured run of a diagnosis result."""
    from ..diagnosis.discrepancy import as_measured_signature, p2p_noise

    sig = result.problem.signal
    views = []
    for i, run in enumerate(result.problem.runs):
        b, e = result.baseline.sims[i], result.extended.sims[i]
        measured_on_model = run.measurement.signal(sig)[run.index[: len(b.t)]]
        views.append(RunView(result.measured[i].metrics, as_measured_signature(run, b).metrics,
                             as_measured_signature(run, e).metrics, float(p2p_noise(run, result.measured[i])),
                             b.signal(sig) - measured_on_model,
                             None if result.cause == "none" else e.signal(sig) - measured_on_model))
    return tuple(views)


def mechanism_equation(cause: str) -> tuple[str, str, str, str]:
    """(LaTeX, description, citation, status of equations.md) of a mechanism's equation as the
    extended model uses it, from the mechanism registry (:mod:`designcalc.diagnosis.mechanisms`)."""
    from ..diagnosis import mechanisms as mech

    m = mech.mechanism(cause)
    return m.equation, m.description, m.citation, m.status


def diagnosis_model(case, inertia: str | None = None):
    """The model the diagnosis fits: the case's :class:`~designcalc.sdof.model.SdofStepModel`, or a
    chain case as a :class:`~.chainrig.ChainRig` measured on ``inertia`` (default: the inertia
    carrying the applied torque)."""
    from ..chain.model import ChainModel
    from ..sdof.model import SdofStepModel
    from ..diagnosis.chainrig import ChainRig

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
    from ..diagnosis.chainrig import ChainRig

    if isinstance(model, ChainRig):
        entry = next(c for c in case.validated.couplings if c.name == model.clutch)
        return float(entry.damper.hysteresis_scale), float(entry.coulomb_torque or 0.0)
    return float(case.validated.damper.hysteresis_scale), 0.0


def read_runs(case, files, geometry=None, inertia: str | None = None, channels: dict | None = None) -> list:
    """Read the measured files of ``case``'s rig (:func:`designcalc.files.measured.read_measured`, with
    the case's natural period and initial angle for the checks; ``channels`` maps recognised names to
    the files' channel names, ``{"omega": "ArmVelocity"}``). Bad data raises
    :class:`~designcalc.errors.InputError` naming the file.

    Each record's acquisition chain is the case's ``[measurement]`` table merged with the record's
    sidecar ``RUN.meta.toml`` (:mod:`designcalc.files.acquisition`), attached to the run
    (``Measurement.acquisition``; None without any metadata) after the Nyquist check of every
    butterworth cutoff against the record's sample period (the torque's own). A ``u_dot`` record is
    converted with the vibrometer geometry of its sidecar, else ``geometry`` (``--vibrometer``),
    else the case's ``[measurement.vibrometer]``."""
    import dataclasses

    from ..files.acquisition import check_rates, describe, record_acquisition, sidecar_path
    from ..files.measured import read_measured
    from ..diagnosis.simulate import natural_period

    from ..diagnosis.chainrig import ChainRig

    model = diagnosis_model(case, inertia)
    theta0, _ = model.initial_state()  # of the measured inertia
    tau_n = natural_period(model, model.initial_angle if isinstance(model, ChainRig) else theta0)
    case_table = getattr(case, "measurement", None)
    case_source = str(case.path) if getattr(case, "path", None) is not None else "case"
    runs = []
    for f in files:
        acq, side = record_acquisition(f, case_table, case_source)
        geo = geometry
        if acq is not None and acq.vibrometer is not None and (
                geometry is None or (side is not None and side.vibrometer is not None)):
            geo = geometry_of(acq.vibrometer, model)
        try:
            run = read_measured(f, natural_period=tau_n, initial_angle=theta0, geometry=geo,
                                channels=channels)
        except InputError as exc:
            raise (exc if exc.source else exc.with_source(str(f))) from None
        _check_motion(run)
        _check_torque(run, model)
        if run.acquisition is not None:  # the file's own channel metadata, between the case's and the sidecar's
            acq, side = record_acquisition(f, case_table, case_source, embedded=run.acquisition)
        if acq is not None:
            sidecar = str(sidecar_path(f))
            embedded = run.acquisition.channels if run.acquisition is not None else {}
            origins = {name: (sidecar if side is not None and name in side.channels else
                              str(f) if name in embedded else case_source) for name in acq.channels}
            check_rates(acq, run.sample_period, _torque_period(run), run.source, origins)
            warnings = run.warnings
            if side is not None and not side.empty:
                warnings += (f"acquisition chain from {sidecar_path(f).name}: {describe(side)}",)
            run = dataclasses.replace(run, acquisition=acq, warnings=warnings)
        runs.append(run)
    return runs


def _torque_period(run) -> float | None:
    """The median sample step of the torque channel's own time base [s], or None without a torque."""
    import numpy as np

    t = run.torque_t
    if t is None or len(t) < 2:
        return None
    return float(np.median(np.diff(t)))


#: a measured signal whose swing is below this [rad, rad/s, rad/s²] does not move (no
#: instrument resolves 1e-12 rad)
MOTION_FLOOR = 1e-12


def _check_motion(run) -> None:
    """Refuse a record in which nothing moves: it carries no information about the dynamics (and
    no noise to weigh the residuals by)."""
    import numpy as np

    for name in run.measured:
        y = run.signal(name)
        if float(np.ptp(y)) > max(1e-12 * float(np.max(np.abs(y))), MOTION_FLOOR):
            return
    names = " and ".join(run.measured)
    raise InputError(run.measured[0], run.source, f"the record shows no motion ({names} constant over the "
                     f"whole record, or swinging by less than {MOTION_FLOOR:g} SI): there is nothing to diagnose",
                     run.source)


def _check_torque(run, model) -> None:
    """Refuse a measured torque that would twist the damper by more than half a turn at rest (a
    column in the wrong unit, or not a torque)."""
    from ..elements.damper import MAX_ANGLE
    from ..sdof.model import static_equilibrium

    if run.torque is None:
        return
    for torque in (float(min(run.torque)), float(max(run.torque))):
        try:
            angle = static_equilibrium(model.damper, torque)
        except InputError:
            continue
        if abs(angle) > MAX_ANGLE:
            raise InputError("torque", torque, f"would twist the damper to {angle:.3g} rad at rest, beyond "
                             f"±{MAX_ANGLE:.4g} rad (half a turn): not a torque of this rig in N·m", run.source)


def diagnose_case(case, files, *, signal: str = "auto", holdout: str = "auto", train_fraction: float = 0.6,
                  starts: int = 2, geometry=None, runs=None, inertia: str | None = None,
                  progress=None, per_record: bool = False, jobs: int = 1, dask_scheduler: str | None = None,
                  executor=None, record_progress=None) -> CaseDiagnosis:
    """Run the diagnosis of ``case`` on the measured ``files`` (see ``docs/diagnosis.md``);
    ``runs`` are the files already read by :func:`read_runs` (else they are read here);
    ``inertia`` names the measured inertia of a chain case; ``progress(done, total, label)`` is
    called after each candidate fit.

    With ``per_record`` and several files, each record is also diagnosed alone and compared with
    the joint diagnosis (:func:`per_record_findings`: ``jobs``, ``dask_scheduler``, ``executor``;
    ``record_progress(done, total, label)`` after each record), the document's ``per_record``."""
    from .._version import __version__
    from ..diagnosis.core import run_diagnosis

    files = [str(f) for f in files]
    model = diagnosis_model(case, inertia)
    if runs is None:
        runs = read_runs(case, files, geometry, inertia)
    if signal != "auto":
        for r in runs:
            if signal not in r.measured:
                raise InputError("--signal", signal, f"{r.source} has no measured {signal} column")
    hs, tc = case_values(case, model)
    options = dict(signal=signal, train_fraction=train_fraction, n_starts=starts, hysteresis_scale=hs,
                   coulomb_torque=tc)
    result = run_diagnosis(model, runs, holdout=holdout, progress=progress, **options)
    doc = {"case_id": case.id, "case_sha256": case.sha256, "designcalc_version": __version__}
    doc.update(result.to_json())
    text = None
    if result.cause != "none" or result.extension:
        said = " + ".join(c for c in result.causes if c != "none")
        if result.extension:
            said = " + ".join(filter(None, [said, "data-driven extra torque " + ", ".join(
                e["term"] + (f"[{e['stage']}]" if "stage" in e else "") for e in result.extension)]))
        fitted = dict(result.parameters())
        fitted.update({e["term"] + (f"[{e['stage']}]" if "stage" in e else ""): e for e in result.extension})
        text = extended_case_text(case, result.case_patch(), said, fitted, list(files))
    doc["extended_case"] = "extended_case.toml" if text is not None else None
    if per_record and len(runs) > 1:
        doc["per_record"] = per_record_findings(model, runs, doc, options, jobs=jobs, dask_scheduler=dask_scheduler,
                                                executor=executor, progress=record_progress)
    return CaseDiagnosis(case=case, result=result, document=doc, extended_case=text, files=tuple(files),
                         views=run_views(result), record_lines=tuple(record_line(e) for e in doc.get("per_record") or ()),
                         equations=tuple((c, *mechanism_equation(c)) for c in doc["causes"] if c != "none"))


#: a record's own estimate of a parameter agrees with the joint one within this many combined
#: standard errors, sqrt(se_record² + se_joint²)
CONSISTENCY_SIGMAS = 3.0


def record_jobs(model, n_records: int, cpus: int | None = None) -> int:
    """The default number of local processes diagnosing the records of a campaign one by one
    (``--jobs``): one per record up to the CPU count, but 1 (serial, in this process) on a machine
    with at most 2 CPUs or for a chain rig, whose candidate fits already run in a process per CPU
    (:func:`designcalc.diagnosis.core.run_diagnosis`, ``workers``)."""
    from ..diagnosis.chainrig import ChainRig

    cpus = cpus or os.cpu_count() or 1
    if cpus <= 2 or isinstance(model, ChainRig):
        return 1
    return max(1, min(n_records, cpus))


def diagnose_record(model, run, options: dict, workers: int | None = None, progress=None) -> dict:
    """Diagnose one record alone (the window protocol, the other ``options`` of the joint
    diagnosis: ``signal``, ``train_fraction``, ``n_starts``, ``hysteresis_scale``,
    ``coulomb_torque``) and return its finding as plain data: ``run``, ``cause``, ``causes``,
    ``verdict``, ``gain``, ``gain_excess``, ``parameters`` (the layout of the joint
    ``parameters``, :meth:`~designcalc.diagnosis.core.DiagnosisResult.parameters`) and ``error``
    (None; the message when this record alone cannot be diagnosed, the other keys then empty).

    ``workers``: the processes fitting the candidates (1 inside a worker process of the campaign's
    executor: no nested pools). A module-level function of picklable arguments, so that local
    processes and dask workers can run it."""
    from ..diagnosis.core import run_diagnosis
    from ..errors import DesignCalcError

    name = run.source
    try:
        r = run_diagnosis(model, [run], holdout="window", workers=workers, progress=progress, **options)
    except DesignCalcError as exc:
        return {"run": name, "cause": None, "causes": [], "verdict": None, "gain": None, "gain_excess": None,
                "parameters": {}, "error": " ".join(str(exc).split())}
    return {"run": name, "cause": r.cause, "causes": list(r.causes), "verdict": r.verdict, "gain": float(r.gain),
            "gain_excess": float(r.gain_excess), "parameters": r.parameters(), "error": None}


def consistency(entry: dict, joint: dict) -> dict:
    """Does a record's own finding ``entry`` (:func:`diagnose_record`) agree with the ``joint``
    document: the same causes (in any order; the same stage of a stage-specific parameter) and
    every shared parameter within :data:`CONSISTENCY_SIGMAS` combined standard errors of the joint
    value? ``{"consistent", "deviation", "note"}``: ``deviation`` maps each shared parameter to
    (record − joint)/sqrt(se_record² + se_joint²) [-] (None when a standard error is unknown),
    ``note`` says in words why it does not agree (None when it does)."""
    import math

    from ..diagnosis import words

    if entry.get("error"):
        return {"consistent": False, "deviation": {}, "note": f"this record alone cannot be diagnosed: {entry['error']}"}
    notes, deviation = [], {}
    mine, theirs = entry["causes"], joint["causes"]
    if set(mine) != set(theirs):
        notes.append(f"names {' + '.join(mine)}, the joint diagnosis names {' + '.join(theirs)}")
    for key, p in entry["parameters"].items():
        q = joint["parameters"].get(key)
        if q is None:
            continue
        if p.get("stage") != q.get("stage"):
            notes.append(f"{key} in stage {p.get('stage')}, the joint diagnosis in stage {q.get('stage')}")
        se = math.hypot(p["stderr"], q["stderr"]) if math.isfinite(p["stderr"]) and math.isfinite(q["stderr"]) else 0.0
        if not se > 0:
            deviation[key] = None
            continue
        z = (p["value"] - q["value"]) / se
        deviation[key] = z
        if abs(z) > CONSISTENCY_SIGMAS:
            notes.append(f"{key} = {words.quantity(p['value'], p['stderr'], p['unit'])}, the joint "
                         f"{words.quantity(q['value'], q['stderr'], q['unit'])}: {abs(z):.1f} combined standard "
                         f"errors apart (more than {CONSISTENCY_SIGMAS:g})")
    return {"consistent": not notes, "deviation": deviation, "note": "; ".join(notes) or None}


def per_record_findings(model, runs, joint: dict, options: dict, *, jobs: int = 1, dask_scheduler: str | None = None,
                        executor=None, progress=None) -> list[dict]:
    """Each record of a campaign diagnosed alone (:func:`diagnose_record`) and compared with the
    ``joint`` document (:func:`consistency`): the ``per_record`` list of ``diagnosis.json``, one
    entry per record in input order.

    The records are independent: they run on ``executor(func, tasks, jobs, dask_scheduler)``,
    which yields ``(key, result)`` in completion order (:func:`designcalc.sweep.run_tasks`; None:
    serially in this process), on ``jobs`` local processes or the dask scheduler
    ``dask_scheduler``. In this process a record's candidate fits use the joint fit's workers; in
    a worker process they run serially. The results do not depend on the executor.
    ``progress(done, total, label)`` after each record (in this process also after each candidate
    fit, in the label)."""
    n = len(runs)
    in_process = dask_scheduler is None and jobs == 1
    done = [0]

    def inner(k):
        if progress is None:
            return None
        name = Path(runs[k].source).name
        return lambda d, t, label: progress(done[0], n, f"record {k + 1}/{n} {name}: fit {d}/{t}")

    tasks = ((k, (model, run, options, None if in_process else 1, inner(k) if in_process else None))
             for k, run in enumerate(runs))
    if executor is None:
        if not in_process:
            raise ValueError("parallel records need an executor (designcalc.sweep.run_tasks)")
        results = ((k, diagnose_record(*args)) for k, args in tasks)
    else:
        results = executor(diagnose_record, tasks, jobs, dask_scheduler)
    found: dict = {}
    if progress is not None:
        progress(0, n, f"record 1/{n}")
    for k, entry in results:
        found[k] = entry
        done[0] += 1
        if progress is not None:
            progress(done[0], n, f"record {done[0]}/{n} done: {Path(entry['run']).name}")
    out = []
    for k in range(n):
        entry = dict(found[k])
        error = entry.pop("error")
        entry.update(consistency(dict(entry, error=error), joint))
        entry["error"] = error
        out.append(entry)
    return out


def record_line(entry: dict) -> str:
    """One human line of a record's own finding: ``R2.csv alone: stage_damping (explained;
    stage_damping = 0.000905 s ± 0.33 %, gain 0.81), consistent with the joint diagnosis``."""
    from ..diagnosis import words

    name = Path(entry["run"]).name
    if entry.get("error"):
        return f"{name} alone: not diagnosed ({entry['error']})"
    pars = [f"{k} = {words.quantity(p['value'], p['stderr'], p['unit'])}"
            + (f" (stage {p['stage']})" if "stage" in p else "") for k, p in entry["parameters"].items()]
    detail = "; ".join([entry["verdict"], *pars, f"gain {entry['gain']:.2f}"])
    verdict = "consistent with the joint diagnosis" if entry["consistent"] else \
        f"differs from the joint diagnosis: {entry['note']}"
    return f"{name} alone: {' + '.join(entry['causes'])} ({detail}), {verdict}"


def vibrometer_geometry(text: str | None, model):
    """The rig geometry of a raw ``u_dot`` column from ``--vibrometer 'L_uo,phi_o,phi_f[,theta_f]'``
    (Krak 2016, Eqs. 11–12; units as in case files), or None. Without θ_f it is the static angle
    under T_f (:func:`default_final_angle`)."""
    if text is None:
        return None
    from ..files.units import parse_quantity
    from ..signals.measurement import VibrometerGeometry

    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (3, 4):
        raise InputError("--vibrometer", text, "must be 'L_uo,phi_o,phi_f[,theta_f]', e.g. '0.45 m,12 deg,10 deg'")
    L = parse_quantity(parts[0], "length", "--vibrometer[0]")
    phi_o = parse_quantity(parts[1], "angle", "--vibrometer[1]")
    phi_f = parse_quantity(parts[2], "angle", "--vibrometer[2]")
    if len(parts) == 4:
        theta_f = parse_quantity(parts[3], "angle", "--vibrometer[3]")
    else:
        theta_f = default_final_angle(model)
    return VibrometerGeometry(L, phi_o, phi_f, theta_f)


def default_final_angle(model) -> float:
    """The final damper angle θ_f [rad] of a vibrometer geometry that does not give it: the static
    angle under T_f (Krak 2016, Section 4): of the measured inertia for a chain rig, else from the
    elastic curve of the damper."""
    import numpy as np

    from ..diagnosis.chainrig import ChainRig

    if isinstance(model, ChainRig):  # the measured inertia's static angle under T_f
        return float(model.final_angle)
    d = model.damper
    return float(np.interp(model.excitation.final_torque, d.elastic_torques, d.elastic_angles))


def geometry_of(setup, model):
    """The :class:`~designcalc.signals.measurement.VibrometerGeometry` of a
    :class:`~designcalc.signals.acquisition.VibrometerSetup` (a ``[measurement.vibrometer]``
    table), θ_f by :func:`default_final_angle` when the table does not give it."""
    from ..signals.measurement import VibrometerGeometry

    theta_f = setup.final_angle if setup.final_angle is not None else default_final_angle(model)
    return VibrometerGeometry(setup.laser_radius, setup.initial_arm_angle, setup.final_arm_angle, theta_f)


def _apply(case, doc: dict, text: str, value) -> dict:
    """Write one patch entry (see :meth:`designcalc.diagnosis.core.DiagnosisResult.case_patch`)
    into the document ``doc`` of ``case`` and return the new document."""
    from ..files import paths

    if isinstance(value, dict):  # a new coupling table "couplings.NAME"
        table, _, name = text.partition(".")
        entries = list(doc.get(table, []))
        if any(e.get("name") == name for e in entries):
            raise ValueError(f"coupling {name!r} exists already")
        new = dict(doc)
        new[table] = entries + [dict(value)]
        return new
    key = text.rsplit(".", 1)[-1]
    if text == "extra_torque":  # discovered terms: [[extra_torque]] tables added to the case's own
        new = dict(doc)
        new["extra_torque"] = list(doc.get("extra_torque", [])) + [dict(v) for v in value]
        return new
    if isinstance(value, list):  # a whole field (a list of stage factors)
        doc = paths.set_field(doc, paths.field_location(case, text), value)
    else:
        doc = paths.set_value(doc, paths.resolve(case, text, "extended case"), value,
                              drop=paths.REPLACES.get(key, ()))
    if text.startswith("couplings.") and text.endswith(".damper.stage_damping"):  # a fitted c_s replaces beta
        loc = paths.field_location(case, text)[:2]
        entry = doc[loc[0]][loc[1]]
        entry.pop("beta", None)
        entry.pop("beta_stage", None)
    return doc


def extended_case_text(case, patch: dict, cause: str, parameters: dict, sources) -> str:
    """TOML text of the extended case: the nominal case file with the patch written by parameter
    path (:mod:`designcalc.files.paths`); values in SI (bare numbers), everything else kept. When
    the case gave its damping as ``zeta``, a fitted ``C`` replaces it; a fitted stage damping of a
    chain clutch replaces its ``beta``. The ``[case] id`` gets the suffix ``-extended`` and the
    notes say where the values came from.

    Parameters
    ----------
    case : designcalc.files.cases.Case
        The nominal case.
    patch : dict
        ``{parameter path: value}`` in SI (from :meth:`DiagnosisResult.case_patch`).
    cause : str
        The mechanism name.
    parameters : dict
        Fitted parameters with standard errors (for the header comment).
    sources : list of str
        Measured files.
    """
    doc = copy.deepcopy(case.document)
    for text, value in patch.items():
        doc = _apply(case, doc, text, value)
    case = doc.setdefault("case", {})
    case["id"] = f"{case.get('id', 'case')}-extended"
    case["title"] = f"{case.get('title', '')} (extended: {cause})".strip()
    fitted = "; ".join(f"{k} = {p['value']:.6g} +/- "
                       + (f"{p['stderr']:.2g}" if p.get("stderr") is not None else "n/a") + f" {p['unit']}"
                       + (f" (stage {p['stage']})" if "stage" in p else "") for k, p in parameters.items())
    note = f"designcalc diagnose: cause {cause}, fitted {fitted} from {', '.join(map(str, sources))}"
    case["notes"] = (case.get("notes", "") + "\n" + note).strip()
    header = (f"Extended case written by designcalc diagnose.\n"
              f"Cause: {cause}. Fitted (SI): {fitted}.\n"
              f"Measured: {', '.join(map(str, sources))}.")
    return dumps(doc, header)


@dataclass(frozen=True)
class MetricCaseDiagnosis:
    """A diagnosis of a case against published metrics, with its ``diagnosis.json`` document and
    the extended case text (None when no cause is named)."""

    case: object
    result: object  # designcalc.diagnosis.published.MetricDiagnosis
    document: dict
    extended_case: str | None
    metrics_file: str


def diagnose_metrics_case(case, metrics_file, *, seed: int = 0, spec=None, mapper=None,
                          progress=None) -> MetricCaseDiagnosis:
    """Diagnose ``case`` (an ``sdof-step`` rig) against the published metrics of ``metrics_file``
    (``[[target]]`` tables with ``value``, ``sigma`` and ``held_out``; :mod:`designcalc.files.targets`):
    see :mod:`designcalc.diagnosis.published` and ``docs/fit.md``. ``spec``: the file already read
    by :func:`read_metrics_file`; ``progress(done, total, label)`` after each fit."""
    import hashlib
    from pathlib import Path

    from .._version import __version__
    from ..diagnosis import mechanisms as mech
    from ..diagnosis.published import diagnose_metrics, document
    from ..files import paths

    spec = spec or read_metrics_file(case, metrics_file)
    model = diagnosis_model(case)
    hs, _ = case_values(case, model)
    sim = case.validated.simulation
    result = diagnose_metrics(model, spec.targets, sim.duration, sim.sample_period, spec.acceleration,
                              hysteresis_scale=hs, seed=seed, mapper=mapper, progress=progress)
    doc = {"case_id": case.id, "case_sha256": case.sha256, "designcalc_version": __version__}
    doc.update(document(result))
    doc["measured"] = {"metrics_file": str(metrics_file),
                       "metrics_sha256": hashlib.sha256(Path(metrics_file).read_bytes()).hexdigest()}
    doc["warnings"] = []
    text = None
    if result.final is not None:
        patch = mech.case_patch(result.final.candidate, model, result.final.values)
        torque0 = float(result.extended_model().excitation.initial_torque)
        try:
            paths.resolve(case, "excitation.initial_torque")
            patch["excitation.initial_torque"] = torque0  # the baseline's initial angle is kept
        except InputError:
            doc["warnings"].append("the case's excitation has no initial_torque value: the extended case keeps "
                                   f"its excitation; the diagnosis used an initial torque of {torque0:.6g} N·m")
        text = extended_case_text(case, patch, " + ".join(result.causes), doc["parameters"], [str(metrics_file)])
    doc["extended_case"] = "extended_case.toml" if text is not None else None
    return MetricCaseDiagnosis(case, result, doc, text, str(metrics_file))


def read_metrics_file(case, metrics_file):
    """Read and check a measured-metrics file against ``case``: an ``sdof-step`` case, targets of
    the ``simulate`` metrics with ``value`` and ``sigma``, at least one fitted and one held out."""
    from .targets import load_targets

    if case.info.model != "sdof-step":
        raise InputError("case.model", case.info.model, "--measured-metrics supports sdof-step cases (the metrics "
                                                        "of a single-inertia step response)")
    spec = load_targets(case, metrics_file, need_free=False)
    for t in spec.targets:
        where = f"target[{t.position}]"
        if t.is_limit:
            raise InputError(where, t.name, "a measured metric needs value and sigma, not a limit", str(metrics_file))
        if t.analysis != "simulate":
            raise InputError(f"{where}.analysis", t.analysis, "measured metrics are metrics of the step response "
                                                             "(simulate)", str(metrics_file))
        if "sigma" not in t.raw:
            raise InputError(f"{where}.sigma", None, "a measured metric needs its sigma (the chi-square uses it)",
                             str(metrics_file))
    if not any(t.held_out for t in spec.targets):
        raise InputError("target", str(metrics_file), "no target is held out: mark the metrics to predict with "
                                                      "held_out = true (e.g. the last periods and t_ss_ni)",
                         str(metrics_file))
    if all(t.held_out for t in spec.targets):
        raise InputError("target", str(metrics_file), "every target is held out: leave some to fit",
                         str(metrics_file))
    return spec
