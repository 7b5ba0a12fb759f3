"""Acquisition metadata of measured records: the ``[measurement]`` table of a case and of a record's
sidecar ``RUN.meta.toml`` (designcalc.files.acquisition), read, validated and attached to each run
by ``read_runs`` (docs/case-format.md, "Measurement chain")."""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from designcalc.app import load_case
from designcalc.app.diagnose import default_final_angle, read_runs, vibrometer_geometry
from designcalc.cli import main
from designcalc.errors import InputError
from designcalc.files.acquisition import parse_measurement, read_acquisition, sidecar_path
from designcalc.files.cases import parse_case
from designcalc.files.measured import read_measured
from designcalc.signals.measurement import VibrometerGeometry, vibrometer_to_motion

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "cases" / "krak2016-single.toml"
DEG = math.pi / 180


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """``simulate``'s timeseries.csv of the shipped single-inertia case (a valid record)."""
    d = tmp_path_factory.mktemp("sim")
    assert main(["simulate", str(CASE), "--out", str(d / "sim")]) == 0
    return d / "sim" / "timeseries.csv"


def _copy(record: Path, where: Path, name: str = "RUN.csv", meta: str | None = None) -> Path:
    where.mkdir(parents=True, exist_ok=True)
    path = where / name
    path.write_bytes(record.read_bytes())
    if meta is not None:
        sidecar_path(path).write_text(meta)
    return path


# ------------------------------------------------------------------ parsing

def test_every_key_with_units():
    acq = parse_measurement({
        "omega": {"filter": "butterworth", "order": 4, "cutoff": "0.5 kHz", "delay": "1.5 ms",
                  "noise": "1 deg/s", "resolution": "0.01 rad/s", "gain": 1.02, "gain_uncertainty": 0.01},
        "theta": {"noise": "0.001 deg", "resolution": "0.0001 rad"},
        "alpha": {"filter": "fir", "taps": [0.1, 0.2, 0.4, 0.2, 0.1], "noise": "2 rad/s^2"},
        "torque": {"filter": "Butterworth", "order": 2, "cutoff": "200 Hz", "noise": "0.5 kN*m", "gain": "1.0"},
        "u_dot": {"noise": "0.02 mm/s", "resolution": "1e-6 m/s", "delay": 0.002},
        "vibrometer": {"laser_radius": "450 mm", "initial_arm_angle": "12 deg", "final_arm_angle": "10 deg",
                       "final_angle": "3.1 deg"},
    }, "x.toml")
    om = acq.channel("omega")
    assert (om.filter, om.order, om.cutoff, om.delay) == ("butterworth", 4, pytest.approx(500.0), pytest.approx(1.5e-3))
    assert om.noise == pytest.approx(DEG) and om.resolution == pytest.approx(0.01)
    assert (om.gain, om.gain_uncertainty) == (1.02, 0.01) and om.where == "measurement.omega"
    assert acq.channel("theta").noise == pytest.approx(1e-3 * DEG) and acq.channel("theta").filter == "none"
    assert acq.channel("alpha").taps == (0.1, 0.2, 0.4, 0.2, 0.1) and acq.channel("alpha").noise == 2.0
    tq = acq.channel("torque")
    assert (tq.filter, tq.order, tq.cutoff, tq.noise, tq.gain) == ("butterworth", 2, 200.0, pytest.approx(500.0), 1.0)
    ud = acq.channel("u_dot")
    assert (ud.noise, ud.resolution, ud.delay) == (pytest.approx(2e-5), 1e-6, 0.002)
    v = acq.vibrometer
    assert (v.laser_radius, v.initial_arm_angle, v.final_arm_angle, v.final_angle) == pytest.approx(
        (0.45, 12 * DEG, 10 * DEG, 3.1 * DEG))
    assert acq.sources == ("x.toml",)
    # defaults: an empty channel table is the default chain; an absent geometry's final angle is None
    acq = parse_measurement({"omega": {}, "vibrometer": {"laser_radius": 0.45, "initial_arm_angle": 0.2,
                                                         "final_arm_angle": 0.17}})
    om = acq.channel("omega")
    assert (om.filter, om.delay, om.noise, om.resolution, om.gain, om.gain_uncertainty) == ("none", 0.0, None, None,
                                                                                          1.0, 0.0)
    assert acq.vibrometer.final_angle is None


