"""Diagnosis of a case against measured files: read the runs, diagnose, assemble the document.

Shared by ``designcalc diagnose`` (:mod:`designcalc.cli.diagnose`) and the report's diagnosis
section (``designcalc report CASE --measured FILE.csv``, :mod:`designcalc.report.sections.diagnosis`),
so both give the same cause, parameters and numbers for the same inputs. The extended case is
the nominal case file with the winning mechanism written in the case format
(:func:`extended_case_text`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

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
        if acq is not None:
            sidecar = str(sidecar_path(f))
            origins = {name: (sidecar if side is not None and name in side.channels else case_source)
                       for name in acq.channels}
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
                  progress=None) -> CaseDiagnosis:
    """Run the diagnosis of ``case`` on the measured ``files`` (see ``docs/diagnosis.md``);
    ``runs`` are the files already read by :func:`read_runs` (else they are read here);
    ``inertia`` names the measured inertia of a chain case; ``progress(done, total, label)`` is
    called after each candidate fit."""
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
    result = run_diagnosis(model, runs, signal=signal, holdout=holdout, train_fraction=train_fraction,
                           n_starts=starts, hysteresis_scale=hs, coulomb_torque=tc, progress=progress)
    doc = {"case_id": case.id, "case_sha256": case.sha256, "designcalc_version": __version__}
    doc.update(result.to_json())
    text = None
    if result.cause != "none":
        text = extended_case_text(case, result.case_patch(), " + ".join(result.causes), result.parameters(),
                                  list(files))
    doc["extended_case"] = "extended_case.toml" if text is not None else None
    return CaseDiagnosis(case=case, result=result, document=doc, extended_case=text, files=tuple(files))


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
