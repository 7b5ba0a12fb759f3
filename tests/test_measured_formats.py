"""Measured records as test rigs write them (designcalc.files.records): ASAM MDF (asammdf) and NI
TDMS (npTDMS) files and CSV files with units in the header read to the same SI arrays as the SI
CSV; units from the metadata converted, units of the wrong kind refused naming the column;
``--channel`` mapping; the ``excitation`` column; ``designcalc diagnose`` end to end on an MDF
file and on the ``timeseries.csv`` that ``designcalc simulate`` writes.

Tolerances. The SI CSV round-trips float64 exactly (pandas writes the shortest repr); a value
stored in another unit is divided by the unit's factor when written and multiplied by it when read
(two roundings, plus the factor's own rounding), so a float64 channel agrees to a few ulp:
``TOL64 = 8 eps`` of the column's largest magnitude keeps a factor of 2 of margin. A float32
channel is rounded to nearest once: relative error at most 2^-24 (half an ulp of float32), to which
the float64 roundings add.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from designcalc.cli import main
from designcalc.errors import InputError
from designcalc.files.measured import parse_channel_options, read_measured

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "krak2016-single.toml"

EPS = np.finfo(np.float64).eps
TOL64 = 8 * EPS
TOL32 = 2.0 ** -24 + TOL64

DT = 0.5e-3  # [s]
N = 1600
#: SI factors of the units used here, written out independently of pint [SI per unit]
FACTOR = {"s": 1.0, "ms": 1e-3, "rad": 1.0, "deg": math.pi / 180, "rad/s": 1.0, "deg/s": math.pi / 180,
          "rpm": 2 * math.pi / 60, "rad/s^2": 1.0, "deg/s^2": math.pi / 180, "N*m": 1.0, "kN*m": 1e3}


def si_frame() -> pd.DataFrame:
    """A damped oscillation θ = 0.2 + 0.05 e^(−3t) cos(60t) [rad] with its exact ω [rad/s] and
    α [rad/s²], a torque ramp 100 + 400 t [N·m]; 20 pre-trigger samples (t < 0), step 0.5 ms."""
    t = np.arange(N) * DT - 20 * DT
    e, c, s = 0.05 * np.exp(-3 * t), np.cos(60 * t), np.sin(60 * t)
    theta = 0.2 + e * c
    omega = e * (-3 * c - 60 * s)
    alpha = e * ((9 - 3600) * c + 360 * s)
    return pd.DataFrame({"t": t, "theta": theta, "omega": omega, "alpha": alpha, "torque": 100 + 400 * t})


def write_csv(tmp_path, frame, name="si.csv") -> Path:
    path = tmp_path / name
    frame.to_csv(path, index=False)
    return path


def assert_same(a, b, float32=()):
    """Two measurements hold the same SI arrays (tolerances: module docstring)."""
    for name in ("t", "theta", "omega", "alpha", "torque"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if y is None:
            continue
        tol = (TOL32 if name in float32 else TOL64) * float(np.max(np.abs(y)))
        assert len(x) == len(y) and float(np.max(np.abs(x - y))) <= tol, name
    assert a.measured == b.measured and a.derived == b.derived


def stored(frame, columns, dtype=np.float64):
    """{channel name: (values in the unit, unit)} from {channel name: (SI column, unit)}."""
    return {ch: ((frame[col].to_numpy() / FACTOR[unit]).astype(dtype), unit) for ch, (col, unit) in columns.items()}


def write_mdf(path, time, channels, version="4.10") -> Path:
    """An MDF file (asammdf) with one channel group: ``channels`` {name: (samples, unit)} on the
    master ``time`` [s]."""
    asammdf = pytest.importorskip("asammdf", reason="MDF files need asammdf (designcalc[records])")
    mdf = asammdf.MDF(version=version)
    mdf.append([asammdf.Signal(samples=v, timestamps=time, unit=u, name=n) for n, (v, u) in channels.items()])
    mdf.save(path, overwrite=True)
    mdf.close()
    return path


def tdms_channel(group, name, values, unit=None, key="unit_string", **props):
    nptdms = pytest.importorskip("nptdms", reason="TDMS files need npTDMS (designcalc[records])")
    if unit is not None:
        props[key] = unit
    return nptdms.ChannelObject(group, name, values, properties=props)


def write_tdms(path, objects) -> Path:
    nptdms = pytest.importorskip("nptdms", reason="TDMS files need npTDMS (designcalc[records])")
    with nptdms.TdmsWriter(path) as writer:
        writer.write_segment(objects)
    return path


def digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


# ------------------------------------------------------------------ formats: the same SI arrays
@pytest.mark.parametrize("version, suffix", [("4.10", ".mf4"), ("3.30", ".mdf")])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_mdf_reads_to_the_same_si_arrays_as_the_csv(tmp_path, version, suffix, dtype):
    f = si_frame()
    ref = read_measured(write_csv(tmp_path, f))
    assert not ref.warnings
    columns = {"theta": ("theta", "rad"), "omega": ("omega", "rad/s"), "alpha": ("alpha", "rad/s^2"),
               "torque": ("torque", "N*m")}
    path = write_mdf(tmp_path / f"run{suffix}", f.t.to_numpy(), stored(f, columns, dtype), version)
    before = digest(path)
    m = read_measured(path)
    assert_same(m, ref, float32=() if dtype == np.float64 else ("theta", "omega", "alpha", "torque"))
    assert not m.warnings and m.source == str(path)
    assert digest(path) == before  # never modified


@pytest.mark.parametrize("omega_unit", ["deg/s", "rpm"])
def test_mdf_units_from_the_metadata_are_converted(tmp_path, omega_unit):
    f = si_frame()
    ref = read_measured(write_csv(tmp_path, f))
    columns = {"theta": ("theta", "deg"), "omega": ("omega", omega_unit), "alpha": ("alpha", "deg/s^2"),
               "torque": ("torque", "kN*m")}
    m = read_measured(write_mdf(tmp_path / "run.mf4", f.t.to_numpy(), stored(f, columns)))
    assert_same(m, ref)
    assert not m.warnings  # explicit units: no degree guessing


def test_tdms_waveform_properties_and_units(tmp_path):
    """Time from wf_start_offset + i wf_increment in ms (wf_xunit_string), units from unit_string
    and NI_UnitDescription."""
    f = si_frame()
    ref = read_measured(write_csv(tmp_path, f))
    wf = {"wf_increment": DT / 1e-3, "wf_start_offset": float(f.t[0]) / 1e-3, "wf_xunit_string": "ms"}
    path = write_tdms(tmp_path / "run.tdms", [
        tdms_channel("Rig", "theta", f.theta.to_numpy() / FACTOR["deg"], "deg", **wf),
        tdms_channel("Rig", "omega", f.omega.to_numpy() / FACTOR["rpm"], "rpm", **wf),
        tdms_channel("Rig", "alpha", f.alpha.to_numpy(), "rad/s^2", key="NI_UnitDescription", **wf),
        tdms_channel("Rig", "torque", f.torque.to_numpy() / 1e3, "kN*m", key="NI_UnitDescription", **wf),
    ])
    before = digest(path)
    m = read_measured(path)
    assert_same(m, ref)
    assert not m.warnings and digest(path) == before


def test_tdms_time_channel_in_ms(tmp_path):
    f = si_frame()
    ref = read_measured(write_csv(tmp_path, f[["t", "omega", "torque"]]))
    path = write_tdms(tmp_path / "run.tdms", [
        tdms_channel("Rig", "t", f.t.to_numpy() / 1e-3, "ms"),
        tdms_channel("Rig", "omega", f.omega.to_numpy().astype(np.float32), "rad/s"),
        tdms_channel("Rig", "torque", f.torque.to_numpy(), "N*m"),
    ])
    m = read_measured(path)
    # θ is integrated and α differentiated from the float32 ω: their rounding errors are bounded by
    # 2^-24 max|ω| times the record length [s] and divided by the step [s] (central differences)
    assert set(m.derived) == {"theta", "alpha"} and m.derived == ref.derived
    w = float(np.max(np.abs(ref.omega)))
    assert np.max(np.abs(m.t - ref.t)) <= TOL64 * np.max(np.abs(ref.t))
    assert np.max(np.abs(m.omega - ref.omega)) <= TOL32 * w
    assert np.max(np.abs(m.torque - ref.torque)) <= TOL64 * np.max(np.abs(ref.torque))
    assert np.max(np.abs(m.theta - ref.theta)) <= 2 * TOL32 * w * (ref.t[-1] - ref.t[0])
    assert np.max(np.abs(m.alpha - ref.alpha)) <= 2 * TOL32 * w / DT


def test_mdf_motion_groups_on_other_time_bases_are_resampled_onto_the_velocity(tmp_path):
    """ω at 2 kHz in one group, θ (a ramp 0.2 + 0.5 t [rad]) at 500 Hz in another: θ is interpolated
    onto ω's time base (exact for a ramp, to rounding), the samples past its last one cut off."""
    asammdf = pytest.importorskip("asammdf", reason="MDF files need asammdf (designcalc[records])")
    f = si_frame()
    t = f.t.to_numpy()
    ramp = 0.2 + 0.5 * t
    mdf = asammdf.MDF()
    mdf.append([asammdf.Signal(f.omega.to_numpy(), t, unit="rad/s", name="ArmVelocity")])
    mdf.append([asammdf.Signal(ramp[::4], t[::4], unit="rad", name="Angle")])
    mdf.save(tmp_path / "two.mf4", overwrite=True)
    mdf.close()
    m = read_measured(tmp_path / "two.mf4", channels={"omega": "ArmVelocity", "theta": "Angle"})
    assert any("resampled onto it by linear interpolation" in w and "theta" in w for w in m.warnings)
    assert any("trailing incomplete rows cut off" in w for w in m.warnings)
    n = len(m.t)
    assert n == N - 3 and np.array_equal(m.t, t[:n]) and np.array_equal(m.omega, f.omega.to_numpy()[:n])
    # a ramp interpolated linearly: the roundings of the interpolation weights, a few ulp of 0.6 rad
    assert np.max(np.abs(m.theta - ramp[:n])) <= 64 * EPS * 0.6
    assert m.torque is None and m.torque_time is None


