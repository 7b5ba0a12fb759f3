"""Schema of the single-inertia step-response case (``model = "sdof-step"``).

See ``docs/case-format.md`` for the full description and ``cases/krak2016-single.toml`` for an
example.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal, Optional

from pydantic import AfterValidator, BeforeValidator, field_validator, model_validator

from ...elements.damper import ClutchDamper
from ...errors import InputError
from ...timegrid import check_time_grid
from ...elements.excitation import TorqueTable
from ...sdof.model import MIN_PERIOD, SdofStepModel, check_time_scales, check_velocity_terms, static_equilibrium
from . import register_model
from .stages import (STAGE_KEYS, DamperStageTable, StageDamperTable, check_convention, check_form, curves_of,
                     stage_field, stage_table)
from .common import Angle, AngularVelocity, CaseInfo, Damping, Dimensionless, Inertia, Table, Time, Torque
from .rigtable import RigTable, rig_problem


def _with_unit(value, unit: str, allowed: str) -> float:
    """A coefficient [SI of ``unit``]: a bare number (SI) or a string whose unit has the dimension
    of ``unit`` and its power of the angle (pint treats the radian as dimensionless, so the power
    is checked here as :func:`designcalc.files.units.parse_quantity` does for its kinds); a
    ValueError saying ``allowed`` otherwise."""
    from ..units import MAX_MAGNITUDE, Q_, _angle_power, _parse_string

    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"expected {allowed}")
    if isinstance(value, str):
        try:
            q = _parse_string(value.strip())
        except Exception as exc:  # pint raises many exception types for bad syntax
            raise ValueError(f"cannot be read ({type(exc).__name__}); expected {allowed}") from None
        if not hasattr(q, "units"):
            number = float(q)
        else:
            ref = Q_(1.0, unit)
            if q.dimensionality != ref.dimensionality or _angle_power(q) != _angle_power(ref):
                raise ValueError(f"wrong unit ({q.units:~}); expected {allowed}")
            number = float(q.to(unit).magnitude)
    else:
        number = float(value)
    if not math.isfinite(number) or abs(number) > MAX_MAGNITUDE:
        raise ValueError(f"must be finite and within ±{MAX_MAGNITUDE:g}; expected {allowed}")
    return number


def _parse_quadratic_drag(value) -> float:
    """A quadratic drag coefficient c_q [N·m·s²/rad²] (``"0.002 N*m*s^2"`` and
    ``"0.002 N*m*s^2/rad"`` are refused: :func:`_with_unit`)."""
    return _with_unit(value, "N*m*s^2/rad^2",
                      "a quadratic drag coefficient: a number in N·m·s²/rad² or e.g. '0.002 N*m*s^2/rad^2'")


#: a quadratic drag coefficient [N·m·s²/rad²] (a bare number or a string with a unit)
QuadraticDrag = Annotated[float, BeforeValidator(_parse_quadratic_drag)]


class InertiaTable(Table):
    J: Inertia


class DampingTable(Table):
    C: Optional[Damping] = None
    zeta: Optional[Dimensionless] = None

    @model_validator(mode="after")
    def _one(self):
        if (self.C is None) == (self.zeta is None):
            raise ValueError("give exactly one of C (viscous damping) or zeta (damping ratio of the "
                             "stage that holds the initial angle)")
        return self


class BreakpointDamperTable(Table):
    """A ``[damper]`` table in the breakpoint form, as validated: T_K(θ) and H(θ) (Krak 2016,
    Eqs. 17-18) as [angle [rad], torque [N·m]] points; no hysteresis: H = 0."""

    elastic: list[tuple[Angle, Torque]]
    hysteresis: list[tuple[Angle, Torque]] = [(0.0, 0.0)]
    stage_damping: Time = 0.0
    elastic_scale: Dimensionless = 1.0
    hysteresis_scale: Dimensionless = 1.0
    # stiffness errors: [[stage label, factor], ...] (designcalc.elements.variants)
    stage_stiffness_scale: list[tuple[str, Dimensionless]] = []


class DamperTable(Table):
    """The ``[damper]`` table as read, in one of two forms (``docs/case-format.md``): breakpoints
    (``elastic``, ``hysteresis``) or datasheet stages (``clearance``, ``clearance_hysteresis``,
    ``hysteresis_convention``, ``[[drive]]``, ``[[coast]]``). A document field of type
    :data:`Damper` holds the table of the form the file uses (:class:`BreakpointDamperTable` or
    :class:`.stages.StageDamperTable`), so that its inputs and parameter paths are those of that
    form; a table that gives both forms or neither stays a ``DamperTable`` and
    :func:`damper_from_table` refuses it, naming the fields."""

    # breakpoint form
    elastic: Optional[list[tuple[Angle, Torque]]] = None
    hysteresis: Optional[list[tuple[Angle, Torque]]] = None
    # stage form (designcalc.files.cases.stages)
    clearance: Optional[tuple[Angle, Angle]] = None
    clearance_hysteresis: Optional[Torque] = None
    hysteresis_convention: Optional[str] = None
    drive: Optional[list[DamperStageTable]] = None
    coast: Optional[list[DamperStageTable]] = None
    # both forms
    stage_damping: Time = 0.0
    elastic_scale: Dimensionless = 1.0
    hysteresis_scale: Dimensionless = 1.0
    stage_stiffness_scale: list[tuple[str, Dimensionless]] = []

    @field_validator("hysteresis_convention")
    @classmethod
    def _convention(cls, v):
        return check_convention(v)


def _one_form(table: DamperTable):
    """The table of the form a ``[damper]`` table uses (see :class:`DamperTable`)."""
    stages = stage_table(table)
    if stages is not None:
        return stages
    keys = set(table.model_fields_set)
    if "elastic" in keys and not keys & set(STAGE_KEYS):
        fields = BreakpointDamperTable.model_fields
        return BreakpointDamperTable.model_construct(_fields_set=keys & set(fields),
                                                     **{k: getattr(table, k) for k in fields if k in keys})
    return table


#: the type of a document's ``damper`` field: a ``[damper]`` table in either form
Damper = Annotated[DamperTable, AfterValidator(_one_form)]


class FrictionTable(Table):
    coulomb_torque: Torque = 0.0
    # Stribeck friction with stiction (optional): breakaway torque T_s >= T_c, Stribeck velocity
    # v_s > 0 and exponent delta in T_c + (T_s - T_c) exp(-(|v|/v_s)^delta)
    static_friction_torque: Optional[Torque] = None
    stribeck_velocity: Optional[AngularVelocity] = None
    stribeck_exponent: Dimensionless = 2.0
    # quadratic drag c_q θ̇|θ̇| of bearings, seals and air to ground (optional, default 0: none)
    quadratic_drag: QuadraticDrag = 0.0

    @property
    def breakaway_torque(self) -> float:
        """T_s when given, else T_c [N·m]: the friction at rest."""
        return self.coulomb_torque if self.static_friction_torque is None else self.static_friction_torque


class ExtraTorqueTable(Table):
    """One ``[[extra_torque]]`` table: a term of :mod:`designcalc.elements.extra_torque`; the
    coefficient a bare SI number or a string with the term's unit (:data:`COEFFICIENT_UNITS`)."""

    term: str
    coefficient: float
    stage: Optional[str] = None
    velocity: Optional[AngularVelocity] = None

    @field_validator("term")
    @classmethod
    def _term(cls, v):
        if v not in COEFFICIENT_UNITS:
            raise ValueError(f"must be one of {', '.join(COEFFICIENT_UNITS)}")
        return v

    @field_validator("coefficient", mode="before")
    @classmethod
    def _coefficient(cls, v, info):
        term = info.data.get("term")
        if term is None:  # the term was refused: its own error names it
            raise ValueError("needs a valid term")
        return _coefficient(v, term)


