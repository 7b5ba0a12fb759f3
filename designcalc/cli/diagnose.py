"""``designcalc diagnose CASE.toml --measured FILE.csv [FILE2.csv ...] --out DIR``.

Writes ``DIR/diagnosis.json``, ``DIR/diagnosis.html`` and, when a cause is named,
``DIR/extended_case.toml`` (see ``docs/diagnosis.md``). Bad input exits 2 with the field named.
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from ..errors import InputError
from . import app

OUTPUTS = ("diagnosis.json", "diagnosis.html", "extended_case.toml")


def _geometry(text: str | None, model):
    if text is None:
        return None
    from ..measured import VibrometerGeometry
    from ..units import parse_quantity

    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (3, 4):
        raise InputError("--vibrometer", text, "must be 'L_uo,phi_o,phi_f[,theta_f]', e.g. '0.45 m,12 deg,10 deg'")
    L = parse_quantity(parts[0], "length", "--vibrometer[0]")
    phi_o = parse_quantity(parts[1], "angle", "--vibrometer[1]")
    phi_f = parse_quantity(parts[2], "angle", "--vibrometer[2]")
    if len(parts) == 4:
        theta_f = parse_quantity(parts[3], "angle", "--vibrometer[3]")
    else:  # static balance of T_f on the elastic curve (Krak 2016, Section 4)
        import numpy as np

        from ..diagnosis.chainrig import ChainRig

        if isinstance(model, ChainRig):  # the measured inertia's static angle under T_f
            theta_f = model.final_angle
        else:
            d = model.damper
            theta_f = float(np.interp(model.excitation.final_torque, d.elastic_torques, d.elastic_angles))
    return VibrometerGeometry(L, phi_o, phi_f, theta_f)


@app.command()
def diagnose(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Nominal case file (TOML, model sdof-step or chain)."),
    more: Optional[List[Path]] = typer.Argument(None, metavar="[FILE2.csv ...]",
                                                help="Further measured runs of the same rig."),
    measured: List[Path] = typer.Option(..., "--measured", help="Measured run (CSV); more may follow."),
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
) -> None:
    """Diagnose what the case's model gets wrong about measured runs, name the cause, extend it."""
    from ..casefile import load_case
    from ..diagnosis.pipeline import diagnose_case, diagnosis_model, read_runs
    from ..diagnosis_report import render_html
    from ..io import atomic_write_text, prepare_output_dir, write_json

    if signal not in ("auto", "omega", "theta", "alpha"):
        raise InputError("--signal", signal, "must be auto, omega, theta or alpha")
    if holdout not in ("auto", "window", "runs"):
        raise InputError("--holdout", holdout, "must be auto, window or runs")
    if not 0.2 <= train_fraction <= 0.9:
        raise InputError("--train-fraction", train_fraction, "must be between 0.2 and 0.9")
    if not 1 <= starts <= 10:
        raise InputError("--starts", starts, "must be between 1 and 10")
    files = list(measured) + list(more or [])
    case = load_case(case_file)
    model = diagnosis_model(case, inertia)
    geometry = _geometry(vibrometer, model)
    runs = read_runs(case, files, geometry, inertia)  # bad data is refused before the output directory is touched
    out_dir = prepare_output_dir(out, [case_file, *files], OUTPUTS)
    d = diagnose_case(case, files, signal=signal, holdout=holdout, train_fraction=train_fraction,
                      starts=starts, geometry=geometry, runs=runs, inertia=inertia)
    result, doc = d.result, d.document
    ext = out_dir / "extended_case.toml"
    if d.extended_case is not None:
        atomic_write_text(ext, d.extended_case)
    elif ext.exists():  # a stale file from an earlier run would contradict cause = none
        ext.unlink()
    write_json(out_dir / "diagnosis.json", doc)
    atomic_write_text(out_dir / "diagnosis.html", render_html(result, doc, case))
    typer.echo(f"{case.id}: cause = {result.cause}, gain = {result.gain:.2f}, "
               f"noise = {doc['noise']['level']:.3g} {doc['noise']['unit']} -> {out_dir}")
