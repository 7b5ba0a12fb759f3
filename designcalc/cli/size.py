"""``designcalc size CASE.toml --out DIR [--write-case]``: size the step-response rig of a
``rig-sizing`` case, or of an ``sdof-step`` case that holds a ``[rig]`` table.

Writes ``DIR/sizing.json`` (the design, its checks and, when the requirements conflict, the
infeasibility explanation; contract in ``docs/sizing.md``) and ``DIR/sizing_grid.csv`` (the sizing
grid over L_A and d, units in the column names); with ``--write-case`` also ``DIR/step_case.toml``,
the step-response case of the designed rig (:mod:`designcalc.app.rigcase`), when the design is
feasible. Exit 0 when every check passes; exit 2 on bad input and also when the requirements cannot
all be met (after writing sizing.json and sizing_grid.csv, so the explanation can be read), with one
line naming the conflicting field.
"""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import InputError
from . import ProgressBar, app, headline

OUTPUTS = ("sizing.json", "sizing_grid.csv")
STEP_CASE = "step_case.toml"


def _conflict_field(design) -> str:
    """The case field to name when the design is infeasible."""
    if design.conflicts:
        return design.conflicts[0].fields[0]
    p = design.problem
    failed = next(c for c in design.checks if not c.passed)
    arm_field = "rig.arm.effective_length" if p.arm.effective_length is not None else "rig.shaft_inertia"
    cylinder = p.cylinder
    pressure_field = ("rig.cylinder.diameter" if cylinder.diameter is not None
                      else "rig.cylinder.bores" if cylinder.bores else "rig.requirements.max_pressure")
    throw_field = ("rig.cylinder.throw" if cylinder.throw is not None
                   else "rig.cylinder.strokes" if cylinder.strokes else "rig.cylinder.throw_step")
    return {"natural_period": "rig.requirements.natural_period",
            "flexural_frequency": "rig.requirements.min_flexural_frequency",
            "max_pressure": pressure_field,
            "arm_length": "rig.requirements.max_arm_length",
            "height_ratio": "rig.requirements.max_height_ratio",
            "cylinder_throw": throw_field}.get(failed.name, arm_field)


@app.command()
def size(
    case_file: Path = typer.Argument(..., metavar="CASE.toml",
                                     help="Case file (TOML) with model = \"rig-sizing\", or an sdof-step case "
                                          "with a [rig] table."),
    out: Path = typer.Option(..., "--out", help="Output directory (created if missing)."),
    write_case: bool = typer.Option(False, "--write-case",
                                    help="Also write DIR/step_case.toml, the step-response case of the designed "
                                         "rig (J = J_A + J_B, the same [damper], T_o and T_f of the design), "
                                         "ready for simulate and report."),
) -> None:
    """Size the step-response rig of a rig-sizing case, or of an sdof-step case with a [rig] table:
    writes sizing.json and sizing_grid.csv (and step_case.toml with --write-case) to --out.

    Example: designcalc size cases/krak2016-rig.toml --out out/krak2016-rig --write-case
    (then: designcalc simulate out/krak2016-rig/step_case.toml --out out/krak2016-rig-step)"""
    from ..app import load_case, run
    from ..app.analyses import ANALYSES
    from ..files.cases.common import lookup, parse_loc
    from ..files.outputs import csv_text, json_text, prepare_output_dir, remove_stale, write_texts

    case = load_case(case_file)
    if case.info.model not in ANALYSES["size"].kinds:
        raise InputError("case.model", case.info.model, "'size' needs a case with model = \"rig-sizing\", or an "
                         "\"sdof-step\" case with a [rig] table")
    out_dir = prepare_output_dir(out, [case_file], OUTPUTS + (STEP_CASE,))
    with ProgressBar("size", "run"):
        result = run(case, "size")
    design = result.output
    text = None
    if write_case and design.feasible:  # validated before anything is written
        from ..app.rigcase import step_case_text

        text = step_case_text(case, design)
    texts = {"sizing.json": json_text(result.metrics, result.OUTPUT),
             "sizing_grid.csv": csv_text(result.to_dataframe())}  # units in its column names
    if text is not None:
        texts[STEP_CASE] = text
    write_texts(out_dir, texts)
    if text is None:  # a step case of an earlier run would not be this design's
        remove_stale(out_dir / STEP_CASE)
    if not design.feasible:
        headline.echo(headline.size(result.metrics))  # the checks that fail, before the refusal
        field = _conflict_field(design)
        raise InputError(field, lookup(case.document, parse_loc(field)),
                         f"the rig requirements cannot all be met: {design.infeasibility['message']} "
                         f"(details in {out_dir / 'sizing.json'}"
                         + ("; no step_case.toml for an infeasible design)" if write_case else ")"), str(case_file))
    typer.echo(f"{case.id}: {result.summary()} -> {out_dir}")
    if text is not None:
        typer.echo(f"step case of the designed rig: {out_dir / STEP_CASE} (designcalc simulate or report)")
    headline.echo(headline.size(result.metrics))
