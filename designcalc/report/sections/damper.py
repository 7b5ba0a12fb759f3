"""Report section "Clutch damper" (any case whose model has a clutch damper as ``.damper``): the
stage table and the quasi-static curve with loading and unloading branches, drawn from the bundle's
:class:`designcalc.app.damper.DamperReport`."""

from __future__ import annotations

import math

from ..blocks import Column, Section, Table, Value
from ..figures import figure_block, pyplot

DEG = 180.0 / math.pi


def damper_figure(curves, operating=()):
    """Quasi-static curve (loading T_K + H, unloading T_K − H, elastic T_K) [deg, N·m] of a
    :class:`designcalc.app.damper.DamperCurves`, with the ``operating`` points (angle, torque, label)."""
    plt = pyplot()
    (th_l, t_l), (th_u, t_u), (grid, elastic) = curves.loading, curves.unloading, curves.elastic
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    ax.plot(grid * DEG, elastic, color="0.45", ls="--", lw=1.0, label="elastic torque $T_K$ (Eq. 17)")
    ax.plot(th_l * DEG, t_l, color="#c0392b", lw=1.6, label="loading $T_K + H$ (θ increasing)")
    ax.plot(th_u * DEG, t_u, color="#2471a3", lw=1.6, label="unloading $T_K - H$ (θ decreasing)")
    for x in curves.breakpoints:
        ax.axvline(x * DEG, color="0.7", lw=0.6, ls=":")
    for angle, torque, label in operating:
        ax.plot([angle * DEG], [torque], "o", color="k", ms=4)
        ax.annotate(label, (angle * DEG, torque), textcoords="offset points", xytext=(5, -12), fontsize=8)
    ax.set_xlabel("relative angle θ [deg]")
    ax.set_ylabel("torque [N·m]")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def section(bundle) -> Section | None:
    """The damper section, or None when the case's model has no clutch damper."""
    data = bundle.damper
    if data is None:
        return None
    fig = figure_block(damper_figure(data.curves, data.operating),
                       "Quasi-static curve of the clutch damper: loading and unloading branches "
                       "(Krak 2016, Eqs. 16–18; Eq. 18 as corrected); dotted lines are the "
                       "breakpoints of T_K.")
    stages = Table(
        columns=[Column("Stage (datasheet)"), Column("Datasheet"), Column("Krak 2016"), Column("From", "angle"),
                 Column("To", "angle"), Column("Stiffness K", "stiffness"), Column("Preload jump", "torque")],
        rows=data.stage_rows,
        caption="Stages of the elastic curve: datasheet numbers (1, 2, 3 outward per side, 0 = clearance; a "
                "preload is the jump at the start of its stage; beyond the outermost breakpoint the last stage "
                "continues) and Krak 2016, Fig. 1 numerals (a preload is a stage of zero width; the "
                "extensions are stages of their own).")
    summary = Table(
        columns=[Column("Quantity"), Column("Value")],
        rows=[["stage damping c_s (Saleh 2015, Eq. 11)", Value(data.stage_damping, "time")],
              *([["clearance", "none"]] if data.clearance is None else
                [["clearance, coast end θ_0−", Value(data.clearance[0], "angle")],
                 ["clearance, drive end θ_0+", Value(data.clearance[1], "angle")]]),
              ["hysteresis energy of one quasi-static cycle over the plotted range, 2∫H dθ",
               Value(data.loop_energy, "energy")]],
        caption="")
    return Section(key="damper", title="Clutch damper", blocks=[fig, stages, summary],
                   references=["krak2016", "saleh2015"])
