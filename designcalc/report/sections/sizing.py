"""Report section "Rig sizing": the design card, the sized rig, its inputs, the feasibility map over
arm length and cylinder bore, and the equations (from
:func:`designcalc.app.report_data.sizing_report_data`)."""

from __future__ import annotations

import re
from typing import Any

from ...labels import path_label, stage_label, stage_words
from ..blocks import Check, Checklist, Column, Paragraph, Section, Table
from ..equations import equation_blocks
from ..figures import figure_block, pyplot
from ..render import friendly


def section(bundle) -> Section | None:
    """The rig-sizing section of a ``rig-sizing`` case, or of an ``sdof-step`` case with ``[rig]``."""
    if bundle.sizing is None:
        return None
    return sizing_section(bundle.sizing)


_SIZING_RESULTS = (
    ("arm length L_x", ("arm", "length_x"), "m"), ("arm height L_y", ("arm", "length_y"), "m"),
    ("arm width L_z", ("arm", "length_z"), "m"), ("effective length L_A", ("arm", "effective_length"), "m"),
    ("arm mass", ("arm", "mass"), "kg"), ("arm inertia J_A", ("J_A",), "kg·m²"),
    ("shaft inertia J_B", ("J_B",), "kg·m²"), ("total inertia J", ("J",), "kg·m²"),
    ("arm weight torque T_A", ("T_A",), "N·m"), ("operating-stage stiffness K_III", ("K_III",), "N·m/rad"),
    ("natural period τ_n", ("natural_period",), "s"), ("first flexural frequency f_1", ("flexural_frequency",), "Hz"),
    ("cylinder bore d", ("cylinder", "diameter"), "m"), ("cylinder throw l", ("cylinder", "throw"), "m"),
    ("maximum pressure p_max", ("cylinder", "p_max"), "Pa"), ("minimum pressure p_min", ("cylinder", "p_min"), "Pa"),
    ("external torque, min", ("external_torque", "min"), "N·m"), ("external torque, max", ("external_torque", "max"), "N·m"),
)


#: sizing symbol name -> as printed (Krak 2016's notation)
SYMBOL_TEXT = {"Theta_0": "Θ_0+", "Theta_II": "Θ_II+", "Theta_III": "Θ_III+", "T_KII": "T_KII+",
               "T_KIII": "T_KIII+", "K_III": "K_III+", "rho": "ρ", "tau_n": "τ_n", "J_B": "J_B"}


def _dig(doc: Any, path: tuple) -> Any:
    for p in path:
        if not isinstance(doc, dict) or p not in doc:
            return None
        doc = doc[p]
    return doc


_SOURCE = re.compile(r"\[([A-Za-z_.]+)\] ([A-Za-z_]+)\b(.*)")
_SYMBOL = re.compile(r"\b(" + "|".join(re.escape(k) for k in sorted(SYMBOL_TEXT, key=len, reverse=True)) + r")\+?(?![A-Za-z_])")


def _words(text: str) -> str:
    """Sizing text with its symbols in Krak 2016's notation (``Theta_II+`` -> ``Θ_II+``) and case-file
    keys by their labels (``[rig.requirements] max_pressure (upper limit)`` -> ``highest cylinder
    pressure (upper limit)``, ``see damper_curve`` -> ``see the damper curve of the case``)."""
    text = str(text or "")
    m = _SOURCE.fullmatch(text)
    if m and path_label(f"{m.group(1)}.{m.group(2)}") != f"{m.group(1)}.{m.group(2)}":
        text = path_label(f"{m.group(1)}.{m.group(2)}") + m.group(3)
    text = re.sub(r"^\[([a-z_.]+)\] ", lambda g: f"{path_label(g.group(1))}: ", text)
    text = re.sub(r"\b(damper_curve|parallel_dampers)\b", lambda g: path_label("rig." + g.group(1)), text)
    return stage_words(_SYMBOL.sub(lambda g: SYMBOL_TEXT[g.group(1)], text))


def _check_limit(c: dict) -> str:
    sign = {"min": "≥", "max": "≤", "target": "≈"}.get(c.get("kind"), "")
    text = f"{sign} {friendly(c.get('limit'), c.get('unit'))}".strip()
    if c.get("kind") == "target" and c.get("tolerance") is not None:
        text += f" (± {100 * c['tolerance']:.3g} %)"
    return text


