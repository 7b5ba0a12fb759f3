"""``designcalc simulate CASE.toml --out DIR``: time series, events and metrics of a case."""

from __future__ import annotations

from pathlib import Path

import typer

from ..casefile import load_case
from ..errors import InputError
from ..io import prepare_output_dir, write_csv, write_json
from . import app

OUTPUTS = ("timeseries.csv", "metrics.json", "events.csv")


def simulate_case(case, method: str | None = None):
    """Run the simulation a case describes; returns the result object."""
    from ..sdof import SdofStepModel
    from ..step_response import run_step_response

    if isinstance(case.model, SdofStepModel):
        sim = case.validated.simulation
        return run_step_response(case.model, sim.duration, sim.sample_period, method or sim.solver,
                                 sim.displacement_regularization, sim.velocity_regularization)
    from ..chain.model import ChainModel

    if isinstance(case.model, ChainModel):
        from ..casefile.chain import run_chain

        return run_chain(case, method)
    raise InputError("case.model", case.info.model, "this model kind cannot be simulated with 'simulate'")


def metrics_json(case, result) -> dict:
    """The ``metrics.json`` document of a step response."""
    from .. import __version__

    doc = {"case_id": case.id, "model": case.info.model, "method": result.method,
           "designcalc_version": __version__, "case_sha256": case.sha256}
    doc.update(result.metrics.to_dict())
    doc["stick_intervals"] = result.stick_intervals
    doc["n_events"] = len(result.events)
    return doc


@app.command()
def simulate(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Case file (TOML)."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
    method: str = typer.Option(None, "--method", help="Override [simulation] solver: exact | reference | regularized."),
) -> None:
    """Simulate a case: writes timeseries.csv, metrics.json and events.csv to --out."""
    if method is not None and method not in ("exact", "reference", "regularized"):
        raise InputError("--method", method, "must be exact, reference or regularized")
    case = load_case(case_file)
    out_dir = prepare_output_dir(out, [case_file], OUTPUTS)
    result = simulate_case(case, method)
    write_csv(out_dir / "timeseries.csv", result.to_dataframe())
    write_csv(out_dir / "events.csv", result.events_dataframe())
    write_json(out_dir / "metrics.json", metrics_json(case, result))
    if hasattr(result, "summary"):  # chain cases describe themselves
        typer.echo(f"{case.id}: {result.summary()} -> {out_dir}")
        return
    m = result.metrics
    typer.echo(f"{case.id}: {len(result.t)} samples, {len(result.events)} events, "
               f"tau_n = {m.natural_period * 1e3:.2f} ms, theta_bar_o = {m.theta_bar_initial:.2f}, "
               f"t(DS->SS) = {_fmt(m.t_ds_ss)}, t(SS->NI) = {_fmt(m.t_ss_ni)} -> {out_dir}")


def _fmt(x):
    return "none" if x is None else f"{x:.2f}"
