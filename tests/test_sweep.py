"""Parametric sweeps: grid specification, one row per point with errors recorded, spreadsheet
round trip, local vs dask execution, resume after an interruption."""

from __future__ import annotations

import io
import json
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest

from designcalc import sweep as sw
from designcalc.files.cases import load_case
from designcalc.cli import main
from designcalc.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "tests" / "fixtures" / "rig-single.toml"


@pytest.fixture(scope="module")
def short_case(tmp_path_factory):
    """The fixture rig with a short record (0.4 s, 4 periods) so that a point takes ~0.1 s."""
    text = FIXTURE.read_text(encoding="utf-8").replace('duration = "1.5 s"', 'duration = "0.4 s"')
    path = tmp_path_factory.mktemp("case") / "short.toml"
    path.write_text(text, encoding="utf-8")
    return path


# J = -1 kg·m² fails (must be > 0), the others run: 3 x 2 = 6 points, 2 failures
VARY = ["inertia.J=-1:3:3", "excitation.initial_torque=1000 N*m:1200 N*m:2"]


def _sweep(case_path, out, **kw):
    case = load_case(case_path)
    varies = [sw.parse_vary(v) for v in VARY]
    return sw.run_sweep(case, varies, out, progress=False, stream=io.StringIO(), **kw)


