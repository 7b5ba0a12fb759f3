"""What the terminal shows (issue 26, item 4): every verb ends with its headline answer in two to
six lines on stdout, each number with a human label and its unit and no internal key; progress
lines on stderr when stdout and stderr are files, without control characters; one word per verdict.

The verbs run as a user runs them: a subprocess with stdout and stderr redirected to files.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import CASES
from designcalc.labels import mechanism_label, metric_label, parameter_label

#: snake_case words: a JSON key or a mechanism name, never a label
SNAKE = re.compile(r"(?<![\w])[a-z][a-z0-9]*_[a-z][a-z0-9_]*(?![\w])")
#: symbols of the papers that read like snake_case (Krak 2016's p_max, Li 2015's t_p)
SYMBOLS = {"p_max", "t_p"}
CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f]")  # anything but \t and \n


def _designcalc(tmp_path: Path, *args, env: dict | None = None, expect: int = 0) -> tuple[str, str]:
    """Run ``python -m designcalc ARGS`` with stdout and stderr redirected to files; (stdout, stderr)."""
    out, err = tmp_path / "stdout.txt", tmp_path / "stderr.txt"
    with open(out, "w") as fo, open(err, "w") as fe:
        code = subprocess.run([sys.executable, "-m", "designcalc", *map(str, args)], stdout=fo, stderr=fe,
                              stdin=subprocess.DEVNULL, env={**os.environ, **(env or {})}).returncode
    stdout, stderr = out.read_text(encoding="utf-8"), err.read_text(encoding="utf-8")
    assert code == expect, stderr
    return stdout, stderr


def _keys(doc, found=None) -> set[str]:
    """Every key (and text value naming a mechanism) of a JSON document, recursively."""
    found = set() if found is None else found
    if isinstance(doc, dict):
        for k, v in doc.items():
            found.add(str(k))
            _keys(v, found)
    elif isinstance(doc, list):
        for v in doc:
            _keys(v, found)
    return found


def _headline(stdout: str, *documents: Path, allowed: tuple = ()) -> list[str]:
    """The headline: the indented lines that end stdout, after the output-files line. Asserts two
    to six of them, no internal key of the verb's documents, no snake_case word."""
    lines = stdout.rstrip("\n").splitlines()
    head = []
    while lines and lines[-1].startswith("  "):
        head.insert(0, lines.pop().strip())
    assert lines, f"no output-files line before the headline:\n{stdout}"
    assert 2 <= len(head) <= 6, f"{len(head)} headline lines:\n{stdout}"
    text = "\n".join(head)
    keys = set()
    for path in documents:
        # lower-case keys (symbols of the papers, T_KII or J_A, are labels in their own right)
        keys |= {k for k in _keys(json.loads(path.read_text(encoding="utf-8"))) if SNAKE.fullmatch(k)}
    for word in SNAKE.findall(text):
        assert word in SYMBOLS or word in allowed, f"internal key {word!r} in the headline:\n{text}"
    for key in keys - SYMBOLS - set(allowed):
        assert not re.search(rf"(?<![\w.]){re.escape(key)}(?![\w])", text), f"key {key!r} in:\n{text}"
    assert not re.search(r"\d\.0+ (impacts|runs|points|stages|periods)\b", text), "a count as a float"
    assert "e+" not in text and "e-0" not in text and "^" not in text, text
    return head


def test_simulate_headline(tmp_path):
    stdout, _ = _designcalc(tmp_path, "simulate", CASES / "krak2016-single.toml", "--out", tmp_path / "out")
    head = _headline(stdout, tmp_path / "out" / "metrics.json")
    assert re.match(r"natural period τ_n: \d+(\.\d+)? ms", head[0])
    regimes = [line for line in head if "impacts (" in line]
    assert [line.split(":")[0] for line in regimes] == ["double-sided impacts (DS)", "single-sided impacts (SS)",
                                                        "no impacts (NI)"]
    assert all(" τ_n (" in line and " s" in line for line in regimes)  # normalized and in seconds
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert f"impacts: {len(metrics['impact_times'])};" in head[-1]  # a count, an integer


