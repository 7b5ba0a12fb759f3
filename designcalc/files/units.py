"""Units at the edges: parse case-file values into SI floats.

A value in a case file is either a bare number, taken as SI (angles in rad), or a string with a
unit in pint syntax (``"2.92 kg*m^2"``, ``"8 deg"``, ``"120 N*m"``, ``"4 ms"``). Inside designcalc
every number is SI; this module is the only place where units are converted on input, and
:func:`format_quantity` the place where they are converted on output.

Pitfalls handled here (each would otherwise give a silent wrong answer):

* pint reads ``"Nm"`` as nanometre. Engineers write ``Nm`` for newton metre, so the tokens ``Nm``
  and ``kNm`` are rewritten to ``N*m`` and ``kN*m`` before parsing.
* pint treats the radian as dimensionless, so ``"8"`` would pass as 8 rad. An angle given as a
  string must carry an angle unit (rad, mrad, deg, degree, arcmin, arcsec, revolution, turn).
* pint converts ``1 Hz`` to ``1 rad/s`` (not 2π rad/s). Angular velocities refuse ``Hz``;
  frequencies in Hz given with an angle unit (``rad/s``, ``rpm``) are divided by 2π.
* Because the radian is dimensionless to pint, ``"960 N*m/deg"`` would convert to a torque
  (×57.3) and ``"957.5 N*m/rad"`` would pass as a torque. Every kind therefore also has an
  expected power of the angle (:data:`ANGLE_POWER`: a torque 0, a stiffness −1, an angular velocity
  +1): a unit with another power of rad/deg/rev is refused, naming the field and the expected
  unit. ``1/min`` or ``1/s`` for an angular velocity is refused as ambiguous (revolutions or
  radians?), like ``Hz``: give ``rpm`` or ``rad/s``.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import Any

import pint

from ..errors import InputError

def _registry() -> pint.UnitRegistry:
    """pint's registry, with its parsed definitions cached in
    ``$XDG_CACHE_HOME/designcalc/pint`` (``~/.cache`` by default): building it from the definition
    files takes ~0.4 s at every start, loading the cache ~0.1 s. Without a writable cache (or if the
    cache cannot be read) the registry is built from the definitions."""
    import os
    from pathlib import Path

    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "designcalc" / "pint"
    try:
        base.mkdir(parents=True, exist_ok=True)
        return pint.UnitRegistry(autoconvert_offset_to_baseunit=True, cache_folder=str(base))
    except Exception:  # a read-only home, a cache written by another version: no cache
        return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


ureg = _registry()
Q_ = ureg.Quantity

#: kind -> (SI unit string, description used in error messages)
KINDS: dict[str, tuple[str, str]] = {
    "angle": ("rad", "an angle: a number in rad or a string with an angle unit, e.g. '8 deg'"),
    "torque": ("N*m", "a torque: a number in N·m or a string such as '120 N*m'"),
    "inertia": ("kg*m^2", "an inertia: a number in kg·m² or a string such as '2.9 kg*m^2'"),
    "stiffness": ("N*m/rad", "a torsional stiffness: a number in N·m/rad or e.g. '200 N*m/deg'"),
    "damping": ("N*m*s/rad", "a torsional damping: a number in N·m·s/rad or e.g. '5.5 N*m*s/rad'"),
    "time": ("s", "a time: a number in s or a string such as '4 ms'"),
    "angular_velocity": ("rad/s", "an angular velocity: a number in rad/s or e.g. '1600 rpm'"),
    "angular_acceleration": ("rad/s^2", "an angular acceleration: a number in rad/s² or e.g. '50 rad/s^2'"),
    "frequency": ("Hz", "a frequency: a number in Hz or a string such as '100 Hz'"),
    "length": ("m", "a length: a number in m or a string such as '0.6 m'"),
    "mass": ("kg", "a mass: a number in kg or a string such as '12 kg'"),
    "density": ("kg/m^3", "a density: a number in kg/m³ or e.g. '7850 kg/m^3'"),
    "pressure": ("Pa", "a pressure: a number in Pa or e.g. '690 kPa'"),
    "modulus": ("Pa", "a modulus: a number in Pa or e.g. '200 GPa'"),
    "force": ("N", "a force: a number in N or e.g. '50 N'"),
    "linear_stiffness": ("N/m", "a translational stiffness: a number in N/m or e.g. '5e8 N/m'"),
    "linear_damping": ("N*s/m", "a translational damping: a number in N·s/m or e.g. '500 N*s/m'"),
    "acceleration": ("m/s^2", "an acceleration: a number in m/s² or e.g. '9.81 m/s^2'"),
    "velocity": ("m/s", "a velocity: a number in m/s or e.g. '2 mm/s'"),
    "dimensionless": ("", "a dimensionless number"),
}

#: kind -> the power of the angle in its SI unit (rad counts, pint would ignore it)
ANGLE_POWER: dict[str, int] = {"angle": 1, "stiffness": -1, "damping": -1, "angular_velocity": 1,
                               "angular_acceleration": 1}

_NM_TOKEN = re.compile(r"(?<![A-Za-z_])(k|M)?Nm(?![A-Za-z_])")


def _rewrite(text: str) -> str:
    """Rewrite engineering shorthand that pint would misread (``Nm`` -> ``N*m``)."""
    text = text.replace("·", "*").replace("²", "^2").replace("³", "^3").replace("°", " deg ")
    return _NM_TOKEN.sub(lambda m: f"{m.group(1) or ''}N*m", text)


@lru_cache(maxsize=4096)
def _parse_string(text: str) -> pint.Quantity:
    return Q_(_rewrite(text))


def _unit_names(q: pint.Quantity) -> set[str]:
    return {name for name, _ in q.unit_items()}


def _angle_power(q: pint.Quantity) -> int:
    """The power of the angle in a unit (rad, deg, rev, rpm count; 0 without an angle)."""
    return int(round(dict(q.to_base_units().unit_items()).get("radian", 0)))


def _carries_angle(q: pint.Quantity) -> bool:
    """True when the unit is built on the radian (rad, deg, rev, rpm, ...)."""
    return _angle_power(q) != 0


#: the largest magnitude [SI] of any value: beyond it a number is not a physical value of a
#: driveline or rig model (the largest real ones: a steel modulus 2e11 Pa, a mesh stiffness 1e9 N/m)
#: and products of such numbers overflow double precision
MAX_MAGNITUDE = 1e15


def parse_quantity(value: Any, kind: str, field: str) -> float:
    """Convert a case-file value to an SI float (see :func:`_parse_si`), refusing a magnitude
    above :data:`MAX_MAGNITUDE` in SI."""
    si = _parse_si(value, kind, field)
    if abs(si) > MAX_MAGNITUDE:
        unit = KINDS[kind][0] or "(dimensionless)"
        raise InputError(field, value, f"is {si:.3g} {unit} in SI, beyond ±{MAX_MAGNITUDE:g}: not a physical value "
                                       f"here; expected {KINDS[kind][1]}")
    return si


def _parse_si(value: Any, kind: str, field: str) -> float:
    """Convert a case-file value to an SI float.

    Parameters
    ----------
    value : int, float or str
        A bare number (SI) or a string with a unit.
    kind : str
        One of :data:`KINDS` (``"angle"``, ``"torque"``, ...).
    field : str
        Dotted path of the field, used in error messages.

    Returns
    -------
    float
        The value in the SI unit of ``kind`` (angles in rad, frequencies in Hz).

    Raises
    ------
    InputError
        When the value is not a finite number, has no or the wrong unit, or cannot be parsed.
    """
    si_unit, allowed = KINDS[kind]
    if isinstance(value, bool):
        raise InputError(field, value, f"expected {allowed}")
    if isinstance(value, (int, float)):
        number = float(value)
        if not math.isfinite(number):
            raise InputError(field, value, f"must be finite; expected {allowed}")
        return number
    if not isinstance(value, str):
        raise InputError(field, value, f"expected {allowed}")
    try:
        q = _parse_string(value.strip())
    except Exception as exc:  # pint raises many exception types for bad syntax
        raise InputError(field, value, f"cannot be read ({type(exc).__name__}); expected {allowed}") from None
    if not isinstance(q, pint.Quantity):  # a bare number inside a string, e.g. "8"
        q = Q_(float(q), "")
    magnitude = float(q.magnitude)
    if not math.isfinite(magnitude):
        raise InputError(field, value, f"must be finite; expected {allowed}")
    names = _unit_names(q)
    if kind == "angle":
        if dict(q.to_base_units().unit_items()) != {"radian": 1}:
            raise InputError(field, value, f"an angle given as a string needs an angle unit; expected {allowed}")
        return float(q.to("rad").magnitude)
    if kind == "dimensionless":
        if names:
            raise InputError(field, value, f"must be dimensionless; expected {allowed}")
        return magnitude
    if kind == "angular_velocity" and "hertz" in names:
        raise InputError(field, value, "Hz is ambiguous for an angular velocity; give rad/s or rpm")
    power = _angle_power(q)
    if kind == "frequency" and power == 1:
        try:
            return float(q.to("rad/s").magnitude) / (2.0 * math.pi)
        except pint.DimensionalityError:
            raise InputError(field, value, f"wrong unit; expected {allowed}") from None
    expected = ANGLE_POWER.get(kind, 0)
    if power != expected and (names or expected == 0):
        if q.dimensionality != Q_(1.0, si_unit).dimensionality:  # not even the angle-free dimension fits
            why = f"{q.units:~}"
        elif kind == "angular_velocity" and power == 0:
            why = "a speed without an angle unit is ambiguous (1/min: revolutions or radians?); give rpm or rad/s"
        elif expected == 0:
            why = f"{q.units:~} carries an angle, which does not belong here"
        else:
            why = f"{q.units:~} lacks the {'angle' if expected > 0 else 'per-angle'} part of {si_unit}"
        raise InputError(field, value, f"wrong unit ({why}); expected {allowed}")
    try:
        return float(q.to(si_unit).magnitude)
    except pint.DimensionalityError:
        raise InputError(field, value, f"wrong unit ({q.units:~}); expected {allowed}") from None


def is_unit(text: str) -> bool:
    """True when ``text`` reads as a unit (``"deg/s"``, ``"kN*m"``, ``"ms"``), false for a word that is
    not one (``"filtered"``) or a bare number; the kind is not checked (see :func:`parse_quantity`)."""
    try:
        q = _parse_string(f"1 {text.strip()}")
    except Exception:  # pint raises many exception types for bad syntax
        return False
    return isinstance(q, pint.Quantity) and bool(_unit_names(q))


def to_unit(value_si: float, unit: str) -> float:
    """Convert an SI value to ``unit`` (for reports): e.g. ``to_unit(0.1396, "deg")``."""
    kind_si = Q_(1.0, unit).to_base_units()
    return float(value_si / kind_si.magnitude)
