"""Adapters: the data other capabilities return for the report, turned into sections.

The sizing (issue 6), modal (issue 7) and run-up (issue 8) capabilities each expose a
``*_report_data(case) -> dict`` with their numbers (SI or dimensionless), LaTeX equations with
citations and status tags, and references; they do not format. The functions below build a
:class:`~designcalc.report.blocks.Section` from those dicts. They use only the documented keys
and render what is present (a missing optional key leaves its block out). A provider that already
returns a ``Section`` is passed through unchanged.
"""

from __future__ import annotations

import math
from typing import Any

from .blocks import Check, Checklist, Column, Paragraph, Section, Table
from .equations import equation
from .figures import figure_block, pyplot
from .render import pretty_unit, significant
from ..units import to_unit

#: unit given by a capability -> friendlier display unit
_FRIENDLY = {"Pa": "kPa", "m": "mm", "s": "ms", "rad": "deg", "N*m/rad": "N*m/deg", "N·m/rad": "N*m/deg"}


def friendly(value: Any, unit: str | None, digits: int = 4) -> str:
    """``value`` [unit] printed in a friendlier unit when one is known (Pa -> kPa, m -> mm, ...)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if not isinstance(value, (int, float)):
        return str(value)
    unit = (unit or "").strip()
    if unit in ("", "-", "1"):
        return significant(float(value), digits)
    target = _FRIENDLY.get(unit)
    if target:
        try:
            return f"{significant(to_unit(float(value), target), digits)} {pretty_unit(target)}"
        except Exception:  # an unparseable unit: print as given
            pass
    return f"{significant(float(value), digits)} {pretty_unit(unit)}"


def status_of(tag: str | None) -> tuple[str, str]:
    """Map a capability's tag text to (status, note about the tag): ``"[RECON]"`` -> RECON, ...

    Tags that are not one of SEED/FIX/DERIVED/RECON (e.g. "this project") map to DERIVED and the
    original text is kept in the note."""
    text = (tag or "").strip()
    upper = text.upper()
    for status in ("RECON", "FIX"):
        if status in upper:
            return status, "" if upper.strip("[]") == status else text
    if "DERIVED" in upper:
        return "DERIVED", "" if upper.strip("[]") == "DERIVED" else text
    if upper.strip("[]") in ("SEED", ""):
        return "SEED", ""
    return "DERIVED", text


def reference_key(text: str) -> str:
    """Map a full citation to a bibliography key when it is one of the project's papers."""
    t = text.lower()
    if "krak" in t and "2016" in t:
        return "krak2016"
    if "saleh" in t and "2015" in t:
        return "saleh2015"
    if t.startswith("li") or "li, l." in t or "l. li" in t:
        if "2015" in t:
            return "li2015"
    return text


def _references(items) -> list[str]:
    out = []
    for item in items or ():
        text = item.get("text", "") if isinstance(item, dict) else str(item)
        if text:
            out.append(reference_key(text))
    return out


def _equations(entries, status_key: str = "tag") -> list:
    blocks = []
    for e in entries or ():
        status, tag_note = status_of(e.get(status_key) or e.get("status") or e.get("mark"))
        note = " ".join(x for x in (e.get("note") or "", tag_note) if x)
        blocks.append(equation(e["latex"], e.get("name") or e.get("key") or "", e.get("citation", ""),
                               status, note))
    return blocks


# ------------------------------------------------------------------------------ sizing (issue 6)
_SIZING_RESULTS = (
    ("arm length L_x", ("arm", "length_x"), "m"), ("arm height L_y", ("arm", "length_y"), "m"),
    ("arm width L_z", ("arm", "length_z"), "m"), ("effective length L_A", ("arm", "effective_length"), "m"),
    ("arm mass", ("arm", "mass"), "kg"), ("arm inertia J_A", ("J_A",), "kg·m²"),
    ("shaft inertia J_B", ("J_B",), "kg·m²"), ("total inertia J", ("J",), "kg·m²"),
    ("arm weight torque T_A", ("T_A",), "N·m"), ("stage-III stiffness K_III", ("K_III",), "N·m/rad"),
    ("natural period τ_n", ("natural_period",), "s"), ("first flexural frequency f_1", ("flexural_frequency",), "Hz"),
    ("cylinder bore d", ("cylinder", "diameter"), "m"), ("cylinder throw l", ("cylinder", "throw"), "m"),
    ("maximum pressure p_max", ("cylinder", "p_max"), "Pa"), ("minimum pressure p_min", ("cylinder", "p_min"), "Pa"),
    ("external torque, min", ("external_torque", "min"), "N·m"), ("external torque, max", ("external_torque", "max"), "N·m"),
)


def _dig(doc: Any, path: tuple) -> Any:
    for p in path:
        if not isinstance(doc, dict) or p not in doc:
            return None
        doc = doc[p]
    return doc


def _check_limit(c: dict) -> str:
    sign = {"min": "≥", "max": "≤", "target": "≈"}.get(c.get("kind"), "")
    text = f"{sign} {friendly(c.get('limit'), c.get('unit'))}".strip()
    if c.get("kind") == "target" and c.get("tolerance") is not None:
        text += f" (± {100 * c['tolerance']:.3g} %)"
    return text


