"""Report section "Diagnosis from published metrics" (``designcalc report CASE --measured-metrics
METRICS.toml``; also the ``diagnosis.html`` page of ``designcalc diagnose --measured-metrics``): the
measured metrics against the baseline and the extended model, the mechanisms named with their
parameters, the gain on the held-out metrics, the ranking of every candidate and what remains
unexplained. Numbers from :func:`designcalc.app.diagnose.diagnose_metrics_case`."""

from __future__ import annotations

from ...labels import mechanism_label, metric_label, parameter_label, stage_label, verdict_label
from ..blocks import Column, Paragraph, Section, Table
from ..render import format_value
from ..figures import figure_block, pyplot

REFERENCES = ("krak2016", "saleh2015", "kass1995", "storn1997")


def section(bundle) -> Section | None:
    """The diagnosis from published metrics: one section per measured-metrics file of the report
    (``bundle.metrics_diagnoses``: (file, :class:`designcalc.app.diagnose.MetricCaseDiagnosis`))."""
    if not bundle.metrics_diagnoses:
        return None
    sections = [metrics_section(d.document) for _, d in bundle.metrics_diagnoses]
    if len(sections) == 1:
        return sections[0]
    blocks: list = []
    for (path, d), sec in zip(bundle.metrics_diagnoses, sections):
        doc = d.document
        blocks.append(Paragraph(f"{path}: fitted {_names(doc['protocol']['fit'])}; held out "
                                f"{_names(doc['protocol']['held_out'])}.", emphasis=False))
        blocks.extend(sec.blocks)
    return Section("metrics-diagnosis", "Diagnosis from published metrics", blocks, references=REFERENCES)


def _names(names: list[str]) -> str:
    return ", ".join(metric_label(n) for n in names) if names else "none"