#: the pint unit of each extra torque term's coefficient (SI; the angle power is checked)
COEFFICIENT_UNITS = {"load_friction": "", "angle_friction": "N*m/rad", "stage_friction": "N*m",
                     "cubic_damping": "N*m*s^3/rad^3", "load_damping": "s/rad", "angle_damping": "N*m*s/rad^2",
                     "stage_viscous": "N*m*s/rad", "friction_rise": "N*m"}


def _coefficient(value, term: str) -> float:
    """An extra torque term's coefficient [SI]: a bare number or a string with the term's unit
    (:func:`_with_unit`)."""
    unit = COEFFICIENT_UNITS[term]
    return _with_unit(value, unit, f"a number in {unit or 'SI (dimensionless)'} or a string with that unit")


def extra_terms(doc) -> tuple:
    """The :class:`~designcalc.elements.extra_torque.ExtraTerm` of the document's ``[[extra_torque]]``
    tables (coefficients in SI), checked: one line naming ``extra_torque[i].<key>`` otherwise."""
    from ...elements.extra_torque import TERMS, ExtraTerm

    assert set(TERMS) == set(COEFFICIENT_UNITS)
    return tuple(ExtraTerm(row.term, float(row.coefficient), stage=row.stage, velocity=row.velocity)
                 for row in doc.extra_torque)


