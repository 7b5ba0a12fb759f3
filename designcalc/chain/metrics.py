"""Metrics of a chain response: per-coupling torque extremes, gear-rattle metrics per contact and
the clutch transient metric (Li 2015, Fig. 5).

Definitions (Li 2015 names the metrics but does not define them in the text; these are ours):

* **Contact lost share** δ_rattle [%] of a clearance contact or gear mesh over a window
  [t_a, t_b]: 100 × (time with the contact open) / (t_b − t_a), measured exactly from the located
  open/close events. 0 % = permanent contact, 100 % = free flight throughout.
* **Impacts**: every contact closure after an opening. *Single-sided* when the contact closes on
  the side it opened from (the gear returns to the same flank), *double-sided* when it closes on
  the other flank (it crossed the whole backlash).
* **Clutch transient metric** Δω_pp [rad/s]: peak-to-peak of the relative velocity δ̇ across a
  clutch damper over the window (Li 2015 uses the relative velocity across the clutch damper as
  its transient measure, Fig. 3–5; the exact symbol was lost in extraction).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from .elements import ClearanceContact, ClutchDamperCoupling


@dataclass(frozen=True)
class RattleMetrics:
    """Rattle metrics of one contact over [start, end] [s]."""

    element: str
    start: float
    end: float
    contact_lost_share_percent: float
    n_impacts: int
    n_single_sided: int
    n_double_sided: int


def rattle_metrics(response, element: str, start: float = 0.0, end: float | None = None) -> RattleMetrics:
    """δ_rattle and impact counts of a clearance contact or gear mesh (see module docstring).

    Parameters
    ----------
    response : ChainResponse
    element : str
        Name of a ``ClearanceContact`` or ``GearMesh`` coupling.
    start, end : float
        Window [s] (default: the whole response).
    """
    end = float(response.t[-1]) if end is None else float(end)
    evs = [e for e in response.events if e.element == element and e.kind in ("contact_open", "contact_close")]
    # contact state at the start: from the mode at t = 0 (closed unless the first event closes it)
    d0 = float(response.relative(element)[0][0])
    c = response.model.couplings[response.coupling_index(element)]
    is_open = abs(d0) < c.half_gap * (1 - 1e-9) if c.half_gap > 0 else False
    if evs and evs[0].kind == "contact_close":
        is_open = True
    t_prev = 0.0
    lost = 0.0
    opened_side = None
    single = double = 0
    for e in evs:
        if is_open:
            lost += max(0.0, min(e.time, end) - max(t_prev, start))
        if e.kind == "contact_open":
            is_open = True
            opened_side = e.state
        else:
            is_open = False
            if start <= e.time <= end and opened_side is not None:
                if e.state == opened_side:
                    single += 1
                else:
                    double += 1
        t_prev = e.time
    if is_open:
        lost += max(0.0, end - max(t_prev, start))
    share = 100.0 * lost / (end - start) if end > start else float("nan")
    return RattleMetrics(element=element, start=start, end=end, contact_lost_share_percent=share,
                         n_impacts=single + double, n_single_sided=single, n_double_sided=double)


def clutch_transient_metric(response, element: str, start: float = 0.0, end: float | None = None) -> float:
    """Δω_pp = max δ̇ − min δ̇ across a clutch damper over [start, end] [rad/s]."""
    end = float(response.t[-1]) if end is None else float(end)
    _, dd = response.relative(element)
    sel = (response.t >= start) & (response.t <= end)
    return float(np.max(dd[sel]) - np.min(dd[sel]))


@dataclass(frozen=True)
class ChainMetrics:
    """Metrics of a chain response (SI)."""

    torque_max: dict = field(default_factory=dict)
    torque_min: dict = field(default_factory=dict)
    torque_peak_to_peak: dict = field(default_factory=dict)
    rattle: dict = field(default_factory=dict)
    clutch_relative_velocity_peak_to_peak: dict = field(default_factory=dict)
    event_counts: dict = field(default_factory=dict)
    energy_residual_max: float | None = None
    energy_scale: float | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def chain_metrics(response) -> ChainMetrics:
    m = response.model
    tq = response.coupling_torque
    names = [c.name for c in m.couplings]
    rattle = {}
    clutch = {}
    for e, c in enumerate(m.couplings):
        if isinstance(c, ClearanceContact):
            r = rattle_metrics(response, c.name)
            rattle[c.name] = {k: v for k, v in asdict(r).items() if k != "element"}
        if isinstance(c, ClutchDamperCoupling):
            clutch[c.name] = clutch_transient_metric(response, c.name)
    counts = {}
    for ev in response.events:
        counts[ev.kind] = counts.get(ev.kind, 0) + 1
    res_max = scale = None
    if np.all(np.isfinite(response.dissipated)):
        en = response.energy()
        res_max = float(np.max(np.abs(en["residual"])))
        scale = float(max(np.max(np.abs(en["kinetic"])), np.max(np.abs(en["potential"])),
                          np.max(np.abs(en["work_in"])), 1e-300))
    return ChainMetrics(
        torque_max={n: float(np.max(tq[e])) for e, n in enumerate(names)},
        torque_min={n: float(np.min(tq[e])) for e, n in enumerate(names)},
        torque_peak_to_peak={n: float(np.ptp(tq[e])) for e, n in enumerate(names)},
        rattle=rattle, clutch_relative_velocity_peak_to_peak=clutch, event_counts=counts,
        energy_residual_max=res_max, energy_scale=scale)
