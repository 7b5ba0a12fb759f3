"""Candidate mechanisms of the model-discrepancy diagnosis (the vocabulary is a contract).

Each mechanism turns the nominal model into an extended one and names the case-file keys that
express it. The nominal model is a :class:`designcalc.sdof.model.SdofStepModel` (``sdof-step`` case)
or a :class:`.chainrig.ChainRig` (``chain`` case: the clutch damper, its parallel viscous
coupling and the spline contact of the chain carry the mechanism):

====================  =============================================  ==============================
name                  mechanism (parameter [unit])                   case key (sdof-step | chain)
====================  =============================================  ==============================
``stage_damping``     T_v = c_s K_D(θ) θ̇, viscous damping ∝ local     ``[damper] stage_damping`` |
                      damper stiffness (Saleh 2015, Eqs. 11–12);      clutch ``damper.stage_damping``
                      c_s [s] (total)
``viscous_damping``   uniform viscous damping C θ̇; C [N·m·s/rad]      ``[damping] C`` | ``damping``
                      (total, the case's C plus the addition)         of the viscous coupling in
                                                                     parallel with the clutch
``coulomb_friction``  constant dry friction T_c sgn(θ̇) of bearings    ``[friction] coulomb_torque`` |
                      and seals; T_c [N·m] (total)                   clutch ``coulomb_torque``
``hysteresis_level``  hysteresis k·H(θ) instead of H(θ); k [-]        ``[damper] hysteresis_scale``
                      (relative to the case)                         | clutch ``damper.…``
``stiffness_error``   one stage's stiffness × f [-]                  ``[damper] stage_stiffness_scale``
                      (:mod:`designcalc.elements.variants`)             | clutch ``damper.…``
``spline_compliance`` compliant spline contact with backlash          ``stiffness``, ``backlash`` of
                      (Saleh 2015, Eq. 6): contact stiffness K       the chain's ``contact``
                      [N·m/rad] and total free play b [rad]          coupling (chain cases only)
``none``              the baseline explains the data within noise    (no change)
====================  =============================================  ==============================

``spline_compliance`` needs a chain case with a ``contact`` coupling; for other models it is
reported as absent (:func:`absent`). A new mechanism registers a builder with
:func:`register_candidate`; the builder receives the nominal model and a :class:`Context` and
returns zero or more :class:`Candidate` objects (``stiffness_error`` returns one per stage the
motion visits, ``spline_compliance`` one per contact coupling).

Parameter bounds are physical and wide: damping ratios up to 0.5 in the stage that holds the
initial angle, friction up to 10 % of the torque step, hysteresis factor 0–5, stiffness factor
0.5–2, spline stiffness 0.02–3 times the nominal (fitted on a logarithmic scale) and free play up
to five times the nominal or 3°, whichever is larger.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..chain.elements import ViscousDamper
from ..sdof.model import SdofStepModel
from ..elements.variants import scalable_stages, scale_stage_stiffness
from .chainrig import ChainRig

NONE = "none"

#: mechanisms of the vocabulary that a model cannot express, and why (see :func:`absent`)
ABSENT = {
    "spline_compliance": "needs a multi-inertia chain case with a spline 'contact' coupling (compliant "
                         "contact with backlash, Saleh 2015 Fig. 5a); the single-inertia sdof-step model "
                         "has a rigid spline",
}


def absent(model) -> dict[str, str]:
    """Mechanisms of the vocabulary that ``model`` cannot express, with the reason."""
    if isinstance(model, ChainRig) and model.contacts:
        return {}
    return dict(ABSENT)


@dataclass(frozen=True)
class ParameterSpec:
    """One fitted parameter: name (JSON key), unit, bounds, the value that reproduces the
    baseline, the grid of start values, and whether the fit works on log(value) (a stiffness
    that may be wrong by a factor of ten; then 0 < lower)."""

    name: str
    unit: str
    lower: float
    upper: float
    nominal: float
    grid: tuple[float, ...]
    log: bool = False
    prior_sd: float | None = None  # a Gaussian prior N(nominal, prior_sd²) (a nuisance known to a precision)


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
        ``case_patch(values) -> {path: value}`` for the extended case file: parameter paths of
        the case (:mod:`designcalc.files.paths`, e.g. ``"damper.stage_damping"``,
        ``"couplings.clutch.coulomb_torque"``) with SI values; a list value replaces a whole field
        (``"damper.stage_stiffness_scale"``), a table value under ``"couplings.NAME"`` adds a
        coupling.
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
    members: tuple = ()
    run: int | None = None  # a nuisance of one run only (its plateau levels); None: every run

    def build_for(self, model, values, run: int):
        """The model of run ``run``: every part that applies to that run (all runs, or this one)
        built in turn."""
        for part, pv in self.split(values):
            if part.run is None or part.run == run:
                model = part.build(model, pv)
        return model

    @property
    def parts(self) -> tuple["Candidate", ...]:
        """The single mechanisms of this candidate (itself, or those of a :func:`combine`)."""
        return self.members or (self,)

    @property
    def causes(self) -> tuple[str, ...]:
        """The mechanisms of the candidate (nuisance parts of the test excluded)."""
        return tuple(p.cause for p in self.parts if p.cause not in NUISANCES)

    @property
    def label(self) -> str:
        return "+".join(p.cause if p.variant is None else f"{p.cause}[{p.variant}]" for p in self.parts
                        if p.cause not in NUISANCES) or NONE

    @property
    def choice_penalty(self) -> float:
        """2 ln m summed over the parts (m variants of a discrete choice, e.g. the stage of a
        ``stiffness_error``): the information criterion's price of the choice."""
        return float(sum(2.0 * math.log(max(p.n_variants, 1)) for p in self.parts))

    def split(self, values) -> list[tuple["Candidate", np.ndarray]]:
        """(part, its values) for each part of the candidate."""
        out, i = [], 0
        values = np.asarray(values, dtype=float)
        for p in self.parts:
            k = len(p.parameters)
            out.append((p, values[i:i + k]))
            i += k
        return out


