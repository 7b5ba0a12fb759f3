"""``stiffness_error``: one stage's stiffness × f [-] (:func:`designcalc.elements.variants.scale_stage_stiffness`:
the slope scaled about the stage's end nearest θ = 0, the curve beyond shifted to stay continuous;
Krak 2016, Eq. 17).

Case key: ``[damper] stage_stiffness_scale = [["III+", f]]`` (sdof-step) or the chain clutch's
``damper.stage_stiffness_scale``."""

from __future__ import annotations

import dataclasses

from ...elements.variants import scalable_stages, scale_stage_stiffness
from .base import Candidate, Context, Mechanism, ParameterSpec, damper_key, register, set_damper


def candidates(model, ctx: Context) -> list[Candidate]:
    """One candidate per scalable stage the measured motion visits, f [-] from 0.5 to 2 (a
    discrete choice of ``n_variants`` stages)."""
    stages = [s for s in scalable_stages(model.damper) if s in ctx.visited_stages]
    key = damper_key(model, "stage_stiffness_scale")
    out = []
    for stage in stages:
        spec = ParameterSpec("stiffness_scale", "-", 0.5, 2.0, 1.0,
                             (0.6, 0.75, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.3, 1.6))

        def build(m, v, stage=stage):
            return set_damper(m, scale_stage_stiffness(m.damper, stage, float(v[0])))

        def patch(v, stage=stage):
            return {key: [[stage, float(v[0])]]}

        out.append(Candidate("stiffness_error", (spec,), build, patch, variant=stage))
    return [dataclasses.replace(c, n_variants=len(out)) for c in out]


MECHANISM = register(Mechanism(
    name="stiffness_error",
    label="stage stiffness error",
    candidates=candidates,
    equation=r"K_{D}(\theta) \to f\,K_{D}(\theta)\ \text{in one stage}",
    description="one stage's stiffness scaled by the fitted factor f [-] about its end nearest theta = 0, "
                "the curve beyond shifted to stay continuous",
    citation="Krak 2016, Eq. 17",
    status="DERIVED",
    words="one stage of the damper is stiffer or softer than the case says: its natural frequency and the "
          "static angles in it are off",
    validity="one stage's slope scaled by f from 0.5 to 2 with the breakpoint angles kept, only for a stage the "
             "measured motion visits; a wrong breakpoint angle or preload is outside it",
    hints=(("natural_frequency", 1, "stiffness_error"), ("stage", 1, "its stiffness (stiffness_error in {stage})")),
))
