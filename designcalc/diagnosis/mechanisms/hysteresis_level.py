"""``hysteresis_level``: the damper hysteresis k·H(θ) instead of H(θ) (Krak 2016, Eq. 16); k [-]
relative to the case.

Case key: ``[damper] hysteresis_scale`` (sdof-step) or the chain clutch's ``damper.hysteresis_scale``
(written as the case's scale × k)."""

from __future__ import annotations

import numpy as np

from .base import Candidate, Context, Mechanism, ParameterSpec, damper_key, grid, register, set_damper


def candidates(model, ctx: Context) -> list[Candidate]:
    """One candidate, k [-] from 0 to 5, when the damper has a hysteresis; none otherwise."""
    if not np.any(model.damper.hysteresis_torques > 0):
        return []
    spec = ParameterSpec("hysteresis_scale", "-", 0.0, 5.0, 1.0, grid(0.0, 3.0, 1.0, 7))
    base = ctx.hysteresis_scale
    key = damper_key(model, "hysteresis_scale")

    def build(m, v):
        return set_damper(m, m.damper.scaled(hysteresis_scale=float(v[0])))

    return [Candidate("hysteresis_level", (spec,), build, lambda v: {key: base * float(v[0])})]


MECHANISM = register(Mechanism(
    name="hysteresis_level",
    label="hysteresis level",
    candidates=candidates,
    equation=r"T_{D} = T_{K}(\theta) + k\,H(\theta)\,\Psi(\dot{\theta})",
    description="the damper hysteresis scaled by the fitted factor k [-]",
    citation="Krak 2016, Eq. 16",
    status="DERIVED",
    words="the damper's friction hysteresis is larger or smaller than the case's by one factor in every stage",
    validity="the case's hysteresis curve H(θ) scaled by one factor k from 0 to 5 (its shape per stage kept); "
             "a damper without hysteresis has no candidate",
    hints=(("stage", 2, "its hysteresis (hysteresis_level)"),),
))
