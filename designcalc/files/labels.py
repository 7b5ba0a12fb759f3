"""Human labels of the keys a person reads (package data ``labels.json``): metric names, regimes,
the design checks of the rig sizing, and units as prose writes them (``N·m``, ``kg·m²``).

A metric that the table does not name is named from its parts: a per-period column
``NAME_pK`` is "NAME, period K", a dotted name ``torque_max.spline`` is "largest torque, spline",
``rattle.spline.n_impacts`` is "impacts, rattle at spline"; a name with no entry at all is written
in words (underscores as spaces), never as the key.
"""

from __future__ import annotations

import json
import re
from functools import lru_cache
from importlib import resources


@lru_cache(maxsize=1)
def table() -> dict:
    """The parsed ``labels.json``."""
    return json.loads(resources.files(__package__).joinpath("labels.json").read_text(encoding="utf-8"))


def _words(name: str) -> str:
    return name.replace("_", " ")


def metric_label(name: str) -> str:
    """The label of a metric or a sweep column (see the module docstring)."""
    metrics = table()["metrics"]
    if name in metrics:
        return metrics[name]
    m = re.fullmatch(r"(.*)_p(\d+)", name)
    if m:
        return f"{metric_label(m.group(1))}, period {int(m.group(2))}"
    parts = name.split(".")
    if len(parts) == 3 and parts[0] == "rattle":
        return f"{metric_label(parts[2])}, rattle at {parts[1]}"
    if len(parts) == 2 and parts[0] in metrics:
        return f"{metrics[parts[0]]}, {parts[1]}"
    return _words(name)


def regime_label(regime: str) -> str:
    """``"DS"`` -> "double-sided impacts (DS)"."""
    return table()["regimes"].get(regime, regime)


def check_label(name: str) -> str:
    """The label of a design check of the rig sizing (``sizing.json`` ``checks[].name``)."""
    return table()["checks"].get(name, _words(name))


def unit_label(unit: str | None) -> str:
    """A unit of the outputs (``output_units.json`` spelling) as prose writes it: ``N*m`` -> ``N·m``,
    ``kg*m^2`` -> ``kg·m²``, dimensionless -> nothing, a normalized unit by its scale (``t/tau_n``
    -> ``τ_n``: "4.63 τ_n" reads "4.63 natural periods")."""
    if unit is None:
        return ""
    units = table()["units"]
    if unit in units:
        return units[unit]
    return unit.replace("*", "·").replace("^2", "²").replace("^3", "³")


def mechanism_label(name: str) -> str:
    """The label of a diagnosis mechanism (``diagnosis.json`` ``cause``); a variant
    ``stiffness_error[stage II]`` keeps its bracket, a combination ``a+b`` is "A and B"."""
    if "+" in name:
        return " and ".join(mechanism_label(n) for n in name.split("+"))
    base, bracket, variant = name.partition("[")
    text = table()["mechanisms"].get(base, _words(base))
    return f"{text} ({variant.rstrip(']')})" if bracket else text


def parameter_label(name: str) -> str:
    """The label of a fitted parameter: a mechanism's parameter (``coulomb_torque``), or a case path
    of a fit's free parameter (``inertia.J`` -> "inertia J", the path in words)."""
    params = table()["parameters"]
    if name in params:
        return params[name]
    return _words(name.replace(".", " "))
