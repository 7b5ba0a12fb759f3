"""Human labels of the keys a person reads: metrics, case-file paths, mechanisms, nuisances,
regimes and stages, verdicts, units; and the words around numbers (singular and plural).

The internal keys (``t_ss_ni``, ``inertia.J``, ``coulomb_friction``) stay in the JSON outputs; what a
report, a terminal line or a spreadsheet note prints is the label of this module. The table is
package data (``labels.json``); the label of a diagnosis mechanism is held by the mechanism itself
(:attr:`designcalc.diagnosis.mechanisms.Mechanism.label`, read lazily: importing this module
imports no physics, so the command line, the files layer and the reports can all use it).

A key without a label is printed as it is, so that it shows (``tests/test_report_labels.py``
fails on an internal key in a report, and ``tests/test_report_labels.py`` also on a metric of the unit tables
or a mechanism that has no label); :func:`missing_metrics` lists them.
"""

from __future__ import annotations

import json
import re
from functools import lru_cache
from importlib import resources

_INDEX = re.compile(r"\[(\d+)\]")
_PERIOD = re.compile(r"(.+)_p(\d+)")


@lru_cache(maxsize=1)
def table() -> dict:
    """The parsed ``labels.json``."""
    return json.loads(resources.files(__package__).joinpath("labels.json").read_text(encoding="utf-8"))


def plural(n: int, word: str, many: str | None = None) -> str:
    """``n`` and the word in the right number: ``plural(1, "run")`` -> ``"1 run"``,
    ``plural(3, "tolerance")`` -> ``"3 tolerances"``; ``many`` for an irregular plural."""
    return f"{n} {word if n == 1 else (many or word + 's')}"


def is_count(key: str) -> bool:
    """Whether a metric or column key counts something (printed as a whole number)."""
    last = key.split(".")[-1]
    return last in table()["counts"] or key in table()["counts"]


def metric_label(key: str) -> str:
    """The label of a metric key: ``t_ss_ni`` -> ``"transition SS → NI t̄(SS→NI)"``, a per-period
    column ``p2p_alpha_norm_p7`` -> ``"P-P normalized acceleration θ̄'' in period 7"``, a named
    entry ``torque_max.spline`` -> ``"peak torque, spline"``. Unknown: the key as it is."""
    metrics = table()["metrics"]
    if key in metrics:
        return metrics[key]
    m = re.fullmatch(r"(\w+)\[(\d+)\]", key)  # a target's element: p2p_alpha_norm[2] (1-based, as in targets)
    if m and m.group(1) + "_p" in metrics:
        return metrics[m.group(1) + "_p"].format(n=m.group(2))
    m = _PERIOD.fullmatch(key)
    if m and m.group(1) + "_p" in metrics:
        return metrics[m.group(1) + "_p"].format(n=m.group(2))
    head, _, rest = key.partition(".")
    if rest and head in metrics:
        parts = rest.split(".")
        last = metrics.get(parts[-1]) if len(parts) > 1 else None
        if last is not None:  # rattle.gear.n_impacts -> "rattle at gear: impacts"
            return f"{metrics[head]} at {'.'.join(parts[:-1])}: {last}"
        return f"{metrics[head]}, {rest}"
    return key


def unit_label(unit: str | None) -> str:
    """A unit as printed: ``"-"`` -> ``""`` (a dimensionless value prints no unit), the normalized
    units in symbols (``"theta/theta_0"`` -> ``"θ/θ_0+"``), ``"N*m^2"`` -> ``"N·m²"``."""
    unit = (unit or "").strip()
    if unit in table()["units"]:
        return table()["units"][unit]
    for a, b in (("*", "·"), ("^2", "²"), ("^3", "³"), ("^-1", "⁻¹")):
        unit = unit.replace(a, b)
    return unit


def unit_suffix(unit: str | None) -> str:
    """A unit of the outputs (``output_units.json`` spelling) as it follows a number in prose:
    ``N*m`` -> ``N·m``, dimensionless -> nothing, a normalized unit by its scale (``t/tau_n`` ->
    ``τ_n``: "4.63 τ_n" reads "4.63 natural periods"; :func:`unit_label` gives the column form
    ``t/τ_n``)."""
    if unit is None:
        return ""
    suffixes = table()["unit_suffixes"]
    return suffixes[unit] if unit in suffixes else unit_label(unit)


def check_label(name: str) -> str:
    """The label of a design check of the rig sizing (``sizing.json`` ``checks[].name``); unknown:
    the name as it is."""
    return table()["checks"].get(name, name)


def missing_metrics(keys) -> list[str]:
    """The keys of ``keys`` that :func:`metric_label` does not know."""
    return [k for k in keys if metric_label(k) == k]


def _item(prefix: str, index: int, document: dict | None) -> str:
    """``couplings``, 1 -> ``"coupling clutch"`` (its ``name`` in the document) or ``"coupling 2"``."""
    word = table()["items"].get(prefix, prefix)
    name = None
    if isinstance(document, dict):
        seq = document.get(prefix)
        if isinstance(seq, list) and index < len(seq) and isinstance(seq[index], dict):
            name = seq[index].get("name")
    return f"{word} {name}" if name else f"{word} {index + 1}"


