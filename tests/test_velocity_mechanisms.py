"""The second-stage mechanisms ``quadratic_drag`` and ``stribeck_friction`` (velocity-dependent
laws of the single-inertia model, simulated by the event-located ODE path): their candidates and
case patches, the exclusion of ``stribeck_friction`` and ``coulomb_friction`` in the forward
selection, the second stage tried only when the first-stage vocabulary does not explain a
record, and their recovery on records of the independent rig simulator (tests/rig_truth.py, its
own equations and LSODA: the drag c_q θ̇|θ̇| and the Stribeck law with exponent 2, the law of
the model)."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import diagnosis_synth as synth  # noqa: E402

from designcalc.app.diagnose import extended_case_text  # noqa: E402
from designcalc.diagnosis import mechanisms as mech  # noqa: E402
from designcalc.diagnosis import run_diagnosis  # noqa: E402
from designcalc.diagnosis.mechanisms.base import excluded, second_stage  # noqa: E402
from designcalc.files.cases import parse_case  # noqa: E402
from designcalc.files.measured import read_measured  # noqa: E402

VELOCITY = ("quadratic_drag", "stribeck_friction")  # second stage: no closed form


def _context(model):
    k, w = synth.reference(model)
    return mech.Context(k, w, 1000.0, ("III+", "I+", "I-"), velocity_scale=6.0)


@pytest.mark.parametrize("cause", VELOCITY)
def test_candidate_builds_and_its_case_patch_round_trips_through_simulate(cause, tmp_path):
    """The case patch written to TOML and read back builds the same model as ``build``, and
    ``designcalc simulate`` runs the extended case (the located path)."""
    from designcalc.cli import main

    text = synth.case_text(synth.rig_parameters(np.random.default_rng(71)), duration=0.3)
    case = parse_case(text)
    model = case.model
    (cand,) = mech.candidates(model, _context(model), (cause,))
    assert cand.cause == cause and second_stage(cause)
    assert all(p.lower <= p.nominal <= p.upper for p in cand.parameters)
    value = np.array([p.lower + 0.37 * (p.upper - p.lower) for p in cand.parameters])
    if cause == "stribeck_friction":
        value = np.array([5.0, 15.0, 0.1])
    want = cand.build(model, value)
    assert want.velocity_dependent
    params = {p.name: {"value": float(v), "stderr": 0.0, "unit": p.unit} for p, v in zip(cand.parameters, value)}
    out = extended_case_text(case, mech.case_patch(cand, model, value), cause, params, ["m.csv"])
    back = parse_case(out).model
    for key in ("quadratic_drag", "coulomb_torque", "static_friction_torque", "stribeck_velocity",
                "stribeck_exponent", "damping", "inertia"):
        a, b = getattr(back, key), getattr(want, key)
        assert (a is None and b is None) or a == pytest.approx(b, rel=1e-12), key
    if cause == "stribeck_friction":
        assert (back.coulomb_torque, back.static_friction_torque, back.stribeck_velocity) == \
            pytest.approx((5.0, 15.0, 0.1), rel=1e-12)
        # a breakaway level below the kinetic one is the kinetic one (no stiction)
        low = cand.build(model, np.array([5.0, 2.0, 0.1]))
        assert low.static_friction_torque == low.coulomb_torque == 5.0
    path = tmp_path / "extended.toml"
    path.write_text(out)
    assert main(["simulate", str(path), "--out", str(tmp_path / "sim")]) == 0
    assert json.loads((tmp_path / "sim" / "metrics.json").read_text())["method"] == "located"


def test_chain_rigs_lack_them_and_say_why():
    rig = synth.chain_rig(synth.chain_case_text())
    k = float(rig.damper.stiffness(rig.initial_angle))
    ctx = mech.Context(k, math.sqrt(k / rig.inertia), 1600.0, ("III+",))
    for cause in VELOCITY:
        assert mech.candidates(rig, ctx, (cause,)) == []
        assert "chain" in mech.absent(rig)[cause]
    sdof = parse_case(synth.case_text(synth.rig_parameters())).model
    assert not set(VELOCITY) & set(mech.absent(sdof))


def test_stribeck_and_coulomb_friction_exclude_each_other():
    assert mech.mechanism("stribeck_friction").excludes == ("coulomb_friction",)
    assert excluded("coulomb_friction", {"stribeck_friction"}) and excluded("stribeck_friction", {"coulomb_friction"})
    assert not excluded("quadratic_drag", {"stribeck_friction", "stage_damping"})
    assert not excluded("viscous_damping", {"coulomb_friction"})
    # second stage: the velocity-dependent ones (no closed form) and hysteresis_asymmetry (it nests
    # hysteresis_level)
    assert [m.name for m in mech.mechanisms() if m.second_stage] == ["hysteresis_asymmetry", *VELOCITY]


def test_a_null_record_does_not_try_the_second_stage(tmp_path):
    """A record the first stage explains (rig_truth's nominal rig B): the second stage is never
    fitted."""
    import rig_truth as rt

    scn = next(s for s in rt.scenarios("quick") if s.name == "B/none/0")
    text, frame, _ = scn.build()
    csv = tmp_path / "none.csv"
    frame.to_csv(csv, index=False)
    result = run_diagnosis(parse_case(text).model, [read_measured(csv)])
    assert result.causes == ("none",) and result.verdict == "explained"
    tried = {f.cause for f in result.fits} | {c for step in result.steps for f in step for c in f.candidate.causes}
    assert not tried & {m.name for m in mech.mechanisms() if m.second_stage}


# ------------------------------------------------------------- records of the independent rig
def _suite():
    spec = importlib.util.spec_from_file_location("diagnosis_rig_suite", ROOT / "benchmarks" / "diagnosis_rig_suite.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
@pytest.mark.parametrize("name", ["A/quadratic_drag/0", "B/stribeck_friction/0"])
def test_rig_truth_record_is_named_with_its_parameters(name):
    """rig_truth's drag (c_q = 1.5–2.5 C/max|ω|) and Stribeck friction (T_st = 2.5–3.5 T_c,s,
    v_st = 0.05–0.2 rad/s) records through ``designcalc diagnose``: the mechanism alone named,
    every parameter within max(3 SE, 2 %) of the truth, held-out gain ≥ 0.5."""
    import rig_truth as rt

    suite = _suite()
    scn = next(s for s in rt.scenarios("quick") if s.name == name)
    row = suite.run_one(scn)
    assert row["exit_code"] == 0, row["error"]
    cause = scn.mechanisms[0]
    assert row["causes"] == cause
    truth = json.loads(row["truth"])[cause]
    params = json.loads(row["parameters"])
    for key, value in truth.items():
        est = params[key]
        assert abs(est["value"] - value) <= max(3 * est["stderr"], 0.02 * abs(value)), (key, est, value)
    assert row["gain"] >= 0.5
