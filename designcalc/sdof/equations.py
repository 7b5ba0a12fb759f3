"""The equations of the single-inertia step-response model (Krak 2016, Section 6) as sympy
expressions, typeset once to LaTeX, each with its citation and status tag (``[SEED]``, ``[FIX]``,
``[DERIVED]`` of ``shared/notes/equations.md``), as :mod:`designcalc.sizing.equations` holds the rig's
design relations. The report shows them (:func:`model_equations`); numeric code never sees them.

References
----------
Krak, M. D., Dreyer, J. T., Singh, R. (2016). Step-response of a torsional device with multiple
discontinuous non-linearities: Formulation of a vibratory experiment. (``krak2016``)
Saleh, A., Krak, M., Dreyer, J., Singh, R. (2015): the stage-proportional viscous damping c_s (``saleh2015``).
"""

from __future__ import annotations

import sympy as sp

from .model import SdofStepModel


def _entry(expr, name: str, citation: str, status: str = "SEED", note: str = "") -> dict:
    """One equation entry; ``expr`` a sympy expression (typeset keeping the written order of terms)
    or LaTeX."""
    latex = expr if isinstance(expr, str) else sp.latex(expr, order="none")
    return {"latex": latex, "name": name, "citation": citation, "status": status, "note": note}


def _sym(name: str) -> sp.Symbol:
    return sp.Symbol(name)


def _add(*terms):
    return sp.Add(*terms, evaluate=False)