def test_several_groups_on_one_time_base_are_not_resampled(tmp_path):
    asammdf = pytest.importorskip("asammdf", reason="MDF files need asammdf (designcalc[records])")
    f = si_frame()
    t = f.t.to_numpy()
    mdf = asammdf.MDF()
    mdf.append([asammdf.Signal(f.omega.to_numpy(), t, unit="rad/s", name="omega")])
    mdf.append([asammdf.Signal(f.torque.to_numpy(), t.copy(), unit="N*m", name="torque")])
    mdf.save(tmp_path / "two.mf4", overwrite=True)
    mdf.close()
    m = read_measured(tmp_path / "two.mf4", initial_angle=0.25)
    assert not m.warnings and np.array_equal(m.torque, f.torque.to_numpy())
    assert m.torque_time is None and m.torque_t is m.t  # the torque shares the velocity's time base


# ------------------------------------------------------------------ units in CSV headers
def test_csv_unit_headers_are_converted(tmp_path):
    f = si_frame()
    ref = read_measured(write_csv(tmp_path, f))
    g = pd.DataFrame({"t [ms]": f.t / 1e-3, "theta (deg)": f.theta / FACTOR["deg"],
                      " Omega [deg/s] ": f.omega / FACTOR["deg/s"], "alpha [rad/s^2]": f.alpha,
                      "torque [kN*m]": f.torque / 1e3,
                      "omega (filtered)": 0.0})  # not a unit: another column's name, ignored
    m = read_measured(write_csv(tmp_path, g, "units.csv"))
    assert_same(m, ref)
    assert not m.warnings
    g = pd.DataFrame({"t": f.t, "omega [rpm]": f.omega / FACTOR["rpm"], "torque (N*m)": f.torque})
    m = read_measured(write_csv(tmp_path, g, "rpm.csv"))
    r = read_measured(write_csv(tmp_path, f[["t", "omega", "torque"]], "si2.csv"))
    assert np.max(np.abs(m.omega - r.omega)) <= TOL64 * np.max(np.abs(r.omega))
    assert np.array_equal(m.torque, r.torque)


