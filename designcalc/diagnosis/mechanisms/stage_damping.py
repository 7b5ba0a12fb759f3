"""``stage_damping``: viscous damping in the damper springs, proportional to the local stage
stiffness (Saleh 2015, Eqs. 11–12): T_v = c_s K_D(θ) θ̇, c_s [s] (total, the case's c_s replaced).

Case key: ``[damper] stage_damping`` (sdof-step) or the chain clutch's ``damper.stage_damping``."""

from __future__ import annotations

import dataclasses

from .base import Candidate, Context, Mechanism, ParameterSpec, damper_key, grid, register, set_damper


def candidates(model, ctx: Context) -> list[Candidate]:
    """One candidate: c_s [s] from 0 to a damping ratio ζ_o = c_s ω_o / 2 of 0.5 in the reference
    stage (Saleh 2015, Eq. 12 with K_D = K_o), or twice the case's c_s."""
    upper = 2.0 * 0.5 / ctx.reference_frequency
    nom = model.damper.stage_damping
    spec = ParameterSpec("stage_damping", "s", 0.0, max(upper, 2 * nom), nom,
                         grid(0.0, 0.2 * upper, nom))
    key = damper_key(model, "stage_damping")

    def build(m, v):
        return set_damper(m, dataclasses.replace(m.damper, stage_damping=float(v[0])))

    return [Candidate("stage_damping", (spec,), build, lambda v: {key: float(v[0])})]


MECHANISM = register(Mechanism(
    name="stage_damping",
    label="stage damping",
    candidates=candidates,
    equation=r"T_{v} = c_{s}\,K_{D}(\theta)\,\dot{\theta},\quad c_{s} = \beta/\omega_{1}",
    description="viscous damping in the damper springs, proportional to the local stage stiffness K_D; "
                "c_s [s] is the fitted parameter (beta is dimensionless on the normalised time omega_1 t)",
    citation="Saleh 2015, Eqs. 11–12",
    status="DERIVED",
    words="the damper springs dissipate energy in proportion to the local stage stiffness: the decay is "
          "faster in the stiff stages than the case's damping gives",
    validity="a linear viscous loss c_s K_D(θ) θ̇ with c_s from 0 to a damping ratio of 0.5 in the stage "
             "holding the initial angle; a loss that grows with amplitude or speed faster than linearly "
             "(quadratic drag) is outside it",
    hints=(("natural_frequency", 2, "stage_damping"), ("stage", 3, "its damping (stage_damping)")),
))
