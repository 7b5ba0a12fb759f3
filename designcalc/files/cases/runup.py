"""Schema of the start-up transient case (``model = "runup-sdof"``).

The ``[runup]`` table holds the dimensionless parameters of the [RECON] start-up model of Li 2015
(:class:`designcalc.runup.model.RunupParams`)::

    [runup]
    zeta = 0.03                # ζ, viscous damping ratio of the stage-II mode
    stiffness_ratio = 1.0      # η = K_I/K_II, in (0, 1]
    transition = 1.0           # φ, stage bound
    preload = 0.0              # Tp (optional, default 0)
    hysteresis = 0.05          # Th, main-spring hysteresis (optional, default 0)
    mean_torque = 1.0          # γm
    alternating_torque = 0.2   # γa
    sweep_rate = 0.001         # ᾱ > 0
    direction = "up"           # up | down (optional, default "up")
    start_frequency = 0.2      # Ω̄ at t̄ = 0
    end_frequency = 1.8        # Ω̄ at the end (> start for up, < start for down)

See ``docs/runup.md``.
"""

from __future__ import annotations

from typing import Literal

from ...runup.model import RunupParams
from . import register_model
from .common import CaseInfo, Dimensionless, Table


class RunupTable(Table):
    zeta: Dimensionless
    stiffness_ratio: Dimensionless
    transition: Dimensionless
    preload: Dimensionless = 0.0
    hysteresis: Dimensionless = 0.0
    mean_torque: Dimensionless
    alternating_torque: Dimensionless
    sweep_rate: Dimensionless
    direction: Literal["up", "down"] = "up"
    start_frequency: Dimensionless
    end_frequency: Dimensionless


class RunupDocument(Table):
    case: CaseInfo
    runup: RunupTable


@register_model("runup-sdof", RunupDocument)
def build(doc: RunupDocument) -> RunupParams:
    """Build the :class:`~designcalc.runup.model.RunupParams` of a validated document (every
    bad value raises InputError naming ``runup.<field>``)."""
    r = doc.runup
    return RunupParams(zeta=r.zeta, stiffness_ratio=r.stiffness_ratio, transition=r.transition,
                       preload=r.preload, hysteresis=r.hysteresis, mean_torque=r.mean_torque,
                       alternating_torque=r.alternating_torque, sweep_rate=r.sweep_rate,
                       direction=r.direction, start_frequency=r.start_frequency,
                       end_frequency=r.end_frequency)