def test_a_column_with_a_unit_is_never_guessed(tmp_path):
    """A θ swinging by 2 rad: without a unit it is read as degrees (the damper cannot twist by a
    quarter turn); with ``[rad]`` it is taken as written."""
    f = si_frame()
    big = pd.DataFrame({"t": f.t, "theta": 1.0 + 40 * (f.theta - 0.2)})
    guessed = read_measured(write_csv(tmp_path, big, "guess.csv"))
    assert any("look like deg" in w for w in guessed.warnings)
    assert np.allclose(guessed.theta, np.radians(big.theta))
    given = read_measured(write_csv(tmp_path, big.rename(columns={"theta": "theta [rad]"}), "given.csv"))
    assert not given.warnings and np.array_equal(given.theta, big.theta.to_numpy())
    # a column with a unit is the reference of the consistency test for one without
    mixed = pd.DataFrame({"t": f.t, "theta [deg]": np.degrees(f.theta), "omega": np.degrees(f.omega)})
    m = read_measured(write_csv(tmp_path, mixed, "mixed.csv"))
    assert [w.split(":")[0] for w in m.warnings] == ["omega"] and "look like deg/s" in m.warnings[0]
    assert np.allclose(m.omega, f.omega, rtol=1e-14, atol=0) and np.allclose(m.theta, f.theta, rtol=1e-14, atol=0)


@pytest.mark.parametrize("column, unit, si", [
    ("omega", "N*m", "rad/s"), ("omega", "1/min", "rad/s"), ("omega", "Hz", "rad/s"), ("omega", "m/s", "rad/s"),
    ("torque", "N*m/deg", "N*m"), ("theta", "s", "rad"), ("t", "rad", "s"), ("alpha", "rad/s", "rad/s^2"),
    ("omega", "parsecs per fortnight", "rad/s"),
])
def test_a_csv_unit_of_the_wrong_kind_is_refused_naming_the_column(tmp_path, column, unit, si):
    f = si_frame().rename(columns={column: f"{column} [{unit}]"})
    path = write_csv(tmp_path, f, "wrong.csv")
    with pytest.raises(InputError) as e:
        read_measured(path)
    msg = str(e.value)
    assert e.value.field == column and e.value.value == unit and "\n" not in msg
    assert str(path) in msg and f"expected {si} " in msg


def test_binary_units_of_the_wrong_kind_are_refused(tmp_path):
    f = si_frame()
    path = write_mdf(tmp_path / "w.mf4", f.t.to_numpy(), {"omega": (f.omega.to_numpy(), "rad/s"),
                                                           "DriveTorque": (f.torque.to_numpy(), "N*m/deg")})
    with pytest.raises(InputError) as e:
        read_measured(path, channels={"torque": "DriveTorque"})
    assert e.value.field == "torque" and e.value.value == "N*m/deg" and "channel 'DriveTorque'" in str(e.value)
    wf = {"wf_increment": 1.0, "wf_start_offset": 0.0, "wf_xunit_string": "deg"}
    path = write_tdms(tmp_path / "w.tdms", [tdms_channel("Rig", "omega", f.omega.to_numpy(), "rad/s", **wf)])
    with pytest.raises(InputError) as e:
        read_measured(path)
    assert e.value.field == "t" and e.value.value == "deg" and "expected s " in str(e.value)
    path = write_tdms(tmp_path / "w2.tdms", [tdms_channel("Rig", "omega", f.omega.to_numpy(), "N*m",
                                                          wf_increment=DT, wf_start_offset=0.0)])
    with pytest.raises(InputError) as e:
        read_measured(path)
    assert e.value.field == "omega" and "w2.tdms" in str(e.value)


# ------------------------------------------------------------------ channel mapping
def test_channel_mapping_for_every_format(tmp_path):
    f = si_frame()
    ref = read_measured(write_csv(tmp_path, f[["t", "omega", "torque"]]), initial_angle=0.25)
    mapping = {"omega": " armvelocity ", "TORQUE": "Drive Torque", "t": "Zeit"}
    csv = pd.DataFrame({"Zeit [ms]": f.t / 1e-3, "ArmVelocity [deg/s]": f.omega / FACTOR["deg/s"],
                        "Drive Torque": f.torque, "omega": 0.0})  # a column called omega that is not the mapped one
    mdf = write_mdf(tmp_path / "run.mf4", f.t.to_numpy(),
                    {"ArmVelocity": (f.omega.to_numpy() / FACTOR["deg/s"], "deg/s"),
                     "Drive Torque": (f.torque.to_numpy(), "N*m")})
    wf = {"wf_increment": DT, "wf_start_offset": float(f.t[0])}
    tdms = write_tdms(tmp_path / "run.tdms", [tdms_channel("Rig", "ArmVelocity", f.omega.to_numpy(), "rad/s", **wf),
                                              tdms_channel("Rig", "Drive Torque", f.torque.to_numpy(), **wf)])
    for path, m in ((write_csv(tmp_path, csv, "mapped.csv"), mapping),
                    (mdf, {k: v for k, v in mapping.items() if k != "t"}),
                    (tdms, {k: v for k, v in mapping.items() if k != "t"})):
        run = read_measured(path, channels=m, initial_angle=0.25)
        # θ and α are integrated and differentiated from ω's equal to a few ulp: α's difference is
        # amplified by max|ω| / (Δt max|α|) ≈ 30 beyond TOL64, far below the float32 bound used for both
        assert_same(run, ref, float32=("theta", "alpha"))


def test_channel_mapping_refusals(tmp_path):
    f = si_frame()
    path = write_mdf(tmp_path / "run.mf4", f.t.to_numpy(), {"ArmVelocity": (f.omega.to_numpy(), "rad/s"),
                                                           "Torque": (f.torque.to_numpy(), "N*m")})
    with pytest.raises(InputError) as e:
        read_measured(path, channels={"speed": "ArmVelocity"})
    assert e.value.field == "--channel" and "t, theta, omega, alpha, torque, u_dot" in e.value.allowed
    with pytest.raises(InputError) as e:
        read_measured(path, channels={"omega": "Velocity"})
    assert e.value.field == "--channel" and "it has: ArmVelocity, Torque" in e.value.allowed
    with pytest.raises(InputError) as e:  # nothing recognised without the mapping: the channels are listed
        read_measured(path)
    assert e.value.field == "(columns)" and e.value.value == ["ArmVelocity", "Torque"]
    with pytest.raises(InputError) as e:
        read_measured(path, channels={"omega": "ArmVelocity", "theta": "armvelocity"})
    assert "already mapped" in e.value.allowed


