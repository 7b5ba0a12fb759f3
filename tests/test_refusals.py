"""Refusals and leftovers (issue 26 item 7): every refusal is one line on stderr naming the field,
the value and what is allowed (exit 2), the command-line parser's included; a refused run leaves
its ``--out`` as it found it; resume removes the temporaries of an interrupted write."""

import subprocess
import sys

import pytest

from designcalc.cli import main

from conftest import CASES

SINGLE = CASES / "krak2016-single.toml"


def _one_error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("designcalc: error: "), err
    assert not any(c in err for c in "╭╰│─"), err  # no rich box
    return lines[0]


@pytest.mark.parametrize("argv, names", [
    (["uncertainty", str(SINGLE), "--samples", "1e9", "--out", "OUT"], ["--samples", "'1e9'", "integer"]),
    (["uncertainty", str(SINGLE), "--seed", "1.5", "--out", "OUT"], ["--seed", "'1.5'", "integer"]),
    (["sweep", str(SINGLE), "--jobs", "abc", "--out", "OUT"], ["--jobs", "'abc'", "integer"]),
    (["sweep", str(SINGLE), "--jobs=abc", "--out", "OUT"], ["--jobs", "'abc'", "integer"]),
    (["simulate", str(SINGLE)], ["--out", "required"]),
    (["simulate", "--out", "OUT"], ["CASE.toml", "required"]),
    (["damper", "fit"], ["LOOP.csv", "required"]),
    (["frobnicate"], ["'frobnicate'", "simulate", "uncertainty", "damper"]),
    (["damper", "frobnicate"], ["'frobnicate'", "fit"]),
    (["simulate", str(SINGLE), "--bogus", "--out", "OUT"], ["--bogus", "--out"]),
    (["sweep", str(SINGLE), "--out", "OUT", "--jobs"], ["--jobs", "INTEGER"]),
    (["simulate", str(SINGLE), "extra.toml", "--out", "OUT"], ["'extra.toml'", "CASE.toml"]),
])
def test_parser_errors_are_one_line_naming_option_value_allowed(tmp_path, capsys, argv, names):
    argv = [str(tmp_path / "out") if a == "OUT" else a for a in argv]
    assert main(argv) == 2
    captured = capsys.readouterr()
    line = _one_error_line(captured.err)
    for name in names:
        assert name in line, line
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_parser_error_one_line_in_a_subprocess(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "designcalc", "uncertainty", str(SINGLE), "--samples", "1e9",
                           "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    line = _one_error_line(proc.stderr)
    assert "--samples" in line and "'1e9'" in line
    assert proc.stdout == ""


@pytest.mark.parametrize("argv", [["--help"], ["simulate", "--help"], ["damper", "fit", "--help"], ["--version"]])
def test_help_and_version_still_exit_0(capsys, argv):
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert captured.out.strip() and not captured.err


def _tree(path):
    return sorted((str(p.relative_to(path)), p.read_bytes() if p.is_file() else None) for p in path.rglob("*"))


UQ = ["uncertainty", str(SINGLE), "--tolerance", "damper.hysteresis_scale=relative-normal:20%"]


def _unreachable(monkeypatch):
    """A scheduler that cannot be reached: the refusal comes after the lock and the manifest (the
    real one waits 20 s for the connection)."""
    import designcalc.sweep as sw
    from designcalc.errors import InputError

    def refuse(address):
        raise InputError("--dask-scheduler", address, "cannot connect to the scheduler (refused)")

    monkeypatch.setattr(sw, "connect_dask", refuse)


def _error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.startswith("designcalc: error")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_refused_uncertainty_leaves_out_as_found_and_the_corrected_run_starts(tmp_path, capsys, monkeypatch):
    """A study refused for its sample count wrote a lock and a manifest; the corrected run was then
    refused as 'a different study'."""
    out = tmp_path / "new" / "uq"  # not there: a refusal must not create it (nor its parent)
    assert main(UQ + ["--samples", "100", "--sensitivity", "sobol", "--out", str(out)]) == 2
    assert "power of 2" in _one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "new").exists()
    existing = tmp_path / "uq"
    existing.mkdir()
    (existing / "notes.txt").write_text("mine\n")
    before = _tree(existing)
    assert main(UQ + ["--samples", "100", "--sensitivity", "sobol", "--out", str(existing)]) == 2
    assert "power of 2" in _one_error_line(capsys.readouterr().err)
    assert _tree(existing) == before
    # refused after the lock was taken and the manifest written: an unreachable scheduler
    _unreachable(monkeypatch)
    assert main(UQ + ["--samples", "4", "--dask-scheduler", "tcp://127.0.0.1:1", "--out", str(existing)]) == 2
    assert "--dask-scheduler" in _error_line(capsys.readouterr().err)
    assert _tree(existing) == before
    assert main(UQ + ["--samples", "4", "--jobs", "1", "--out", str(existing)]) == 0, capsys.readouterr().err
    assert (existing / "summary.json").exists()