def test_size_headline_has_every_check(tmp_path):
    stdout, _ = _designcalc(tmp_path, "size", CASES / "krak2016-rig.toml", "--out", tmp_path / "out")
    head = _headline(stdout, tmp_path / "out" / "sizing.json")
    checks = json.loads((tmp_path / "out" / "sizing.json").read_text())["checks"]
    assert head[0] == f"design checks: {len(checks)} of {len(checks)} passed"
    text = "\n".join(head)
    assert len(re.findall(r" pass(?:;|$)", text, re.MULTILINE)) == len(checks)
    assert "natural period τ_n 126.4 ms ≈ 126.4 ms (± 1 %) pass" in text  # the value, the limit, the unit
    assert "kPa" in text and "N·m" in text and "°" in text


def test_size_headline_names_the_failed_check(tmp_path):
    case = tmp_path / "rig.toml"
    case.write_text((CASES / "krak2016-rig.toml").read_text().replace('min_flexural_frequency = "100 Hz"',
                                                                       'min_flexural_frequency = "2000 Hz"'))
    stdout, _ = _designcalc(tmp_path, "size", case, "--out", tmp_path / "out", expect=2)
    head = [line.strip() for line in stdout.splitlines()]  # the checks, then the refusal on stderr
    checks = json.loads((tmp_path / "out" / "sizing.json").read_text())["checks"]
    failed = [c for c in checks if not c["passed"]]
    assert failed and head[0] == f"design checks: {len(checks) - len(failed)} of {len(checks)} passed, {len(failed)} failed"
    text = "\n".join(head)
    assert len(re.findall(r" FAIL(?:;|$)", text, re.MULTILINE)) == len(failed)
    assert head[1].split(";")[0].endswith(" FAIL")  # the failed checks first


def test_modal_headline(tmp_path):
    stdout, _ = _designcalc(tmp_path, "modal", CASES / "krak2016-single.toml", "--out", tmp_path / "out")
    head = _headline(stdout, tmp_path / "out" / "modal.json")
    assert all(re.fullmatch(r"natural frequencies, stage [IV]+ (drive|coast|drive and coast): [\d., ]+ Hz", line)
               for line in head), head


def test_runup_headline(tmp_path):
    stdout, _ = _designcalc(tmp_path, "runup", CASES / "li2015-fig7-th005.toml", "--out", tmp_path / "out")
    head = _headline(stdout, tmp_path / "out" / "runup.json")
    assert head[0].startswith(metric_label("Emax")) and f"{metric_label('Omega_p')} = " in head[0]  # labels.json
    assert "ω_1" in head[0] and head[1].startswith(metric_label("Emax_formula")) and "%" in head[1]


def test_sweep_headline(tmp_path):
    stdout, _ = _designcalc(tmp_path, "sweep", CASES / "krak2016-single.toml", "--vary", "inertia.J=2.5:3.5:2",
                            "--out", tmp_path / "out", "--jobs", "1")
    head = _headline(stdout, tmp_path / "out" / "sweep.manifest.json")
    assert head[0] == "rows: 2 (2 without error, 0 failed)"
    assert re.fullmatch(re.escape(metric_label("t_ss_ni_s")) + r": [\d.]+ s to [\d.]+ s over 2 points", head[1])


def test_uncertainty_headline(tmp_path):
    stdout, _ = _designcalc(tmp_path, "uncertainty", CASES / "krak2016-single.toml",
                            "--tolerance", "damper.hysteresis_scale=relative-normal:20%", "--samples", "4",
                            "--limit", "t_ss_ni>12", "--out", tmp_path / "out", "--jobs", "1")
    head = _headline(stdout, tmp_path / "out" / "summary.json")  # the metric named in words, not as typed
    assert re.fullmatch(rf"probability of {re.escape(metric_label('t_ss_ni'))} > 12 τ_n: [\d.]+ % of 4 runs", head[0])
    assert re.fullmatch(rf"largest sensitivity of {re.escape(metric_label('t_ss_ni'))}: "
                        rf"{re.escape(parameter_label('damper.hysteresis_scale'))}, Spearman rank correlation ρ = [-+][\d.]+",
                        head[1])


def _loop(tmp_path: Path) -> Path:
    sys.path.insert(0, str(Path(__file__).parent))
    from test_damper_fit import DAMPERS, simulate_loop, write_loop

    angle, torque = simulate_loop(DAMPERS["clearance-preload"], 2, 8141)
    return write_loop(tmp_path / "loop.csv", angle, torque)


