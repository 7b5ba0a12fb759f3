"""The dimensional run-up (an engine start-up in engineering units through Li 2015, Eq. 7):
validation against the dimensionless model, the Eq. 7 lumping against the 4DOF chain, the measured
record against the profile it samples, and the bad measured files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.special import fresnel

from designcalc import load_case
from designcalc.app import run
from designcalc.cli import main
from designcalc.errors import InputError
from designcalc.runup.analysis import analyse_runup
from designcalc.runup.model import RunupParams
from designcalc.runup.startup import firing_cycle_speed, two_stage_of

CASES = Path(__file__).resolve().parents[1] / "cases"

# --- a linear damper under a constant-acceleration sweep with a constant firing amplitude --------
# I δ'' + C δ' + K δ = I θ_f'' + T_d with θ_f'' = α_m + a0 cos(n θ_m), θ_m = ω0 t + ½ α_m t²: exactly
# the dimensionless model θ'' + 2ζθ' + θ = γm + γa cos ψ on t̄ = ω1 t (Li 2015, Eqs. 7-10 [RECON])
I, K, ZETA, N = 0.04, 4000.0, 0.05, 2.0
W1 = math.sqrt(K / I)  # 316.2 rad/s
ABAR, GAMMA_A, DRAG = 2e-3, 1e-3, 2.0
OMEGA0, OMEGA1 = 0.3, 1.7  # firing frequency / ω1 at the start and the end
ALPHA_M = ABAR * W1 ** 2 / N  # mean flywheel acceleration [rad/s²]
W0 = OMEGA0 * W1 / N  # flywheel speed at t = 0 [rad/s]
DURATION = (OMEGA1 - OMEGA0) * W1 / (N * ALPHA_M)
A0 = GAMMA_A * K / I  # firing acceleration amplitude [rad/s²]
SAMPLE = 2e-4  # [s]: Ω h ≤ 0.11 rad over the record, 0.063 rad at resonance


def chirp_speed(t):
    """ω_f(t) = ω0 + α_m t + a0 ∫₀ᵗ cos(n(ω0 s + ½ α_m s²)) ds, in closed form (Fresnel integrals)."""
    c = N * ALPHA_M / 2.0
    s0 = W0 / ALPHA_M
    k = math.sqrt(2.0 * c / math.pi)
    S1, C1 = fresnel((np.asarray(t) + s0) * k)
    S0, C0 = fresnel(s0 * k)
    scale = math.sqrt(math.pi / (2.0 * c))
    d = c * s0 * s0
    integral = scale * (math.cos(d) * (C1 - C0) + math.sin(d) * (S1 - S0))
    return W0 + ALPHA_M * np.asarray(t) + A0 * integral


def write_chirp_case(tmp_path: Path, sample: float = SAMPLE, extra: str = "") -> Path:
    t = np.arange(0.0, DURATION + sample / 2, sample)
    w = chirp_speed(t)
    lines = ["time [s],speed [rad/s]"] + [f"{a:.10g},{b:.15g}" for a, b in zip(t, w)]
    (tmp_path / "chirp.csv").write_text("\n".join(lines) + "\n")
    C = 2 * ZETA * math.sqrt(K * I)
    case = f'''
[case]
id = "linear-chirp"
title = "linear damper, constant-acceleration sweep"
model = "chain"
[[inertias]]
name = "flywheel"
kind = "driven"
[inertias.motion]
type = "measured"
file = "chirp.csv"
order = {N}
[[inertias]]
name = "hub"
J = {I}
[[couplings]]
name = "clutch"
type = "clutch-damper"
a = "flywheel"
b = "hub"
[couplings.damper]
elastic = [[-1.0, {-K}], [1.0, {K}]]
stage_damping = {C / K!r}
[[loads]]
name = "drag"
type = "drag"
inertia = "hub"
torque = {DRAG}
[initial]
omega = {{ hub = {W0!r} }}   # co-rotating with the flywheel at t = 0 (no engagement shock)
[simulation]
duration = {float(t[-1])!r}
sample_period = {sample!r}
{extra}'''
    p = tmp_path / "chirp.toml"
    p.write_text(case)
    return p


@pytest.fixture(scope="module")
def chirp(tmp_path_factory):
    path = write_chirp_case(tmp_path_factory.mktemp("chirp"))
    case = load_case(path)
    return case, run(case, "runup").output


def test_linear_sweep_equals_the_dimensionless_model(chirp):
    """The dimensional run-up of a one-stage damper under a constant-acceleration sweep equals the
    dimensionless model of the same passage built by hand (Emax and Ωp mapped back)."""
    _, an = chirp
    by_hand = RunupParams(zeta=ZETA, stiffness_ratio=1.0, transition=1.0, preload=0.0, hysteresis=0.0,
                          mean_torque=(I * ALPHA_M + DRAG) / K, alternating_torque=GAMMA_A, sweep_rate=ABAR,
                          direction="up", start_frequency=OMEGA0, end_frequency=OMEGA1)
    ref = analyse_runup(by_hand)
    # the mapping reproduces the hand-built parameters: ζ, γm exactly; ᾱ and γa are measured from
    # the record (slope of Ω over ±3 periods; Hilbert envelope of the flywheel speed × Ω, first order
    # in α/Ω² ≈ 2e-3), Ω̄0 and Ω̄_end from the firing-cycle mean at the record's ends
    p = an.dimensionless.params
    assert p.zeta == pytest.approx(ZETA, rel=1e-9)
    assert p.mean_torque == pytest.approx(by_hand.mean_torque, rel=1e-3)
    assert p.sweep_rate == pytest.approx(ABAR, rel=1e-3)
    assert p.alternating_torque == pytest.approx(GAMMA_A, rel=2e-3)
    # the two integrations of the same equation: the staircase acceleration of the linearly
    # interpolated record changes the forcing's fundamental by sinc(Ωh/2) - 1 ≈ (Ωh)²/24 = 1.7e-4 at
    # resonance; the two envelopes are sampled differently (99 vs 32 samples per period there, parabolic
    # peak refinement, error ~ (π/32)² E''/E ≈ 1e-4 of the flat maximum); 1e-3 keeps a factor ≥ 5
    assert an.Emax == pytest.approx(ref.result.Emax, rel=1e-3)
    assert an.peak.frequency / W1 == pytest.approx(ref.result.Omega_p, rel=1e-3)
    assert an.peak.time * W1 == pytest.approx(ref.result.peak.time, rel=1e-3)
    # and the dimensionless model the analysis evaluates itself is that one
    assert an.dimensionless.result.Emax == pytest.approx(ref.result.Emax, rel=1e-3)


def test_linear_sweep_against_the_closed_form_slow_flow(chirp):
    """Independent of both integrators: the linear slow flow, Emax √ᾱ/γa = G(x), x = ζ/√ᾱ
    (docs/runup.md §3), within its second-order sweep correction 0.2√ᾱ ≈ 0.9 % (run-up: lower)."""
    from designcalc.runup.slowflow import slow_flow_peak

    _, an = chirp
    x = ZETA / math.sqrt(ABAR)
    first_order = GAMMA_A * slow_flow_peak(x).G / math.sqrt(ABAR)
    assert an.Emax / first_order - 1 == pytest.approx(-0.2 * math.sqrt(ABAR), abs=0.5 * 0.2 * math.sqrt(ABAR))


def test_runup_json_of_the_linear_sweep(chirp, tmp_path, capsys):
    case, an = chirp
    code = main(["runup", str(case.path), "--out", str(tmp_path / "o")])
    assert code == 0, capsys.readouterr().err
    doc = json.loads((tmp_path / "o" / "runup.json").read_text())
    assert doc["model"] == "chain" and doc["kind"] == "dimensional"
    assert doc["Emax_deg"] == pytest.approx(math.degrees(an.Emax), rel=1e-12)
    assert doc["firing_frequency_at_peak_hz"] == pytest.approx(an.peak.frequency / (2 * math.pi), rel=1e-12)
    assert doc["flywheel_speed_at_peak_rpm"] == pytest.approx(an.peak.frequency / N * 30 / math.pi, rel=1e-3)
    assert doc["dimensionless_applies"] is True and doc["notes"] == []
    assert all(k in doc["units"] for k in doc if isinstance(doc[k], float))
    import pandas as pd

    ts = pd.read_csv(tmp_path / "o" / "timeseries.csv")
    assert list(ts.columns) == ["t [s]", "theta [rad]", "envelope [rad]", "frequency [rad/s]",
                                "flywheel_speed [rad/s]", "mean_speed [rad/s]", "firing_frequency [rad/s]"]


def test_firing_cycle_mean_removes_the_fluctuation():
    """θ = θ_m + A sin(nθ_m) at constant mean speed: the firing-cycle mean is ω_m exactly (the
    fluctuation integrates to zero over one firing cycle), up to the linear interpolation of θ between
    samples (h²θ''/8 over one cycle: 1e-8 relative), one firing cycle away from the record's ends
    (where the cycles are shortened)."""
    t = np.linspace(0, 1, 20001)
    wm, n, A = 100.0, 2.0, 0.01
    theta = wm * t + A * np.sin(n * wm * t)
    speed = wm + A * n * wm * np.cos(n * wm * t)
    w = firing_cycle_speed(t, theta, speed, n)
    inner = (theta > theta[0] + 2 * math.pi / n) & (theta < theta[-1] - 2 * math.pi / n)
    assert np.max(np.abs(w[inner] / wm - 1)) < 1e-6


# --- Li 2015, Eq. 7: the lumping of the 4DOF chain -----------------------------------------------
@pytest.fixture(scope="module")
def truck_sdof():
    return run(load_case(CASES / "li2015-truck-sdof.toml"), "runup").output


@pytest.fixture(scope="module")
def measured():
    return run(load_case(CASES / "li2015-startup-measured.toml"), "runup").output


def test_eq7_lumping_of_the_4dof_chain_is_the_shipped_sdof(truck_sdof):
    """`runup` on the 4DOF truck lumps its transmission (Li 2015, Eq. 7) into the shipped SDOF case
    (tests/test_chain_cases.py checks that case against reduce_rigid) and gives the same answer."""
    a4, a1 = run(load_case(CASES / "li2015-truck-4dof.toml"), "runup").output, truck_sdof
    assert a4.rigid == ("input_shaft", "headset", "unloaded_pair") and a1.rigid == ()
    assert a4.inertia == pytest.approx(0.03575, rel=1e-12) and a4.drag_torque == pytest.approx(1.05, rel=1e-12)
    # the lumped chains differ from the shipped SDOF by the rounding of I_eq (1e-16): the same
    # events, an Emax within the integration tolerance amplified by the stick-slip (1e-6)
    assert a4.Emax == pytest.approx(a1.Emax, rel=1e-6)
    assert a4.peak.time == pytest.approx(a1.peak.time, abs=1e-6)


def test_measured_record_equals_the_profile_it_samples(truck_sdof, measured):
    """The shipped measured case samples the profile of li2015-truck-sdof every 1 ms
    (scripts/make_startup_csv.py). Linear interpolation of the speed changes the firing forcing's
    fundamental by (Ωh)²/24 = 1.2e-3 at the peak's 27.5 Hz; the rpm rounding (1e-3 rpm) adds 0.1 rad/s²
    of acceleration noise (1e-3 of the 90 rad/s² firing amplitude). 5e-3 keeps a factor of 3."""
    prof, meas = truck_sdof, measured
    assert meas.Emax == pytest.approx(prof.Emax, rel=5e-3)
    # the record is followed exactly: the flywheel speed equals the profile at the samples
    t = np.arange(0.0, 1.5, 1e-3)
    fw = load_case(CASES / "li2015-truck-sdof.toml").model.inertia("flywheel")
    rec = load_case(CASES / "li2015-startup-measured.toml").model.inertia("flywheel")
    a = np.array([fw.state(x)[1] for x in t])
    b = np.array([rec.state(x)[1] for x in t])
    assert np.max(np.abs(a - b)) < 1e-3 * math.pi / 30  # the rounding to 0.001 rpm


def test_li_case_names_where_the_dimensionless_model_departs(truck_sdof):
    an = truck_sdof
    assert not an.dimensionless_applies
    text = " ".join(an.notes)
    assert "asymmetric" in text and "stage I has hysteresis" in text
    two = two_stage_of(an.lumped.couplings[0].damper)
    assert two.stiffness_I == pytest.approx(203.68, rel=1e-4) and two.stiffness_II == pytest.approx(4000, rel=1e-6)
    assert two.transition == pytest.approx(math.radians(3), rel=1e-12) and two.preload == 0.0
    assert two.hysteresis == pytest.approx(8.0)


# --- bad measured files ----------------------------------------------------------------------------
def _case_with(tmp_path: Path, csv_text: str, order: str = "order = 2") -> Path:
    (tmp_path / "fw.csv").write_text(csv_text)
    text = (CASES / "li2015-startup-measured.toml").read_text()
    text = text.replace('file = "li2015-startup-measured.csv"', 'file = "fw.csv"').replace("order = 2 ", order + " ")
    p = tmp_path / "case.toml"
    p.write_text(text)
    return p


GOOD = "time [s],speed [rpm]\n0,0\n0.1,100\n0.2,200\n0.3,300\n0.4,400\n"


@pytest.mark.parametrize("csv_text, words", [
    ("time [s],rpm\n0,0\n0.1,1\n0.2,2\n0.3,3\n", ["speed [unit]", "rpm"]),                    # missing column
    ("time [s],speed [N*m]\n0,0\n0.1,1\n0.2,2\n0.3,3\n", ["speed", "N*m", "angular velocity"]),   # wrong dimension
    ("time [s],speed [Hz]\n0,0\n0.1,1\n0.2,2\n0.3,3\n", ["speed", "Hz"]),                         # ambiguous unit
    ("time [s],speed\n0,0\n0.1,1\n0.2,2\n0.3,3\n", ["speed", "unit"]),                             # no unit
    ("time [rpm],speed [rpm]\n0,0\n0.1,1\n0.2,2\n0.3,3\n", ["time", "rpm"]),                      # time unit
    ("time [s],speed [rpm]\n0,0\n0.2,1\n0.1,2\n0.3,3\n", ["time[2]", "row 4", "strictly increase"]),  # non-monotonic
    ("time [s],speed [rpm]\n0,0\n0.1,NaN\n0.2,2\n0.3,3\n", ["speed[1]", "row 3", "finite"]),     # NaN
    ("time [s],speed [rpm]\n0,0\n0.1,\n0.2,2\n0.3,3\n", ["speed[1]", "row 3"]),                   # empty cell
    ("time [s],speed [rpm]\n0,0\n0.1,1\n", ["too few"]),                                          # too short
])
def test_bad_measured_file_is_one_line_exit_2(tmp_path, capsys, csv_text, words):
    p = _case_with(tmp_path, csv_text)
    code = main(["runup", str(p), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "inertias[0].motion.file" in err and "fw.csv" in err
    for w in words:
        assert w in err, (w, err)
    assert not (tmp_path / "o").exists()


def test_measured_needs_a_firing_order_and_no_amplitude(tmp_path):
    with pytest.raises(InputError, match=r"inertias\[0\]\.motion\.order"):
        load_case(_case_with(tmp_path, GOOD, order="order = 0"))
    with pytest.raises(InputError, match=r"inertias\[0\]\.motion\.amplitude"):
        load_case(_case_with(tmp_path, GOOD, order='order = 2\namplitude = "1 deg"'))


def test_measured_file_is_relative_to_the_case_file(tmp_path, monkeypatch):
    p = _case_with(tmp_path, GOOD)
    monkeypatch.chdir("/")
    model = load_case(p).model
    assert model.inertia("flywheel").motion.speeds[-1] == pytest.approx(400 * math.pi / 30)


def test_runup_refuses_a_chain_without_a_startup_drive(tmp_path, capsys):
    code = main(["runup", str(CASES / "saleh2015-a1-3dof.toml"), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "firing order" in err and not (tmp_path / "o").exists()


# --- the report section and the sweep of a case with a record --------------------------------------
def test_report_has_the_startup_section_in_engineering_units(chirp):
    """The rendered HTML of a start-up case: E_max in deg, the time in s and ms, the speed in rpm, the
    firing frequency in Hz, the figures table, the reconstructed ([RECON]) Eq. 7 and Li 2015 with its DOI."""
    import re

    from designcalc.report import render_html
    from designcalc.report.render import significant

    case, an = chirp
    html = render_html(case)
    text = re.sub(r"<[^>]+>", " ", html).replace("\u00a0", " ")  # a number and its unit: no-break space
    assert "Start-up run-up in engineering units" in text
    assert f"{significant(math.degrees(an.Emax))} deg" in text
    assert f"{significant(an.peak.time)} s" in text and f"{significant(an.peak.time * 1e3)} ms" in text
    w_p = float(np.interp(an.peak.time, an.t, an.mean_speed))
    assert f"{significant(w_p * 30 / math.pi)} rpm" in text
    assert f"{significant(an.peak.frequency / (2 * math.pi))} Hz" in text
    assert "Li 2015, Eq. 7" in text and "reconstructed" in text  # the [RECON] tag in words
    assert "10.4271/2015-01-2179" in text
    assert "ᾱ = α/ω1²" in text and "data:image/svg+xml" in html
    # the dimensionless run-up section is not shown for a chain case, the modal section is
    assert "dimensionless start-up model, reconstructed" not in text


def test_sweep_of_a_case_with_a_record_reads_it_from_the_case_directory(tmp_path, monkeypatch):
    """Sweep points are documents without a file: the record's path is made absolute against the
    case's directory (files.paths.si_document)."""
    from designcalc.files.paths import si_document

    p = _case_with(tmp_path, GOOD)
    case = load_case(p)
    doc = si_document(case)
    assert doc["inertias"][0]["motion"]["file"] == str(tmp_path.resolve() / "fw.csv")
    assert case.document["inertias"][0]["motion"]["file"] == "fw.csv"  # the case itself is untouched
    monkeypatch.chdir("/")
    from designcalc.files.cases import case_from_document

    assert case_from_document(doc).model.inertia("flywheel").motion.speeds[-1] == pytest.approx(400 * math.pi / 30)