def test_a_name_in_several_groups_is_picked_as_group_slash_name(tmp_path):
    asammdf = pytest.importorskip("asammdf", reason="MDF files need asammdf (designcalc[records])")
    f = si_frame()
    t = f.t.to_numpy()
    mdf = asammdf.MDF()
    mdf.append([asammdf.Signal(np.zeros(N), t, unit="rad/s", name="omega")])
    mdf.append([asammdf.Signal(f.omega.to_numpy(), t, unit="rad/s", name="omega")])
    mdf.save(tmp_path / "two.mf4", overwrite=True)
    mdf.close()
    with pytest.raises(InputError) as e:
        read_measured(tmp_path / "two.mf4")
    assert e.value.field == "omega" and "--channel omega=GROUP/NAME" in e.value.allowed
    assert e.value.value == ["0/omega", "1/omega"]
    m = read_measured(tmp_path / "two.mf4", channels={"omega": "1/omega"})
    assert np.array_equal(m.omega, f.omega.to_numpy())
    with pytest.raises(InputError) as e:  # the time of a channel is its own group's
        read_measured(tmp_path / "two.mf4", channels={"omega": "1/omega", "t": "0/time"})
    assert e.value.field == "--channel" and "own group" in e.value.allowed


def test_a_repeated_csv_header_is_refused(tmp_path):
    """pandas renames the second ``omega`` to ``omega.1``: the header as written decides."""
    f = si_frame()
    path = tmp_path / "dup.csv"
    path.write_text("t,omega,omega\n" + "".join(f"{a!r},{b!r},0.0\n" for a, b in zip(f.t, f.omega)))
    with pytest.raises(InputError) as e:
        read_measured(path)
    assert e.value.field == "omega" and "appears twice" in e.value.allowed


def test_parse_channel_options():
    assert parse_channel_options(["omega=ArmVelocity", " Torque = Drive Torque "]) == {
        "omega": "ArmVelocity", "torque": "Drive Torque"}
    assert parse_channel_options(None) == {}
    for bad, what in (["speed=x"], "not a recognised name"), (["omega"], "NAME=CHANNEL"), (
            ["omega=a", "omega=b"], "twice"), (["omega="], "NAME=CHANNEL"):
        with pytest.raises(InputError) as e:
            parse_channel_options(bad)
        assert e.value.field == "--channel" and what in e.value.allowed


# ------------------------------------------------------------------ the excitation column
def test_an_excitation_column_is_the_torque(tmp_path):
    f = si_frame()
    m = read_measured(write_csv(tmp_path, f[["t", "omega"]].assign(excitation=f.torque), "exc.csv"))
    assert np.array_equal(m.torque, f.torque.to_numpy())
    both = f[["t", "omega", "torque"]].assign(excitation=2 * f.torque)
    path = write_csv(tmp_path, both, "both.csv")
    with pytest.raises(InputError) as e:
        read_measured(path)
    assert e.value.field == "torque" and "ambiguous" in e.value.allowed and "--channel torque=" in e.value.allowed
    m = read_measured(path, channels={"torque": "excitation"})
    assert np.array_equal(m.torque, 2 * f.torque.to_numpy())


@pytest.fixture
def timeseries(tmp_path):
    assert main(["simulate", str(CASE), "--out", str(tmp_path / "sim")]) == 0
    return tmp_path / "sim" / "timeseries.csv"


def test_simulate_timeseries_is_a_measured_record(timeseries):
    """``designcalc simulate`` writes t, theta, omega, alpha, excitation, damper_torque: θ, ω, α
    are measured, the excitation is the torque, damper_torque is ignored."""
    frame = pd.read_csv(timeseries)
    assert list(frame.columns) == ["t [s]", "theta [rad]", "omega [rad/s]", "alpha [rad/s^2]", "excitation [N*m]",
                                   "damper_torque [N*m]"]  # units in the header: read as SI
    frame.columns = ["t", "theta", "omega", "alpha", "excitation", "damper_torque"]
    m = read_measured(timeseries)
    assert m.measured == ("theta", "omega", "alpha") and not m.derived and not m.warnings
    assert np.array_equal(m.torque, frame.excitation.to_numpy()) and np.array_equal(m.theta, frame.theta.to_numpy())
    assert np.array_equal(m.omega, frame.omega.to_numpy()) and np.array_equal(m.alpha, frame.alpha.to_numpy())


def test_simulate_timeseries_is_diagnosed_as_is(tmp_path, timeseries, capsys):
    """diagnose takes simulate's timeseries.csv directly (exit 0, file untouched). The cause is
    not asserted: the sampled excitation misses the 4-ms ramp's end corner between two 0.781-ms
    samples, which a noise-free record resolves (docs/diagnosis.md, Measured data)."""
    csv = timeseries
    capsys.readouterr()
    before = digest(csv)
    code = main(["diagnose", str(CASE), "--measured", str(csv), "--out", str(tmp_path / "d"), "--starts", "1"])
    assert code == 0, capsys.readouterr().err
    assert digest(csv) == before
    doc = json.loads((tmp_path / "d" / "diagnosis.json").read_text())
    assert doc["measured"]["runs"] == [str(csv)]


# ------------------------------------------------------------------ missing libraries, bad files
@pytest.mark.parametrize("suffix, module, package", [(".mf4", "asammdf", "asammdf"), (".mdf", "asammdf", "asammdf"),
                                                     (".tdms", "nptdms", "nptdms")])