def combine(*candidates: Candidate) -> Candidate:
    """Several mechanisms at once (the forward selection of the diagnosis adds one at a time):
    the parameters are concatenated, the extended model is built by each part in turn and the
    case patches are merged. The mechanisms of the vocabulary act on different keys of the model
    (damper stage damping, damping C, Coulomb torque, hysteresis scale, one stage's stiffness,
    a spline contact), so the order of the parts does not change the model."""
    parts = tuple(p for c in candidates for p in c.parts)
    causes = [(p.cause, p.run) for p in parts]
    if len(set(causes)) != len(causes):
        raise ValueError(f"a mechanism appears twice in {causes}")
    named = [p for p in parts if p.cause not in NUISANCES]
    last = named[-1] if named else parts[-1]
    probe = Candidate(last.cause, (), lambda m, v: m, lambda v: {}, members=parts)

    def build(m, v):
        for part, pv in probe.split(v):
            m = part.build(m, pv)
        return m

    def patch(v):
        out: dict = {}
        for part, pv in probe.split(v):
            out.update(part.case_patch(pv))
        return out

    return Candidate(last.cause, tuple(x for p in parts for x in p.parameters), build, patch,
                     variant=last.variant, n_variants=last.n_variants, members=parts)


INITIAL_ANGLE = "initial_angle"
TRIGGER_DELAY = "trigger_delay"
TORQUE_LEVELS = "torque_levels"
TORQUE_GAIN = "torque_gain"
START_ANGLE = "start_angle"
#: parts of a candidate that are nuisances of the test, not mechanisms of the rig
NUISANCES = (INITIAL_ANGLE, TRIGGER_DELAY, TORQUE_LEVELS, TORQUE_GAIN, START_ANGLE)
#: latest release after the record's t = 0 searched for a record without a measured torque [s]
MAX_TRIGGER_DELAY = 0.05


