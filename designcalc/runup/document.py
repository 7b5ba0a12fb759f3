"""Data for the run-up section of the case report (plain data; :mod:`designcalc.report` renders it).

:func:`runup_report_data` returns plain numbers, lists and strings only (JSON-serialisable):
the numerical and formula results, decimated arrays for the envelope chart and the Emax-vs-ᾱ
design chart, the equations as LaTeX strings with their citation and status tag ([RECON] for the
reconstructed model, [DERIVED] for this project's derivations, "this project" for the formula),
and the references.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .analysis import analyse_runup
from .formula import formula
from .model import RunupParams

#: bibliography keys (:data:`designcalc.report.references.BIBLIOGRAPHY`) the run-up data relies on
REFERENCES = ["li2015", "markert2001", "feldman1994"]

EQUATIONS = [
    {"name": "start-up model", "tag": "[RECON]", "citation": "Li 2015, Eqs. 8-14 (reconstructed)",
     "latex": r"\theta'' + 2\zeta\theta' + T_1(\theta) + T_2(\theta) + T_3(\theta,\theta') = "
              r"\gamma_m + \gamma_a\cos\psi,\quad \psi = \bar\Omega_0 t \pm \tfrac12\bar\alpha t^2"},
    {"name": "two-stage stiffness", "tag": "[RECON]", "citation": "Li 2015, Eq. 12 (reconstructed)",
     "latex": r"T_1 = \begin{cases}\eta\theta & |\theta|\le\phi\\ \theta-(1-\eta)\phi\,"
              r"\mathrm{sgn}\,\theta & |\theta|>\phi\end{cases}"},
    {"name": "preload and hysteresis", "tag": "[RECON]", "citation": "Li 2015, Eqs. 13-14 (reconstructed)",
     "latex": r"T_2 = T_p\,\mathrm{sgn}\,\theta\,[|\theta|>\phi],\quad "
              r"T_3 = T_h\,\mathrm{sgn}\,\theta'\,[|\theta|>\phi]"},
    {"name": "Hilbert envelope", "tag": "[SEED]", "citation": "Li 2015; Feldman 1994",
     "latex": r"E(t) = \left|\tilde\theta + i\,\mathcal{H}[\tilde\theta]\right|,\ "
              r"E_{max} = \max_t E,\ \Omega_p = \Omega(t_{E_{max}})"},
    {"name": "slow flow", "tag": "[DERIVED]", "citation": "linear passage through resonance, after Markert & Seidler 2001",
     "latex": r"\frac{dB}{du} = -xB - \frac{i}{2}e^{iu^2/2},\quad x = \zeta/\sqrt{\bar\alpha},"
              r"\quad E\sqrt{\bar\alpha}/\gamma_a = |B|"},
    {"name": "slow flow, closed form", "tag": "[DERIVED]", "citation": "this project (Faddeeva function w)",
     "latex": r"|B(u)| = \tfrac12\sqrt{\pi/2}\,\left|w\!\left(e^{-3i\pi/4}(u-ix)/\sqrt2\right)\right|,"
              r"\ G(x)=\max_u|B|,\ D(x)=\arg\max_u|B|"},
    {"name": "Emax/Omega_p formula", "tag": "this project (not Li 2015 Eq. 15)",
     "citation": "designcalc's closed-form estimate, built on Markert & Seidler 2001",
     "latex": r"E_{max} = k_{dir}\,G(x)\,\frac{\gamma_a - F_h(E_{max})}{\omega_e(E_{max})\sqrt{\bar\alpha}},"
              r"\quad \Omega_p = \omega_e\sqrt{1-2\zeta^2/\omega_e^2} \pm D(x)\sqrt{\bar\alpha}"},
    {"name": "nonlinear slow flow", "tag": "[DERIVED]",
     "citation": "designcalc: first-order averaging of the reconstructed model",
     "latex": r"b' = -\zeta b - \frac{F_h(|b|)}{2\omega_e}\frac{b}{|b|} - \frac{i\gamma_a}{2\omega_e}"
              r"e^{i(\psi-\varphi)},\quad \varphi' = \omega_e(|b|)"},
]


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
        from .simulate import run_runup

        from .averaged import averaged_estimate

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


#: equations of the dimensional run-up (Li 2015, Eq. 7 and the mapping of Eq. 10, both [RECON])
STARTUP_EQUATIONS = [
    {"name": "lumping of the transmission", "tag": "[RECON]", "citation": "Li 2015, Eq. 7 (reconstructed)",
     "latex": r"I_{eq} = \sum_i I_i n_i^2 = I_1 + I_2 + I_3\left(\frac{R_2}{R_3}\right)^2 + "
              r"I_4\left(\frac{R_2R_3'}{R_3R_4}\right)^2,\quad T_d = \sum_i n_i T_{d,i}"},
    {"name": "flywheel-driven SDOF", "tag": "[RECON]", "citation": "Li 2015, Eq. 7 (reconstructed)",
     "latex": r"I_{eq}\ddot\delta + C\dot\delta + T_{CD}(\delta,\dot\delta) = I_{eq}\ddot\theta_f(t) + T_d,"
              r"\quad \delta = \theta_f - \theta_{hub}"},
    {"name": "firing frequency", "tag": "[SEED]", "citation": "Li 2015, Eq. 9c",
     "latex": r"\Omega(t) = n\,\bar\omega_f(t),\quad \alpha = d\Omega/dt\ \text{at the passage}"},
    {"name": "dimensionless parameters", "tag": "[RECON]", "citation": "Li 2015, Eq. 10 (reconstructed)",
     "latex": r"\omega_1 = \sqrt{K_{II}/I_{eq}},\ \zeta = \frac{C}{2\sqrt{K_{II}I_{eq}}},\ \eta = \frac{K_I}{K_{II}},"
              r"\ \gamma_{m,a} = \frac{T_{m,a}}{K_{II}},\ \bar\alpha = \frac{\alpha}{\omega_1^2},"
              r"\ \bar t = \omega_1 t"},
    {"name": "Hilbert envelope", "tag": "[SEED]", "citation": "Li 2015, Illustrative design studies",
     "latex": r"E(t) = \left|\tilde\delta + i\,\mathcal{H}[\tilde\delta]\right|,\ "
              r"E_{max} = \max_t E,\ \Omega_p = \Omega(t_{E_{max}})"},
]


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
