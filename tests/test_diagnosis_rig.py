"""The diagnosis on records of an independent truth simulator (tests/rig_truth.py: its own
equations, scipy LSODA on a tanh-regularised rig, no designcalc code), as a rig writes them:
velocity and torque only or with the integrated angle, angle only, unknown initial state, noisy
torque, pre-trigger samples, several mechanisms at once, effects outside the vocabulary and a
flexible torsion arm. Each record goes through ``designcalc diagnose`` as a user runs it
(benchmarks/diagnosis_rig_suite.py, whose ``--quick`` suite the slow test below runs in full).

The acceptance figures of the issue: no false discovery (nothing hidden, a cause named), every
mechanism pair named, no out-of-vocabulary record called explained, the arm mode reported within
10 % of its frequency, parameter coverage |estimate − truth| ≤ 3 SE or 2 % in at least 90 %.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))


def _suite():
    spec = importlib.util.spec_from_file_location("diagnosis_rig_suite", ROOT / "benchmarks" / "diagnosis_rig_suite.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def suite():
    return _suite()


def _row(suite, name):
    import rig_truth as rt

    scn = next(s for s in rt.scenarios("quick") if s.name == name)
    row = suite.run_one(scn)
    row.update(suite.score(row))
    return row


def test_a_pair_of_mechanisms_is_named_with_its_parameters(suite):
    """Stage damping and Coulomb friction hidden together (rig B): both named, both covered, the
    extended model explains the record."""
    row = _row(suite, "B/stage_damping+coulomb_friction/0")
    assert row["exit_code"] == 0, row["error"]
    assert set(row["causes"].split("+")) == {"stage_damping", "coulomb_friction"}
    assert row["n_covered"] == row["n_parameters"] == 2
    assert row["verdict"] == "explained"


def test_the_nominal_rig_with_a_velocity_offset_is_none_and_the_offset_a_nuisance(suite):
    """A vibrometer offset of 0.3 σ on the nominal rig: no cause, the offset estimated within 3 SE."""
    row = _row(suite, "B/velocity_offset/0")
    assert row["exit_code"] == 0 and row["causes"] == "none"
    truth = json.loads(row["truth"])["velocity_offset"]
    est = json.loads(row["nuisance"])["velocity_offset"]
    assert abs(est["value"] - truth) <= 3 * est["stderr"]


def test_a_flexible_arm_is_reported_as_unexplained_structure(suite):
    """The torsion arm's own mode (a two-inertia truth) in the record: the residual oscillation at
    the arm frequency, within 10 %, and the record not called explained."""
    row = _row(suite, "A/flexible_arm/0")
    assert row["exit_code"] == 0
    assert row["arm_reported"], row["unexplained"]
    assert row["verdict"] != "explained"


@pytest.mark.slow
def test_quick_suite_meets_the_acceptance_figures(suite):
    """The whole quick suite (36 scenarios, both rigs): see the module docstring (the full suite,
    58 scenarios, is the benchmark's default run; its figures are in docs/diagnosis.md)."""
    import rig_truth as rt

    suite.warm_up()
    rows = []
    for scn in rt.scenarios("quick"):
        row = suite.run_one(scn)
        row.update(suite.score(row))
        rows.append(row)
    s = suite.summarise(pd.DataFrame(rows))
    assert s["failed_runs"] == 0
    assert s["single_correct"] == s["single_total"]
    assert s["false_discoveries_none"] == 0, s["confusion"]
    assert s["pairs_fully_named"] == s["pairs_total"]
    assert s["oov_called_explained"] == 0
    assert s["arm_mode_reported"] == s["arm_total"]
    assert s["parameter_coverage"] >= 0.9


def test_the_release_time_of_a_record_without_torque_is_a_nuisance(suite, tmp_path):
    """Without a torque column the case's excitation is used; a trigger 3 ms before the release
    (the ramp at t = +3 ms of the record) is fitted jointly with every model: the trigger delay
    within 3 SE, stage damping named and covered."""
    import rig_truth as rt

    from designcalc.cli import main

    scn = next(s for s in rt.scenarios("quick") if s.name == "A/stage_damping/0")
    text, frame, truth = scn.build()
    frame = frame.drop(columns=["torque"]).assign(t=frame["t"] + 0.003)
    (tmp_path / "case.toml").write_text(text)
    frame.to_csv(tmp_path / "run.csv", index=False)
    assert main(["diagnose", str(tmp_path / "case.toml"), "--measured", str(tmp_path / "run.csv"),
                 "--out", str(tmp_path / "out")]) == 0
    doc = json.loads((tmp_path / "out" / "diagnosis.json").read_text())
    assert doc["causes"] == ["stage_damping"]
    delay = doc["nuisance"]["trigger_delay"]
    assert abs(delay["value"] - 0.003) <= 3 * delay["stderr"] and delay["unit"] == "s"
    est, c_s = doc["parameters"]["stage_damping"], truth["stage_damping"]["stage_damping"]
    assert abs(est["value"] - c_s) <= max(3 * est["stderr"], 0.02 * c_s)
