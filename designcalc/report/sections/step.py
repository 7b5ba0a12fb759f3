"""Report sections of a single-inertia step response:

* ``model`` (``sdof-step``): the equations of the model that produced the curves, each cited with
  its status tag, and the parameters as simulated.
* ``results`` (``sdof-step``): time histories of θ, θ̄'' (Krak 2016, Eq. 14d) and the torques with
  the regimes shaded, the metrics, the regimes and the per-period peak-to-peak table.
"""

from __future__ import annotations

import math

import numpy as np

from ..blocks import Check, Checklist, Column, Paragraph, Section, Table, Value
from ..equations import equation_blocks
from ..figures import figure_block, normalized_time_axis, pyplot, shade_regimes
from ..render import fmt_number, fmt_quantity

DEG = 180.0 / math.pi

#: regime key of metrics.json -> its name in the report
REGIME_NAMES = {"DS": "DS (double-sided impacts)", "SS": "SS (single-sided impacts)", "NI": "NI (no impact)"}

_METHODS = {
    "exact": "exact event-driven solution: closed-form segments between located events "
             "(stage transitions, velocity reversals, stick and release), exact to rounding",
    "located": "exact event-driven solution with numerically integrated slip segments (the friction "
               "depends on velocity): Dormand–Prince 5(4) at step tolerance 1e-10 between the same "
               "located events",
    "reference": "reference solution: scipy DOP853 at rtol 1e-12 with every event located",
    "regularized": "regularized model of Krak 2016, Eq. 19, integrated with a stiff solver "
                   "(it creeps instead of sticking)",
}


# ---------------------------------------------------------------------------------- model
def _extra_torque_rows(case) -> list:
    """Parameter-table rows of the case's ``[[extra_torque]]`` terms (data-driven terms, e.g. from a
    diagnosis): the term, its basis function and coefficient with its unit."""
    from ...files.cases.sdof import extra_terms

    rows = []
    for t in extra_terms(case.validated):
        unit = "" if t.unit == "-" else f" {t.unit}"
        rows.append([f"extra torque {t.label} (data-driven)", f"c·{t.expression}", f"{t.coefficient:.4g}{unit}"])
    return rows


def model_section(bundle) -> Section | None:
    """The model section of an ``sdof-step`` case (``bundle.step``, a
    :class:`designcalc.app.step_report.StepReport`)."""
    step = bundle.step
    if step is None:
        return None
    case = bundle.case
    model = case.model
    sim = case.validated.simulation
    solver = step.solver  # "located" when the friction of an exact case depends on velocity
    theta0, omega0 = step.initial_angle, step.initial_velocity
    params = Table(
        columns=[Column("Parameter"), Column("Symbol"), Column("Value")],
        rows=[["inertia", "J", Value(model.inertia, "inertia")],
              ["viscous damping", "C", Value(model.damping, "damping")],
              ["extra dry friction", "T_c", Value(model.coulomb_torque, "torque")],
              ["stage damping time constant", "c_s", Value(model.damper.stage_damping, "time")],
              ["initial torque", "T_o", Value(model.excitation.initial_torque, "torque")],
              ["final torque", "T_f", Value(model.excitation.final_torque, "torque")],
              ["ramp time", "t_e", Value(float(model.excitation.times[-1]), "time")],
              ["initial angle", "θ_o", Value(theta0, "angle")],
              ["initial velocity", "ω_o", Value(omega0, "angular_velocity")],
              ["simulated duration", "", Value(sim.duration, "time")],
              ["sample period", "τ_s", Value(sim.sample_period, "time")],
              ["solver", "", solver],
              *_extra_torque_rows(case)],
        caption="The model as simulated (after unit conversion, scale factors and the damping ratio).")
    intro = Paragraph(
        "Single inertia J coupled to ground through the clutch damper and excited by a step-like "
        "torque (Krak 2016, Section 6). Solver: " + _METHODS[solver] + ". An equation marked "
        "'corrected' replaces a form printed wrongly in the paper, 'derived' was derived for designcalc and "
        "'reconstructed' is a reconstruction, not the authors' form.")
    return Section(key="model", title="Model and equations", blocks=[intro, *equation_blocks(step.equations), params],
                   references=["krak2016", "saleh2015"])


