"""Test campaigns (issue 24, item 5): several records of one rig (load levels, repeats) diagnosed
jointly and each alone, ``per_record`` of ``diagnosis.json``: the record's own causes, verdict,
gain and parameters, and whether they agree with the joint diagnosis; the records alone run on
the sweep's executor (:func:`designcalc.sweep.run_tasks`) with identical results on every one.

The records come from the independent truth rig (``tests/rig_truth.py``: its own equations,
integrator and sensors), at several load levels of one rig, each with its own hidden truth.
"""

from __future__ import annotations

import dataclasses
import io
import json
import operator

import numpy as np
import pytest

import rig_truth as rt
from designcalc.app import load_case
from designcalc.app.diagnose import (consistency, diagnose_case, diagnosis_model, per_record_findings, read_runs,
                                     record_jobs, record_line)
from designcalc.cli import ProgressBar, main
from designcalc.files import output_units as ou
from designcalc.sweep import run_tasks


def campaign(directory, loads, truths, seed=7):
    """Records of rig A at the load levels ``loads`` (factors of its initial torque), record k
    with the hidden truth ``truths[k]`` (:class:`rig_truth.Truth`; a callable of the stage damping
    c_s of the rig, β = c_s ω_o = 0.045); returns (case file, record files, c_s)."""
    rng = np.random.default_rng(seed)
    rig = dataclasses.replace(rt.rig("A", rng), pretrigger=0.05)
    _, w = rt.reference(rig)
    c_s = 0.045 / w
    directory.mkdir(parents=True, exist_ok=True)
    case = directory / "case.toml"
    case.write_text(rt.case_text(rig))
    files = []
    for k, (factor, truth) in enumerate(zip(loads, truths)):
        rg = dataclasses.replace(rig, initial_torque=rig.initial_torque * factor)
        t = rt.sample_times(rg)
        frame, _ = rt.measure(rg, rt.simulate(rg, truth(c_s), t), rt.Sensors(velocity_noise=0.006), rng)
        files.append(directory / f"R{k + 1}.csv")
        frame.to_csv(files[-1], index=False)
    return case, files, c_s


def stage_damping(c_s):
    return rt.Truth(stage_damping=c_s)


def stage_damping_and_friction(c_s):
    return rt.Truth(stage_damping=c_s, coulomb_torque=14.0)


class TTY(io.StringIO):
    def isatty(self):
        return True


def _units_cover(doc):
    leaves = [(p, v) for p, v in ou.leaves({"per_record": doc["per_record"]})
              if v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))]
    missing = []
    for parts, v in leaves:
        generic = ou.join([None if isinstance(p, int) else p for p in parts])
        if v is not None and generic not in doc["units"] and ou.join(list(parts)) not in doc["units"]:
            missing.append(generic)
    return missing


@pytest.fixture(scope="module")
def shared(tmp_path_factory):
    """Two load levels of one rig, both with the same hidden stage damping: the joint diagnosis
    through the command line (jobs=1, a progress bar on a fake terminal)."""
    root = tmp_path_factory.mktemp("campaign")
    case, files, c_s = campaign(root, (1.0, 0.85), (stage_damping, stage_damping))
    return case, files, c_s, root


# ------------------------------------------------------------------ fast: the comparison, the options
def _entry(causes, **params):
    return {"run": "R.csv", "cause": causes[0], "causes": list(causes), "verdict": "explained", "gain": 0.5,
            "gain_excess": 0.6, "parameters": {k: dict(v) for k, v in params.items()}, "error": None}