def test_refused_sweep_leaves_out_as_found(tmp_path, capsys, monkeypatch):
    _unreachable(monkeypatch)
    out = tmp_path / "sw"
    out.mkdir()
    before = _tree(out)
    assert main(["sweep", str(SINGLE), "--vary", "inertia.J=2.5:3.5:3", "--jobs", "1",
                 "--dask-scheduler", "tcp://127.0.0.1:1", "--out", str(out)]) == 2
    assert "--dask-scheduler" in _error_line(capsys.readouterr().err)
    assert _tree(out) == before
    assert main(["sweep", str(SINGLE), "--vary", "inertia.J=2.5:3.5:300", "--max-points", "10",
                 "--out", str(tmp_path / "never")]) == 2
    assert "--vary" in _one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "never").exists()


STALE = [".sweep.csv.k3j_9a2b.tmp", ".sweep.xlsx.q0w9e8r7.tmp", ".sweep.manifest.json.abcdefgh.tmp"]
FOREIGN = [".notes.txt.abcdefgh.tmp", "sweep.csv.tmp", ".sweep.csv.tmp", ".sweep.csv.toolongname.tmp", "mine.tmp"]


def test_resume_removes_the_temporaries_of_an_interrupted_write(tmp_path, capsys):
    """kill -9 during the final write left .sweep.csv.*.tmp and .sweep.xlsx.*.tmp that the resume
    kept. Only the atomic writer's own pattern (.NAME.XXXXXXXX.tmp of an output NAME) goes."""
    out = tmp_path / "sw"
    argv = ["sweep", str(SINGLE), "--vary", "inertia.J=2.5:3.5:2", "--jobs", "1", "--out", str(out)]
    assert main(argv) == 0
    for name in STALE + FOREIGN:
        (out / name).write_text("partial")
    assert main(argv) == 0, capsys.readouterr().err
    left = {p.name for p in out.iterdir()}
    assert not left & set(STALE)
    assert set(FOREIGN) <= left  # not ours: kept


def test_uncertainty_resume_removes_its_temporaries(tmp_path, capsys):
    out = tmp_path / "uq"
    argv = UQ + ["--samples", "4", "--jobs", "1", "--out", str(out)]
    assert main(argv) == 0
    stale = [".samples.parquet.a1b2c3d4.tmp", ".summary.json.zzzzzzzz.tmp", ".samples.csv.0_0_0_0_.tmp"]
    for name in stale + FOREIGN:
        (out / name).write_text("partial")
    assert main(argv) == 0, capsys.readouterr().err
    left = {p.name for p in out.iterdir()}
    assert not left & set(stale) and set(FOREIGN) <= left


# --------------------------------------------------------------- messages that name their real field
FREE = '[[free]]\npath = "damper.hysteresis_scale"\nlower = 0.5\nupper = 2.5\n'


