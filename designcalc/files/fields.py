"""What a case-file field means: its quantity kind and SI unit, read from the model's schema.

Reports and sweeps describe the inputs of a case of *any* model kind, so they cannot hard-code the
fields of one schema. A quantity field of a case schema is declared with
:func:`designcalc.files.cases.common.Quantity` (``Annotated[float, BeforeValidator(parser(kind))]``);
this module recovers ``kind`` from that declaration, walking ``Optional``, ``list`` and ``tuple``
wrappers, so that every value can be printed with its unit.

Only reading: nothing here changes a schema or a document.
"""

from __future__ import annotations

import types
import typing
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel

from .cases import common
from .units import KINDS

#: pretty spelling of the SI units of :data:`designcalc.files.units.KINDS`
PRETTY_UNITS = {
    "rad": "rad", "N*m": "N·m", "kg*m^2": "kg·m²", "N*m/rad": "N·m/rad", "N*m*s/rad": "N·m·s/rad",
    "s": "s", "rad/s": "rad/s", "rad/s^2": "rad/s²", "Hz": "Hz", "m": "m", "kg": "kg",
    "kg/m^3": "kg/m³", "Pa": "Pa", "N": "N", "N/m": "N/m", "N*s/m": "N·s/m", "m/s^2": "m/s²",
    "m/s": "m/s", "": "-",
}

_PARSER_CODE = common._parser("angle").__code__


def si_unit(kind: str | None) -> str:
    """Pretty SI unit of a quantity kind (``"torque"`` -> ``"N·m"``; ``None`` -> ``""``)."""
    if kind is None:
        return ""
    unit = KINDS[kind][0]
    return PRETTY_UNITS.get(unit, unit)


def _kind_of_validator(obj: Any) -> str | None:
    func = getattr(obj, "func", None)
    code = getattr(func, "__code__", None)
    if code is _PARSER_CODE and func.__closure__:
        for cell in func.__closure__:
            value = cell.cell_contents
            if isinstance(value, str) and value in KINDS:
                return value
    return None


def annotation_kind(annotation: Any, metadata: tuple = ()) -> str | None:
    """Quantity kind of a (possibly wrapped) annotation, or None when it is not a quantity.

    ``Optional[Torque]`` -> ``"torque"``; ``list[tuple[Angle, Torque]]`` -> ``None`` (use
    :func:`element_kinds` for sequences).
    """
    for m in metadata:
        kind = _kind_of_validator(m)
        if kind:
            return kind
    if typing.get_origin(annotation) is typing.Annotated:
        for m in annotation.__metadata__:
            kind = _kind_of_validator(m)
            if kind:
                return kind
        return None
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        kinds = {annotation_kind(a) for a in typing.get_args(annotation) if a is not type(None)}
        kinds.discard(None)
        return kinds.pop() if len(kinds) == 1 else None
    return None


def element_kinds(annotation: Any) -> list[str | None] | None:
    """For ``list[tuple[Angle, Torque]]`` the kinds of one element's items (``["angle", "torque"]``);
    for ``list[Torque]`` ``["torque"]``; None when the annotation is not a list of quantities."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        for arg in typing.get_args(annotation):
            if arg is not type(None):
                found = element_kinds(arg)
                if found is not None:
                    return found
        return None
    if origin not in (list, tuple):
        return None
    args = typing.get_args(annotation)
    if not args:
        return None
    item = args[0]
    if typing.get_origin(item) is tuple:
        return [annotation_kind(a) for a in typing.get_args(item) if a is not Ellipsis]
    kind = annotation_kind(item)
    return [kind] if kind else None


@dataclass(frozen=True)
class FieldInfo:
    """One leaf of a validated case document.

    Attributes
    ----------
    path : str
        Dotted path (``"damper.elastic"``).
    value : object
        The validated value (SI floats, lists of tuples, strings).
    given : object
        The raw value of the TOML document, or None when the field took its default.
    kind : str or None
        Quantity kind of a scalar quantity field.
    element_kinds : list or None
        Kinds of the items of a list-of-tuples quantity field.
    """

    path: str
    value: Any
    given: Any
    kind: str | None
    element_kinds: list | None

    @property
    def is_default(self) -> bool:
        return self.given is None

    @property
    def unit(self) -> str:
        return si_unit(self.kind)


def walk_fields(validated: BaseModel, document: dict, skip: tuple[str, ...] = ("case",)) -> list[FieldInfo]:
    """All leaves of a validated case document, in schema order, with their kinds."""
    out: list[FieldInfo] = []
    _walk(validated, document, "", skip, out)
    return out


def _walk(model: BaseModel, raw: Any, prefix: str, skip, out: list[FieldInfo]) -> None:
    for name, info in type(model).model_fields.items():
        path = f"{prefix}{name}"
        if not prefix and name in skip:
            continue
        value = getattr(model, name)
        given = raw.get(name) if isinstance(raw, dict) else None
        if isinstance(value, BaseModel):
            _walk(value, given if isinstance(given, dict) else {}, path + ".", skip, out)
            continue
        if isinstance(value, (list, tuple)) and value and all(isinstance(v, BaseModel) for v in value):
            # an array of tables ([[elements]]): one set of rows per table, path "elements[2].kind"
            raw_items = given if isinstance(given, list) else []
            for i, item in enumerate(value):
                raw_item = raw_items[i] if i < len(raw_items) and isinstance(raw_items[i], dict) else {}
                _walk(item, raw_item, f"{path}[{i}].", skip, out)
            continue
        out.append(FieldInfo(path=path, value=value, given=given,
                             kind=annotation_kind(info.annotation, tuple(info.metadata)),
                             element_kinds=element_kinds(info.annotation)))


def field_at(validated: BaseModel, path: str) -> FieldInfo | None:
    """The :class:`FieldInfo` of a dotted path in a validated document, or None."""
    model: Any = validated
    parts = path.split(".")
    for part in parts[:-1]:
        model = getattr(model, part, None)
        if not isinstance(model, BaseModel):
            return None
    name = parts[-1]
    fields = type(model).model_fields
    if name not in fields:
        return None
    info = fields[name]
    return FieldInfo(path=path, value=getattr(model, name), given=None,
                     kind=annotation_kind(info.annotation, tuple(info.metadata)),
                     element_kinds=element_kinds(info.annotation))