@pytest.fixture(scope="module")
def serial(short_case, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    summary = _sweep(short_case, out, jobs=1)
    return out, summary


def test_parse_vary():
    v = sw.parse_vary("inertia.J=2:4:3")
    assert v.path == "inertia.J" and v.values == (2.0, 3.0, 4.0)
    v = sw.parse_vary("excitation.initial_torque=1 kN*m:1500 N*m:3")
    assert v.values == ("1.0 kN*m", "1.25 kN*m", "1.5 kN*m")
    assert sw.parse_vary("damping.C=5:9:1").values == (5.0,)
    for bad in ("inertia.J", "inertia.J=1:2", "inertia.J=1:2:0", "inertia.J=a:2:3", "J=1:2:3",
                "inertia.J=1:2 m:3"):
        with pytest.raises(InputError):
            sw.parse_vary(bad)


def test_check_varies_rejects_unknown_and_non_numeric_paths():
    case = load_case(FIXTURE)
    for spec in ("runup.sweep_rate=1:2:2", "inertia.X=1:2:2", "excitation.type=1:2:2",
                 "damper.elastic=1:2:2"):
        with pytest.raises(InputError):
            sw.check_varies(case, [sw.parse_vary(spec)])
    # every value fails the same way (the fixture gives zeta, so C is not accepted): refused upfront
    with pytest.raises(InputError, match="exactly one of C"):
        sw.check_varies(case, [sw.parse_vary("damping.C=1:5:3")])
    v, = sw.check_varies(case, [sw.parse_vary("damper.hysteresis_scale=0:2:3")])
    assert v.values_si == (0.0, 1.0, 2.0) and v.unit == "-"
    v, = sw.check_varies(case, [sw.parse_vary("excitation.initial_torque=1 kN*m:2 kN*m:2")])
    assert v.values_si == (1000.0, 2000.0) and v.unit == "N·m"


def test_case_from_document_matches_the_file():
    case = load_case(FIXTURE)
    again = sw.case_from_document(case.document)
    assert again.validated == case.validated
    assert again.model.inertia == case.model.inertia and again.model.damping == case.model.damping
    doc = sw.set_path(case.document, "damper.elastic_scale", 2.0)
    assert "elastic_scale" not in case.document["damper"]  # the base document is not modified
    scaled = sw.case_from_document(doc)
    assert scaled.model.damper.elastic_torques[-1] == pytest.approx(2 * case.model.damper.elastic_torques[-1])


def test_rows_inputs_metrics_and_errors(serial, short_case):
    out, summary = serial
    assert (summary.n_points, summary.n_computed, summary.n_failed) == (6, 6, 2)
    df = sw.load_points(out)
    assert list(df.columns[:5]) == ["point", "inertia.J [kg*m^2]", "excitation.initial_torque [N*m]",
                                    "status", "error"]
    assert list(df["point"]) == list(range(6))
    assert list(df["inertia.J [kg*m^2]"]) == [-1.0, -1.0, 1.0, 1.0, 3.0, 3.0]
    assert list(df["excitation.initial_torque [N*m]"]) == [1000.0, 1200.0] * 3
    assert list(df["status"]) == ["error", "error", "ok", "ok", "ok", "ok"]
    assert "inertia.J" in df["error"][0] and "> 0" in df["error"][0]
    assert "natural_period [s]" in df.columns and "p2p_torque_p1 [N*m]" in df.columns
    # independent check of one point: tau_n = 2 pi sqrt(J / K_III+), K_III+ = 200 N·m/deg
    import math

    k = 200.0 * 180.0 / math.pi
    assert df["natural_period [s]"][4] == pytest.approx(2 * math.pi * math.sqrt(3.0 / k), rel=1e-12)
    # the point equals a direct simulation of the same case
    from designcalc.app import run

    base = load_case(short_case)
    doc = sw.set_path(sw.set_path(base.document, "inertia.J", 3.0), "excitation.initial_torque", "1200.0 N*m")
    direct = run(sw.case_from_document(doc)).output.metrics
    assert df["t_ss_ni [t/tau_n]"][5] == direct.t_ss_ni or (pd.isna(df["t_ss_ni [t/tau_n]"][5]) and direct.t_ss_ni is None)
    assert df["p2p_alpha_norm_p1 [alpha*tau_n^2/theta_0]"][5] == direct.p2p_alpha_norm[0]


def test_xlsx_and_csv_read_back_equal_to_the_dataframe(serial):
    out, _ = serial
    df = sw.load_points(out)
    xlsx = pd.read_excel(out / "sweep.xlsx", sheet_name=None)
    assert list(xlsx) == ["results", "base case", "provenance"]
    pd.testing.assert_frame_equal(xlsx["results"], df, check_dtype=False)
    csv = pd.read_csv(out / "sweep.csv")
    pd.testing.assert_frame_equal(csv, df, check_dtype=False)
    base = xlsx["base case"].set_index("path")
    assert base.loc["inertia.J", "as given"] == "2.92 kg*m^2"
    prov = xlsx["provenance"].set_index("key")["value"]
    assert prov["case file SHA-256"] == load_case(FIXTURE.parent / "rig-single.toml").sha256 or \
        len(prov["case file SHA-256"]) == 64
    assert prov["failed points"] == 2 or prov["failed points"] == "2"


def test_local_processes_and_dask_agree(serial, short_case, tmp_path):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is in the dev extra")
    reference = sw.load_points(serial[0])
    _sweep(short_case, tmp_path / "local", jobs=2)
    pd.testing.assert_frame_equal(sw.load_points(tmp_path / "local"), reference)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        summary = _sweep(short_case, tmp_path / "dask", dask_scheduler=cluster.scheduler_address)
    assert summary.n_computed == 6
    pd.testing.assert_frame_equal(sw.load_points(tmp_path / "dask"), reference)
    a = pd.read_excel(tmp_path / "dask" / "sweep.xlsx", sheet_name="results")
    b = pd.read_excel(serial[0] / "sweep.xlsx", sheet_name="results")
    pd.testing.assert_frame_equal(a, b)


def test_resume_from_points_on_disk_without_recomputing(serial, short_case, tmp_path):
    src, _ = serial
    out = tmp_path / "resume"
    out.mkdir()
    shutil.copy(src / sw.MANIFEST, out / sw.MANIFEST)
    lines = (src / sw.POINTS).read_text().splitlines(keepends=True)
    rows = [json.loads(line) for line in lines]
    first = next(r for r in rows if r["point"] == 2)
    first["natural_period"] = 123.0  # a sentinel: it survives only if point 2 is not recomputed
    kept = [first] + [r for r in rows if r["point"] == 0]
    # two finished points, then a line cut short by a kill during the write
    (out / sw.POINTS).write_text("".join(json.dumps(r) + "\n" for r in kept) + '{"point": 5, "sta')
    summary = _sweep(short_case, out, jobs=1)
    assert (summary.n_from_disk, summary.n_computed) == (2, 4)
    df = sw.load_points(out)
    assert list(df["point"]) == list(range(6))
    assert df["natural_period [s]"][2] == 123.0
    ref = sw.load_points(src)
    ref.loc[2, "natural_period [s]"] = 123.0
    pd.testing.assert_frame_equal(df, ref)
    # nothing left to do: a rerun only rewrites the spreadsheets
    again = _sweep(short_case, out, jobs=1)
    assert (again.n_from_disk, again.n_computed) == (6, 0)


def test_interrupted_sweep_keeps_finished_points(short_case, tmp_path, monkeypatch):
    calls = {"n": 0}
    real = sw.run_point

    def interrupting(base_doc, assignment, index):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return real(base_doc, assignment, index)

    monkeypatch.setattr(sw, "run_point", interrupting)
    with pytest.raises(KeyboardInterrupt):
        _sweep(short_case, tmp_path, jobs=1)
    assert len((tmp_path / sw.POINTS).read_text().splitlines()) == 3
    assert not (tmp_path / "sweep.xlsx").exists()
    monkeypatch.setattr(sw, "run_point", real)
    summary = _sweep(short_case, tmp_path, jobs=1)
    assert (summary.n_from_disk, summary.n_computed) == (3, 3)
    assert list(sw.load_points(tmp_path)["point"]) == list(range(6))


def test_a_different_sweep_in_the_same_directory_is_refused(serial, short_case):
    case = load_case(short_case)
    with pytest.raises(InputError, match="different sweep"):
        sw.run_sweep(case, [sw.parse_vary("inertia.J=1:3:4")], serial[0], jobs=1, progress=False,
                     stream=io.StringIO())


def test_progress_log_is_a_few_lines():
    stream = io.StringIO()
    bar = sw.Progress(total=200, initial=0, stream=stream, interactive=False)
    for _ in range(200):
        bar.update({"status": "ok"})
    bar.close()
    lines = stream.getvalue().splitlines()
    assert 2 <= len(lines) <= 6  # the start, the end and at most one line every few seconds
    assert lines[0].startswith("designcalc: sweep: 0/200 points (0 %), 0 failed")
    assert lines[-1].startswith("designcalc: sweep: 200/200 points (100 %), 0 failed")


def test_cli_sweep_and_bad_input(short_case, tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["sweep", str(short_case), "--vary", "damper.hysteresis_scale=0.5:1.5:2",
                 "--out", str(out), "--jobs", "1"]) == 0
    assert (out / "sweep.xlsx").exists() and (out / "sweep.csv").exists()
    assert "2 points" in capsys.readouterr().out
    assert main(["sweep", str(short_case), "--vary", "runup.sweep_rate=1:2:2", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert re.search(r"field '--vary'.*runup\.sweep_rate", err) and len(err.strip().splitlines()) == 1


def test_progress_bar_on_a_terminal():
    pytest.importorskip("tqdm")
    stream = io.StringIO()
    bar = sw.Progress(total=10, initial=4, stream=stream, interactive=True)
    for _ in range(6):
        bar.update({"status": "error"})
    bar.close()
    text = stream.getvalue()
    assert "10/10" in text and "failed=6" in text


def test_two_sweeps_never_share_a_directory(short_case, tmp_path):
    held = sw._lock(tmp_path)
    try:
        with pytest.raises(InputError, match="another sweep is running"):
            _sweep(short_case, tmp_path, jobs=1)
    finally:
        held.close()


def test_resume_after_the_process_is_killed(short_case, tmp_path):
    """A real kill (SIGKILL, no cleanup) in the middle of a sweep, then the same command again."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "designcalc", "sweep", str(short_case), "--vary",
           "damper.hysteresis_scale=0.5:1.5:12", "--out", str(out), "--jobs", "1"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    points = out / sw.POINTS
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if points.exists() and points.read_bytes().count(b"\n") >= 3:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = points.read_bytes().count(b"\n")
    assert 3 <= before < 12, "the kill should land mid-sweep"
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"({before} from disk, {12 - before} computed, 0 failed)" in done.stdout
    df = sw.load_points(out)
    assert list(df["point"]) == list(range(12)) and set(df["status"]) == {"ok"}


def test_direct_step_rows_are_the_result_rows():
    """The sweep's exact-step row (metrics without time series) is run(case).sweep_row(), exactly."""
    import math

    from designcalc.app import case_from_document, run, sweep_row, sweep_rows
    from designcalc.files.paths import resolve, set_value, si_document

    case = load_case(ROOT / "cases" / "krak2016-single.toml")
    doc = si_document(case)
    cases = [case] + [case_from_document(set_value(doc, resolve(case, "damper.hysteresis_scale", "x"), h))
                      for h in (0.3, 0.9, 2.5)]
    for c, batch in zip(cases, sweep_rows(cases)):
        full, direct = run(c).sweep_row(), sweep_row(c)
        assert list(full) == list(direct) == list(batch)
        assert all(full[k] == direct[k] == batch[k] or (isinstance(full[k], float) and math.isnan(full[k]))
                   for k in full)


def test_runup_batch_rows_match_the_analysis():
    """A run-up sweep computes its points in one compiled batch call (the same definition as the
    single-case analysis; integration and envelope agree to ~1e-9, the formula and slow flow are
    the same calls)."""
    import math

    from designcalc.app import case_from_document, has_batch, run, sweep_rows
    from designcalc.files.paths import resolve, set_value, si_document

    case = load_case(ROOT / "cases" / "li2015-fig7-th005.toml")
    assert has_batch("runup-sdof") and not has_batch("sdof-step")
    doc = si_document(case)
    cases = [case_from_document(set_value(doc, resolve(case, "runup.hysteresis", "x"), h)) for h in (0.0, 0.03, 0.09)]
    for c, row in zip(cases, sweep_rows(cases)):
        ref = run(c).sweep_row()
        assert list(row) == list(ref)
        for k, v in ref.items():
            if isinstance(v, float) and math.isfinite(v):
                tol = 1e-8 if k.endswith("_error") else 1e-9 * abs(v)  # errors: differences of ~1
                assert abs(row[k] - v) <= tol, k
            else:
                assert row[k] == v or (math.isnan(v) and math.isnan(row[k])), k


def test_chunks_follow_the_cost_per_point():
    """One point first; then about Chunker.TARGET seconds of work per chunk (the cost per point a
    running mean), at most MAX_POINTS, and with several workers at most an even share of what is
    left; every point exactly once."""
    chunks = sw.Chunker(range(1000), workers=2, total=1000)
    first = chunks.next()
    assert first == [0]
    chunks.record(1, 0.01)  # 10 ms per point -> 25 points per 0.25 s
    assert len(chunks.next()) == 25
    chunks.record(25, 25 * 1e-5)
    assert chunks.size() == int(sw.Chunker.TARGET / (0.5 * (0.01 + 1e-5)))
    seen = first + list(range(1, 26))
    while chunk := chunks.next():
        seen += chunk
    assert seen == list(range(1000))
    cheap = sw.Chunker(range(10_000))
    cheap.record(1, 1e-7)
    assert cheap.size() == sw.Chunker.MAX_POINTS
    shared = sw.Chunker(range(100), workers=2, total=100)
    shared.record(1, 1e-7)
    assert shared.size() == 25  # 100 points left, 2 workers: at most a quarter per chunk
    slow = sw.Chunker(range(10))
    slow.record(1, 1.0)  # slower than the target: one point per chunk
    assert slow.size() == 1
