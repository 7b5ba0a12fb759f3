"""The pre-damper stiffness sweep of a chain (Li 2015, Fig. 5).

:func:`predamper_sweep`: the clutch transient metric Δω_pp and δ_rattle of every mesh as functions
of a factor on the stage-I (pre-damper) stiffness, K_I = ε K_I,ref (Li 2015, Fig. 5 varies it from
0 to 2; :func:`designcalc.elements.variants.scale_stage_stiffness` keeps the other stages' slopes
and shifts them in torque). Definitions of the metrics in :mod:`designcalc.chain.metrics`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .elements import ClearanceContact, ClutchDamperCoupling
from .metrics import clutch_transient_metric, rattle_metrics
from ..elements.variants import scale_stage_stiffness
from ..errors import InputError


@dataclass(frozen=True)
class SweepPoint:
    """One point of :func:`predamper_sweep`."""

    factor: float
    clutch_metric: float
    rattle_percent: dict


def predamper_sweep(model, factors, clutch: str | None = None, duration: float = 1.5,
                    sample_period: float = 2e-4, start: float = 0.0, end: float | None = None,
                    **solver_options) -> list[SweepPoint]:
    """Clutch transient metric Δω_pp [rad/s] and δ_rattle [%] of every mesh versus the pre-damper
    stiffness factor (Li 2015, Fig. 5), each from a full nonlinear simulation.

    Parameters
    ----------
    model : ChainModel
    factors : iterable of float
        Pre-damper stiffness factors ε [-] (Li 2015 uses 0 to 2).
    clutch : str, optional
        Clutch-damper coupling to vary (default: the first).
    duration, sample_period : float
        Simulation length and sampling [s].
    start, end : float
        Metric window [s].
    """
    from .solver import simulate_chain

    names = [c.name for c in model.couplings if isinstance(c, ClutchDamperCoupling)]
    if not names:
        raise InputError("clutch", None, "the chain has no clutch damper")
    clutch = clutch or names[0]
    if clutch not in names:
        raise InputError("clutch", clutch, f"must be one of {names}")
    el = [c for c in model.couplings if c.name == clutch][0]
    meshes = [c.name for c in model.couplings if isinstance(c, ClearanceContact)]
    out = []
    for f in factors:
        varied = model.replace_coupling(clutch, dataclasses.replace(el, damper=scale_stage_stiffness(el.damper, 1, f)))
        r = simulate_chain(varied, duration, sample_period, **solver_options)
        out.append(SweepPoint(factor=float(f), clutch_metric=clutch_transient_metric(r, clutch, start, end),
                              rattle_percent={m: rattle_metrics(r, m, start, end).contact_lost_share_percent
                                              for m in meshes}))
    return out