class RampExcitation(Table):
    type: Literal["ramp"]
    initial_torque: Torque
    final_torque: Torque
    ramp_time: Time


class SimulationTable(Table):
    duration: Time
    sample_period: Time
    solver: Literal["exact", "reference", "regularized"] = "exact"
    displacement_regularization: float = 1e5
    velocity_regularization: float = 1e5


class InitialTable(Table):
    theta: Optional[Angle] = None
    omega: AngularVelocity = 0.0


class SdofStepDocument(Table):
    case: CaseInfo
    inertia: InertiaTable
    damping: DampingTable
    damper: Damper
    excitation: RampExcitation
    simulation: SimulationTable
    friction: FrictionTable = FrictionTable()
    # optional: extra torque terms (designcalc.elements.extra_torque), e.g. from a diagnosis
    extra_torque: list[ExtraTorqueTable] = []
    initial: InitialTable = InitialTable()
    # optional: the sizing inputs of the rig this case runs on (designcalc size; docs/sizing.md)
    rig: Optional[RigTable] = None

    def unused_inputs(self) -> set[str]:
        """Inputs the simulation does not use: the regularization factors of Krak 2016, Eq. 19
        unless the solver is ``regularized`` (the report leaves them out)."""
        if self.simulation.solver == "regularized":
            return set()
        return {"simulation.displacement_regularization", "simulation.velocity_regularization"}


def damper_from_table(t: BreakpointDamperTable | StageDamperTable | DamperTable,
                      prefix: str = "damper") -> ClutchDamper:
    """Build the clutch damper of a ``[damper]`` table, either form (scale factors applied).

    The stage form is converted to breakpoints first (:func:`.stages.curves_of`: T_K and H of
    Krak 2016, Eqs. 17-18, angles [rad], torques [N·m]); the scale factors act on the breakpoints
    as for the breakpoint form."""
    for name in ("elastic_scale", "hysteresis_scale"):
        value = getattr(t, name)
        if not (math.isfinite(value) and value >= 0):
            raise InputError(f"{prefix}.{name}", value, "must be a finite factor >= 0")
    if t.elastic_scale == 0:
        raise InputError(f"{prefix}.elastic_scale", 0.0, "must be > 0")
    if isinstance(t, DamperTable):  # both forms, neither, or an incomplete stage form
        check_form(t, prefix)
    if isinstance(t, StageDamperTable):
        curves = curves_of(t, prefix)
        elastic, hysteresis = curves.elastic, curves.hysteresis
    else:
        elastic, hysteresis = t.elastic, t.hysteresis
    try:
        damper = ClutchDamper.from_breakpoints(elastic, hysteresis, t.stage_damping)
    except InputError as exc:
        if isinstance(t, StageDamperTable) and exc.field.startswith("damper."):
            # named by the stage-form field that sets the breakpoint (ClutchDamper names "damper.")
            exc = stage_field(InputError(prefix + exc.field[len("damper"):], exc.value, exc.allowed), t, prefix)
        raise exc from None
    if t.elastic_scale != 1.0 or t.hysteresis_scale != 1.0:
        damper = damper.scaled(t.elastic_scale, t.hysteresis_scale)
    if t.stage_stiffness_scale:
        from ...elements.variants import scale_stage_stiffness

        for n, (stage, factor) in enumerate(t.stage_stiffness_scale):
            field = f"{prefix}.stage_stiffness_scale[{n}]"
            if not (math.isfinite(factor) and factor > 0):
                raise InputError(f"{field}[1]", factor, "the stiffness factor must be finite and > 0")
            damper = scale_stage_stiffness(damper, stage, factor, field)
    return damper


def _damper_field(exc: InputError, table, prefix: str = "damper") -> InputError:
    """An error about the damper's curve names the scale factor when the case scales the curve."""
    if exc.field.startswith(f"{prefix}.elastic") and table.elastic_scale != 1.0:
        return InputError(f"{prefix}.elastic_scale", table.elastic_scale, exc.allowed)
    return stage_field(exc, table, prefix)


