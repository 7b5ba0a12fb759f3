"""``viscous_damping``: uniform viscous damping C θ̇ (Krak 2016, Eq. 15); C [N·m·s/rad] total (the
case's C plus the addition).

Case key: ``[damping] C`` (sdof-step) or the ``damping`` of the chain's viscous coupling in
parallel with the clutch (a new ``diagnosed_viscous`` coupling when there is none)."""

from __future__ import annotations

import math

from ..sdofrig import as_rig
from .base import Candidate, Context, Mechanism, ParameterSpec, grid, register


def candidates(model, ctx: Context) -> list[Candidate]:
    """One candidate: C [N·m·s/rad] from 0 to the case's C plus half the critical damping
    C_crit = 2√(J K_o) of the reference stage."""
    critical = 2.0 * math.sqrt(model.inertia * ctx.reference_stiffness)  # C_crit of the reference stage
    nom = model.damping
    spec = ParameterSpec("damping", "N·m·s/rad", 0.0, nom + 0.5 * critical, nom,
                         grid(0.0, nom + 0.1 * critical, nom))
    rig = as_rig(model)

    def build(m, v):
        return as_rig(m).with_viscous_damping(float(v[0]))

    return [Candidate("viscous_damping", (spec,), build, lambda v: rig.viscous_damping_patch(float(v[0])))]


MECHANISM = register(Mechanism(
    name="viscous_damping",
    label="viscous damping",
    candidates=candidates,
    equation=r"J\ddot{\theta} + C\,\dot{\theta} + T_{D}(\theta,\dot{\theta}) = T(t)",
    description="uniform viscous damping: the fitted C [N·m·s/rad] replaces the case's C",
    citation="Krak 2016, Eq. 15",
    status="SEED",
    words="a loss proportional to the speed in every stage (bearings, oil): the whole response decays "
          "faster or slower than the case's damping gives",
    validity="a linear viscous torque C θ̇ with C from 0 to the case's C plus half the critical damping of the "
             "reference stage; a loss that depends on the stage is stage_damping, one that depends on the "
             "speed's sign only is coulomb_friction",
    hints=(("natural_frequency", 3, "viscous_damping"),),
))
