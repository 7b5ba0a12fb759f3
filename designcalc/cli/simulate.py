"""``designcalc simulate CASE.toml --out DIR``: time series, events and metrics of a case.

``--method`` overrides the case's ``[simulation] solver``; the values depend on the model kind:

* ``sdof-step``: ``exact`` (piecewise closed-form solution), ``reference`` (event-located ODE
  integration) or ``regularized`` (Krak 2016, Eq. 19);
* ``chain``: ``exact`` (the matrix-exponential fast path, ``solver = "expm"``: exact between
  events, no energy balance, inputs polynomial in time only: refused for a driven inertia with a
  firing fluctuation) or ``reference`` (event-located DOP853 with the energy balance).

A value that does not apply to the case's kind is refused (exit 2, ``--method`` named) before the
output directory is touched.
"""

from __future__ import annotations

from pathlib import Path

import typer

from . import ProgressBar, app, headline

OUTPUTS = ("timeseries.csv", "metrics.json", "events.csv")

@app.command()
def simulate(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Case file (TOML): sdof-step or chain."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
    method: str = typer.Option(None, "--method",
                               help="Override the case's simulation.solver. sdof-step: exact (closed form) | reference "
                                    "(event-located ODE) | regularized (Krak Eq. 19). chain: exact "
                                    "(matrix-exponential fast path, no energy balance, no firing "
                                    "fluctuation) | reference (event-located DOP853 with energy balance)."),
) -> None:
    """Simulate a case: writes timeseries.csv, metrics.json and events.csv to --out.

    Example: designcalc simulate cases/krak2016-single.toml --out out/krak2016-single"""
    from ..app import load_case, run
    from ..app.analyses import check_method
    from ..files.outputs import csv_text, json_text, prepare_output_dir, write_texts

    case = load_case(case_file)
    check_method(case, method)  # refused before the output directory is touched
    out_dir = prepare_output_dir(out, [case_file], OUTPUTS)
    with ProgressBar("simulate", "run"):  # a line every few seconds off a terminal
        result = run(case, "simulate", method=method)
    write_texts(out_dir, {
        "timeseries.csv": csv_text(result.to_dataframe(), result.CSV_OUTPUTS["timeseries"]),
        "events.csv": csv_text(result.events_dataframe(), result.CSV_OUTPUTS["events"]),
        "metrics.json": json_text(result.metrics, result.OUTPUT)})
    if case.info.model == "chain" and method == "exact":
        typer.echo("note: --method exact on a chain is the matrix-exponential fast path: no energy balance "
                   "(energy_* metrics are null); --method reference keeps it", err=True)
    typer.echo(f"{case.id}: {result.summary()} -> {out_dir}")
    headline.echo(headline.simulate(result))