def test_consistency_needs_the_same_causes_and_parameters_within_three_combined_errors():
    joint = _entry(["stage_damping"], stage_damping={"value": 1.0e-3, "stderr": 3e-6, "unit": "s"})
    same = _entry(["stage_damping"], stage_damping={"value": 1.0e-3 + 1.2e-5, "stderr": 3e-6, "unit": "s"})
    c = consistency(same, joint)  # 1.2e-5 / (3e-6 sqrt 2) = 2.83 combined standard errors
    assert c["consistent"] and c["note"] is None and c["deviation"]["stage_damping"] == pytest.approx(2.828, abs=1e-3)
    far = _entry(["stage_damping"], stage_damping={"value": 1.0e-3 + 1.3e-5, "stderr": 3e-6, "unit": "s"})
    c = consistency(far, joint)  # 3.06 combined standard errors
    assert not c["consistent"] and "stage_damping" in c["note"] and "3.1 combined standard errors" in c["note"]
    more = _entry(["coulomb_friction", "stage_damping"], coulomb_torque={"value": 14.0, "stderr": 0.1, "unit": "N·m"},
                  stage_damping={"value": 1.0e-3, "stderr": 3e-6, "unit": "s"})
    c = consistency(more, joint)
    assert not c["consistent"]
    assert c["note"] == "names coulomb_friction + stage_damping, the joint diagnosis names stage_damping"
    assert consistency(_entry(["stage_damping", "coulomb_friction"]), _entry(["coulomb_friction", "stage_damping"])) \
        == {"consistent": True, "deviation": {}, "note": None}  # the order of importance may differ
    none = consistency(_entry(["none"]), joint)
    assert none["note"] == "names none, the joint diagnosis names stage_damping"
    stage = consistency(_entry(["stiffness_error"], stiffness_scale={"value": 1.1, "stderr": 0.01, "unit": "-",
                                                                     "stage": "I+"}),
                        _entry(["stiffness_error"], stiffness_scale={"value": 1.1, "stderr": 0.01, "unit": "-",
                                                                     "stage": "III+"}))
    assert not stage["consistent"] and "stage I+, the joint diagnosis in stage III+" in stage["note"]
    failed = consistency(dict(_entry(["none"]), error="too short"), joint)
    assert not failed["consistent"] and "too short" in failed["note"]


def test_the_default_jobs_are_serial_on_two_cpus_and_for_a_chain_rig():
    from designcalc.diagnosis.chainrig import ChainRig

    model = object()
    assert record_jobs(model, 3, cpus=2) == 1
    assert record_jobs(model, 3, cpus=8) == 3 and record_jobs(model, 12, cpus=8) == 8
    chain = ChainRig.__new__(ChainRig)
    assert record_jobs(chain, 3, cpus=8) == 1


def test_the_executor_runs_picklable_tasks_in_processes_as_in_this_process():
    tasks = [(k, (k,)) for k in range(7)]
    serial = list(run_tasks(operator.add, iter(tasks), jobs=1, shared=(10,)))
    assert serial == [(k, 10 + k) for k in range(7)]  # in the order of the tasks
    assert sorted(run_tasks(operator.add, iter(tasks), jobs=2, shared=(10,), window=3)) == serial


@pytest.mark.parametrize("args, option", [(["--jobs", "0"], "--jobs"), (["--jobs", "-2"], "--jobs")])
def test_bad_options_exit_2_naming_the_option(shared, capsys, args, option):
    case, files, _, root = shared
    code = main(["diagnose", str(case), "--measured", *map(str, files), "--out", str(root / "bad"), *args])
    err = capsys.readouterr().err
    assert code == 2 and option in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (root / "bad").exists()


def test_records_sharing_a_cause_are_consistent_and_printed(shared, monkeypatch, capsys):
    """Two load levels with the same hidden stage damping: the joint diagnosis and each record
    alone name stage_damping, explained, consistent (the record's c_s within 3 combined standard
    errors of the joint one); one line per record on stdout, the progress (record k/2) on the
    terminal's stderr only; every number of per_record has its unit."""
    import designcalc.cli.diagnose as cli

    case, files, c_s, root = shared
    tty = TTY()
    monkeypatch.setattr(cli, "ProgressBar", lambda what, unit: ProgressBar(what, unit, stream=tty))
    out = root / "out"
    assert main(["diagnose", str(case), "--measured", *map(str, files), "--out", str(out), "--jobs", "1"]) == 0
    stdout = capsys.readouterr().out
    doc = json.loads((out / "diagnosis.json").read_text())
    assert doc["causes"] == ["stage_damping"]
    rows = doc["per_record"]
    assert [r["run"] for r in rows] == [str(f) for f in files] == [p["run"] for p in doc["noise"]["per_run"]]
    for r in rows:
        assert r["causes"] == ["stage_damping"] and r["verdict"] == "explained" and r["consistent"], r
        assert r["note"] is None and r["error"] is None and abs(r["deviation"]["stage_damping"]) <= 3
        p = r["parameters"]["stage_damping"]
        assert set(p) == set(doc["parameters"]["stage_damping"]) and p["unit"] == "s"
        assert abs(p["value"] - c_s) <= max(3 * p["stderr"], 0.02 * c_s)
    for f in files:
        line = next(li for li in stdout.splitlines() if li.startswith(f"  {f.name} alone: "))
        assert "stage_damping (explained; stage_damping = " in line and " s ± " in line
        assert line.endswith("consistent with the joint diagnosis")
    assert "record" not in stdout.replace(" alone", "")
    assert "record 2/2" in tty.getvalue() and "diagnose records" in tty.getvalue()
    assert not _units_cover(doc)
    assert doc["units"]["per_record[].parameters.stage_damping.value"] == "s"


