"""``hysteresis_asymmetry``: a damper friction that differs between the drive (θ > 0) and the coast
(θ < 0) side (designcalc/diagnosis/mechanisms/hysteresis_asymmetry.py).

The records come from the independent truth simulator tests/rig_truth.py (its own equations,
scipy LSODA, no designcalc code), which takes the truth damper's hysteresis curve: an asymmetric
truth is rig A's curve with the two sides scaled here, by the mechanism's convention written out
again (each breakpoint by the sign of its angle, a breakpoint at θ = 0 inserted with the mean
factor). The rig's final torque is on the coast side so that one record visits both sides
(released from III+ at about 11.5°, coming to rest in the coast stage at about −7°).
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import rig_truth as rt  # noqa: E402

from designcalc.diagnosis import mechanisms as mech  # noqa: E402
from designcalc.files.cases import parse_case  # noqa: E402

NAME = "hysteresis_asymmetry"
COAST_FINAL_TORQUE = -150.0  # [N·m] rest at about −6.9° in rig A's coast stage II−


def side_scaled(points, drive: float, coast: float):
    """The hysteresis breakpoints with H × ``drive`` for θ > 0 and × ``coast`` for θ < 0; a point
    at θ = 0 (inserted by interpolation when absent) × the mean of the two."""
    pts = [(float(a), float(h)) for a, h in points]
    if not any(a == 0.0 for a, _ in pts):
        i = next((n for n, (a, _) in enumerate(pts) if a > 0.0), len(pts))
        if i == 0:
            h0 = pts[0][1]
        elif i == len(pts):
            h0 = pts[-1][1]
        else:
            (a0, h_a), (a1, h_b) = pts[i - 1], pts[i]
            h0 = h_a + (h_b - h_a) * (-a0) / (a1 - a0)
        pts.insert(i, (0.0, h0))
    return tuple((a, h * (coast if a < 0 else drive if a > 0 else 0.5 * (drive + coast))) for a, h in pts)


def record(seed: int, drive: float = 1.0, coast: float = 1.0, level: float = 1.0):
    """(nominal case text, record frame, noise levels) of rig A with its final torque on the coast
    side, the truth's hysteresis scaled by side (``drive``, ``coast``) and as a whole (``level``)."""
    rng = np.random.default_rng(seed)
    rg = dataclasses.replace(rt.rig("A", rng), final_torque=COAST_FINAL_TORQUE)
    truth_rig = dataclasses.replace(rg, hysteresis=side_scaled(rg.hysteresis, drive, coast))
    sim = rt.simulate(truth_rig, rt.Truth(hysteresis_scale=level), rt.sample_times(rg))
    sensors = rt.Sensors(velocity_noise=float(rng.uniform(0.004, 0.008)))
    frame, levels = rt.measure(rg, sim, sensors, rng)
    return rt.case_text(rg), frame, dict(levels, theta_min=float(sim.theta.min()), theta_max=float(sim.theta.max()))


def diagnose(tmp_path: Path, text: str, frame, *extra) -> tuple[int, dict, Path]:
    from designcalc.cli import main

    case, csv, out = tmp_path / "case.toml", tmp_path / "run.csv", tmp_path / "out"
    case.write_text(text, encoding="utf-8")
    frame.to_csv(csv, index=False)
    code = main(["diagnose", str(case), "--measured", str(csv), "--out", str(out), *extra])
    doc = json.loads((out / "diagnosis.json").read_text(encoding="utf-8")) if code == 0 else {}
    return code, doc, out


def within(est: dict, truth: float) -> bool:
    """|estimate − truth| ≤ max(3 SE, 2 %)."""
    se = est.get("stderr")
    tol = max(3.0 * (se if se is not None and math.isfinite(se) else 0.0), 0.02 * abs(truth))
    return abs(est["value"] - truth) <= tol


# ------------------------------------------------------------------------------------------ fast
def _candidate(model, coulomb: float = 0.0, scale: float = 1.0):
    k = float(model.damper.stiffness(0.2))
    ctx = mech.Context(k, 100.0, 1000.0, ("III+", "I+", "I-"), hysteresis_scale=scale, coulomb_torque=coulomb)
    (cand,) = mech.candidates(model, ctx, (NAME,))
    return cand


