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

