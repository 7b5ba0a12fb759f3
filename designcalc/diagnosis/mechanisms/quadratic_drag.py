"""``quadratic_drag``: a drag torque c_q θ̇|θ̇| to ground (windage, oil churning), next to the
viscous C θ̇; c_q [N·m·s²/rad²] total (it replaces the case's ``quadratic_drag``).

Case key: ``[friction] quadratic_drag`` (sdof-step). A second-stage mechanism: no closed form, the
located slip segments of :mod:`designcalc.sdof.located` (about 10 times the closed form's time), so
it is fitted only when the first-stage vocabulary does not explain the record. Absent for chain
rigs (the chain solver has no velocity-dependent friction law)."""

from __future__ import annotations

import math

from ..sdofrig import as_rig
from .base import Candidate, Context, Mechanism, ParameterSpec, grid, register


def _speed(model, ctx: Context) -> float:
    """The speed scale [rad/s]: the largest measured |ω|, else ΔT/√(J K_o) (the peak speed of an
    undamped linear step response)."""
    if ctx.velocity_scale > 0 and math.isfinite(ctx.velocity_scale):
        return float(ctx.velocity_scale)
    return ctx.torque_step / math.sqrt(model.inertia * ctx.reference_stiffness)


def candidates(model, ctx: Context) -> list[Candidate]:
    """One candidate on a rig that solves velocity-dependent friction: c_q [N·m·s²/rad²] from 0 up
    by the larger of the case's c_q and the value whose equivalent viscous coefficient at the speed
    scale ω_s (c_q ω_s) is half the critical damping C_crit = 2√(J K_o) of the reference stage
    (the bound of ``viscous_damping``); none for a chain rig."""
    rig = as_rig(model)
    if not getattr(rig, "velocity_friction", False):
        return []
    critical = 2.0 * math.sqrt(model.inertia * ctx.reference_stiffness)
    nom = float(getattr(model, "quadratic_drag", 0.0))
    upper = max(2.0 * nom, 0.5 * critical / max(_speed(model, ctx), 1e-9))
    spec = ParameterSpec("quadratic_drag", "N·m·s²/rad²", 0.0, upper, nom, grid(0.0, 0.2 * upper, nom))

    def build(m, v):
        return as_rig(m).with_quadratic_drag(float(v[0]))

    return [Candidate("quadratic_drag", (spec,), build, lambda v: {"friction.quadratic_drag": float(v[0])})]


MECHANISM = register(Mechanism(
    name="quadratic_drag",
    label="quadratic drag",
    candidates=candidates,
    equation=(r"J\ddot{\theta} + C\,\dot{\theta} + c_{q}\,\dot{\theta}\,|\dot{\theta}| "
              r"+ T_{D}(\theta,\dot{\theta}) = T(t)"),
    description="a drag torque to ground growing with the square of the speed: the fitted c_q "
                "[N·m·s²/rad²] replaces the case's (0 by default)",
    citation="Armstrong-Hélouvry 1994, Eq. 2.8 (fluid drag term)",
    status="DERIVED",
    words="a loss growing with the square of the speed (windage, oil churning): the fast first swings "
          "are damped much more than the slow late ones, unlike a viscous loss",
    validity="a drag c_q θ̇|θ̇| with c_q from 0 to the value whose equivalent viscous coefficient at the "
             "largest measured speed is half the critical damping of the reference stage, single-inertia "
             "rigs only",
    absent="needs the single-inertia sdof-step model (its located solver has the drag term); "
           "the chain solver has no velocity-dependent friction law",
    expressible=lambda rig: bool(getattr(rig, "velocity_friction", False)),
    second_stage=True,
))
