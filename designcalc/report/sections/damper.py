"""Report section "Clutch damper" (any case whose model has a clutch damper as ``.damper``): the
stage table and the quasi-static curve with loading and unloading branches
(:meth:`designcalc.elements.damper.ClutchDamper.quasi_static_loop`)."""

from __future__ import annotations

import math

import numpy as np

from ...elements.damper import ClutchDamper
from ...sdof.model import SdofStepModel
from ..blocks import Column, Section, Table, Value
from ..figures import figure_block, pyplot

DEG = 180.0 / math.pi

def _damper_of(case) -> ClutchDamper | None:
    damper = getattr(case.model, "damper", None)
    return damper if isinstance(damper, ClutchDamper) else None


def loop_range(damper: ClutchDamper, extra=()) -> tuple[float, float]:
    """Angle range [rad] of the quasi-static plot: the breakpoints (and ``extra`` angles) plus 8 %."""
    pts = np.concatenate([damper.elastic_angles, damper.hysteresis_angles, np.asarray(extra, float)])
    lo, hi = float(np.min(pts)), float(np.max(pts))
    pad = 0.08 * (hi - lo)
    return lo - pad, hi + pad


def _stage_rows(damper: ClutchDamper) -> list[list]:
    rows = []
    for st in damper.stages:
        rows.append([st.datasheet_label, st.datasheet_short, st.short,
                     None if not math.isfinite(st.lower) else st.lower,
                     None if not math.isfinite(st.upper) else st.upper,
                     None if st.preload else st.stiffness,
                     float(damper.elastic_torque(st.upper)) - float(damper.limits_at(st.upper)[0])
                     if st.preload else None])
    return rows


def damper_figure(damper: ClutchDamper, operating=()):
    """Quasi-static curve (loading T_K + H, unloading T_K − H, elastic T_K) [deg, N·m]."""
    plt = pyplot()
    lo, hi = loop_range(damper, [a for a, _, _ in operating])
    th_l, t_l, th_u, t_u = damper.quasi_static_loop(lo, hi, 600)
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    grid = np.linspace(lo, hi, 800)
    ax.plot(grid * DEG, damper.elastic_torque(grid), color="0.45", ls="--", lw=1.0,
            label="elastic torque $T_K$ (Eq. 17)")
    ax.plot(th_l * DEG, t_l, color="#c0392b", lw=1.6, label="loading $T_K + H$ (θ increasing)")
    ax.plot(th_u * DEG, t_u, color="#2471a3", lw=1.6, label="unloading $T_K - H$ (θ decreasing)")
    for x in np.unique(damper.elastic_angles):
        ax.axvline(x * DEG, color="0.7", lw=0.6, ls=":")
    for angle, torque, label in operating:
        ax.plot([angle * DEG], [torque], "o", color="k", ms=4)
        ax.annotate(label, (angle * DEG, torque), textcoords="offset points", xytext=(5, -12), fontsize=8)
    ax.set_xlabel("relative angle θ [deg]")
    ax.set_ylabel("torque [N·m]")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def section(ctx) -> Section | None:
    """The damper section, or None when the case's model has no clutch damper."""
    damper = _damper_of(ctx.case)
    if damper is None:
        return None
    operating = []
    model = ctx.case.model
    if isinstance(model, SdofStepModel):
        theta0, _ = model.initial_state()
        metrics = ctx.result("simulate").output.metrics
        operating = [(theta0, model.excitation.initial_torque, "initial (θ_o, T_o)"),
                     (metrics.theta_final, model.excitation.final_torque, "final (θ_f, T_f)")]
    lo, hi = loop_range(damper, [a for a, _, _ in operating])
    fig = figure_block(damper_figure(damper, operating),
                       "Quasi-static curve of the clutch damper: loading and unloading branches "
                       "(Krak 2016, Eqs. 16–18; Eq. 18 as corrected); dotted lines are the "
                       "breakpoints of T_K.")
    stages = Table(
        columns=[Column("Stage (datasheet)"), Column("Datasheet"), Column("Krak 2016"), Column("From", "angle"),
                 Column("To", "angle"), Column("Stiffness K", "stiffness"), Column("Preload jump", "torque")],
        rows=_stage_rows(damper),
        caption="Stages of the elastic curve: datasheet numbers (1, 2, 3 outward per side, 0 = clearance; a "
                "preload is the jump at the start of its stage; beyond the outermost breakpoint the last stage "
                "continues) and Krak 2016, Fig. 1 numerals (a preload is a stage of zero width; the "
                "extensions are stages of their own).")
    energy = damper.loop_energy(lo, hi)
    summary = Table(
        columns=[Column("Quantity"), Column("Value")],
        rows=[["stage damping c_s (Saleh 2015, Eq. 11)", Value(damper.stage_damping, "time")],
              *([["clearance", "none"]] if damper.clearance is None else
                [["clearance, coast end θ_0−", Value(damper.clearance[0], "angle")],
                 ["clearance, drive end θ_0+", Value(damper.clearance[1], "angle")]]),
              ["hysteresis energy of one quasi-static cycle over the plotted range, 2∫H dθ",
               Value(energy, "energy")]],
        caption="")
    return Section(key="damper", title="Clutch damper", blocks=[fig, stages, summary],
                   references=["krak2016", "saleh2015"])
