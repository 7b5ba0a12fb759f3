"""``designcalc modal CASE.toml --out DIR``: linearized modes per clutch-damper stage -> modal.json."""

from __future__ import annotations

from pathlib import Path

import typer

from ..casefile import load_case
from ..io import prepare_output_dir, write_json
from . import app

OUTPUTS = ("modal.json",)


@app.command()
def modal(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Case file (TOML): chain or sdof-step."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
) -> None:
    """Modal analysis per clutch-damper stage (drive and coast, backlash closed): writes modal.json."""
    from ..chain.modal import modal_json

    case = load_case(case_file)
    out_dir = prepare_output_dir(out, [case_file], OUTPUTS)
    doc = modal_json(case)
    write_json(out_dir / "modal.json", doc)
    lines = []
    for s in doc["states"]:
        fs = ", ".join(f"{f:.4g}" for f in s["frequencies_hz"])
        lines.append(f"  {s['label']}: {fs} Hz")
    typer.echo(f"{case.id}: {len(doc['states'])} states -> {out_dir / 'modal.json'}\n" + "\n".join(lines))