def _refused(capsys, argv) -> str:
    assert main(argv) == 2
    return _one_error_line(capsys.readouterr().err)


def test_unknown_analysis_in_a_targets_file_lists_the_real_analyses(tmp_path, capsys):
    targets = tmp_path / "t.toml"
    targets.write_text(FREE + '[[target]]\nanalysis = "nonsense"\nmetric = "t_ss_ni"\nmax = 10\n')
    line = _refused(capsys, ["fit", str(SINGLE), "--targets", str(targets), "--out", str(tmp_path / "o")])
    assert "target[0].analysis" in line and "'nonsense'" in line and str(targets) in line
    assert "[]" not in line and "simulate" in line and "modal" in line, line


def test_new_on_an_unwritable_path_names_the_os_reason(tmp_path, capsys):
    import os

    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full on this system")
    line = _refused(capsys, ["new", "sdof-step", "--out", "/dev/full", "--force"])
    assert "'/dev/full'" in line and "cannot be written" in line and "directory" not in line, line
    line = _refused(capsys, ["new", "sdof-step", "--out", str(tmp_path)])  # a real directory
    assert "directory" in line


@pytest.mark.parametrize("old, new, field, value", [
    ('J = "2.9 kg*m^2"', 'J = "1e-9 kg*m^2"', "inertia.J", "1e-9"),
    ("[damper]\n", "[damper]\nelastic_scale = 1e10\n", "damper.elastic_scale", "10000000000.0"),
])
def test_out_of_proportion_step_case_names_file_field_value_range(tmp_path, capsys, old, new, field, value):
    text = SINGLE.read_text()
    assert old in text
    case = tmp_path / "case.toml"
    case.write_text(text.replace(old, new, 1))
    line = _refused(capsys, ["simulate", str(case), "--out", str(tmp_path / "o")])
    assert str(case) in line and f"'{field}'" in line and value in line.replace("e+", "e"), line
    assert "at least" in line or "at most" in line, line  # the allowed range


def test_chain_with_a_tiny_hub_inertia_blames_the_inertia(tmp_path, capsys):
    text = (CASES / "saleh2015-a1-3dof.toml").read_text()
    old = 'J = "0.02 kg*m^2"'
    assert old in text
    case = tmp_path / "chain.toml"
    case.write_text(text.replace(old, 'J = "1e-6 kg*m^2"', 1))
    line = _refused(capsys, ["simulate", str(case), "--out", str(tmp_path / "o")])
    assert "inertias[2].J" in line and "hub" in line and "damping" not in line.split(":")[1], line
    assert "at least" in line, line


@pytest.mark.parametrize("verb", ["diagnose", "report"])
def test_metrics_file_errors_name_the_option(tmp_path, capsys, verb):
    metrics = tmp_path / "m.toml"
    metrics.write_bytes(b"\xff\xfe[[target]]\n")
    line = _refused(capsys, [verb, str(SINGLE), "--measured-metrics", str(metrics), "--out", str(tmp_path / "o")])
    assert "'--measured-metrics'" in line and "TARGETS" not in line, line
    line = _refused(capsys, ["fit", str(SINGLE), "--targets", str(tmp_path / "missing.toml"), "--out",
                             str(tmp_path / "o")])
    assert "'--targets'" in line and "TARGETS'" not in line, line


def test_rerun_of_a_verb_removes_the_temporaries_of_its_interrupted_write(tmp_path, capsys):
    out = tmp_path / "sim"
    argv = ["simulate", str(SINGLE), "--out", str(out)]
    assert main(argv) == 0
    stale = [".metrics.json.a1b2c3d4.tmp", ".timeseries.csv.zz_zz_zz.tmp"]
    for name in stale + FOREIGN:
        (out / name).write_text("partial")
    assert main(argv) == 0, capsys.readouterr().err
    left = {p.name for p in out.iterdir()}
    assert not left & set(stale) and set(FOREIGN) <= left
