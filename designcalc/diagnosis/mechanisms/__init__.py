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
reported as absent (:func:`absent`).

Layout: one module per mechanism (``stage_damping.py``, ``viscous_damping.py``, ...), each
defining its builder and registering ONE :class:`~.base.Mechanism` object (name, builder,
equation, description, citation, status, words, validity, residual hints, why it may be absent)
with :func:`~.base.register`; :mod:`.base` holds the candidate types and the registry,
:mod:`.nuisances` the nuisances of the test. The builder receives the nominal model and a
:class:`Context` and returns zero or more :class:`Candidate` objects (``stiffness_error`` returns
one per stage the motion visits, ``spline_compliance`` one per contact coupling); it sees the
model only through the rig protocol (:mod:`designcalc.diagnosis.sdofrig`). The registration order
below is the fitting order. Adding a mechanism: docs/architecture.md, "Adding a mechanism".

Parameter bounds are physical and wide: damping ratios up to 0.5 in the stage that holds the
initial angle, friction up to 10 % of the torque step, hysteresis factor 0–5, stiffness factor
0.5–2, spline stiffness 0.02–3 times the nominal (fitted on a logarithmic scale) and free play up
to five times the nominal or 3°, whichever is larger.
"""

from __future__ import annotations

from ..sdofrig import as_rig
from .base import (INITIAL_ANGLE, NONE, NUISANCES, REGISTRY, START_ANGLE, TORQUE_GAIN, TORQUE_LEVELS, TRIGGER_DELAY,
                   Candidate, Context, Mechanism, ParameterSpec, combine, register)
from .nuisances import (MAX_TRIGGER_DELAY, initial_angle_nuisance, start_angle_nuisance, torque_gain_nuisance,
                        torque_level_nuisance, trigger_delay_nuisance, with_nuisance)

# the vocabulary, in fitting order (each module registers its Mechanism on import)
from . import stage_damping, viscous_damping, coulomb_friction, hysteresis_level, stiffness_error  # noqa: E402,I001,F401
from . import spline_compliance  # noqa: E402,F401
from . import hysteresis_asymmetry  # noqa: E402,F401
from . import quadratic_drag, stribeck_friction  # noqa: E402,I001,F401


def mechanisms() -> tuple[Mechanism, ...]:
    """The registered mechanisms, in fitting order."""
    return tuple(REGISTRY.values())


def mechanism(name: str) -> Mechanism:
    """The registered mechanism ``name`` (KeyError for a name outside the vocabulary)."""
    return REGISTRY[name]


#: mechanisms of the vocabulary that a model may be unable to express, and why (see :func:`absent`)
ABSENT = {m.name: m.absent for m in REGISTRY.values() if m.absent}
#: the candidate builder of each mechanism, ``builder(model, context) -> list[Candidate]``
BUILDERS = {m.name: m.candidates for m in REGISTRY.values()}


def absent(model) -> dict[str, str]:
    """Mechanisms of the vocabulary that ``model`` cannot express, with the reason."""
    return {m.name: m.absent for m in REGISTRY.values() if m.absent and not m.expressed_by(model)}


def candidates(model, ctx: Context, names: tuple[str, ...] | None = None) -> list[Candidate]:
    """All candidates of the registered (or the named) mechanisms for this model."""
    out: list[Candidate] = []
    for name, m in REGISTRY.items():
        if names is None or name in names:
            out += m.candidates(model, ctx)
    return out


def vocabulary() -> tuple[str, ...]:
    """Names of the fit-able mechanisms (plus ``none``)."""
    return tuple(REGISTRY) + (NONE,)


def hints(structure: str, **fields) -> tuple[str, ...]:
    """The registered mechanisms' phrases for a residual ``structure`` (:attr:`Mechanism.hints`), by
    rank, formatted with ``fields`` (e.g. ``stage="III+"``)."""
    found = sorted((rank, phrase) for m in REGISTRY.values() for s, rank, phrase in m.hints if s == structure)
    return tuple(phrase.format(**fields) for _, phrase in found)


def case_patch(candidate: Candidate, nominal, values) -> dict:
    """The candidate's case patch for the fitted ``values``, with the keys the model kind implies
    (:meth:`designcalc.diagnosis.chainrig.ChainRig.implied_patch`: for a chain case the clutch's
    c_s [s] is also written explicitly when it is not zero, since a case's ``beta`` is relative to
    ω₁ of the chain, which a fitted spline or stage stiffness would change on reading)."""
    patch = dict(candidate.case_patch(values))
    for key, value in as_rig(nominal).implied_patch(lambda: candidate.build(nominal, values)).items():
        patch.setdefault(key, value)
    return patch


__all__ = ["ABSENT", "BUILDERS", "Candidate", "Context", "INITIAL_ANGLE", "MAX_TRIGGER_DELAY", "Mechanism", "NONE",
           "NUISANCES", "ParameterSpec", "REGISTRY", "START_ANGLE", "TORQUE_GAIN", "TORQUE_LEVELS", "TRIGGER_DELAY",
           "absent", "candidates", "case_patch", "combine", "hints", "initial_angle_nuisance", "mechanism",
           "mechanisms", "register", "start_angle_nuisance", "torque_gain_nuisance", "torque_level_nuisance",
           "trigger_delay_nuisance", "vocabulary", "with_nuisance"]
