"""``designcalc report CASE.toml --out DIR [--measured FILE.csv ...]``: the design report of a case
(HTML and PDF); with measured runs it includes the diagnosis section (``docs/diagnosis.md``)."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from ..errors import InputError
from . import ProgressBar, app, headline
from .records import RecordOptions, record_options


def read_fit(fit_dir: Path) -> dict:
    """The ``fit.json`` document of a ``designcalc fit`` output directory (refused with the
    ``--fit`` option named when missing or not a fit document)."""
    import json

    path = Path(fit_dir) / "fit.json"
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError("--fit", str(fit_dir), f"must be the output directory of 'designcalc fit' ({path}: "
                                                f"{getattr(exc, 'strerror', None) or exc})") from None
    keys = ("targets", "parameters", "status", "robustness", "convergence", "conflicts")
    if not isinstance(doc, dict) or any(k not in doc for k in keys):
        raise InputError("--fit", str(fit_dir), f"{path} is not a fit.json document of 'designcalc fit'")
    return doc


def read_uncertainty(study_dir: Path, case) -> dict:
    """The ``summary.json`` document of a ``designcalc uncertainty`` output directory, refused
    (naming ``--uncertainty``) when missing, not such a document or made from another case file."""
    import json

    path = Path(study_dir) / "summary.json"
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError("--uncertainty", str(study_dir), f"must be the output directory of 'designcalc uncertainty' "
                                                          f"({path}: {getattr(exc, 'strerror', None) or exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != "designcalc-uncertainty-summary-1":
        raise InputError("--uncertainty", str(study_dir), f"{path} is not a summary.json of 'designcalc uncertainty'")
    if doc.get("base_sha256") != case.sha256:
        raise InputError("--uncertainty", str(study_dir), f"the study was made from another case file (case "
                                                          f"'{doc.get('case_id')}', SHA-256 {str(doc.get('base_sha256'))[:12]}...), "
                                                          f"not {case.path} ({case.sha256[:12]}...)")
    return doc


def read_regime_map(study_dir: Path, case, summary: dict, paths: str | None = None, bins: int | None = None):
    """The regime map of the study in ``study_dir`` (:func:`designcalc.uncertainty.regime_map.regime_map`
    on its samples, over ``paths`` "X,Y" or the two tolerances t_ss_ni is most sensitive to), or a
    string saying why there is none (fewer than two tolerances, no regime metrics in the samples)."""
    from ..uncertainty import load_samples
    from ..uncertainty.regime_map import default_parameters, regime_map

    if paths:
        pair = tuple(p.strip() for p in paths.split(","))
        if len(pair) != 2 or not all(pair):
            raise InputError("--regime-map", paths, "must be two tolerance paths, PATH,PATH")
        tolerances = [t["path"] for t in summary["tolerances"]]
        for p in pair:
            if p not in tolerances:
                raise InputError("--regime-map", paths, f"'{p}' is not a tolerance of the study; tolerances: "
                                                        f"{', '.join(tolerances)}")
    else:
        pair = default_parameters(summary)
        if pair is None:
            return "the study has one tolerance; a regime map needs two"
    try:
        samples = load_samples(study_dir)
    except OSError as exc:
        raise InputError("--uncertainty", str(study_dir), f"has no readable samples.parquet ({exc})") from None
    columns = {str(c).split(" [")[0] for c in samples.columns}
    if not {"t_ds_ss", "t_ss_ni", "natural_period"} <= columns:
        if paths:
            raise InputError("--regime-map", paths, f"needs the regime metrics of a step response (t_ds_ss, "
                                                    f"t_ss_ni); model '{summary['model']}' has none")
        return f"model '{summary['model']}' has no regime transitions (t_ds_ss, t_ss_ni)"
    sim = getattr(case.validated, "simulation", None)
    return regime_map(samples, pair[0], pair[1], record_end_s=float(sim.duration) if sim else float("nan"),
                      limits=summary["limits"], bins=bins)


@app.command()
@record_options
def report(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Case file (TOML)."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
    measured: Optional[List[Path]] = typer.Option(None, "--measured",
                                                  help="Measured run (CSV, MDF .mf4, TDMS .tdms) to diagnose; repeat "
                                                       "for more runs. The record options below are those of "
                                                       "'designcalc diagnose'."),
    more: Optional[List[Path]] = typer.Argument(None, metavar="[FILE2.csv ...]",
                                                help="Further measured runs (after --measured)."),
    fit_dir: Optional[Path] = typer.Option(None, "--fit", metavar="DIR",
                                           help="Include the fit section from DIR/fit.json of 'designcalc fit'."),
    measured_metrics: Optional[List[Path]] = typer.Option(None, "--measured-metrics", metavar="METRICS.toml",
                                                          help="Include the diagnosis from published metrics "
                                                               "(see 'designcalc diagnose --measured-metrics'); "
                                                               "repeat for several files (e.g. held-out splits)."),
    uncertainty_dir: Optional[Path] = typer.Option(None, "--uncertainty", metavar="DIR",
                                                   help="Include the tolerance section from DIR/summary.json of "
                                                        "'designcalc uncertainty'."),
    regime_map: Optional[str] = typer.Option(None, "--regime-map", metavar="PATH,PATH",
                                             help="The two tolerances of the regime map (default: the two to "
                                                  "which t_ss_ni is most sensitive)."),
    map_bins: Optional[int] = typer.Option(None, "--map-bins", metavar="N",
                                           help="Quantile bins per parameter of the regime map (default: about "
                                                "6 runs a cell, 2 to 10)."),
    records: RecordOptions = None,  # every record option of 'diagnose' (--signal ... --dask-scheduler): cli/records.py
) -> None:
    """Design report of a case: writes report.html (self-contained, offline) and report.pdf to --out.

    With --measured the report includes the model-discrepancy diagnosis of the measured runs, made
    as 'designcalc diagnose' makes it with the same record options (--channel, --vibrometer,
    --signal, ...); with
    --fit DIR the fit to targets of 'designcalc fit' (fit.json); with --uncertainty DIR the tolerances
    and robustness of 'designcalc uncertainty' (summary.json).

    Example: designcalc report cases/krak2016-single.toml --out out/report-krak2016-single"""
    from ..app import load_case
    from ..files.outputs import prepare_output_dir
    from ..app.bundle import PARTS, compute
    from ..report import REPORT_FILES, SECTIONS, write_report

    case = load_case(case_file)
    files = list(measured or []) + list(more or [])
    if more and not measured:
        raise InputError("FILE2.csv", str(more[0]), "measured files follow --measured")
    options = {}
    records.check()
    if files:
        runs, diagnosis = records.read(case, files)  # bad data is refused before writing
        options["measured"] = runs
        options["diagnosis"] = {k: v for k, v in diagnosis.items() if k != "runs"}
    elif records.given():
        flag, value = records.given()[0]
        raise InputError(flag, value, "is a record option of the diagnosis: it needs measured records "
                                      "(--measured FILE)")
    if fit_dir is not None:
        options["fit"] = read_fit(fit_dir)
    if uncertainty_dir is not None:
        options["uncertainty"] = read_uncertainty(uncertainty_dir, case)
        options["uncertainty_map"] = read_regime_map(uncertainty_dir, case, options["uncertainty"], regime_map,
                                                     map_bins)
    elif regime_map or map_bins is not None:
        raise InputError("--regime-map" if regime_map else "--map-bins", regime_map or map_bins,
                         "needs --uncertainty DIR")
    if measured_metrics:
        from ..app.diagnose import read_metrics_file

        options["measured_metrics_specs"] = [read_metrics_file(case, f) for f in measured_metrics]
        options["measured_metrics"] = list(measured_metrics)
    out_dir = prepare_output_dir(out, [case_file, *files, *(measured_metrics or [])], REPORT_FILES)
    bar = ProgressBar("report", "step")
    total = len(PARTS) + len(SECTIONS) + 1  # the bundle's parts, then the sections and the PDF layout
    try:
        bundle = compute(case, options, progress=lambda done, _, label: bar(done, total, label))
        html, pdf = write_report(bundle, out_dir, progress=lambda done, _, label: bar(len(PARTS) + done, total, label))
    finally:
        bar.close()
    typer.echo(f"{case.id}: {html} ({html.stat().st_size // 1024} KiB), {pdf} ({pdf.stat().st_size // 1024} KiB)")
    headline.echo(headline.report(case, bundle.results))
