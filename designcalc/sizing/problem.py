"""Inputs of the rig design (SI, validated): damper stages, material, requirements, fixed sizes.

Kept free of sympy so that loading a case file stays fast; :mod:`designcalc.sizing.design` does the
sizing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..elements.damper import ClutchDamper
from ..errors import InputError
from .stages import StagePoints

STANDARD_GRAVITY = 9.80665  # m/s², ISO 80000-3


# ============================================================================ inputs
@dataclass(frozen=True)
class Material:
    """Arm material: Young's modulus E [Pa] and density ρ [kg/m³]."""

    youngs_modulus: float
    density: float
    name: str = ""

    def __post_init__(self):
        for key, unit in (("youngs_modulus", "Pa"), ("density", "kg/m³")):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"rig.material.{key}", value, f"must be a finite value > 0 {unit}")


@dataclass(frozen=True)
class Requirements:
    """Design requirements (Krak 2016, Section 2 objectives 2–3 and Section 3).

    Parameters
    ----------
    natural_period : float
        Target τ_n [s] of the linear stage-III system (objective 2: about 100 ms).
    min_flexural_frequency : float
        Lower limit of the arm's first flexural frequency f_1 [Hz] (objective 3: 100 Hz).
    max_pressure : float
        Upper limit of p_max [Pa] (shop air: 690 kPa).
    height_ratio : float
        L_y/L_A [-] used when L_y is not given (the paper: about 0.1).
    natural_period_tolerance : float
        Accepted relative deviation of τ_n [-].
    frequency_margin : float
        Relative margin on f_1 sought when choosing L_A [-].
    max_arm_length : float or None
        Space limit on L_A [m].
    max_height_ratio : float
        Upper limit of L_y/L_A [-] for Euler–Bernoulli theory (Eq. 6) to apply.
    """

    natural_period: float
    min_flexural_frequency: float
    max_pressure: float = 690e3
    height_ratio: float = 0.1
    natural_period_tolerance: float = 0.01
    frequency_margin: float = 0.0
    max_arm_length: float | None = None
    max_height_ratio: float = 0.2

    def __post_init__(self):
        pre = "rig.requirements"
        for key in ("natural_period", "min_flexural_frequency", "max_pressure"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{pre}.{key}", value, "must be finite and > 0")
        if not (0 < self.height_ratio < 1):
            raise InputError(f"{pre}.height_ratio", self.height_ratio,
                             "L_y/L_A must be in (0, 1): the arm height L_y must be smaller than L_A")
        if not (0 < self.max_height_ratio <= 1):
            raise InputError(f"{pre}.max_height_ratio", self.max_height_ratio, "must be in (0, 1]")
        if not (math.isfinite(self.natural_period_tolerance) and 0 < self.natural_period_tolerance < 1):
            raise InputError(f"{pre}.natural_period_tolerance", self.natural_period_tolerance, "must be in (0, 1)")
        if not (math.isfinite(self.frequency_margin) and 0 <= self.frequency_margin < 10):
            raise InputError(f"{pre}.frequency_margin", self.frequency_margin, "must be in [0, 10)")
        if self.max_arm_length is not None and not (math.isfinite(self.max_arm_length) and self.max_arm_length > 0):
            raise InputError(f"{pre}.max_arm_length", self.max_arm_length, "must be > 0 m")


@dataclass(frozen=True)
class ArmChoice:
    """Arm dimensions fixed by the user [m]; None = to be designed. ``tail_length`` = L_x − L_A."""

    effective_length: float | None = None
    length_x: float | None = None
    length_y: float | None = None
    length_z: float | None = None
    tail_length: float = 0.0

    def __post_init__(self):
        pre = "rig.arm"
        for key in ("effective_length", "length_x", "length_y", "length_z"):
            value = getattr(self, key)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise InputError(f"{pre}.{key}", value, "must be a finite length > 0 m")
        if not (math.isfinite(self.tail_length) and self.tail_length >= 0):
            raise InputError(f"{pre}.tail_length", self.tail_length, "must be >= 0 m")
        la = self.effective_length
        if self.length_x is not None and self.tail_length:
            raise InputError(f"{pre}.tail_length", self.tail_length, "give either length_x or tail_length, not both")
        if la is not None and self.length_y is not None and self.length_y >= la:
            raise InputError(f"{pre}.length_y", self.length_y,
                             f"the arm height L_y must be smaller than the effective length L_A = {la:g} m")
        if la is not None and self.length_x is not None and self.length_x < la:
            raise InputError(f"{pre}.length_x", self.length_x,
                             f"the bar must reach the shaft axis: L_x >= L_A = {la:g} m")
        if self.length_z is not None and la is None:
            raise InputError(f"{pre}.length_z", self.length_z,
                             "a fixed width L_z needs a fixed effective_length too (otherwise L_z is solved "
                             "from the natural period)")


@dataclass(frozen=True)
class CylinderChoice:
    """Pneumatic cylinders (a pair, Krak 2016, Eq. 8): fixed or available sizes [m]."""

    diameter: float | None = None
    throw: float | None = None
    bores: tuple[float, ...] = ()
    strokes: tuple[float, ...] = ()
    diameter_step: float = 0.001
    throw_step: float = 0.01

    def __post_init__(self):
        pre = "rig.cylinder"
        for key in ("diameter", "throw"):
            value = getattr(self, key)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise InputError(f"{pre}.{key}", value, "must be a finite length > 0 m")
        for key in ("bores", "strokes"):
            values = tuple(float(v) for v in getattr(self, key))
            for i, v in enumerate(values):
                if not (math.isfinite(v) and v > 0):
                    raise InputError(f"{pre}.{key}[{i}]", v, "must be a finite length > 0 m")
            object.__setattr__(self, key, tuple(sorted(values)))
        for key in ("diameter_step", "throw_step"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{pre}.{key}", value, "must be a finite length > 0 m")


@dataclass(frozen=True)
class RigProblem:
    """Everything the rig design needs (SI).

    Parameters
    ----------
    damper : ClutchDamper
        The case's damper curve.
    stages : StagePoints
        Stage angles and total torques picked from it (:func:`designcalc.sizing.stages.stage_points`).
    shaft_inertia : float
        J_B [kg·m²].
    material, requirements, arm, cylinder
        See the classes.
    gravity : float
        g [m/s²].
    """

    damper: ClutchDamper
    stages: StagePoints
    shaft_inertia: float
    material: Material
    requirements: Requirements
    arm: ArmChoice = ArmChoice()
    cylinder: CylinderChoice = CylinderChoice()
    gravity: float = STANDARD_GRAVITY

    def __post_init__(self):
        if not (math.isfinite(self.shaft_inertia) and self.shaft_inertia >= 0):
            raise InputError("rig.shaft_inertia", self.shaft_inertia, "must be a finite inertia >= 0 kg·m²")
        if not (math.isfinite(self.gravity) and self.gravity > 0):
            raise InputError("rig.gravity", self.gravity, "must be > 0 m/s²")