def metrics_section(doc: dict) -> Section:
    """The section from a metric ``diagnosis.json`` document."""
    proto, causes = doc["protocol"], doc["causes"]
    base, ext = doc["baseline"], doc["extended"]
    blocks: list = []
    if causes:
        head = (f"Cause: {' + '.join(mechanism_label(c) for c in causes)}. Fitted on {_names(proto['fit'])}, the extended model predicts the "
                f"held-out {_names(proto['held_out'])} with an RMS error of {ext['error']:.2g} σ instead of the "
                f"baseline's {base['error']:.2g} σ (gain {doc['gain']:.2f}). Verdict: {verdict_label(doc['verdict'])}.")
    else:
        best = next((r for r in doc["ranking"] if r["cause"] != "none"), None)
        more = "" if best is None else (f" The best candidate, {mechanism_label(best['cause'])}, changes the score by "
                                        f"{best['delta_score']:.3g} and the held-out χ² by "
                                        f"{best['delta_chi2_holdout']:.3g} (thresholds {proto['bic_threshold']:g} "
                                        f"and {proto['holdout_threshold']:g}).")
        head = ("No candidate mechanism explains the published metrics better than the baseline by the evidence "
                f"rules: cause = none. Verdict: {verdict_label(doc['verdict'])}." + more)
    if causes and doc["gain"] < 0.1:
        head += (f" The named mechanism barely improves the prediction of the held-out metrics (gain "
                 f"{doc['gain']:.2f}): it passes the evidence rules on the fitted metrics but does not explain the gap.")
    ins = doc.get("in_sample")
    if ins and ins["fits"]:
        b = ins["fits"][0]
        pars = ", ".join(f"{parameter_label(k)} = {format_value(v['value'], v['unit'], 3)}" for k, v in b["parameters"].items())
        worst = [f"{k} ({r:+.1f} σ)" for k, r in b["residuals"].items() if r is not None and abs(r) > 2]
        head += (f" Refitted on every metric (in-sample), {mechanism_label(b['cause'])} ({pars}) closes most of the gap: χ² "
                 f"{ins['baseline_chi2']:.3g} → {b['chi2']:.3g}, RMS {ins['baseline_error']:.2g} σ → {b['error']:.2g} σ"
                 + (f"; still off by more than 2 σ: {', '.join(worst)}." if worst else "."))
    blocks.append(Paragraph(head, emphasis=True))
    chain = doc["measurement"]
    if chain["acceleration"] != "exact":
        eff = [v for v in chain["chain_effect_on_baseline"].values() if v is not None]
        span = f" (it changes the baseline's P-P by {100 * min(eff):+.1f} … {100 * max(eff):+.1f} %)" if eff else ""
        blocks.append(Paragraph(
            f"Measurement chain: the measured θ̈ was computed by {chain['acceleration']} of θ sampled every "
            f"{1e3 * chain['sample_period']:.3g} ms; every model's θ̈ is computed the same way before its P-P is "
            f"taken{span}."))
    blocks.append(Paragraph(
        "Every model keeps the baseline's initial angle (θ̄o; its initial torque is re-set on the loading branch) "
        "and is normalised with the baseline's τ_n and θ_0+, as the measurement was (Krak 2016, Eq. 14). χ² uses "
        "the published σ (the spread of the sets, not the error of their mean: the test is conservative)."))
    rows = []
    for r in doc["targets"]:
        rows.append([metric_label(r["name"]) + (" (held out)" if r["held_out"] else ""), f"{r['measured']:.4g} ± {r['sigma']:.2g}",
                     r["baseline"], r["baseline_residual"], r["predicted"], r["predicted_residual"], r["extended"],
                     r["extended_residual"]])
    blocks.append(Table([Column("metric"), Column("measured"), Column("baseline", digits=4),
                         Column("r [σ]", digits=2), Column("extended, fit", digits=4), Column("r [σ]", digits=2),
                         Column("extended, all", digits=4), Column("r [σ]", digits=2)], rows,
                        caption="Published metrics against the models: the baseline (the case), the extended model "
                                "fitted on the fitted metrics only (its held-out rows are predictions), and refitted "
                                "on every metric (the reported parameters); r = (model − measured)/σ."))
    if doc["parameters"]:
        prow = [[parameter_label(k), stage_label(p.get("stage", "—")), format_value(p["value"], p["unit"]),
                 format_value(p.get("stderr"), p["unit"], 2), "yes" if p.get("at_bound") else "no"]
                for k, p in doc["parameters"].items()]
        blocks.append(Table([Column("parameter"), Column("stage"), Column("value"),
                             Column("std. error"), Column("at a bound")], prow,
                            caption="Fitted parameters of the named mechanisms (refitted on every metric; standard "
                                    "errors from the linearised covariance with the published σ; at a bound, e.g. "
                                    "a damping of 0, the standard error says little)."))
    rank = [[mechanism_label(r["cause"]), r["delta_score"], r["chi2_train"], r["chi2_holdout"], r["error"]] for r in doc["ranking"]]
    blocks.append(Table([Column("candidate"), Column("Δ score", digits=3), Column("χ² fitted", digits=3),
                         Column("χ² held out", digits=3), Column("held-out RMS [σ]", digits=2)], rank,
                        caption="Every candidate (best variant), best score first: Δ score = baseline BIC − candidate "
                                f"BIC (named when > {proto['bic_threshold']:g} and the held-out χ² drops by more than "
                                f"{proto['holdout_threshold']:g})."))
    ins = doc.get("in_sample")
    if ins and ins["fits"]:
        top = ins["fits"][:8]
        rows = [[mechanism_label(f["cause"]), f["chi2"], f["error"], f["score"],
                 "; ".join(f"{parameter_label(k)} = {format_value(v['value'], v['unit'])}" for k, v in f["parameters"].items())]
                for f in top]
        rows.append(["none (baseline)", ins["baseline_chi2"], ins["baseline_error"], ins["baseline_chi2"], ""])
        blocks.append(Table([Column("refitted on every metric"), Column("χ²", digits=3), Column("RMS [σ]", digits=2),
                             Column("BIC", digits=3), Column("parameters")], rows,
                            caption="What closes the gap in-sample: each cause and pair refitted on all the published "
                                    "metrics (no held-out test, so this is description, not evidence of a cause)."))
    for u in doc["unexplained"]:
        blocks.append(Paragraph("Unexplained: " + u["finding"] + "."))
    fig = _figure(doc)
    if fig is not None:
        blocks.append(fig)
    return Section("metrics-diagnosis", "Diagnosis from published metrics", blocks, references=REFERENCES)


def _figure(doc: dict):
    rows = [r for r in doc["targets"] if r["metric"] == "p2p_alpha_norm" and r["index"] is not None]
    if len(rows) < 2:
        return None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 3.0))
    k = [r["index"] for r in rows]
    ax.errorbar(k, [r["measured"] for r in rows], yerr=[r["sigma"] for r in rows], fmt="o", color="k",
                capsize=3, label="measured (μ ± σ)")
    ax.plot(k, [r["baseline"] for r in rows], "s--", label="baseline")
    if doc["causes"]:
        ax.plot(k, [r["predicted"] for r in rows], "^-", label="extended, fitted on the fitted metrics")
    for r in rows:
        if r["held_out"]:
            ax.axvspan(r["index"] - 0.4, r["index"] + 0.4, color="0.9", zorder=0)
    ax.set_xlabel("period (shaded: held out)")
    ax.set_ylabel("P-P of normalised θ̈")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return figure_block(fig, "Peak-to-peak normalised acceleration per period: published measurement, baseline "
                             "and extended model.", "P-P per period")