def test_damper_headlines(tmp_path):
    stdout, _ = _designcalc(tmp_path, "damper", "fit", _loop(tmp_path), "--out", tmp_path / "fit", "--stages", "3")
    head = _headline(stdout, tmp_path / "fit" / "damper_fit.json")
    assert re.match(r"stage 1: -?[\d.]+° to -?[\d.]+°, stiffness [\d.]+ N·m/° ± [\d.]+ %, hysteresis H [\d.]+ N·m",
                    head[0])
    assert head[-1].startswith("stages: 3 (as requested); residual RMS ") and "N·m" in head[-1]
    stdout, _ = _designcalc(tmp_path, "damper", "plot", CASES / "krak2016-single.toml", "--out", tmp_path / "plot")
    head = _headline(stdout)
    assert re.match(r"clutch damper: \d+ stages, stiffness [\d.]+ to [\d.]+ N·m/°, clearance", head[0])


@pytest.mark.slow
def test_fit_headline_says_why_a_target_is_not_met(tmp_path):
    """A natural period no inertia within the bounds gives (τ_n ∝ √J: J = 2 kg·m² gives 105 ms)."""
    targets = tmp_path / "targets.toml"
    targets.write_text('[[free]]\npath = "inertia.J"\nlower = "2 kg*m^2"\nupper = "4 kg*m^2"\n\n'
                       '[[target]]\nmetric = "natural_period"\nvalue = "50 ms"\n\n[fit]\ngenerations = 2\n')
    stdout, _ = _designcalc(tmp_path, "fit", CASES / "krak2016-single.toml", "--targets", targets,
                            "--out", tmp_path / "out")
    head = _headline(stdout, tmp_path / "out" / "fit.json")
    assert re.fullmatch(rf"fitted parameters: {re.escape(parameter_label('inertia.J'))} [\d.]+ kg·m² ± [\d.]+ % \(at a bound\)",
                        head[0])
    assert head[1] == "targets met: 0 of 1 (every limit is met, but some value targets are outside their tolerance)"
    assert re.match(r"not met: natural period τ_n [\d.]+ ms against 50 ms ± [\d.]+ µs \([\d.]+ σ off\)", head[2])


@pytest.mark.slow
def test_diagnose_headline(tmp_path):
    sys.path.insert(0, str(Path(__file__).parent))
    import diagnosis_synth as synth

    text, frame, _ = synth.scenario(41, "coulomb_friction", 0.01, 0.8)
    (tmp_path / "case.toml").write_text(text)
    frame.to_csv(tmp_path / "m.csv", index=False)
    stdout, _ = _designcalc(tmp_path, "diagnose", tmp_path / "case.toml", "--measured", tmp_path / "m.csv",
                            "--out", tmp_path / "out", "--starts", "1")
    head = _headline(stdout, tmp_path / "out" / "diagnosis.json")
    assert head[0] == f"cause: {mechanism_label('coulomb_friction')}"
    assert re.fullmatch(rf"fitted: {re.escape(parameter_label('coulomb_torque'))} [\d.]+ N·m ± [\d.]+ %", head[1])
    assert re.match(r"verdict: explained; gain on held-out data: [\d.]+ %; noise level [\d.]+ rad/s", head[2])


@pytest.mark.slow
def test_diagnose_metrics_headline(tmp_path):
    """Published metrics of a rig 5 % livelier than the case (as tests/output_samples.py makes them)."""
    _designcalc(tmp_path, "simulate", CASES / "krak2016-single.toml", "--out", tmp_path / "sim")
    doc = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    lines = ['[measurement]\nacceleration = "forward-difference"\n']
    for k in range(1, 4):
        v = 1.05 * doc["p2p_alpha_norm"][k - 1]
        lines.append(f'[[target]]\nmetric = "p2p_alpha_norm"\nindex = {k}\nvalue = {v!r}\nsigma = {0.02 * v!r}\n'
                     f'held_out = {"true" if k == 3 else "false"}\n')
    lines.append(f'[[target]]\nmetric = "t_ss_ni"\nvalue = {0.9 * doc["t_ss_ni"]!r}\nsigma = 0.2\nheld_out = true\n')
    metrics = tmp_path / "metrics.toml"
    metrics.write_text("\n".join(lines))
    stdout, _ = _designcalc(tmp_path, "diagnose", CASES / "krak2016-single.toml", "--measured-metrics", metrics,
                            "--out", tmp_path / "out")
    head = _headline(stdout, tmp_path / "out" / "diagnosis.json")
    out = json.loads((tmp_path / "out" / "diagnosis.json").read_text())
    assert head[0].startswith("cause: ")
    assert any(line.startswith(f"verdict: {out['verdict']}; gain on the held-out metrics: ") for line in head)
    if out["unexplained"]:
        assert head[-1].startswith("missed by more than 2 σ: ") and "period 1" in head[-1]