def sizing_section(data: Any, case=None) -> Section | None:
    """Section "Rig design card" from ``designcalc.sizing.report.sizing_report_data``."""
    if isinstance(data, Section) or data is None:
        return data
    blocks: list = []
    feasible = data.get("feasible")
    if feasible is not None:
        text = "The design meets every requirement." if feasible else \
            "The design does NOT meet every requirement: " + str(data.get("infeasibility") or "see the failed checks.")
        blocks.append(Paragraph(text, emphasis=not feasible))
    checks = data.get("checks") or []
    if checks:
        blocks.append(Checklist(
            checks=[Check(requirement=f"{c.get('description') or c.get('name')}"
                          + (f" ({c['source']})" if c.get("source") else ""),
                          value=friendly(c.get("value"), c.get("unit")), limit=_check_limit(c),
                          passed=bool(c.get("passed"))) for c in checks],
            caption="Rig design card: requirements (Krak 2016, Section 3) and the designed values."))
    results = data.get("results") or {}
    rows = [[label, friendly(_dig(results, path), unit)] for label, path, unit in _SIZING_RESULTS
            if _dig(results, path) is not None]
    if rows:
        blocks.append(Table(columns=[Column("Designed quantity"), Column("Value")], rows=rows,
                            caption="The sized rig (SI values converted for display)."))
    inputs = data.get("inputs") or []
    if inputs:
        blocks.append(Table(columns=[Column("Input"), Column("Description"), Column("Value"), Column("From")],
                            rows=[[i.get("name", ""), i.get("description", ""), friendly(i.get("value"), i.get("unit")),
                                   i.get("source", "")] for i in inputs],
                            caption="Sizing inputs."))
    grid = data.get("grid")
    fig = _sizing_grid_figure(grid, results)
    if fig is not None:
        blocks.append(fig)
    blocks += _equations(data.get("equations"))
    return Section(key="sizing", title=data.get("title") or "Rig sizing", blocks=blocks,
                   references=_references(data.get("references")) + ["equations"])


def _sizing_grid_figure(grid, results):
    try:
        la, d, ok = grid["L_A [m]"], grid["d [m]"], grid["feasible"]
    except (TypeError, KeyError, IndexError):
        return None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    ok = ok.astype(bool)
    ax.scatter(la[ok] * 1e3, d[ok] * 1e3, s=14, color="#1e8449", label="all requirements met")
    ax.scatter(la[~ok] * 1e3, d[~ok] * 1e3, s=14, color="#c0392b", marker="x", label="a requirement fails")
    L, dd = _dig(results, ("arm", "effective_length")), _dig(results, ("cylinder", "diameter"))
    if L is not None and dd is not None:
        ax.plot([L * 1e3], [dd * 1e3], "k*", ms=12, label="design")
    ax.set_xlabel("effective arm length L_A [mm]")
    ax.set_ylabel("cylinder bore d [mm]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    return figure_block(fig, "Sizing grid: feasibility of the rig over arm length and cylinder bore "
                             "(Krak 2016, Eqs. 1–10).")


# ------------------------------------------------------------------------------ modal (issue 7)
def modal_section(data: Any, case=None) -> Section | None:
    """Section "Modal analysis" from ``designcalc.chain.modal.modal_report_data``."""
    if isinstance(data, Section) or data is None:
        return data
    blocks: list = []
    for note in data.get("notes") or ():
        blocks.append(Paragraph(str(note)))
    table = data.get("table") or []
    if table:
        blocks.append(Table(
            columns=[Column("State"), Column("Mode"), Column("Frequency", "frequency"),
                     Column("Damping ratio ζ", "dimensionless"), Column("Dominant element"),
                     Column("Strain-energy share", "dimensionless", digits=3)],
            rows=[[r.get("state", ""), r.get("mode"), r.get("frequency_hz"), r.get("damping_ratio"),
                   r.get("dominant_element") or "—", r.get("dominant_share")] for r in table],
            caption="Natural frequencies and damping ratios of the linearized chain, per clutch-stage state."))
    if data.get("dof_names"):
        blocks.append(Paragraph("Degrees of freedom: " + ", ".join(map(str, data["dof_names"])) + "."))
    blocks += _equations(data.get("equations"), status_key="status")
    closed = data.get("closed_form")
    if closed and closed.get("latex"):
        blocks.append(equation(closed["latex"], f"closed form of the natural frequencies ({closed.get('n_dof')} DOF)",
                               closed.get("citation", "derived"), "DERIVED"))
    return Section(key="modal", title=data.get("title") or "Modal analysis", blocks=blocks,
                   references=_references(data.get("references")) + ["saleh2015", "li2015"])


# ------------------------------------------------------------------------------ run-up (issue 8)
_RUNUP_NUMBERS = (
    ("E_max (numerical)", "Emax"), ("Ω_p (numerical)", "Omega_p"), ("t at E_max", "t_p"),
    ("E_max (formula)", "Emax_formula"), ("Ω_p (formula)", "Omega_p_formula"),
    ("formula error on E_max", "formula_error"), ("formula error on Ω_p", "Omega_p_formula_error"),
    ("integration method", "method"), ("events", "n_events"), ("samples", "n_samples"),
)


def runup_section(data: Any, case=None) -> Section | None:
    """Section "Run-up transient" from ``designcalc.runup.report.runup_report_data``."""
    if isinstance(data, Section) or data is None:
        return data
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
                            rows=[[k, friendly(v, "")] for k, v in params.items()],
                            caption="Parameters of the dimensionless start-up model."))
    env = data.get("envelope_chart")
    if env:
        blocks.append(_envelope_figure(env))
    chart = data.get("design_chart")
    if chart:
        blocks.append(_design_chart_figure(chart))
    blocks += _equations(data.get("equations"))
    return Section(key="runup", title=data.get("title") or "Run-up transient", blocks=blocks,
                   references=_references(data.get("references")))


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