def trigger_delay_nuisance(earliest: float, sample_period: float) -> Candidate:
    """The release time of a record without a measured torque as a nuisance of the joint fit.

    The case's excitation starts at the record's t = 0, but the data acquisition's trigger and the
    release of the load differ by an unknown delay δ [s] ∈ [``earliest``, :data:`MAX_TRIGGER_DELAY`]
    (``earliest`` ≤ 0: the record's first sample, relative to t = 0, less two sample periods
    [s]: a release that began just before the first sample starts from the static state under
    the torque reached by then). Every model, the baseline
    included, is fitted with it (start grid every 5 ms and 0); estimating δ on the nominal model
    alone absorbs the missing mechanism (+4.6 ms on a stage-damping record of the independent rig
    simulator, and the wrong cause named). The model is at rest in static equilibrium under T_o
    until the release. Single-inertia models only."""
    lo, hi = float(min(earliest, 0.0)) - 2.0 * sample_period, MAX_TRIGGER_DELAY
    grid = tuple(sorted({0.0, *np.round(np.arange(lo, hi + 1e-12, 0.005), 6).tolist()}))
    spec = ParameterSpec("trigger_delay", "s", lo, hi, 0.0, grid)

    def build(m, v):
        ex = m.excitation
        return dataclasses.replace(m, excitation=dataclasses.replace(ex, times=ex.times + float(v[0])))

    return Candidate(TRIGGER_DELAY, (spec,), build, lambda v: {})


def initial_angle_nuisance(model, ctx: "Context", torque_uncertainty: float) -> Candidate:
    """The initial angle as a nuisance of the joint fit: the static equilibrium under T(0)
    (:func:`designcalc.sdof.model.static_equilibrium`) plus an offset δ [rad], bounded by five
    times the torque uncertainty over the reference stiffness, 5 σ_T / K_o.

    Used when the record has no torque plateau before the release (it starts at the release): T(0)
    then rests on the first few torque samples, and the rest angle it implies is off by about
    σ_T / K_o; without the nuisance a slightly softer stage absorbs that offset (a false
    ``stiffness_error`` of 0.2–1.4 % on records of an independent rig simulator). Applied last,
    after the mechanisms have changed the damper and the friction. Single-inertia models only."""
    from ..sdof.model import static_equilibrium

    bound = max(5.0 * torque_uncertainty / ctx.reference_stiffness, 1e-9)
    spec = ParameterSpec("initial_angle_offset", "rad", -bound, bound, 0.0, (0.0,))

    def build(m, v):
        theta0 = static_equilibrium(m.damper, m.excitation.initial_torque, m.coulomb_torque)
        return dataclasses.replace(m, initial_angle=theta0 + float(v[0]), initial_velocity=0.0)

    return Candidate(INITIAL_ANGLE, (spec,), build, lambda v: {})


def _with_torques(m, torques):
    """``m`` with its excitation's knot torques replaced [N·m] (a single-inertia model or a chain rig)."""
    table = dataclasses.replace(m.excitation, torques=np.asarray(torques, dtype=float))
    if isinstance(m, ChainRig):
        return m.with_excitation(table)
    return dataclasses.replace(m, excitation=table)


def torque_level_nuisance(run: int, initial: tuple[int, float] | None, final: tuple[int, float] | None) -> Candidate:
    """The levels of a measured torque's plateaus as nuisances of run ``run`` (Gaussian priors).

    The forcing's initial plateau (the pre-trigger: T(0) of the static equilibrium) and its final
    plateau are constants estimated from the load cell (:func:`designcalc.signals.forcing.level_plateaus`)
    with standard errors se = σ_LR/√n (σ_LR the torque noise's long-run standard deviation, n the
    plateau's samples). Each becomes a parameter δ [N·m] added to the plateau's knots, with the
    prior N(0, se²) and bounds ±6 se, fitted jointly with every model (the baseline included), so
    that the rest angle T_K⁻¹(T_o + δ) absorbs the load cell's uncertainty instead of a candidate
    and the parameters' standard errors include it. ``initial``/``final`` are (number of leading
    or trailing knots on the plateau, se) or None."""
    specs, parts = [], []
    for name, entry in (("torque_initial_level", initial), ("torque_final_level", final)):
        if entry is None or not entry[1] > 0:
            continue
        se = float(entry[1])
        specs.append(ParameterSpec(name, "N*m", -6.0 * se, 6.0 * se, 0.0, (0.0,), prior_sd=se))
        parts.append((name, int(entry[0])))
    if not specs:
        return None

    def build(m, v):
        ex = m.excitation
        torques = np.array(ex.torques, dtype=float)
        for (name, k), d in zip(parts, v):
            if name == "torque_initial_level":
                torques[:k] += float(d)
            else:
                torques[len(torques) - k:] += float(d)
        return _with_torques(m, torques)

    return Candidate(TORQUE_LEVELS, tuple(specs), build, lambda v: {}, run=run)


