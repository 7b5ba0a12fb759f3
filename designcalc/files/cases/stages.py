"""The datasheet stage form of a ``[damper]`` table (``clearance``, ``[[damper.drive]]``, ...).

A ``[damper]`` table gives the damper either as breakpoints (``elastic``, ``hysteresis``) or as the
stages a datasheet lists (see ``docs/case-format.md``); this module holds the stage form's schema,
the rules that choose between the two forms and the conversion to breakpoints
(:mod:`designcalc.elements.damper_stages`). Errors name the stage form's own fields
(``damper.drive[1].to``), also for a rule checked later on the converted curve.
"""

from __future__ import annotations

import re
from typing import Optional

from ...elements.damper_stages import DamperStage, StageCurves, stage_curves
from ...errors import InputError
from .common import Angle, Dimensionless, Stiffness, Table, Time, Torque

#: the keys of each form of a ``[damper]`` table
BREAKPOINT_KEYS = ("elastic", "hysteresis")
STAGE_KEYS = ("clearance", "clearance_hysteresis", "hysteresis_convention", "drive", "coast")

#: hysteresis_convention -> factor from the given value to the amplitude H of T = T_K ± H [-]
CONVENTIONS = {"amplitude": 1.0, "loop-width": 0.5}

CONVENTION_HELP = ("'amplitude' if the hysteresis values are the amplitude H of T = T_K ± H (the "
                   "breakpoint form's meaning: loading and unloading curves lie H above and below T_K), "
                   "'loop-width' if they are the width 2H of the hysteresis loop between loading and "
                   "unloading, as datasheets usually quote a 'hysteresis torque'")


class DamperStageTable(Table):
    """One ``[[damper.drive]]`` or ``[[damper.coast]]`` table: a stage, outward from the clearance."""

    stiffness: Stiffness
    to: Angle
    hysteresis: Torque = 0.0
    preload: Torque = 0.0


class StageDamperTable(Table):
    """A ``[damper]`` table in the stage form, as validated (angles [rad], torques [N·m], stiffness
    [N·m/rad]; the hysteresis values as given, in the case's ``hysteresis_convention``)."""

    clearance: tuple[Angle, Angle]
    clearance_hysteresis: Torque = 0.0
    hysteresis_convention: str
    drive: list[DamperStageTable]
    coast: list[DamperStageTable]
    # the keys of both forms (as in designcalc.files.cases.sdof.DamperTable)
    stage_damping: Time = 0.0
    elastic_scale: Dimensionless = 1.0
    hysteresis_scale: Dimensionless = 1.0
    stage_stiffness_scale: list[tuple[str, Dimensionless]] = []


def check_convention(value: Optional[str]) -> Optional[str]:
    """Validator of ``hysteresis_convention``: None (not given) or one of :data:`CONVENTIONS`."""
    if value is not None and value not in CONVENTIONS:
        raise ValueError(f"must be 'amplitude' or 'loop-width': {CONVENTION_HELP}")
    return value


def given_keys(table, keys: tuple[str, ...]) -> list[str]:
    """The keys of ``keys`` that a ``[damper]`` table (as read) sets."""
    return [k for k in keys if k in table.model_fields_set]


def is_stage_form(table) -> bool:
    """True when a validated ``[damper]`` table uses the stage form."""
    return isinstance(table, StageDamperTable)


def stage_table(table) -> Optional[StageDamperTable]:
    """The :class:`StageDamperTable` of a ``[damper]`` table as read when it gives the stage form
    completely and nothing of the breakpoint form, else None."""
    keys = set(table.model_fields_set)
    if keys & set(BREAKPOINT_KEYS) or not {"clearance", "drive", "coast", "hysteresis_convention"} <= keys:
        return None
    fields = StageDamperTable.model_fields
    return StageDamperTable.model_construct(_fields_set=keys & set(fields),
                                            **{k: getattr(table, k) for k in fields if k in keys})


def check_form(table, prefix: str = "damper") -> None:
    """Refuse a ``[damper]`` table (as read) that gives both forms, neither, or an incomplete
    stage form, naming the fields."""
    points, stages = given_keys(table, BREAKPOINT_KEYS), given_keys(table, STAGE_KEYS)
    if points and stages:
        raise InputError(f"{prefix}.{stages[0]}", points + stages,
                         f"the breakpoint form ({', '.join(points)}) and the stage form ({', '.join(stages)}) "
                         "of the damper exclude each other: give one of them")
    if not stages:
        raise InputError(f"{prefix}.elastic", None, "is required: give the damper as breakpoints (elastic, "
                         "optional hysteresis) or as datasheet stages (clearance, [[drive]], [[coast]], "
                         "hysteresis_convention)")
    for key in ("clearance", "drive", "coast"):
        if key not in stages:
            raise InputError(f"{prefix}.{key}", None, "is required in the stage form of the damper")
    if "hysteresis_convention" not in stages:
        raise InputError(f"{prefix}.hysteresis_convention", None,
                         f"is required in the stage form (no default): {CONVENTION_HELP}")


def _stages(rows, factor: float) -> list[DamperStage]:
    return [DamperStage(r.stiffness, r.to, r.hysteresis * factor, r.preload) for r in rows]


def curves_of(table: StageDamperTable, prefix: str = "damper") -> StageCurves:
    """The breakpoint curves of a stage-form ``[damper]`` table: T_K and H (Krak 2016, Eqs. 17-18),
    the hysteresis converted to amplitudes H [N·m] by its convention (loop width 2H: halved)."""
    factor = CONVENTIONS[table.hysteresis_convention]
    return stage_curves(table.clearance, _stages(table.drive, factor), _stages(table.coast, factor),
                        table.clearance_hysteresis * factor, prefix)


_POINT = re.compile(r"^\.elastic\[(\d+)\](?:\[([01])\])?$")


def stage_field(exc: InputError, table, prefix: str = "damper") -> InputError:
    """An error that names a breakpoint of the converted curve (``damper.elastic[4][1]``, from a
    check on the damper's time scales) renamed to the stage-form field that sets it."""
    if not exc.field.startswith(prefix + ".") or not is_stage_form(table):
        return exc
    rest = exc.field[len(prefix):]
    if not (rest.startswith(".elastic") or rest.startswith(".hysteresis")):
        return exc
    curves = curves_of(table, prefix)
    m = _POINT.match(rest)
    if m and int(m.group(1)) < len(curves.elastic_fields):
        angle_field, torque_field = curves.elastic_fields[int(m.group(1))]
        return InputError(angle_field if m.group(2) == "0" else torque_field, exc.value, exc.allowed, exc.source)
    if rest == ".elastic" and isinstance(exc.value, float):  # a stage's stiffness [N·m/rad]
        x = [p[0] for p in curves.elastic]
        y = [p[1] for p in curves.elastic]
        slopes = [(y[i + 1] - y[i]) / (x[i + 1] - x[i]) for i in range(len(x) - 1) if x[i + 1] > x[i]]
        for slope, name in zip(slopes, curves.segment_fields):
            if slope == exc.value:
                return InputError(name, exc.value, exc.allowed, exc.source)
    return InputError(prefix, None, exc.allowed, exc.source)
