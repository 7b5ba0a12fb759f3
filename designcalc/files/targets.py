"""Target files: the free parameters and the metric targets of ``designcalc fit`` and of the
diagnosis from published metrics (``designcalc diagnose --measured-metrics``).

A target file is TOML with two kinds of tables (``docs/fit.md``)::

    [[free]]                       # a parameter the fit may change (fit only)
    path = "damper.hysteresis_scale"   # any numeric parameter path (designcalc.files.paths)
    lower = 0.3                    # bounds: bare SI numbers or strings with a unit ("2 deg")
    upper = 3.0
    scale = "linear"               # or "log" (then 0 < lower)
    also = ["damper.hysteresis[3].torque"]   # optional: paths moved by the same change (ties)

    [[target]]
    metric = "p2p_alpha_norm"      # a key of the analysis' metrics document; dotted for nested keys
    index = 1                      # 1-based element of a list metric (period 1)
    value = 880                    # a value to reproduce ...
    sigma = 35                     # ... with its standard deviation (default 1 % of |value|)
    # min = 0.0 / max = 10.0       # or a design limit (either or both) instead of a value
    # tolerance = 70               # a value target is met within this distance (default 2 sigma)
    # held_out = true              # predicted, not fitted: fit checks it after the fit
    #                              # (fit.json), the diagnosis from metrics scores candidates on it
    # analysis = "modal"           # the analysis the metric comes from (default: the case's own)
    # name = "P-P 1"               # label in outputs (default: metric[index])

A measured-metrics file (``diagnose --measured-metrics``) has ``[[target]]`` tables with ``value``
and ``sigma`` only (no ``[[free]]``), marks the predicted ones ``held_out = true`` and may say how
the measurement computed its angular acceleration, ``[measurement] acceleration = "exact" |
"forward-difference" | "central-difference"`` (Krak 2016 differences the vibrometer's θ forward).

An optional ``[fit]`` table sets the search budget: ``population`` (members per free parameter,
5–50, default 10), ``generations`` (1–1000, default 60). Values are SI unless given as strings with
a unit; a target's unit is its metric's SI unit. Every error names the field
(``target[2].sigma``; tables are counted from 0 as in case files) and exits with code 2.

This module reads and checks the file against the case's parameter paths; which metrics exist is
known only after running the case, so :func:`check_metrics` takes the available metrics from the
caller.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..diagnosis.published import ACCELERATIONS
from ..errors import InputError
from ..optimize import Parameter
from .paths import resolve
from .units import MAX_MAGNITUDE, parse_quantity

FREE_KEYS = ("path", "lower", "upper", "scale", "also")
TARGET_KEYS = ("metric", "index", "value", "sigma", "min", "max", "tolerance", "held_out", "analysis", "name")
FIT_KEYS = ("population", "generations")
MEASUREMENT_KEYS = ("acceleration",)
#: default relative standard deviation of a value target without ``sigma``
DEFAULT_RELATIVE_SIGMA = 0.01
#: a value target is met within this many standard deviations unless it gives ``tolerance``
DEFAULT_TOLERANCE_SIGMAS = 2.0
MAX_FREE = 30
MAX_TARGETS = 200


#: a free parameter of the fit: the parameter type shared with the diagnosis
#: (:class:`designcalc.optimize.Parameter`, built by :meth:`~designcalc.optimize.Parameter.of_path`:
#: ``path`` where the value lives in the case, bounds [SI], ``log``, ``ties`` = the ``also`` paths
#: moved by the same change, of the kind of ``path``)
Free = Parameter


@dataclass(frozen=True)
class Target:
    """A metric target: a value with σ, or a limit (``minimum`` and/or ``maximum``).

    Attributes
    ----------
    metric : str
        Key of the analysis' metrics document (dotted for nested keys).
    index : int or None
        1-based element of a list metric.
    analysis : str or None
        The analysis the metric comes from (None: the case's own).
    value, sigma : float or None
        The value to reproduce and its standard deviation (SI, σ > 0).
    minimum, maximum : float or None
        Design limits (SI).
    tolerance : float or None
        A value target is met when |achieved − value| ≤ tolerance (default 2σ).
    held_out : bool
        Predicted rather than fitted (diagnosis from metrics).
    name : str
        Label in outputs.
    unit : str
        The metric's SI unit (filled by :func:`check_metrics`).
    """

    metric: str
    index: int | None
    analysis: str | None
    value: float | None
    sigma: float | None
    minimum: float | None
    maximum: float | None
    tolerance: float | None
    held_out: bool
    name: str
    unit: str = ""
    position: int = 0
    raw: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def is_limit(self) -> bool:
        return self.value is None

    @property
    def met_within(self) -> float:
        """Distance from ``value`` within which a value target is met."""
        return self.tolerance if self.tolerance is not None else DEFAULT_TOLERANCE_SIGMAS * self.sigma

    def residual(self, achieved: float | None) -> float | None:
        """Residual in σ: (achieved − value)/σ for a value; for a limit, the violation over σ
        (0 inside the limits); None when the metric was not produced."""
        if achieved is None or not math.isfinite(achieved):
            return None
        if not self.is_limit:
            return (achieved - self.value) / self.sigma
        if self.maximum is not None and achieved > self.maximum:
            return (achieved - self.maximum) / self.sigma
        if self.minimum is not None and achieved < self.minimum:
            return (achieved - self.minimum) / self.sigma
        return 0.0

    def met(self, achieved: float | None) -> bool:
        if achieved is None or not math.isfinite(achieved):
            return False
        if not self.is_limit:
            return abs(achieved - self.value) <= self.met_within * (1 + 1e-12)
        slack = 1e-9 * max(abs(self.maximum or 0.0), abs(self.minimum or 0.0), 1e-300)
        return ((self.maximum is None or achieved <= self.maximum + slack)
                and (self.minimum is None or achieved >= self.minimum - slack))

    def describe(self) -> str:
        """The target in words: ``"= 880 ± 35"``, ``"<= 10"``, ``"in [1, 2]"``."""
        if not self.is_limit:
            return f"= {self.value:.4g} ± {self.sigma:.2g}"
        if self.minimum is not None and self.maximum is not None:
            return f"in [{self.minimum:.4g}, {self.maximum:.4g}]"
        if self.maximum is not None:
            return f"<= {self.maximum:.4g}"
        return f">= {self.minimum:.4g}"


@dataclass(frozen=True)
class TargetFile:
    """The checked content of a target file."""

    free: tuple[Free, ...]
    targets: tuple[Target, ...]
    population: int = 10
    generations: int = 60
    source: str = ""
    acceleration: str = "exact"


def _number(value: Any, where: str, source: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(where, value, "must be a number", source)
    x = float(value)
    if not math.isfinite(x) or abs(x) > MAX_MAGNITUDE:
        raise InputError(where, value, f"must be a finite number within ±{MAX_MAGNITUDE:g}", source)
    return x


def _check_keys(table: Any, allowed: tuple, where: str, source: str) -> dict:
    if not isinstance(table, dict):
        raise InputError(where, table, "must be a table", source)
    for key in table:
        if key not in allowed:
            raise InputError(f"{where}.{key}", table[key], f"is not a key of this table; keys: {', '.join(allowed)}",
                             source)
    return table


def read_document(path: str | Path, option: str = "--targets") -> tuple[dict, str]:
    """The TOML document of a target file and the file name (for messages); ``option`` is the
    command-line option that gave the file (``--targets``, ``--measured-metrics``), the field an
    unreadable file is refused under."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise InputError(option, source, f"cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise InputError(option, source, "must be UTF-8 text") from None
    try:
        return tomllib.loads(text), source
    except tomllib.TOMLDecodeError as exc:
        raise InputError("(file)", source, f"is not valid TOML: {exc}", source) from None
    except RecursionError:
        raise InputError("(file)", source, "is not a target file: values are nested too deeply", source) from None


def parse_targets(doc: dict, case, source: str = "<targets>", need_free: bool = True) -> TargetFile:
    """Check a target document against ``case`` (its parameter paths) and return its content.

    ``need_free``: the file must have at least one ``[[free]]`` table (``fit``); the diagnosis from
    metrics refuses ``[[free]]`` tables (its parameters are the candidate mechanisms').
    """
    tables = ("free", "target", "fit") if need_free else ("target", "measurement")
    for key in doc:
        if key not in tables:
            listed = ", ".join(f"[[{t}]]" if t in ("free", "target") else f"[{t}]" for t in tables)
            raise InputError(key, doc[key], f"is not a table of a {'target' if need_free else 'measured-metrics'} "
                                            f"file; tables: {listed}", source)
    frees_raw = doc.get("free", [])
    targets_raw = doc.get("target", [])
    if not isinstance(frees_raw, list):
        raise InputError("free", frees_raw, "must be an array of tables ([[free]])", source)
    if not isinstance(targets_raw, list):
        raise InputError("target", targets_raw, "must be an array of tables ([[target]])", source)
    if need_free and not frees_raw:
        raise InputError("free", None, "at least one [[free]] table (path, lower, upper) is required", source)
    if not need_free and frees_raw:
        raise InputError("free", frees_raw[0], "a measured-metrics file has no [[free]] tables: the diagnosis "
                                               "fits the parameters of its candidate mechanisms", source)
    if not targets_raw:
        raise InputError("target", None, "at least one [[target]] table (metric and value or min/max) is required",
                         source)
    if len(frees_raw) > MAX_FREE:
        raise InputError("free", len(frees_raw), f"at most {MAX_FREE} free parameters", source)
    if len(targets_raw) > MAX_TARGETS:
        raise InputError("target", len(targets_raw), f"at most {MAX_TARGETS} targets", source)
    frees = tuple(_free(t, i, case, source) for i, t in enumerate(frees_raw))
    seen: dict[str, int] = {}
    for i, f in enumerate(frees):
        for k, text in enumerate([f.text] + [a.text for a in f.also]):
            if text in seen:
                raise InputError(f"free[{i}].path" if k == 0 else f"free[{i}].also[{k - 1}]", text,
                                 f"is already moved by free[{seen[text]}]", source)
            seen[text] = i
    targets = tuple(_target(t, i, source) for i, t in enumerate(targets_raw))
    if need_free and all(t.held_out for t in targets):
        raise InputError("target", f"{len(targets)} held out", "at least one target must be fitted (held_out = "
                                                               "false, the default): held-out targets are only "
                                                               "checked after the fit", source)
    labels: dict[str, int] = {}
    for i, t in enumerate(targets):
        if t.name in labels:
            raise InputError(f"target[{i}]", t.name, f"repeats target[{labels[t.name]}]; give each target once "
                                                     "(or a distinct name)", source)
        labels[t.name] = i
    fit = _check_keys(doc.get("fit", {}), FIT_KEYS, "fit", source)
    population = _integer(fit.get("population", 10), "fit.population", 5, 50, source)
    generations = _integer(fit.get("generations", 60), "fit.generations", 1, 1000, source)
    measurement = _check_keys(doc.get("measurement", {}), MEASUREMENT_KEYS, "measurement", source)
    acceleration = measurement.get("acceleration", "exact")
    if acceleration not in ACCELERATIONS:
        raise InputError("measurement.acceleration", acceleration,
                         f"must be one of {', '.join(ACCELERATIONS)} (how the measured angular acceleration was "
                         "computed: the model's is computed the same way)", source)
    return TargetFile(frees, targets, population, generations, source, acceleration)


def _integer(value, where, lo, hi, source) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise InputError(where, value, f"must be an integer in {lo}..{hi}", source)
    return int(value)


def _free(table: Any, i: int, case, source: str) -> Free:
    where = f"free[{i}]"
    table = _check_keys(table, FREE_KEYS, where, source)
    for key in ("path", "lower", "upper"):
        if key not in table:
            raise InputError(f"{where}.{key}", None, "is required (path, lower, upper)", source)
    if not isinstance(table["path"], str):
        raise InputError(f"{where}.path", table["path"], "must be a parameter path (a string)", source)
    try:
        p = resolve(case, table["path"], f"{where}.path")
    except InputError as exc:
        raise exc.with_source(source) from None
    bounds = []
    for key in ("lower", "upper"):
        raw = table[key]
        if p.kind is not None:
            try:
                bounds.append(parse_quantity(raw, p.kind, f"{where}.{key}"))
            except InputError as exc:
                raise exc.with_source(source) from None
        else:
            bounds.append(_number(raw, f"{where}.{key}", source))
    lower, upper = bounds
    if not lower < upper:
        raise InputError(f"{where}.upper", table["upper"], f"must be greater than lower ({table['lower']!r})", source)
    scale = table.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise InputError(f"{where}.scale", scale, 'must be "linear" or "log"', source)
    if scale == "log" and lower <= 0:
        raise InputError(f"{where}.lower", table["lower"], 'must be > 0 with scale = "log"', source)
    also_raw = table.get("also", [])
    if isinstance(also_raw, str):
        also_raw = [also_raw]
    if not isinstance(also_raw, list) or not all(isinstance(a, str) for a in also_raw):
        raise InputError(f"{where}.also", also_raw, "must be a list of parameter paths", source)
    if also_raw and p.value is None:
        raise InputError(f"{where}.also", also_raw, f"needs {p.text} set in the case (ties move by its change)",
                         source)
    also = []
    for k, text in enumerate(also_raw):
        try:
            q = resolve(case, text, f"{where}.also[{k}]")
        except InputError as exc:
            raise exc.with_source(source) from None
        if q.kind != p.kind:
            raise InputError(f"{where}.also[{k}]", text, f"must be a value of the kind of {p.text} "
                                                          f"({p.kind or 'a plain number'}), not {q.kind}", source)
        if q.text == p.text or q.text in (a.text for a in also):
            raise InputError(f"{where}.also[{k}]", text, "repeats a path of this [[free]] table", source)
        if q.value is None:
            raise InputError(f"{where}.also[{k}]", text, "is not set in the case (a tie moves a value the case has)",
                             source)
        also.append(q)
    return Parameter.of_path(p, lower, upper, scale == "log", tuple(also))


def _target(table: Any, i: int, source: str) -> Target:
    where = f"target[{i}]"
    table = _check_keys(table, TARGET_KEYS, where, source)
    metric = table.get("metric")
    if not isinstance(metric, str) or not metric.strip():
        raise InputError(f"{where}.metric", metric, "is required: a key of the analysis' metrics (e.g. t_ss_ni)",
                         source)
    index = table.get("index")
    if index is not None and (isinstance(index, bool) or not isinstance(index, int) or index < 1):
        raise InputError(f"{where}.index", index, "must be an integer >= 1 (1-based element of a list metric)", source)
    analysis = table.get("analysis")
    if analysis is not None and not isinstance(analysis, str):
        raise InputError(f"{where}.analysis", analysis, "must be the name of an analysis (simulate, modal, runup, "
                                                        "size)", source)
    has_value = "value" in table
    has_limit = "min" in table or "max" in table
    if has_value == has_limit:
        raise InputError(where, metric, "give either value (with sigma) or a limit min and/or max", source)
    raw = {k: table[k] for k in ("value", "sigma", "min", "max", "tolerance") if k in table}
    value = sigma = minimum = maximum = tolerance = None
    for key in raw:  # strings with a unit are converted by check_metrics once the unit is known
        if not isinstance(raw[key], str):
            _number(raw[key], f"{where}.{key}", source)
    held_out = table.get("held_out", False)
    if not isinstance(held_out, bool):
        raise InputError(f"{where}.held_out", held_out, "must be true or false", source)
    name = table.get("name")
    if name is not None and (not isinstance(name, str) or not name.strip()):
        raise InputError(f"{where}.name", name, "must be a non-empty string", source)
    label = name or (f"{metric}[{index}]" if index is not None else metric)
    t = Target(metric.strip(), index, analysis, value, sigma, minimum, maximum, tolerance, held_out, label,
               position=i, raw=raw)
    if all(not isinstance(v, str) for v in raw.values()):
        t = _with_values(t, {k: float(v) for k, v in raw.items()}, source)
    return t


def _with_values(t: Target, values: dict, source: str) -> Target:
    where = f"target[{t.position}]"
    value, sigma = values.get("value"), values.get("sigma")
    minimum, maximum, tolerance = values.get("min"), values.get("max"), values.get("tolerance")
    if value is not None:
        if sigma is None:
            sigma = DEFAULT_RELATIVE_SIGMA * abs(value)
            if sigma == 0:
                raise InputError(f"{where}.sigma", None, "is required when value = 0 (the default is 1 % of |value|)",
                                 source)
    else:
        if minimum is not None and maximum is not None and not minimum <= maximum:
            raise InputError(f"{where}.max", t.raw.get("max"), f"must be >= min ({t.raw.get('min')!r})", source)
        if sigma is None:
            scale = max(abs(maximum) if maximum is not None else 0.0, abs(minimum) if minimum is not None else 0.0)
            sigma = DEFAULT_RELATIVE_SIGMA * scale
            if sigma == 0:
                raise InputError(f"{where}.sigma", None, "is required for a limit of 0 (the violation is measured "
                                                         "in sigma)", source)
        if tolerance is not None:
            raise InputError(f"{where}.tolerance", t.raw.get("tolerance"), "applies to a value target only", source)
    if not sigma > 0:
        raise InputError(f"{where}.sigma", t.raw.get("sigma"), "must be > 0", source)
    if tolerance is not None and not tolerance > 0:
        raise InputError(f"{where}.tolerance", t.raw.get("tolerance"), "must be > 0", source)
    return replace(t, value=value, sigma=sigma, minimum=minimum, maximum=maximum, tolerance=tolerance)


def check_metrics(targets: tuple[Target, ...], available: dict, source: str = "<targets>",
                  default_analysis: str = "") -> tuple[Target, ...]:
    """Check each target's metric against the metrics the case produces and fill the units.

    Parameters
    ----------
    available : dict
        ``{analysis: {metric key: (length or None for a scalar, SI unit)}}`` of the base case.
    default_analysis : str
        The analysis of a target without ``analysis``.
    """
    out = []
    for t in targets:
        where = f"target[{t.position}]"
        analysis = t.analysis or default_analysis
        if analysis not in available:
            raise InputError(f"{where}.analysis", t.analysis, f"must be one of {sorted(available)} for this case",
                             source)
        metrics = available[analysis]
        if t.metric not in metrics:
            raise InputError(f"{where}.metric", t.metric, f"is not a numeric metric of the '{analysis}' analysis; "
                                                          f"metrics: {', '.join(sorted(metrics))}", source)
        length, unit = metrics[t.metric]
        if length is None and t.index is not None:
            raise InputError(f"{where}.index", t.index, f"'{t.metric}' is a single value: leave index out", source)
        if length is not None:
            if t.index is None:
                raise InputError(f"{where}.index", None, f"'{t.metric}' is a list of {length}: give index "
                                                         f"(1..{length})", source)
            if t.index > length:
                raise InputError(f"{where}.index", t.index, f"is out of range: the base case's '{t.metric}' has "
                                                            f"{length} elements (index 1..{length})", source)
        values = {}
        for key, raw in t.raw.items():
            if isinstance(raw, str):
                values[key] = _quantity(raw, unit, f"{where}.{key}", source)
            else:
                values[key] = float(raw)
        out.append(_with_values(replace(t, analysis=analysis, unit=unit), values, source))
    return tuple(out)


def _quantity(text: str, unit: str, where: str, source: str) -> float:
    from .output_units import is_dimensionless
    from .units import _parse_string

    if is_dimensionless(unit):
        raise InputError(where, text, f"this metric is dimensionless ({unit or '-'}): give a bare number", source)
    try:
        q = _parse_string(text.strip())
        x = float(q.to(unit.replace("·", "*").replace("²", "**2").replace("^", "**")).magnitude)
    except Exception:
        raise InputError(where, text, f"must be a number or a quantity in a unit of {unit}", source) from None
    if not math.isfinite(x):
        raise InputError(where, text, "must be finite", source)
    return x