def test_a_missing_library_is_one_line(tmp_path, capsys, monkeypatch, suffix, module, package):
    path = tmp_path / f"run{suffix}"
    path.write_bytes((b"MDF     " if module == "asammdf" else b"TDSm") + bytes(64))
    monkeypatch.setitem(sys.modules, module, None)  # import fails as when it is not installed
    with pytest.raises(InputError) as e:
        read_measured(path)
    assert f"reading run{suffix} needs {package}: pip install 'designcalc[records]'" in str(e.value)
    code = main(["diagnose", str(CASE), "--measured", str(path), "--out", str(tmp_path / "d")])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "designcalc[records]" in lines[0]
    assert not (tmp_path / "d").exists()


@pytest.mark.parametrize("name, data, what", [("junk.mf4", b"not an mdf file at all", "is not a valid MDF file"),
                                              ("junk.tdms", b"not a tdms file", "is not a valid TDMS file"),
                                              ("gone.mf4", None, "file not found")])
def test_a_damaged_binary_file_is_refused(tmp_path, name, data, what):
    pytest.importorskip("asammdf", reason="MDF files need asammdf (designcalc[records])")
    pytest.importorskip("nptdms", reason="TDMS files need npTDMS (designcalc[records])")
    path = tmp_path / name
    if data is not None:
        path.write_bytes(data)
    with pytest.raises(InputError) as e:
        read_measured(path)
    assert what in str(e.value) and name in str(e.value)


@pytest.mark.parametrize("suffix", [".mf4", ".tdms"])
@pytest.mark.parametrize("keep", [16, 100, 0.5, -10])
def test_a_truncated_binary_file_is_refused_quietly(tmp_path, capsys, suffix, keep):
    """The libraries log (npTDMS) or print from a destructor (asammdf) on a damaged file: none of it
    reaches stderr; it is a refusal in one line."""
    import gc

    f = si_frame()
    if suffix == ".mf4":
        path = write_mdf(tmp_path / "run.mf4", f.t.to_numpy(), {"omega": (f.omega.to_numpy(), "rad/s")})
    else:
        path = write_tdms(tmp_path / "run.tdms", [tdms_channel("Rig", "omega", f.omega.to_numpy(), "rad/s",
                                                               wf_increment=DT, wf_start_offset=0.0)])
    data = path.read_bytes()
    cut = tmp_path / f"cut{suffix}"
    cut.write_bytes(data[:int(keep * len(data)) if isinstance(keep, float) else keep])
    with pytest.raises(InputError) as e:
        read_measured(cut)
    assert "\n" not in str(e.value) and str(cut) in str(e.value) and "the file is truncated" in str(e.value)
    gc.collect()
    assert capsys.readouterr().err == ""


def test_a_binary_file_is_recognised_by_its_content(tmp_path):
    f = si_frame()
    path = write_mdf(tmp_path / "run.mf4", f.t.to_numpy(), {"omega": (f.omega.to_numpy(), "rad/s")})
    other = tmp_path / "run.dat"
    other.write_bytes(path.read_bytes())
    assert np.array_equal(read_measured(other).omega, f.omega.to_numpy())


# ------------------------------------------------------------------ the command line, end to end
def test_diagnose_an_mdf_record_with_channel_options(tmp_path, capsys):
    """The flagship case's own response with white velocity noise (0.5 % of max |ω|, seeded),
    written as MDF4 with rig channel names and units: --channel maps them, diagnose names no cause."""
    import designcalc

    frame = designcalc.run(designcalc.load_case(CASE)).to_dataframe()
    rng = np.random.default_rng(11)
    omega = frame.omega.to_numpy() + rng.normal(0, 0.005 * np.max(np.abs(frame.omega)), len(frame))
    t = frame.t.to_numpy()
    path = write_mdf(tmp_path / "rig run.mf4", t, {"ArmVelocity": (omega / FACTOR["deg/s"], "deg/s"),
                                                   "DriveTorque": (frame.excitation.to_numpy() / 1e3, "kN*m")})
    before = digest(path)
    out = tmp_path / "d"
    code = main(["diagnose", str(CASE), "--measured", str(path), "--channel", "omega=ArmVelocity",
                 "--channel", "torque=DriveTorque", "--out", str(out), "--starts", "1"])
    assert code == 0, capsys.readouterr().err
    assert digest(path) == before
    doc = json.loads((out / "diagnosis.json").read_text())
    assert doc["cause"] == "none" and doc["measured"]["runs"] == [str(path)]
    # the noise level in rad/s: the unit was converted (σ = 0.5 % of max |ω| ≈ 0.029 rad/s, ±10 %)
    assert doc["noise"]["level"] == pytest.approx(0.005 * np.max(np.abs(frame.omega)), rel=0.2)
    capsys.readouterr()
    code = main(["diagnose", str(CASE), "--measured", str(path), "--channel", "omega=Velocity",
                 "--out", str(tmp_path / "e")])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "it has: ArmVelocity, DriveTorque" in lines[0]
    assert not (tmp_path / "e").exists()


# ------------------------------------------------------------------ European spreadsheet CSV
def european(frame) -> str:
    """``frame`` as a spreadsheet with a European locale writes it: ``;`` between the fields, a
    decimal comma (each value the shortest repr of its float64, so it reads back exactly)."""
    rows = [";".join(frame.columns)]
    rows += [";".join(repr(float(v)).replace(".", ",") for v in row) for row in frame.itertuples(index=False)]
    return "\n".join(rows) + "\n"


