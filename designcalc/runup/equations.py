"""The equations of the run-up models as report entries (LaTeX with their citation and status tag:
``[RECON]`` for the reconstructed model of Li 2015, ``[DERIVED]`` for this project's derivations,
"this project" for the formula), held with the model as :mod:`designcalc.sizing.equations` holds the
rig's relations: :data:`EQUATIONS` (the dimensionless start-up model of a ``runup-sdof`` case) and
:data:`STARTUP_EQUATIONS` (the dimensional run-up of a chain start-up, Li 2015, Eq. 7).
"""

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
