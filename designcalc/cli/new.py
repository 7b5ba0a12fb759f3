"""``designcalc new KIND --out FILE [--curve stages|breakpoints] [--damper-curve per-damper|total]``:
write a commented template case of a model kind.

The templates are the repository's ``templates/cases/KIND.toml``, carried by the wheel
(:func:`designcalc.files.templates.template_dir`): every key is commented with its meaning and
unit, and the values make a valid case that loads with :func:`designcalc.app.load_case` and runs
with :func:`designcalc.app.run` in a few seconds. The case id is taken from FILE's name. FILE is
written atomically and never overwritten without ``--force``.

A kind with a clutch damper (``sdof-step``, ``chain``, ``rig-sizing``) holds the line
``# @insert dampers/NAME-{curve}.toml`` where its damper goes: ``new`` writes there the damper of
``templates/cases/dampers/NAME-stages.toml`` (the datasheet stage form, the default) or, with
``--curve breakpoints``, the same damper as breakpoint curves (``NAME-breakpoints.toml``). The
``rig-sizing`` template says whether its ``[damper]`` is one damper's curve or the total of the
rig's parallel dampers (``rig.damper_curve``, with the consequence of each), ``--damper-curve``
writes the choice, and ``new`` prints it.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Optional

import typer

from ..errors import InputError
from . import app

#: model kind -> the verb that runs it
KINDS = {"sdof-step": "simulate", "chain": "simulate", "runup-sdof": "runup", "rig-sizing": "size"}
#: the forms of a template's clutch damper (--curve): the datasheet stage form, or breakpoint curves
CURVES = ("stages", "breakpoints")
#: the readings of a rig-sizing template's [damper] (rig.damper_curve, --damper-curve)
DAMPER_CURVES = ("per-damper", "total")

_INSERT = re.compile(r"^# @insert (\S+)\n", flags=re.MULTILINE)
_DAMPER_CURVE = re.compile(r'^damper_curve = "[^"]*"', flags=re.MULTILINE)


def template_text(kind: str, curve: str = "stages") -> str:
    """The template case of a model kind, its damper (if it has one) in the form ``curve``
    (refused naming the allowed kinds and forms)."""
    from ..files.templates import template_dir

    if kind not in KINDS:
        raise InputError("KIND", kind, f"must be one of {', '.join(KINDS)}")
    if curve not in CURVES:
        raise InputError("--curve", curve, f"must be one of {', '.join(CURVES)}")
    root = template_dir("cases")
    text = (root / f"{kind}.toml").read_text(encoding="utf-8")
    return _INSERT.sub(lambda m: (root / m.group(1).replace("{curve}", curve)).read_text(encoding="utf-8"), text)


def has_damper(kind: str) -> bool:
    """True when the template of a kind holds a clutch damper (an ``# @insert`` line)."""
    from ..files.templates import template_dir

    return bool(_INSERT.search((template_dir("cases") / f"{kind}.toml").read_text(encoding="utf-8")))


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
    curve: Optional[str] = typer.Option(None, "--curve", metavar="stages|breakpoints",
                                        help="Form of the clutch damper (sdof-step, chain, rig-sizing): "
                                             "'stages', the stages of a datasheet (default), or 'breakpoints', "
                                             "the same damper as [angle, torque] curves."),
    damper_curve: Optional[str] = typer.Option(None, "--damper-curve", metavar="per-damper|total",
                                               help="rig-sizing: is [damper] one damper's curve ('per-damper', "
                                                    "the template's: the rig's parallel dampers act on the arm) "
                                                    "or the total of them ('total')? Written as "
                                                    "rig.damper_curve."),
) -> None:
    """Write a commented template case of a model kind to FILE; edit the values, then run it.

    Every key is commented with its meaning and unit; the values are illustrative and make a valid
    case. The clutch damper is written in the stage form of a datasheet (--curve breakpoints: as
    breakpoint curves). The case id is taken from FILE's name.

    Example: designcalc new sdof-step --out my-rig.toml"""
    from ..files.outputs import atomic_write_text

    if kind in KINDS and curve is not None and not has_damper(kind):
        raise InputError("--curve", curve, f"applies to the kinds with a clutch damper "
                                           f"({', '.join(k for k in KINDS if has_damper(k))}), not to {kind}")
    if damper_curve is not None:
        if damper_curve not in DAMPER_CURVES:
            raise InputError("--damper-curve", damper_curve, f"must be one of {', '.join(DAMPER_CURVES)}")
        if kind != "rig-sizing":
            raise InputError("--damper-curve", damper_curve, "applies to KIND rig-sizing (its rig.damper_curve)")
    text = template_text(kind, curve or "stages")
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
    if damper_curve is not None:
        text = _DAMPER_CURVE.sub(f'damper_curve = "{damper_curve}"', text, count=1)
    try:
        atomic_write_text(out, text)
    except OSError as exc:
        raise InputError("--out", str(out), f"cannot be written ({exc.strerror or exc})") from None
    typer.echo(f"{out}: {kind} template case; edit it, then run: designcalc {KINDS[kind]} {out} --out DIR")
    if has_damper(kind):
        typer.echo("  [damper]: " + ("the stages of a datasheet (--curve breakpoints writes breakpoint curves)"
                                     if (curve or "stages") == "stages" else
                                     "breakpoint curves (without --curve: the stages of a datasheet)"))
    if kind == "rig-sizing":
        typer.echo("  " + damper_curve_line(text))


def damper_curve_line(text: str) -> str:
    """What the ``rig.damper_curve`` of a written rig-sizing case means for the sizing."""
    import tomllib

    rig = tomllib.loads(text)["rig"]
    n = rig.get("parallel_dampers", 2)
    if rig["damper_curve"] == "per-damper":
        return (f'rig.damper_curve = "per-damper": [damper] is ONE damper\'s curve; the rig\'s {n} parallel dampers '
                f"act on the arm, {n} x its torques (if [damper] is the total of them: --damper-curve total)")
    return (f'rig.damper_curve = "total": [damper] is the curve of all {n} parallel dampers together, acting on '
            "the arm as written (if it is one damper's curve: --damper-curve per-damper)")
