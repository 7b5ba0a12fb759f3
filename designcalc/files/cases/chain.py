"""Schema of a lumped torsional chain case (``model = "chain"``).

See ``docs/chain.md`` for the format and ``cases/saleh2015-a1-3dof.toml`` or
``cases/li2015-truck-4dof.toml`` for examples. Quantities follow the rules of every case file
(bare SI numbers or pint strings, :mod:`designcalc.files.units`); the unit kind of a coupling parameter
depends on the coupling type (a gear mesh stiffness is N/m, a spring stiffness N·m/rad), so the
coupling tables are parsed here, after pydantic has checked the key names.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Literal, Optional, Union

import numpy as np

from ...chain.elements import (AppliedTorque, ClearanceContact, ClutchDamperCoupling, DragTorque, GearMesh,
                               Inertia, SpeedProfile, Spring, ViscousDamper)
from ...chain.model import ChainModel
from ...errors import InputError
from ...timegrid import check_time_grid
from ...elements.excitation import TorqueTable
from ..units import parse_quantity
from . import register_model
from .common import Angle, AngularVelocity, CaseInfo, Dimensionless, Inertia as InertiaQ, Table, Time, Torque
from .sdof import Damper, damper_from_table
from .stages import is_stage_form



class MotionTable(Table):
    type: Literal["run-up", "speed-table", "speed-csv", "measured"]
    speed: Optional[list[tuple[Time, AngularVelocity]]] = None
    file: Optional[str] = None
    order: Dimensionless = 0.0
    amplitude: Union[Angle, list[tuple[Time, Angle]]] = 0.0


class InertiaEntry(Table):
    name: str
    kind: Literal["free", "ground", "driven"] = "free"
    J: Optional[InertiaQ] = None
    motion: Optional[MotionTable] = None

    def parameter_kinds(self) -> dict[str, str]:
        """Numeric parameters of this inertia for parameter paths: J of a free inertia (a ground or
        driven inertia has none; a driven one's motion is its own table)."""
        return {"J": "inertia"} if self.kind == "free" else {}


class CouplingEntry(Table):
    name: str
    type: Literal["spring", "viscous", "clutch-damper", "contact", "gear-mesh"]
    a: str
    b: str
    stiffness: Any = None
    damping: Any = None
    backlash: Any = None
    radius_a: Any = None
    radius_b: Any = None
    damper: Optional[Damper] = None
    beta: Optional[Dimensionless] = None
    beta_stage: Optional[str] = None
    coulomb_torque: Optional[Torque] = None

    def parameter_kinds(self) -> dict[str, str]:
        """Quantity kind of each numeric parameter of this coupling's type (its unit depends on the
        type: a gear mesh stiffness is N/m, a spring's N·m/rad), for parameter paths."""
        kinds = dict(_KINDS.get(self.type, {}))
        if self.type == "clutch-damper":
            kinds.update(beta="dimensionless", coulomb_torque="torque")
        return kinds


class LoadEntry(Table):
    name: str
    type: Literal["drag", "ramp", "table"]
    inertia: str
    torque: Optional[Torque] = None
    initial_torque: Optional[Torque] = None
    final_torque: Optional[Torque] = None
    ramp_time: Optional[Time] = None
    points: Optional[list[tuple[Time, Torque]]] = None

    def parameter_kinds(self) -> dict[str, str]:
        """Numeric parameters of this load's type for parameter paths (a table load's points are a
        curve: ``loads.NAME.points[i].torque``)."""
        return {"drag": {"torque": "torque"},
                "ramp": {"initial_torque": "torque", "final_torque": "torque", "ramp_time": "time"},
                "table": {}}[self.type]


class ChainInitial(Table):
    state: Literal["static", "zero"] = "static"
    backlash_side: Literal["drive", "coast", "center"] = "center"
    theta: dict[str, Angle] = {}
    omega: dict[str, AngularVelocity] = {}


class ChainSimulation(Table):
    duration: Time
    sample_period: Time
    # "auto" (default): the exact fast path (expm) when every input is polynomial in time between
    # knots, else the event-located DOP853 reference (which also keeps the energy bookkeeping)
    solver: Literal["auto", "DOP853", "Radau", "LSODA", "RK45", "expm"] = "auto"
    rtol: float = 1e-10
    atol: Angle = 1e-12
    max_events: int = 200_000


class ChainDocument(Table):
    case: CaseInfo
    inertias: list[InertiaEntry]
    couplings: list[CouplingEntry]
    loads: list[LoadEntry] = []
    initial: ChainInitial = ChainInitial()
    simulation: ChainSimulation


#: keys each coupling type needs (required, optional); unit kind of each quantity key
_KEYS = {
    "spring": ({"stiffness"}, {"damping"}),
    "viscous": ({"damping"}, set()),
    "clutch-damper": ({"damper"}, {"beta", "beta_stage", "coulomb_torque"}),
    "contact": ({"stiffness", "backlash"}, {"damping"}),
    "gear-mesh": ({"stiffness", "backlash", "radius_a", "radius_b"}, {"damping"}),
}
_KINDS = {
    "spring": {"stiffness": "stiffness", "damping": "damping"},
    "viscous": {"damping": "damping"},
    "contact": {"stiffness": "stiffness", "damping": "damping", "backlash": "angle"},
    "gear-mesh": {"stiffness": "linear_stiffness", "damping": "linear_damping", "backlash": "length",
                  "radius_a": "length", "radius_b": "length"},
}
_OPTIONAL_KEYS = ("stiffness", "damping", "backlash", "radius_a", "radius_b", "damper", "beta", "beta_stage",
                  "coulomb_torque")


def _coupling(n: int, c: CouplingEntry):
    where = f"couplings[{n}]"
    required, optional = _KEYS[c.type]
    for key in _OPTIONAL_KEYS:
        given = getattr(c, key) is not None
        if given and key not in required | optional:
            raise InputError(f"{where}.{key}", getattr(c, key),
                             f"is not a parameter of a '{c.type}' coupling (allowed: "
                             f"{', '.join(sorted(required | optional))})")
        if not given and key in required:
            raise InputError(f"{where}.{key}", None, f"is required for a '{c.type}' coupling")
    if c.type == "clutch-damper":
        damper = damper_from_table(c.damper, f"{where}.damper")
        if c.coulomb_torque is not None:
            if not (math.isfinite(c.coulomb_torque) and c.coulomb_torque >= 0):
                raise InputError(f"{where}.coulomb_torque", c.coulomb_torque, "must be a torque >= 0 N·m")
            damper = damper.with_friction(c.coulomb_torque)
        return ClutchDamperCoupling(c.name, c.a, c.b, damper)
    q = {}
    for key, kind in _KINDS[c.type].items():
        raw = getattr(c, key)
        value = 0.0 if raw is None else parse_quantity(raw, kind, f"{where}.{key}")
        if not math.isfinite(value) or value < 0:
            raise InputError(f"{where}.{key}", raw, "must be >= 0")
        q[key] = value
    if c.type == "spring":
        return Spring(c.name, c.a, c.b, q["stiffness"], q["damping"])
    if c.type == "viscous":
        return ViscousDamper(c.name, c.a, c.b, q["damping"])
    for key in ("stiffness", "radius_a", "radius_b"):
        if key in q and q[key] <= 0:
            raise InputError(f"{where}.{key}", getattr(c, key), "must be > 0")
    if c.type == "contact":
        return ClearanceContact(c.name, c.a, c.b, q["stiffness"], q["damping"], q["backlash"])
    return GearMesh(c.name, c.a, c.b, q["stiffness"], q["damping"], q["backlash"],
                    radius_a=q["radius_a"], radius_b=q["radius_b"])


def _load(n: int, ld: LoadEntry):
    where = f"loads[{n}]"
    need = {"drag": ["torque"], "ramp": ["initial_torque", "final_torque", "ramp_time"], "table": ["points"]}[ld.type]
    for key in ("torque", "initial_torque", "final_torque", "ramp_time", "points"):
        v = getattr(ld, key)
        if key in need and v is None:
            raise InputError(f"{where}.{key}", None, f"is required for a '{ld.type}' load")
        if key not in need and v is not None:
            raise InputError(f"{where}.{key}", v, f"is not a parameter of a '{ld.type}' load (allowed: {', '.join(need)})")
    if ld.type == "drag":
        return DragTorque(ld.name, ld.inertia, ld.torque)
    if ld.type == "ramp":
        if not ld.ramp_time >= 0:
            raise InputError(f"{where}.ramp_time", ld.ramp_time, "must be >= 0 s")
        return AppliedTorque(ld.name, ld.inertia, TorqueTable.ramp(ld.initial_torque, ld.final_torque, ld.ramp_time))
    pts = np.asarray(ld.points, dtype=float).reshape(-1, 2)
    if len(pts) == 0 or np.any(np.diff(pts[:, 0]) < 0):
        raise InputError(f"{where}.points", ld.points, "a non-empty list of [time, torque] with non-decreasing times")
    return AppliedTorque(ld.name, ld.inertia, TorqueTable(pts[:, 0], pts[:, 1]))


def _inertia(n: int, i: InertiaEntry) -> Inertia:
    where = f"inertias[{n}]"
    if i.kind == "free":
        if i.J is None:
            raise InputError(f"{where}.J", None, "is required for a free inertia")
        if not (math.isfinite(i.J) and i.J > 0):
            raise InputError(f"{where}.J", i.J, "must be > 0 kg·m²")
        if i.motion is not None:
            raise InputError(f"{where}.motion", "...", "only a driven inertia has a motion")
        return Inertia(i.name, i.J, "free")
    if i.J is not None:
        raise InputError(f"{where}.J", i.J, f"a {i.kind} inertia has no J (its motion is prescribed)")
    if i.kind == "ground":
        if i.motion is not None:
            raise InputError(f"{where}.motion", "...", "only a driven inertia has a motion")
        return Inertia(i.name, 0.0, "ground")
    if i.motion is None:
        raise InputError(f"{where}.motion", None, "is required for a driven inertia")
    mo = i.motion
    if mo.type in ("speed-csv", "measured"):
        if mo.file is None:
            raise InputError(f"{where}.motion.file", None, f"is required for a '{mo.type}' motion")
        if mo.speed is not None:
            raise InputError(f"{where}.motion.speed", mo.speed, f"a '{mo.type}' motion takes its speed from 'file'")
        if mo.amplitude:
            raise InputError(f"{where}.motion.amplitude", mo.amplitude, f"a '{mo.type}' motion is a measured record: "
                             "its firing fluctuation is in the file (no amplitude)")
        if mo.type == "speed-csv" and mo.order:
            raise InputError(f"{where}.motion.order", mo.order, "a 'speed-csv' motion takes only 'file'; use type = "
                             "'measured' for a record with a firing order")
        if mo.type == "measured" and not (math.isfinite(mo.order) and mo.order > 0):
            raise InputError(f"{where}.motion.order", mo.order or None, "a 'measured' motion needs the firing order "
                             "of the engine (> 0; a 4-cylinder four-stroke engine: 2), for the firing frequency of "
                             "the run-up analysis")
        t, w = read_speed_csv(mo.file, f"{where}.motion.file", legacy=mo.type == "speed-csv")
        # the firing order is kept for the analysis; the fluctuation is in the record (amplitude 0)
        return Inertia(i.name, 0.0, "driven", SpeedProfile(t, w, mo.order, 0.0, field_prefix=f"{where}.motion"))
    if mo.file is not None:
        raise InputError(f"{where}.motion.file", mo.file, "only a 'measured' or 'speed-csv' motion reads a file")
    if mo.speed is None:
        raise InputError(f"{where}.motion.speed", None, f"is required for a '{mo.type}' motion")
    if mo.type == "speed-table" and (mo.order or mo.amplitude):
        raise InputError(f"{where}.motion.order", mo.order, "a 'speed-table' motion is a measured speed record "
                         "(no firing order or amplitude); use type = 'run-up' for a synthetic profile")
    sp = np.asarray(mo.speed, dtype=float).reshape(-1, 2)
    if isinstance(mo.amplitude, list):
        amp = np.asarray(mo.amplitude, dtype=float).reshape(-1, 2)
        profile = SpeedProfile(sp[:, 0], sp[:, 1], mo.order, 0.0, amplitude_times=amp[:, 0], amplitudes=amp[:, 1],
                               field_prefix=f"{where}.motion")
    else:
        profile = SpeedProfile(sp[:, 0], sp[:, 1], mo.order, mo.amplitude, field_prefix=f"{where}.motion")
    return Inertia(i.name, 0.0, "driven", profile)


def read_speed_csv(path: str, field: str, legacy: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """A measured flywheel speed record (:func:`designcalc.files.flywheel.read_flywheel_speed`:
    columns ``time [unit]``, ``speed [unit]``; with ``legacy`` also ``t``, ``omega``, ``speed_rpm``
    without units), the path relative to the case file's directory. Returns (t [s], ω [rad/s]);
    a bad file is an InputError naming ``field`` with the file, the column and the row."""
    from ..flywheel import read_flywheel_speed
    from .common import case_relative

    resolved = case_relative(path)
    try:
        return read_flywheel_speed(resolved, legacy=legacy)
    except InputError as exc:
        shown = repr(exc.value)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        raise InputError(field, path, f"{resolved}: column '{exc.field}' = {shown}: {exc.allowed}") from None


def _apply_beta(model: ChainModel, doc: ChainDocument) -> ChainModel:
    """Refined damping c_s = β/ω₁ (Saleh 2015, Eqs. 11–12; ``equations.md`` §3): ω₁ is the lowest
    non-zero natural frequency [rad/s] of the chain linearized in stage ``beta_stage`` (drive)."""
    from ...chain.modal import element_matrices, linearize, modes, stage_choices

    for n, c in enumerate(doc.couplings):
        if c.type != "clutch-damper" or c.beta is None:
            if c.type == "clutch-damper" and c.beta_stage is not None:
                raise InputError(f"couplings[{n}].beta_stage", c.beta_stage, "needs beta")
            continue
        if not (math.isfinite(c.beta) and c.beta >= 0):
            raise InputError(f"couplings[{n}].beta", c.beta, "must be a factor >= 0")
        if c.damper.stage_damping:
            raise InputError(f"couplings[{n}].beta", c.beta, "give either beta or damper.stage_damping, not both")
        e = [x.name for x in model.couplings].index(c.name)
        el = model.couplings[e]
        choices = {ch.label: ch for ch in stage_choices(el.damper) if ch.side == "drive"}
        stage = c.beta_stage or "II"
        label = f"stage {stage} drive"
        if label not in choices:
            raise InputError(f"couplings[{n}].beta_stage", stage,
                             f"must name a drive stage ({', '.join(k.split()[1] for k in choices)})")
        choice = {k: 0.0 for k in model.clutch_indices}
        for k in model.clutch_indices:  # other clutch dampers: their first drive stage
            choice[k] = [ch for ch in stage_choices(model.couplings[k].damper) if ch.side == "drive"][0].stiffness
        choice[e] = choices[label].stiffness
        M, K, C, Gf = linearize(model, choice)
        f, _, _, _ = modes(M, K, C, Gf, element_matrices(model, choice)[0])
        w1 = 2 * math.pi * float(np.min(f[f > 0]))
        damper = dataclasses.replace(el.damper, stage_damping=c.beta / w1)
        model = model.replace_coupling(c.name, dataclasses.replace(el, damper=damper))
    return model


#: a simulation may take at most this many steps of its fastest mode (12 per period; about
#: 1 GiB of step states for a ten-inertia chain): more means inertias and stiffnesses out of
#: proportion for the record
MAX_STEPS = 2_000_000
MIN_PERIOD = 1e-7  # [s], as for the single-inertia rig (designcalc.sdof.model)
SMALL_INERTIA = 1e-6  # [kg·m²] below: the inertia is taken as the cause, above: the coupling


def _check_time_scales(model: ChainModel, doc: ChainDocument) -> None:
    """Refuse a chain whose fastest mode is absurdly fast for its record (see :data:`MAX_STEPS`),
    naming the inertia or the coupling that makes it so."""
    rate, i, e = model.rate_bound()
    for n, inertia in enumerate(model.inertias):  # a firing fluctuation is a forcing at n·ω_max
        if inertia.kind == "driven" and inertia.motion.order and np.any(inertia.motion.amplitudes):
            firing = inertia.motion.order * float(np.max(np.abs(inertia.motion.speeds)))
            if firing > rate:
                steps = doc.simulation.duration * 12.0 * firing / (2 * math.pi)
                if steps > MAX_STEPS:
                    raise InputError(f"inertias[{n}].motion.speed", float(np.max(np.abs(inertia.motion.speeds))),
                                     f"the firing fluctuation (order {inertia.motion.order:g}, up to "
                                     f"{firing / (2 * math.pi):.3g} Hz) would need {steps:.3g} steps over the "
                                     f"{doc.simulation.duration:g}-s record, more than {MAX_STEPS:.0e}")
    if not rate > 0:
        return
    period = 2 * math.pi / rate if math.isfinite(rate) else 0.0
    steps = doc.simulation.duration * max(12.0 / period, 1e3) if period > 0 else math.inf
    if period >= MIN_PERIOD and steps <= MAX_STEPS:
        return
    n = [x.name for x in doc.inertias].index(model.inertias[i].name)
    J = model.inertias[i].inertia
    mode = (f"the chain's fastest mode (about {rate / (2 * math.pi):.3g} Hz at inertia '{model.inertias[i].name}', "
            f"J = {J:.3g} kg·m²) would need {steps:.3g} steps over the {doc.simulation.duration:g}-s record, more "
            f"than {MAX_STEPS:.0e}")
    # the cause: the inertia or its largest coupling, whichever is further from the median of the
    # chain's others of its kind (a 1e-6 kg·m² hub among 0.05 kg·m² parts is the inertia, not the
    # spline's damping)
    others = [float(model.inertias[k].inertia) for k in model.free if k != i] or [J]
    inertia_factor = float(np.median(others)) / J
    coupling = _coupling_cause(model, doc, e, rate) if e is not None else None
    if J < SMALL_INERTIA or coupling is None or inertia_factor >= coupling[2]:
        rate_max = min(2 * math.pi * MAX_STEPS / (12.0 * doc.simulation.duration), 2 * math.pi / MIN_PERIOD)
        j_min = model.smallest_inertia_for_rate(i, rate_max)
        raise InputError(f"inertias[{n}].J", J, f"{mode}: the inertia is out of proportion ({inertia_factor:.3g} "
                         f"times below the median {float(np.median(others)):.3g} kg·m² of the chain's other "
                         f"inertias), a stiff mode of its own; allowed: at least {j_min:.3g} kg·m² with these "
                         "couplings")
    field, value, _ = coupling
    raise InputError(field, value, f"{mode}: an inertia or a stiffness is out of proportion")


def _coupling_cause(model: ChainModel, doc: ChainDocument, e: int, rate: float):
    """(field, value, factor) of coupling ``e`` as the cause of a fast mode: its stiffness or its
    damping, whichever makes more of the rate, and the factor by which it exceeds the median of
    that quantity over the chain's other couplings (inf for a clutch damper: its curve is the
    cause)."""
    c = model.couplings[e]
    m = [x.name for x in doc.couplings].index(c.name)
    if isinstance(c, ClutchDamperCoupling):
        stages = is_stage_form(doc.couplings[m].damper)  # the stage form has no elastic curve
        return f"couplings[{m}].damper" + ("" if stages else ".elastic"), c.name, math.inf
    kind = "stiffness" if getattr(c, "stiffness", 0.0) * 1.0 >= getattr(c, "damping", 0.0) * rate else "damping"
    values = [float(getattr(x, kind, 0.0)) for k, x in enumerate(model.couplings)
              if k != e and float(getattr(x, kind, 0.0) or 0.0) > 0]
    value = float(getattr(c, kind))
    factor = value / float(np.median(values)) if values and value > 0 else 1.0
    return f"couplings[{m}].{kind}", value, factor


MAX_DEFLECTION = {"angle": math.pi, "length": 1.0}  # [rad] torsional couplings, [m] gear meshes


def _check_deflections(model: ChainModel, doc: ChainDocument) -> None:
    """Refuse loads that would deflect a coupling by more than half a turn (a gear mesh by more
    than 1 m) at rest under the initial or the final loads: a stiffness or a load is then out of
    proportion (the static state of a tree-shaped chain; other chains are not checked)."""
    times = [0.0] + ([float(np.max(model.knots))] if len(model.knots) else [])
    for t in times:
        try:
            theta = model.static_state(t)
        except InputError:
            continue
        delta = model.kinematics @ theta
        for e, c in enumerate(model.couplings):
            if isinstance(c, ViscousDamper):
                continue
            unit = "length" if isinstance(c, GearMesh) else "angle"
            if not (np.isfinite(delta[e]) and abs(delta[e]) <= MAX_DEFLECTION[unit]):
                m = [x.name for x in doc.couplings].index(c.name)
                field = f"couplings[{m}].damper" if isinstance(c, ClutchDamperCoupling) else f"couplings[{m}].stiffness"
                raise InputError(field, getattr(c, "stiffness", c.name),
                                 f"the {'initial' if t == 0 else 'final'} loads deflect coupling '{c.name}' by "
                                 f"{delta[e]:.3g} {'m' if unit == 'length' else 'rad'} at rest, beyond "
                                 f"{MAX_DEFLECTION[unit]:.4g}: a stiffness or a load is out of proportion")


@register_model("chain", ChainDocument)
def build(doc: ChainDocument) -> ChainModel:
    """Build the :class:`~designcalc.chain.model.ChainModel` of a validated document."""
    sim = doc.simulation
    check_time_grid(sim.duration, sim.sample_period, 2_000_000)
    if not (0 < sim.rtol < 1e-2):
        raise InputError("simulation.rtol", sim.rtol, "must be in (0, 0.01)")
    if not sim.atol > 0:
        raise InputError("simulation.atol", sim.atol, "must be > 0 rad")
    if not 1 <= sim.max_events <= 10_000_000:
        raise InputError("simulation.max_events", sim.max_events, "must be an event budget in 1..10,000,000")
    if not doc.inertias:
        raise InputError("inertias", [], "at least one inertia is required")
    inertias = tuple(_inertia(n, i) for n, i in enumerate(doc.inertias))
    couplings = tuple(_coupling(n, c) for n, c in enumerate(doc.couplings))
    loads = tuple(_load(n, ld) for n, ld in enumerate(doc.loads))
    model = ChainModel(inertias=inertias, couplings=couplings, loads=loads,
                       backlash_side=doc.initial.backlash_side)
    model = _apply_beta(model, doc)
    _check_time_scales(model, doc)
    _check_deflections(model, doc)
    init = doc.initial
    names = list(model.names)
    for table, key in ((init.theta, "theta"), (init.omega, "omega")):
        for name in table:
            if name not in names:
                raise InputError(f"initial.{key}.{name}", table[name], f"must name an inertia ({', '.join(names)})")
    if init.state == "zero" or init.theta or init.omega:
        theta = np.zeros(len(names)) if init.state == "zero" else model.static_state(0.0)
        omega = np.zeros(len(names))
        for name, v in init.theta.items():
            theta[names.index(name)] = v
        for name, v in init.omega.items():
            omega[names.index(name)] = v
        model = dataclasses.replace(model, initial_angles=tuple(theta), initial_velocities=tuple(omega))
    else:
        model.initial_state()  # check that the static state exists (raises InputError)
    return model
