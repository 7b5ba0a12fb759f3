"""Report section "Fit to targets" (``designcalc report CASE --fit DIR``): the targets against what
the fitted case achieves, the fitted parameters with standard errors, bounds and robustness, the
conflicts of limits that cannot be met, and the convergence of the search. Reads the ``fit.json``
document of ``designcalc fit`` (:mod:`designcalc.fit.solve`); the template only formats."""

from __future__ import annotations

from ...fit.solve import STATUS_TEXT, goal_text
from ...labels import metric_label, path_label, plural, unit_label
from ..blocks import Column, Paragraph, Section, Table
from ..figures import figure_block, pyplot

REFERENCES = ("storn1997",)


def section(bundle) -> Section | None:
    """The fit section when the report is given the ``fit.json`` of ``designcalc fit``."""
    doc = bundle.fit
    if doc is None:
        return None
    return fit_section(doc)


def _goal(t: dict) -> str:
    """The goal without its unit (the table's unit column holds it)."""
    return goal_text(t, lambda v: f"{v:.4g}", lambda v: f"{v:.2g}")


def fit_section(doc: dict) -> Section:
    """The section from a ``fit.json`` document."""
    targets, params = doc["targets"], doc["parameters"]
    fitted = [t for t in targets.values() if not t.get("held_out")]  # held_out: absent before issue 26
    n_met = sum(t["met"] for t in fitted)
    status = STATUS_TEXT[doc["status"]]
    blocks: list = [Paragraph(
        f"The fit of {plural(len(params), 'free parameter')} to {plural(len(fitted), 'fitted target')} ({doc['targets_file']}): "
        f"{status} ({n_met} of {len(fitted)} met); χ² = {doc['chi2']:.3g}. Search: differential evolution "
        f"(seed {doc['seed']}, {doc['convergence']['population']} members per parameter, at most "
        f"{doc['convergence']['generations']} generations) and a Nelder–Mead polish, "
        f"{doc['convergence']['evaluations']} evaluations ({doc['executor']}).",
        emphasis=doc["status"] != "met")]
    held_out = [t for t in targets.values() if t.get("held_out")]
    if held_out:
        blocks.append(Paragraph(
            f"Held out (predicted by the fitted case, not fitted; not counted in the status): "
            f"{sum(t['met'] for t in held_out)} of {len(held_out)} met, χ² = {doc['chi2_held_out']:.3g}.",
            emphasis=not all(t["met"] for t in held_out)))
    for c in doc["conflicts"]:
        blocks.append(Paragraph("Conflict: " + c["message"] + ".", emphasis=True))
    rows = []
    for name, t in targets.items():
        rel = t.get("relative_error")
        label = metric_label(name) + (" (held out)" if t.get("held_out") else "")
        rows.append([label, unit_label(t["unit"]), _goal(t), t["start"], t["achieved"],
                     None if rel is None else 100 * rel, t["residual"], "yes" if t["met"] else "NO"])
    blocks.append(Table([Column("target"), Column("unit"), Column("goal"), Column("start", digits=4),
                         Column("fitted", digits=4), Column("error [%]", digits=2), Column("residual [σ]", digits=2),
                         Column("met")], rows,
                        caption="Targets: the goal (value ± σ, or a limit), the start (the case's own values), the "
                                "fitted case's, the relative error and the residual in σ. A value target is met within "
                                "its tolerance (default 2σ), a limit when it holds."))
    prow = []
    fragile = {p: r["fragile"] for p, r in doc["robustness"].items()}
    for path, p in params.items():
        prow.append([path_label(path), unit_label(p["unit"]), p["start"], p["value"],
                     p["stderr"] if p["identifiable"] else None, f"{p['lower']:.4g} … {p['upper']:.4g}",
                     ("at bound; " if p["at_bound"] else "") + (", ".join(metric_label(f) for f in fragile.get(path, []))
                                                                 or "none")])
    blocks.append(Table([Column("parameter"), Column("unit"), Column("start", digits=5), Column("fitted", digits=5),
                         Column("std. error", digits=2), Column("bounds"), Column("fragile targets (±5 %)")], prow,
                        caption="Fitted parameters (SI). Standard errors from the linearised covariance (JᵀJ)⁻¹ of "
                                "the σ-normalised residuals ('—': not identifiable from these targets). A target is "
                                "fragile in a parameter when a ±5 % change makes its metric jump (the fit sits next "
                                "to a discontinuity, e.g. an impact that appears or disappears)."))
    hist = doc["convergence"]["history"]
    if len(hist) > 1:
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(6.0, 2.6))
        ax.semilogy(range(1, len(hist) + 1), [max(h, 1e-12) for h in hist], marker=".")
        ax.set_xlabel("generation (last: after the polish)")
        ax.set_ylabel("objective Σ r²")
        ax.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        blocks.append(figure_block(fig, "Convergence: the best objective after each generation of the search.",
                                   "convergence of the fit"))
    return Section("fit", "Fit to targets", blocks, references=REFERENCES)
