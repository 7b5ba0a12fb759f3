"""The README's examples run as written (issue 26, item 5): the sections "Starting out" (new ->
size --write-case -> report) and "Trying it on measured data" (diagnose on the shipped step record,
damper fit on the shipped quasi-static loop), from a working directory holding the repository's
cases/, and print exactly the lines the README quotes. The shipped records are synthetic, made by
scripts/make_measured_examples.py from the independent generators tests/rig_truth.py and
tests/daq_truth.py, and say so."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from designcalc.cli import main

ROOT = Path(__file__).resolve().parents[1]
SECTIONS = ("Starting out", "Trying it on measured data")


def readme_steps() -> list[tuple[list[str], list[str]]]:
    """(command argv, the output lines the README quotes after it) of every ``designcalc`` command
    of the README's example sections, in order."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    steps = []
    for name in SECTIONS:
        body = re.search(rf"^## {re.escape(name)}\n(.*?)(?=^## |\Z)", text, re.S | re.M).group(1)
        for lang, block in re.findall(r"^```(\w*)\n(.*?)^```", body, re.S | re.M):
            if lang == "bash":
                steps += [(shlex.split(line)[1:], []) for line in block.splitlines()
                          if line.startswith("designcalc ")]
            else:  # what the command before it prints
                steps[-1][1].extend(line for line in block.splitlines() if line.strip())
    return steps


def test_the_readme_quotes_commands_and_their_output():
    steps = readme_steps()
    verbs = [argv[:2] if argv[0] == "damper" else argv[:1] for argv, _ in steps]
    assert verbs == [["new"], ["size"], ["report"], ["diagnose"], ["damper", "fit"]]
    assert [bool(out) for _, out in steps] == [False, False, False, True, True]


def test_the_shipped_records_are_readable_and_say_they_are_synthetic():
    from designcalc.app import load_case
    from designcalc.app.diagnose import read_runs
    from designcalc.files.loop import read_loop

    (run,) = read_runs(load_case(ROOT / "cases" / "krak2016-single.toml"),
                       [ROOT / "cases" / "krak2016-single-step.csv"])
    assert "omega" in run.measured and run.torque is not None
    assert run.acquisition.channels["omega"].filter == "butterworth"  # the sidecar was read
    sidecar = (ROOT / "cases" / "krak2016-single-step.meta.toml").read_text(encoding="utf-8")
    assert sidecar.startswith("# SYNTHETIC record, not a measurement") and "independent" in sidecar
    loop = read_loop(ROOT / "cases" / "datasheet-damper-loop.csv")
    assert len(loop.angle) > 5000
    # independent of designcalc: the script and the generators it uses import nothing of it
    for generator in ("scripts/make_measured_examples.py", "tests/rig_truth.py", "tests/daq_truth.py"):
        source = (ROOT / generator).read_text(encoding="utf-8")
        assert not re.search(r"^\s*(import|from) designcalc", source, re.M), generator


@pytest.mark.slow  # about a minute on 2 CPUs: a report (PDF), a diagnosis and a loop fit
def test_the_readme_examples_run_as_written(tmp_path, monkeypatch, capsys):
    (tmp_path / "cases").symlink_to(ROOT / "cases")  # "from the repository root", outputs in tmp
    monkeypatch.chdir(tmp_path)
    for argv, quoted in readme_steps():
        code = main(argv)
        captured = capsys.readouterr()
        assert code == 0, (argv, captured.err)
        printed = (captured.err + captured.out).splitlines()
        for line in quoted:
            assert line in printed, (argv, line, printed)
    html = (tmp_path / "out" / "my-rig-report" / "report.html").read_text(encoding="utf-8")
    for key in ("sizing", "results"):  # one report with the rig sizing and the step response
        assert f'<section class="section" id="{key}">' in html, key
