"""Acquisition metadata carried by the record file itself: TDMS channel properties and the common
properties of an MDF 4 channel comment named ``measurement.KEY`` (the keys of a [measurement]
channel table, docs/case-format.md), read into the measurement's acquisition, merged under the
sidecar, and refused in one line naming the field and the file."""

import math
from pathlib import Path

import numpy as np
import pytest

asammdf = pytest.importorskip("asammdf")
nptdms = pytest.importorskip("nptdms")

from designcalc.cli import main  # noqa: E402
from designcalc.files.acquisition import record_acquisition  # noqa: E402
from designcalc.files.measured import read_measured  # noqa: E402
from designcalc.files.records import mdf_comment_metadata  # noqa: E402

CASE = str(Path(__file__).resolve().parent.parent / "cases" / "krak2016-table4.toml")
DT = 0.781e-3
TAPS = (0.25, 0.5, 0.25)


def _signals(n=2000):
    t = np.arange(n) * DT
    omega = 2.0 * np.exp(-3.0 * t) * np.sin(40.0 * t)
    torque = np.where(t < 0.1, 1200.0, 100.0)
    return t, omega, torque


def _comment(**props):
    items = "".join(f'<e name="measurement.{k}">{v}</e>' for k, v in props.items())
    return f"<CNcomment><TX>rig channel</TX><common_properties>{items}</common_properties></CNcomment>"


def _mf4(path, omega_props, torque_props=None):
    t, omega, torque = _signals()
    mdf = asammdf.MDF(version="4.10")
    sigs = [asammdf.Signal(omega, t, unit="rad/s", name="omega", comment=_comment(**omega_props))]
    sigs.append(asammdf.Signal(torque, t, unit="N*m", name="torque",
                               comment=_comment(**torque_props) if torque_props else ""))
    mdf.append(sigs)
    mdf.save(str(path), overwrite=True)
    return path


def _tdms(path, omega_props, torque_props=None):
    t, omega, torque = _signals()
    wf = {"wf_start_offset": 0.0, "wf_increment": DT}
    objs = [nptdms.GroupObject("Rig"),
            nptdms.ChannelObject("Rig", "omega", omega, properties=dict(wf, unit_string="rad/s", **{
                f"measurement.{k}": v for k, v in omega_props.items()})),
            nptdms.ChannelObject("Rig", "torque", torque, properties=dict(wf, unit_string="N*m", **{
                f"measurement.{k}": v for k, v in (torque_props or {}).items()}))]
    with nptdms.TdmsWriter(str(path)) as w:
        w.write_segment(objs)
    return path


def test_mdf_comment_common_properties_are_read():
    c = _comment(filter="butterworth", cutoff="500 Hz", order=4)
    assert mdf_comment_metadata(c) == {"filter": "butterworth", "cutoff": "500 Hz", "order": "4"}
    assert mdf_comment_metadata("plain text comment") == {}
    assert mdf_comment_metadata("<CNcomment><TX>measurement. broken") == {}


def test_an_mf4_records_butterworth_chain_is_its_acquisition(tmp_path):
    m = read_measured(_mf4(tmp_path / "run.mf4", {"filter": "butterworth", "order": 4, "cutoff": "500 Hz"},
                           {"noise": "2.4 N*m", "gain": "1.0", "gain_uncertainty": "0.05"}))
    ch = m.acquisition.channel("omega")
    assert (ch.filter, ch.order, ch.cutoff) == ("butterworth", 4, 500.0)
    tq = m.acquisition.channel("torque")
    assert tq.noise == pytest.approx(2.4) and tq.gain_uncertainty == pytest.approx(0.05)
    assert any("channel metadata" in w for w in m.warnings)


def test_a_tdms_records_fir_taps_and_numeric_properties(tmp_path):
    """A TDMS property holds no list: the taps as a string; numbers stored as numbers."""
    m = read_measured(_tdms(tmp_path / "run.tdms", {"filter": "fir", "taps": "[0.25, 0.5, 0.25]",
                                                      "delay": "1.5 ms"}, {"gain": 1.02}))
    ch = m.acquisition.channel("omega")
    assert ch.filter == "fir" and ch.taps == TAPS and ch.delay == pytest.approx(1.5e-3)
    assert m.acquisition.channel("torque").gain == pytest.approx(1.02)


def test_a_file_without_metadata_has_none(tmp_path):
    assert read_measured(_tdms(tmp_path / "run.tdms", {})).acquisition is None


def test_the_sidecar_takes_precedence_over_the_file_and_the_file_over_the_case(tmp_path):
    path = _tdms(tmp_path / "run.tdms", {"filter": "butterworth", "order": 4, "cutoff": "500 Hz"},
                 {"filter": "butterworth", "order": 2, "cutoff": "300 Hz"})
    (tmp_path / "run.meta.toml").write_text('[measurement.omega]\nfilter = "butterworth"\norder = 6\n'
                                            'cutoff = "400 Hz"\n')
    case_table = {"omega": {"filter": "none"}, "torque": {"filter": "none"}, "u_dot": {"filter": "none"}}
    m = read_measured(path)
    acq, side = record_acquisition(path, case_table, "case.toml", embedded=m.acquisition)
    assert acq.channel("omega").order == 6  # the sidecar
    assert acq.channel("torque").order == 2 and acq.channel("torque").cutoff == 300.0  # the file
    assert acq.channel("u_dot").filter == "none"  # the case
    assert side.channels.keys() == {"omega"}


@pytest.mark.parametrize("props, field, says", [
    ({"filter": "bessel"}, "measurement.omega.filter", "must be one of"),
    ({"filter": "butterworth", "order": 4, "cutoff": 500}, "measurement.omega.cutoff", "Hz"),
    ({"filter": "butterworth", "order": "four", "cutoff": "500 Hz"}, "measurement.omega.order", "integer"),
    ({"filter": "fir", "taps": "0.5, x"}, "measurement.omega.taps", "list of numbers"),
    ({"colour": "red"}, "measurement.omega.colour", "unknown key"),
])
def test_bad_metadata_in_the_file_is_one_line_naming_the_field_and_file(tmp_path, capsys, props, field, says):
    path = _tdms(tmp_path / "run.tdms", props)
    code = main(["diagnose", CASE, "--measured", str(path),
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    line = next(ln for ln in err if field in ln)
    assert says in line and "run.tdms" in line and "Traceback" not in "\n".join(err)


def test_a_cutoff_above_nyquist_in_the_file_is_refused(tmp_path, capsys):
    nyquist = 0.5 / DT
    path = _mf4(tmp_path / "run.mf4", {"filter": "butterworth", "order": 4, "cutoff": f"{math.ceil(nyquist) + 10} Hz"})
    code = main(["diagnose", CASE, "--measured", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and "measurement.omega.cutoff" in err and "Nyquist" in err