def model_equations(model: SdofStepModel, damping_ratio_given: bool = False, regularized: bool = False) -> list[dict]:
    """The equations of the sdof-step model as a case uses it, each with its citation and status tag.

    Parameters
    ----------
    model : SdofStepModel
        The model as simulated.
    damping_ratio_given : bool
        The viscous damping C was given as a damping ratio ζ (the relation C = 2ζ√(J K_o) is listed).
    regularized : bool
        The case is integrated with the regularized model of Krak 2016, Eq. 19 (its functions listed).

    Returns
    -------
    list of dict
        ``latex``, ``name`` (what it is, in words), ``citation``, ``status`` (SEED, FIX, DERIVED) and
        ``note`` (what was corrected, or what designcalc adds), in the order of the report.
    """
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
    out.append(_entry(sp.Eq(_add(*lhs), sp.Function("T")(t), evaluate=False),
                        "Equation of motion of the single-inertia rig", "Krak 2016, Eq. 15", "SEED", note))
    td_terms = [TK, sp.Mul(H, psi, evaluate=False)]
    cite = "Krak 2016, Eq. 16"
    if model.damper.stage_damping > 0:
        td_terms.append(sp.Mul(_sym("c_s"), sp.Function("K_D")(th), thd, evaluate=False))
        cite += "; Saleh 2015, Eq. 11"
    out.append(_entry(sp.Eq(TD, _add(*td_terms), evaluate=False),
                        "Torque transmitted by the clutch damper, with Ψ(θ̇) = sgn(θ̇)"
                        + (" and the stage-proportional viscous term c_s K_D(θ) θ̇" if len(td_terms) > 2 else ""),
                        cite, "SEED"))
    thj, thj1 = sp.Symbol(r"\theta_{j}"), sp.Symbol(r"\theta_{j-1}")
    tkj, tkj1 = sp.Symbol(r"T_{K,j}"), sp.Symbol(r"T_{K,j-1}")
    hj, hj1 = sp.Symbol("H_{j}"), sp.Symbol("H_{j-1}")
    slope_k = sp.Mul(_add(tkj, -tkj1), sp.Pow(_add(thj, -thj1), -1), evaluate=False)
    tk_line = sp.Eq(TK, _add(tkj1, sp.Mul(slope_k, _add(th, -thj1), evaluate=False)), evaluate=False)
    out.append(_entry(
        sp.latex(tk_line, order="none") + r",\quad \theta_{j-1} \le \theta < \theta_{j}",
        "Elastic torque, piecewise linear through the breakpoints (θ_j, T_K,j) on the drive and "
        "coast sides; two breakpoints at one angle are a preload", "Krak 2016, Eq. 17", "SEED"))
    slope_h = sp.Mul(_add(hj, -hj1), sp.Pow(_add(thj, -thj1), -1), evaluate=False)
    out.append(_entry(
        sp.latex(sp.Eq(H, _add(hj1, sp.Mul(slope_h, _add(th, -thj1), evaluate=False)), evaluate=False),
                 order="none") + r",\quad \theta_{j-1} \le \theta < \theta_{j}",
        "Coulomb hysteresis amplitude, piecewise linear, held constant beyond its end breakpoints",
        "Krak 2016, Eq. 18", "FIX",
        "The printed slope term lacks its factor (θ − θ_(j−1)); the corrected form is shown."))
    if damping_ratio_given:
        zeta, Ko = sp.Symbol(r"\zeta"), sp.Symbol("K_o")
        out.append(_entry(sp.Eq(C, sp.Mul(2, zeta, sp.sqrt(sp.Mul(J, Ko, evaluate=False)), evaluate=False),
                                  evaluate=False),
                            "Viscous damping from the damping ratio ζ and the stiffness K_o of the stage "
                            "holding the initial angle (K_III+ for the rig)", "Krak 2016, Section 6", "SEED"))
    To, Tf, te = sp.Symbol("T_o"), sp.Symbol("T_f"), sp.Symbol("t_e")
    ramp = sp.Piecewise((_add(To, sp.Mul(_add(Tf, -To), t, sp.Pow(te, -1), evaluate=False)), t < te),
                        (Tf, True), evaluate=False)
    out.append(_entry(sp.Eq(sp.Function("T")(t), ramp, evaluate=False),
                        "Step-like excitation: a ramp from T_o to T_f over t_e starting at t = 0 "
                        "(t_e = 0 is an ideal step)", "Krak 2016, Section 2 and Fig. 2c", "SEED"))
    if model.initial_angle is None:
        Tc = sp.Symbol("T_c")
        tho = sp.Symbol(r"\theta_o")
        out.append(_entry(
            sp.latex(sp.Eq(_add(sp.Function("T_K")(tho), sp.Function("H")(tho), Tc), To, evaluate=False),
                     order="none") + r",\quad T_o \ge 0",
            "Initial state: static equilibrium under T_o reached by quasi-static loading away from "
            "θ = 0 (the smallest such θ_o; mirrored for T_o < 0; a preload jump holds the rig)",
            "Krak 2016, Section 2, objective 4", "DERIVED"))
    if regularized:
        out.append(_entry(
            r"\Xi(\theta) \approx \tfrac{1}{2}\left(\tanh(\gamma\theta)+1\right),\quad "
            r"\Psi(\dot{\theta}) \approx \tanh(\eta\dot{\theta})",
            "Regularized step and signum functions (empirical factors γ, η)", "Krak 2016, Eq. 19a–b", "SEED"))
    out.append(_entry(
        r"\bar{t} = t/\tau_n,\quad \bar{\theta} = \theta/\theta_{0+},\quad "
        r"\ddot{\bar{\theta}} = \ddot{\theta}\,\tau_n^{2}/\theta_{0+},\quad \tau_n = 2\pi\sqrt{J/K_o}",
        "Normalization of time, angle and acceleration (θ_0+: upper end of the clearance)",
        "Krak 2016, Eq. 14", "SEED"))
    out.append(_entry(
        r"\bar{t}(\mathrm{DS}\rightarrow\mathrm{SS}) = \max\{\bar{t} : \theta \le \theta_{c-}\},\quad "
        r"\bar{t}(\mathrm{SS}\rightarrow\mathrm{NI}) = \max\{\bar{t} : \theta \le \theta_{c+}\}",
        "Regime transition times: DS double-sided impacts, SS single-sided, NI no impact; θ_c± are "
        "the drive and coast contact angles of the operating stage", "Krak 2016, Section 5", "FIX",
        "The printed bounds are garbled and print the acceleration symbol; the thresholds are on "
        "the displacement."))
    out.append(_entry(r"\lambda = t_{2} - t_{1}",
                        "Time between the first and the second impact (entries into contact)",
                        "Saleh 2015, Eq. 10", "SEED"))
    return out
