"""``designcalc modal CASE.toml --out DIR``: linearized modes per clutch-damper stage -> modal.json."""

from __future__ import annotations

from pathlib import Path

import typer

from . import app, headline

OUTPUTS = ("modal.json",)


@app.command()
def modal(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Case file (TOML): chain or sdof-step."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
) -> None:
    """Modal analysis per clutch-damper stage (drive and coast, backlash closed): writes modal.json.

    Example: designcalc modal cases/li2015-truck-4dof.toml --out out/li2015-truck-4dof"""
    from ..app import load_case, run
    from ..files.outputs import prepare_output_dir, write_json

    case = load_case(case_file)
    out_dir = prepare_output_dir(out, [case_file], OUTPUTS)
    result = run(case, "modal")
    write_json(out_dir / "modal.json", result.metrics, result.OUTPUT)
    typer.echo(f"{case.id}: {result.summary().splitlines()[0]} -> {out_dir / 'modal.json'}")
    headline.echo(headline.modal(result))