def path_label(path: str, document: dict | None = None) -> str:
    """The label of a case-file path: ``inertia.J`` -> ``"flywheel inertia J"``; an indexed path
    by its pattern (``couplings[1].damping`` -> ``"coupling clutch: viscous damping"``, the element
    named by its ``name`` in ``document`` or by its number; ``damper.drive[0].stiffness`` ->
    ``"drive stage 1: stiffness"``); an element of a list of values gets its number
    (``damper.stage_stiffness_scale[2]`` -> ``"stage stiffness scale factors, no. 3"``). Unknown:
    the path as it is."""
    paths = table()["paths"]
    indices = [int(i) for i in _INDEX.findall(path)]
    pattern = _INDEX.sub("[]", path)
    suffix = ""
    if pattern not in paths and pattern.endswith("[]") and pattern[:-2] in paths:
        pattern, suffix = pattern[:-2], f", no. {indices.pop() + 1}"
    text = paths.get(pattern)
    if text is None:
        return path
    item = _item(path.split("[")[0], indices[0], document) if "{item}" in text and indices else ""
    n = str(indices[0] + 1) if indices else ""
    return text.format(item=item, n=n) + suffix


def mechanism_label(name: str) -> str:
    """The label of a mechanism or of a nuisance of the diagnosis, or of a combination of them
    (``coulomb_friction+stage_damping``) and a variant (``stiffness_error[stage 2 drive]``):
    the mechanism's own :attr:`~designcalc.diagnosis.mechanisms.Mechanism.label`. Unknown: the
    name as it is."""
    parts = re.split(r"\+(?![^\[]*\])", name)  # not the + of a variant: stiffness_error[III+]
    if len(parts) > 1:
        return " + ".join(mechanism_label(p) for p in parts)
    base, _, variant = name.partition("[")
    if variant:
        return f"{mechanism_label(base)} ({stage_label(variant.rstrip(']'))})"
    if base in table()["nuisances"]:
        return table()["nuisances"][base]
    if base == "none":
        return "none (the case as it is)"
    from .diagnosis.mechanisms import REGISTRY  # lazy: the registry imports the models

    mech = REGISTRY.get(base)
    return mech.label if mech is not None and mech.label else name


def parameter_label(name: str) -> str:
    """The label of a fitted parameter of a mechanism or a nuisance (``coulomb_torque`` ->
    ``"Coulomb friction torque T_c"``); a case-file path by :func:`path_label`; unknown: the name."""
    return table()["parameters"].get(name) or path_label(name)


def nuisance_label(name: str) -> str:
    """The label of a nuisance of the test (``torque_gain`` -> ``"torque gain of the step"``)."""
    return table()["nuisances"].get(name, name)


def stage_label(text: str) -> str:
    """A stage label as a person reads it: ``"stage 2 drive"`` -> ``"stage 2, drive"``;
    ``"drive"`` and other words pass."""
    m = re.fullmatch(r"\s*stage\s+(\S+)\s+(drive|coast)\s*", text or "")
    return f"stage {m.group(1)}, {m.group(2)}" if m else text


def stage_words(text: str) -> str:
    """Stage names inside a sentence: ``"end of the operating stage stage 2 drive"`` -> ``"end of
    the operating stage: 2, drive"``, ``"stage 2 drive"`` -> ``"stage 2, drive"``."""
    text = re.sub(r"operating stage stage (\S+) (drive|coast)\b", r"operating stage: \1, \2", text or "")
    return re.sub(r"\bstage (\S+) (drive|coast)\b", r"stage \1, \2", text)


def regime_label(key: str) -> str:
    """``"DS"`` -> ``"double-sided impacts (DS)"``."""
    return table()["regimes"].get(key, key)


def verdict_label(verdict: str) -> str:
    """One word for each verdict of a diagnosis, the word of ``diagnosis.json``
    (``partially_explained`` -> ``"partially explained"``; an older spelling with "partly" maps to it too)."""
    return table()["verdicts"].get(verdict, verdict.replace("_", " "))


_TOKEN = re.compile(r"(?<![\w.\-/])[A-Za-z][A-Za-z0-9]*(?:(?:_|\.)[A-Za-z0-9]+|\[\d+\])+(?![\w\-])")


def words(text: str, document: dict | None = None) -> str:
    """Free text with every key the table knows replaced by its label (``"runup.zeta = 0 is
    outside ..."`` -> ``"damping ratio ζ = 0 is outside ..."``; ``"stage 2 drive"`` -> ``"stage 2,
    drive"``; an ASCII arrow ``DS->SS`` as ``DS→SS``); other words, symbols (``T_c``) and file
    names pass."""
    def one(m):
        key = m.group(0)
        if "_" not in key and "." not in key:
            return key
        if re.fullmatch(r"[\w-]+\.(?:toml|csv|json|html|pdf|parquet|xlsx)", key):
            return key
        return key_label(key, document)

    return stage_words(_TOKEN.sub(one, str(text))).replace("->", "→")


def key_label(key: str, document: dict | None = None) -> str:
    """The label of any key: a case-file path, a metric, a mechanism or a nuisance (the first that
    knows it); unknown: the key as it is."""
    for find in (lambda k: path_label(k, document), metric_label, parameter_label):
        text = find(key)
        if text != key:
            return text
    if key in table()["nuisances"]:
        return table()["nuisances"][key]
    if key in table()["verdicts"]:
        return table()["verdicts"][key]
    return mechanism_label(key)