def sizing_section(data: dict) -> Section:
    """Section "Rig design card" from the data of :func:`designcalc.app.report_data.sizing_report_data`."""
    blocks: list = []
    feasible = data.get("feasible")
    if feasible is not None:
        text = "The design meets every requirement." if feasible else \
            "The design does NOT meet every requirement: " + str(data.get("infeasibility") or "see the failed checks.")
        blocks.append(Paragraph(text, emphasis=not feasible))
    checks = data.get("checks") or []
    if checks:
        blocks.append(Checklist(
            checks=[Check(requirement=_words(c.get('description') or c.get('name'))
                          + (f" ({_words(c['source'])})" if c.get("source") else ""),
                          value=friendly(c.get("value"), c.get("unit")), limit=_check_limit(c),
                          passed=bool(c.get("passed"))) for c in checks],
            caption="Rig design card: requirements (Krak 2016, Section 3) and the designed values."))
    results = data.get("results") or {}
    op = results.get("operating_stage") or {}
    if op.get("name"):
        blocks.append(Paragraph(f"Operating stage (its stiffness sets τ_n; it holds the operating point): "
                                f"{stage_label(op['name'])}, {_words(op.get('chosen_by', ''))}."))
    rows = [[label, friendly(_dig(results, path), unit)] for label, path, unit in _SIZING_RESULTS
            if _dig(results, path) is not None]
    if rows:
        blocks.append(Table(columns=[Column("Designed quantity"), Column("Value")], rows=rows,
                            caption="The sized rig (SI values converted for display)."))
    inputs = data.get("inputs") or []
    if inputs:
        blocks.append(Table(columns=[Column("Input"), Column("Description"), Column("Value"), Column("From")],
                            rows=[[SYMBOL_TEXT.get(i.get("name", ""), i.get("name", "")), _words(i.get("description", "")),
                                   friendly(i.get("value"), i.get("unit")),
                                   _words(i.get("source", ""))] for i in inputs],
                            caption="Sizing inputs."))
    grid = data.get("grid")
    fig = _sizing_grid_figure(grid, results)
    if fig is not None:
        blocks.append(fig)
    blocks += equation_blocks(data.get("equations"))
    return Section(key="sizing", title=data.get("title") or "Rig sizing", blocks=blocks,
                   references=list(data.get("references") or []), summary=_summary(data, results, checks))


#: (label, path in the results, unit) of the page-1 summary of a rig design
_SUMMARY = (("natural period τ_n", ("natural_period",), "s"),
            ("first flexural frequency f_1", ("flexural_frequency",), "Hz"),
            ("effective arm length L_A", ("arm", "effective_length"), "m"),
            ("total inertia J = J_A + J_B", ("J",), "kg·m²"),
            ("arm weight torque T_A = T_f", ("T_A",), "N·m"),
            ("cylinder bore d", ("cylinder", "diameter"), "m"),
            ("maximum pressure p_max", ("cylinder", "p_max"), "Pa"))


def _summary(data: dict, results: dict, checks: list) -> list:
    """Page-1 summary of a rig design: the key dimensions and the pass/fail count of its checks."""
    rows = [[label, friendly(_dig(results, path), unit)] for label, path, unit in _SUMMARY
            if _dig(results, path) is not None]
    if checks:
        failed = [c.get("description") or c.get("name") for c in checks if not c.get("passed")]
        rows.append(["requirements met", f"{len(checks) - len(failed)} of {len(checks)}"
                     + (f" (failed: {'; '.join(failed)})" if failed else "")])
    if data.get("feasible") is False:
        rows.append(["feasible", "NO: " + str(data.get("infeasibility") or "see the failed checks")])
    return [Table(columns=[Column("Result"), Column("Value")], rows=rows)] if rows else []


#: the feasibility map's axes extend this fraction of the data span beyond the outermost points,
#: so that markers on the extreme arm lengths or bores (the design often uses the smallest or the
#: largest listed bore) are drawn inside the axes, not on their border
AXIS_PAD = 0.08


def _padded(values) -> tuple[float, float]:
    lo, hi = float(min(values)), float(max(values))
    span = hi - lo if hi > lo else max(abs(hi), 1.0) * 0.1
    return lo - AXIS_PAD * span, hi + AXIS_PAD * span


def sizing_grid_plot(grid, results):
    """The feasibility map (matplotlib figure) of the sizing grid over L_A [mm] and d [mm], with the
    design point; None when the grid lacks the columns. Axis limits are padded by
    :data:`AXIS_PAD` of the span so that every point, the design included, lies inside the axes."""
    try:
        la, d, ok = grid["L_A [m]"], grid["d [m]"], grid["feasible"]
    except (TypeError, KeyError, IndexError):
        return None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    ok = ok.astype(bool)
    ax.scatter(la[ok] * 1e3, d[ok] * 1e3, s=14, color="#1e8449", label="all requirements met")
    ax.scatter(la[~ok] * 1e3, d[~ok] * 1e3, s=14, color="#c0392b", marker="x", label="a requirement fails")
    xs, ys = list(la * 1e3), list(d * 1e3)
    L, dd = _dig(results, ("arm", "effective_length")), _dig(results, ("cylinder", "diameter"))
    if L is not None and dd is not None:
        ax.plot([L * 1e3], [dd * 1e3], "k*", ms=12, label="design")
        xs.append(L * 1e3)
        ys.append(dd * 1e3)
    ax.set_xlim(*_padded(xs))
    ax.set_ylim(*_padded(ys))
    ax.set_xlabel("effective arm length L_A [mm]")
    ax.set_ylabel("cylinder bore d [mm]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    return fig


def _sizing_grid_figure(grid, results):
    fig = sizing_grid_plot(grid, results)
    if fig is None:
        return None
    return figure_block(fig, "Sizing grid: feasibility of the rig over arm length and cylinder bore "
                             "(Krak 2016, Eqs. 1–10).")
