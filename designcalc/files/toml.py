"""A minimal TOML writer for case documents (:func:`dumps`): what ``tomllib`` reads back as the
same document. Used to write extended and edited cases (e.g. ``extended_case.toml`` of the
diagnosis)."""

from __future__ import annotations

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