# ---------------------------------------------------------------------------------- results
def time_history_figure(result):
    """θ [deg], θ̄'' [-] and torques [N·m] against t [ms] (t̄ = t/τ_n on the top axis), regimes
    shaded."""
    plt = pyplot()
    m = result.metrics
    tau_ms = m.natural_period * 1e3
    t_ms = result.t * 1e3
    alpha_bar = result.alpha * m.natural_period ** 2 / m.angle_scale  # Krak 2016, Eq. 14d
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.4), sharex=True)
    ax = axes[0]
    shade_regimes(ax, m.regimes, label=True, scale=tau_ms)
    ax.plot(t_ms, result.theta * DEG, color="k", lw=0.9, label="θ")
    ax.axhline(m.contact_angle_drive * DEG, color="#2471a3", lw=0.7, ls="--", label="θ_c+ (drive contact)")
    ax.axhline(m.contact_angle_coast * DEG, color="#c0392b", lw=0.7, ls="--", label="θ_c− (coast contact)")
    ax.set_ylabel("θ [deg]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    normalized_time_axis(ax, tau_ms)
    ax = axes[1]
    shade_regimes(ax, m.regimes, scale=tau_ms)
    ax.plot(t_ms, alpha_bar, color="k", lw=0.7)
    ax.set_ylabel("normalized θ̈ [-] (Eq. 14d)")
    ax = axes[2]
    shade_regimes(ax, m.regimes, scale=tau_ms)
    ax.plot(t_ms, result.excitation, color="#7d3c98", lw=1.0, label="excitation T(t)")
    ax.plot(t_ms, result.damper_torque, color="k", lw=0.7, label="damper torque T_D")
    ax.set_ylabel("torque [N·m]")
    ax.set_xlabel("time t [ms]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    ax.set_xlim(t_ms[0], t_ms[-1])
    fig.align_ylabels(axes)
    return fig


def time_and_normalized(t_bar, tau: float) -> str:
    """A regime time as "585.1 ms (t̄ = 4.628)" from t̄ [-] and τ_n [s]; None -> "—"."""
    if t_bar is None or not math.isfinite(t_bar) or not math.isfinite(tau):
        return "—"
    return f"{fmt_quantity(t_bar * tau, 'time')} (t̄ = {fmt_number(float(t_bar))})"


def _none_if_missing(x):
    return None if x is None else float(x)


def results_section(bundle) -> Section | None:
    """The step-response section of an ``sdof-step`` case (its ``simulate`` result and
    ``bundle.step``)."""
    if bundle.step is None:
        return None
    result = bundle.results["simulate"].output
    m = result.metrics
    tau = m.natural_period
    fig = figure_block(time_history_figure(result),
                       "Time histories in ms, normalized time t̄ = t/τ_n on the top axis (Krak 2016, "
                       "Eq. 14): angle θ with the "
                       "contact angles, normalized acceleration θ̄'', excitation and damper torque. "
                       "Shading: DS double-sided impacts (red), SS single-sided (yellow), NI no impact "
                       "(green).")
    scalars = Table(
        columns=[Column("Metric"), Column("Symbol"), Column("Value")],
        rows=[["natural period 2π√(J/K_o)", "τ_n", Value(tau, "time")],
              ["reference stiffness (stage holding θ_o)", "K_o", Value(m.reference_stiffness, "stiffness")],
              ["clearance transition (0: no clearance)", "θ_0+", Value(m.clearance_angle, "angle")],
              *([] if m.angle_scale == m.clearance_angle else
                [["angle scale of θ̄ (no clearance: the end of the stage through 0)", "θ_s",
                  Value(m.angle_scale, "angle")]]),
              ["drive / coast contact angle", "θ_c+", Value(m.contact_angle_drive, "angle")],
              ["", "θ_c−", Value(m.contact_angle_coast, "angle")],
              ["initial / final angle", "θ_o", Value(m.theta_initial, "angle")],
              ["", "θ_f", Value(m.theta_final, "angle")],
              ["normalized initial / final angle", "θ̄_o", Value(m.theta_bar_initial, "dimensionless")],
              ["", "θ̄_f", Value(m.theta_bar_final, "dimensionless")],
              ["regime transition DS → SS", "t(DS→SS)", time_and_normalized(m.t_ds_ss, tau)],
              ["regime transition SS → NI", "t(SS→NI)", time_and_normalized(m.t_ss_ni, tau)],
              ["number of impacts", "", len(m.impact_times)],
              ["first-to-second impact time (Saleh 2015, Eq. 10)", "λ", Value(_none_if_missing(m.impact_interval), "time")],
              ["", "λ/τ_n", Value(_none_if_missing(m.impact_interval_norm), "dimensionless")],
              ["complete periods", "", len(m.p2p_alpha_norm)],
              ["located events", "", len(result.events)]],
        caption="Step-response metrics ('—': not observed in the simulated record).")
    regimes = Table(
        columns=[Column("Regime"), Column("start", "time"), Column("end", "time"),
                 Column("t̄ start", digits=4), Column("t̄ end", digits=4)],
        rows=[[REGIME_NAMES.get(r["regime"], r["regime"]), float(r["t_start"]) * tau, float(r["t_end"]) * tau,
               float(r["t_start"]), float(r["t_end"])] for r in m.regimes],
        caption="Response regimes in time and normalized time t̄ = t/τ_n (Krak 2016, Section 5).")
    bounds = np.asarray(m.period_bounds)
    periods = Table(
        columns=[Column("Period"), Column("start", "time"), Column("end", "time"), Column("t̄ start"),
                 Column("t̄ end"), Column("P-P normalized θ̈", "dimensionless"),
                 Column("P-P damper torque", "torque")],
        rows=[[k + 1, float(bounds[k]), float(bounds[k + 1]), float(bounds[k] / tau), float(bounds[k + 1] / tau),
               a, tq] for k, (a, tq) in enumerate(zip(m.p2p_alpha_norm, m.p2p_torque))],
        caption="Peak-to-peak values per period (periods bounded by successive maxima of θ; Krak 2016, "
                "Tables 2 and 4; Saleh 2015).")
    blocks = [fig, scalars, regimes, periods]
    if not m.p2p_alpha_norm:
        blocks.append(Paragraph("No complete oscillation period in the simulated record.", emphasis=True))
    return Section(key="results", title="Step response", blocks=blocks, references=["krak2016", "saleh2015"],
                   summary=step_summary_blocks(bundle.step, result))


def _series(values, kind: str | None, n: int = 3) -> str:
    shown = [fmt_quantity(v, kind) if kind else fmt_number(v) for v in values[:n]]
    return ", ".join(shown) + (", …" if len(values) > n else "") if shown else "—"


def operating_point_checks(step) -> list[Check]:
    """Krak 2016, Eqs. 1a–b and 2a–b on the case (``step.operating_checks`` of a
    :class:`designcalc.app.step_report.StepReport`): the initial and final operating points lie on
    different stages so that the response is nonlinear."""
    return [Check(requirement=text, value=fmt_quantity(value, kind),
                  limit=f"[{fmt_quantity(lo, kind)}, {fmt_quantity(hi, kind)}]", passed=lo <= value <= hi)
            for text, value, lo, hi, kind in step.operating_checks]


def step_summary_blocks(step, result) -> list:
    """Page-1 summary of a step response (its :class:`designcalc.app.step_report.StepReport` and
    simulation result): τ_n, θ̄_o, the regime times in ms and t̄, the peak damper torque, P-P per
    period, and the checks of the operating points and of the regimes."""
    m = result.metrics
    tau = m.natural_period
    peak = step.peak_damper_torque
    rows = [["natural period τ_n", fmt_quantity(tau, "time")],
            ["initial / final angle θ̄_o, θ̄_f (normalized by θ_0+)",
             f"{fmt_number(m.theta_bar_initial)} / {fmt_number(m.theta_bar_final)} "
             f"({fmt_quantity(m.theta_initial, 'angle')} / {fmt_quantity(m.theta_final, 'angle')})"],
            ["regime transition DS → SS", time_and_normalized(m.t_ds_ss, tau)],
            ["regime transition SS → NI", time_and_normalized(m.t_ss_ni, tau)],
            ["peak damper torque |T_D|", fmt_quantity(peak, "torque")],
            ["P-P normalized θ̈, periods 1, 2, 3", _series(m.p2p_alpha_norm, None)],
            ["P-P damper torque, periods 1, 2, 3", _series(m.p2p_torque, "torque")],
            ["impacts", str(len(m.impact_times))]]
    checks = operating_point_checks(step)
    seen = {r["regime"] for r in m.regimes}
    checks.append(Check(requirement="the response settles: SS → NI inside the simulated record",
                        value=time_and_normalized(m.t_ss_ni, tau), limit=f"≤ {fmt_quantity(result.t[-1], 'time')}",
                        passed=m.t_ss_ni is not None))
    checks.append(Check(requirement="all three regimes DS, SS, NI occur (Krak 2016, Section 5)",
                        value=", ".join(r for r in ("DS", "SS", "NI") if r in seen) or "—",
                        limit="DS, SS, NI", passed={"DS", "SS", "NI"} <= seen))
    return [Table(columns=[Column("Result"), Column("Value")], rows=rows),
            Checklist(checks=checks)]