@pytest.mark.parametrize("bom", [False, True])
def test_a_european_spreadsheet_csv_reads_to_the_same_arrays(tmp_path, bom):
    """The same record as a comma CSV, as ``;`` with a decimal comma (with and without a UTF-8 BOM,
    the exponents of the small values written ``-3,2E-4`` style) and as ``;`` with decimal points:
    identical arrays; the separator and the decimal mark are noted."""
    f = si_frame().assign(torque=lambda d: 1e-7 * d.torque)  # values like 1,04e-05: a decimal comma and an exponent
    f.columns = ["t [s]", "theta [rad]", "omega [deg/s]", "alpha", "torque [kN*m]"]
    f["omega [deg/s]"] = f["omega [deg/s]"] / FACTOR["deg/s"]
    ref = read_measured(write_csv(tmp_path, f, "comma.csv"))
    assert not ref.warnings
    text = european(f)
    assert "\n-0,0095;" in text and ";4,158e-05\n" in text  # a decimal comma, an exponent
    path = tmp_path / "euro.csv"
    path.write_bytes(("\ufeff" if bom else "").encode() + text.replace("e-", "E-").encode())
    before = digest(path)
    m = read_measured(path)
    assert_same(m, ref)
    for name in ("t", "theta", "omega", "alpha", "torque"):
        assert np.array_equal(getattr(m, name), getattr(ref, name)), name
    assert m.warnings == (("CSV: ';' field separator and decimal comma detected (a spreadsheet with a European "
                           "locale); the numbers were read with ',' as the decimal mark"),)
    assert digest(path) == before
    points = write_csv(tmp_path, f, "points.csv")
    points.write_text(points.read_text().replace(",", ";"))
    m = read_measured(points)
    for name in ("t", "theta", "omega", "alpha", "torque"):
        assert np.array_equal(getattr(m, name), getattr(ref, name)), name
    assert m.warnings == ("CSV: ';' field separator detected; the numbers were read with '.' as the decimal mark",)


def test_a_hand_written_european_csv():
    """The brief's own cells: ``0,00078;12,5;-3,2E-4`` read as 0.00078, 12.5, -0.00032."""
    import tempfile

    rows = ["t;omega;torque"] + [f"{i * 0.00078!r};12,5;-3,2E-4".replace(".", ",") for i in range(100)]
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "hand.csv"
        path.write_text("\n".join(rows) + "\n")
        m = read_measured(path, initial_angle=0.0)
    assert m.t[1] == 0.00078 and np.all(m.omega == 12.5) and np.all(m.torque == -3.2e-4)
    assert any("decimal comma detected" in w for w in m.warnings)


@pytest.mark.parametrize("decimal, cell, what", [
    (",", "1.234,5", ("a number with both '.' and ',' is ambiguous (a thousands separator is not read); write it "
                      "with one decimal mark and no thousands separator, e.g. 1234,5")),
    (",", "12.5", ("a number with a decimal point in a ';'-separated file whose numbers start with the other mark "
                   "('-0,01' in column 't', row 2)")),
    (".", "12,5", ("a number with a decimal comma in a ';'-separated file whose numbers start with the other mark "
                   "('-0.01' in column 't', row 2)")),
])
def test_an_ambiguous_european_csv_is_refused_in_one_line(tmp_path, capsys, decimal, cell, what):
    """A thousands separator, or one decimal mark among the other: one line naming the file, the
    column, the row and the cell; exit 2 from the command line."""
    f = si_frame()[["t", "omega"]]
    text = european(f).splitlines()
    if decimal == ".":
        text = [line.replace(",", ".") for line in text]
    text[41] = f"{text[41].split(';')[0]};{cell}"  # data row 40: row 42 of the file
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(InputError) as e:
        read_measured(path)
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg and e.value.field == "omega[40]" and e.value.value == cell
    assert f": row 42 of the file: {what}" in msg, msg
    code = main(["diagnose", str(CASE), "--measured", str(path), "--out", str(tmp_path / "d")])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "bad.csv" in lines[0] and "omega[40]" in lines[0]
    assert not (tmp_path / "d").exists()


def test_a_comma_csv_with_a_semicolon_in_a_name_stays_a_comma_csv(tmp_path):
    f = si_frame()[["t", "omega"]].assign(**{"note;x": 1.0})
    m = read_measured(write_csv(tmp_path, f, "names.csv"), initial_angle=0.0)
    assert np.array_equal(m.omega, f.omega.to_numpy()) and not any("CSV:" in w for w in m.warnings)


# ------------------------------------------------------------------ truncated or inconsistent MDF / TDMS
def two_segment_tdms(path, f) -> Path:
    """ω and the torque ramp as waveforms (unit_string, wf_increment), in two segments of N samples."""
    nptdms = pytest.importorskip("nptdms", reason="TDMS files need npTDMS (designcalc[records])")
    wf = {"wf_increment": DT, "wf_start_offset": float(f.t[0])}
    with nptdms.TdmsWriter(path) as writer:
        writer.write_segment([tdms_channel("Rig", "omega", f.omega.to_numpy(), "rad/s", **wf),
                              tdms_channel("Rig", "torque", f.torque.to_numpy(), "N*m", **wf)])
        writer.write_segment([nptdms.ChannelObject("Rig", "omega", f.omega.to_numpy()),
                              nptdms.ChannelObject("Rig", "torque", f.torque.to_numpy())])
    return path


def test_tdms_truncated_anywhere_is_refused(tmp_path, capsys):
    """Two segments of 2 x 1600 float64 each (lead-in 28 bytes, metadata, 25,600 bytes of data): a
    cut in a lead-in, in the metadata or in the data is refused, naming the channel and its
    samples where they are known; the whole file reads without a warning or any output."""
    f = si_frame()
    path = two_segment_tdms(tmp_path / "run.tdms", f)
    whole = read_measured(path, initial_angle=0.25)
    assert len(whole.t) == 2 * N and not whole.warnings
    data = path.read_bytes()
    first = 28 + int.from_bytes(data[12:20], "little")  # the first segment: its lead-in says how long it is
    assert first < len(data) and data[first:first + 4] == b"TDSm"
    data_start = first - 2 * 8 * N
    cases = {10: "cut off in its lead-in (10 of 28 bytes in the file)",
             100: "the segment at byte 0 is cut off in its metadata (100 of",
             data_start + 8 * 1203: f"1203 of {N} samples of channel 'Rig/omega' present (the segment at byte 0 "
                                    f"announces {16 * N} bytes of data, {8 * 1203} are in the file)",
             first - 1: f"{N - 1} of {N} samples of channel 'Rig/torque' present",
             first + 27: f"the segment at byte {first} is cut off in its lead-in (27 of 28 bytes in the file)",
             len(data) - 8 * (N + 3): f"{2 * N - 3} of {2 * N} samples of channel 'Rig/omega' present",
             len(data) - 1: f"{2 * N - 1} of {2 * N} samples of channel 'Rig/torque' present"}
    capsys.readouterr()
    for keep, what in cases.items():
        cut = tmp_path / f"cut{keep}.tdms"
        cut.write_bytes(data[:keep])
        with pytest.raises(InputError) as e:
            read_measured(cut)
        msg = str(e.value)
        assert "\n" not in msg and str(cut) in msg and "the file is truncated: " in msg and what in msg, msg
    assert capsys.readouterr().err == ""