def test_damper_in_datasheet_stage_form_gives_the_same_run_up(tmp_path, measured):
    """The clutch damper of the measured start-up written as datasheet stages (docs/case-format.md):
    the same two-stage reading and the same answer. The stages carry the slopes of the breakpoint
    form's pieces; the stage form rebuilds the torques from them (rounded to 15 digits), so the curves
    agree to ~1e-15 relative, which the stick-slip may amplify; 1e-5 is far above that and far below
    any physical change."""
    text = (CASES / "li2015-startup-measured.toml").read_text()
    i = text.index("[couplings.damper]")
    j = text.index("[[loads]]")
    stages = '''[couplings.damper]
clearance = ["0 deg", "0 deg"]
hysteresis_convention = "amplitude"
[[couplings.damper.drive]]
stiffness = "203.68122495729244 N*m/rad"
to = "3 deg"
hysteresis = "2 N*m"
[[couplings.damper.drive]]
stiffness = "3999.99991357822 N*m/rad"
to = "10 deg"
hysteresis = "8 N*m"
[[couplings.damper.drive]]
stiffness = "30000.00139811447 N*m/rad"
to = "12 deg"
hysteresis = "8 N*m"
[[couplings.damper.coast]]
stiffness = "203.68122495729244 N*m/rad"
to = "-2 deg"
hysteresis = "2 N*m"
[[couplings.damper.coast]]
stiffness = "2999.9995668536526 N*m/rad"
to = "-6 deg"
hysteresis = "5 N*m"
[[couplings.damper.coast]]
stiffness = "30000.0013981145 N*m/rad"
to = "-8 deg"
hysteresis = "5 N*m"

'''
    (tmp_path / "li2015-startup-measured.csv").write_text((CASES / "li2015-startup-measured.csv").read_text())
    p = tmp_path / "stages.toml"
    p.write_text(text[:i] + stages + text[j:])
    a, b = measured, run(load_case(p), "runup").output
    for f in ("stiffness_I", "stiffness_II", "transition", "preload", "hysteresis"):
        assert getattr(b.two_stage, f) == pytest.approx(getattr(a.two_stage, f), rel=1e-9, abs=1e-12), f
    assert b.Emax == pytest.approx(a.Emax, rel=1e-5)
    assert b.peak.time == pytest.approx(a.peak.time, abs=1e-4)
