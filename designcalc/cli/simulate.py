"""``designcalc simulate CASE.toml --out DIR``: time series, events and metrics of a case."""

from __future__ import annotations

from pathlib import Path

import typer

from . import app

OUTPUTS = ("timeseries.csv", "metrics.json", "events.csv")


@app.command()
def simulate(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Case file (TOML)."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
    method: str = typer.Option(None, "--method", help="Override [simulation] solver: exact | reference | regularized."),
) -> None:
    """Simulate a case: writes timeseries.csv, metrics.json and events.csv to --out."""
    from ..app import load_case, run
    from ..files.outputs import prepare_output_dir, write_csv, write_json

    case = load_case(case_file)
    out_dir = prepare_output_dir(out, [case_file], OUTPUTS)
    result = run(case, "simulate", method=method)
    write_csv(out_dir / "timeseries.csv", result.to_dataframe())
    write_csv(out_dir / "events.csv", result.events_dataframe())
    write_json(out_dir / "metrics.json", result.metrics)
    typer.echo(f"{case.id}: {result.summary()} -> {out_dir}")
