"""``coulomb_friction``: a constant dry friction T_c sgn(θ̇) of bearings and seals, independent of
the stage (Krak 2016, Eq. 15 with an added term); T_c [N·m] total.

Case key: ``[friction] coulomb_torque`` (sdof-step) or the chain clutch's ``coulomb_torque`` (a
chain clutch's case value is already inside its H: only an addition is fitted)."""

from __future__ import annotations

import numpy as np

from ..sdofrig import as_rig
from .base import Candidate, Context, Mechanism, ParameterSpec, grid, register


def candidates(model, ctx: Context) -> list[Candidate]:
    """One candidate: T_c [N·m] from the case's fixed part (0, or a chain clutch's value) up by the
    largest of 10 % of the torque step, three times the largest hysteresis torque, twice the case's
    T_c and 1e-3 N·m."""
    h_max = float(np.max(model.damper.hysteresis_torques)) if len(model.damper.hysteresis_torques) else 0.0
    rig = as_rig(model)
    nom, lower = rig.coulomb_range(ctx)
    upper = max(0.1 * ctx.torque_step, 3.0 * h_max, 2 * nom, 1e-3)
    spec = ParameterSpec("coulomb_torque", "N·m", lower, lower + upper, nom, grid(lower, lower + 0.3 * upper, nom))
    key = rig.coulomb_key

    def build(m, v):
        return as_rig(m).with_coulomb_torque(float(v[0]), lower)

    return [Candidate("coulomb_friction", (spec,), build, lambda v: {key: float(v[0])})]


MECHANISM = register(Mechanism(
    name="coulomb_friction",
    label="Coulomb friction",
    candidates=candidates,
    equation=(r"J\ddot{\theta} + C\,\dot{\theta} + T_{D}(\theta,\dot{\theta}) "
              r"+ T_{c}\,\mathrm{sgn}(\dot{\theta}) = T(t)"),
    description="a constant dry-friction torque T_c [N·m] independent of the stage (bearings, seals) "
                "added to the single-inertia model (chain case: added to the clutch damper's H, the "
                "same law between its two ends)",
    citation="Krak 2016, Eq. 15 with an added term",
    status="DERIVED",
    words="a constant dry friction opposes the motion in every stage (bearings, seals): the swings shrink "
          "by a constant step per cycle and the motion stops early, off the static angle",
    validity="a constant T_c sgn(θ̇) with stick below it, T_c up to the largest of 10 % of the torque step and "
             "three times the damper's largest hysteresis torque; a friction that varies with speed "
             "(Stribeck) or with the stage is outside it",
))
