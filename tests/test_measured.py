"""Measured-data reader: checks, repairs, derived signals, vibrometer geometry (Krak 2016, Eqs. 11-12)."""

import math

import numpy as np
import pandas as pd
import pytest

from designcalc.errors import InputError
from designcalc.signals.measurement import (VibrometerGeometry, cumulative_trapezoid, difference_noise,
                                            vibrometer_angle, vibrometer_to_motion)
from designcalc.files.measured import read_measured

DT = 0.781e-3


def record(n=800, amp=0.1, w=60.0):
    t = np.arange(n) * DT
    theta = 0.2 + amp * np.exp(-2 * t) * np.cos(w * t)
    omega = np.gradient(theta, t)
    return pd.DataFrame({"t": t, "theta": theta, "omega": omega})


def write(tmp_path, frame, name="m.csv"):
    p = tmp_path / name
    frame.to_csv(p, index=False)
    return p


def test_reads_and_derives(tmp_path):
    f = record()
    m = read_measured(write(tmp_path, f[["t", "omega"]]), initial_angle=0.3)
    assert m.measured == ("omega",) and set(m.derived) == {"theta", "alpha"}
    # θ = θ(0) + ∫ω: trapezoidal integration of a 60-rad/s signal at 0.781 ms, error O((ωτ_s)²) of the swing
    expect = 0.3 + f.theta.to_numpy() - f.theta[0]
    assert np.max(np.abs(m.theta - expect)) < 1e-3 * 0.2
    assert not m.warnings


def test_extra_columns_ignored_and_case_insensitive(tmp_path):
    f = record().rename(columns={"theta": " Theta"})
    f["accel_v"] = 1.0
    m = read_measured(write(tmp_path, f))
    assert m.measured == ("theta", "omega")


def test_nan_repaired_with_warning_or_refused(tmp_path):
    f = record()
    f.loc[100, "omega"] = np.nan
    m = read_measured(write(tmp_path, f))
    assert np.isfinite(m.omega).all() and any("missing values filled" in w for w in m.warnings)
    f.loc[200:210, "omega"] = np.nan
    with pytest.raises(InputError) as e:
        read_measured(write(tmp_path, f))
    assert e.value.field.startswith("omega[")


def test_unsorted_and_repeated_time_repaired(tmp_path):
    f = record()
    g = pd.concat([f.iloc[:300], f.iloc[[299]], f.iloc[300:]]).iloc[::-1]
    m = read_measured(write(tmp_path, g))
    assert np.all(np.diff(m.t) > 0) and len(m.t) == len(f)
    assert any("sorted" in w for w in m.warnings) and any("repeated" in w for w in m.warnings)


def test_too_few_samples_and_too_short(tmp_path):
    with pytest.raises(InputError) as e:
        read_measured(write(tmp_path, record(n=20)))
    assert e.value.field == "t" and "too few" in e.value.allowed
    with pytest.raises(InputError) as e:
        read_measured(write(tmp_path, record(n=100)), natural_period=1.0)
    assert "shorter than one natural period" in e.value.allowed


def test_missing_columns_refused(tmp_path):
    f = record()
    with pytest.raises(InputError) as e:
        read_measured(write(tmp_path, f[["theta"]]))
    assert e.value.field == "t"
    with pytest.raises(InputError) as e:
        read_measured(write(tmp_path, f[["t"]].assign(x=1.0)))
    assert e.value.field == "(columns)"


def test_degrees_detected(tmp_path):
    f = record(amp=0.3)
    g = f.assign(theta=np.degrees(f.theta))
    m = read_measured(write(tmp_path, g))
    assert np.allclose(m.theta, f.theta) and any("deg" in w for w in m.warnings)
    g = f[["t", "omega"]].assign(omega=np.degrees(f.omega))
    m = read_measured(write(tmp_path, g))
    assert np.allclose(m.omega, f.omega)
    g = f  # consistent radians: untouched
    assert not read_measured(write(tmp_path, g)).warnings


def test_nonuniform_time_resampled(tmp_path):
    f = record()
    f.loc[1::2, "t"] += 0.1 * DT
    m = read_measured(write(tmp_path, f))
    assert np.allclose(np.diff(m.t), np.diff(m.t)[0]) and any("resampled" in w for w in m.warnings)
    f = record()
    f = f.drop(index=range(300, 320))
    with pytest.raises(InputError) as e:
        read_measured(write(tmp_path, f))
    assert "gap" in e.value.allowed


def test_difference_noise_white():
    rng = np.random.default_rng(1)
    y = rng.normal(0, 0.3, 20000) + np.sin(np.arange(20000) * 0.01)
    # 20,000 samples: relative standard error of the estimate ≈ 1 %
    assert difference_noise(y) == pytest.approx(0.3, rel=0.04)


def test_vibrometer_geometry_rigid_arm():
    """The arm turns by φ(t); the beam is perpendicular to the x-axis at x_b = L_uo cos φ_o and
    hits the radial reflecting surface at y = x_b tan φ. Eqs. 11-12 with u(0) = u_o must give back
    θ(t) = θ(0) + φ(t) − φ_o and θ̇ = φ̇."""
    g = VibrometerGeometry(laser_radius=0.45, initial_arm_angle=math.radians(12), final_arm_angle=math.radians(10),
                           final_angle=0.02)
    t = np.arange(4000) * 1e-4
    phi = g.initial_arm_angle - 0.1 * (1 - np.cos(30 * t))
    phi_dot = -3.0 * np.sin(30 * t)
    xb = g.laser_radius * math.cos(g.initial_arm_angle)
    u_dot = xb * phi_dot / np.cos(phi) ** 2
    theta, omega = vibrometer_to_motion(t, u_dot, g)
    theta0 = g.final_angle + g.initial_arm_angle - g.final_arm_angle
    # trapezoidal integration of u̇ at 0.1 ms: error O(h²) ≈ 1e-7 rad
    assert np.max(np.abs(theta - (theta0 + phi - g.initial_arm_angle))) < 1e-6
    assert np.max(np.abs(omega - phi_dot)) < 1e-4
    u = xb * np.tan(phi)
    assert np.allclose(vibrometer_angle(u, g), theta0 + phi - g.initial_arm_angle, atol=1e-12)


def test_vibrometer_column(tmp_path):
    g = VibrometerGeometry(0.45, math.radians(12), math.radians(10), 0.02)
    t = np.arange(1000) * DT
    u_dot = 0.01 * np.sin(40 * t)
    p = write(tmp_path, pd.DataFrame({"t": t, "u_dot": u_dot}))
    m = read_measured(p, geometry=g)
    assert m.measured == ("theta", "omega")
    with pytest.raises(InputError) as e:
        read_measured(p)
    assert e.value.field == "u_dot"


def test_cumulative_trapezoid_exact_for_linear():
    t = np.linspace(0, 1, 11)
    assert cumulative_trapezoid(2 * t, t)[-1] == pytest.approx(1.0)
