"""``designcalc report CASE.toml --out DIR``: the design report of a case (HTML and PDF)."""

from __future__ import annotations

from pathlib import Path

import typer

from ..casefile import load_case
from ..io import prepare_output_dir
from . import app


@app.command()
def report(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Case file (TOML)."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
) -> None:
    """Design report of a case: writes report.html (self-contained, offline) and report.pdf to --out."""
    from ..report import REPORT_FILES, write_report

    case = load_case(case_file)
    out_dir = prepare_output_dir(out, [case_file], REPORT_FILES)
    html, pdf = write_report(case, out_dir)
    typer.echo(f"{case.id}: {html} ({html.stat().st_size // 1024} KiB), {pdf} ({pdf.stat().st_size // 1024} KiB)")
