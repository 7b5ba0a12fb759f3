"""``spline_compliance``: a compliant spline contact with backlash (Saleh 2015, Eq. 6): contact
stiffness K [N·m/rad] and total free play b [rad].

Case keys: ``stiffness`` and ``backlash`` of the chain's ``contact`` coupling (chain cases only:
the single-inertia sdof-step model has a rigid spline, the mechanism is absent there)."""

from __future__ import annotations

import dataclasses
import math

from ..sdofrig import as_rig
from .base import Candidate, Context, Mechanism, ParameterSpec, register


def candidates(model, ctx: Context) -> list[Candidate]:
    """Contact stiffness K and total free play b of each spline contact (Saleh 2015, Eq. 6): K from
    0.02 to 3 times the nominal (fitted on log K), b from 0 to five times the nominal or 3°,
    whichever is larger; none for a model without contacts."""
    out = []
    contacts = as_rig(model).contacts
    for c in contacts:
        k0, b0 = float(c.stiffness), float(c.backlash)
        b_hi = max(5.0 * b0, math.radians(3.0))
        k_spec = ParameterSpec("spline_stiffness", "N·m/rad", 0.02 * k0, 3.0 * k0, k0,
                               tuple(sorted({0.05 * k0, 0.2 * k0, k0})), log=True)
        b_grid = sorted({b0, 0.0, math.radians(0.25), math.radians(0.5), math.radians(1.0), math.radians(2.0),
                         min(2.0 * b0, b_hi)})
        b_spec = ParameterSpec("spline_backlash", "rad", 0.0, b_hi, b0, tuple(b_grid))

        def build(m, v, name=c.name):
            return m.with_coupling(dataclasses.replace(m.coupling(name), stiffness=float(v[0]),
                                                       backlash=float(v[1])))

        def patch(v, name=c.name):
            return {f"couplings.{name}.stiffness": float(v[0]), f"couplings.{name}.backlash": float(v[1])}

        out.append(Candidate("spline_compliance", (k_spec, b_spec), build, patch,
                             variant=c.name if len(contacts) > 1 else None))
    return [dataclasses.replace(x, n_variants=len(out)) for x in out]


MECHANISM = register(Mechanism(
    name="spline_compliance",
    label="spline compliance and free play",
    candidates=candidates,
    equation=(r"T_{23} = K_{23}\,f(\theta_{2}-\theta_{3};\,b/2) + C_{23}\,(\dot{\theta}_{2}-\dot{\theta}_{3})"
              r"\ \text{in contact},\ 0\ \text{in the free play}"),
    description="compliant spline contact with total free play b: the fitted contact stiffness K_23 "
                "[N·m/rad] and free play b [rad] replace the case's (f is the dead-zone function)",
    citation="Saleh 2015, Eq. 6",
    status="RECON",
    words="the spline between the damper and the shaft is compliant and has free play: impacts in the free "
          "play and a lower frequency of the chain than its rigid spline gives",
    validity="a linear contact stiffness K from 0.02 to 3 times the case's with a dead zone of total free play b "
             "from 0 to five times the case's or 3°; needs a chain case with a spline 'contact' coupling",
    absent="needs a multi-inertia chain case with a spline 'contact' coupling (compliant "
           "contact with backlash, Saleh 2015 Fig. 5a); the single-inertia sdof-step model "
           "has a rigid spline",
    expressible=lambda rig: bool(rig.contacts),
))