def test_tdms_segment_never_completed_is_refused(tmp_path):
    """A writer that stopped leaves the segment length 0xFFFFFFFFFFFFFFFF: refused."""
    f = si_frame()
    path = write_tdms(tmp_path / "run.tdms", [tdms_channel("Rig", "omega", f.omega.to_numpy(), "rad/s",
                                                           wf_increment=DT, wf_start_offset=0.0)])
    data = bytearray(path.read_bytes())
    data[12:20] = b"\xff" * 8
    path.write_bytes(bytes(data))
    with pytest.raises(InputError) as e:
        read_measured(path)
    assert "the file is truncated: the segment at byte 0 was never completed" in str(e.value)


def test_diagnose_a_truncated_tdms_exits_2_in_one_line(tmp_path, capsys):
    f = si_frame()
    data = two_segment_tdms(tmp_path / "run.tdms", f).read_bytes()
    cut = tmp_path / "truncated.tdms"
    cut.write_bytes(data[:len(data) - 1000])
    before = digest(cut)
    capsys.readouterr()
    code = main(["diagnose", str(CASE), "--measured", str(cut), "--out", str(tmp_path / "d")])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1, lines
    assert "truncated.tdms" in lines[0] and "the file is truncated: " in lines[0] and "Traceback" not in lines[0]
    assert not (tmp_path / "d").exists() and digest(cut) == before


def mdf_blocks(data: bytes) -> dict[str, list[int]]:
    """MDF 4 block id (``DG``, ``CG``, ``DT``...) -> the byte positions of such blocks."""
    import re

    found: dict[str, list[int]] = {}
    for m in re.finditer(rb"##[A-Z]{2}", data):
        found.setdefault(m.group()[2:].decode(), []).append(m.start())
    return found


def data_last_mf4(path, f) -> tuple[Path, int]:
    """An MF4 file (asammdf) whose data block comes last, as a logger that streams writes it:
    asammdf writes the data blocks first, so the DT block of data group 0 is copied to the end and
    the group's data link pointed at the copy. Returns the file and the copy's position."""
    src = write_mdf(path.with_name("src.mf4"), f.t.to_numpy(), {"omega": (f.omega.to_numpy(), "rad/s"),
                                                                 "torque": (f.torque.to_numpy(), "N*m")})
    data = bytearray(src.read_bytes())
    dg = mdf_blocks(bytes(data))["DG"][0]
    link = int.from_bytes(data[dg + 40:dg + 48], "little")  # dg_data: the third link after the 24-byte header
    length = int.from_bytes(data[link + 8:link + 16], "little")
    assert data[link:link + 4] == b"##DT" and length == 24 + 3 * 8 * N
    data += bytes(-len(data) % 8)
    new = len(data)
    data += data[link:link + length]
    data[dg + 40:dg + 48] = new.to_bytes(8, "little")
    path.write_bytes(bytes(data))
    return path, new


