"""Metric targets of a case: the numbers a target file may name, and reading a target file against
a case (``designcalc fit --targets``, ``designcalc diagnose --measured-metrics``; the format is
:mod:`designcalc.files.targets`)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..files.targets import TargetFile, check_metrics, parse_targets, read_document
from .analyses import ANALYSES, DEFAULT_ANALYSIS, analyses_for, run


def _named_entries(value) -> dict | None:
    """A list of tables that carry a ``label`` or ``name`` (the modal states) as ``{key: table}``,
    the key with blanks as underscores (``stage_I_drive``); None for anything else."""
    if not (isinstance(value, list) and value and all(isinstance(v, dict) for v in value)):
        return None
    out = {}
    for v in value:
        name = v.get("label", v.get("name"))
        if not isinstance(name, str):
            return None
        out["_".join(name.split())] = v
    return out if len(out) == len(value) else None


def metric_value(document: dict, metric: str, index: int | None) -> float | None:
    """The number at ``metric`` (dotted keys; an entry of a list of labelled tables by its label,
    ``states.stage_I_drive.frequencies_hz``) and ``index`` (1-based) of a metrics document, or
    None when it is absent, not a number or not finite."""
    value = document
    for part in metric.split("."):
        named = _named_entries(value)
        if named is not None:
            value = named
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    if index is not None:
        if not isinstance(value, (list, tuple)) or not 1 <= index <= len(value):
            return None
        value = value[index - 1]
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def available_metrics(result) -> dict:
    """``{key: (length or None, SI unit)}``: the numeric scalars and numeric lists of a
    :class:`~designcalc.app.results.Result`'s metrics document (dotted keys for nested ones)."""
    from ..files.output_units import column_unit

    units = result.sweep_units
    out: dict = {}

    def unit_of(key: str) -> str:
        unit = column_unit(result.OUTPUT, key) if result.OUTPUT else None  # the output's unit table
        if unit is None:
            unit = units.get(key, units.get(key.split(".")[0], ""))
        last = key.rsplit(".", 1)[-1]
        if not unit and last.endswith("_hz"):  # the modal document's frequencies_hz
            return "Hz"
        if not unit and last in ("damping_ratios", "strain_energy_shares"):
            return "-"
        return unit

    def walk(doc: dict, prefix: str):
        for key, value in doc.items():
            name = f"{prefix}{key}"
            named = _named_entries(value)
            if named is not None:
                value = named
            if isinstance(value, dict):
                walk(value, name + ".")
            elif isinstance(value, bool) or value is None or isinstance(value, str):
                continue
            elif isinstance(value, (int, float, np.floating, np.integer)):
                out[name] = (None, unit_of(name))
            elif isinstance(value, (list, tuple)) and value and all(
                    isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) for v in value):
                out[name] = (len(value), unit_of(name))

    walk({k: v for k, v in result.metrics.items() if k not in ("case_sha256", "designcalc_version")}, "")
    return out


def base_metrics(case, analyses: set[str]) -> dict:
    """``{analysis: available_metrics}`` of the base case for the analyses the targets name
    (an analysis that does not apply to the case is left out, so the target is refused)."""
    allowed = analyses_for(case.info.model)
    out = {}
    for name in sorted(analyses):
        if name in allowed and name in ANALYSES:
            out[name] = available_metrics(run(case, name))
    return out


def load_targets(case, path: str | Path, need_free: bool = True) -> TargetFile:
    """Read and check a target file against ``case``: parameter paths, then the metrics of the
    base case (run once per analysis the targets name). ``need_free=False``: a measured-metrics
    file (no ``[[free]]``)."""
    doc, source = read_document(path, "--targets" if need_free else "--measured-metrics")
    spec = parse_targets(doc, case, source, need_free=need_free)
    analysis = DEFAULT_ANALYSIS[case.info.model]
    allowed = [name for name in analyses_for(case.info.model) if name in ANALYSES]
    for i, t in enumerate(spec.targets):  # before the base case runs: list what the case offers
        if t.analysis is not None and t.analysis not in allowed:
            raise InputError(f"target[{i}].analysis", t.analysis, f"must be one of {', '.join(allowed)} for a "
                             f"'{case.info.model}' case", source)
    available = base_metrics(case, {t.analysis or analysis for t in spec.targets})
    return replace(spec, targets=check_metrics(spec.targets, available, source, analysis))
