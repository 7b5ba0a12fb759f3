"""The extended case: the nominal case file with the winning mechanism in the case format.

:func:`extended_case_text` takes the nominal case document (as read by ``tomllib``) and the
mechanism's ``{(table, key): value}`` patch, and returns TOML text that ``designcalc simulate``
runs. Values are written in SI (bare numbers); everything else in the case is kept. When the
case gave its damping as ``zeta``, a fitted ``C`` replaces it. The ``[case] id`` gets the suffix
``-extended`` and the notes say where the values came from.
"""

from __future__ import annotations

import copy
import math

_BARE = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-")


def _key(k: str) -> str:
    return k if k and set(k) <= _BARE else _string(k)


def _string(s: str) -> str:
    out = s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\t", "\\t")
    return f'"{out}"'


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"cannot write a non-finite number {v} to a case file")
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dumps(doc: dict, header: str = "") -> str:
    """Minimal TOML writer for case documents (top-level tables of scalars, arrays and inline
    tables; nested tables become ``[a.b]``; lists of tables become ``[[name]]`` entries)."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    if lines:
        lines.append("")

    def table(name: str, t: dict):
        scalars = {k: v for k, v in t.items() if not isinstance(v, dict)}
        subs = {k: v for k, v in t.items() if isinstance(v, dict)}
        if name:
            lines.append(f"[{name}]")
        for k, v in scalars.items():
            lines.append(f"{_key(k)} = {_value(v)}")
        lines.append("")
        for k, v in subs.items():
            table(f"{name}.{_key(k)}" if name else _key(k), v)

    def is_array_of_tables(v) -> bool:
        return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)

    top = {k: v for k, v in doc.items() if not isinstance(v, dict) and not is_array_of_tables(v)}
    for k, v in top.items():
        lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in doc.items():
        if isinstance(v, dict):
            table(_key(k), v)
        elif is_array_of_tables(v):  # [[couplings]] entries, each with its sub-tables
            for entry in v:
                lines.append(f"[[{_key(k)}]]")
                for kk, x in entry.items():
                    if not isinstance(x, dict):
                        lines.append(f"{_key(kk)} = {_value(x)}")
                lines.append("")
                for kk, x in entry.items():
                    if isinstance(x, dict):
                        table(f"{_key(k)}.{_key(kk)}", x)
    return "\n".join(lines).rstrip() + "\n"


def _apply(doc: dict, path: tuple, value) -> None:
    """Set one patch entry: ``(table, key)`` of an sdof-step case, or ``("couplings", name, key)``
    / ``("couplings", name, "damper", key)`` of a chain case; ``("couplings", name)`` with a
    table value adds a coupling."""
    if path[0] != "couplings":
        tab, key = path
        doc.setdefault(tab, {})
        if tab == "damping" and key == "C":
            doc[tab].pop("zeta", None)
        doc[tab][key] = value
        return
    couplings = doc.setdefault("couplings", [])
    name = path[1]
    entry = next((c for c in couplings if c.get("name") == name), None)
    if len(path) == 2:
        if entry is not None:
            raise ValueError(f"coupling {name!r} exists already")
        couplings.append(dict(value))
        return
    if entry is None:
        raise ValueError(f"no coupling named {name!r} in the case")
    if len(path) == 3:
        entry[path[2]] = value
        return
    sub, key = path[2], path[3]
    entry.setdefault(sub, {})[key] = value
    if sub == "damper" and key == "stage_damping":  # the fitted c_s replaces a beta
        entry.pop("beta", None)
        entry.pop("beta_stage", None)


def extended_case_text(document: dict, patch: dict, cause: str, parameters: dict, sources) -> str:
    """TOML text of the extended case.

    Parameters
    ----------
    document : dict
        The nominal case document (``tomllib`` output).
    patch : dict
        ``{(table, key): value}`` in SI (from :meth:`DiagnosisResult.case_patch`); chain cases use
        coupling paths (see :func:`_apply`).
    cause : str
        The mechanism name.
    parameters : dict
        Fitted parameters with standard errors (for the header comment).
    sources : list of str
        Measured files.
    """
    doc = copy.deepcopy(document)
    for path, value in patch.items():
        _apply(doc, tuple(path), value)
    case = doc.setdefault("case", {})
    case["id"] = f"{case.get('id', 'case')}-extended"
    case["title"] = f"{case.get('title', '')} (extended: {cause})".strip()
    fitted = "; ".join(f"{k} = {p['value']:.6g} +/- {p['stderr']:.2g} {p['unit']}"
                       + (f" (stage {p['stage']})" if "stage" in p else "") for k, p in parameters.items())
    note = f"designcalc diagnose: cause {cause}, fitted {fitted} from {', '.join(map(str, sources))}"
    case["notes"] = (case.get("notes", "") + "\n" + note).strip()
    header = (f"Extended case written by designcalc diagnose.\n"
              f"Cause: {cause}. Fitted (SI): {fitted}.\n"
              f"Measured: {', '.join(map(str, sources))}.")
    return dumps(doc, header)
