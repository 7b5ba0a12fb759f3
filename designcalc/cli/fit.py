"""``designcalc fit CASE.toml --targets TARGETS.toml --out DIR``: fit parameters to metric targets.

Writes ``DIR/fit.json`` (parameters with standard errors and correlations, each target's achieved
value, residual in σ and ``met``, the status and, for limits that cannot all be met, the conflicts)
and ``DIR/fitted_case.toml`` (runs with ``simulate`` and ``report``; ``report --fit DIR`` adds the
fit section). Exit code 0 when every limit is met (status ``met``, or ``not_met`` when a value
target is outside its tolerance: a result, printed and in ``fit.json``); when a limit cannot be met
(status ``infeasible``) the outputs are written and the command exits 2 naming the limit and the
conflict, like ``designcalc size`` for requirements that cannot all be met. Bad input exits 2 with
the field named.
"""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import InputError
from . import ProgressBar, app, headline


@app.command()
def fit(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Case file (TOML)."),
    targets: Path = typer.Option(..., "--targets", metavar="TARGETS.toml",
                                 help="Free parameters (path, lower, upper, scale) and target metrics "
                                      "(value and sigma, or min/max); see docs/fit.md."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the search (the same seed gives the same fit)."),
    jobs: int = typer.Option(1, "--jobs", help="Local worker processes (default 1: serial; more pay off when "
                                                "one evaluation takes more than ~50 ms)."),
    dask_scheduler: str = typer.Option(None, "--dask-scheduler", metavar="ADDRESS",
                                       help="Evaluate on this dask.distributed scheduler instead."),
) -> None:
    """Fit case parameters to metric targets (model correlation) or to limits (design to targets).

    Example: designcalc fit cases/krak2016-table4.toml --targets cases/krak2016-table4-predicted.toml --out out/fit-table4"""
    from ..app import load_case
    from ..files.outputs import atomic_write_text, json_text, prepare_output_dir
    from ..fit import OUTPUTS, fit_file, load_targets

    if jobs is not None and jobs < 1:
        raise InputError("--jobs", jobs, "must be >= 1")
    if not 0 <= seed < 2**32:
        raise InputError("--seed", seed, "must be an integer in 0..2**32-1")
    case = load_case(case_file)
    spec = load_targets(case, targets)  # refused before the output directory is touched
    out_dir = prepare_output_dir(out, [case_file, targets], OUTPUTS)
    bar = ProgressBar("fit", "generation")
    try:
        result = fit_file(case, targets, seed=seed, jobs=jobs, dask_scheduler=dask_scheduler, spec=spec,
                          progress=lambda k, best: bar(k, spec.generations, f"objective {best:.3g}"))
    finally:
        bar.close()
    fit_json = json_text(result.document, "fit")
    atomic_write_text(out_dir / "fitted_case.toml", result.fitted_case)
    atomic_write_text(out_dir / "fit.json", fit_json)
    doc = result.document
    fitted = [t for t in doc["targets"].values() if not t["held_out"]]
    held_out = [t for t in doc["targets"].values() if t["held_out"]]
    typer.echo(f"{case.id}: status = {doc['status']}, {sum(t['met'] for t in fitted)} of {len(fitted)} targets met, "
               f"chi2 = {doc['chi2']:.3g}, {doc['convergence']['evaluations']} evaluations -> {out_dir}")
    if held_out:  # the check on targets the fit did not see
        typer.echo(f"held out (predicted, not fitted): {sum(t['met'] for t in held_out)} of {len(held_out)} met, "
                   f"chi2 = {doc['chi2_held_out']:.3g}")
    headline.echo(headline.fit(doc))
    if doc["status"] == "infeasible":  # like 'size': the outputs are written, the limits are refused
        t = next(t for t in result.result.spec.targets if t.is_limit and not doc["targets"][t.name]["met"])
        key = "max" if t.maximum is not None else "min"
        message = "; ".join(c["message"] for c in doc["conflicts"]) or f"{t.name} is not met"
        raise InputError(f"target[{t.position}].{key}", t.raw.get(key),
                         f"the limits cannot all be met: {message} (details in {out_dir / 'fit.json'})", str(targets))
