"""Candidate mechanisms of the model-discrepancy diagnosis (the vocabulary is a contract).

Each mechanism turns the nominal :class:`designcalc.sdof.SdofStepModel` into an extended one with
``dataclasses.replace`` and names the case-file keys that express it:

====================  =============================================  ==============================
name                  mechanism (parameter [unit])                   case key
====================  =============================================  ==============================
``stage_damping``     T_v = c_s K_D(θ) θ̇, viscous damping ∝ local     ``[damper] stage_damping``
                      damper stiffness (Saleh 2015, Eqs. 11–12);
                      c_s [s] (total)
``viscous_damping``   uniform viscous damping C θ̇; C [N·m·s/rad]      ``[damping] C``
                      (total, the case's C plus the addition)
``coulomb_friction``  constant dry friction T_c sgn(θ̇) of bearings    ``[friction] coulomb_torque``
                      and seals; T_c [N·m] (total)
``hysteresis_level``  hysteresis k·H(θ) instead of H(θ); k [-]        ``[damper] hysteresis_scale``
                      (relative to the case)
``stiffness_error``   one stage's stiffness × f [-]                  ``[damper] stage_stiffness_scale``
                      (:mod:`designcalc.stage_stiffness`)
``none``              the baseline explains the data within noise    (no change)
====================  =============================================  ==============================

``spline_compliance`` (compliant spline contact with backlash) needs the multi-inertia models and
is not available here: it is listed in :data:`ABSENT`. A new mechanism registers a builder with
:func:`register_candidate`; the builder receives the nominal model and a :class:`Context` and
returns zero or more :class:`Candidate` objects (``stiffness_error`` returns one per stage the
motion visits).

Parameter bounds are physical and wide: damping ratios up to 0.5 in the stage that holds the
initial angle, friction up to 10 % of the torque step, hysteresis factor 0–5, stiffness factor
0.5–2.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..sdof import SdofStepModel
from ..stage_stiffness import scalable_stages, scale_stage_stiffness

NONE = "none"

#: mechanisms of the issue that this branch cannot fit, and why
ABSENT = {
    "spline_compliance": "needs the multi-inertia models (compliant spline contact with backlash); "
                         "not available for the single-inertia sdof-step model",
}


@dataclass(frozen=True)
class ParameterSpec:
    """One fitted parameter: name (JSON key), unit, bounds, the value that reproduces the
    baseline, and the grid of start values."""

    name: str
    unit: str
    lower: float
    upper: float
    nominal: float
    grid: tuple[float, ...]


@dataclass(frozen=True)
class Candidate:
    """A candidate mechanism with its parameters.

    Attributes
    ----------
    cause : str
        The mechanism name (JSON contract).
    parameters : tuple of ParameterSpec
        The fitted parameters.
    build : callable
        ``build(nominal_model, values) -> extended model``.
    case_patch : callable
        ``case_patch(values) -> {(table, key): value}`` for the extended case file.
    variant : str or None
        For ``stiffness_error``, the stage label.
    n_variants : int
        How many variants of this cause are tried (a discrete choice, penalised in the
        information criterion by 2 ln n_variants).
    """

    cause: str
    parameters: tuple[ParameterSpec, ...]
    build: Callable[[SdofStepModel, np.ndarray], SdofStepModel]
    case_patch: Callable[[np.ndarray], dict]
    variant: str | None = None
    n_variants: int = 1

    @property
    def label(self) -> str:
        return self.cause if self.variant is None else f"{self.cause}[{self.variant}]"


@dataclass(frozen=True)
class Context:
    """What the builders may use: reference stiffness K_o [N·m/rad] and angular frequency
    ω_o [rad/s] of the stage holding the initial angle, torque step |T_o − T_f| [N·m], the stages
    the measured motion visits, and the case's own scale factors."""

    reference_stiffness: float
    reference_frequency: float
    torque_step: float
    visited_stages: tuple[str, ...]
    hysteresis_scale: float = 1.0


BUILDERS: dict[str, Callable[[SdofStepModel, Context], list[Candidate]]] = {}


def register_candidate(name: str):
    """Decorator registering ``builder(model, context) -> list[Candidate]`` under ``name``."""

    def deco(fn):
        BUILDERS[name] = fn
        return fn

    return deco


def _grid(lo: float, hi: float, nominal: float, n: int = 5) -> tuple[float, ...]:
    pts = np.unique(np.concatenate([[nominal], np.linspace(lo, hi, n)]))
    return tuple(float(p) for p in pts)