@pytest.mark.slow
def test_report_headline_is_the_case_headline(tmp_path):
    stdout, _ = _designcalc(tmp_path, "report", CASES / "krak2016-single.toml", "--out", tmp_path / "out")
    head = _headline(stdout)
    sim, _ = _designcalc(tmp_path, "simulate", CASES / "krak2016-single.toml", "--out", tmp_path / "sim")
    assert head == _headline(sim)  # the report's own simulation, as simulate prints it
    assert "report.html" in stdout and "report.pdf" in stdout


# ------------------------------------------------------------------------------ progress
PLAIN = re.compile(r"designcalc: (\w+): (\d+/\d+ \w+ \(\d+ %\), )?(\d+ failed, )?\d+ s")


def _progress(stderr: str, verb: str) -> list[str]:
    assert not CONTROL.search(stderr), repr(stderr)  # no \r, no escape sequences
    lines = [line for line in stderr.splitlines() if line.startswith(f"designcalc: {verb}: ")]
    assert lines, stderr
    assert all(PLAIN.fullmatch(line) for line in lines), lines
    return lines


def test_progress_lines_off_a_terminal_with_counts(tmp_path):
    """DESIGNCALC_PROGRESS_SECONDS=0: a line at every update, so no slow job is needed."""
    _, stderr = _designcalc(tmp_path, "sweep", CASES / "krak2016-single.toml", "--vary", "inertia.J=2.5:3.5:3",
                            "--out", tmp_path / "out", "--jobs", "1", env={"DESIGNCALC_PROGRESS_SECONDS": "0"})
    lines = _progress(stderr, "sweep")
    assert any(line.startswith("designcalc: sweep: 1/3 points (33 %), 0 failed, ") for line in lines)
    assert lines[-1].startswith("designcalc: sweep: 3/3 points (100 %), 0 failed, ")


def test_progress_heartbeat_off_a_terminal(tmp_path):
    """A job with no count (one run-up) writes the time running while it works."""
    _, stderr = _designcalc(tmp_path, "runup", CASES / "li2015-fig7-th005.toml", "--out", tmp_path / "out",
                            env={"DESIGNCALC_PROGRESS_SECONDS": "0.01"})
    assert re.fullmatch(r"designcalc: runup: \d+ s", _progress(stderr, "runup")[0])


def test_progress_display_in_process():
    """The one progress display: plain lines off a terminal, none at the default interval for a
    short job, tqdm on a terminal."""
    import io

    from designcalc.app.progress import Progress

    quiet = io.StringIO()
    p = Progress("report", "step", quiet)
    p(1, 3)
    p.close()
    assert quiet.getvalue() == ""  # shorter than the first delay: nothing

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    term = Terminal()
    p = Progress("diagnose", "fit", term)
    p(1, 3, "fit 1")
    p(4, 6, "more fits planned")  # the total grows stage by stage
    assert p._bar.total == 6 and p._bar.n == 4
    p.close()
    assert "diagnose" in term.getvalue()


# ------------------------------------------------------------------------------ verdicts
def test_one_word_per_verdict():
    """'partially explained' (diagnosis.json, a contract other tools read) in both diagnoses."""
    from designcalc.diagnosis.published import metrics_verdict
    from designcalc.diagnosis.residuals import PARTIALLY_EXPLAINED

    assert PARTIALLY_EXPLAINED == "partially explained"
    assert metrics_verdict(named=True, missed=True) == PARTIALLY_EXPLAINED
    assert metrics_verdict(named=True, missed=False) == "explained"
    assert metrics_verdict(named=False, missed=True) == "unexplained"
    package = Path(__file__).resolve().parents[1]
    for path in list((package / "designcalc").rglob("*.py")) + list((package / "docs").rglob("*.md")):
        assert "partly explained" not in path.read_text(encoding="utf-8"), path
