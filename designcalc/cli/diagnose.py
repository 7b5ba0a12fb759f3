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
from .records import RecordOptions, record_options

OUTPUTS = ("diagnosis.json", "diagnosis.html", "extended_case.toml")


@app.command()
@record_options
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
    records: RecordOptions = None,  # every record option (--signal ... --dask-scheduler): cli/records.py
) -> None:
    """Diagnose what the case's model gets wrong about measured runs, name the cause, extend it.

    Example: designcalc diagnose cases/krak2016-table4.toml --measured-metrics cases/krak2016-table4-measured.toml --out out/diagnose-table4"""
    from ..app import load_case
    from ..app.diagnose import diagnose_case, record_line
    from ..files.outputs import atomic_write_text, json_text, prepare_output_dir, remove_stale
    from ..report.diagnosis_page import render_html

    records.check()
    if measured_metrics is not None:
        if records.jobs is not None or records.dask_scheduler:
            raise InputError("--jobs" if records.jobs is not None else "--dask-scheduler",
                             records.jobs or records.dask_scheduler,
                             "applies to measured records (--measured), not to published metrics")
        if measured or more:
            raise InputError("--measured-metrics", str(measured_metrics), "give either measured records "
                                                                          "(--measured) or published metrics, not both")
        return _diagnose_metrics(case_file, measured_metrics, out, seed)
    if not measured:
        raise InputError("--measured", None, "give measured records (--measured FILE ...) or published metrics "
                                             "(--measured-metrics METRICS.toml)")
    files = list(measured) + list(more or [])
    case = load_case(case_file)
    _, options = records.read(case, files)  # the runs are read and refused before the output directory is touched
    out_dir = prepare_output_dir(out, [case_file, *files], OUTPUTS)
    bar = ProgressBar("diagnose", "fit")  # the joint fits, then the records alone
    record_bar = ProgressBar("diagnose records", "record")

    def record_progress(done: int, total: int, label: str | None) -> None:
        bar.close()  # the joint diagnosis is done
        record_bar(done, total, label)

    try:
        d = diagnose_case(case, files, progress=bar, record_progress=record_progress, **options)
    finally:
        bar.close()
        record_bar.close()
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
