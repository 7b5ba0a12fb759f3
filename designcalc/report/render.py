"""The one jinja2 environment of every report and page: template location, number filters with
units.

Templates live in the repository's top-level ``templates/report/`` and are carried by the wheel
(:func:`designcalc.files.templates.template_dir` finds them in a source checkout, an editable and a
wheel install alike; ``$DESIGNCALC_TEMPLATES`` overrides the directory).
HTML and PDF are made from the same templates; ``diagnosis.html`` from ``diagnosis.html.j2``
through the same environment and filters.

Templates only format: the environment uses ``StrictUndefined`` (a missing value is an error, never
an empty string) and autoescape; all arithmetic is done in Python before rendering and numbers
reach the templates in SI, to be printed through the filters below, which convert to the display
unit and append it.
"""

from __future__ import annotations

import math
import os
import re
from functools import lru_cache
from pathlib import Path

import jinja2

from ..files.units import to_unit

#: quantity kind -> (pint unit used for display, printed unit)
DISPLAY_UNITS: dict[str, tuple[str, str]] = {
    "angle": ("deg", "deg"),
    "torque": ("N*m", "N·m"),
    "inertia": ("kg*m^2", "kg·m²"),
    "stiffness": ("N*m/deg", "N·m/deg"),
    "damping": ("N*m*s/rad", "N·m·s/rad"),
    "time": ("ms", "ms"),
    "angular_velocity": ("rad/s", "rad/s"),
    "angular_acceleration": ("rad/s^2", "rad/s²"),
    "frequency": ("Hz", "Hz"),
    "length": ("mm", "mm"),
    "mass": ("kg", "kg"),
    "density": ("kg/m^3", "kg/m³"),
    "pressure": ("kPa", "kPa"),
    "modulus": ("GPa", "GPa"),
    "force": ("N", "N"),
    "linear_stiffness": ("N/m", "N/m"),
    "linear_damping": ("N*s/m", "N·s/m"),
    "acceleration": ("m/s^2", "m/s²"),
    "velocity": ("m/s", "m/s"),
    "energy": ("J", "J"),
    "dimensionless": ("", ""),
}

_PRETTY = {"*": "·", "^2": "²", "^3": "³", "^-1": "⁻¹"}


def pretty_unit(unit: str) -> str:
    """``"N*m/deg"`` -> ``"N·m/deg"``."""
    for a, b in _PRETTY.items():
        unit = unit.replace(a, b)
    return unit


#: the space between a number and its unit: never broken across lines ("16.00 deg", not "16.00 / deg")
NBSP = "\u00a0"
_SUPERSCRIPT = str.maketrans("0123456789-−", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁻")
#: units that mean "no unit": a dimensionless value prints as a bare number
_NO_UNIT = ("", "-", "1")


def significant(x: float, digits: int = 4) -> str:
    """``x`` with ``digits`` significant digits, positional for 1e-3 <= |x| < 1e6, else with a
    superscript power of ten (``2.369×10⁻⁴``); the minus sign is U+2212."""
    if x == 0:
        return "0"
    mag = abs(x)
    if 1e-3 <= mag < 1e6:
        decimals = max(0, digits - 1 - int(math.floor(math.log10(mag))))
        text = f"{x:.{decimals}f}"
        # rounding can carry into a new digit (9.9996 -> 10.000): recompute once
        if decimals and len(text.replace("-", "").replace(".", "").lstrip("0")) > digits:
            text = f"{x:.{decimals - 1}f}"
        return text.replace("-", "−")
    exp = int(math.floor(math.log10(mag)))
    mant = x / 10 ** exp
    if round(abs(mant), digits - 1) >= 10:
        mant /= 10
        exp += 1
    return f"{mant:.{digits - 1}f}".replace("-", "−") + "×10" + str(exp).translate(_SUPERSCRIPT)


_GREEK = {"Theta": "Θ", "Omega": "Ω", "theta": "θ", "omega": "ω", "alpha": "α", "beta": "β", "gamma": "γ",
          "zeta": "ζ", "tau": "τ", "rho": "ρ", "phi": "φ", "pi": "π", "sqrt": "√"}


def math_text(text: str) -> str:
    """ASCII math in a note (``m(L_x^2+L_y^2)/12``, ``(tau_n/2pi)^2 - J_B``) in the notation of the
    report: powers as superscripts (``L_x²``), Greek letters by name, a minus sign U+2212."""
    text = re.sub(r"\^(?:\((-?[0-9.]+)\)|(-?[0-9.]*[0-9]))",
                  lambda m: (m.group(1) or m.group(2)).replace(".", "·").translate(_SUPERSCRIPT), text)
    text = re.sub(r"(?<![A-Za-z])(" + "|".join(_GREEK) + r")(?=[^a-z]|$)", lambda m: _GREEK[m.group(1)], text)
    text = re.sub(r"(?<=\d)pi\b", "π", text)
    return text.replace(" - ", " − ")


def _missing(x) -> bool:
    return x is None or (isinstance(x, float) and not math.isfinite(x))


def format_value(x, unit: str | None = None, digits: int = 4, count: bool = False) -> str:
    """THE number format of every report table and sentence: ``x`` (already in the display unit)
    with ``digits`` significant digits and its printed ``unit`` after a non-breaking space.

    None/NaN -> "—"; a bool -> "yes"/"no"; a string passes; an int, or a float of a ``count``
    that is whole, prints as a whole number (``8 impacts``, not ``8.000``); a dimensionless unit
    (``""``, ``"-"``) prints no unit; large and small magnitudes get a superscript power of ten
    (``2.369×10⁻⁴ rad``)."""
    if _missing(x):
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, str):
        return x
    if isinstance(x, int) or (count and float(x).is_integer()):
        text = str(int(x)).replace("-", "−")
    else:
        text = significant(float(x), digits)
    unit = (unit or "").strip()
    return text if unit in _NO_UNIT else f"{text}{NBSP}{pretty_unit(unit)}"


