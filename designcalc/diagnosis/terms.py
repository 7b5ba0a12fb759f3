"""Discovered terms: the diagnosis' data-driven extension when its vocabulary leaves structure.

When the named mechanisms (both stages of :func:`designcalc.diagnosis.core.run_diagnosis`) leave a
record not ``explained``, the diagnosis tries the interpretable terms of
:mod:`designcalc.elements.extra_torque` (friction and viscous terms built from θ, θ̇, sgn θ̇, the
elastic torque T_K(θ), the angle and the stage membership, an exponential velocity scale) on top of
the mechanisms it named: each term is one candidate with one coefficient, fitted by simulation
through the same measurement model, noise model and training windows as every mechanism, and a
sparse set is selected by the same evidence rules (forward selection with ΔBIC on the training
windows and Δχ² on the held-out ones, at most :data:`MAX_TERMS` terms, backward elimination). The
selected terms are refitted on all the data with the mechanisms and reported as ``extension`` in
diagnosis.json; the extended case carries them as ``[[extra_torque]]`` tables.

This deviates from a regression of the residual torque J θ̈ − T + T_model on the term library
(sequentially thresholded least squares): that regression needs θ̈ and θ from the measured
signals, i.e. a differentiated or integrated noisy velocity behind the acquisition chain's filters,
while a simulated candidate goes through the measurement model exactly. Each term costs one
one-parameter fit (a few dozen simulations of about a millisecond), so the search is affordable
by simulation.

Terms are not causes: ``causes`` never lists them, and a record explained only with them gets the
verdict ``extended`` (said plainly as data-driven). Chain rigs have no terms (their solver has no
extra torque). Candidate names are ``term:<name>`` (:data:`PREFIX`); the parameter of each is named
by its label (``load_friction``, ``stage_viscous[III+]``).
"""

from __future__ import annotations

import math

from ..elements.extra_torque import STAGED, TERMS, ExtraTerm
from .mechanisms.base import Candidate, Context, ParameterSpec
from .sdofrig import as_rig

#: the prefix of a term candidate's cause
PREFIX = "term:"
#: at most this many terms are selected at once
MAX_TERMS = 3
#: a friction term's coefficient bound: its torque at the record's scales up to this share of the
#: torque step [-]
FRICTION_SHARE = 0.3
#: a velocity term's bound: its torque at the speed scale up to this share of the critical
#: damping's torque 2√(J K_o)·ω_s [-]
VISCOUS_SHARE = 0.5
#: ``friction_rise``'s velocity scale v₀ relative to the speed scale [-]
RISE_VELOCITY = 0.3


def is_term(cause: str) -> bool:
    """Whether ``cause`` is a discovered term's candidate (``term:<name>``)."""
    return cause.startswith(PREFIX)


def candidates(model, ctx: Context) -> list[Candidate]:
    """One candidate per term of :data:`~designcalc.elements.extra_torque.TERMS` (per visited stage
    for a stage term, counted as variants of a discrete choice) on a rig whose solver takes extra
    torque (the single-inertia rig); none on a chain rig.

    Coefficient bounds, from the record's scales (torque step ΔT, reference stiffness K_o, angle
    scale θ_s = ΔT/K_o, speed scale ω_s = the largest measured speed, critical damping
    C_crit = 2√(J K_o)): a friction term's torque up to :data:`FRICTION_SHARE`·ΔT at θ_s (or at the
    load ΔT), a velocity term's up to :data:`VISCOUS_SHARE`·C_crit·ω_s at ω_s. Every coefficient
    starts at 0 (the model without the term)."""
    rig = as_rig(model)
    if not getattr(rig, "extra_torque", False):
        return []
    from .mechanisms.quadratic_drag import _speed

    dT = max(ctx.torque_step, 1e-9)
    K = ctx.reference_stiffness
    theta_s = dT / K
    w = max(_speed(model, ctx), 1e-9)
    friction = FRICTION_SHARE * dT
    viscous = VISCOUS_SHARE * 2.0 * math.sqrt(model.inertia * K) * w
    scale = {"load_friction": friction / dT, "angle_friction": friction / theta_s, "stage_friction": friction,
             "friction_rise": friction, "cubic_damping": viscous / w ** 3, "load_damping": viscous / (w * dT),
             "angle_damping": viscous / (w * theta_s), "stage_viscous": viscous / w}
    stages = [s.short for s in model.damper.stages if not s.preload and s.short in ctx.visited_stages]
    out = []
    for name in TERMS:
        upper = float(scale[name])
        variants = stages if name in STAGED else [None]
        for stage in variants:
            term = ExtraTerm(name, 0.0, stage=stage, velocity=RISE_VELOCITY * w if name == "friction_rise" else None)
            spec = ParameterSpec(term.label, term.unit, 0.0, upper, 0.0, (0.0, 0.02 * upper, 0.1 * upper))
            out.append(_candidate(term, spec, len(variants)))
    return out


def _candidate(term: ExtraTerm, spec: ParameterSpec, n_variants: int) -> Candidate:
    def build(m, v):
        return as_rig(m).with_extra_torque((ExtraTerm(term.term, float(v[0]), term.stage, term.velocity),))

    def patch(v):
        return {"extra_torque": [ExtraTerm(term.term, float(v[0]), term.stage, term.velocity).row()]}

    return Candidate(PREFIX + term.term, (spec,), build, patch, variant=term.stage, n_variants=n_variants,
                     term=term)


def extension(final) -> list[dict]:
    """The ``extension`` entries of diagnosis.json for the fit ``final``: each selected term's
    ``term``, ``stage``/``velocity`` when it has one, ``expression`` (the basis function), ``value``,
    ``stderr``, ``unit`` and ``description`` in words; [] when it has no term."""
    if final is None or final.candidate is None:
        return []
    out = []
    i = 0
    for part in final.candidate.parts:
        k = len(part.parameters)
        if is_term(part.cause):
            t = part.term
            entry = {"term": t.term, "expression": t.expression, "value": float(final.values[i]),
                     "stderr": float(final.stderr[i]), "unit": t.unit,
                     "description": f"{TERMS[t.term][3]} (data-driven: a term outside the physical vocabulary)"}
            if t.stage is not None:
                entry["stage"] = t.stage
            if t.velocity is not None:
                entry["velocity"] = t.velocity
            out.append(entry)
        i += k
    return out
