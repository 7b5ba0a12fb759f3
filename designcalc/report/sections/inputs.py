"""Parts of every report, for a case of any model kind: title block, inputs, references."""

from __future__ import annotations

import datetime as _dt
import os

from ..._version import __version__
from ...files.fields import FieldInfo, walk_fields
from ..blocks import Column, Section, Table, Value


def report_date() -> str:
    """UTC date and time of the report; ``SOURCE_DATE_EPOCH`` (seconds) fixes it for
    reproducible builds."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    now = (_dt.datetime.fromtimestamp(int(epoch), _dt.timezone.utc) if epoch
           else _dt.datetime.now(_dt.timezone.utc))
    return now.strftime("%Y-%m-%d %H:%M UTC")


def title_block(case) -> dict:
    """Case id, title, source, notes, model kind, designcalc version, date, case-file SHA-256."""
    return {
        "case_id": case.id,
        "title": case.info.title,
        "source": case.info.source,
        "notes": case.info.notes,
        "model": case.info.model,
        "case_file": case.path.name if case.path is not None else "(not read from a file)",
        "version": __version__,
        "date": report_date(),
        "sha256": case.sha256,
    }


def _given_text(value) -> str:
    if value is None:
        return "(default)"
    if isinstance(value, str):
        return value
    return repr(value)


def _is_curve(f: FieldInfo) -> bool:
    return f.element_kinds is not None and isinstance(f.value, (list, tuple))


def inputs_section(case) -> Section:
    """All inputs of the validated document with units: the value as written in the case file and
    the value used (in the display unit). Lists of points (curves) get their own tables."""
    scalars, curves = [], []
    for f in walk_fields(case.validated, case.document):
        if _is_curve(f):
            curves.append(f)
            continue
        if f.kind is not None and isinstance(f.value, (int, float)) and not isinstance(f.value, bool):
            used = Value(float(f.value), f.kind, 5)
        else:
            used = "—" if f.value is None else str(f.value)
        scalars.append([f.path, _given_text(f.given), used])
    blocks = [Table(columns=[Column("Input"), Column("As given"), Column("Value used")], rows=scalars,
                    caption="Inputs of the case file. Values without a unit in the file are SI; "
                            "'(default)' marks a value the file does not set.")]
    for f in curves:
        kinds = f.element_kinds
        columns = [Column("#")] + [Column(_element_name(i, k), k, digits=5) for i, k in enumerate(kinds)]
        rows = []
        for n, item in enumerate(f.value):
            items = item if isinstance(item, (list, tuple)) else [item]
            rows.append([n] + [float(v) for v in items])
        blocks.append(Table(columns=columns, rows=rows,
                            caption=f"{f.path}: breakpoints, values used ({'default' if f.is_default else 'set in the case file'}; scale factors are applied in the damper section)."))
    return Section(key="inputs", title="Inputs", blocks=blocks)


def _element_name(index: int, kind: str | None) -> str:
    names = {"angle": "angle", "torque": "torque", "time": "time"}
    return names.get(kind or "", f"item {index}")