@pytest.mark.parametrize("table, field", [
    ({"omega": {"filter": "bessel"}}, "measurement.omega.filter"),
    ({"omega": {"filter": "butterworth", "order": 4, "cutoff": 500}}, "measurement.omega.cutoff"),
    ({"omega": {"filter": "butterworth", "order": 4, "cutoff": "500"}}, "measurement.omega.cutoff"),
    ({"omega": {"filter": "butterworth", "order": 4, "cutoff": "5 rad"}}, "measurement.omega.cutoff"),
    ({"omega": {"filter": "butterworth", "order": 4, "cutoff": "3000 rpm"}}, "measurement.omega.cutoff"),
    ({"omega": {"filter": "butterworth", "order": 4, "cutoff": "300 rad/s"}}, "measurement.omega.cutoff"),
    ({"omega": {"filter": "butterworth", "order": 4, "cutoff": "-5 Hz"}}, "measurement.omega.cutoff"),
    ({"omega": {"filter": "butterworth", "cutoff": "5 Hz"}}, "measurement.omega.order"),
    ({"omega": {"filter": "butterworth", "order": 9, "cutoff": "5 Hz"}}, "measurement.omega.order"),
    ({"omega": {"filter": "butterworth", "order": 4.0, "cutoff": "5 Hz"}}, "measurement.omega.order"),
    ({"omega": {"filter": "butterworth", "order": 4, "cutoff": "5 Hz", "taps": [1.0]}}, "measurement.omega.taps"),
    ({"omega": {"filter": "fir", "order": 3, "taps": [1.0]}}, "measurement.omega.order"),
    ({"omega": {"filter": "fir"}}, "measurement.omega.taps"),
    ({"omega": {"filter": "fir", "taps": [1.0, "x"]}}, "measurement.omega.taps[1]"),
    ({"omega": {"filter": "fir", "taps": [1.0, -1.0]}}, "measurement.omega.taps"),
    ({"omega": {"cutoff": "5 Hz"}}, "measurement.omega.cutoff"),
    ({"omega": {"cutof": "5 Hz"}}, "measurement.omega.cutof"),
    ({"omega": {"delay": "5 rad"}}, "measurement.omega.delay"),
    ({"omega": {"delay": "-1 ms"}}, "measurement.omega.delay"),
    ({"omega": {"noise": "0.1 m/s"}}, "measurement.omega.noise"),
    ({"theta": {"resolution": "1 rad/s"}}, "measurement.theta.resolution"),
    ({"torque": {"noise": "1 N*m/deg"}}, "measurement.torque.noise"),
    ({"u_dot": {"noise": "1 rad/s"}}, "measurement.u_dot.noise"),
    ({"omega": {"gain": 0}}, "measurement.omega.gain"),
    ({"omega": {"gain": "1 %"}}, "measurement.omega.gain"),
    ({"omega": {"gain_uncertainty": 0.9}}, "measurement.omega.gain_uncertainty"),
    ({"speed": {}}, "measurement.speed"),
    ({"omega": 3}, "measurement.omega"),
    ({"vibrometer": {"laser_radius": "-0.45 m", "initial_arm_angle": "12 deg", "final_arm_angle": "10 deg"}},
     "measurement.vibrometer.laser_radius"),
    ({"vibrometer": {"laser_radius": "0.45 m", "initial_arm_angle": "12 deg"}},
     "measurement.vibrometer.final_arm_angle"),
    ({"vibrometer": {"laser_radius": "0.45 m", "initial_arm_angle": "12 deg", "final_arm_angle": "10 N*m"}},
     "measurement.vibrometer.final_arm_angle"),
    ({"vibrometer": {"laser_radius": "0.45 m", "initial_arm_angle": 12, "final_arm_angle": 0.1}},
     "measurement.vibrometer.initial_arm_angle"),
    ({"vibrometer": {"laser_radius": 0.45, "initial_arm_angle": 0.2, "final_arm_angle": 0.1, "phi": 1}},
     "measurement.vibrometer.phi"),
])
def test_bad_metadata_is_refused_naming_the_field(table, field):
    with pytest.raises(InputError) as e:
        parse_measurement(table, "RUN.meta.toml")
    assert e.value.field == field and e.value.source == "RUN.meta.toml"


