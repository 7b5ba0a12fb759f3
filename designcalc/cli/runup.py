"""``designcalc runup CASE.toml --out DIR``: start-up transient, envelope, Emax/Ωp and formula.

Writes ``DIR/runup.json`` (Emax, Omega_p, Emax_formula, Omega_p_formula, formula_error, warnings,
…) and ``DIR/timeseries.csv`` (t, theta, envelope, frequency), both atomically. A ``runup-sdof``
case is the dimensionless model; a ``chain`` start-up case (a driven flywheel with a firing order
driving a clutch damper) is analysed in engineering units through Li 2015, Eq. 7
(:mod:`designcalc.runup.startup`; ``docs/runup.md`` §9).
"""

from __future__ import annotations

from pathlib import Path

import typer

from . import ProgressBar, app, headline

OUTPUTS = ("runup.json", "timeseries.csv")


@app.command()
def runup(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Run-up case file: model = 'runup-sdof' "
                                     "(dimensionless), or a 'chain' start-up (a driven flywheel with a firing order)."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
    method: str = typer.Option("fast", "--method", help="Integrator: fast (RK4, located events; a chain: its "
                               "[simulation] solver) | reference (adaptive DOP853)."),
) -> None:
    """Run-up/run-down transient: writes runup.json and timeseries.csv to --out.

    Example: designcalc runup cases/li2015-fig7-th005.toml --out out/li2015-fig7-th005
    (an engine start-up in engineering units: designcalc runup cases/li2015-startup-measured.toml --out out/s)"""
    from ..app import load_case, run
    from ..app.analyses import ANALYSES
    from ..errors import InputError
    from ..files.outputs import csv_text, json_text, prepare_output_dir, write_texts

    if method not in ("fast", "reference"):
        raise InputError("--method", method, "must be fast or reference")
    case = load_case(case_file)
    if case.info.model not in ("runup-sdof", "chain"):
        raise InputError("case.model", case.info.model, "the runup verb needs model = 'runup-sdof', or a 'chain' "
                         "start-up (a driven flywheel with a firing order driving a clutch damper)")
    if (refused := ANALYSES["runup"].refusal(case)) is not None:
        raise refused  # before the output directory is touched
    out_dir = prepare_output_dir(out, [case_file], OUTPUTS)
    with ProgressBar("runup", "run"):  # a first run-up compiles its kernels: a line every few seconds
        result = run(case, "runup", method=method)
    write_texts(out_dir, {"timeseries.csv": csv_text(result.to_dataframe(), result.CSV_OUTPUTS["timeseries"]),
                          "runup.json": json_text(result.metrics, result.OUTPUT)})
    for w in result.warnings:
        typer.echo(f"warning: {w}", err=True)
    typer.echo(f"{case.id}: {result.summary()} -> {out_dir}")
    headline.echo(headline.runup(result))
