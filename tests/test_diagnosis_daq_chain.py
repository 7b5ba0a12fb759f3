"""The chain diagnosis on records of the independent DAQ generator's 3-inertia rig (regressions).

Bug (fixed in designcalc/diagnosis/chainrig.py): a filtered torque channel's knots are moved
earlier by the channel's group delay (0.83 ms for a 4th-order Butterworth at fs/2.56), so the
measured forcing's release starts before t = 0; the chain rig then started in static equilibrium
under the already falling T(0) (≈ 50 N·m below the plateau T_o on a 2-ms release of 1650 N·m)
instead of under T_o, as the single-inertia model does (its static state is under
``excitation.initial_torque``). The baseline's initial damper twist was 5 mrad short: on a null
record of ``tests/daq_truth.py`` (rig S) its residual was 4–11 noise levels RMS and the diagnosis
named ``spline_compliance`` (a false discovery). Now the chain rests under the torque before the
first knot (:attr:`ChainRig.rest_time`) and the residual is at the noise level.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import daq_truth as dq  # noqa: E402

from designcalc.app.diagnose import read_runs  # noqa: E402
from designcalc.diagnosis.chainrig import ChainRig, simulate  # noqa: E402
from designcalc.diagnosis.simulate import measured, prepare_run, simulate_run  # noqa: E402
from designcalc.elements.excitation import TorqueTable  # noqa: E402
from designcalc.files.cases import load_case, parse_case  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def saleh_rig(first_knot: float) -> ChainRig:
    """The Saleh 3DOF case with a 2-ms release 1700 → 20 N·m starting at ``first_knot`` [s]."""
    rig = ChainRig.from_chain(load_case(ROOT / "cases" / "saleh2015-a1-3dof.toml").model)
    table = TorqueTable(np.array([first_knot, first_knot + 2e-3, 1.0]), np.array([1700.0, 20.0, 20.0]))
    return rig.with_excitation(table)


def test_chain_rests_under_the_plateau_when_the_release_starts_before_zero():
    """First knot at −0.8 ms: the static state (and the simulation's start) under T_o = 1700 N·m,
    not under T(0) = 1700 − 0.4 · 1680 N·m; with the first knot at t ≥ 0 nothing changes."""
    early = saleh_rig(-0.8e-3)
    assert early.rest_time == -0.8e-3
    d = early.damper
    assert float(d.elastic_torque(early.initial_angle) + d.hysteresis(early.initial_angle)) == pytest.approx(1700.0)
    t = np.arange(0.0, 0.01, 2e-4)
    theta, omega, _, _ = simulate(early, t, float(t[-1]))
    on_time = saleh_rig(0.0)
    assert on_time.rest_time == 0.0
    assert theta[0] == pytest.approx(on_time.measured_initial_angle, abs=1e-12)  # the same rest under T_o
    assert omega[0] == 0.0
    # the old start under T(0) = 1028 N·m would be ~0.07 rad lower
    fallen = dataclasses.replace(on_time.chain, loads=tuple(
        dataclasses.replace(ld, table=TorqueTable(np.array([0.0, 1.2e-3, 1.0]), np.array([1028.0, 20.0, 20.0])))
        for ld in on_time.chain.loads))
    assert theta[0] - ChainRig.from_chain(fallen).measured_initial_angle > 0.05
    # released 0.8 ms earlier: the arm is ahead of the on-time release (it moves toward lower θ)
    theta_on, _, _, _ = simulate(on_time, t, float(t[-1]))
    assert np.all(theta[5:] < theta_on[5:])


def test_daq_chain_null_record_baseline_residual_is_at_the_noise_level(tmp_path):
    """A null record of the DAQ generator's chain rig S (ω of the arm and the torque through
    4th-order Butterworth filters, truthful sidecar, 40–80 ms pre-trigger): the nominal chain's
    simulation through the record's chain (the forcing's knots moved earlier by the torque's
    group delay) leaves a residual of 0.85–1.2 times the recorded noise in every window (before
    the fix: 4–11 times)."""
    scn = next(s for s in dq.scenarios("full") if s.name == "S/chain/none/0")
    built = scn.build(tmp_path / "records")
    case_path = tmp_path / "case.toml"
    case_path.write_text(built["case_text"])
    case = load_case(case_path)
    (m,) = read_runs(case, built["files"])
    run = prepare_run(ChainRig.from_chain(case.model), m)
    assert run.model.excitation.times[0] < 0.0  # the filtered torque's knots were moved before t = 0
    sim = simulate_run(run, with_torque=False)
    r = measured(run, sim, "omega") - sim.omega
    sigma = built["truth"]["records"][0]["chains"]["omega"]["noise_recorded"]
    for lo, hi in ((0.0, 0.1), (0.1, 0.3), (0.3, 0.6), (0.6, 1.0), (1.0, 2.0)):
        sel = (sim.t >= lo) & (sim.t < hi)
        assert 0.85 <= float(np.sqrt(np.mean(r[sel] ** 2))) / sigma <= 1.2, (lo, hi)


@pytest.mark.slow
def test_daq_chain_null_record_is_diagnosed_none(tmp_path):
    """End to end (``designcalc diagnose``, as benchmarks/diagnosis_daq_suite.py): the null chain
    record gets no cause and the verdict ``explained`` (before the fix: ``spline_compliance``,
    partially explained)."""
    from designcalc.cli import main

    scn = next(s for s in dq.scenarios("full") if s.name == "S/chain/none/0")
    built = scn.build(tmp_path / "records")
    case_path = tmp_path / "case.toml"
    case_path.write_text(built["case_text"])
    assert parse_case(built["case_text"]).model is not None
    out = tmp_path / "out"
    code = main(["diagnose", str(case_path), "--measured", *map(str, built["files"]), "--out", str(out)])
    assert code in (0, None)
    doc = json.loads((out / "diagnosis.json").read_text())
    assert doc["cause"] == "none" and doc["verdict"] == "explained"
