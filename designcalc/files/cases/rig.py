"""Schema of the rig-sizing case (``model = "rig-sizing"``): [case], [damper] and [rig].

The ``[damper]`` table is the one of the ``sdof-step`` model (same keys, same validation). The
``[rig]`` table holds the sizing inputs of Krak 2016, Section 3; see ``docs/sizing.md`` for every
key and ``cases/krak2016-rig.toml`` for an example::

    [rig]
    parallel_dampers = 2
    damper_curve = "total"         # or "per-damper": is [damper] one damper or the sum of all?
    shaft_inertia = "0.05 kg*m^2"  # J_B
    [rig.material]                 # arm material (required)
    youngs_modulus = "200 GPa"
    density = "7850 kg/m^3"
    [rig.requirements]
    natural_period = "100 ms"
    min_flexural_frequency = "100 Hz"
    max_pressure = "690 kPa"
    height_ratio = 0.1             # L_y/L_A
    [rig.arm]                      # optional fixed dimensions
    [rig.cylinder]                 # optional fixed or available cylinder sizes

``build`` returns a :class:`designcalc.sizing.design.RigProblem`.
"""

from __future__ import annotations

from typing import Literal, Optional

from ...sizing.problem import ArmChoice, CylinderChoice, Material, Requirements, RigProblem, STANDARD_GRAVITY
from ...sizing.stages import stage_points
from . import register_model
from .common import CaseInfo, Dimensionless, Frequency, Inertia, Length, Quantity, Table, Time
from .sdof import Damper, damper_from_table
from .stages import is_stage_form

Pressure = Quantity("pressure")
Modulus = Quantity("modulus")
Density = Quantity("density")
Acceleration = Quantity("acceleration")


class MaterialTable(Table):
    youngs_modulus: Modulus
    density: Density
    name: str = ""


class RequirementsTable(Table):
    natural_period: Time
    min_flexural_frequency: Frequency
    # defaults are those of designcalc.sizing.problem.Requirements (one source)
    max_pressure: Pressure = Requirements.max_pressure
    height_ratio: Dimensionless = Requirements.height_ratio
    natural_period_tolerance: Dimensionless = Requirements.natural_period_tolerance
    frequency_margin: Dimensionless = Requirements.frequency_margin
    max_arm_length: Optional[Length] = Requirements.max_arm_length
    max_height_ratio: Dimensionless = Requirements.max_height_ratio


class ArmTable(Table):
    effective_length: Optional[Length] = None
    length_x: Optional[Length] = None
    length_y: Optional[Length] = None
    length_z: Optional[Length] = None
    tail_length: Length = 0.0


class CylinderTable(Table):
    diameter: Optional[Length] = None
    throw: Optional[Length] = None
    bores: list[Length] = []
    strokes: list[Length] = []
    diameter_step: Length = 0.001
    throw_step: Length = 0.01


class RigTable(Table):
    damper_curve: Literal["per-damper", "total"]
    shaft_inertia: Inertia
    material: MaterialTable
    requirements: RequirementsTable
    parallel_dampers: int = 2
    gravity: Acceleration = STANDARD_GRAVITY
    arm: ArmTable = ArmTable()
    cylinder: CylinderTable = CylinderTable()


class RigSizingDocument(Table):
    case: CaseInfo
    damper: Damper
    rig: RigTable


@register_model("rig-sizing", RigSizingDocument)
def build(doc: RigSizingDocument) -> RigProblem:
    """Build the :class:`~designcalc.sizing.design.RigProblem` of a validated document."""
    rig = doc.rig
    damper = damper_from_table(doc.damper)
    stages = stage_points(damper, rig.parallel_dampers, rig.damper_curve,
                          "damper.drive" if is_stage_form(doc.damper) else "damper.elastic")
    req = rig.requirements
    cyl = rig.cylinder
    return RigProblem(
        damper=damper, stages=stages, shaft_inertia=rig.shaft_inertia,
        material=Material(rig.material.youngs_modulus, rig.material.density, rig.material.name),
        requirements=Requirements(
            natural_period=req.natural_period, min_flexural_frequency=req.min_flexural_frequency,
            max_pressure=req.max_pressure, height_ratio=req.height_ratio,
            natural_period_tolerance=req.natural_period_tolerance, frequency_margin=req.frequency_margin,
            max_arm_length=req.max_arm_length, max_height_ratio=req.max_height_ratio),
        arm=ArmChoice(rig.arm.effective_length, rig.arm.length_x, rig.arm.length_y, rig.arm.length_z,
                      rig.arm.tail_length),
        cylinder=CylinderChoice(cyl.diameter, cyl.throw, tuple(cyl.bores), tuple(cyl.strokes),
                                cyl.diameter_step, cyl.throw_step),
        gravity=rig.gravity)
