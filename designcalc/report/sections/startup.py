"""Report section "Start-up run-up in engineering units": the dimensional run-up of a chain start-up
case through Li 2015, Eq. 7 — E_max in degrees, the time, flywheel speed and firing frequency at the
peak, the envelope against time with the flywheel speed in rpm, the dimensional and dimensionless
figures and the comparison with the dimensionless model (from
:func:`designcalc.app.report_data.startup_report_data`)."""

from __future__ import annotations

from ..blocks import Column, Paragraph, Section, Table, Value
from ..equations import equation_blocks
from ..figures import figure_block, pyplot

RAD_TO_DEG = 57.29577951308232
RPM_PER_RAD_S = 9.549296585513721


def section(bundle) -> Section | None:
    """The start-up section of a ``chain`` case with a start-up drive (a driven flywheel with a
    firing order driving a clutch damper)."""
    if bundle.startup is None:
        return None
    return startup_section(bundle.startup)


def _hz(w):
    return None if w is None else w / 6.283185307179586


def startup_section(data: dict) -> Section:
    """Section "Start-up run-up" from the data of :func:`designcalc.app.report_data.startup_report_data`."""
    d = data["numbers"]
    dim = d["dimensional"]
    blocks: list = []
    for text in (data.get("labels") or {}).values():
        blocks.append(Paragraph(str(text), emphasis=True))
    lump = d["lumping"]
    if lump["rigid_couplings"]:
        blocks.append(Paragraph(
            f"The transmission is lumped with the clutch hub '{lump['hub']}' (Li 2015, Eq. 7): the couplings "
            f"{', '.join(lump['rigid_couplings'])} are taken as rigid, giving I_eq = {dim['inertia']:.4g} kg·m² and "
            f"the drag torque T_d = {dim['drag_torque']:.4g} N·m reflected to the hub."))
    else:
        blocks.append(Paragraph(f"The case is already the lumped SDOF of Li 2015, Eq. 7: hub '{lump['hub']}' with "
                                f"I_eq = {dim['inertia']:.4g} kg·m², driven by the flywheel '{lump['flywheel']}'."))
    rows = [
        ["E_max of the clutch deflection (numerical)", Value(d["Emax"], "angle")],
        ["time of E_max", Value(d["t_p"], unit="s")],
        ["time of E_max", Value(d["t_p"], "time")],
        ["flywheel speed at E_max (firing-cycle mean)", Value(d["flywheel_speed_at_peak"], unit="rpm")],
        ["firing frequency at E_max (order " + f"{d['firing_order']:g})", Value(d["firing_frequency_at_peak_hz"],
                                                                              "frequency")],
    ]
    if d.get("Emax_formula") is not None:
        rows += [
            ["E_max, dimensionless model (integrated, mapped back)", Value(d["Emax_dimensionless_model"], "angle")],
            ["firing frequency at E_max, dimensionless model", Value(_hz(d["Omega_p_dimensionless_model"]),
                                                                     "frequency")],
            ["E_max, formula estimate", Value(d["Emax_formula"], "angle")],
            ["firing frequency at E_max, formula estimate", Value(d["firing_frequency_formula_hz"], "frequency")],
            ["formula error on E_max", f"{100 * d['formula_error']:+.1f} %"],
            ["E_max, nonlinear slow flow", Value(d["Emax_slowflow"], "angle")],
        ]
    blocks.append(Table(columns=[Column("Result"), Column("Value")], rows=rows,
                        caption="Passage through resonance of the start-up: maximum envelope of the clutch deflection, "
                                "when and at which speed it occurs, and the dimensionless model's estimate."))
    for w in d.get("warnings") or ():
        blocks.append(Paragraph(f"Warning: {w}", emphasis=True))
    notes = d.get("notes") or ()
    if notes:
        blocks.append(Paragraph("Where Li's two-stage dimensionless model differs from this case: "
                                + "; ".join(notes) + ".", emphasis=True))
    p = d.get("parameters") or {}
    figures = [
        ["lumped inertia I_eq", Value(dim["inertia"], "inertia"), "—", ""],
        ["stage-I stiffness K_I", Value(dim["stiffness_I"], "stiffness"), p.get("stiffness_ratio"), "η = K_I/K_II"],
        ["stage-II stiffness K_II", Value(dim["stiffness_II"], "stiffness"), None, "normalizes the torques"],
        ["natural frequency, stage II, ω1 = √(K_II/I_eq)", Value(dim["natural_frequency_hz"], "frequency"), 1.0,
         "normalizes the time, t̄ = ω1 t"],
        ["stage bound φ", Value(dim["transition"], "angle"), p.get("transition"), "φ [rad]"],
        ["preload T_p", Value(dim["preload"], "torque"), p.get("preload"), "Tp = T_p/K_II"],
        ["stage-II hysteresis T_h", Value(dim["hysteresis"], "torque"), p.get("hysteresis"), "Th = T_h/K_II"],
        ["viscous damping C", Value(dim["damping"], "damping"), p.get("zeta"), "ζ = C/(2√(K_II I_eq))"],
        ["mean torque I_eq α_m + T_d at E_max", Value(dim["mean_torque"], "torque"), p.get("mean_torque"),
         "γm = T_m/K_II"],
        ["alternating torque I_eq θ̈_f amplitude at E_max", Value(dim["forcing_amplitude"], "torque"),
         p.get("alternating_torque"), "γa = T_a/K_II"],
        ["firing-frequency sweep rate α", Value(dim["sweep_rate"], "angular_acceleration"), p.get("sweep_rate"),
         "ᾱ = α/ω1²"],
    ]
    if p:
        figures.append(["sweep window, firing frequency", f"{_hz(d['dimensional']['natural_frequency']) * p['start_frequency']:.4g}"
                        f"–{_hz(d['dimensional']['natural_frequency']) * p['end_frequency']:.4g} Hz",
                        f"{p['start_frequency']:.4g}–{p['end_frequency']:.4g}", "Ω̄ = Ω/ω1"])
    blocks.append(Table(columns=[Column("Quantity"), Column("Dimensional"), Column("Dimensionless", digits=4),
                                 Column("Mapping (Li 2015, Eq. 10, reconstructed)")],
                        rows=figures,
                        caption="The start-up in engineering units and Li's dimensionless parameters of the same "
                                "passage (the drive side of the damper; — where the mapping does not apply)."))
    chart = data.get("chart")
    if chart:
        blocks.append(_figure(chart))
    blocks += equation_blocks(data.get("equations"))
    return Section(key="startup", title=data.get("title") or "Start-up run-up", blocks=blocks,
                   references=list(data.get("references") or []))


def _figure(chart: dict):
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(6.4, 4.8), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    t = chart["t"]
    ax.plot(t, [x * RAD_TO_DEG for x in chart["theta"]], color="0.55", lw=0.5, label="clutch deflection δ")
    ax.plot(t, [x * RAD_TO_DEG for x in chart["envelope"]], color="#c0392b", lw=1.2, label="envelope E")
    ax.plot([chart["t_p"]], [chart["Emax"] * RAD_TO_DEG], "ko", ms=5, label="E_max")
    ax.set_ylabel("δ, E [deg]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    ax2.plot(t, [w * RPM_PER_RAD_S for w in chart["flywheel_speed"]], color="0.55", lw=0.5, label="flywheel speed")
    ax2.plot(t, [w * RPM_PER_RAD_S for w in chart["mean_speed"]], color="k", lw=1.0, label="firing-cycle mean")
    ax2.axvline(chart["t_p"], color="#c0392b", lw=0.8, ls="--", label="t at E_max")
    ax2.set_ylabel("speed [rpm]")
    ax2.set_xlabel("time t [s]")
    ax2.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    return figure_block(fig, "Clutch deflection and its Hilbert envelope through the start-up (top) and the "
                             "flywheel speed in rpm (bottom), against time in seconds.")