def test_sidecar_path():
    assert sidecar_path("d/RUN.csv") == Path("d/RUN.meta.toml")
    assert sidecar_path("d/RUN.2.mf4") == Path("d/RUN.2.meta.toml")
    assert sidecar_path("RUN.tdms") == Path("RUN.meta.toml")
    assert sidecar_path("d/RUN") == Path("d/RUN.meta.toml")


# ------------------------------------------------------------------ through the command line

GOOD = '[measurement.omega]\nfilter = "butterworth"\norder = 4\ncutoff = "500 Hz"\n'


@pytest.mark.parametrize("meta, field", [
    ('[measurement.omega]\nfilter = "bessel"\n', "measurement.omega.filter"),
    ('[measurement.omega]\nfilter = "butterworth"\norder = 4\ncutoff = "700 Hz"\n', "measurement.omega.cutoff"),
    ('[measurement.torque]\nfilter = "butterworth"\norder = 2\ncutoff = "1 kHz"\n', "measurement.torque.cutoff"),
    ('[measurement.vibrometer]\nlaser_radius = "-0.45 m"\ninitial_arm_angle = "12 deg"\n'
     'final_arm_angle = "10 deg"\n', "measurement.vibrometer.laser_radius"),
    (GOOD + 'bandwidth = "500 Hz"\n', "measurement.omega.bandwidth"),
    ('[measurement.omega]\nfilter = "butterworth"\norder = 4\ncutoff = 500\n', "measurement.omega.cutoff"),
    ('[measurement.omega]\nfilter = "fir"\n', "measurement.omega.taps"),
    ('[measurement.speed]\nfilter = "none"\n', "measurement.speed"),
    ('[measurment.omega]\nfilter = "none"\n', "measurment"),
    ('[measurement.omega\n', "(file)"),
])
def test_bad_sidecar_exits_2_with_one_line(tmp_path, capsys, record, meta, field):
    run = _copy(record, tmp_path, meta=meta)
    code = main(["diagnose", str(CASE), "--measured", str(run), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, err
    assert len(lines) == 1 and f"'{field}'" in lines[0] and "RUN.meta.toml" in lines[0], err
    assert not (tmp_path / "out").exists()


def test_bad_case_table_exits_2_naming_the_case(tmp_path, capsys, record):
    case = tmp_path / "case.toml"
    case.write_text(CASE.read_text() + '\n[measurement.omega]\nfilter = "butterworth"\norder = 4\ncutoff = "5 rad"\n')
    run = _copy(record, tmp_path)
    assert main(["diagnose", str(case), "--measured", str(run), "--out", str(tmp_path / "out")]) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and "'measurement.omega.cutoff'" in lines[0] and "case.toml" in lines[0]


# ------------------------------------------------------------------ the case's table, read_runs

def test_case_table_is_ignored_by_simulate_and_other_tables_stay_strict(tmp_path):
    text = CASE.read_text() + "\n" + GOOD
    case = parse_case(text, "case.toml")
    assert case.measurement.channel("omega").cutoff == 500.0
    assert case.measurement.sources == ("case.toml [measurement]",)
    plain = parse_case(CASE.read_text())
    assert plain.measurement is None and plain.validated == case.validated
    path = tmp_path / "case.toml"
    path.write_text(text)
    assert main(["simulate", str(path), "--out", str(tmp_path / "sim")]) == 0
    with pytest.raises(InputError) as e:
        parse_case(text + "\n[bogus]\nx = 1\n")
    assert e.value.field == "bogus" and "measurement" in e.value.allowed
    with pytest.raises(InputError) as e:
        parse_case(text.replace('J = "2.9 kg*m^2"', 'J = "2.9 kg*m^2"\nK = 1'))
    assert e.value.field == "inertia.K"
    # a chain case takes the table too
    chain = (ROOT / "cases" / "saleh2015-a1-3dof.toml").read_text() + "\n" + GOOD
    assert parse_case(chain).measurement.channel("omega").order == 4


def test_case_table_applies_to_a_record_without_sidecar(tmp_path, record):
    path = tmp_path / "case.toml"
    path.write_text(CASE.read_text() + "\n" + GOOD)
    case = load_case(path)
    plain = _copy(record, tmp_path / "a")
    side = _copy(record, tmp_path / "b", meta='[measurement.torque]\nfilter = "fir"\ntaps = [0.25, 0.5, 0.25]\n'
                                            'delay = "1 ms"\n')
    r1, r2 = read_runs(case, [plain, side])
    assert r1.acquisition.channel("omega").cutoff == 500.0 and "torque" not in r1.acquisition.channels
    assert r1.acquisition.sources == ("case.toml [measurement]",)
    assert not any("acquisition" in w for w in r1.warnings)  # nothing from a sidecar
    # the sidecar adds its channel to the case's
    assert r2.acquisition.channel("omega").cutoff == 500.0
    assert r2.acquisition.channel("torque").taps == (0.25, 0.5, 0.25)
    assert r2.acquisition.sources == ("case.toml [measurement]", "RUN.meta.toml")
    assert [w for w in r2.warnings if "acquisition" in w] == [
        "acquisition chain from RUN.meta.toml: torque fir 3 taps, delay 1 ms"]
    assert read_acquisition(side, case.measurement).channel("torque").delay == 0.001
    # a sidecar's channel table replaces the case's for that channel
    r3, = read_runs(case, [_copy(record, tmp_path / "c", meta='[measurement.omega]\nfilter = "none"\n')])
    assert r3.acquisition.channel("omega").filter == "none"


def test_no_metadata_no_change(tmp_path, record):
    case = load_case(CASE)
    run = _copy(record, tmp_path)
    got, = read_runs(case, [run])
    plain = read_measured(run, natural_period=None)
    assert got.acquisition is None and got.warnings == plain.warnings
    np.testing.assert_array_equal(got.omega, plain.omega)


def _u_dot_record(record: Path, where: Path, meta: str | None) -> Path:
    frame = pd.read_csv(record)
    t = frame["t [s]"].to_numpy()
    u_dot = 0.45 * frame["omega [rad/s]"].to_numpy()  # about what the laser point sees
    where.mkdir(parents=True, exist_ok=True)
    path = where / "RUN.csv"
    pd.DataFrame({"t": t, "u_dot": u_dot}).to_csv(path, index=False)
    if meta is not None:
        sidecar_path(path).write_text(meta)
    return path


def test_each_record_converted_with_its_own_geometry(tmp_path, record):
    case = load_case(CASE)
    g1 = '[measurement.vibrometer]\nlaser_radius = "0.45 m"\ninitial_arm_angle = "12 deg"\nfinal_arm_angle = "10 deg"\n'
    g2 = ('[measurement.vibrometer]\nlaser_radius = "600 mm"\ninitial_arm_angle = "5 deg"\nfinal_arm_angle = "4 deg"\n'
          'final_angle = "3 deg"\n')
    p1, p2 = _u_dot_record(record, tmp_path / "a", g1), _u_dot_record(record, tmp_path / "b", g2)
    p3 = _u_dot_record(record, tmp_path / "c", None)
    option = vibrometer_geometry("0.5 m,8 deg,7 deg", case.model)  # --vibrometer: for records without one
    r1, r2, r3 = read_runs(case, [p1, p2, p3], option)
    frame = pd.read_csv(p1)
    t, u_dot = frame["t"].to_numpy(), frame["u_dot"].to_numpy()
    theta_f = default_final_angle(case.model)  # the same default as --vibrometer without theta_f
    assert option.final_angle == theta_f
    for run, geo in ((r1, VibrometerGeometry(0.45, 12 * DEG, 10 * DEG, theta_f)),
                     (r2, VibrometerGeometry(0.6, 5 * DEG, 4 * DEG, 3 * DEG)), (r3, option)):
        theta, omega = vibrometer_to_motion(t, u_dot, geo)
        np.testing.assert_allclose(run.theta, theta, rtol=0, atol=1e-12)
        np.testing.assert_allclose(run.omega, omega, rtol=0, atol=1e-9)
    assert np.max(np.abs(r1.theta - r2.theta)) > 1e-3
    assert r1.acquisition.vibrometer.laser_radius == 0.45 and r3.acquisition is None
    assert "acquisition chain from RUN.meta.toml: vibrometer geometry" in r2.warnings