def torque_gain_nuisance(uncertainty: float) -> Candidate:
    """The torque transducer's gain g [-] as a nuisance of the test: the applied torque is the
    reading divided by g (g = 1.03: the transducer reads 3 % high), with the prior N(1, u²) from
    the calibration's relative standard uncertainty u and bounds 1 ± 6u (within 0.5 … 2), shared
    by every run and fitted jointly with every model. A gain error scales the torque step and both
    static angles; a stage stiffness error changes the stage's frequency as well: the record tells
    them apart through the period (the diagnosis says so when it cannot: the two remain within the
    evidence threshold)."""
    u = float(uncertainty)
    spec = ParameterSpec("torque_gain", "-", max(0.5, 1.0 - 6.0 * u), min(2.0, 1.0 + 6.0 * u), 1.0, (1.0,),
                         prior_sd=u)

    def build(m, v):
        return _with_torques(m, np.asarray(m.excitation.torques, dtype=float) / float(v[0]))

    return Candidate(TORQUE_GAIN, (spec,), build, lambda v: {})


def start_angle_nuisance(run: int, bound: float) -> Candidate:
    """The angle at the first sample of run ``run`` as a nuisance [rad], for a record that starts
    in motion without a measured angle (a record cut after the release: the angle integrated from
    the velocity has an unknown constant). The model starts at the integrated angle + δ, δ within
    ±``bound`` (start grid 0 and ±bound/2, ±bound)."""
    b = max(float(bound), 1e-9)
    spec = ParameterSpec("start_angle_offset", "rad", -b, b, 0.0, (-b, -0.5 * b, 0.0, 0.5 * b, b))

    def build(m, v):
        if getattr(m, "initial_angle", None) is None:  # a model at rest (the case's own): nothing to shift
            return m
        return dataclasses.replace(m, initial_angle=float(m.initial_angle) + float(v[0]))

    return Candidate(START_ANGLE, (spec,), build, lambda v: {}, run=run)


def with_nuisance(candidate: Candidate, nuisance: Candidate | None) -> Candidate:
    """``candidate`` with the nuisance part (last), or unchanged when there is none."""
    if nuisance is None:
        return candidate
    return combine(*(p for p in candidate.parts if p.cause not in NUISANCES), nuisance)


@dataclass(frozen=True)
class Context:
    """What the builders may use: reference stiffness K_o [N·m/rad] and angular frequency
    ω_o [rad/s] of the stage holding the initial angle, torque step |T_o − T_f| [N·m], the stages
    the measured motion visits, and the case's own values of the keys a patch multiplies or adds
    to (hysteresis scale [-]; a chain clutch's coulomb_torque [N·m], already inside its H)."""

    reference_stiffness: float
    reference_frequency: float
    torque_step: float
    visited_stages: tuple[str, ...]
    hysteresis_scale: float = 1.0
    coulomb_torque: float = 0.0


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


def _set_damper(m, damper):
    if isinstance(m, ChainRig):
        return m.with_damper(damper)
    return dataclasses.replace(m, damper=damper)


def _damper_key(model, key: str) -> str:
    """Parameter path of a damper parameter: ``damper.KEY`` or the chain clutch's
    ``couplings.CLUTCH.damper.KEY``."""
    if isinstance(model, ChainRig):
        return f"couplings.{model.clutch}.damper.{key}"
    return f"damper.{key}"