@register_model("sdof-step", SdofStepDocument)
def build(doc: SdofStepDocument) -> SdofStepModel:
    """Build the :class:`~designcalc.sdof.model.SdofStepModel` of a validated document."""
    sim = doc.simulation
    check_time_grid(sim.duration, sim.sample_period, 5_000_000)
    for name in ("displacement_regularization", "velocity_regularization"):
        value = getattr(sim, name)
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"simulation.{name}", value, "must be a finite factor > 0")
    if not doc.inertia.J > 0:
        raise InputError("inertia.J", doc.inertia.J, "must be > 0 kg·m²")
    damper = damper_from_table(doc.damper)
    excitation = TorqueTable.ramp(doc.excitation.initial_torque, doc.excitation.final_torque,
                                  doc.excitation.ramp_time)
    fr = doc.friction
    if not (math.isfinite(fr.coulomb_torque) and fr.coulomb_torque >= 0):
        raise InputError("friction.coulomb_torque", fr.coulomb_torque, "must be >= 0 N·m")
    check_velocity_terms(doc.inertia.J, fr.coulomb_torque, fr.static_friction_torque, fr.stribeck_velocity,
                         fr.stribeck_exponent, fr.quadratic_drag)
    try:  # absurd time scales are refused before anything is computed from them (C from zeta)
        check_time_scales(doc.inertia.J, damper, doc.damping.C or 0.0, doc.initial.theta,
                          excitation.initial_torque, fr.breakaway_torque)
    except InputError as exc:
        raise _damper_field(exc, doc.damper) from None
    if doc.rig is not None:  # refused on loading, like every other table (the design itself is 'size')
        try:
            step_rig_problem(doc, damper)
        except InputError as exc:
            # an initial angle outside every finite drive stage leaves the default operating stage
            # undefined: that concerns 'size' alone (which refuses it), not simulate or a sweep
            if not (exc.field == "rig.operating_stage" and doc.rig.operating_stage is None):
                raise
    if doc.damping.C is not None:
        if not doc.damping.C >= 0:
            raise InputError("damping.C", doc.damping.C, "must be >= 0 N·m·s/rad")
        C = doc.damping.C
    else:
        zeta = doc.damping.zeta
        if not (math.isfinite(zeta) and zeta >= 0):
            raise InputError("damping.zeta", zeta, "must be a damping ratio >= 0")
        theta0 = doc.initial.theta if doc.initial.theta is not None else static_equilibrium(
            damper, excitation.initial_torque, doc.friction.breakaway_torque)
        k0 = float(damper.stiffness(theta0))
        C = 2.0 * zeta * math.sqrt(doc.inertia.J * k0)  # Krak 2016, Section 6: C = 2ζ√(J K_III+)
        if C > 0 and doc.inertia.J / C < MIN_PERIOD:
            raise InputError("damping.zeta", zeta, f"gives C = {C:.3g} N·m·s/rad and a viscous time constant "
                             f"J/C = {doc.inertia.J / C:.3g} s, below {MIN_PERIOD:g} s")
    model = SdofStepModel(inertia=doc.inertia.J, damping=C, damper=damper, excitation=excitation,
                          coulomb_torque=fr.coulomb_torque, initial_angle=doc.initial.theta,
                          initial_velocity=doc.initial.omega, static_friction_torque=fr.static_friction_torque,
                          stribeck_velocity=fr.stribeck_velocity, stribeck_exponent=fr.stribeck_exponent,
                          quadratic_drag=fr.quadratic_drag)
    terms = extra_terms(doc)
    return model.with_extra_torque(terms) if terms else model


def step_rig_problem(doc: SdofStepDocument, damper: ClutchDamper | None = None):
    """The :class:`~designcalc.sizing.problem.RigProblem` of the ``[rig]`` table of a validated
    ``sdof-step`` document (with the case's ``[damper]``); the default operating stage is the one
    holding the case's initial angle θ_o [rad] (given, or the static equilibrium under T_o)."""
    damper = damper or damper_from_table(doc.damper)
    if doc.rig.damper_curve != "total":
        raise InputError("rig.damper_curve", doc.rig.damper_curve,
                         "must be 'total' in an sdof-step case: its [damper] is the curve acting on J (for n identical "
                         "dampers scale it with damper.elastic_scale and damper.hysteresis_scale)")
    theta0 = doc.initial.theta if doc.initial.theta is not None else static_equilibrium(
        damper, doc.excitation.initial_torque, doc.friction.breakaway_torque)
    return rig_problem(doc.rig, doc.damper, damper, operating_angle=float(theta0))
