"""``designcalc new KIND --out FILE``: write a commented template case of a model kind.

The templates are package data (``designcalc/cli/templates/KIND.toml``): every key is commented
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
    from importlib.resources import files

    if kind not in KINDS:
        raise InputError("KIND", kind, f"must be one of {', '.join(KINDS)}")
    return (files(__package__) / "templates" / f"{kind}.toml").read_text(encoding="utf-8")


def case_id(path: Path) -> str | None:
    """A case id (``[a-z0-9._-]+``) made from a file name, or None when nothing usable is left."""
    stem = re.sub(r"[^a-z0-9._-]+", "-", path.stem.lower()).strip("-._")
    return stem or None


def _kind_of(path: Path) -> str:
    """What a path that is not a regular file is, in words (``a character device``)."""
    import stat

    mode = path.stat().st_mode
    for test, name in ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISFIFO, "a named pipe"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "a special file"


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
    if out.is_dir():
        raise InputError("--out", str(out), "must be a file (it exists as a directory)")
    if out.exists() and not out.is_file():  # a device, a pipe, a socket: never replaced by a file
        raise InputError("--out", str(out), f"cannot be written: it is {_kind_of(out)}, not a regular file; "
                                            "choose a file path")
    if out.exists() and not force:
        raise InputError("--out", str(out), "exists; choose another file or add --force to overwrite it")
    new_id = case_id(out)
    if new_id is not None:
        text = re.sub(r'^id = "[^"]*"', f'id = "{new_id}"', text, count=1, flags=re.MULTILINE)
    try:
        atomic_write_text(out, text)
    except OSError as exc:
        raise InputError("--out", str(out), f"cannot be written ({exc.strerror or exc})") from None
    typer.echo(f"{out}: {kind} template case; edit it, then run: designcalc {KINDS[kind]} {out} --out DIR")
