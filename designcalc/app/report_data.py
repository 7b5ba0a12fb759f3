"""Results as report data: what each section of the case report shows, computed from the analyses'
results (plain numbers, lists and strings; the report formats them, :mod:`designcalc.report`).

The numerical core returns results (:mod:`designcalc.chain.modal`, :mod:`designcalc.runup`,
:mod:`designcalc.sizing`) and holds the equations of its models with their citations
(:data:`designcalc.chain.modal.MODAL_EQUATIONS`, :mod:`designcalc.runup.equations`,
:mod:`designcalc.sizing.equations`); this module turns results into the report's data:
:func:`modal_report_data`, :func:`runup_report_data`, :func:`startup_report_data`,
:func:`sizing_report_data`. The results bundle (:mod:`.bundle`) calls them once per report.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..chain.modal import MODAL_EQUATIONS, ModalState, analyse_model, closed_form_frequencies, closed_form_latex
from ..runup.analysis import analyse_runup
from ..runup.equations import EQUATIONS, REFERENCES, STARTUP_EQUATIONS
from ..runup.formula import formula
from ..runup.model import RunupParams
from ..sizing.design import RigDesign, design_rig
from ..sizing.dimensions import check_relation
from ..sizing.document import derivation_checks, equation_entries, sizing_document
from ..sizing.equations import PRINTED, RELATIONS, SYMBOLS, latex
from ..sizing.grid import sizing_grid
from ..sizing.problem import RigProblem


def modal_report_data(model, states: list[ModalState] | None = None) -> dict:
    """Data for the report's modal section (no formatting): one table row per state and mode,
    the equations (LaTeX with citations and status tags) and the sympy closed form for 1 or 2 DOF.

    Returns
    -------
    dict
        ``{"states": [...modal.json states...], "table": [{"state", "mode", "frequency_hz",
        "damping_ratio", "dominant_element", "dominant_share"}], "equations": [...],
        "closed_form": {"n_dof", "latex", "frequencies_hz" (per state)} or None,
        "dof_names": [...], "notes": [...]}``; ``model`` is a chain or a single-inertia model
        (:func:`analyse_model`), ``states`` its modal states when already computed.
    """
    states = analyse_model(model) if states is None else states
    table = []
    for s in states:
        for i, f in enumerate(s.frequencies_hz):
            row = s.energy_shares[i] if s.energy_shares.size else np.zeros(0)
            table.append({"state": s.label, "state_datasheet": s.label_datasheet, "side": s.side,
                          "stage": s.stage, "stage_datasheet": s.stage_datasheet, "mode": i + 1,
                          "frequency_hz": float(f), "damping_ratio": s.damping_ratios[i],
                          "dominant_element": s.dominant_elements[i] if row.size else None,
                          "dominant_share": float(np.max(row)) if row.size else None})
    n = states[0].M.shape[0] if states else 0
    closed = None
    if n in (1, 2):
        closed = {"n_dof": n, "latex": closed_form_latex(n),
                  "citation": "derived with sympy from det(K - omega^2 M) = 0",
                  "frequencies_hz": {s.label: closed_form_frequencies(s.M, s.K).tolist() for s in states}}
    return {"states": [s.to_dict() for s in states], "table": table, "equations": list(MODAL_EQUATIONS),
            "closed_form": closed, "dof_names": list(states[0].dof_names) if states else [],
            "notes": ["Linearized with every clearance closed and one clutch-damper stage active (Li 2015); "
                      "Coulomb hysteresis has no linearization and is omitted.",
                      "Damping ratios use the classical-damping approximation zeta_i = phi_i' C phi_i / (2 omega_i)."]}


def _decimate(n: int, max_points: int) -> slice:
    return slice(None, None, max(1, int(np.ceil(n / max_points))))


def runup_report_data(params: RunupParams, analysis=None, max_points: int = 4000, design_chart: bool = True,
                      chart_sweep_rates=(1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2)) -> dict:
    """Everything the report needs for a run-up case, as plain data.

    Parameters
    ----------
    params : RunupParams
        The dimensionless start-up model of a ``runup-sdof`` case.
    analysis : RunupAnalysis, optional
        Its analysis when already computed (:func:`designcalc.runup.analysis.analyse_runup`).
    max_points : int
        Maximum number of points of each chart array (decimated).
    design_chart : bool
        Also compute the Emax-vs-ᾱ chart (numerical and formula at ``chart_sweep_rates``, same
        direction and parameters as the case; a few seconds).

    Returns
    -------
    dict
        ``numbers`` (Emax, Omega_p, formula values and errors, warnings), ``envelope_chart``
        (t, Omega, theta, envelope, Emax marker), ``design_chart`` (sweep_rate, Emax_numerical,
        Emax_formula), ``equations`` (LaTeX with citation and tag), ``references``, ``labels``.
    """
    p = params
    an = analyse_runup(p) if analysis is None else analysis
    r = an.result
    sl = _decimate(r.t.size, max_points)
    out = {
        "title": "Run-up transient (dimensionless start-up model, reconstructed)",
        "parameters": an.to_dict()["parameters"],
        "numbers": {k: v for k, v in an.to_dict().items() if k not in ("parameters",)},
        "envelope_chart": {
            "t": r.t[sl].tolist(), "Omega": r.excitation_frequency[sl].tolist(),
            "theta": r.theta[sl].tolist(), "envelope": r.envelope[sl].tolist(),
            "Emax": r.Emax, "t_p": r.peak.time, "Omega_p": r.Omega_p,
            "Emax_formula": an.estimate.Emax, "Omega_p_formula": an.estimate.Omega_p,
            "Emax_slowflow": an.slowflow.Emax, "Omega_p_slowflow": an.slowflow.Omega_p,
            "x_label": "excitation frequency Ω = ω/ω_1 [-]", "y_label": "θ, envelope E(t) [-]",
        },
        "equations": [dict(e) for e in EQUATIONS],
        "references": list(REFERENCES),
        "labels": {"model": "The model is a reconstruction of Li 2015, Eqs. 8-14 (the "
                   "equations are lost from the paper's text), not the authors' published form.",
                   "formula": "The E_max/Ω_p formula is designcalc's, built on the linear passage-"
                   "through-resonance theory; it is NOT the paper's Eq. 15, which is lost."},
    }
    if design_chart:
        from ..runup.averaged import averaged_estimate
        from ..runup.simulate import run_runup

        rates, num, frm, sfl = [], [], [], []
        for a in chart_sweep_rates:
            q = dataclasses.replace(p, sweep_rate=float(a))
            rates.append(float(a))
            num.append(run_runup(q, record_events=False).Emax)
            frm.append(formula(q).Emax)
            sfl.append(averaged_estimate(q).Emax)
        out["design_chart"] = {"sweep_rate": rates, "Emax_numerical": num, "Emax_formula": frm,
                               "Emax_slowflow": sfl,
                               "x_label": "sweep rate ᾱ [-]", "y_label": "E_max [-]",
                               "x_scale": "log"}
    return out


def startup_report_data(analysis, max_points: int = 4000) -> dict:
    """Everything the report needs for the dimensional run-up of a chain start-up case, as plain
    data (SI numbers, lists, strings).

    Parameters
    ----------
    analysis : designcalc.runup.startup.StartupAnalysis
        The computed analysis (:func:`designcalc.runup.startup.analyse_startup`).
    max_points : int
        Maximum number of points of each chart array (decimated).

    Returns
    -------
    dict
        ``numbers`` (the ``runup.json`` document), ``chart`` (t [s], δ and E [rad], flywheel speed
        and its firing-cycle mean [rad/s], firing frequency [rad/s], the peak), ``equations``
        (LaTeX with citation and tag), ``references``, ``labels``.
    """
    an = analysis
    doc = an.to_dict()
    sl = _decimate(an.t.size, max_points)
    return {
        "title": "Start-up run-up in engineering units (Li 2015, Eq. 7)",
        "numbers": doc,
        "chart": {"t": an.t[sl].tolist(), "theta": an.deflection[sl].tolist(), "envelope": an.envelope[sl].tolist(),
                  "flywheel_speed": an.flywheel_speed[sl].tolist(), "mean_speed": an.mean_speed[sl].tolist(),
                  "firing_frequency": an.firing_frequency[sl].tolist(), "t_p": an.peak.time, "Emax": an.peak.value},
        "equations": [dict(e) for e in STARTUP_EQUATIONS],
        "references": ["li2015", "markert2001"],
        "labels": {"model": "A reconstruction of Li 2015, Eq. 7 (the lumped flywheel-driven SDOF) and of the "
                   "dimensionless parameters of Eq. 10; the paper's equations are lost from its text",
                   "formula": "the formula estimate is this project's closed form built on the linear "
                   "passage-through-resonance theory, not the paper's lost Eq. 15"},
    }


def sizing_inputs(p: RigProblem) -> list[dict]:
    """The inputs of a sizing problem as rows: name, symbol (LaTeX), description, value [SI], unit and
    where the value comes from (the case field)."""
    st, req = p.stages, p.requirements
    rows = [
        ("Theta_0", st.Theta_0, "[damper] clearance end" if st.has_clearance else "[damper] no clearance: 0"),
        ("Theta_II", st.Theta_II, f"[damper] {'preload angle' if st.stage_II_is_preload else 'start'} of the "
                                  f"operating stage {st.operating_stage_name}"),
        ("Theta_III", st.Theta_III, f"[damper] end of the operating stage {st.operating_stage_name}"),
        ("T_KII", st.T_KII, f"[damper] {'top of the preload' if st.stage_II_is_preload else 'torque at the start'} "
                            f"of the operating stage × {st.torque_factor:g}"),
        ("T_KIII", st.T_KIII, f"[damper] end of the operating stage × {st.torque_factor:g}"),
        ("K_III", st.K_III, f"{st.parallel_dampers} dampers, curve {st.damper_curve}"),
        ("J_B", p.shaft_inertia, "[rig] shaft_inertia"),
        ("rho", p.material.density, "[rig.material] density"),
        ("E", p.material.youngs_modulus, "[rig.material] youngs_modulus"),
        ("g", p.gravity, "[rig] gravity"),
        ("tau_n", req.natural_period, "[rig.requirements] natural_period (target)"),
        ("f_r", req.min_flexural_frequency, "[rig.requirements] min_flexural_frequency (lower limit of f_1)"),
        ("p_max", req.max_pressure, "[rig.requirements] max_pressure (upper limit)"),
    ]
    return [dict(name=n, symbol_latex=latex(SYMBOLS[n].symbol), description=SYMBOLS[n].description,
                 value=v, unit=SYMBOLS[n].unit, source=src) for n, v, src in rows]


def sizing_report_data(problem: RigProblem, design: RigDesign | None = None) -> dict:
    """Data of the report's rig-sizing section.

    Parameters
    ----------
    problem : RigProblem
        The sizing problem of a ``rig-sizing`` case.
    design : RigDesign, optional
        A design already computed for it.

    Returns
    -------
    dict
        ``title``, ``references``, ``inputs`` (list of {name, symbol_latex, description, value, unit,
        source}), ``equations`` (list of {key, citation, tag, mark, latex, note, printed_latex?,
        printed_dimension_check?}; corrected relations carry mark ``[FIX]``), ``corrections``
        (the [FIX] entries only), ``derivations`` (derived == transcribed), ``dimension_checks``
        (every relation plus the printed Eqs. 4 and 6), ``results`` (the ``sizing.json`` document),
        ``checks``, ``feasible``, ``infeasibility`` and ``grid`` (the :func:`sizing_grid`
        DataFrame, for figures). Values are SI floats; formatting is the report's job.
    """
    design = design or design_rig(problem)
    keys = list(RELATIONS)
    equations = equation_entries(keys)
    dims = [check_relation(r).to_dict() for r in RELATIONS.values()]
    dims += [check_relation(r).to_dict() for r in PRINTED.values()]
    return {
        "title": "Step-response rig sizing",
        "references": ["krak2016"],  # keys of designcalc.report.references.BIBLIOGRAPHY
        "inputs": sizing_inputs(problem),
        "equations": equations,
        "corrections": [e for e in equations if e["tag"] == "FIX"],
        "derivations": list(derivation_checks()),
        "dimension_checks": dims,
        "results": sizing_document(design),
        "checks": [c.to_dict() for c in design.checks],
        "feasible": design.feasible,
        "infeasibility": design.infeasibility,
        "grid": sizing_grid(problem, design=design),
    }
