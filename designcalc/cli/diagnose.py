"""``designcalc diagnose CASE.toml --measured FILE.csv [FILE2.csv ...] --out DIR``, or
``designcalc diagnose CASE.toml --measured-metrics METRICS.toml --out DIR`` (published metrics,
:mod:`designcalc.diagnosis.published`).

The measured files may be CSV, ASAM MDF (``.mf4``) or NI TDMS (``.tdms``); ``--channel
omega=ArmVelocity`` (repeatable) reads a recognised column from a channel of another name.

Writes ``DIR/diagnosis.json``, ``DIR/diagnosis.html`` and, when a cause is named,
``DIR/extended_case.toml`` (see ``docs/diagnosis.md``). Bad input exits 2 with the field named.
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from ..errors import InputError
from . import ProgressBar, app, headline

OUTPUTS = ("diagnosis.json", "diagnosis.html", "extended_case.toml")


@app.command()
def diagnose(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Nominal case file (TOML, model sdof-step or chain)."),
    more: Optional[List[Path]] = typer.Argument(None, metavar="[FILE2.csv ...]",
                                                help="Further measured runs of the same rig."),
    measured: Optional[List[Path]] = typer.Option(None, "--measured",
                                                  help="Measured run (CSV, MDF .mf4, TDMS .tdms); more may follow."),
    measured_metrics: Optional[Path] = typer.Option(None, "--measured-metrics", metavar="METRICS.toml",
                                                    help="Published metrics (a value and sigma per target, "
                                                         "held_out = true for the predicted ones) instead of "
                                                         "records; see docs/fit.md."),
    seed: int = typer.Option(0, "--seed", help="Seed of the search (--measured-metrics)."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
    signal: str = typer.Option("auto", "--signal", help="Fit signal: auto | omega | theta | alpha."),
    holdout: str = typer.Option("auto", "--holdout", help="Held-out protocol: auto | window | runs."),
    train_fraction: float = typer.Option(0.6, "--train-fraction", help="Share of the active record fitted (window protocol)."),
    starts: int = typer.Option(2, "--starts", help="Least-squares starts per candidate."),
    vibrometer: Optional[str] = typer.Option(None, "--vibrometer",
                                             help="Rig geometry for a raw u_dot column: 'L_uo,phi_o,phi_f[,theta_f]'."),
    inertia: Optional[str] = typer.Option(None, "--inertia",
                                          help="Chain case: the measured inertia (default: the one carrying the "
                                               "applied torque)."),
    channel: Optional[List[str]] = typer.Option(None, "--channel", metavar="NAME=CHANNEL",
                                                help="Read the recognised column NAME (t, theta, omega, alpha, "
                                                     "torque, u_dot) from the file's CHANNEL, e.g. "
                                                     "omega=ArmVelocity; repeatable."),
    per_record: bool = typer.Option(True, "--per-record/--no-per-record",
                                    help="With several records, also diagnose each record alone and say "
                                         "whether it agrees with the joint diagnosis (per_record)."),
    jobs: Optional[int] = typer.Option(None, "--jobs",
                                       help="Local processes diagnosing the records alone (default: one per "
                                            "record up to the CPU count; 1, serial, on 2 CPUs or fewer and "
                                            "for a chain case)."),
    dask_scheduler: Optional[str] = typer.Option(None, "--dask-scheduler", metavar="ADDRESS",
                                                 help="Diagnose the records alone on this dask.distributed "
                                                      "scheduler instead."),
) -> None:
    """Diagnose what the case's model gets wrong about measured runs, name the cause, extend it.

    Example: designcalc diagnose cases/krak2016-table4.toml --measured-metrics cases/krak2016-table4-measured.toml --out out/diagnose-table4"""
    from ..app import load_case
    from ..app.diagnose import diagnose_case, diagnosis_model, read_runs, record_jobs, record_line, vibrometer_geometry
    from ..files.outputs import atomic_write_text, json_text, prepare_output_dir, remove_stale
    from ..files.measured import parse_channel_options
    from ..report.diagnosis_page import render_html

    if signal not in ("auto", "omega", "theta", "alpha"):
        raise InputError("--signal", signal, "must be auto, omega, theta or alpha")
    if holdout not in ("auto", "window", "runs"):
        raise InputError("--holdout", holdout, "must be auto, window or runs")
    if not 0.2 <= train_fraction <= 0.9:
        raise InputError("--train-fraction", train_fraction, "must be between 0.2 and 0.9")
    if not 1 <= starts <= 10:
        raise InputError("--starts", starts, "must be between 1 and 10")
    if jobs is not None and jobs < 1:
        raise InputError("--jobs", jobs, "must be >= 1")
    if measured_metrics is not None:
        if jobs is not None or dask_scheduler:
            raise InputError("--jobs" if jobs is not None else "--dask-scheduler", jobs or dask_scheduler,
                             "applies to measured records (--measured), not to published metrics")
        if measured or more:
            raise InputError("--measured-metrics", str(measured_metrics), "give either measured records "
                                                                          "(--measured) or published metrics, not both")
        return _diagnose_metrics(case_file, measured_metrics, out, seed)
    if not measured:
        raise InputError("--measured", None, "give measured records (--measured FILE ...) or published metrics "
                                             "(--measured-metrics METRICS.toml)")
    channels = parse_channel_options(channel)
    files = list(measured) + list(more or [])
    case = load_case(case_file)
    model = diagnosis_model(case, inertia)
    geometry = vibrometer_geometry(vibrometer, model)
    runs = read_runs(case, files, geometry, inertia, channels)  # refused before the output directory is touched
    out_dir = prepare_output_dir(out, [case_file, *files], OUTPUTS)
    from ..sweep import run_tasks

    bar = ProgressBar("diagnose", "fit")  # the joint fits, then the records alone
    records = ProgressBar("diagnose records", "record")

    def record_progress(done: int, total: int, label: str | None) -> None:
        bar.close()  # the joint diagnosis is done
        records(done, total, label)

    try:
        d = diagnose_case(case, files, signal=signal, holdout=holdout, train_fraction=train_fraction,
                          starts=starts, geometry=geometry, runs=runs, inertia=inertia, progress=bar,
                          per_record=per_record, jobs=jobs if jobs is not None else record_jobs(model, len(files)),
                          dask_scheduler=dask_scheduler, executor=run_tasks, record_progress=record_progress)
    finally:
        bar.close()
        records.close()
    html = render_html(d)  # rendered before anything is written: the outputs never contradict each other
    diagnosis_json = json_text(d.document, "diagnosis")
    ext = out_dir / "extended_case.toml"
    if d.extended_case is not None:
        atomic_write_text(ext, d.extended_case)
    else:  # a stale file from an earlier run would contradict cause = none
        remove_stale(ext)
    atomic_write_text(out_dir / "diagnosis.json", diagnosis_json)
    atomic_write_text(out_dir / "diagnosis.html", html)
    doc = d.document
    for w in doc["warnings"]:
        typer.echo(f"warning: {w}", err=True)
    found = ", ".join(e["term"] + (f"[{e['stage']}]" if "stage" in e else "") for e in doc["extension"])
    typer.echo(f"{case.id}: cause = {doc['cause']}, verdict = {doc['verdict']}"
               + (f" (data-driven extra torque: {found})" if found else "")
               + f", gain = {doc['gain']:.2f}, noise = {doc['noise']['level']:.3g} {doc['noise']['unit']} -> {out_dir}")
    for entry in doc.get("per_record", []):
        typer.echo(f"  {record_line(entry)}")
    headline.echo(headline.diagnose(doc))


def _diagnose_metrics(case_file: Path, metrics_file: Path, out: Path, seed: int) -> None:
    from ..app import load_case
    from ..app.diagnose import diagnose_metrics_case, read_metrics_file
    from ..files.outputs import atomic_write_text, json_text, prepare_output_dir, remove_stale
    from ..report import metrics_diagnosis_page

    if not 0 <= seed < 2**32:
        raise InputError("--seed", seed, "must be an integer in 0..2**32-1")
    case = load_case(case_file)
    spec = read_metrics_file(case, metrics_file)  # refused before the output directory is touched
    out_dir = prepare_output_dir(out, [case_file, metrics_file], OUTPUTS)
    bar = ProgressBar("diagnose", "fit")
    try:
        d = diagnose_metrics_case(case, metrics_file, seed=seed, spec=spec, progress=bar)
    finally:
        bar.close()
    html = metrics_diagnosis_page(d)
    diagnosis_json = json_text(d.document, "diagnosis-metrics")
    ext = out_dir / "extended_case.toml"
    if d.extended_case is not None:
        atomic_write_text(ext, d.extended_case)
    else:
        remove_stale(ext)
    atomic_write_text(out_dir / "diagnosis.json", diagnosis_json)
    atomic_write_text(out_dir / "diagnosis.html", html)
    doc = d.document
    typer.echo(f"{case.id}: causes = {' + '.join(doc['causes']) or 'none'}, gain = {doc['gain']:.2f} on the "
               f"held-out metrics, verdict = {doc['verdict']} -> {out_dir}")
    headline.echo(headline.diagnose_metrics(doc))
