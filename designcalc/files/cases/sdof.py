"""Schema of the single-inertia step-response case (``model = "sdof-step"``).

See ``docs/case-format.md`` for the full description and ``cases/krak2016-single.toml`` for an
example.
"""

from __future__ import annotations

import math
from typing import Literal, Optional

from pydantic import model_validator

from ...elements.damper import ClutchDamper
from ...errors import InputError
from ...timegrid import check_time_grid
from ...elements.excitation import TorqueTable
from ...sdof.model import MIN_PERIOD, SdofStepModel, check_time_scales, static_equilibrium
from . import register_model
from .common import Angle, AngularVelocity, CaseInfo, Damping, Dimensionless, Inertia, Table, Time, Torque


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


class DamperTable(Table):
    elastic: list[tuple[Angle, Torque]]
    hysteresis: list[tuple[Angle, Torque]] = [(0.0, 0.0)]
    stage_damping: Time = 0.0
    elastic_scale: Dimensionless = 1.0
    hysteresis_scale: Dimensionless = 1.0
    # stiffness errors: [[stage label, factor], ...] (designcalc.elements.variants)
    stage_stiffness_scale: list[tuple[str, Dimensionless]] = []


class FrictionTable(Table):
    coulomb_torque: Torque = 0.0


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
    damper: DamperTable
    excitation: RampExcitation
    simulation: SimulationTable
    friction: FrictionTable = FrictionTable()
    initial: InitialTable = InitialTable()


def damper_from_table(t: DamperTable, prefix: str = "damper") -> ClutchDamper:
    """Build the clutch damper of a ``[damper]`` table (scale factors applied)."""
    for name in ("elastic_scale", "hysteresis_scale"):
        value = getattr(t, name)
        if not (math.isfinite(value) and value >= 0):
            raise InputError(f"{prefix}.{name}", value, "must be a finite factor >= 0")
    if t.elastic_scale == 0:
        raise InputError(f"{prefix}.elastic_scale", 0.0, "must be > 0")
    damper = ClutchDamper.from_breakpoints(t.elastic, t.hysteresis, t.stage_damping)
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


def _damper_field(exc: InputError, table: DamperTable, prefix: str = "damper") -> InputError:
    """An error about the damper's curve names the scale factor when the case scales the curve."""
    if exc.field.startswith(f"{prefix}.elastic") and table.elastic_scale != 1.0:
        return InputError(f"{prefix}.elastic_scale", table.elastic_scale, exc.allowed)
    return exc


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
    try:  # absurd time scales are refused before anything is computed from them (C from zeta)
        check_time_scales(doc.inertia.J, damper, doc.damping.C or 0.0, doc.initial.theta,
                          excitation.initial_torque, doc.friction.coulomb_torque)
    except InputError as exc:
        raise _damper_field(exc, doc.damper) from None
    if doc.damping.C is not None:
        if not doc.damping.C >= 0:
            raise InputError("damping.C", doc.damping.C, "must be >= 0 N·m·s/rad")
        C = doc.damping.C
    else:
        zeta = doc.damping.zeta
        if not (math.isfinite(zeta) and zeta >= 0):
            raise InputError("damping.zeta", zeta, "must be a damping ratio >= 0")
        theta0 = doc.initial.theta if doc.initial.theta is not None else static_equilibrium(
            damper, excitation.initial_torque, doc.friction.coulomb_torque)
        k0 = float(damper.stiffness(theta0))
        C = 2.0 * zeta * math.sqrt(doc.inertia.J * k0)  # Krak 2016, Section 6: C = 2ζ√(J K_III+)
        if C > 0 and doc.inertia.J / C < MIN_PERIOD:
            raise InputError("damping.zeta", zeta, f"gives C = {C:.3g} N·m·s/rad and a viscous time constant "
                             f"J/C = {doc.inertia.J / C:.3g} s, below {MIN_PERIOD:g} s")
    return SdofStepModel(inertia=doc.inertia.J, damping=C, damper=damper, excitation=excitation,
                         coulomb_torque=doc.friction.coulomb_torque, initial_angle=doc.initial.theta,
                         initial_velocity=doc.initial.omega)
