"""The report's diagnosis section: present with --measured (with its cause, figures, tables,
fitted parameters and the cited equation of the winning mechanism), absent without it, and bad
measured data refused before anything is written."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import diagnosis_synth as synth  # noqa: E402

from designcalc.cli import main  # noqa: E402


def report_with_measured(d: Path, text: str, frame) -> Path:
    """Write the case and one measured run (run1.csv) under ``d`` and run ``designcalc report``
    with ``--measured``; returns the output directory."""
    case = d / "rig.toml"
    case.write_text(text, encoding="utf-8")
    csv = d / "run1.csv"
    frame.to_csv(csv, index=False)
    out = d / "out"
    assert main(["report", str(case), "--out", str(out), "--measured", str(csv)]) == 0
    return out


@pytest.fixture(scope="module")
def measured_report(tmp_path_factory):
    text, frame, truth = synth.scenario(11, "stage_damping", 0.01, 0.8)
    return report_with_measured(tmp_path_factory.mktemp("report-diag"), text, frame), truth


def test_report_with_measured_has_the_diagnosis_section(measured_report):
    out, truth = measured_report
    html = (out / "report.html").read_text(encoding="utf-8")
    assert 'id="diagnosis"' in html
    for expected in ("Model-discrepancy diagnosis", "cause: stage damping", "Findings", "1 measured run (",
                     "Overlay and residuals, run1.csv: measured", "Ranking of the candidate mechanisms",
                     "Fitted parameters of stage damping", "Standard error", "Saleh 2015, Eqs. 11–12",
                     "Kass &amp; Raftery 1995", "Held-out error"):
        assert expected in html, expected
    # the ranking lists every first-stage candidate and the baseline (the record is explained in
    # the first stage: the second stage is not fitted)
    from designcalc.diagnosis.mechanisms.base import second_stage

    from designcalc.labels import mechanism_label

    for cause in synth.MECHANISMS:  # the registry's vocabulary for a single inertia, with none
        if cause != "none":  # a ranking row starts with the mechanism's label (a variant adds its stage)
            assert (f'<td class="">{mechanism_label(cause)}' in html) != second_stage(cause), cause
    # the diagnosis section sits after the step-response results
    assert html.index('id="diagnosis"') > html.index('id="results"')
    pypdf = pytest.importorskip("pypdf", reason="pypdf is in the dev extra")
    reader = pypdf.PdfReader(str(out / "report.pdf"))
    text = "\n".join(p.extract_text() for p in reader.pages)
    assert "Model-discrepancy diagnosis" in text and "stage damping" in text


def test_report_bad_measured_file_exits_2(tmp_path, capsys):
    text, frame, _ = synth.scenario(11, "none", 0.01, 0.8)
    case = tmp_path / "rig.toml"
    case.write_text(text, encoding="utf-8")
    csv = tmp_path / "bad.csv"
    frame.iloc[:30].to_csv(csv, index=False)  # far shorter than one natural period
    out = tmp_path / "out"
    assert main(["report", str(case), "--out", str(out), "--measured", str(csv)]) == 2
    assert "bad.csv" in capsys.readouterr().err
    assert not (out / "report.html").exists()


@pytest.mark.slow
def test_chain_case_report_with_measured_names_the_worn_spline(tmp_path):
    """``designcalc report`` on the 3-inertia chain case with a measured run of a worn spline:
    the diagnosis section names ``spline_compliance`` with its cited equation (Saleh 2015, Eq. 6)
    and the fitted contact stiffness and free play."""
    text, frame, _ = synth.chain_scenario(7, "spline_compliance", 0.01)
    out = report_with_measured(tmp_path, text, frame)
    html = (out / "report.html").read_text(encoding="utf-8")
    for expected in ('id="diagnosis"', "cause: spline compliance and free play", "Saleh 2015, Eq. 6",
                     "spline contact stiffness K", "spline free play b", "Ranking of the candidate mechanisms"):
        assert expected in html, expected
    assert (out / "report.pdf").stat().st_size > 10_000


# ---- report takes every record option of diagnose (issue 26, item 5)

def _command(name):
    import typer.main

    from designcalc.cli import _register_verbs, app

    _register_verbs()
    return typer.main.get_command(app).commands[name]


def test_report_takes_every_record_option_of_diagnose_from_one_definition():
    from designcalc.cli.records import OPTIONS

    diagnose, report = _command("diagnose"), _command("report")
    own = {"case_file", "more", "measured", "measured_metrics", "seed", "out"}  # diagnose's own
    records = {p.name for p in diagnose.params} - own
    assert records == set(OPTIONS)  # every other option of diagnose is a record option
    report_params = {p.name: p for p in report.params}
    for p in diagnose.params:
        if p.name in records:  # the same flags, defaults and help in both verbs
            q = report_params[p.name]
            assert (q.opts, q.secondary_opts, q.default, q.help) == (p.opts, p.secondary_opts, p.default, p.help)


class _Stop(Exception):
    pass


def _diagnosis_arguments(monkeypatch, argv) -> dict:
    """The keyword arguments with which a verb calls diagnose_case (the diagnosis itself is not run)."""
    import designcalc.app.diagnose as app_diagnose

    seen = {}

    def fake(case, files, **kwargs):
        seen.update(kwargs, files=[Path(f).name for f in files])
        raise _Stop

    monkeypatch.setattr(app_diagnose, "diagnose_case", fake)
    monkeypatch.setenv("DESIGNCALC_DEBUG", "1")  # main re-raises instead of reporting an internal error
    with pytest.raises(_Stop):
        main(argv)
    return seen


def test_report_diagnoses_with_the_record_options_as_diagnose_does(tmp_path, monkeypatch):
    text, frame, _ = synth.scenario(11, "none", 0.01, 0.8)
    case = tmp_path / "rig.toml"
    case.write_text(text, encoding="utf-8")
    csv = tmp_path / "run1.csv"
    # the rig's DAQ names the speed channel ArmVelocity: read through --channel omega=ArmVelocity
    frame.rename(columns={"omega": "ArmVelocity"}).to_csv(csv, index=False)
    records = ["--channel", "omega=ArmVelocity", "--signal", "omega", "--holdout", "window",
               "--train-fraction", "0.5", "--starts", "1", "--no-per-record", "--jobs", "1"]
    by_report = _diagnosis_arguments(monkeypatch, ["report", str(case), "--out", str(tmp_path / "r"),
                                                   "--measured", str(csv), *records])
    by_diagnose = _diagnosis_arguments(monkeypatch, ["diagnose", str(case), "--out", str(tmp_path / "d"),
                                                     "--measured", str(csv), *records])
    assert (by_report["signal"], by_report["holdout"], by_report["train_fraction"], by_report["starts"],
            by_report["per_record"], by_report["jobs"]) == ("omega", "window", 0.5, 1, False, 1)
    (run,) = by_report["runs"]
    assert "omega" in run.measured  # the renamed channel was read as omega
    same = [k for k in by_diagnose if k not in ("runs", "progress", "record_progress")]
    assert {k: by_report[k] for k in same} == {k: by_diagnose[k] for k in same}
    assert run.omega.tolist() == by_diagnose["runs"][0].omega.tolist()


@pytest.mark.parametrize("argv, field", [
    (["--channel", "omega=ArmVelocity"], "--channel"),                  # a record option without records
    (["--measured", "RUN", "--signal", "torque"], "--signal"),
    (["--measured", "RUN", "--train-fraction", "0.95"], "--train-fraction"),
    (["--measured", "RUN", "--vibrometer", "1 m"], "--vibrometer"),
])
def test_report_refuses_bad_record_options_in_one_line(tmp_path, capsys, argv, field):
    text, frame, _ = synth.scenario(11, "none", 0.01, 0.8)
    case = tmp_path / "rig.toml"
    case.write_text(text, encoding="utf-8")
    frame.to_csv(tmp_path / "run1.csv", index=False)
    argv = [str(tmp_path / "run1.csv") if a == "RUN" else a for a in argv]
    out = tmp_path / "out"
    assert main(["report", str(case), "--out", str(out), *argv]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and f"'{field}'" in err[0], err
    assert not out.exists()