def test_no_per_record_omits_the_key(shared, capsys):
    case, files, _, root = shared
    out = root / "joint-only"
    assert main(["diagnose", str(case), "--measured", *map(str, files), "--out", str(out), "--no-per-record"]) == 0
    doc = json.loads((out / "diagnosis.json").read_text())
    assert "per_record" not in doc and not any(k.startswith("per_record") for k in doc["units"])
    assert " alone: " not in capsys.readouterr().out
    single = root / "single"  # one record: nothing to compare, no per_record
    assert main(["diagnose", str(case), "--measured", str(files[0]), "--out", str(single)]) == 0
    assert "per_record" not in json.loads((single / "diagnosis.json").read_text())


# ------------------------------------------------------------------ executors, an odd record
def test_local_processes_and_dask_give_the_serial_per_record_result(shared):
    """jobs=1 (this process, the candidate fits with the joint fit's workers), jobs=2 (spawned
    processes, each fitting serially) and a dask scheduler give identical per_record entries;
    progress is reported after each record."""
    case_file, files, _, _ = shared
    case = load_case(case_file)
    runs = read_runs(case, files)
    calls = []
    d = diagnose_case(case, files, runs=runs, per_record=True, jobs=1, executor=run_tasks,
                      record_progress=lambda done, total, label: calls.append((done, total, label)))
    serial = json.loads(json.dumps(d.document["per_record"]))
    assert calls[-1][:2] == (2, 2) and any("record 1/2" in c[2] for c in calls)
    options = dict(signal="auto", train_fraction=0.6, n_starts=2, hysteresis_scale=1.0, coulomb_torque=0.0)
    parallel = per_record_findings(diagnosis_model(case), runs, d.document, options, jobs=2, executor=run_tasks)
    assert json.loads(json.dumps(parallel)) == serial
    distributed = pytest.importorskip("distributed", reason="dask.distributed is in the dev extra")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        on_dask = per_record_findings(diagnosis_model(case), runs, d.document, options,
                                      dask_scheduler=cluster.scheduler_address, executor=run_tasks)
    assert json.loads(json.dumps(on_dask)) == serial


@pytest.mark.slow
def test_a_record_with_another_hidden_effect_is_not_consistent(tmp_path, capsys):
    """Three load levels with stage damping; the third (held out by the joint diagnosis) also has
    a dry friction of 14 N·m: the first two records alone agree with the joint diagnosis, the
    third names coulomb_friction (within 3 SE of 14 N·m) and is not consistent, with a note."""
    case, files, _ = campaign(tmp_path, (1.0, 0.85, 0.92), (stage_damping, stage_damping, stage_damping_and_friction))
    out = tmp_path / "out"
    assert main(["diagnose", str(case), "--measured", *map(str, files), "--out", str(out), "--jobs", "2"]) == 0
    stdout = capsys.readouterr().out
    doc = json.loads((out / "diagnosis.json").read_text())
    first, second, third = doc["per_record"]
    assert first["consistent"] and second["consistent"]
    assert "coulomb_friction" in third["causes"] and not third["consistent"]
    assert "names coulomb_friction" in third["note"] and "the joint diagnosis names" in third["note"]
    p = third["parameters"]["coulomb_torque"]
    assert abs(p["value"] - 14.0) <= max(3 * p["stderr"], 0.02 * 14.0)
    assert "R3.csv alone: " in stdout and "differs from the joint diagnosis: names coulomb_friction" in stdout
    assert record_line(third) in stdout
    assert not _units_cover(doc)
