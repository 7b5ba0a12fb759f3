"""Parts of every report, for a case of any model kind: title block, inputs, references."""

from __future__ import annotations

import datetime as _dt
import os

from ..._version import __version__
from ...files.fields import FieldInfo, walk_fields
from ..blocks import Column, Section, Table, Value
from ...labels import path_label
from ..render import fmt_quantity, format_value, pretty_unit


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
    """A value as the case file gives it, its unit in print notation (``"3 kg*m^2"`` ->
    ``"3 kg·m²"``); ``"(default)"`` when the file does not set it."""
    if value is None:
        return "(default)"
    if isinstance(value, str):
        return pretty_unit(value)
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, dict):  # a table given inline: its keys
        return ", ".join(f"{k} = {_given_text(v)}" for k, v in value.items())
    return repr(value)


def _used_text(value) -> str:
    """A value used that has no quantity kind: a number by the report's number format, an empty
    list or None as "none", text as it is."""
    if value is None or (isinstance(value, (list, tuple)) and not value):
        return "none"
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return format_value(value, None, 5)
    return _given_text(value)


def _is_curve(f: FieldInfo) -> bool:
    """A list of points (breakpoints: items of two or more quantities) gets a table of its own."""
    return (f.element_kinds is not None and len(f.element_kinds) > 1 and isinstance(f.value, (list, tuple))
            and len(f.value) > 0)


def _is_list(f: FieldInfo) -> bool:
    """A list of single quantities (cylinder bores, the two ends of a clearance): one row."""
    return f.element_kinds is not None and len(f.element_kinds) == 1 and isinstance(f.value, (list, tuple))


def _convention_factor(case, path: str) -> float:
    """Factor from a stage-form hysteresis value as given to the amplitude H used (1 or ½)."""
    from ...files.cases.stages import CONVENTIONS

    parts = path.split(".")
    if parts[-1] not in ("hysteresis", "clearance_hysteresis"):
        return 1.0
    owner = parts[:-1]
    if parts[-1] == "hysteresis":  # damper.drive[0].hysteresis: the stage's [damper] table
        if not owner or not owner[-1].split("[")[0] in ("drive", "coast"):
            return 1.0
        owner = owner[:-1]
    raw = case.document
    for part in owner:
        name, _, index = part.partition("[")
        raw = raw.get(name) if isinstance(raw, dict) else None
        if index and isinstance(raw, list):
            i = int(index.rstrip("]"))
            raw = raw[i] if i < len(raw) else None
    if not isinstance(raw, dict):
        return 1.0
    return CONVENTIONS.get(raw.get("hysteresis_convention"), 1.0)


def _unused_inputs(case) -> set[str]:
    """Paths the model kind says its analysis does not use (e.g. the regularization factors of
    Krak 2016, Eq. 19 when the solver is exact): the document's ``unused_inputs()``, if any."""
    hook = getattr(case.validated, "unused_inputs", None)
    return set(hook()) if callable(hook) else set()


def inputs_section(case) -> Section:
    """All inputs of the validated document with units: the value as written in the case file and
    the value used (in the display unit). Lists of points (curves) get their own tables; an input
    the analysis does not use is left out when it has its default and marked "not used" when the
    file sets it; a hysteresis given as the loop width 2H shows the amplitude H used."""
    scalars, curves = [], []
    unused = _unused_inputs(case)
    doc = case.document
    for f in walk_fields(case.validated, case.document):
        name = path_label(f.path, doc)
        if f.path in unused and f.is_default:
            continue
        if _is_curve(f):
            curves.append(f)
            continue
        if f.element_kinds is not None and len(f.element_kinds) > 1:  # an empty list of points
            if not f.is_default:
                scalars.append([name, _given_text(f.given), "(none)"])
            continue
        given = _given_text(f.given)
        if _is_list(f):
            kind = f.element_kinds[0]
            items = [v[0] if isinstance(v, (list, tuple)) else v for v in f.value]
            used = ", ".join(fmt_quantity(float(v), kind, 5) for v in items) if kind else \
                ", ".join(str(v) for v in items)
            if isinstance(f.given, (list, tuple)):
                given = ", ".join(_given_text(v) for v in f.given)
            scalars.append([name, given, used or "(none)"])
            continue
        if f.kind is not None and isinstance(f.value, (int, float)) and not isinstance(f.value, bool):
            factor = _convention_factor(case, f.path)
            used = Value(factor * float(f.value), f.kind, 5)
            if factor != 1.0:
                given += " (loop width 2H)"
                used = "H = " + fmt_quantity(factor * float(f.value), f.kind, 5)
        else:
            used = _used_text(f.value)
        if f.path in unused:
            used = f"{used if isinstance(used, str) else fmt_quantity(used.si, used.kind, 5)} (not used by this analysis)"
        scalars.append([name, given, used])
    blocks = [Table(columns=[Column("Input"), Column("As given"), Column("Value used")], rows=scalars,
                    caption="Inputs of the case file. Values without a unit in the file are SI; "
                            "'(default)' marks a value the file does not set.")]
    for f in curves:
        kinds = f.element_kinds
        columns = [Column("#")] + [Column(_element_name(i, k), k, digits=5) for i, k in enumerate(kinds)]
        rows = []
        for n, item in enumerate(f.value):
            items = item if isinstance(item, (list, tuple)) else [item]
            rows.append([n] + [v if isinstance(v, str) else float(v) for v in items])
        scaled = f.path.split(".")[-1] in ("elastic", "hysteresis")
        blocks.append(Table(columns=columns, rows=rows,
                            caption=f"{path_label(f.path, doc)}: breakpoints, values used "
                                    f"({'default' if f.is_default else 'set in the case file'}"
                                    f"{'; scale factors are applied in the damper section' if scaled else ''})."))
    return Section(key="inputs", title="Inputs", blocks=blocks)


def _element_name(index: int, kind: str | None) -> str:
    names = {"angle": "angle", "torque": "torque", "time": "time", "dimensionless": "factor",
             "speed": "speed", "angular_velocity": "speed"}
    return names.get(kind or "", "name" if index == 0 and kind is None else f"item {index + 1}")
