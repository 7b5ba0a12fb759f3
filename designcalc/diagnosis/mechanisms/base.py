"""The parts every mechanism of the diagnosis is made of, and the registry of mechanisms.

A candidate (:class:`Candidate`) is a mechanism with its fitted parameters (:class:`ParameterSpec`):
``build(model, values)`` makes the extended model and ``case_patch(values)`` the keys of the
extended case file. A mechanism (:class:`Mechanism`) is one object carrying everything the
diagnosis, the report and the docs say about it: its name (the JSON contract), its candidate
builder, its equation with description, citation and status, the words of its findings and
hints, why a model may lack it and its validity range. :func:`register` adds it to the registry
(:data:`REGISTRY`, in registration order: the order in which the candidates are fitted).

The builders see the nominal model only through the rig protocol (:mod:`..sdofrig`), never
through its type.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ...optimize import Parameter
from ...sdof.model import SdofStepModel
from ..sdofrig import as_rig

NONE = "none"

INITIAL_ANGLE = "initial_angle"
TRIGGER_DELAY = "trigger_delay"
TORQUE_LEVELS = "torque_levels"
TORQUE_GAIN = "torque_gain"
START_ANGLE = "start_angle"
#: parts of a candidate that are nuisances of the test, not mechanisms of the rig
NUISANCES = (INITIAL_ANGLE, TRIGGER_DELAY, TORQUE_LEVELS, TORQUE_GAIN, START_ANGLE)


#: case patch keys whose list values several parts extend rather than replace
APPENDED = ("extra_torque",)


#: one fitted parameter of a candidate: the parameter type shared with the fit
#: (:class:`designcalc.optimize.Parameter`; fields name, unit, lower, upper, nominal value, grid of
#: start values, log scale, prior standard deviation), under the name the mechanisms use
ParameterSpec = Parameter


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
    term: object = None  # a discovered term's ExtraTerm at coefficient 0 (designcalc.diagnosis.terms)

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
        """The mechanisms of the candidate (nuisance parts of the test and discovered terms
        excluded: those are not causes)."""
        return tuple(p.cause for p in self.parts if p.cause not in NUISANCES and p.term is None)

    @property
    def terms(self) -> tuple["Candidate", ...]:
        """The discovered-term parts of the candidate (:mod:`designcalc.diagnosis.terms`)."""
        return tuple(p for p in self.parts if p.term is not None)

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
            for key, value in part.case_patch(pv).items():
                if key in APPENDED and key in out:  # several discovered terms: one list of tables
                    out[key] = out[key] + value
                else:
                    out[key] = value
        return out

    return Candidate(last.cause, tuple(x for p in parts for x in p.parameters), build, patch,
                     variant=last.variant, n_variants=last.n_variants, members=parts)


@dataclass(frozen=True)
class Context:
    """What the builders may use: reference stiffness K_o [N·m/rad] and angular frequency
    ω_o [rad/s] of the stage holding the initial angle, torque step |T_o − T_f| [N·m], the stages
    the measured motion visits, and the case's own values of the keys a patch multiplies or adds
    to (hysteresis scale [-]; a chain clutch's coulomb_torque [N·m], already inside its H), and the
    largest measured speed max|ω| [rad/s] (the scale of a velocity-dependent law; 0 when unknown)."""

    reference_stiffness: float
    reference_frequency: float
    torque_step: float
    visited_stages: tuple[str, ...]
    hysteresis_scale: float = 1.0
    coulomb_torque: float = 0.0
    velocity_scale: float = 0.0  # max|ω| of the measured records [rad/s] (0: unknown)



@dataclass(frozen=True)
class Mechanism:
    """One mechanism of the vocabulary, everything about it in one object.

    Attributes
    ----------
    name : str
        The mechanism name (JSON contract: ``cause``, ``causes``, ``ranking[].cause``).
    label : str
        What a person reads for the name ("Coulomb friction"; :func:`designcalc.labels.mechanism_label`).
    candidates : callable
        ``candidates(model, context) -> list[Candidate]``: zero or more candidates for the nominal
        model (a ``SdofStepModel`` or a ``ChainRig``, seen through :func:`..sdofrig.as_rig`;
        ``stiffness_error`` gives one per visited stage, ``spline_compliance`` one per contact).
    equation, description, citation, status : str
        The LaTeX equation of the extended model, what it means with the fitted parameter and its
        unit, the source, and the status of docs/equations.md (``SEED``, ``DERIVED``, ``RECON``):
        the report prints them for a named mechanism.
    words : str
        What a finding of this mechanism says about the rig, in words an engineer forwards.
    validity : str
        One sentence: the range in which the mechanism's law and bounds hold.
    hints : tuple of (structure, rank, phrase)
        The phrases the residual analysis (:mod:`..residuals`) uses to point at this mechanism when
        it finds a ``structure`` (``"natural_frequency"``: an oscillation at the rig's own
        frequency; ``"stage"``: a residual concentrated in one stage, ``{stage}`` its label),
        listed by ``rank`` among the mechanisms that share the structure.
    absent : str or None
        Why a model that cannot express the mechanism lacks it (``diagnosis.json``: ``absent``);
        None: every model can.
    expressible : callable or None
        ``expressible(rig) -> bool`` on the rig protocol; None: always.
    excludes : tuple of str
        Mechanisms never combined with this one in the forward selection (they set the same key
        of the model, e.g. ``stribeck_friction`` and ``coulomb_friction`` both set the Coulomb
        level); the rule is symmetric (:func:`excluded`).
    second_stage : bool
        Fitted only when the first-stage vocabulary leaves the record not ``explained``
        (:func:`designcalc.diagnosis.core.run_diagnosis`): a costly mechanism (no closed-form
        solution: the located slip segments of :mod:`designcalc.sdof.located`, about 10 times the
        closed form's time) or one that nests a first-stage mechanism with more parameters
        (``hysteresis_asymmetry`` nests ``hysteresis_level``).
    """

    name: str
    label: str
    candidates: Callable[[SdofStepModel, Context], list[Candidate]]
    equation: str
    description: str
    citation: str
    status: str
    words: str
    validity: str
    hints: tuple[tuple[str, int, str], ...] = ()
    absent: str | None = None
    expressible: Callable[[object], bool] | None = None
    excludes: tuple[str, ...] = ()
    second_stage: bool = False

    def expressed_by(self, model) -> bool:
        """Whether ``model`` (nominal, either kind) can express the mechanism."""
        return self.expressible is None or bool(self.expressible(as_rig(model)))


#: the registered mechanisms by name, in registration (and fitting) order
REGISTRY: dict[str, Mechanism] = {}


def register(mechanism: Mechanism) -> Mechanism:
    """Add ``mechanism`` to :data:`REGISTRY` (a name registered twice is an error)."""
    if mechanism.name in REGISTRY or mechanism.name == NONE or mechanism.name in NUISANCES:
        raise ValueError(f"mechanism {mechanism.name!r} is already a name of the vocabulary")
    REGISTRY[mechanism.name] = mechanism
    return mechanism


def excluded(cause: str, named) -> bool:
    """Whether ``cause`` may not join the mechanisms ``named`` (either side's
    :attr:`Mechanism.excludes` lists the other; nuisances and unregistered names exclude nothing)."""
    own = REGISTRY[cause].excludes if cause in REGISTRY else ()
    return any(n in own or (n in REGISTRY and cause in REGISTRY[n].excludes) for n in named)


def second_stage(cause: str) -> bool:
    """Whether ``cause`` is a second-stage mechanism (:attr:`Mechanism.second_stage`)."""
    return cause in REGISTRY and REGISTRY[cause].second_stage


def grid(lo: float, hi: float, nominal: float, n: int = 5) -> tuple[float, ...]:
    """Start values of a fit: ``n`` points from ``lo`` to ``hi`` and the nominal value."""
    pts = np.unique(np.concatenate([[nominal], np.linspace(lo, hi, n)]))
    return tuple(float(p) for p in pts)


def set_damper(m, damper):
    """``m`` (either kind) with its clutch damper replaced."""
    return as_rig(m).with_damper(damper)


def damper_key(model, key: str) -> str:
    """Parameter path of a damper parameter: ``damper.KEY`` or the chain clutch's
    ``couplings.CLUTCH.damper.KEY``."""
    return as_rig(model).damper_key(key)