@register_candidate("stage_damping")
def _stage_damping(model, ctx: Context) -> list[Candidate]:
    # ζ_o = c_s ω_o / 2 in the reference stage (Saleh 2015, Eq. 12 with K_D = K_o); up to 0.5
    upper = 2.0 * 0.5 / ctx.reference_frequency
    nom = model.damper.stage_damping
    spec = ParameterSpec("stage_damping", "s", 0.0, max(upper, 2 * nom), nom,
                         _grid(0.0, 0.2 * upper, nom))
    key = _damper_key(model, "stage_damping")

    def build(m, v):
        return _set_damper(m, dataclasses.replace(m.damper, stage_damping=float(v[0])))

    return [Candidate("stage_damping", (spec,), build, lambda v: {key: float(v[0])})]


@register_candidate("viscous_damping")
def _viscous_damping(model, ctx: Context) -> list[Candidate]:
    critical = 2.0 * math.sqrt(model.inertia * ctx.reference_stiffness)  # C_crit of the reference stage
    nom = model.damping
    spec = ParameterSpec("damping", "N·m·s/rad", 0.0, nom + 0.5 * critical, nom,
                         _grid(0.0, nom + 0.1 * critical, nom))
    if not isinstance(model, ChainRig):
        def build(m: SdofStepModel, v) -> SdofStepModel:
            return dataclasses.replace(m, damping=float(v[0]))

        return [Candidate("viscous_damping", (spec,), build, lambda v: {"damping.C": float(v[0])})]
    # chain: the viscous coupling in parallel with the clutch (bearing loss C3), or a new one
    par = model.parallel_viscous
    cc = model.clutch_coupling
    name = par[0].name if par else "diagnosed_viscous"
    rest = sum(c.damping for c in par[1:])

    def build_chain(m: ChainRig, v) -> ChainRig:
        c = max(float(v[0]) - rest, 0.0)
        if par:
            return m.with_coupling(dataclasses.replace(m.coupling(name), damping=c))
        new = ViscousDamper(name, cc.a, cc.b, c)
        return dataclasses.replace(m, chain=dataclasses.replace(m.chain, couplings=m.chain.couplings + (new,)))

    def patch(v):
        c = max(float(v[0]) - rest, 0.0)
        if par:
            return {f"couplings.{name}.damping": c}
        return {f"couplings.{name}": {"name": name, "type": "viscous", "a": cc.a, "b": cc.b, "damping": c}}

    return [Candidate("viscous_damping", (spec,), build_chain, patch)]


@register_candidate("coulomb_friction")
def _coulomb_friction(model, ctx: Context) -> list[Candidate]:
    h_max = float(np.max(model.damper.hysteresis_torques)) if len(model.damper.hysteresis_torques) else 0.0
    # a chain clutch's case value is already inside its H: only an addition is fitted
    nom = ctx.coulomb_torque if isinstance(model, ChainRig) else model.coulomb_torque
    upper = max(0.1 * ctx.torque_step, 3.0 * h_max, 2 * nom, 1e-3)
    if isinstance(model, ChainRig):
        spec = ParameterSpec("coulomb_torque", "N·m", nom, nom + upper, nom, _grid(nom, nom + 0.3 * upper, nom))

        def build_chain(m: ChainRig, v) -> ChainRig:
            return _set_damper(m, m.damper.with_friction(max(float(v[0]) - nom, 0.0)))

        return [Candidate("coulomb_friction", (spec,), build_chain,
                          lambda v: {f"couplings.{model.clutch}.coulomb_torque": float(v[0])})]
    spec = ParameterSpec("coulomb_torque", "N·m", 0.0, upper, nom, _grid(0.0, 0.3 * upper, nom))

    def build(m: SdofStepModel, v) -> SdofStepModel:
        return dataclasses.replace(m, coulomb_torque=float(v[0]))

    return [Candidate("coulomb_friction", (spec,), build,
                      lambda v: {"friction.coulomb_torque": float(v[0])})]


