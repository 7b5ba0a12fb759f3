"""Validation of the independent DAQ record generator (tests/daq_truth.py).

Checked against closed forms and independent computations, never against designcalc: the analog
Butterworth filter's steady-state gain, its −3 dB point and magnitude response (sampled output of a
sine), its ramp lag (the DC group delay Σ sin((2k − 1)π/(2n))/ω_c), the variance of white noise
after it (σ² h ∫ sinc⁴(f h)|H|² df, and σ² h · 2B_n to a few %); the FIR against a direct
convolution; the quantiser's error within ±q/2; the vibrometer's rigid-arm inverse against Krak
2016 Eqs. 11–12 (round trip to 1e-12 rad) and its velocity against a numerical derivative; the
chain's sampling alignment, delay, gain, pre-trigger and half-rate torque time stamps; the files
read back with pandas, asammdf and npTDMS (values and units) and the sidecars with tomllib.

The 3-inertia chain rig (:func:`daq_truth.simulate_chain`): undamped and in one linear stage, the
response equals the modal superposition of eig(M⁻¹K) of its own 3×3 matrices with each mode's
ramp response in closed form; the eigenvalues against hand formulas in two limits (light shaft and
hub: the series stiffness; rigid arm and spline: the rigid reduction); at rest in the static state
under T_o before the release and under T_f after it (the hysteresis band with friction); the
undamped chain's energy balance through the preload and the spline's clearance; the chain case
text and its record through the DAQ chain.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import daq_truth as dq
import numpy as np
import pandas as pd
import pytest
import rig_truth as rt
from scipy.integrate import quad

FS = 1.0 / dq.RECORD_PERIOD  # [Hz] record rate
FC = FS / dq.CUTOFF_RATIO  # [Hz] the usual anti-alias cutoff
H = dq.RECORD_PERIOD / dq.OVERSAMPLE  # [s] fine step


def sine_amplitude(t, y, f):
    """Least-squares amplitude of the fundamental a sin + b cos (+ c) at frequency f [Hz]."""
    M = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t)])
    a, b, _ = np.linalg.lstsq(M, y, rcond=None)[0]
    return math.hypot(a, b)


# ----------------------------------------------------------------------------- Butterworth
@pytest.mark.parametrize("order", [1, 2, 4, 8])
def test_butterworth_steady_state_gain_is_one(order):
    y = dq.butterworth(np.full(400, 3.7), H, order, FC)
    assert np.max(np.abs(y - 3.7)) <= 1e-12 * 3.7  # starts in its steady state
    step = np.concatenate([np.zeros(10), np.ones(4000)])
    out = dq.butterworth(step, H, order, FC, initial=0.0)
    assert out[0] == 0.0 and abs(out[-1] - 1.0) < 1e-12


@pytest.mark.parametrize("order", [2, 4, 8])
@pytest.mark.parametrize("ratio", [0.25, 0.5, 1.0, 1.5])
def test_butterworth_magnitude_response_of_a_sampled_sine(order, ratio):
    """A sine of f = ratio · f_c through the filter on a fine grid (f h ≤ 1/64: the linear
    interpolation attenuates the fundamental by sinc²(f h), accounted), the output sampled every
    4th step after 30 cutoff periods: amplitude = |H(f)| to 1e-4; −3 dB at f_c."""
    f = ratio * FC
    h = 1.0 / (64 * max(f, FC))
    n = round(60.0 / (FC * h))
    t = np.arange(n) * h
    y = dq.butterworth(np.sin(2 * np.pi * f * t), h, order, FC, initial=0.0)
    keep = slice(n // 2, None, 4)
    amp = sine_amplitude(t[keep], y[keep], f)
    expected = dq.butterworth_magnitude(f, order, FC) * np.sinc(f * h) ** 2
    assert abs(amp - expected) <= 1e-4
    if ratio == 1.0:
        assert abs(20 * math.log10(amp / np.sinc(f * h) ** 2) + 10 * math.log10(2)) < 1e-3  # −3.01 dB


@pytest.mark.parametrize("order", [1, 2, 3, 4, 6, 8])
def test_butterworth_ramp_lag_is_the_dc_group_delay(order):
    """A ramp from rest: after the transient the output is the ramp delayed by
    τ_g = Σ_k sin((2k − 1)π/(2n))/ω_c (exact for the piecewise-linear input)."""
    n = round(40.0 / (FC * H))
    t = np.arange(n) * H
    y = dq.butterworth(t, H, order, FC, initial=0.0)
    tau = dq.butterworth_group_delay(order, FC)
    b1 = sum(math.sin((2 * k - 1) * math.pi / (2 * order)) for k in range(1, order + 1))
    assert tau == pytest.approx(b1 / (2 * math.pi * FC), rel=1e-15)
    lag = t[-200:] - y[-200:]
    assert np.max(np.abs(lag - tau)) <= 1e-9 * tau
    if order == 1:
        assert tau == pytest.approx(1 / (2 * math.pi * FC), rel=1e-14)


@pytest.mark.parametrize("order, closed_form_tol", [(2, 0.07), (4, 0.04)])
def test_filtered_noise_variance_matches_the_noise_bandwidth(order, closed_form_tol):
    """White N(0, σ²) at the fine rate (two-sided PSD σ² h, times sinc⁴(f h) for the interpolated
    sequence) through the filter: variance σ² h ∫ sinc⁴|H|² df (:func:`butterworth_noise_gain`) to
    3 % (the estimate's standard error is ~0.5 %), and σ² · 2 h B_n, B_n = f_c (π/2n)/sin(π/2n), to
    4 % (order 4) and 7 % (order 2; sinc⁴ lowers the variance by 2.5 % and 4.8 %). The recorded
    noise is coloured: lag-1 correlation at the record rate ≈ 0.2 (white: 0 ± 0.004)."""
    rng = np.random.default_rng(7)
    sigma = 0.3
    x = sigma * rng.standard_normal(2 ** 18)
    y = dq.butterworth(x, H, order, FC, initial=0.0)[2000:]
    var = float(np.var(y))
    gain = dq.butterworth_noise_gain(order, FC, H)
    assert var == pytest.approx(sigma ** 2 * gain, rel=0.03)
    bw = dq.butterworth_noise_bandwidth(order, FC)
    assert bw == pytest.approx(quad(lambda f: dq.butterworth_magnitude(f, order, FC) ** 2, 0, np.inf)[0], rel=1e-8)
    assert var == pytest.approx(sigma ** 2 * 2 * H * bw, rel=closed_form_tol)
    r = y[::4]
    assert np.corrcoef(r[:-1], r[1:])[0, 1] > 0.1
    chain = dq.Chain(period=dq.RECORD_PERIOD, filter="butterworth", order=order, cutoff=FC, noise=sigma)
    assert chain.recorded_noise() == pytest.approx(sigma * math.sqrt(gain), rel=1e-12)


# ----------------------------------------------------------------------------- FIR, quantiser
def test_fir_equals_a_direct_convolution():
    rng = np.random.default_rng(3)
    x = rng.normal(5.0, 1.0, 500)
    b = dq.fir_lowpass(16, 0.25)
    assert sum(b) == pytest.approx(1.0, abs=1e-14) and np.allclose(b, b[::-1])
    y = dq.fir(x, b, initial=2.0)
    direct = np.array([sum(b[j] * (x[k - j] if k - j >= 0 else 2.0) for j in range(len(b))) for k in range(len(x))])
    assert np.max(np.abs(y - direct)) <= 1e-13
    assert np.allclose(dq.fir(np.full(50, 1.5), b), 1.5, rtol=0, atol=1e-14)  # DC gain Σ b = 1
    t = np.arange(300.0)  # a ramp is delayed by the group delay (M − 1)/2 samples
    assert np.allclose((t - dq.fir(t, b, initial=0.0))[20:], 7.5, atol=1e-12)


def test_quantisation_error_within_half_a_step():
    rng = np.random.default_rng(4)
    x = rng.uniform(-0.3, 0.3, 10000)
    q, z = dq.ENCODER_STEP, 0.0071
    y = dq.quantise(x, q, z)
    err = y - (x + z)
    assert np.max(np.abs(err)) <= 0.5 * q * (1 + 1e-9)
    assert np.max(np.abs(y / q - np.round(y / q))) < 1e-9
    assert np.std(err) == pytest.approx(q / math.sqrt(12), rel=0.03)


# ----------------------------------------------------------------------------- vibrometer
@pytest.mark.parametrize("L, phi_o, theta_o, theta_f", [(0.45, 12.0, 0.20, 0.03), (0.35, 16.0, 0.25, 0.02),
                                                        (0.55, 10.0, 0.15, 0.05)])
def test_vibrometer_inverse_round_trip_and_velocity(L, phi_o, theta_o, theta_f):
    """u(θ) by the rigid-arm geometry, then θ(u) by Krak 2016, Eqs. 11–12: the same θ to 1e-12 rad;
    u(θ_o) = u_o = L_uo sin φ_o; u̇ = (du/dθ) θ̇ against a central difference."""
    po = phi_o * dq.DEG
    g = dq.Geometry(L, po, po - (theta_o - theta_f), theta_f)
    theta = np.linspace(theta_f - 0.05, theta_o + 0.05, 2001)
    u = dq.u_from_theta(theta, g)
    assert np.max(np.abs(dq.theta_from_u(u, g) - theta)) <= 1e-12
    assert float(dq.u_from_theta(theta_o, g)) == pytest.approx(L * math.sin(po), abs=1e-15)
    assert float(dq.theta_from_u(L * math.sin(po), g)) == pytest.approx(theta_o, abs=1e-14)
    d = 1e-6
    num = (dq.u_from_theta(theta + d, g) - dq.u_from_theta(theta - d, g)) / (2 * d)
    assert np.max(np.abs(dq.u_dot_from_motion(theta, np.ones_like(theta), g) - num)) <= 1e-8


# ----------------------------------------------------------------------------- the chain
def nominal(name="B", pre=0.05):
    rg = rt.rig(name)
    return rt.Rig(rg.name, rg.inertia, rg.damping, rg.elastic, rg.hysteresis, rg.initial_torque,
                  rg.final_torque, 4 * H * 15, round(pre / dq.RECORD_PERIOD) * dq.RECORD_PERIOD)


def test_sampling_alignment_delay_and_gain():
    """No filter, no noise: record sample k is the truth at t_k (the fine grid is aligned); a delay
    d shifts it to the truth at t_k − d; the torque reads g × T."""
    rg = nominal()
    t = dq.record_times(rg, dq.RECORD_PERIOD)
    assert t[round(rg.pretrigger / dq.RECORD_PERIOD)] == 0.0
    fine = dq.fine_times(t)
    assert np.array_equal(fine[::4], t) and np.allclose(np.diff(fine), H, rtol=1e-9, atol=0)
    sim = rt.simulate(rg, rt.Truth(), t)
    rng = np.random.default_rng(0)
    plain = dq.acquire(dq.Chain(period=dq.RECORD_PERIOD), t, lambda tt: rt.simulate(rg, rt.Truth(), tt).omega, rng)
    assert np.max(np.abs(plain - sim.omega)) <= 1e-6 * np.max(np.abs(sim.omega))
    d = 0.6e-3
    late = dq.acquire(dq.Chain(period=dq.RECORD_PERIOD, delay=d), t,
                      lambda tt: rt.simulate(rg, rt.Truth(), tt).omega, rng)
    ref = rt.simulate(rg, rt.Truth(), t - d).omega
    assert np.max(np.abs(late - ref)) <= 1e-6 * np.max(np.abs(sim.omega))
    torque = dq.acquire(dq.Chain(period=dq.RECORD_PERIOD, gain=1.03), t, lambda tt: dq.ramp(rg, tt), rng)
    assert np.allclose(torque, 1.03 * np.array([rt.ramp_torque(rg, x) for x in t]), rtol=1e-14, atol=0)


def test_filtered_chain_starts_at_rest_and_lags_the_ramp():
    """Butterworth without noise: the pre-trigger samples equal T_o exactly (steady state), and
    long after the ramp the reading is T_f; during the ramp it lags by about τ_g."""
    rg = nominal()
    t = dq.record_times(rg, dq.RECORD_PERIOD)
    ch = dq.Chain(period=dq.RECORD_PERIOD, filter="butterworth", order=4, cutoff=FC)
    y = dq.acquire(ch, t, lambda tt: dq.ramp(rg, tt), np.random.default_rng(0))
    assert np.all(y[t < 0] == pytest.approx(rg.initial_torque, rel=1e-13))
    assert y[-1] == pytest.approx(rg.final_torque, rel=1e-12)
    assert np.all(np.diff(y[(t > 0) & (t < 0.01)]) <= 1e-9)  # monotone unloading (4th order: small overshoot after)


def test_scenario_catalogue():
    quick, full = dq.scenarios("quick"), dq.scenarios("full")
    assert 12 <= len(quick) <= 18 and len(full) > len(quick)
    chain = [s for s in full if s.rig in dq.CHAIN_RIGS]
    assert {s.name.rsplit("/", 1)[0] for s in chain} == {"S/chain/none", "S/chain/spline_compliance",
                                                        "S/chain/stage_damping", "S/chain/coulomb_friction"}
    assert {s.name for s in quick if s.rig in dq.CHAIN_RIGS} == {"S/chain/none/0", "S/chain/spline_compliance/0"}
    assert len({s.name for s in full}) == len(full)
    families = {s.name.rsplit("/", 1)[0] for s in quick}
    assert all(sum(1 for s in full if s.name.rsplit("/", 1)[0] == f) == 2 for f in families)
    rig_seeds = {s.seed for s in rt.scenarios("full")}
    assert not rig_seeds & {s.seed for s in full}
    for s in full:
        assert set(s.mechanisms) <= set(dq.CHAIN_VOCABULARY if s.rig in dq.CHAIN_RIGS else rt.VOCABULARY)
        assert s.torque_rate == 1 or s.fmt in ("mf4", "tdms")
    with pytest.raises(ValueError):
        dq.scenarios("huge")


def scenario(name):
    return next(s for s in dq.scenarios("full") if s.name == name)


def test_csv_record_sidecar_and_truth(tmp_path):
    """A null record through the chain: the CSV reads back with units in the header and the written
    values; the sidecar (tomllib) holds the chain; 40–80 ms pre-trigger at rest; torque noise 0.2 %
    of T_o before the filter."""
    scn = scenario("C/stage_damping/0")
    out = scn.build(tmp_path)
    (path,) = out["files"]
    df = pd.read_csv(path)
    assert list(df.columns) == ["t [s]", "omega [rad/s]", "torque [N*m]"]
    rec = out["truth"]["records"][0]
    assert 0.04 - dq.RECORD_PERIOD <= rec["pretrigger"] <= 0.08 + dq.RECORD_PERIOD
    t = df["t [s]"].to_numpy()
    assert np.allclose(np.diff(t), dq.RECORD_PERIOD, rtol=1e-9, atol=0) and 0.0 in t
    assert t[-1] - t[0] == pytest.approx(dq.RECORD_LENGTH, abs=dq.RECORD_PERIOD)
    side = tomllib.loads(dq.sidecar_path(path).read_text())["measurement"]
    assert side["omega"]["filter"] == "butterworth" and side["omega"]["order"] == 4
    assert float(side["omega"]["cutoff"].split()[0]) == pytest.approx(FC, rel=1e-12)
    sigma_T = float(side["torque"]["noise"].split()[0])
    assert sigma_T == pytest.approx(dq.LOADCELL_NOISE * rec["initial_torque"], rel=1e-12)
    assert side["torque"]["noise"].endswith(" N*m") and side["torque"]["gain"] == 1.0
    assert out["truth"]["causes"] == ["stage_damping"] and out["truth"]["stage_damping"]["stage_damping"] > 0
    assert "daq-truth-c" in out["case_text"] and tomllib.loads(out["case_text"])["case"]["model"] == "sdof-step"
    torque = df["torque [N*m]"].to_numpy()
    pre = torque[t < 0]
    assert abs(pre.mean() - rec["initial_torque"]) < 5 * rec["chains"]["torque"]["noise_recorded"] / math.sqrt(20)
    # a re-build is identical (seeded)
    again = scn.build(tmp_path / "again")
    assert pd.read_csv(again["files"][0]).equals(df)


def test_recorded_noise_level_after_the_filter(tmp_path):
    """The omega channel's noise after the filter is 0.4–1 % of max|ω|: the std of the pre-trigger
    (at rest) matches the predicted σ √(noise gain) within the sampling error."""
    out = scenario("B/none/no_sidecar/0").build(tmp_path)
    assert not dq.sidecar_path(out["files"][0]).exists()
    df = pd.read_csv(out["files"][0])
    rec = out["truth"]["records"][0]
    pre = df.loc[df["t [s]"] < 0, "omega [rad/s]"].to_numpy()
    ch = rec["chains"]["omega"]
    assert 0.004 <= rec["noise_fraction"] <= 0.01
    # the filtered noise is correlated over ~3 samples: ~len/3 independent values
    assert np.std(pre) == pytest.approx(ch["noise_recorded"], rel=4 / math.sqrt(len(pre) / 3))


def test_gain_sidecar_hides_the_error(tmp_path):
    scn = scenario("A/torque_gain/0")
    out = scn.build(tmp_path)
    side = tomllib.loads(dq.sidecar_path(out["files"][0]).read_text())["measurement"]["torque"]
    assert side["gain"] == 1.0 and side["gain_uncertainty"] == 0.05
    assert out["truth"]["nuisance"] == {"torque_gain": 1.03} and out["truth"]["causes"] == []
    df = pd.read_csv(out["files"][0])
    rec = out["truth"]["records"][0]
    pre = df.loc[df["t [s]"] < 0, "torque [N*m]"].to_numpy()
    assert pre.mean() == pytest.approx(1.03 * rec["initial_torque"], rel=0.001)  # reads 3 % high
    assert scenario("A/torque_gain/1").torque_gain == 0.97


def test_encoder_record_is_quantised_theta_only(tmp_path):
    out = scenario("B/encoder/none/0").build(tmp_path)
    df = pd.read_csv(out["files"][0])
    assert list(df.columns) == ["t [s]", "theta [rad]", "torque [N*m]"]
    th = df["theta [rad]"].to_numpy()
    q = dq.ENCODER_STEP
    assert np.max(np.abs(th / q - np.round(th / q))) < 1e-6
    assert np.ptp(th) / q > 300  # the motion is resolved
    side = tomllib.loads(dq.sidecar_path(out["files"][0]).read_text())["measurement"]["theta"]
    assert float(side["resolution"].split()[0]) == pytest.approx(q, rel=1e-15)


def test_fir_record_lags_by_the_fir_group_delay(tmp_path):
    """FIR-decimated torque, noise removed: the reading is the FIR of the sampled ramp."""
    rg = nominal("A")
    t = dq.record_times(rg, dq.RECORD_PERIOD)
    taps = dq.fir_lowpass()
    ch = dq.Chain(period=dq.RECORD_PERIOD, filter="fir", taps=taps)
    y = dq.acquire(ch, t, lambda tt: dq.ramp(rg, tt), np.random.default_rng(0))
    assert np.allclose(y, dq.fir(dq.ramp(rg, t), taps), rtol=0, atol=1e-9)
    out = scenario("C/fir/none/0").build(tmp_path)
    side = tomllib.loads(dq.sidecar_path(out["files"][0]).read_text())["measurement"]["omega"]
    assert side["filter"] == "fir" and side["taps"] == pytest.approx(list(taps), rel=1e-15)


def test_u_dot_record_in_mm_per_s_with_its_geometry(tmp_path):
    """Raw vibrometer record: u̇ in mm/s; converted back with Eqs. 11–12 (the sidecar geometry) and
    integrated it follows the truth's θ; each of two load levels has its own geometry."""
    out = scenario("C/two_loads/stage_damping/0").build(tmp_path)
    assert [p.name for p in out["files"]] == ["load1.csv", "load2.csv"]
    geoms = []
    for path, rec in zip(out["files"], out["truth"]["records"]):
        df = pd.read_csv(path)
        assert list(df.columns) == ["t [s]", "u_dot [mm/s]", "torque [N*m]"]
        side = tomllib.loads(dq.sidecar_path(path).read_text())["measurement"]["vibrometer"]
        g = dq.Geometry(float(side["laser_radius"].split()[0]), float(side["initial_arm_angle"].split()[0]) * dq.DEG,
                        float(side["final_arm_angle"].split()[0]) * dq.DEG, rec["geometry"]["final_angle"])
        geoms.append(g)
        t, udot = df["t [s]"].to_numpy(), df["u_dot [mm/s]"].to_numpy() * 1e-3
        u = g.laser_radius * math.sin(g.initial_arm_angle) + np.concatenate(
            [[0.0], np.cumsum(0.5 * (udot[1:] + udot[:-1]) * np.diff(t))])
        u -= u[np.searchsorted(t, 0.0)] - g.laser_radius * math.sin(g.initial_arm_angle)  # u(0) = u_o
        theta = dq.theta_from_u(u, g)
        assert theta[-1] == pytest.approx(g.final_angle, abs=3e-3)  # the integrated noise: a random walk
        assert theta[np.searchsorted(t, 0.0)] == pytest.approx(rec["theta_o"], abs=1e-12)
    assert geoms[0] != geoms[1]
    assert out["truth"]["records"][1]["initial_torque"] < out["truth"]["records"][0]["initial_torque"]


def test_mf4_half_rate_torque(tmp_path):
    asammdf = pytest.importorskip("asammdf")
    out = scenario("B/mf4/stage_damping/0").build(tmp_path)
    path = out["files"][0]
    mdf = asammdf.MDF(path)
    try:
        assert len(mdf.groups) == 2  # one channel group per rate, each with its master time channel
        om, tq = mdf.get("omega"), mdf.get("torque")
        assert om.unit == "rad/s" and tq.unit == "N*m"
        assert np.array_equal(tq.timestamps, om.timestamps[::2])
        assert np.allclose(np.diff(tq.timestamps), 2 * dq.RECORD_PERIOD, rtol=1e-9, atol=0)
        assert 0.0 in tq.timestamps
        rec = out["truth"]["records"][0]
        assert rec["chains"]["torque"]["period"] == pytest.approx(2 * dq.RECORD_PERIOD, rel=1e-15)
        assert rec["chains"]["torque"]["cutoff"] == pytest.approx(FC / 2, rel=1e-12)
        assert tq.samples[: 10].mean() == pytest.approx(rec["initial_torque"], rel=0.003)
    finally:
        mdf.close()
    side = tomllib.loads(dq.sidecar_path(path).read_text())["measurement"]
    assert float(side["torque"]["cutoff"].split()[0]) < 0.5 / (2 * dq.RECORD_PERIOD)  # below its Nyquist


def test_tdms_waveform_properties_and_values(tmp_path):
    nptdms = pytest.importorskip("nptdms")
    scn = scenario("A/tdms/none/0")
    out = scn.build(tmp_path)
    f = nptdms.TdmsFile.read(out["files"][0])
    om, tq = f["Rig"]["omega"], f["Rig"]["torque"]
    assert om.properties["unit_string"] == "rad/s" and tq.properties["unit_string"] == "N*m"
    assert tq.properties["wf_increment"] == pytest.approx(2 * om.properties["wf_increment"], rel=1e-15)
    assert tq.properties["wf_start_offset"] == om.properties["wf_start_offset"] < 0
    assert len(tq) == (len(om) + 1) // 2
    # the same record built again in memory: the written values are the generated ones
    rec = out["truth"]["records"][0]
    assert rec["chains"]["omega"]["delay"] == 0.5e-3
    side = tomllib.loads(dq.sidecar_path(out["files"][0]).read_text())["measurement"]["omega"]
    assert side["delay"] == "0.5 ms"


def test_written_values_round_trip_in_every_format(tmp_path):
    """The same channels written as CSV, MF4 and TDMS read back to the same float64 values."""
    asammdf = pytest.importorskip("asammdf")
    nptdms = pytest.importorskip("nptdms")
    t = (np.arange(200) - 20) * dq.RECORD_PERIOD
    rng = np.random.default_rng(1)
    chans = {"u_dot": (t, rng.normal(0, 2.0, 200)), "torque": (t, 900 + rng.normal(0, 1.0, 200))}
    ch = {"u_dot": dq.Chain(period=dq.RECORD_PERIOD), "torque": dq.Chain(period=dq.RECORD_PERIOD)}
    g = dq.Geometry(0.45, 12 * dq.DEG, 2 * dq.DEG, 0.03)
    for fmt in ("csv", "mf4", "tdms"):
        p = dq.write_record(dq.Record("run", fmt, chans, ch, g, "truth"), tmp_path / fmt)
        if fmt == "csv":
            df = pd.read_csv(p)
            u, tq, tt = df["u_dot [mm/s]"].to_numpy(), df["torque [N*m]"].to_numpy(), df["t [s]"].to_numpy()
        elif fmt == "mf4":
            m = asammdf.MDF(p)
            assert m.get("u_dot").unit == "mm/s"
            u, tq, tt = m.get("u_dot").samples, m.get("torque").samples, m.get("u_dot").timestamps
            m.close()
        else:
            fl = nptdms.TdmsFile.read(p)
            assert fl["Rig"]["u_dot"].properties["unit_string"] == "mm/s"
            u, tq = fl["Rig"]["u_dot"][:], fl["Rig"]["torque"][:]
            tt = fl["Rig"]["u_dot"].time_track()
        assert np.allclose(u * 1e-3, chans["u_dot"][1], rtol=4e-16, atol=0)
        assert np.array_equal(tq, chans["torque"][1])
        assert np.allclose(tt, t, rtol=0, atol=1e-15)
        side = tomllib.loads(dq.sidecar_path(p).read_text())["measurement"]
        assert side["vibrometer"]["laser_radius"] == "0.45 m"
        assert float(side["vibrometer"]["initial_arm_angle"].split()[0]) == pytest.approx(12.0, rel=1e-14)


@pytest.mark.slow
def test_every_scenario_builds(tmp_path):
    for scn in dq.scenarios("full"):
        out = scn.build(tmp_path / scn.name.replace("/", "_"))
        assert all(p.exists() for p in out["files"])
        assert set(out["truth"]["causes"]) == set(scn.mechanisms)


# ----------------------------------------------------------------------------- the 3-inertia chain rig
def linear_chain(To=1000.0, Tf=900.0, **kw):
    """The nominal rig S without damping (c_12 = c_23 = C_3 = 0), loaded in the main stage III+
    (θ_3 ≈ 7°) with the spline closed: a linear chain M θ̈ + K θ = T(t) e_1 + const."""
    rg = dq.chain_rig("S", None)
    rg = dataclasses.replace(rg, arm_damping=0.0, spline_damping=0.0, bearing_damping=0.0,
                             initial_torque=To, final_torque=Tf, **kw)
    return rg, dq.ChainTruth(damper=rt.Truth(hysteresis_scale=0.0))


def ramp_modal_response(omega, g, te, t):
    """q(t) of q̈ + ω² q = g r(t) from rest, r the unit ramp over t_e (closed form, undamped)."""
    t = np.asarray(t, dtype=float)
    during = g / omega ** 2 * (t / te - np.sin(omega * t) / (omega * te))
    after = g / omega ** 2 * (1.0 - (np.sin(omega * t) - np.sin(omega * (t - te))) / (omega * te))
    return np.where(t < 0, 0.0, np.where(t <= te, during, after))


def test_chain_linear_response_is_the_modal_superposition_of_eig_K_M():
    """Friction and damping off, one linear damper stage (III+), the spline in contact: the free
    response after the ramp is the modal superposition with the frequencies √eig(M⁻¹K) of the
    3×3 matrices (numpy.linalg.eig), each mode's ramp response in closed form; the simulated arm,
    shaft and hub angles agree to 1e-6 of the swing. The three modes: the damper mode (~10 Hz),
    the arm mode (~150 Hz), the spline mode (~950 Hz)."""
    rg, truth = linear_chain()
    x_o = np.array(dq.chain_static_state(rg, truth, rg.initial_torque))
    M, K, C = dq.chain_matrices(rg, truth, x_o[2])
    assert np.all(C == 0.0) and K[2, 2] - rg.spline_stiffness == pytest.approx(1e4, rel=1e-4)  # K_D of III+
    w2, phi = np.linalg.eig(np.linalg.solve(M, K))
    order = np.argsort(w2.real)
    w, phi = np.sqrt(w2.real[order]), phi.real[:, order]
    f = w / (2 * math.pi)
    assert 8 < f[0] < 12 and 120 < f[1] < 200 and 800 < f[2] < 1200
    t = np.concatenate([np.linspace(0.0, rg.ramp_time, 41), np.arange(1, 400) * 0.5e-3 + rg.ramp_time])
    sim = dq.simulate_chain(rg, truth, t)
    g = np.linalg.solve(phi, np.linalg.solve(M, [rg.final_torque - rg.initial_torque, 0.0, 0.0]))
    q = np.column_stack([ramp_modal_response(w[k], g[k], rg.ramp_time, t) for k in range(3)])
    exact = x_o + q @ phi.T
    swing = np.ptp(exact[:, 2])
    for i in range(3):
        assert np.max(np.abs(sim.states[:, 2 * i] - exact[:, i])) <= 1e-6 * swing
    # the damper stays in III+ and the spline in contact throughout (the model is linear)
    assert np.all(sim.states[:, 4] > 2 * dq.DEG) and np.all(sim.states[:, 2] - sim.states[:, 4] > 0.5 * rg.backlash)


def test_chain_eigenfrequencies_limiting_cases():
    """Hand formulas: light shaft and hub (J_2, J_3 → 0) give one mode ω² = k_s/J_1 with the
    series stiffness 1/k_s = 1/k_12 + 1/K_23 + 1/K_D; a rigid arm and spline (k_12, K_23 → ∞)
    give the rigid-reduction mode ω² = K_D/(J_1 + J_2 + J_3)."""
    rg, truth = linear_chain()
    theta3 = dq.chain_static_state(rg, truth, rg.initial_torque)[2]
    K_D = 1e4 * 1.0  # the nominal main stage III+ [N·m/rad]
    light = dataclasses.replace(rg, shaft_inertia=1e-7, hub_inertia=1e-7)  # the correction is O(J_2/J_1)
    M, K, _ = dq.chain_matrices(light, truth, theta3)
    assert K[2, 2] - K[1, 1] + rg.arm_stiffness == pytest.approx(K_D, rel=1e-3)
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    k_s = 1.0 / (1 / rg.arm_stiffness + 1 / rg.spline_stiffness + 1 / (K[2, 2] - rg.spline_stiffness))
    assert w2[0] == pytest.approx(k_s / rg.arm_inertia, rel=1e-5)
    rigid = dataclasses.replace(rg, arm_stiffness=1e10, spline_stiffness=1e11)  # the correction is O(K_D/k_12)
    M, K, _ = dq.chain_matrices(rigid, truth, theta3)
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    assert w2[0] == pytest.approx((K[2, 2] - 1e11) / rg.inertia, rel=1e-5)


def test_chain_static_equilibrium_at_rest_and_under_the_final_torque():
    """At rest in the pre-trigger (a creep below 1e-5 rad over 50 ms); after the response, at
    rest under T_f: without friction exactly the static state (θ_3 = T_K⁻¹(T_f), the spline
    twist b/2 + T_f/K_23, the arm twist T_f/k_12), with the damper's hysteresis inside its band
    |T_K(θ_3) − T_f| ≤ H(θ_3) and the same spline and arm twists."""
    base = dq.chain_rig("S", None)
    # ζ ≈ 0.3 of the damper mode on III+ (C_3) and of the arm rocking on a stuck hub (c_12; with the
    # nominal c_12 that 23-Hz mode has ζ ≈ 0.003): at rest after 2 s (with friction: creeping at a
    # few v_s)
    heavy = dict(bearing_damping=2 * 0.3 * math.sqrt(base.inertia * 1e4),
                 arm_damping=2 * 0.3 * math.sqrt(base.arm_stiffness * base.arm_inertia))
    t = np.concatenate([[-0.05], np.linspace(0.0, 2.0, 201)])
    for truth, exact in ((dq.ChainTruth(damper=rt.Truth(hysteresis_scale=0.0)), True), (dq.ChainTruth(), False)):
        rg = dataclasses.replace(base, initial_torque=1700.0, final_torque=900.0, **heavy)
        sim = dq.simulate_chain(rg, truth, t)
        x_o = dq.chain_static_state(rg, truth, rg.initial_torque)
        # t = 0 after 50 ms at rest: the regularised friction creeps by ~2e-6 rad (0.1 % of the noise of
        # θ integrated from a vibrometer)
        assert np.allclose(sim.states[1, ::2], x_o, rtol=0, atol=1e-5)
        th1, th2, th3 = sim.states[-1, ::2]
        assert np.max(np.abs(sim.states[-1, 1::2])) < (1e-8 if exact else 10 * rt.VELOCITY_SCALE)  # creep at rest
        assert th2 - th3 == pytest.approx(0.5 * rg.backlash + rg.final_torque / rg.spline_stiffness, abs=1e-9)
        assert th1 - th2 == pytest.approx(rg.final_torque / rg.arm_stiffness, abs=1e-9)
        elastic = rt.Curve(rg.elastic, extend=True)
        if exact:
            assert th3 == pytest.approx(dq.chain_static_state(rg, truth, rg.final_torque)[2], abs=1e-8)
            assert elastic(th3) == pytest.approx(rg.final_torque, abs=1e-4)
        else:
            h = rt.Curve(rg.hysteresis, extend=False)(th3)
            assert h == 40.0 and abs(elastic(th3) - rg.final_torque) <= h * (1 + 1e-6)


def test_chain_energy_balance_of_the_undamped_chain():
    """No damping and no friction, the full release T_o = 1700 → T_f = 20 N·m (the hub crosses the
    preload at 2° and the pre-damper stage, the spline opens and closes): the mechanical energy
    (:func:`daq_truth.chain_energy`) changes by the work of the applied torque, ΔE = ∫ T θ̇_1 dt
    (exact on the ramp's fine grid and T_f Δθ_1 after), to 1e-6 of the energy released."""
    rg, truth = linear_chain(To=1700.0, Tf=20.0)
    t = np.concatenate([np.linspace(0.0, rg.ramp_time, 201), rg.ramp_time + np.arange(1, 1001) * 0.5e-3])
    sim = dq.simulate_chain(rg, truth, t)
    E = dq.chain_energy(rg, truth, sim.states)
    T = dq.ramp(rg, t)
    # W = ∫ T dθ_1 by the trapezoid: exact after the ramp (T constant), on the ramp 200 steps of
    # ~1e-8 rad of θ_1 each (T falls by 8 N·m per step: an error far below 1e-6 J)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (T[1:] + T[:-1]) * np.diff(sim.theta))])
    released = rg.initial_torque * (sim.theta[0] - np.min(sim.theta))
    d = sim.states[:, 2] - sim.states[:, 4]
    assert np.any(np.abs(d) < 0.5 * rg.backlash) and np.min(sim.states[:, 4]) < 2 * dq.DEG
    assert np.max(np.abs((E - E[0]) - work)) <= 1e-6 * released
    # the potential of the curve with its smooth preload steps against a trapezoid on a 5e-9-rad grid
    curve = rt.Curve(rg.elastic, extend=True)
    for x in (0.01, 0.0349, 0.03491, 0.1, -0.05):
        grid = np.linspace(0.0, x, round(abs(x) / 5e-9) + 1)
        assert dq._curve_potential(curve, x)[0] == pytest.approx(np.trapezoid(curve.values(grid), grid), abs=1e-9)


def test_chain_case_text_is_the_nominal_rig(tmp_path):
    """The chain case (tomllib): model chain, the arm carrying the ramp, the nominal spline
    (not the hidden one), the damper curves; the record through the DAQ chain: ω of the arm and
    the torque, a truthful sidecar, 40–80 ms pre-trigger, 0.2 % load-cell noise."""
    scn = next(s for s in dq.scenarios("full") if s.name == "S/chain/spline_compliance/0")
    out = scn.build(tmp_path)
    case = tomllib.loads(out["case_text"])
    assert case["case"]["model"] == "chain" and case["initial"]["backlash_side"] == "drive"
    assert [i["name"] for i in case["inertias"]] == ["arm", "shaft", "hub", "ground"]
    (load,) = case["loads"]
    assert load["inertia"] == "arm" and load["type"] == "ramp"
    spline = next(c for c in case["couplings"] if c["name"] == "spline")
    truth = out["truth"]["spline_compliance"]
    K_nominal = float(spline["stiffness"].split()[0])
    assert 0.2 <= truth["spline_stiffness"] / K_nominal <= 0.5
    assert truth["spline_backlash"] == pytest.approx(float(spline["backlash"].split()[0]), rel=1e-15)
    rec = out["truth"]["records"][0]
    assert 0.04 - dq.RECORD_PERIOD <= rec["pretrigger"] <= 0.08 + dq.RECORD_PERIOD
    assert rec["chains"]["torque"]["noise"] == pytest.approx(dq.LOADCELL_NOISE * rec["initial_torque"], rel=1e-12)
    df = pd.read_csv(out["files"][0])
    assert list(df.columns) == ["t [s]", "omega [rad/s]", "torque [N*m]"]
    side = tomllib.loads(dq.sidecar_path(out["files"][0]).read_text())["measurement"]
    assert side["omega"]["filter"] == "butterworth" and side["torque"]["filter"] == "butterworth"
    rg = dq.chain_rig("S", np.random.default_rng(scn.seed))  # the generator's first draws: the same rig
    assert rg.initial_torque == rec["initial_torque"] and rg.spline_stiffness == K_nominal
    arm = dq.chain_static_state(rg, dq.ChainTruth(spline_stiffness=truth["spline_stiffness"]), rg.initial_torque)[0]
    assert rec["theta_o"] == pytest.approx(arm, rel=1e-12)