def fmt_number(x, digits: int = 4, count: bool = False) -> str:
    """Plain number with significant digits (:func:`format_value` without a unit)."""
    return format_value(x, None, digits, count)


def display_unit(kind: str | None = None, unit: str | None = None) -> str:
    """Printed unit of a kind (or of an explicit pint unit)."""
    if unit is not None:
        return pretty_unit(unit)
    if kind is None:
        return ""
    return DISPLAY_UNITS[kind][1]


def in_display_unit(x: float, kind: str | None = None, unit: str | None = None) -> float:
    """SI value converted to the display unit of ``kind`` (or to ``unit``)."""
    target = unit if unit is not None else (DISPLAY_UNITS[kind][0] if kind else "")
    if not target:
        return float(x)
    return to_unit(float(x), target)


def fmt_quantity(x, kind: str | None = None, digits: int = 4, unit: str | None = None,
                 with_unit: bool = True) -> str:
    """Format an SI value in the display unit of ``kind`` and append the unit: ``0.1396`` with
    ``"angle"`` -> ``"8.000 deg"``. None/NaN -> "—"; strings pass through."""
    if _missing(x) or isinstance(x, (str, bool)):
        return fmt_number(x, digits)
    return format_value(in_display_unit(x, kind, unit), display_unit(kind, unit) if with_unit else None, digits)


def fmt_cell(x, column) -> str:
    """Format a table cell under a :class:`~designcalc.report.blocks.Column` (unit in the heading)."""
    if hasattr(x, "si") and hasattr(x, "kind"):  # a blocks.Value: unit in the cell
        if x.kind is None and x.unit is None:
            return fmt_number(x.si, x.digits, x.count)
        return fmt_quantity(x.si, x.kind, x.digits, x.unit)
    if isinstance(x, str):
        from ..labels import words

        return words(x)
    if column.kind is None and column.unit is None:
        return fmt_number(x, column.digits, column.count)
    return fmt_quantity(x, column.kind, column.digits, column.unit, with_unit=False)


def cell_class(x) -> str:
    """CSS class of a table cell: ``"num"`` for a number (kept on one line), ``""`` for text."""
    numeric = hasattr(x, "si") or (isinstance(x, (int, float)) and not isinstance(x, bool)) or x is None
    return "num" if numeric else ""


def heading(column) -> str:
    """Column heading with its display unit in brackets."""
    unit = display_unit(column.kind, column.unit)
    return f"{column.heading} [{unit}]" if unit else column.heading


def template_dir() -> Path:
    """The directory holding the report templates (see the module docstring)."""
    from ..files.templates import template_dir as installed

    env = os.environ.get("DESIGNCALC_TEMPLATES")
    path = Path(env) if env else installed("report")
    if not (path / "report.html.j2").is_file():
        raise FileNotFoundError(f"report templates not found in {path}")
    return path


def fmt_with_unit(x, unit: str, digits: int = 4) -> str:
    """A number and a unit given as text (``"0.8 s"``); None/NaN -> "—"."""
    return format_value(x, unit, digits)


def fmt_percent(x) -> str:
    """A fraction as a whole percentage (``0.93`` -> ``"93 %"``); None/NaN -> "—"."""
    if _missing(x):
        return "—"
    return f"{100 * float(x):.0f}{NBSP}%"


#: unit given by a capability -> friendlier display unit
_FRIENDLY = {"Pa": "kPa", "m": "mm", "s": "ms", "rad": "deg", "N*m/rad": "N*m/deg", "N·m/rad": "N*m/deg"}


def friendly(value, unit: str | None, digits: int = 4) -> str:
    """``value`` [unit] printed in a friendlier unit when one is known (Pa -> kPa, m -> mm, ...)."""
    if _missing(value):
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if not isinstance(value, (int, float)):
        return str(value)
    unit = (unit or "").strip()
    if unit in _NO_UNIT:
        # a count stays a whole number: "840 events", not "840.0"
        return format_value(value, None, digits)
    target = _FRIENDLY.get(unit)
    if unit == "Pa":  # shop air in kPa, a Young's modulus in GPa (not "2.000×10^8 kPa")
        target = "kPa" if abs(value) < 1e6 else "MPa" if abs(value) < 1e9 else "GPa"
    if target:
        try:
            return format_value(to_unit(float(value), target), target, digits)
        except Exception:  # an unparseable unit: print as given
            pass
    return format_value(float(value), unit, digits)


@lru_cache(maxsize=4)
def _environment(path: str) -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(path),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    from ..labels import metric_label, mechanism_label, path_label, plural, stage_label, verdict_label, words

    env.filters.update(num=fmt_number, qty=fmt_quantity, cell=fmt_cell, heading=heading, q=fmt_with_unit,
                       pct=fmt_percent, cellclass=cell_class, path=path_label, metric=metric_label, mechanism=mechanism_label,
                       stage=stage_label, verdict=verdict_label, words=words)
    env.globals.update(plural=plural)
    return env


def environment() -> jinja2.Environment:
    """The jinja2 environment of every report and page (StrictUndefined, autoescape, unit filters)."""
    return _environment(str(template_dir()))
