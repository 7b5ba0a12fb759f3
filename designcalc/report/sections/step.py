"""Report sections of a single-inertia step response:

* ``model`` (``sdof-step``): the equations of the model that produced the curves, each cited with
  its status tag, and the parameters as simulated.
* ``results`` (``sdof-step``): time histories of θ, θ̄'' (Krak 2016, Eq. 14d) and the torques with
  the regimes shaded, the metrics, the regimes and the per-period peak-to-peak table.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ...sdof.model import SdofStepModel
from ..blocks import Check, Checklist, Column, Paragraph, Section, Table, Value
from ..equations import equation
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
def _sym(name: str) -> sp.Symbol:
    return sp.Symbol(name)


def _add(*terms):
    return sp.Add(*terms, evaluate=False)


def model_equations(case) -> list:
    """Equation blocks of the sdof-step model as this case uses it."""
    model: SdofStepModel = case.model
    doc = case.validated
    th, thd, thdd = _sym(r"\theta"), _sym(r"\dot{\theta}"), _sym(r"\ddot{\theta}")
    J, C, t = _sym("J"), _sym("C"), _sym("t")
    TD = sp.Function("T_D")(th, thd)
    TK = sp.Function("T_K")(th)
    H = sp.Function("H")(th)
    psi = sp.Function(r"\Psi")(thd)
    sgn = sp.Function(r"\operatorname{sgn}")(thd)
    out = []
    lhs = [sp.Mul(J, thdd, evaluate=False), sp.Mul(C, thd, evaluate=False), TD]
    note = ""
    if model.coulomb_torque > 0:
        lhs.append(sp.Mul(_sym("T_c"), sgn, evaluate=False))
        note = ("designcalc adds a constant dry-friction torque T_c of bearings and seals "
                f"(T_c = {model.coulomb_torque:.4g} N·m here; 0 in Krak's model).")
    out.append(equation(sp.Eq(_add(*lhs), sp.Function("T")(t), evaluate=False),
                        "Equation of motion of the single-inertia rig", "Krak 2016, Eq. 15", "SEED", note))
    td_terms = [TK, sp.Mul(H, psi, evaluate=False)]
    cite = "Krak 2016, Eq. 16"
    if model.damper.stage_damping > 0:
        td_terms.append(sp.Mul(_sym("c_s"), sp.Function("K_D")(th), thd, evaluate=False))
        cite += "; Saleh 2015, Eq. 11"
    out.append(equation(sp.Eq(TD, _add(*td_terms), evaluate=False),
                        "Torque transmitted by the clutch damper, with Ψ(θ̇) = sgn(θ̇)"
                        + (" and the stage-proportional viscous term c_s K_D(θ) θ̇" if len(td_terms) > 2 else ""),
                        cite, "SEED"))
    thj, thj1 = sp.Symbol(r"\theta_{j}"), sp.Symbol(r"\theta_{j-1}")
    tkj, tkj1 = sp.Symbol(r"T_{K,j}"), sp.Symbol(r"T_{K,j-1}")
    hj, hj1 = sp.Symbol("H_{j}"), sp.Symbol("H_{j-1}")
    slope_k = sp.Mul(_add(tkj, -tkj1), sp.Pow(_add(thj, -thj1), -1), evaluate=False)
    tk_line = sp.Eq(TK, _add(tkj1, sp.Mul(slope_k, _add(th, -thj1), evaluate=False)), evaluate=False)
    out.append(equation(
        sp.latex(tk_line, order="none") + r",\quad \theta_{j-1} \le \theta < \theta_{j}",
        "Elastic torque, piecewise linear through the breakpoints (θ_j, T_K,j) on the drive and "
        "coast sides; two breakpoints at one angle are a preload", "Krak 2016, Eq. 17", "SEED"))
    slope_h = sp.Mul(_add(hj, -hj1), sp.Pow(_add(thj, -thj1), -1), evaluate=False)
    out.append(equation(
        sp.latex(sp.Eq(H, _add(hj1, sp.Mul(slope_h, _add(th, -thj1), evaluate=False)), evaluate=False),
                 order="none") + r",\quad \theta_{j-1} \le \theta < \theta_{j}",
        "Coulomb hysteresis amplitude, piecewise linear, held constant beyond its end breakpoints",
        "Krak 2016, Eq. 18", "FIX",
        "The printed slope term lacks its factor (θ − θ_(j−1)); the corrected form is shown."))
    if doc.damping.zeta is not None:
        zeta, Ko = sp.Symbol(r"\zeta"), sp.Symbol("K_o")
        out.append(equation(sp.Eq(C, sp.Mul(2, zeta, sp.sqrt(sp.Mul(J, Ko, evaluate=False)), evaluate=False),
                                  evaluate=False),
                            "Viscous damping from the damping ratio ζ and the stiffness K_o of the stage "
                            "holding the initial angle (K_III+ for the rig)", "Krak 2016, Section 6", "SEED"))
    To, Tf, te = sp.Symbol("T_o"), sp.Symbol("T_f"), sp.Symbol("t_e")
    ramp = sp.Piecewise((_add(To, sp.Mul(_add(Tf, -To), t, sp.Pow(te, -1), evaluate=False)), t < te),
                        (Tf, True), evaluate=False)
    out.append(equation(sp.Eq(sp.Function("T")(t), ramp, evaluate=False),
                        "Step-like excitation: a ramp from T_o to T_f over t_e starting at t = 0 "
                        "(t_e = 0 is an ideal step)", "Krak 2016, Section 2 and Fig. 2c", "SEED"))
    if model.initial_angle is None:
        Tc = sp.Symbol("T_c")
        tho = sp.Symbol(r"\theta_o")
        out.append(equation(
            sp.latex(sp.Eq(_add(sp.Function("T_K")(tho), sp.Function("H")(tho), Tc), To, evaluate=False),
                     order="none") + r",\quad T_o \ge 0",
            "Initial state: static equilibrium under T_o reached by quasi-static loading away from "
            "θ = 0 (the smallest such θ_o; mirrored for T_o < 0; a preload jump holds the rig)",
            "Krak 2016, Section 2, objective 4", "DERIVED"))
    if doc.simulation.solver == "regularized":
        out.append(equation(
            r"\Xi(\theta) \approx \tfrac{1}{2}\left(\tanh(\gamma\theta)+1\right),\quad "
            r"\Psi(\dot{\theta}) \approx \tanh(\eta\dot{\theta})",
            "Regularized step and signum functions (empirical factors γ, η)", "Krak 2016, Eq. 19a–b", "SEED"))
    out.append(equation(
        r"\bar{t} = t/\tau_n,\quad \bar{\theta} = \theta/\theta_{0+},\quad "
        r"\ddot{\bar{\theta}} = \ddot{\theta}\,\tau_n^{2}/\theta_{0+},\quad \tau_n = 2\pi\sqrt{J/K_o}",
        "Normalization of time, angle and acceleration (θ_0+: upper end of the clearance)",
        "Krak 2016, Eq. 14", "SEED"))
    out.append(equation(
        r"\bar{t}(\mathrm{DS}\rightarrow\mathrm{SS}) = \max\{\bar{t} : \theta \le \theta_{c-}\},\quad "
        r"\bar{t}(\mathrm{SS}\rightarrow\mathrm{NI}) = \max\{\bar{t} : \theta \le \theta_{c+}\}",
        "Regime transition times: DS double-sided impacts, SS single-sided, NI no impact; θ_c± are "
        "the drive and coast contact angles of the operating stage", "Krak 2016, Section 5", "FIX",
        "The printed bounds are garbled and print the acceleration symbol; the thresholds are on "
        "the displacement."))
    out.append(equation(r"\lambda = t_{2} - t_{1}",
                        "Time between the first and the second impact (entries into contact)",
                        "Saleh 2015, Eq. 10", "SEED"))
    return out


def _extra_torque_rows(case) -> list:
    """Parameter-table rows of the case's ``[[extra_torque]]`` terms (data-driven terms, e.g. from a
    diagnosis): the term, its basis function and coefficient with its unit."""
    from ...files.cases.sdof import extra_terms

    rows = []
    for t in extra_terms(case.validated):
        unit = "" if t.unit == "-" else f" {t.unit}"
        rows.append([f"extra torque {t.label} (data-driven)", f"c·{t.expression}", f"{t.coefficient:.4g}{unit}"])
    return rows


def model_section(ctx) -> Section | None:
    """The model section of an ``sdof-step`` case."""
    case = ctx.case
    if not isinstance(case.model, SdofStepModel):
        return None
    model: SdofStepModel = case.model
    sim = case.validated.simulation
    solver = sim.solver
    if solver == "exact":
        from ...sdof.response import solved_by

        solver = solved_by(model)  # "located" when the friction depends on velocity
    theta0, omega0 = model.initial_state()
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
    return Section(key="model", title="Model and equations", blocks=[intro, *model_equations(case), params],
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


def results_section(ctx) -> Section | None:
    """The step-response section of an ``sdof-step`` case."""
    case = ctx.case
    if not isinstance(case.model, SdofStepModel):
        return None
    result = ctx.result("simulate").output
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
                   summary=step_summary_blocks(case.model, result))


def _series(values, kind: str | None, n: int = 3) -> str:
    shown = [fmt_quantity(v, kind) if kind else fmt_number(v) for v in values[:n]]
    return ", ".join(shown) + (", …" if len(values) > n else "") if shown else "—"


def operating_point_checks(model: SdofStepModel, theta_final: float) -> list[Check]:
    """Krak 2016, Eqs. 1a–b and 2a–b on the case: the initial and final operating points lie on
    different stages so that the response is nonlinear (θ_o, T_o in the operating stage; θ_f, T_f
    below it). Empty when the damper has no stage the relations can be read from."""
    from ...errors import InputError
    from ...sizing.stages import stage_points

    theta_o, _ = model.initial_state()
    try:
        st = stage_points(model.damper, 1, "total", operating_angle=theta_o)
    except InputError:
        return []
    T_o, T_f = model.excitation.initial_torque, model.excitation.final_torque

    def within(value, lo, hi, kind):
        return Check(requirement="", value=fmt_quantity(value, kind),
                     limit=f"[{fmt_quantity(lo, kind)}, {fmt_quantity(hi, kind)}]", passed=lo <= value <= hi)

    stage = f"operating stage {st.operating_stage} ({st.operating_stage_krak})"
    rows = [(f"initial angle θ_o in the {stage} (Krak 2016, Eq. 1a)", theta_o, st.Theta_II, st.Theta_III, "angle"),
            ("final angle θ_f below it (Krak 2016, Eq. 1b)", theta_final, st.Theta_0, st.Theta_II, "angle"),
            ("initial torque T_o (Krak 2016, Eq. 2a)", T_o, st.T_KII, st.T_KIII, "torque"),
            ("final torque T_f (Krak 2016, Eq. 2b)", T_f, 0.0, st.T_KII, "torque")]
    out = []
    for text, value, lo, hi, kind in rows:
        c = within(value, lo, hi, kind)
        out.append(Check(requirement=text, value=c.value, limit=c.limit, passed=c.passed))
    return out


def step_summary_blocks(model: SdofStepModel, result) -> list:
    """Page-1 summary of a step response: τ_n, θ̄_o, the regime times in ms and t̄, the peak damper
    torque, P-P per period, and the checks of the operating points and of the regimes."""
    m = result.metrics
    tau = m.natural_period
    peak = float(np.max(np.abs(result.damper_torque))) if len(result.damper_torque) else None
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
    checks = operating_point_checks(model, m.theta_final)
    seen = {r["regime"] for r in m.regimes}
    checks.append(Check(requirement="the response settles: SS → NI inside the simulated record",
                        value=time_and_normalized(m.t_ss_ni, tau), limit=f"≤ {fmt_quantity(result.t[-1], 'time')}",
                        passed=m.t_ss_ni is not None))
    checks.append(Check(requirement="all three regimes DS, SS, NI occur (Krak 2016, Section 5)",
                        value=", ".join(r for r in ("DS", "SS", "NI") if r in seen) or "—",
                        limit="DS, SS, NI", passed={"DS", "SS", "NI"} <= seen))
    return [Table(columns=[Column("Result"), Column("Value")], rows=rows),
            Checklist(checks=checks)]
