"""Rig sizing for any damper topology (issue 16, item 3): the operating stage, dampers without
preload or clearance, several main stages, zero-height preloads, ``[rig]`` in a step case and the
step case written by ``size --write-case``."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import pytest

from designcalc.app import run
from designcalc.cli import main
from designcalc.elements.damper import ClutchDamper
from designcalc.errors import InputError
from designcalc.files.cases import case_from_document, load_case, parse_case
from designcalc.files.cases.sdof import step_rig_problem
from designcalc.sizing.design import design_rig
from designcalc.sizing.stages import stage_points

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"
DEG = math.pi / 180

# round numbers (rad, N*m), no preload: clearance +-0.01, stage 1 to 0.1 rad (100 N*m), stage 2 to
# 0.2 rad (1100 N*m, 10000 N*m/rad), stage 3 to 0.3 rad (4100 N*m, 30000 N*m/rad), then extended
THREE = ClutchDamper.from_breakpoints(
    [(-0.1, -1000.0), (-0.01, 0.0), (0.01, 0.0), (0.1, 100.0), (0.2, 1100.0), (0.3, 4100.0)], [(0.0, 0.0)])


def test_predamper_and_main_stage_without_preload():
    st = stage_points(THREE, 1, "total", operating_stage_number=2)
    # the lower end is the start of the stage and its elastic torque (no jump: the two torques agree)
    assert (st.Theta_0, st.Theta_II, st.Theta_III) == (0.01, 0.1, 0.2)
    assert (st.T_KII_lower, st.T_KII, st.T_KIII) == (100.0, 100.0, 1100.0)
    assert st.K_III == pytest.approx(10000.0, rel=1e-12) and not st.stage_II_is_preload
    assert (st.operating_stage, st.operating_stage_krak) == (2, "II+")
    d = st.operating_stage_dict()
    assert (d["datasheet"], d["krak"], d["lower_angle"], d["upper_torque"]) == (2, "II+", 0.1, 1100.0)


def test_several_main_stages_default_and_choice():
    # default of a rig-sizing case: the outermost drive stage that ends at a breakpoint (stage 3)
    st = stage_points(THREE, 1, "total")
    assert (st.operating_stage, st.Theta_II, st.Theta_III, st.T_KII, st.T_KIII) == (3, 0.2, 0.3, 1100.0, 4100.0)
    assert st.K_III == pytest.approx(30000.0, rel=1e-12) and "default" in st.operating_stage_choice
    # the default of a step case: the stage holding the initial angle
    assert stage_points(THREE, 1, "total", operating_angle=0.15).operating_stage == 2
    assert stage_points(THREE, 1, "total", operating_angle=0.1).operating_stage == 2  # a breakpoint: stage above
    with pytest.raises(InputError) as err:  # beyond the last breakpoint: no Theta_III+
        stage_points(THREE, 1, "total", operating_angle=0.35)
    assert err.value.field == "rig.operating_stage" and "beyond the outermost breakpoint" in err.value.allowed
    for bad in (0, 4, 1.5):
        with pytest.raises(InputError) as err:
            stage_points(THREE, 1, "total", operating_stage_number=bad)
        assert err.value.field == "rig.operating_stage"


def test_no_clearance_gives_theta_0_zero():
    damper = ClutchDamper.from_breakpoints([(-0.1, -100.0), (0.05, 50.0), (0.15, 1050.0)], [(0.0, 0.0)])
    st = stage_points(damper, 1, "total")
    # stage 1 runs through 0 (Krak I+-), stage 2 from 0.05 to 0.15 rad
    assert (st.Theta_0, st.has_clearance) == (0.0, False)
    assert (st.operating_stage, st.operating_stage_krak, st.Theta_II, st.T_KII) == (2, "II+", 0.05, 50.0)


def test_krak_layout_is_stage_2_behind_a_preload():
    damper = ClutchDamper.from_breakpoints(
        [(-0.1, -1000.0), (-0.01, 0.0), (0.01, 0.0), (0.1, 100.0), (0.1, 300.0), (0.2, 1300.0)], [(0.0, 0.0)])
    st = stage_points(damper, 1, "total")
    assert (st.operating_stage, st.operating_stage_krak, st.stage_II_is_preload) == (2, "III+", True)
    assert (st.Theta_II, st.T_KII_lower, st.T_KII) == (0.1, 100.0, 300.0)  # the top of the jump
    given = stage_points(damper, 1, "total", operating_stage_number=2)
    assert given.to_dict() == st.to_dict() and given.operating_stage_choice == "given"


def test_zero_height_preload_is_refused_naming_the_point():
    damper = ClutchDamper.from_breakpoints(
        [(-0.1, -1000.0), (-0.01, 0.0), (0.01, 0.0), (0.1, 100.0), (0.1, 100.0), (0.2, 1100.0)], [(0.0, 0.0)])
    with pytest.raises(InputError) as err:
        stage_points(damper, 1, "total")
    assert err.value.field == "damper.elastic[4][1]" and "zero height" in err.value.allowed


def test_zero_height_preload_on_the_command_line(tmp_path, capsys):
    text = (CASES / "krak2016-rig.toml").read_text(encoding="utf-8")
    old = '["8 deg", "500 N*m"]'
    assert old in text
    case = tmp_path / "zero.toml"
    case.write_text(text.replace(old, '["8 deg", "300 N*m"]'), encoding="utf-8")
    code = main(["size", str(case), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and "'damper.elastic[5][1]'" in err and "zero height" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


# ------------------------------------------------------------------ [rig] in a step case, --write-case
def _size(tmp_path, case: Path, *extra) -> tuple[dict, Path]:
    out = tmp_path / "size"
    assert main(["size", str(case), "--out", str(out), *extra]) == 0
    return json.loads((out / "sizing.json").read_text()), out


def _period_check(step_text: str, tau_n: float, sizing: dict) -> None:
    """The written case loads, simulates with the design's tau_n, and its free response inside the
    operating stage has the period tau_n."""
    case = parse_case(step_text)
    result = run(case)
    # tau_n of simulate: 2 pi sqrt(J/K) with K the slope of the stage holding theta_o; the design's
    # from the same K and the unrounded J: J is written to 6 significant digits (relative error
    # <= 5e-6), tau_n ~ sqrt(J) moves by half of it; checked with a factor 2 of margin
    assert result.metrics["natural_period"] == pytest.approx(tau_n, rel=5e-6)
    op = sizing["operating_stage"]
    assert op["lower_angle"] <= result.metrics["theta_initial"] <= op["upper_angle"]
    # the response period: no viscous damping and no friction (a linear oscillator on the operating
    # stage), a step of an eighth of the stage's torque rise so that the motion stays on the stage
    doc = tomllib.loads(step_text)
    doc["damping"] = {"C": 0.0}
    doc["damper"]["hysteresis_scale"] = 0.0
    rise = op["upper_torque"] - op["lower_torque"]
    T_o = float(doc["excitation"]["initial_torque"].split()[0])
    doc["excitation"]["final_torque"] = f"{T_o - rise / 8} N*m"
    free = run(case_from_document(doc))
    bounds = free.metrics["period_bounds"]
    assert len(bounds) >= 10
    # period_bounds are sample times of the maxima (each within one sample period dt of the true
    # one); the first bound (t = 0, the start of the ramp) is not a maximum of the free motion, so
    # the mean period is taken from the second bound on: error <= 2 dt / (n - 1), checked with a
    # factor 2 of margin
    dt = free.output.t[1] - free.output.t[0]
    n = len(bounds) - 1
    mean = (bounds[-1] - bounds[1]) / (n - 1)
    assert mean == pytest.approx(tau_n, abs=2 * 2 * dt / (n - 1))
    assert all(op["lower_angle"] < x < op["upper_angle"] for x in free.output.theta)


def test_the_shipped_rig_writes_the_step_case_of_krak2016_single(tmp_path):
    sizing, out = _size(tmp_path, CASES / "krak2016-rig.toml", "--write-case")
    text = (out / "step_case.toml").read_text(encoding="utf-8")
    _period_check(text, sizing["natural_period"], sizing)
    # one flagship damper: the rig's step case is krak2016-single's rig (J within the 1 % natural
    # period tolerance of the design: J ~ tau^2, and the target was rounded to 126.43 ms)
    step, single = parse_case(text), load_case(CASES / "krak2016-single.toml")
    for name in ("elastic_angles", "elastic_torques", "hysteresis_angles", "hysteresis_torques"):
        assert getattr(step.model.damper, name).tolist() == getattr(single.model.damper, name).tolist()
    assert step.model.inertia == pytest.approx(single.model.inertia, rel=1e-4)
    # T_o and T_f are the design's nominal operating point and T_A, written to 6 significant digits
    assert step.model.excitation.initial_torque == pytest.approx(sizing["operating_points"]["T_o"], rel=5e-6)
    assert step.model.excitation.final_torque == pytest.approx(sizing["T_A"], rel=5e-6)


def test_a_damper_without_preload_sizes_and_writes_its_step_case(tmp_path, capsys):
    sizing, out = _size(tmp_path, CASES / "datasheet-rig.toml", "--write-case")
    assert sizing["feasible"] and sizing["model"] == "sdof-step"
    op = sizing["operating_stage"]
    assert (op["datasheet"], op["krak"], op["preload"]) == (2, "II+", False)
    # main stage 125 N*m/deg from 8 deg (300 N*m) to 16 deg (1300 N*m)
    assert (op["lower_angle"], op["upper_angle"]) == pytest.approx((8 * DEG, 16 * DEG), rel=1e-15)
    assert (op["lower_torque"], op["upper_torque"]) == pytest.approx((300.0, 1300.0), rel=1e-15)
    assert sizing["K_III"] == pytest.approx(125.0 / DEG, rel=1e-12)
    assert "step_case.toml" in capsys.readouterr().out
    text = (out / "step_case.toml").read_text(encoding="utf-8")
    _period_check(text, sizing["natural_period"], sizing)
    # the same [damper]; the step case's own tables (damping, simulation, ramp) are kept
    assert tomllib.loads(text)["damper"] == tomllib.loads((CASES / "datasheet-rig.toml").read_text())["damper"]
    # and the step case runs through simulate and report on the command line
    assert main(["simulate", str(out / "step_case.toml"), "--out", str(tmp_path / "sim")]) == 0


def test_per_damper_curve_is_scaled_in_the_step_case(tmp_path):
    text = (CASES / "krak2016-rig.toml").read_text(encoding="utf-8").replace(
        'damper_curve = "total"', 'damper_curve = "per-damper"')
    case = parse_case(text)
    design = design_rig(case.model)
    from designcalc.app.rigcase import step_case_text

    step = parse_case(step_case_text(case, design))
    assert step.model.damper.elastic_torques == pytest.approx(2 * case.model.damper.elastic_torques, rel=1e-15)
    assert step.model.damper.hysteresis_torques == pytest.approx(2 * case.model.damper.hysteresis_torques, rel=1e-15)
    assert step.model.inertia == pytest.approx(design.J, rel=5e-6)  # written to 6 significant digits
    # its [rig] sizes the same rig: the scaled curve is the total one
    assert tomllib.loads(step_case_text(case, design))["rig"]["damper_curve"] == "total"
    again = design_rig(step_rig_problem(step.validated))
    assert (again.J_A, again.natural_period) == pytest.approx((design.J_A, design.natural_period), rel=1e-12)


def test_a_step_case_rig_must_be_the_total_curve():
    text = (CASES / "datasheet-rig.toml").read_text(encoding="utf-8")
    with pytest.raises(InputError) as err:
        parse_case(text.replace('damper_curve = "total"', 'damper_curve = "per-damper"'))
    assert err.value.field == "rig.damper_curve"


def test_no_step_case_for_an_infeasible_design(tmp_path, capsys):
    text = (CASES / "krak2016-rig.toml").read_text(encoding="utf-8").replace(
        'min_flexural_frequency = "100 Hz"', 'min_flexural_frequency = "2000 Hz"')
    case = tmp_path / "bad.toml"
    case.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    (out / "step_case.toml").write_text("stale", encoding="utf-8")
    assert main(["size", str(case), "--out", str(out), "--write-case"]) == 2
    assert "no step_case.toml" in capsys.readouterr().err
    assert (out / "sizing.json").exists() and not (out / "step_case.toml").exists()


def test_design_marker_lies_inside_the_sizing_map():
    """The design uses the smallest listed bore that holds the pressure, often an end of the bore
    list: its marker (and every grid point) must lie strictly inside the padded axes."""
    pytest.importorskip("matplotlib", reason="the report's figures need matplotlib")
    from designcalc.report.sections.sizing import AXIS_PAD, sizing_grid_plot
    from designcalc.sizing.document import sizing_document
    from designcalc.sizing.grid import sizing_grid

    case = load_case(CASES / "krak2016-rig.toml")
    design = design_rig(case.model)
    grid = sizing_grid(case.model, design=design)
    # a map whose design bore is the smallest gridded one: the marker sits on the data's edge
    grid = grid[grid["d [m]"] >= design.diameter]
    assert grid["d [m]"].min() == design.diameter
    fig = sizing_grid_plot(grid, sizing_document(design))
    ax = fig.axes[0]
    (marker,) = [line for line in ax.get_lines() if line.get_label() == "design"]
    x, y = marker.get_xdata()[0], marker.get_ydata()[0]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    span_y = grid["d [m]"].max() * 1e3 - grid["d [m]"].min() * 1e3
    # inside by the pad (AXIS_PAD of the span), less round-off
    assert y - y0 == pytest.approx(AXIS_PAD * span_y, rel=1e-9)
    assert x0 < x < x1 and y0 < y < y1
    assert x0 < grid["L_A [m]"].min() * 1e3 and grid["L_A [m]"].max() * 1e3 < x1
    # and the whole star (radius ms/2 points) is drawn inside the axes frame, not across it
    fig.canvas.draw()
    px, py = ax.transData.transform((x, y))
    box = ax.get_window_extent()
    radius = marker.get_markersize() / 2 * fig.dpi / 72
    assert box.x0 + radius < px < box.x1 - radius and box.y0 + radius < py < box.y1 - radius
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_report_of_a_step_case_with_its_rig_has_both_sections():
    """The report of an sdof-step case with [rig] carries the step response and the rig sizing."""
    pytest.importorskip("matplotlib", reason="the report's figures need matplotlib")
    from designcalc.report import ReportContext, build_sections

    keys = [s.key for s in build_sections(ReportContext(load_case(CASES / "datasheet-rig.toml"), options={}))]
    assert "sizing" in keys and "results" in keys, keys
    # a step case without [rig] has no sizing section
    keys = [s.key for s in build_sections(ReportContext(load_case(CASES / "datasheet-damper.toml"), options={}))]
    assert "sizing" not in keys


def test_a_step_case_starting_beyond_the_last_breakpoint_simulates_but_does_not_size(tmp_path, capsys):
    text = (CASES / "datasheet-rig.toml").read_text(encoding="utf-8")
    old = 'initial_torque = "1000 N*m"'
    assert old in text
    case = parse_case(text.replace(old, 'initial_torque = "1500 N*m"'))  # theta_o beyond 16 deg
    assert run(case).metrics["theta_initial"] > 16 * DEG
    with pytest.raises(InputError) as err:
        run(case, "size")
    assert err.value.field == "rig.operating_stage" and "beyond the outermost breakpoint" in err.value.allowed
    # naming the stage makes it sizeable
    named = parse_case(text.replace(old, 'initial_torque = "1500 N*m"').replace(
        'damper_curve = "total"', 'damper_curve = "total"\noperating_stage = 2'))
    assert run(named, "size").output.problem.stages.operating_stage == 2


def test_an_operating_stage_from_the_clearance_end_leaves_no_final_torque(tmp_path, capsys):
    # operating stage 1 starts at the clearance end with T_KII+ = 0: Eq. 2b (0 <= T_f = T_A <= T_KII+)
    # cannot hold for an arm of positive weight; the given stage is the field named
    text = (CASES / "krak2016-rig.toml").read_text(encoding="utf-8").replace("operating_stage = 2", "operating_stage = 1")
    case = tmp_path / "one.toml"
    case.write_text(text, encoding="utf-8")
    assert main(["size", str(case), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "'rig.operating_stage' = 1" in err and "final_torque" in err and len(err.strip().splitlines()) == 1
