"""Report section "Model-discrepancy diagnosis" and the figures and tables it shares with the
``diagnosis.html`` page (:mod:`designcalc.report.diagnosis_page`) of ``designcalc diagnose``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..blocks import Column, Paragraph, Section, Table
from ..equations import equation
from ..figures import figure_block, literal, pyplot
from ...labels import mechanism_label, nuisance_label, parameter_label, plural, stage_label, verdict_label
from ..render import format_value

#: bibliography keys (:data:`designcalc.report.references.BIBLIOGRAPHY`) of the diagnosis
REFERENCES = ("krak2016", "saleh2015", "kass1995")


def figures(d) -> list[tuple]:
    """(title, matplotlib figure) of the overlay/residual plot and the P-P acceleration bars of
    each run of a :class:`designcalc.app.diagnose.CaseDiagnosis`."""
    plt = pyplot()
    result = d.result
    p = result.problem
    sig = p.signal
    unit = {"omega": "rad/s", "theta": "rad", "alpha": "rad/s²"}[sig]
    out = []
    for i, run in enumerate(p.runs):
        m = run.measurement
        name = Path(m.source).name
        b, e = result.baseline.sims[i], result.extended.sims[i]
        end = p.active_end[i]
        sel_m = (m.t >= run.t_start) & (m.t <= end + 0.1 * (end - run.t_start))
        sel_s = b.t <= end + 0.1 * (end - run.t_start)
        fig, ax = plt.subplots(3, 1, figsize=(9, 8.5), sharex=True)
        ax[0].plot(1e3 * m.t[sel_m], m.theta[sel_m], color="0.55", lw=1.0, label="measured")
        ax[0].plot(1e3 * b.t[sel_s], b.theta[sel_s], color="tab:red", lw=1.0, label="baseline")
        if result.cause != "none":
            ax[0].plot(1e3 * e.t[sel_s], e.theta[sel_s], color="tab:blue", lw=1.0, ls="--",
                       label=f"extended ({mechanism_label(result.cause)})")
        ax[0].set_ylabel("θ [rad]")
        ax[0].legend(loc="upper right", fontsize=8)
        ym = m.signal(sig)
        ax[1].plot(1e3 * m.t[sel_m], ym[sel_m], color="0.55", lw=0.8, label="measured")
        ax[1].plot(1e3 * b.t[sel_s], b.signal(sig)[sel_s], color="tab:red", lw=0.9, label="baseline")
        if result.cause != "none":
            ax[1].plot(1e3 * e.t[sel_s], e.signal(sig)[sel_s], color="tab:blue", lw=0.9, ls="--", label="extended")
        ax[1].set_ylabel(f"{sig} [{unit}]")
        view = d.views[i]
        ax[2].plot(1e3 * b.t[sel_s], view.baseline_residual[sel_s], color="tab:red", lw=0.8, label="baseline − measured")
        if result.cause != "none":
            ax[2].plot(1e3 * e.t[sel_s], view.extended_residual[sel_s], color="tab:blue", lw=0.8,
                       label="extended − measured")
        ax[2].axhspan(-p.noise[i], p.noise[i], color="0.85", label="±1 noise level")
        ax[2].set_ylabel(f"residual [{unit}]")
        ax[2].set_xlabel("time t [ms]")
        ax[2].legend(loc="upper right", fontsize=8)
        for w in p.holdout:
            if w.run == i:
                for a in ax:
                    a.axvspan(1e3 * w.lo, 1e3 * w.hi, color="tab:green", alpha=0.07)
        ax[0].set_title(f"{literal(name)}: measured, baseline and extended (green band: held-out data)", fontsize=10)
        out.append((f"Overlay and residuals, {name}", fig))
        # P-P acceleration per period: the models' θ̈ derived from their θ̇ as the record's was
        pm = view.measured.p2p_alpha_norm[:6]
        pb = view.baseline.p2p_alpha_norm[:6]
        pe = view.extended.p2p_alpha_norm[:6]
        n = min(len(pm), len(pb), len(pe))
        if n:
            fig, ax = plt.subplots(figsize=(7, 3.2))
            x = np.arange(1, n + 1)
            ax.bar(x - 0.27, pm[:n], 0.27, color="0.55", label="measured")
            ax.bar(x, pb[:n], 0.27, color="tab:red", label="baseline")
            if result.cause != "none":
                ax.bar(x + 0.27, pe[:n], 0.27, color="tab:blue", label="extended")
            noise = view.noise_p2p
            if np.isfinite(noise) and noise > 0:
                ax.axhline(noise, color="0.3", ls=":", lw=1.0, label="P-P of the noise alone")
            ax.set_xlabel("period")
            ax.set_ylabel("P-P normalized θ̈")
            ax.legend(fontsize=8)
            out.append((f"Peak-to-peak normalized acceleration per period, {name} (the models' θ̈ "
                        f"{_DERIVED.get(_derivation(run), 'as simulated')}; dotted: the P-P that the record's "
                        f"noise gives alone)", fig))
    return out


#: the fit signal of the diagnosis as a person reads it
_SIGNALS = {"omega": "ω (angular velocity)", "theta": "θ (angle)", "alpha": "θ̈ (angular acceleration)",
            "torque": "torque"}


def _derivation(run) -> str:
    derived = run.measurement.derived
    return "theta" if "omega" in derived and "alpha" in derived else "omega" if "alpha" in derived else ""


#: how the models' θ̈ is derived to compare with the record's (:func:`as_measured_signature`)
_DERIVED = {"theta": "differentiated twice from their θ on the record's samples, as the record's was",
            "omega": "differentiated from their θ̇ on the record's samples, as the record's was"}


def metric_rows(d) -> list[dict]:
    """Metrics of the record and of the models per run of a
    :class:`designcalc.app.diagnose.CaseDiagnosis`; the models' through the record's own
    differentiation (:class:`designcalc.app.diagnose.RunView`)."""
    result = d.result
    rows = []
    for run, view in zip(result.problem.runs, d.views):
        name = Path(run.measurement.source).name
        views = [("measured", view.measured), ("baseline", view.baseline)]
        if result.cause != "none":
            views.append(("extended", view.extended))
        for label, m in views:
            pp = list(m.p2p_alpha_norm[:6]) + [None] * (6 - min(len(m.p2p_alpha_norm), 6))
            rows.append({"run": name, "model": label, "p2p": pp, "t_ds_ss": m.t_ds_ss, "t_ss_ni": m.t_ss_ni,
                         "lam": m.impact_interval_norm})
    return rows


def _paragraphs(lines, prefix: str = "• "):
    return [Paragraph(prefix + s) for s in lines]


def _parameter_table(params: dict, caption: str):
    rows = [[parameter_label(name), stage_label(p.get("stage", "—")), format_value(p["value"], p["unit"]),
             format_value(p["stderr"], p["unit"], 2)] for name, p in params.items()]
    return Table(columns=[Column("Parameter"), Column("Stage"), Column("Value"), Column("Standard error")],
                 rows=rows, caption=caption)


def _ranking_table(ranking: list[dict]):
    rows = []
    for r in ranking:
        par = ", ".join(f"{parameter_label(k)} = {format_value(v['value'], v.get('unit'))}"
                        + (f" ({stage_label(v['stage'])})" if "stage" in v else "")
                        for k, v in r["parameters"].items()) or "—"
        rows.append([mechanism_label(r["cause"]), par, r["score"], r["delta_score"], r["delta_chi2_holdout"],
                     r["error"]])
    return Table(columns=[Column("Cause"), Column("Parameters"), Column("BIC"), Column("ΔBIC vs baseline"),
                          Column("Held-out Δχ²"), Column("Held-out error")],
                 rows=rows, caption="Ranking of the candidate mechanisms (lower BIC is better; a cause is named "
                                    "when ΔBIC > 10 and held-out Δχ² > 4)")


def _metric_table(d, doc: dict):
    errors = {"measured": None, "baseline": doc["baseline"]["error"], "extended": doc["extended"]["error"]}
    rows = []
    for r in metric_rows(d):
        pp = r["p2p"][:3]
        rows.append([Path(r["run"]).name, r["model"], r["t_ds_ss"], r["t_ss_ni"], r["lam"], *pp,
                     errors[r["model"]]])
    cols = [Column("Run"), Column("Model"), Column("t̄ DS→SS"), Column("t̄ SS→NI"), Column("λ̄"),
            Column("P-P θ̄'' 1"), Column("P-P θ̄'' 2"), Column("P-P θ̄'' 3"), Column("Held-out error")]
    return Table(columns=cols, rows=rows,
                 caption="Metrics measured vs baseline vs extended (normalised time t̄ = t/τ_n and acceleration "
                         "θ̄'' of Krak 2016, Eq. 14; λ̄ the impact interval of Saleh 2015, Eq. 10; error on the fit "
                         "signal over the held-out data)")


def diagnosis_section(d, case):
    """The report section (:class:`designcalc.report.Section`) of a
    :class:`designcalc.app.diagnose.CaseDiagnosis`."""
    doc = d.document
    pyplot()  # the report's matplotlib style (Agg, text as paths)
    runs = ", ".join(Path(f).name for f in d.files)
    noise = doc["noise"]
    extension = doc.get("extension", [])
    found = ", ".join(e["term"] + (f" ({stage_label(e['stage'])})" if "stage" in e else "") for e in extension)
    causes = " + ".join(mechanism_label(c) for c in doc["causes"]) or mechanism_label("none")
    verdict = (f"Diagnosis of {plural(len(d.files), 'measured run')} ({runs}): "
               f"cause{'s' if len(doc['causes']) > 1 else ''}: {causes}; "
               f"verdict: {verdict_label(doc['verdict'])}"
               + (f" (data-driven extra torque: {found})" if found else "")
               + (f", held-out gain = {100 * doc['gain']:.0f} %" if doc["cause"] != "none" or extension else "")
               + f"; noise level {format_value(noise['level'], noise['unit'], 3)} on the fit signal "
                 f"{_SIGNALS.get(noise['signal'], noise['signal'])}.")
    blocks = [Paragraph(verdict, emphasis=True), Paragraph("Findings (what the baseline model gets wrong):")]
    blocks += _paragraphs(doc["discrepancies"])
    if doc["unexplained"]:
        blocks.append(Paragraph("Structure the model does not explain:"))
        blocks += _paragraphs(f["description"] for f in doc["unexplained"])
    if doc["nuisance"]:
        blocks.append(Paragraph("Test nuisances (estimated with the fit, never a cause): " + "; ".join(
            f"{nuisance_label(k)} = {format_value(v['value'], v['unit'], 4)} ± {format_value(v['stderr'], v['unit'], 2)}"
            for k, v in doc["nuisance"].items()) + "."))
    for title, fig in figures(d):
        note = " (green band: held-out data)" if title.startswith("Overlay") else ""
        blocks.append(figure_block(fig, f"{title}: measured, baseline and extended{note}"))
    blocks.append(_metric_table(d, doc))
    blocks.append(_ranking_table(doc["ranking"]))
    if doc["cause"] != "none":
        named = causes
        blocks.append(_parameter_table(doc["parameters"], f"Fitted parameters of {named} (all data; standard "
                                                          "errors from the Jacobian, the noise level and the "
                                                          "residual's effective sample size)"))
        for cause, latex, desc, cite, status in d.equations:
            blocks.append(Paragraph(f"Equation of the named mechanism, {mechanism_label(cause)}:"))
            blocks.append(equation(latex, desc, cite, status))
        if doc["remaining_discrepancies"]:
            blocks.append(Paragraph("Remaining discrepancies of the extended model:"))
            blocks += _paragraphs(doc["remaining_discrepancies"])
    if extension:
        blocks.append(Paragraph("Discovered terms (data-driven: terms outside the physical vocabulary, fitted "
                                "because the named mechanisms left structure; not a named cause). The extended "
                                "case carries them as [[extra_torque]] tables:"))
        rows = [[e["term"] + (f" ({e['stage']})" if "stage" in e else ""), e["expression"], e["value"], e["stderr"],
                 e["unit"], e["description"]] for e in extension]
        blocks.append(Table(columns=[Column("Term"), Column("Torque per unit coefficient"), Column("Coefficient (SI)"),
                                     Column("Standard error"), Column("Unit"), Column("What it is")], rows=rows,
                            caption="Discovered extra torque terms c·φ(θ, θ̇) of the extended model (all data)"))
        if doc["cause"] == "none" and doc["remaining_discrepancies"]:
            blocks.append(Paragraph("Remaining discrepancies of the extended model:"))
            blocks += _paragraphs(doc["remaining_discrepancies"])
    if doc["cause"] == "none" and not extension:
        blocks.append(Paragraph("No candidate mechanism beats the baseline by more than the noise explains: "
                                "no extended model is proposed."))
    blocks.append(equation(r"\mathrm{BIC} = \chi^{2} + k\ln n + 2\ln m,\quad \chi^{2} = \sum_i (r_i/\sigma)^{2}",
                           "evidence score of a candidate (k parameters, n training samples, m variants, "
                           "residuals normalised by the noise level sigma estimated from the data)",
                           "Kass & Raftery 1995", "SEED"))
    if doc.get("per_record"):  # report --measured A B ... with --per-record (the default, as in diagnose)
        blocks.append(Paragraph("Each record diagnosed alone, compared with the joint diagnosis:"))
        blocks += _paragraphs(d.record_lines)
    for w in doc["warnings"]:
        blocks.append(Paragraph("Warning: " + w, emphasis=True))
    refs = list(REFERENCES)
    return Section(key="diagnosis", title="Model-discrepancy diagnosis", blocks=blocks, references=refs,
                   summary=[Paragraph(verdict)])


def section(bundle) -> Section | None:
    """The diagnosis section of a step-response case (``sdof-step`` or ``chain``) when the report is
    given measured runs (``designcalc report CASE --measured RUN.csv``)."""
    if bundle.diagnosis is None:
        return None
    return diagnosis_section(bundle.diagnosis, bundle.case)
