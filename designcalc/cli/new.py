"""``designcalc new KIND --out FILE``: write a commented template case of a model kind.

The templates are the repository's ``templates/cases/KIND.toml``, carried by the wheel
(:func:`designcalc.files.templates.template_dir`): every key is commented
with its meaning and unit, and the values make a valid case that loads with
:func:`designcalc.app.load_case` and runs with :func:`designcalc.app.run` in a few seconds. The
case id is taken from FILE's name. FILE is written atomically and never overwritten without
``--force``.
"""

from __future__ import annotations

import re
from pathlib import Path

import typer

from ..errors import InputError
from . import app

#: model kind -> the verb that runs it
KINDS = {"sdof-step": "simulate", "chain": "simulate", "runup-sdof": "runup", "rig-sizing": "size"}


def template_text(kind: str) -> str:
    """The template case of a model kind (refused naming the allowed kinds)."""
    from ..files.templates import template_dir

    if kind not in KINDS:
        raise InputError("KIND", kind, f"must be one of {', '.join(KINDS)}")
    return (template_dir("cases") / f"{kind}.toml").read_text(encoding="utf-8")


def case_id(path: Path) -> str | None:
    """A case id (``[a-z0-9._-]+``) made from a file name, or None when nothing usable is left."""
    stem = re.sub(r"[^a-z0-9._-]+", "-", path.stem.lower()).strip("-._")
    return stem or None


@app.command("new")
def new(
    kind: str = typer.Argument(..., metavar="KIND", help="Model kind: " + " | ".join(KINDS) + "."),
    out: Path = typer.Option(..., "--out", metavar="FILE", help="Case file to write (TOML)."),
    force: bool = typer.Option(False, "--force", help="Overwrite FILE if it exists."),
) -> None:
    """Write a commented template case of a model kind to FILE; edit the values, then run it.

    Every key is commented with its meaning and unit; the values are illustrative and make a valid
    case. The case id is taken from FILE's name.

    Example: designcalc new sdof-step --out my-rig.toml"""
    from ..files.outputs import atomic_write_text

    text = template_text(kind)
    if out.exists() and not force:
        raise InputError("--out", str(out), "exists; choose another file or add --force to overwrite it")
    if out.exists() and not out.is_file():
        raise InputError("--out", str(out), "must be a file (it exists as a directory)")
    new_id = case_id(out)
    if new_id is not None:
        text = re.sub(r'^id = "[^"]*"', f'id = "{new_id}"', text, count=1, flags=re.MULTILINE)
    try:
        atomic_write_text(out, text)
    except OSError as exc:
        raise InputError("--out", str(out), f"cannot be written ({exc.strerror or exc})") from None
    typer.echo(f"{out}: {kind} template case; edit it, then run: designcalc {KINDS[kind]} {out} --out DIR")