@register_candidate("stage_damping")
def _stage_damping(model: SdofStepModel, ctx: Context) -> list[Candidate]:
    # ζ_o = c_s ω_o / 2 in the reference stage (Saleh 2015, Eq. 12 with K_D = K_o); up to 0.5
    upper = 2.0 * 0.5 / ctx.reference_frequency
    nom = model.damper.stage_damping
    spec = ParameterSpec("stage_damping", "s", 0.0, max(upper, 2 * nom), nom,
                         _grid(0.0, 0.2 * upper, nom))

    def build(m: SdofStepModel, v) -> SdofStepModel:
        return dataclasses.replace(m, damper=dataclasses.replace(m.damper, stage_damping=float(v[0])))

    return [Candidate("stage_damping", (spec,), build, lambda v: {("damper", "stage_damping"): float(v[0])})]


@register_candidate("viscous_damping")
def _viscous_damping(model: SdofStepModel, ctx: Context) -> list[Candidate]:
    critical = 2.0 * math.sqrt(model.inertia * ctx.reference_stiffness)  # C_crit of the reference stage
    nom = model.damping
    spec = ParameterSpec("damping", "N·m·s/rad", 0.0, nom + 0.5 * critical, nom,
                         _grid(0.0, nom + 0.1 * critical, nom))

    def build(m: SdofStepModel, v) -> SdofStepModel:
        return dataclasses.replace(m, damping=float(v[0]))

    return [Candidate("viscous_damping", (spec,), build, lambda v: {("damping", "C"): float(v[0])})]


@register_candidate("coulomb_friction")
def _coulomb_friction(model: SdofStepModel, ctx: Context) -> list[Candidate]:
    h_max = float(np.max(model.damper.hysteresis_torques)) if len(model.damper.hysteresis_torques) else 0.0
    nom = model.coulomb_torque
    upper = max(0.1 * ctx.torque_step, 3.0 * h_max, 2 * nom, 1e-3)
    spec = ParameterSpec("coulomb_torque", "N·m", 0.0, upper, nom, _grid(0.0, 0.3 * upper, nom))

    def build(m: SdofStepModel, v) -> SdofStepModel:
        return dataclasses.replace(m, coulomb_torque=float(v[0]))

    return [Candidate("coulomb_friction", (spec,), build,
                      lambda v: {("friction", "coulomb_torque"): float(v[0])})]


@register_candidate("hysteresis_level")
def _hysteresis_level(model: SdofStepModel, ctx: Context) -> list[Candidate]:
    if not np.any(model.damper.hysteresis_torques > 0):
        return []
    spec = ParameterSpec("hysteresis_scale", "-", 0.0, 5.0, 1.0, _grid(0.0, 3.0, 1.0, 7))
    base = ctx.hysteresis_scale

    def build(m: SdofStepModel, v) -> SdofStepModel:
        return dataclasses.replace(m, damper=m.damper.scaled(hysteresis_scale=float(v[0])))

    return [Candidate("hysteresis_level", (spec,), build,
                      lambda v: {("damper", "hysteresis_scale"): base * float(v[0])})]


@register_candidate("stiffness_error")
def _stiffness_error(model: SdofStepModel, ctx: Context) -> list[Candidate]:
    stages = [s for s in scalable_stages(model.damper) if s in ctx.visited_stages]
    out = []
    for stage in stages:
        spec = ParameterSpec("stiffness_scale", "-", 0.5, 2.0, 1.0,
                             (0.6, 0.75, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.3, 1.6))

        def build(m: SdofStepModel, v, stage=stage) -> SdofStepModel:
            return dataclasses.replace(m, damper=scale_stage_stiffness(m.damper, stage, float(v[0])))

        def patch(v, stage=stage):
            return {("damper", "stage_stiffness_scale"): [[stage, float(v[0])]]}

        out.append(Candidate("stiffness_error", (spec,), build, patch, variant=stage))
    return [dataclasses.replace(c, n_variants=len(out)) for c in out]


def candidates(model: SdofStepModel, ctx: Context, names: tuple[str, ...] | None = None) -> list[Candidate]:
    """All candidates of the registered (or the named) mechanisms for this model."""
    out: list[Candidate] = []
    for name, builder in BUILDERS.items():
        if names is None or name in names:
            out += builder(model, ctx)
    return out


def vocabulary() -> tuple[str, ...]:
    """Names of the fit-able mechanisms (plus ``none``)."""
    return tuple(BUILDERS) + (NONE,)
