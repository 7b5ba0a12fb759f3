"""``designcalc uncertainty CASE.toml --tolerance PATH=DIST ... --samples N --out DIR``: the
distribution of every metric over manufacturing tolerances."""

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
def uncertainty(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Base case file (TOML)."),
    tolerance: List[str] = typer.Option(..., "--tolerance", metavar="PATH=DIST",
                                        help="Distribution of the value at PATH: normal:MEAN:SD, relative-normal:SD%, "
                                             "uniform:LOW:HIGH or triangular:LOW:MODE:HIGH (values bare SI or with "
                                             "a unit). Repeat for each toleranced value."),
    samples: int = typer.Option(..., "--samples", metavar="N",
                                help="Samples (with --sensitivity sobol: base samples, N*(D+2) runs; a power of 2)."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing; a study there is resumed)."),
    seed: int = typer.Option(0, "--seed", metavar="S", help="Seed of the sample design (same seed, same samples)."),
    sampling: str = typer.Option("lhs", "--sampling", metavar="lhs|sobol",
                                 help="Latin hypercube (any N) or scrambled Sobol' (N a power of 2)."),
    sensitivity: str = typer.Option("rank", "--sensitivity", metavar="rank|sobol",
                                    help="rank: Spearman rank correlations; sobol: Sobol' indices on the Saltelli design."),
    limit: List[str] = typer.Option([], "--limit", metavar="METRIC>VALUE",
                                    help="Report the probability of METRIC > VALUE (or >=, <, <=). Repeatable."),
    jobs: int = typer.Option(None, "--jobs", help="Local worker processes (default: CPU count; 1 = serial)."),
    dask_scheduler: str = typer.Option(None, "--dask-scheduler", metavar="ADDRESS",
                                       help="Run the samples on this dask.distributed scheduler instead."),
    max_points: int = typer.Option(100_000, "--max-points", metavar="N",
                                   help="Refuse a study of more runs (at most 1,000,000)."),
) -> None:
    """Tolerances as distributions of every metric: writes samples.csv, samples.parquet and summary.json to --out.

    Example: designcalc uncertainty cases/krak2016-single.toml --tolerance damper.hysteresis_scale=relative-normal:20% --samples 256 --limit "t_ss_ni>12" --out out/uq"""
    from ..sweep import MAX_POINTS
    from ..uncertainty import OUTPUTS, parse_limit, parse_tolerance, run_uncertainty

    if jobs is not None and jobs < 1:
        raise InputError("--jobs", jobs, "must be >= 1")
    if not 1 <= max_points <= MAX_POINTS:
        raise InputError("--max-points", max_points, f"must be between 1 and {MAX_POINTS:,}")
    if samples < 1:
        raise InputError("--samples", samples, "must be an integer >= 1")
    if samples > MAX_POINTS:
        raise InputError("--samples", samples, f"must be at most {MAX_POINTS:,}")
    if seed < 0:
        raise InputError("--seed", seed, "must be an integer >= 0")
    tolerances = [parse_tolerance(t) for t in tolerance]
    limits = [parse_limit(x) for x in limit]
    case = load_case(case_file)
    out_dir = prepare_output_dir(out, [case_file], OUTPUTS, locked=True)
    try:
        s = run_uncertainty(case, tolerances, out_dir, samples, seed=seed, sampling=sampling,
                            sensitivity=sensitivity, limits=limits, jobs=jobs, dask_scheduler=dask_scheduler,
                            command="designcalc " + " ".join(sys.argv[1:]), max_points=max_points)
    except KeyboardInterrupt:
        typer.echo(f"designcalc: interrupted; finished samples are kept in {out_dir}/samples.points.jsonl; "
                   "run the same command again to resume", err=True)
        raise SystemExit(130) from None
    for t in s.tolerances:
        tr = t.truncation
        if tr is not None and "validity" in (tr.low_reason, tr.high_reason):
            unit = "" if t.unit in ("", "-") else f" {t.unit}"
            bounds = " and ".join(f"{'below' if side == 'low' else 'above'} {getattr(tr, side):.6g}{unit}"
                                  for side in ("low", "high") if getattr(tr, f"{side}_reason") == "validity")
            typer.echo(f"note: {t.spec}: truncated where the case is invalid ({bounds}), "
                       f"{100 * tr.mass:.3g} % of the normal's mass")
    typer.echo(f"{case.id}: {s.n_rows} runs ({s.n_from_disk} from disk, {s.n_computed} computed, "
               f"{s.n_failed} failed) -> {s.csv}, {s.parquet}, {s.summary}")
    import json

    headline.echo(headline.uncertainty(json.loads(s.summary.read_text(encoding="utf-8"))))
