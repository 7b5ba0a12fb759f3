"""``designcalc runup CASE.toml --out DIR``: start-up transient, envelope, Emax/Ωp and formula.

Writes ``DIR/runup.json`` (Emax, Omega_p, Emax_formula, Omega_p_formula, formula_error, warnings,
…) and ``DIR/timeseries.csv`` (t, theta, envelope, frequency), both atomically.
"""

from __future__ import annotations

from pathlib import Path

import typer

from ..casefile import load_case
from ..errors import InputError
from ..io import prepare_output_dir, write_csv, write_json
from . import app

OUTPUTS = ("runup.json", "timeseries.csv")


@app.command()
def runup(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Run-up case file (model = 'runup-sdof')."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
    method: str = typer.Option("fast", "--method", help="Integrator: fast (RK4, located events) | reference (adaptive DOP853)."),
) -> None:
    """Run-up/run-down transient: writes runup.json and timeseries.csv to --out."""
    from .. import __version__
    from ..runup.analysis import analyse_runup
    from ..runup.model import RunupParams

    if method not in ("fast", "reference"):
        raise InputError("--method", method, "must be fast or reference")
    case = load_case(case_file)
    if not isinstance(case.model, RunupParams):
        raise InputError("case.model", case.info.model, "the runup verb needs model = 'runup-sdof'")
    out_dir = prepare_output_dir(out, [case_file], OUTPUTS)
    an = analyse_runup(case.model, method=method)
    doc = {"case_id": case.id, "model": case.info.model, "designcalc_version": __version__,
           "case_sha256": case.sha256}
    doc.update(an.to_dict())
    write_csv(out_dir / "timeseries.csv", an.result.to_dataframe())
    write_json(out_dir / "runup.json", doc)
    for w in an.warnings:
        typer.echo(f"warning: {w}", err=True)
    typer.echo(f"{case.id}: Emax = {an.result.Emax:.4g} at Omega_p = {an.result.Omega_p:.4g}; "
               f"formula {an.estimate.Emax:.4g} at {an.estimate.Omega_p:.4g} "
               f"({100 * an.formula_error:+.1f} %); nonlinear slow flow {an.slowflow.Emax:.4g} "
               f"at {an.slowflow.Omega_p:.4g} -> {out_dir}")
