"""``stribeck_friction``: dry friction of bearings and seals that falls from a breakaway level
T_s at rest to a kinetic level T_c with speed, F(θ̇) = sgn(θ̇)[T_c + (T_s − T_c)
exp(−(|θ̇|/v_s)^δ)], stick held up to T_s (Armstrong-Hélouvry 1994); T_c, T_s [N·m] and v_s
[rad/s] (fitted on log v_s), δ the case's ``stribeck_exponent`` (2 by default).

Case keys: ``[friction] coulomb_torque`` (T_c), ``static_friction_torque`` (max(T_s, T_c)) and
``stribeck_velocity``. It sets the Coulomb level, so it is never combined with
``coulomb_friction`` (:attr:`~.base.Mechanism.excludes`). A second-stage mechanism (the
located slip segments of :mod:`designcalc.sdof.located`, about 10 times the closed form's time). Absent for chain rigs."""

from __future__ import annotations

import math

import numpy as np

from ..sdofrig import as_rig
from .base import Candidate, Context, Mechanism, ParameterSpec, grid, register
from .quadratic_drag import _speed


def candidates(model, ctx: Context) -> list[Candidate]:
    """One candidate on a rig that solves velocity-dependent friction: the kinetic level T_c from
    0 up by the largest of 10 % of the torque step, three times the largest hysteresis torque,
    twice the case's T_c and 1e-3 N·m (the bound of ``coulomb_friction``), the breakaway level T_s
    from 0 to twice that, v_s from 1e-3 to 1 times the speed scale (the largest measured |ω|) on a
    log scale; none for a chain rig."""
    rig = as_rig(model)
    if not getattr(rig, "velocity_friction", False):
        return []
    h_max = float(np.max(model.damper.hysteresis_torques)) if len(model.damper.hysteresis_torques) else 0.0
    tc0 = float(model.coulomb_torque)
    ts0 = float(model.static_friction_torque) if model.static_friction_torque is not None else tc0
    upper = max(0.1 * ctx.torque_step, 3.0 * h_max, 2 * tc0, 1e-3)
    w = max(_speed(model, ctx), 1e-6)
    v_lo, v_hi = 1e-3 * w, w
    v0 = float(model.stribeck_velocity) if model.stribeck_velocity is not None else math.sqrt(v_lo * v_hi) * 0.3
    v0 = min(max(v0, v_lo), v_hi)
    kinetic = ParameterSpec("kinetic_friction_torque", "N·m", 0.0, upper, tc0, grid(0.0, 0.3 * upper, tc0, 3))
    static = ParameterSpec("static_friction_torque", "N·m", 0.0, 2.0 * upper, ts0,
                           grid(0.0, 0.6 * upper, ts0, 3))
    velocity = ParameterSpec("stribeck_velocity", "rad/s", v_lo, v_hi, v0,
                             tuple(sorted({v0, 0.01 * w, 0.03 * w, 0.1 * w})), log=True)

    def build(m, v):
        return as_rig(m).with_stribeck(float(v[0]), float(v[1]), float(v[2]))

    def patch(v):
        return {"friction.coulomb_torque": float(v[0]),
                "friction.static_friction_torque": max(float(v[1]), float(v[0])),
                "friction.stribeck_velocity": float(v[2])}

    return [Candidate("stribeck_friction", (kinetic, static, velocity), build, patch)]


MECHANISM = register(Mechanism(
    name="stribeck_friction",
    label="Stribeck friction",
    candidates=candidates,
    equation=(r"J\ddot{\theta} + C\,\dot{\theta} + T_{D}(\theta,\dot{\theta}) + \mathrm{sgn}(\dot{\theta})"
              r"\left[T_{c} + (T_{s}-T_{c})\,e^{-(|\dot{\theta}|/v_{s})^{\delta}}\right] = T(t)"),
    description="dry friction of bearings and seals falling from the breakaway torque T_s [N·m] at rest "
                "to the kinetic torque T_c [N·m] above the Stribeck velocity v_s [rad/s] (δ the case's "
                "exponent, 2 by default); the fitted T_c, T_s, v_s replace the case's",
    citation="Armstrong-Hélouvry 1994, Eq. 2.8",
    status="DERIVED",
    words="the bearings and seals stick harder than they slide (stiction with a Stribeck fall): the rig "
          "stops early and far off the static angle, and each slow reversal is braked more than the fast "
          "swings",
    validity="a kinetic T_c up to the largest of 10 % of the torque step and three times the damper's "
             "largest hysteresis torque, a breakaway T_s ≥ T_c up to twice that and v_s from 1e-3 to 1 "
             "times the largest measured speed, single-inertia rigs only",
    absent="needs the single-inertia sdof-step model (its located solver has the Stribeck law); "
           "the chain solver has no velocity-dependent friction law",
    expressible=lambda rig: bool(getattr(rig, "velocity_friction", False)),
    excludes=("coulomb_friction",),
    second_stage=True,
))