def test_the_convention_and_the_symmetric_case():
    """Each side scaled by its factor, the breakpoint at 0 by the mean (H continuous); equal
    factors are hysteresis_level's H; the nominal values reproduce the nominal H; registered last
    of the single-inertia vocabulary, excluded with hysteresis_level."""
    text = rt.case_text(rt.rig("A"))
    model = parse_case(text).model
    cand = _candidate(model)
    assert [p.name for p in cand.parameters] == ["hysteresis_drive_scale", "hysteresis_coast_scale"]
    assert all(p.lower == 0.0 and p.upper == 5.0 and p.nominal == 1.0 for p in cand.parameters)
    theta = np.radians(np.linspace(-12.0, 18.0, 3001))
    h0 = model.damper.hysteresis(theta)
    m = cand.build(model, np.array([1.5, 0.7]))
    h = m.damper.hysteresis(theta)
    want = np.array([H * (1.5 if t > 0 else 0.7) for t, H in zip(theta, h0)])
    # the factor blends linearly across the two H segments adjacent to θ = 0 (rig A: −3.7° to 8°)
    clearance = (theta > -math.radians(3.7)) & (theta < math.radians(8.0))
    assert np.allclose(h[~clearance], want[~clearance], rtol=1e-12)
    assert m.damper.hysteresis(np.array([0.0]))[0] == pytest.approx(1.1 * h0[np.argmin(np.abs(theta))], rel=1e-3)
    rg = rt.rig("A")
    truth = parse_case(rt.case_text(dataclasses.replace(rg, hysteresis=side_scaled(rg.hysteresis, 1.5, 0.7)))).model
    assert np.allclose(truth.damper.hysteresis(theta), h, rtol=1e-12)  # the test's own convention agrees
    sym = cand.build(model, np.array([1.8, 1.8]))
    assert np.allclose(sym.damper.hysteresis(theta), 1.8 * h0, rtol=1e-12)
    assert np.allclose(cand.build(model, np.array([1.0, 1.0])).damper.hysteresis(theta), h0, rtol=1e-12)
    assert tuple(mech.REGISTRY).index(NAME) > tuple(mech.REGISTRY).index("spline_compliance")
    from designcalc.diagnosis.mechanisms.base import excluded

    assert excluded(NAME, ("hysteresis_level",)) and excluded("hysteresis_level", (NAME,))
    no_h = parse_case(text.replace(text.split("hysteresis = ")[1].split("\n")[0], "[[0.0, 0.0]]")).model
    assert mech.candidates(no_h, mech.Context(1e4, 100.0, 1000.0, ("III+",)), (NAME,)) == []


def test_the_case_patch_reads_back_as_the_built_model_with_scale_and_coulomb_friction():
    """The written hysteresis table (divided by the case's hysteresis_scale) read back gives the
    built H, also combined with coulomb_friction; a chain clutch's coulomb_torque stays symmetric."""
    from designcalc.app.diagnose import extended_case_text

    text = rt.case_text(rt.rig("B")).replace("[excitation]", "hysteresis_scale = 1.4\n\n[excitation]")
    case = parse_case(text)
    model = case.model
    cand = _candidate(model, scale=1.4)
    cf = next(c for c in mech.candidates(model, mech.Context(1e4, 100.0, 1000.0, ("III+",)), ("coulomb_friction",)))
    both = mech.combine(cf, cand)
    values = np.array([7.0, 2.3, 0.4])
    patch = mech.case_patch(both, model, values)
    assert set(patch) == {"friction.coulomb_torque", "damper.hysteresis"}
    back = parse_case(extended_case_text(case, patch, NAME, {}, ["m.csv"])).model
    want = both.build(model, values)
    assert back.coulomb_torque == pytest.approx(want.coulomb_torque, rel=1e-12)
    assert np.array_equal(back.damper.hysteresis_angles, want.damper.hysteresis_angles)
    assert np.allclose(back.damper.hysteresis_torques, want.damper.hysteresis_torques, rtol=1e-12)

    # a chain clutch with a coulomb_torque inside its H: only the damper's own friction is scaled
    import tomllib

    from designcalc.diagnosis.chainrig import ChainRig
    from designcalc.files.cases import case_from_document
    from designcalc.files.toml import dumps

    root = Path(__file__).resolve().parent.parent
    doc = tomllib.loads((root / "cases" / "saleh2015-a1-3dof.toml").read_text(encoding="utf-8"))
    next(c for c in doc["couplings"] if c["name"] == "clutch")["coulomb_torque"] = 6.0
    chain_case = case_from_document(doc)
    rig = ChainRig.from_chain(parse_case(dumps(doc)).model)
    ccand = _candidate(rig, coulomb=6.0)
    v = np.array([1.6, 0.5])
    cpatch = mech.case_patch(ccand, rig, v)
    assert "couplings.clutch.damper.hysteresis" in cpatch
    back = ChainRig.from_chain(parse_case(extended_case_text(chain_case, cpatch, NAME, {}, ["m.csv"])).model)
    built = ccand.build(rig, v)
    assert np.allclose(back.damper.hysteresis_torques, built.damper.hysteresis_torques, rtol=1e-12)
    assert built.damper.hysteresis(np.array([-0.5]))[0] == pytest.approx(6.0)  # T_c outside the friction: kept
    assert built.damper.hysteresis(np.array([math.radians(5.0)]))[0] == pytest.approx(6.0 + 1.6 * 40.0)


