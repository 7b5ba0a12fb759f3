"""Report section "Modal analysis": natural frequencies, damping ratios and dominant elements per
clutch-damper stage, the equations and the closed forms (from
:func:`designcalc.app.report_data.modal_report_data`)."""

from __future__ import annotations

from ..blocks import Column, Paragraph, Section, Table
from ..equations import equation, equation_blocks


def section(bundle) -> Section | None:
    """The modal section of a ``chain`` case (``bundle.modal``)."""
    if bundle.modal is None:
        return None
    return modal_section(bundle.modal)


def modal_section(data: dict) -> Section:
    """Section "Modal analysis" from the data of :func:`designcalc.app.report_data.modal_report_data`."""
    blocks: list = []
    for note in data.get("notes") or ():
        blocks.append(Paragraph(str(note)))
    table = data.get("table") or []
    if table:
        blocks.append(Table(
            columns=[Column("State"), Column("Mode"), Column("Frequency", "frequency"),
                     Column("Damping ratio ζ", "dimensionless"), Column("Dominant element"),
                     Column("Strain-energy share", "dimensionless", digits=3)],
            rows=[[(f"{r['state_datasheet']} (Krak {r.get('state', '')})" if r.get("state_datasheet")
                    else r.get("state", "")), r.get("mode"), r.get("frequency_hz"), r.get("damping_ratio"),
                   r.get("dominant_element") or "—", r.get("dominant_share")] for r in table],
            caption="Natural frequencies and damping ratios of the linearized chain, per clutch-stage state."))
    if data.get("dof_names"):
        blocks.append(Paragraph("Degrees of freedom: " + ", ".join(map(str, data["dof_names"])) + "."))
    blocks += equation_blocks(data.get("equations"), status_key="status")
    closed = data.get("closed_form")
    if closed and closed.get("latex"):
        blocks.append(equation(closed["latex"], f"closed form of the natural frequencies ({closed.get('n_dof')} DOF)",
                               closed.get("citation", "derived"), "DERIVED"))
    first = [r for r in table if r.get("state", "") == table[0].get("state", "")][:4] if table else []
    summary = [Table(columns=[Column("State"), Column("Mode"), Column("Frequency", "frequency"),
                              Column("Damping ratio ζ", "dimensionless")],
                     rows=[[r.get("state", ""), r.get("mode"), r.get("frequency_hz"), r.get("damping_ratio")]
                           for r in first])] if first else []
    return Section(key="modal", title=data.get("title") or "Modal analysis", blocks=blocks,
                   references=["saleh2015", "li2015"], summary=summary)
