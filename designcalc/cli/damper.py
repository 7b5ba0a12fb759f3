"""``designcalc damper fit LOOP.csv --out DIR [--stages N|auto]`` and
``designcalc damper plot CASE.toml --out DIR``.

``fit`` fits the elastic torque T_K(θ) and the hysteresis H(θ) of a clutch damper (Krak 2016,
Eqs. 16–18) to a measured quasi-static loop and writes ``DIR/damper.toml`` (a ``[damper]`` table to
paste into a case), ``DIR/damper_fit.json`` (stages with standard errors, evidence, residual) and
``DIR/damper_fit.svg`` (the loop and the fit). ``plot`` draws the quasi-static curves of every clutch
damper of a case to ``DIR/damper.svg``. Bad input exits 2 with one line naming the file or the
option, before the output directory is touched. See ``docs/damper-fit.md``.
"""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import InputError
from . import app, headline

FIT_OUTPUTS = ("damper.toml", "damper_fit.json", "damper_fit.svg")
PLOT_OUTPUTS = ("damper.svg",)

damper_app = typer.Typer(name="damper", help="Clutch dampers: fit a measured quasi-static loop, plot a case's "
                                             "damper curves.\n\nExample: designcalc damper plot "
                                             "cases/krak2016-single.toml --out out/krak2016-single",
                         no_args_is_help=True)
app.add_typer(damper_app, name="damper")


def _stages(text: str) -> int | None:
    from ..elements.loopfit import MAX_STAGES

    if text.strip().lower() == "auto":
        return None
    try:
        n = int(text)
    except ValueError:
        n = None
    if n is None or not 1 <= n <= MAX_STAGES:
        raise InputError("--stages", text, f"must be 'auto' or an integer in 1..{MAX_STAGES}")
    return n


@damper_app.command("fit")
def fit(
    loop_file: Path = typer.Argument(..., metavar="LOOP.csv",
                                     help="Quasi-static loop: columns 'angle [deg]' and 'torque [N*m]' in test order."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
    stages: str = typer.Option("auto", "--stages", metavar="N|auto",
                               help="Number of stages (linear pieces of T_K), or auto: chosen by BIC."),
) -> None:
    """Fit T_K(θ) and H(θ) to a measured loop: writes damper.toml, damper_fit.json, damper_fit.svg.

    Example: designcalc damper fit loop.csv --out out/loop  (loop.csv: your measured loop; none is shipped)"""
    from ..app.damper import damper_toml, fit_document, fit_loop_file
    from ..files.outputs import atomic_write_bytes, atomic_write_text, json_text, prepare_output_dir
    from ..report.damper_plots import loop_fit_figure, svg_bytes

    n = _stages(stages)
    result = fit_loop_file(loop_file, n)  # refused before the output directory is touched
    toml_text = damper_toml(result)
    document = json_text(fit_document(result), "damper-fit")
    svg = svg_bytes(loop_fit_figure(result, loop_file.name))
    out_dir = prepare_output_dir(out, [loop_file], FIT_OUTPUTS)
    atomic_write_text(out_dir / "damper.toml", toml_text)
    atomic_write_text(out_dir / "damper_fit.json", document)
    atomic_write_bytes(out_dir / "damper_fit.svg", svg)
    f = result.fit
    clear = "" if f.clearance is None else ", clearance found"
    typer.echo(f"{loop_file.name}: {f.n_stages} stages ({'BIC' if f.requested is None else 'requested'}){clear}, "
               f"residual RMS {f.residual_rms:.3g} N*m -> {out_dir}")
    headline.echo(headline.damper_fit(result))


@damper_app.command("plot")
def plot(
    case_file: Path = typer.Argument(..., metavar="CASE.toml", help="Case file with a clutch damper."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
) -> None:
    """Draw the quasi-static curves (T_K, T_K ± H) of the case's clutch dampers to damper.svg.

    Example: designcalc damper plot cases/krak2016-single.toml --out out/krak2016-single"""
    from ..app import load_case
    from ..app.damper import case_dampers, damper_curves
    from ..files.outputs import atomic_write_bytes, prepare_output_dir
    from ..report.damper_plots import damper_curves_figure, svg_bytes

    case = load_case(case_file)
    dampers = case_dampers(case)
    svg = svg_bytes(damper_curves_figure([(label, damper_curves(d)) for label, d in dampers], case.id))
    out_dir = prepare_output_dir(out, [case_file], PLOT_OUTPUTS)
    atomic_write_bytes(out_dir / "damper.svg", svg)
    typer.echo(f"{case.id}: {len(dampers)} clutch damper{'s' if len(dampers) > 1 else ''} -> {out_dir / 'damper.svg'}")
    headline.echo(headline.damper_plot(dampers))