def test_an_asymmetric_record_names_the_asymmetry_over_the_level(tmp_path):
    """A drive ×1.5, coast ×0.7 truth (rig_truth): among the two hysteresis mechanisms the
    diagnosis names the asymmetry, both scales within max(3 SE, 2 %), held-out gain ≥ 0.5."""
    from designcalc.diagnosis.core import run_diagnosis
    from designcalc.files.measured import read_measured

    text, frame, lv = record(3, drive=1.5, coast=0.7)
    assert lv["theta_min"] < -math.radians(4.0) and lv["theta_max"] > math.radians(8.0)  # both sides visited
    csv = tmp_path / "run.csv"
    frame.to_csv(csv, index=False)
    r = run_diagnosis(parse_case(text).model, [read_measured(csv)], causes=("hysteresis_level", NAME))
    assert r.cause == NAME and r.causes == (NAME,)
    p = r.parameters()
    assert within(p["hysteresis_drive_scale"], 1.5), p
    assert within(p["hysteresis_coast_scale"], 0.7), p
    assert r.gain >= 0.5


# ------------------------------------------------------------------------------------------ slow
@pytest.mark.slow
def test_designcalc_diagnose_names_the_asymmetry_and_its_extended_case_simulates(tmp_path):
    """(a) the whole vocabulary through ``designcalc diagnose``: ``hysteresis_asymmetry`` named,
    both scales covered, held-out gain ≥ 0.5; (d) the extended case simulates with ``designcalc
    simulate`` and reproduces the extended model; (e) the report's equations show the mechanism."""
    import pandas as pd

    from designcalc.cli import main
    from designcalc.diagnosis.simulate import solve

    text, frame, _ = record(3, drive=1.5, coast=0.7)
    code, doc, out = diagnose(tmp_path, text, frame)
    assert code == 0
    assert doc["cause"] == NAME and doc.get("causes", [NAME]) == [NAME], (doc["cause"], doc.get("causes"))
    p = doc["parameters"]
    assert within(p["hysteresis_drive_scale"], 1.5) and within(p["hysteresis_coast_scale"], 0.7), p
    assert doc["gain"] >= 0.5
    extended = out / "extended_case.toml"
    ext_text = extended.read_text(encoding="utf-8")
    assert "hysteresis = [[" in ext_text and "hysteresis_asymmetry" in ext_text

    # (d) designcalc simulate runs the extended case; its response is the extended model's
    sim_out = tmp_path / "sim"
    assert main(["simulate", str(extended), "--out", str(sim_out)]) == 0
    got = pd.read_csv(sim_out / "timeseries.csv")
    model = parse_case(ext_text).model
    t = got["t [s]"].to_numpy()
    want = solve(model, t, float(t[-1]))
    assert np.allclose(got["theta [rad]"].to_numpy(), want[:, 0], rtol=0.0, atol=1e-9)
    nominal = parse_case(text).model
    theta = np.radians(np.linspace(-10.0, 16.0, 261))
    drive, coast = theta > math.radians(8.0), theta < -math.radians(3.7)  # beyond the blend across θ = 0
    assert np.all(model.damper.hysteresis(theta[drive]) > nominal.damper.hysteresis(theta[drive]))
    assert np.all(model.damper.hysteresis(theta[coast]) < nominal.damper.hysteresis(theta[coast]))

    # (e) the report prints the mechanism's equation
    from designcalc.app.diagnose import mechanism_equation

    latex, desc, cite, status = mechanism_equation(NAME)
    assert "s_{d}" in latex and status == "DERIVED" and cite.startswith("DERIVED")


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["symmetric", "null"])
def test_a_symmetric_change_names_the_level_and_a_null_record_nothing(tmp_path, kind):
    """(b) the hysteresis × 1.6 on both sides: ``hysteresis_level``, not the asymmetry (its extra
    parameter is penalised); (c) the nominal rig: no cause."""
    text, frame, _ = record(5, level=1.6 if kind == "symmetric" else 1.0)
    code, doc, _ = diagnose(tmp_path, text, frame)
    assert code == 0
    causes = doc.get("causes", [doc["cause"]])
    if kind == "symmetric":
        assert doc["cause"] == "hysteresis_level" and NAME not in causes, causes
        assert within(doc["parameters"]["hysteresis_scale"], 1.6)
    else:
        assert doc["cause"] == "none", causes
