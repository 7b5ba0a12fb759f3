"""The simulate command: outputs, contract keys, and bad inputs (exit 2, field named)."""

import json
import subprocess
import sys

import pandas as pd
import pytest

from designcalc.cli import main

from conftest import CASES

BASE = (CASES / "krak2016-single.toml").read_text()

METRIC_KEYS = {"natural_period", "clearance_angle", "p2p_alpha_norm", "t_ds_ss", "t_ss_ni",
               "impact_interval", "theta_initial", "theta_final"}


@pytest.mark.parametrize("name", ["krak2016-single", "krak2016-dual"])
def test_simulate_shipped_cases(tmp_path, name):
    case = CASES / f"{name}.toml"
    before = case.read_bytes()
    assert main(["simulate", str(case), "--out", str(tmp_path)]) == 0
    ts = pd.read_csv(tmp_path / "timeseries.csv")
    assert list(ts.columns) == ["t [s]", "theta [rad]", "omega [rad/s]", "alpha [rad/s^2]", "excitation [N*m]",
                                "damper_torque [N*m]"]  # the units in the header (docs/outputs.md)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert METRIC_KEYS <= set(metrics)
    assert len(metrics["p2p_alpha_norm"]) >= 6
    # the paper's regime sequence: DS, then SS, then NI, with SS->NI later than the measured 11.53
    assert [r["regime"] for r in metrics["regimes"]] == ["DS", "SS", "NI"]
    assert metrics["t_ss_ni"] > 11.53
    assert case.read_bytes() == before  # the case file is never modified
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries


def _run(tmp_path, text):
    case = tmp_path / "case.toml"
    case.write_text(text)
    proc = subprocess.run([sys.executable, "-m", "designcalc", "simulate", str(case), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True)
    return proc


@pytest.mark.parametrize("old, new, field", [
    ('J = "2.9 kg*m^2"', 'J = "-2.9 kg*m^2"', "inertia.J"),
    ('["8 deg", "500 N*m"]', '["7 deg", "500 N*m"]', "damper.elastic[5][0]"),
    ('["-6.7 deg", "-110 N*m"]', '["-6.7", "-110 N*m"]', "damper.elastic[1][0]"),
    ('\nzeta = 0.015', '\nzeta = nan', "damping.zeta"),
    ('\nzeta = 0.015', '\nzeta = 0.015\nfriction = 1', "damping.friction"),
    ('["16 deg", "20 N*m"]]', '["16 deg", "-20 N*m"]]', "damper.hysteresis[5][1]"),
    ('J = "2.9 kg*m^2"', 'J = "2.9 m"', "inertia.J"),
    ('initial_torque = "957.5 N*m"', 'initial_torque = "957.5 Nm"', None),
])
def test_bad_inputs_exit_2_with_field_named(tmp_path, old, new, field):
    assert old in BASE
    proc = _run(tmp_path, BASE.replace(old, new))
    if field is None:  # "Nm" is read as newton metre, not nanometre
        assert proc.returncode == 0, proc.stderr
        return
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1
    assert f"'{field}'" in lines[0]


def test_unknown_table_is_refused(tmp_path):
    proc = _run(tmp_path, BASE + '\n[bogus]\nx = 1\n')
    assert proc.returncode == 2 and "'bogus'" in proc.stderr


def test_output_never_overwrites_the_input(tmp_path):
    case = tmp_path / "metrics.json"
    case.write_text(BASE)
    before = case.read_bytes()
    assert main(["simulate", str(case), "--out", str(tmp_path)]) == 2
    assert case.read_bytes() == before


def test_compile_notice_once_also_off_a_terminal(monkeypatch):
    import io

    from designcalc import _jit

    monkeypatch.setattr(_jit, "_noticed", False)
    piped = io.StringIO()
    _jit.notice(piped)  # not a terminal (CI, a log file): one line all the same
    _jit.notice(piped)  # once per process
    assert piped.getvalue().count("\n") == 1 and "compiling the numerical kernels" in piped.getvalue()
    assert "\r" not in piped.getvalue() and "\x1b" not in piped.getvalue()


def test_progress_bar_plain_lines_off_a_terminal(monkeypatch):
    import io

    from designcalc.cli import ProgressBar

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setenv("DESIGNCALC_PROGRESS_SECONDS", "0")  # a line at every update
    piped = io.StringIO()
    bar = ProgressBar("report", "step", piped)
    bar(1, 3, "step")
    bar.close()
    assert piped.getvalue() == "designcalc: report: 1/3 steps (33 %), 0 s\n"  # CI, pipes, log files
    term = Terminal()
    bar = ProgressBar("diagnose", "fit", term)
    for k in range(4):
        bar(k, 3, f"fit {k}")
    bar(4, 6, "more fits planned")  # the total grows stage by stage
    assert bar._bar.total == 6 and bar._bar.n == 4
    bar.close()
    assert "diagnose" in term.getvalue() and "fit" in term.getvalue()