@register_candidate("hysteresis_level")
def _hysteresis_level(model, ctx: Context) -> list[Candidate]:
    if not np.any(model.damper.hysteresis_torques > 0):
        return []
    spec = ParameterSpec("hysteresis_scale", "-", 0.0, 5.0, 1.0, _grid(0.0, 3.0, 1.0, 7))
    base = ctx.hysteresis_scale
    key = _damper_key(model, "hysteresis_scale")

    def build(m, v):
        return _set_damper(m, m.damper.scaled(hysteresis_scale=float(v[0])))

    return [Candidate("hysteresis_level", (spec,), build, lambda v: {key: base * float(v[0])})]


@register_candidate("stiffness_error")
def _stiffness_error(model, ctx: Context) -> list[Candidate]:
    stages = [s for s in scalable_stages(model.damper) if s in ctx.visited_stages]
    key = _damper_key(model, "stage_stiffness_scale")
    out = []
    for stage in stages:
        spec = ParameterSpec("stiffness_scale", "-", 0.5, 2.0, 1.0,
                             (0.6, 0.75, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.3, 1.6))

        def build(m, v, stage=stage):
            return _set_damper(m, scale_stage_stiffness(m.damper, stage, float(v[0])))

        def patch(v, stage=stage):
            return {key: [[stage, float(v[0])]]}

        out.append(Candidate("stiffness_error", (spec,), build, patch, variant=stage))
    return [dataclasses.replace(c, n_variants=len(out)) for c in out]


@register_candidate("spline_compliance")
def _spline_compliance(model, ctx: Context) -> list[Candidate]:
    """Contact stiffness K and total free play b of each spline contact (Saleh 2015, Eq. 6)."""
    if not isinstance(model, ChainRig):
        return []
    out = []
    contacts = model.contacts
    for c in contacts:
        k0, b0 = float(c.stiffness), float(c.backlash)
        b_hi = max(5.0 * b0, math.radians(3.0))
        k_spec = ParameterSpec("spline_stiffness", "N·m/rad", 0.02 * k0, 3.0 * k0, k0,
                               tuple(sorted({0.05 * k0, 0.2 * k0, k0})), log=True)
        b_grid = sorted({b0, 0.0, math.radians(0.25), math.radians(0.5), math.radians(1.0), math.radians(2.0),
                         min(2.0 * b0, b_hi)})
        b_spec = ParameterSpec("spline_backlash", "rad", 0.0, b_hi, b0, tuple(b_grid))

        def build(m: ChainRig, v, name=c.name):
            return m.with_coupling(dataclasses.replace(m.coupling(name), stiffness=float(v[0]),
                                                       backlash=float(v[1])))

        def patch(v, name=c.name):
            return {f"couplings.{name}.stiffness": float(v[0]), f"couplings.{name}.backlash": float(v[1])}

        out.append(Candidate("spline_compliance", (k_spec, b_spec), build, patch,
                             variant=c.name if len(contacts) > 1 else None))
    return [dataclasses.replace(x, n_variants=len(out)) for x in out]


def case_patch(candidate: Candidate, nominal, values) -> dict:
    """The candidate's case patch for the fitted ``values``; for a chain case the clutch's c_s
    [s] is also written explicitly when it is not zero (a case's ``beta`` is relative to ω₁ of
    the chain, which a fitted spline or stage stiffness would change on reading)."""
    patch = dict(candidate.case_patch(values))
    if isinstance(nominal, ChainRig):
        c_s = candidate.build(nominal, values).damper.stage_damping
        if c_s:
            patch.setdefault(f"couplings.{nominal.clutch}.damper.stage_damping", float(c_s))
    return patch


def candidates(model, ctx: Context, names: tuple[str, ...] | None = None) -> list[Candidate]:
    """All candidates of the registered (or the named) mechanisms for this model."""
    out: list[Candidate] = []
    for name, builder in BUILDERS.items():
        if names is None or name in names:
            out += builder(model, ctx)
    return out


def vocabulary() -> tuple[str, ...]:
    """Names of the fit-able mechanisms (plus ``none``)."""
    return tuple(BUILDERS) + (NONE,)
