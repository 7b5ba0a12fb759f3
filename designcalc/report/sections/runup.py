"""Report section "Run-up transient": E_max and Ω_p numerically and by the formula, the envelope
through resonance, the design chart over the sweep rate and the equations (from
:func:`designcalc.app.report_data.runup_report_data`)."""

from __future__ import annotations

from ...labels import path_label
from ..blocks import Column, Paragraph, Section, Table
from ..equations import equation_blocks
from ..figures import figure_block, pyplot
from ..render import friendly


def section(bundle) -> Section | None:
    """The run-up section of a ``runup-sdof`` case (a chain start-up has its own,
    :mod:`.startup`)."""
    if bundle.runup is None:
        return None
    return runup_section(bundle.runup)


_RUNUP_NUMBERS = (
    ("E_max (numerical)", "Emax"), ("Ω_p (numerical)", "Omega_p"), ("time of E_max t̄_p = ω_1 t_p", "t_p"),
    ("E_max (formula)", "Emax_formula"), ("Ω_p (formula)", "Omega_p_formula"),
    ("formula error on E_max", "formula_error"), ("formula error on Ω_p", "Omega_p_formula_error"),
    ("integration method", "method"), ("located events", "n_events"), ("samples", "n_samples"),
)


def runup_section(data: dict) -> Section:
    """Section "Run-up transient" from the data of :func:`designcalc.app.report_data.runup_report_data`."""
    blocks: list = []
    for text in (data.get("labels") or {}).values():
        blocks.append(Paragraph(str(text), emphasis=True))
    numbers = data.get("numbers") or {}
    rows = [[label, friendly(numbers.get(key), "")] for label, key in _RUNUP_NUMBERS if key in numbers]
    if rows:
        blocks.append(Table(columns=[Column("Result (dimensionless)"), Column("Value")], rows=rows,
                            caption="Passage through resonance: maximum envelope and its frequency."))
    for w in numbers.get("warnings") or ():
        blocks.append(Paragraph(f"Warning: {w}", emphasis=True))
    params = data.get("parameters") or {}
    if params:
        blocks.append(Table(columns=[Column("Parameter"), Column("Value")],
                            rows=[[path_label(f"runup.{k}"), friendly(v, "")] for k, v in params.items()],
                            caption="Parameters of the dimensionless start-up model."))
    env = data.get("envelope_chart")
    if env:
        blocks.append(_envelope_figure(env))
    chart = data.get("design_chart")
    if chart:
        blocks.append(_design_chart_figure(chart))
    blocks += equation_blocks(data.get("equations"))
    summary = [["E_max numerical / formula", f"{friendly(numbers.get('Emax'), '')} / {friendly(numbers.get('Emax_formula'), '')}"],
               ["Ω_p numerical / formula", f"{friendly(numbers.get('Omega_p'), '')} / {friendly(numbers.get('Omega_p_formula'), '')}"],
               ["formula error on E_max", friendly(numbers.get("formula_error"), "")]]
    summary += [["warning", str(w)] for w in numbers.get("warnings") or ()]
    return Section(key="runup", title=data.get("title") or "Run-up transient", blocks=blocks,
                   references=list(data.get("references") or []),
                   summary=[Table(columns=[Column("Result (dimensionless)"), Column("Value")], rows=summary)]
                   if "Emax" in numbers else [])


def _envelope_figure(env: dict):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    x = env.get("Omega") or env.get("t")
    ax.plot(x, env["theta"], color="0.55", lw=0.5, label="θ")
    ax.plot(x, env["envelope"], color="#c0392b", lw=1.2, label="envelope E")
    if env.get("Omega_p") is not None and env.get("Emax") is not None:
        ax.plot([env["Omega_p"]], [env["Emax"]], "ko", ms=5, label="E_max (numerical)")
    if env.get("Omega_p_formula") is not None and env.get("Emax_formula") is not None:
        ax.plot([env["Omega_p_formula"]], [env["Emax_formula"]], "s", mfc="none", mec="#2471a3", ms=7,
                label="E_max (formula)")
    ax.set_xlabel(env.get("x_label", "Ω [-]"))
    ax.set_ylabel(env.get("y_label", "θ, E [-]"))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    return figure_block(fig, "Response and Hilbert envelope through resonance, with E_max and Ω_p.")


def _design_chart_figure(chart: dict):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 3.4))
    ax.plot(chart["sweep_rate"], chart["Emax_numerical"], "o-", color="k", lw=1.0, ms=4, label="numerical")
    ax.plot(chart["sweep_rate"], chart["Emax_formula"], "s--", color="#2471a3", lw=1.0, ms=4, mfc="none",
            label="formula")
    if chart.get("x_scale") == "log":
        ax.set_xscale("log")
    ax.set_xlabel(chart.get("x_label", "sweep rate ᾱ [-]"))
    ax.set_ylabel(chart.get("y_label", "E_max [-]"))
    ax.legend(fontsize=7)
    return figure_block(fig, "Design chart: E_max against the dimensionless sweep rate ᾱ.")
