"""Starting out (issue 26, item 5): ``designcalc new`` writes the clutch damper in the datasheet stage
form (breakpoint curves with ``--curve breakpoints``, the same damper), the rig-sizing template
states whether its ``[damper]`` is one damper's curve or the total (``--damper-curve``; printed by
``new``), and the path ``new`` -> ``size --write-case`` -> ``report`` of the written case gives one
report with the rig sizing and the step response."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from designcalc.app import load_case, run
from designcalc.cli import main

DAMPER_KINDS = ["sdof-step", "chain", "rig-sizing"]


def _dampers(case):
    model = case.model
    if hasattr(model, "damper"):  # sdof-step model, rig-sizing problem
        return [model.damper]
    return [c.damper for c in model.couplings if getattr(c, "damper", None) is not None]


def _new(tmp_path, kind, *options, name=None):
    out = tmp_path / (name or f"my-{kind}.toml")
    assert main(["new", kind, "--out", str(out), *options]) == 0
    return out


@pytest.mark.parametrize("kind", DAMPER_KINDS)
def test_new_writes_the_datasheet_stage_form_by_default(tmp_path, kind, capsys):
    text = _new(tmp_path, kind).read_text(encoding="utf-8")
    doc = tomllib.loads(text)
    damper = doc["damper"] if kind != "chain" else next(c["damper"] for c in doc["couplings"] if "damper" in c)
    assert {"clearance", "hysteresis_convention", "drive", "coast"} <= set(damper)
    assert "elastic" not in damper and "@insert" not in text
    assert "stages of a datasheet" in capsys.readouterr().out


@pytest.mark.parametrize("kind", DAMPER_KINDS)
def test_breakpoints_are_the_same_damper_as_the_stages(tmp_path, kind, capsys):
    stages = load_case(_new(tmp_path, kind, name="stages.toml"))
    curves_file = _new(tmp_path, kind, "--curve", "breakpoints", name="curves.toml")
    assert "breakpoint curves" in capsys.readouterr().out
    text = curves_file.read_text(encoding="utf-8")
    doc = tomllib.loads(text)
    damper = doc["damper"] if kind != "chain" else next(c["damper"] for c in doc["couplings"] if "damper" in c)
    assert set(damper) >= {"elastic", "hysteresis"} and "drive" not in damper
    # every key line carries its comment in this form too
    keys = [line for line in text.splitlines() if "=" in line and not line.lstrip().startswith(("#", "["))
            and not line.startswith(" ")]
    assert all("#" in line for line in keys if not line.rstrip().endswith(("[", ","))), keys
    curves = load_case(curves_file)
    theta = np.linspace(np.radians(-20), np.radians(20), 4001)
    for a, b in zip(_dampers(stages), _dampers(curves), strict=True):
        # the stage form's torques are rounded to 15 significant digits on conversion
        # (docs/case-format.md): equal to 1e-9 N*m on torques of up to a few kN*m
        assert np.abs(a.elastic_torque(theta) - b.elastic_torque(theta)).max() < 1e-9
        off_steps = np.abs(a.hysteresis(theta) - b.hysteresis(theta)) < 1e-9
        # H steps at the stage ends: the two forms may put the step's one sample on either side
        assert off_steps.sum() >= len(theta) - 8
    assert run(curves).summary()


def test_the_rig_sizing_template_states_what_its_damper_curve_means(tmp_path, capsys):
    per = _new(tmp_path, "rig-sizing", name="per.toml")
    printed = capsys.readouterr().out
    text = per.read_text(encoding="utf-8")
    assert tomllib.loads(text)["rig"]["damper_curve"] == "per-damper"
    assert "ONE damper" in text and "too" in text  # the consequence of the wrong choice, in the comment
    assert 'rig.damper_curve = "per-damper"' in printed and "2 x its torques" in printed
    total = _new(tmp_path, "rig-sizing", "--damper-curve", "total", name="total.toml")
    assert tomllib.loads(total.read_text(encoding="utf-8"))["rig"]["damper_curve"] == "total"
    assert 'rig.damper_curve = "total"' in capsys.readouterr().out
    # the consequence: two dampers on the arm need twice the inertia for the same natural period
    # (J = K tau_n^2 / 4 pi^2; each design meets tau_n within natural_period_tolerance = 1 %, so J
    # within 2 %)
    j_per, j_total = (run(load_case(p), "size").output.J for p in (per, total))
    assert j_per / j_total == pytest.approx(2.0, rel=0.02 * 2)


@pytest.mark.parametrize("argv, field", [
    (["new", "runup-sdof", "--curve", "breakpoints"], "--curve"),  # no clutch damper in that kind
    (["new", "sdof-step", "--curve", "table"], "--curve"),
    (["new", "chain", "--damper-curve", "total"], "--damper-curve"),
    (["new", "rig-sizing", "--damper-curve", "both"], "--damper-curve"),
])
def test_new_refuses_options_that_do_not_apply(tmp_path, capsys, argv, field):
    out = tmp_path / "x.toml"
    assert main([*argv, "--out", str(out)]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and f"'{field}'" in err[0], err
    assert not out.exists()


def test_new_size_write_case_report_is_one_report_with_rig_and_step_response(tmp_path, capsys):
    """Done when (issue 26): new -> size --write-case -> report of the written case gives one
    report with the rig sizing and the step response (the HTML; the PDF is the same document)."""
    pytest.importorskip("matplotlib", reason="the report's figures need matplotlib")
    from designcalc.report import render_html

    case_file = _new(tmp_path, "rig-sizing", name="my-rig.toml")
    out = tmp_path / "size"
    assert main(["size", str(case_file), "--out", str(out), "--write-case"]) == 0
    step_file = out / "step_case.toml"
    text = step_file.read_text(encoding="utf-8")
    assert "[rig]" in text and "0000000" not in text and "9999999" not in text  # rounded numbers
    step = load_case(step_file)
    html = render_html(step)
    for key in ("sizing", "results", "model"):
        assert f'<section class="section" id="{key}">' in html, key
    # the sizing in the report is the design of the sizing case: the same arm
    design = run(load_case(case_file), "size").output
    again = run(step, "size").output
    assert again.J_A == pytest.approx(design.J_A, rel=1e-9) and again.diameter == design.diameter
