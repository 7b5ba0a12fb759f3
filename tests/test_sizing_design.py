"""Rig design procedure (Krak 2016, Section 3): hand-checked design, infeasibility, stages, grid."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from designcalc.files.cases import load_case, parse_case
from designcalc.elements.damper import ClutchDamper
from designcalc.errors import InputError
from designcalc.sizing.design import ArmChoice, CylinderChoice, Material, Requirements, RigProblem, design_rig
from designcalc.sizing.grid import sizing_grid
from designcalc.app.report_data import sizing_report_data
from designcalc.sizing.document import sizing_document
from designcalc.sizing.stages import stage_points

ROOT = Path(__file__).resolve().parents[1]
DEG = math.pi / 180

# A curve with round numbers (rad, N*m): clearance +-0.01, stage I+ to 0.1 rad (100 N*m), preload
# 100 -> 300 N*m at 0.1 rad, stage III+ to 0.2 rad (1300 N*m): K_III+ = 1000/0.1 = 10000 N*m/rad.
HAND_DAMPER = ClutchDamper.from_breakpoints(
    [(-0.1, -1000.0), (-0.01, 0.0), (0.01, 0.0), (0.1, 100.0), (0.1, 300.0), (0.2, 1300.0)], [(0.0, 0.0)])


def hand_problem(**changes) -> RigProblem:
    st = stage_points(HAND_DAMPER, 1, "total")
    kw = dict(damper=HAND_DAMPER, stages=st, shaft_inertia=0.1, material=Material(96e9, 8000.0),
              requirements=Requirements(natural_period=2 * math.pi * 0.01, min_flexural_frequency=100.0,
                                        max_pressure=690e3, height_ratio=0.1),
              arm=ArmChoice(effective_length=0.5), cylinder=CylinderChoice(diameter=0.05, throw=0.25),
              gravity=10.0)
    kw.update(changes)
    return RigProblem(**kw)


def test_hand_checked_design():
    """Every number below is worked by hand.

    K_III = (1300 - 300)/(0.2 - 0.1) = 10000 N*m/rad; tau_n = 2 pi 0.01 s so (tau_n/2pi)^2 = 1e-4 s^2
    Eq. 4:  J_A = 10000 * 1e-4 - 0.1 = 0.9 kg*m^2
    L_A = 0.5 (given), L_y = 0.1 L_A = 0.05, L_x = L_A = 0.5
    Eq. 3:  J_A = rho L_x L_y L_z (L_x^2/3 + L_y^2/12 + L_A^2 - L_A L_x)
                = 8000 * 0.5 * 0.05 * L_z * (0.0833333 + 0.000208333) = 16.708333 L_z
            L_z = 0.9 / 16.708333 = 0.0538653 m
    Eq. 5:  T_A = 0.5 g rho L_A^2 L_y L_z = 0.5 * 10 * 8000 * 0.25 * 0.05 * L_z = 500 L_z = 26.9327 N*m
    Eq. 6:  sqrt(E L_y^2 / 12 rho) = 0.05 sqrt(96e9 / 96000) = 0.05 * 1000 = 50 m^2/s
            f_1 = (1.87510407)^2 * 50 / (2 pi 0.25) = 3.51601527 * 50 / 1.57079633 = 111.91824 Hz
            f_2 = (4.69409113)^2 * 50 / 1.57079633 = 22.0344916 * 50 / 1.57079633 = 701.37965 Hz
    Eq. 10: p_max = 2 (1300 - 26.9327) / (pi 0.05^2 0.5) = 2546.1346 / 0.00392699 = 648367 Pa
            p_min = 2 (300 - 26.9327) / 0.00392699 = 139071 Pa
    Eq. 7:  l_min = 2 * 0.5 * sin(0.2) = 0.198669 m
    Eq. 1b: theta_f on stage I: 0.01 + 0.09 * 26.9327/100 = 0.0342394 rad
    Eq. 9:  T_e in [300 - 26.9327, 1300 - 26.9327] = [273.067, 1273.067] N*m
    """
    d = design_rig(hand_problem())
    assert d.K_III == pytest.approx(10000.0, rel=1e-12)
    assert d.J_A == pytest.approx(0.9, rel=1e-12)
    assert d.length_y == pytest.approx(0.05, rel=1e-12)
    assert d.length_x == pytest.approx(0.5, rel=1e-12)
    assert d.length_z == pytest.approx(0.0538653, rel=1e-6)
    assert d.T_A == pytest.approx(26.9327, rel=1e-5)
    assert d.natural_period == pytest.approx(2 * math.pi * 0.01, rel=1e-12)
    assert d.flexural_frequencies[0] == pytest.approx(111.91824, rel=1e-6)
    assert d.flexural_frequencies[1] == pytest.approx(701.37965, rel=1e-6)
    assert d.p_max == pytest.approx(648367, rel=1e-5)
    assert d.p_min == pytest.approx(139071, rel=1e-5)
    assert d.throw_min == pytest.approx(0.198669, rel=1e-5)
    assert d.theta_f == pytest.approx(0.0342394, rel=1e-5)
    assert (d.T_e_min, d.T_e_max) == (pytest.approx(273.067, rel=1e-5), pytest.approx(1273.067, rel=1e-6))
    assert d.feasible and d.infeasibility is None
    names = {c.name for c in d.checks}
    assert {"natural_period", "flexural_frequency", "max_pressure", "final_torque", "cylinder_throw"} <= names
    c = d.check("max_pressure")
    assert c.margin == pytest.approx((690e3 - 648367) / 690e3, rel=1e-4)


def test_designed_length_meets_frequency_margin_and_is_checked_back():
    # free L_A: the longest arm with f_1 >= 1.2 * 100 Hz. f_1 ~ 1/L_A at fixed L_y/L_A, and at
    # L_A = 0.5 m f_1 = 111.91824 Hz, so L_A = 0.5 * 111.91824/120 = 0.4663260 m
    p = hand_problem(arm=ArmChoice(), requirements=Requirements(
        natural_period=2 * math.pi * 0.01, min_flexural_frequency=100.0, height_ratio=0.1, frequency_margin=0.2))
    d = design_rig(p)
    assert d.effective_length == pytest.approx(0.5 * 111.91824 / 120, rel=1e-6)
    assert d.flexural_frequency == pytest.approx(120.0, rel=1e-9)
    # giving the whole designed arm back is a check that reproduces tau_n
    again = design_rig(hand_problem(arm=ArmChoice(d.effective_length, d.length_x, d.length_y, d.length_z)))
    assert again.natural_period == pytest.approx(d.natural_period, rel=1e-12)
    assert again.J_A == pytest.approx(d.J_A, rel=1e-12)


def test_diameter_and_throw_from_catalogue():
    p = hand_problem(cylinder=CylinderChoice(bores=(0.04, 0.05, 0.063), strokes=(0.1, 0.2, 0.25)))
    d = design_rig(p)
    # d_min = sqrt(2 * 1273.067 / (pi 0.5 690e3)) = sqrt(2.34917e-3) = 0.048468 -> 50 mm bore
    assert d.diameter == 0.05
    # l_min = 0.198669 -> 200 mm stroke
    assert d.throw == 0.2
    p2 = hand_problem(cylinder=CylinderChoice(diameter_step=0.001, throw_step=0.01))
    d2 = design_rig(p2)
    assert d2.diameter == pytest.approx(0.049)
    assert d2.throw == pytest.approx(0.2)


def test_tail_reduces_weight_torque():
    # tail t = 0.1 m: T_A = 0.5 g rho L_y L_z (2 L_A L_x - L_x^2), L_x = 0.6 (Eq. 5 generalized)
    d = design_rig(hand_problem(arm=ArmChoice(effective_length=0.5, tail_length=0.1)))
    assert d.length_x == pytest.approx(0.6)
    expected = 0.5 * 10 * 8000 * 0.05 * d.length_z * (2 * 0.5 * 0.6 - 0.36)
    assert d.T_A == pytest.approx(expected, rel=1e-12)
    assert "eq5_tail" in d.equations_used


def test_infeasible_requirements_are_reported_with_the_conflict():
    # f_1 > 1000 Hz needs a short arm; T_A <= T_KII+ = 300 N*m needs a long one.
    # fixed ratio r = 0.1, no tail: f_1 = x1^2 r 1000 / (2 pi L_A) = 55.9590 / L_A  -> L_A <= 0.0559590
    # T_A = g J_A / (2 L_A (1/3 + r^2/12)) = 10 * 0.9 / (2 L_A 0.33416667) = 13.46633 / L_A
    #   -> L_A >= 13.46633 / 300 = 0.0448878 ... feasible; ask for 1300 Hz instead:
    # L_A <= 55.9590/1300 = 0.0430454 < 0.0448878: conflict of 0.0018424 m (4.28 %)
    p = hand_problem(arm=ArmChoice(), requirements=Requirements(
        natural_period=2 * math.pi * 0.01, min_flexural_frequency=1300.0, height_ratio=0.1))
    d = design_rig(p)
    assert not d.feasible
    (conflict,) = d.conflicts
    assert conflict.requirements == ("min_flexural_frequency", "final_torque")
    assert conflict.gap == pytest.approx(13.46633 / 300 - 55.95902 / 1300, rel=1e-4)
    assert conflict.relative_gap == pytest.approx(conflict.gap / (55.95902 / 1300), rel=1e-4)
    info = d.infeasibility
    assert "min_flexural_frequency" in info["message"] and "final_torque" in info["message"]
    assert info["failed_checks"]
    # at 1000 Hz the same rig is feasible
    p_ok = hand_problem(arm=ArmChoice(), requirements=Requirements(
        natural_period=2 * math.pi * 0.01, min_flexural_frequency=1000.0, height_ratio=0.1),
        cylinder=CylinderChoice())
    assert design_rig(p_ok).feasible


def test_shaft_heavier_than_target_inertia_is_a_conflict():
    d = design_rig(hand_problem(shaft_inertia=1.5))  # needs J = 1.0 kg*m^2
    assert not d.feasible
    assert d.conflicts[0].requirements == ("natural_period", "shaft_inertia")
    assert d.conflicts[0].gap == pytest.approx(0.5)


def test_failing_given_design_is_not_silent():
    d = design_rig(hand_problem(cylinder=CylinderChoice(diameter=0.03, throw=0.1)))
    assert not d.feasible
    assert set(d.infeasibility["failed_checks"]) == {"max_pressure", "cylinder_throw"}


# ------------------------------------------------------------------ stages
def test_stage_points_of_the_issue2_curve():
    damper = ClutchDamper.from_breakpoints(
        [(-10 * DEG, -1500), (-6 * DEG, -300), (-0.5 * DEG, 0), (0.5 * DEG, 0), (8 * DEG, 150), (8 * DEG, 400),
         (16 * DEG, 2000)], [(0, 0)])
    st = stage_points(damper, 2, "total")
    assert (st.Theta_0, st.Theta_II, st.Theta_III) == pytest.approx((0.5 * DEG, 8 * DEG, 16 * DEG))
    assert (st.T_KII_lower, st.T_KII, st.T_KIII) == (150.0, 400.0, 2000.0)
    assert st.K_III == pytest.approx(1600 / (8 * DEG))
    assert st.stage_II_is_preload
    per = stage_points(damper, 2, "per-damper")
    assert per.K_III == pytest.approx(2 * st.K_III) and per.T_KIII == 4000.0
    assert per.K_III_per_damper == pytest.approx(st.K_III)


def test_stage_points_need_a_drive_stage_that_ends_at_a_breakpoint():
    # beyond the last breakpoint the slope is extended: that is no end, so Theta_III+ is undefined
    damper = ClutchDamper.from_breakpoints([(-0.1, -100), (-0.01, 0.0), (0.01, 0.0)], [(0, 0)])
    with pytest.raises(InputError) as err:
        stage_points(damper, 1, "total")
    assert err.value.field == "damper.elastic"
    assert "ends at a breakpoint" in err.value.allowed


def test_a_stage_through_zero_operates_from_zero():
    # no clearance, one stage of 1000 N*m/rad through 0 to 0.1 rad (then extended): the operating
    # stage is datasheet stage 1 (Krak I+-) from theta = 0, so T_KII+ = 0 and Theta_0+ = 0
    damper = ClutchDamper.from_breakpoints([(-0.1, -100), (0.0, 0.0), (0.1, 100)], [(0, 0)])
    st = stage_points(damper, 1, "total")
    assert (st.Theta_0, st.Theta_II, st.Theta_III) == (0.0, 0.0, 0.1)
    assert (st.T_KII, st.T_KIII) == (0.0, 100.0) and st.K_III == pytest.approx(1000.0, rel=1e-12)
    assert (st.operating_stage, st.operating_stage_krak) == (1, "I±") and not st.has_clearance


def test_per_damper_curve_doubles_the_inertia():
    st_total = stage_points(HAND_DAMPER, 2, "total")
    st_per = stage_points(HAND_DAMPER, 2, "per-damper")
    a = design_rig(hand_problem(stages=st_total))
    b = design_rig(hand_problem(stages=st_per))
    assert b.K_III == pytest.approx(2 * a.K_III)
    assert b.J == pytest.approx(2 * a.J)


# ------------------------------------------------------------------ shipped case, grid, documents
def test_shipped_case_meets_the_paper_requirements():
    case = load_case(ROOT / "cases" / "krak2016-rig.toml")
    d = design_rig(case.model)
    assert d.feasible
    assert d.natural_period == pytest.approx(0.12643, rel=1e-3)  # the case's target (krak2016-single's)
    assert d.flexural_frequency > 100.0
    assert d.p_max < 690e3
    doc = sizing_document(d)
    for key in ("arm", "J_A", "J_B", "T_A", "K_III", "natural_period", "flexural_frequency", "cylinder", "checks"):
        assert key in doc
    assert set(doc["arm"]) >= {"length_x", "length_y", "length_z", "effective_length", "density", "youngs_modulus"}
    assert set(doc["cylinder"]) >= {"diameter", "throw", "p_max"}
    for c in doc["checks"]:
        assert set(c) >= {"name", "value", "limit", "unit", "passed"}


def test_grid_has_units_and_agrees_with_the_design():
    p = hand_problem(arm=ArmChoice(), cylinder=CylinderChoice(bores=(0.04, 0.05, 0.063)))
    d = design_rig(p)
    frame = sizing_grid(p, arm_lengths=[d.effective_length, 2 * d.effective_length], diameters=[0.05, 0.063])
    assert len(frame) == 4
    assert "L_A [m]" in frame.columns and "p_max [Pa]" in frame.columns and "f_1 [Hz]" in frame.columns
    row = frame[(frame["L_A [m]"] == d.effective_length) & (frame["d [m]"] == d.diameter)].iloc[0]
    assert row["p_max [Pa]"] == pytest.approx(d.p_max, rel=1e-12)
    assert row["L_z [m]"] == pytest.approx(d.length_z, rel=1e-12)
    assert row["feasible"]
    long = frame[frame["L_A [m]"] == 2 * d.effective_length].iloc[0]
    assert long["f_1 [Hz]"] == pytest.approx(d.flexural_frequency / 2, rel=1e-12)  # f_1 ~ 1/L_A
    assert not long["ok_flexural_frequency"]


def test_report_data_marks_the_fixes():
    case = load_case(ROOT / "cases" / "krak2016-rig.toml")
    data = sizing_report_data(case.model)
    fixes = {e["key"]: e for e in data["corrections"]}
    assert set(fixes) == {"eq4", "eq6"}
    for e in fixes.values():
        assert e["mark"] == "[FIX]" and e["printed_latex"] and e["latex"] and e["citation"].startswith("Krak 2016")
        assert e["printed_dimension_check"]
    assert all(x["equal"] for x in data["derivations"])
    printed = [x for x in data["dimension_checks"] if x["key"].endswith("_printed")]
    assert len(printed) == 2 and not any(x["consistent"] for x in printed)
    assert data["feasible"] and len(data["grid"]) > 0


RIG_TEXT = """
[case]
id = "t"
title = "t"
model = "rig-sizing"
[damper]
elastic = [[-0.1, -1000], [-0.01, 0], [0.01, 0], [0.1, 100], [0.1, 300], [0.2, 1300]]
[rig]
damper_curve = "total"
parallel_dampers = 2
shaft_inertia = "0.1 kg*m^2"
[rig.material]
youngs_modulus = "96 GPa"
density = "8000 kg/m^3"
[rig.requirements]
natural_period = "62.83185307179586 ms"
min_flexural_frequency = "100 Hz"
[rig.arm]
effective_length = "500 mm"
[rig.cylinder]
diameter = "50 mm"
throw = "250 mm"
"""


def test_case_file_builds_the_same_problem():
    case = parse_case(RIG_TEXT + "\n")
    d = design_rig(case.model)
    # same as the hand-checked design but g = 9.80665 instead of 10
    assert d.J_A == pytest.approx(0.9, rel=1e-9)
    assert d.T_A == pytest.approx(26.9327 * 0.980665, rel=1e-5)


# ------------------------------------------------------------------ properties
from hypothesis import given, settings, strategies as hst  # noqa: E402


@settings(max_examples=25, deadline=None)
@given(f_min=hst.floats(20.0, 3000.0), ratio=hst.floats(0.03, 0.3), J_B=hst.floats(0.0, 1.2),
       margin=hst.floats(0.0, 0.5), tail=hst.floats(0.0, 0.2))
def test_design_is_either_verified_or_explained(f_min, ratio, J_B, margin, tail):
    p = hand_problem(arm=ArmChoice(tail_length=tail), cylinder=CylinderChoice(), shaft_inertia=J_B,
                     requirements=Requirements(natural_period=2 * math.pi * 0.01, min_flexural_frequency=f_min,
                                               height_ratio=ratio, frequency_margin=margin))
    d = design_rig(p)
    if d.feasible:
        assert d.infeasibility is None and all(c.passed for c in d.checks)
        assert d.natural_period == pytest.approx(2 * math.pi * 0.01, rel=1e-9)  # L_z solved from Eq. 3-4
        assert d.flexural_frequency > f_min and 0 <= d.T_A <= 300.0
    else:
        info = d.infeasibility
        assert info["message"] and (info["conflicts"] or info["failed_checks"])
