"""``designcalc sweep CASE.toml --vary PATH=START:STOP:N [--vary ...] --out DIR``: parametric sweep."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import List

import typer

from ..app import load_case
from ..errors import InputError
from ..files.outputs import prepare_output_dir
from . import app, headline


@app.command()
def sweep(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Base case file (TOML)."),
    vary: List[str] = typer.Option(..., "--vary", metavar="PATH=START:STOP:N",
                                   help="Vary the value at dotted PATH over N evenly spaced values "
                                        "(START/STOP bare SI numbers or with a unit). Repeat for a full grid."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing; a sweep there is resumed)."),
    jobs: int = typer.Option(None, "--jobs", help="Local worker processes (default: CPU count; 1 = serial)."),
    dask_scheduler: str = typer.Option(None, "--dask-scheduler", metavar="ADDRESS",
                                       help="Run the points on this dask.distributed scheduler instead."),
    max_points: int = typer.Option(100_000, "--max-points", metavar="N",
                                   help="Refuse a grid of more points (at most 1,000,000)."),
) -> None:
    """Sweep a case over a grid of values: writes sweep.xlsx and sweep.csv (one row per point) to --out.

    Example: designcalc sweep cases/krak2016-single.toml --vary damper.hysteresis_scale=0.5:2:7 --out out/sweep-friction"""
    from ..sweep import OUTPUTS, parse_vary, run_sweep

    if jobs is not None and jobs < 1:
        raise InputError("--jobs", jobs, "must be >= 1")
    if not 1 <= max_points <= 1_000_000:
        raise InputError("--max-points", max_points, "must be between 1 and 1,000,000")
    varies = [parse_vary(v) for v in vary]
    case = load_case(case_file)
    out_dir = prepare_output_dir(out, [case_file], OUTPUTS, locked=True)
    try:
        summary = run_sweep(case, varies, out_dir, jobs=jobs, dask_scheduler=dask_scheduler,
                            command="designcalc " + " ".join(sys.argv[1:]), max_points=max_points)
    except KeyboardInterrupt:
        typer.echo(f"designcalc: interrupted; finished points are kept in {out_dir}/sweep.points.jsonl; "
                   "run the same command again to resume", err=True)
        raise SystemExit(130) from None
    typer.echo(f"{case.id}: {summary.n_points} points ({summary.n_from_disk} from disk, "
               f"{summary.n_computed} computed, {summary.n_failed} failed) -> {summary.xlsx}, {summary.csv}")
    headline.echo(headline.sweep(summary))