def test_mf4_truncated_anywhere_is_refused(tmp_path, capsys):
    """asammdf writes the data first and the channel metadata last: a cut anywhere is refused by the
    block structure; with the data block last (a streaming logger), a cut in it is refused naming
    the data group. Nothing reaches stderr (asammdf's destructor would print)."""
    import gc

    pytest.importorskip("asammdf", reason="MDF files need asammdf (designcalc[records])")
    f = si_frame()
    path, dt = data_last_mf4(tmp_path / "last.mf4", f)
    m = read_measured(path, initial_angle=0.25)
    assert np.array_equal(m.omega, f.omega.to_numpy()) and not m.warnings
    plain = (tmp_path / "src.mf4").read_bytes()
    data = path.read_bytes()
    capsys.readouterr()
    for source, keep, what in ((plain, 40, "40 bytes, less than its 64-byte identification block"),
                               (plain, 100, "the header block at byte 64 (104 bytes) is cut off"),
                               (plain, len(plain) // 2, "data group 0 at byte"),
                               (plain, len(plain) - 1, "is cut off"),
                               (data, dt + 1000, (f"the data block of data group 0 at byte {dt} ({24 + 24 * N} "
                                                  "bytes) is cut off, 1000 bytes of it are in the file")),
                               (data, len(data) - 1, "the data block of data group 0")):
        cut = tmp_path / f"cut{keep}.mf4"
        cut.write_bytes(source[:keep])
        with pytest.raises(InputError) as e:
            read_measured(cut)
        msg = str(e.value)
        assert "\n" not in msg and str(cut) in msg and "the file is truncated: " in msg and what in msg, msg
    gc.collect()
    assert capsys.readouterr().err == ""


def test_mf4_cycle_count_beyond_the_samples_is_refused(tmp_path):
    """A channel group that announces 2561 cycles with a data block of 1600 records: refused as
    truncated, naming the channel, the samples present and the group."""
    f = si_frame()
    path = write_mdf(tmp_path / "run.mf4", f.t.to_numpy(), {"omega": (f.omega.to_numpy(), "rad/s")})
    data = bytearray(path.read_bytes())
    cg = mdf_blocks(bytes(data))["CG"][0]
    links = int.from_bytes(data[cg + 16:cg + 24], "little")
    at = cg + 24 + 8 * links + 8  # cg_record_id, then cg_cycle_count
    assert int.from_bytes(data[at:at + 8], "little") == N
    data[at:at + 8] = (2561).to_bytes(8, "little")
    path.write_bytes(bytes(data))
    with pytest.raises(InputError) as e:
        read_measured(path)
    assert f"the file is truncated: {N} of 2561 samples of channel 'time' present (channel group 0 announces " \
           "2561 cycles)" in str(e.value)


def test_a_channel_longer_than_its_time_channel_is_refused(tmp_path):
    f = si_frame()
    path = write_tdms(tmp_path / "run.tdms", [tdms_channel("Rig", "t", f.t.to_numpy()[:-5], "s"),
                                              tdms_channel("Rig", "omega", f.omega.to_numpy(), "rad/s")])
    with pytest.raises(InputError) as e:
        read_measured(path)
    assert e.value.field == "omega" and f"has {N} samples but its time base 't' has {N - 5}" in str(e.value)


# ------------------------------------------------------------------ the torque on its own time base
TORQUE_START = -37 * DT  # [s] the torque group starts before the velocity (at -20 DT) ...
TORQUE_COUNT = 700  # ... and, every 2 DT, ends before it (at 1362 DT against 1579 DT)


def torque_at_half_rate():
    """The torque's own time base [s] (half the velocity's rate) and its values: a ramp with white
    noise (seeded), whose second differences interpolation would smooth away."""
    tt = TORQUE_START + 2 * DT * np.arange(TORQUE_COUNT)
    rng = np.random.default_rng(5)
    return tt, 100 + 400 * tt + rng.normal(0, 2.0, TORQUE_COUNT)


def check_own_torque(m, f, tt, torque, factor=1.0):
    assert np.array_equal(m.t, f.t.to_numpy()) and np.array_equal(m.omega, f.omega.to_numpy())  # nothing cut
    assert m.torque_time is not None and m.torque_t is m.torque_time
    assert np.array_equal(m.torque_time, tt)
    if factor == 1.0:
        assert np.array_equal(m.torque, torque)
    else:  # stored in kN*m: divided then multiplied by 1e3, two roundings
        assert np.max(np.abs(m.torque - torque)) <= TOL64 * np.max(np.abs(torque))
    assert f"torque kept on its own time base ({TORQUE_COUNT} samples every {2 * DT:.6g} s), not interpolated" \
        in m.warnings
    assert not any("resampled" in w or "cut off" in w for w in m.warnings), m.warnings


def test_mf4_torque_at_half_the_velocity_rate_keeps_its_own_time_base(tmp_path):
    asammdf = pytest.importorskip("asammdf", reason="MDF files need asammdf (designcalc[records])")
    f = si_frame()
    tt, torque = torque_at_half_rate()
    mdf = asammdf.MDF()
    mdf.append([asammdf.Signal(f.omega.to_numpy(), f.t.to_numpy(), unit="rad/s", name="ArmVelocity")])
    mdf.append([asammdf.Signal(torque / 1e3, tt, unit="kN*m", name="Torque")])
    mdf.save(tmp_path / "two.mf4", overwrite=True)
    mdf.close()
    m = read_measured(tmp_path / "two.mf4", channels={"omega": "ArmVelocity", "torque": "Torque"}, initial_angle=0.25)
    check_own_torque(m, f, tt, torque, factor=1e3)
    mdf = asammdf.MDF()
    mdf.append([asammdf.Signal(f.omega.to_numpy(), f.t.to_numpy(), unit="rad/s", name="omega")])
    mdf.append([asammdf.Signal(torque, tt, unit="N*m", name="torque")])
    mdf.save(tmp_path / "si.mf4", overwrite=True)
    mdf.close()
    check_own_torque(read_measured(tmp_path / "si.mf4", initial_angle=0.25), f, tt, torque)


def test_tdms_torque_waveform_at_half_the_velocity_rate_keeps_its_own_time_base(tmp_path):
    f = si_frame()
    tt, torque = torque_at_half_rate()
    path = write_tdms(tmp_path / "two.tdms", [
        tdms_channel("Rig", "omega", f.omega.to_numpy(), "rad/s", wf_increment=DT, wf_start_offset=float(f.t[0])),
        tdms_channel("Rig", "torque", torque, "N*m", wf_increment=2 * DT, wf_start_offset=TORQUE_START)])
    m = read_measured(path, initial_angle=0.25)
    # the waveform time t_i = wf_start_offset + i wf_increment, as the reader computes it
    check_own_torque(m, f, TORQUE_START + 2 * DT * np.arange(TORQUE_COUNT), torque)
    assert np.max(np.abs(m.torque_time - tt)) <= 4 * EPS  # and the written one, to rounding


def test_the_torque_time_base_is_checked_and_repaired_as_the_main_one(tmp_path):
    """Missing values filled, a non-uniform torque time resampled onto its own median step, too few
    torque samples and a gap refused, each naming torque_t (or torque)."""
    asammdf = pytest.importorskip("asammdf", reason="MDF files need asammdf (designcalc[records])")
    f = si_frame()

    def read(tt, torque):
        mdf = asammdf.MDF()
        mdf.append([asammdf.Signal(f.omega.to_numpy(), f.t.to_numpy(), unit="rad/s", name="omega")])
        mdf.append([asammdf.Signal(torque, tt, unit="N*m", name="torque")])
        mdf.save(tmp_path / "t.mf4", overwrite=True)
        mdf.close()
        return read_measured(tmp_path / "t.mf4", initial_angle=0.25)

    tt, torque = torque_at_half_rate()
    gap = torque.copy()
    gap[300] = np.nan
    m = read(tt, gap)
    assert any(w.startswith("torque: 1 missing values filled") for w in m.warnings)
    assert m.torque[300] == pytest.approx(0.5 * (torque[299] + torque[301]), rel=1e-15)
    wobbly = tt.copy()
    wobbly[1::2] += 0.1 * DT
    m = read(wobbly, 100 + 400 * wobbly)
    assert any(w.startswith("torque_t: non-uniform time steps") for w in m.warnings)
    assert np.allclose(np.diff(m.torque_time), np.median(np.diff(wobbly)), rtol=1e-9, atol=0)
    assert np.allclose(m.torque, 100 + 400 * m.torque_time, rtol=1e-13, atol=0)  # a ramp: exact to rounding
    with pytest.raises(InputError) as e:
        read(tt[:30], torque[:30])
    assert e.value.field == "torque_t" and "too few samples" in e.value.allowed
    holed = np.concatenate([tt[:300], tt[320:]])
    with pytest.raises(InputError) as e:
        read(holed, np.concatenate([torque[:300], torque[320:]]))
    assert e.value.field == "torque_t[300]" and "gap" in e.value.allowed
