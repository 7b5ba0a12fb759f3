"""The diagnosis through a data-acquisition chain (anti-alias filters, a noisy load cell, mixed
rates, sidecar metadata), on records of the independent generator ``tests/daq_truth.py`` (its own
physics from ``tests/rig_truth.py``, its own filters by ``scipy.signal.lsim`` of the analog
Butterworth), and the pieces it rests on: the noise model (:mod:`designcalc.signals.noise`), the
flat torque plateaus (:func:`designcalc.signals.forcing.level_plateaus`) and the channel chain
(:mod:`designcalc.signals.acquisition`).

The whole confusion suite is ``benchmarks/diagnosis_daq_suite.py``; here a few scenarios each
(the slow ones marked)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import signal as sps

import daq_truth as dq
from daq_diagnose import diagnose_scenario
from designcalc.cli import main
from designcalc.signals.acquisition import ChannelChain, apply_chain, noise_autocorrelation
from designcalc.signals.forcing import fit_forcing, level_plateaus
from designcalc.signals.noise import _whiteness_p, fit_noise


# ------------------------------------------------------------------ the pieces
def test_the_butterworth_chain_equals_the_analog_filter_on_a_ramp():
    """The simulation's filter (bilinear, prewarped, at 4x the rate) against the analog filter
    integrated exactly by lsim: a 4-ms ramp through a 4th-order 500-Hz low-pass. The difference is
    the bilinear transform's warping, O((f dt)^2): below 1e-3 of the ramp height here."""
    dt = 0.781e-3 / 4
    t = np.arange(0, 0.05, dt)
    y = np.interp(t, [0.01, 0.014], [0.0, 1.0])
    chain = ChannelChain("butterworth", order=4, cutoff=500.0)
    ours = apply_chain(chain, t, y, dt)
    b, a = sps.butter(4, 2 * math.pi * 500.0, analog=True)
    _, ref, _ = sps.lsim(sps.lti(b, a), y, t)
    assert np.max(np.abs(ours - ref)) < 1e-3
    # the ramp's lag is the filter's DC group delay (Σ sin((2k-1)π/2n)/ω_c)
    assert chain.group_delay(dt) == pytest.approx(dq.butterworth_group_delay(4, 500.0), rel=1e-12)


def test_filtered_noise_is_whitened_by_the_chain_model():
    """White noise at 4x the rate through the analog filter, sampled: the AR model from the chain's
    autocorrelation whitens it (Ljung-Box not rejected), the data-driven white estimate reads low."""
    rng = np.random.default_rng(5)
    dt = 0.781e-3
    chain = ChannelChain("butterworth", order=4, cutoff=1 / dt / 2.56)
    fine = dt / 4 * np.arange(4 * 6000)
    x = dq.butterworth(rng.normal(0, 1, len(fine)), dt / 4, 4, chain.cutoff, initial=0.0)[::4][200:]
    model = fit_noise([x[:400]], autocorrelation=noise_autocorrelation(chain, dt))
    assert model.order >= 2
    e = model.whiten(x[400:])
    assert _whiteness_p([e - e.mean()], 20) > 1e-3
    assert np.std(e) / model.innovation_sd == pytest.approx(1.0, abs=0.1)
    # the second-difference estimate of the same noise reads about 17 % low (the figure)
    assert np.std(np.diff(x, 2)) / math.sqrt(6) < 0.9 * np.std(x)


def test_white_noise_stays_white():
    rng = np.random.default_rng(2)
    assert fit_noise([rng.normal(0, 0.3, 500)], white_sd=0.3).white


def test_fir_noise_autocorrelation_is_the_taps_autocorrelation():
    r = noise_autocorrelation(ChannelChain("fir", taps=(0.25, 0.5, 0.25)), 1e-3, 4)
    assert np.allclose(r, [1.0, 2 / 3, 1 / 6, 0.0, 0.0])


def test_the_plateau_mean_is_the_initial_torque():
    """A flat initial plateau halves the error of T(0) against a free slope (σ/√n, not 2σ/√n)."""
    rng = np.random.default_rng(3)
    free, flat = [], []
    t = -0.06 + 0.781e-3 * np.arange(2640)
    ramp = np.interp(t, [0.0, 0.004], [1200.0, 200.0])
    for _ in range(60):
        y = ramp + rng.normal(0, 2.4, t.size)
        fit = fit_forcing(t, y)
        leveled, plateaus = level_plateaus(fit, t, y)
        free.append(fit.torques[0] - 1200.0)
        flat.append(leveled.torques[0] - 1200.0)
        assert leveled.torques[0] == leveled.torques[1] and leveled.torques[-1] == leveled.torques[-2]
        assert plateaus.initial_samples == int(np.count_nonzero(t < fit.times[1]))
    n0 = int(np.count_nonzero(t < 0))
    assert np.std(flat) < 0.7 * np.std(free)
    assert np.std(flat) == pytest.approx(2.4 / math.sqrt(n0), rel=0.35)


# ------------------------------------------------------------------ end to end
def _diagnose(tmp_path, name):
    doc, _, truth = diagnose_scenario(tmp_path, name)
    return doc, truth


def test_a_filtered_null_record_names_no_cause_and_is_explained(tmp_path):
    """Velocity and torque behind 4th-order anti-alias filters, 0.2 % load-cell noise, pre-trigger,
    the chain in the sidecar: no cause, explained, the noise model is an AR from the chain, and
    the torque plateaus are nuisances with their standard errors."""
    doc, _ = _diagnose(tmp_path, "C/none/sidecar/0")
    assert doc["causes"] == ["none"] and doc["verdict"] == "explained"
    assert doc["noise"]["per_run"][0]["model"].startswith("AR(")
    assert {"torque_initial_level", "torque_final_level"} <= set(doc["nuisance"])


def test_a_torque_gain_is_a_nuisance_not_a_cause(tmp_path):
    """The transducer reads 3 % high; the sidecar gives its gain uncertainty (5 %): no cause, the
    nuisance torque_gain within 3 standard errors of 1.03."""
    doc, truth = _diagnose(tmp_path, "A/torque_gain/0")
    assert doc["causes"] == ["none"]
    g = doc["nuisance"]["torque_gain"]
    assert abs(g["value"] - truth["nuisance"]["torque_gain"]) <= 3 * g["stderr"] + 1e-4


@pytest.mark.slow
@pytest.mark.parametrize("name", ["B/stage_damping+torque_gain/0", "B/mf4/stage_damping/0",
                                  "C/two_loads/stage_damping/0", "A/u_dot/none/0", "B/encoder/none/0",
                                  "B/none/no_sidecar/0"])
def test_records_through_the_chain(tmp_path, name):
    """Mixed rates (MF4 torque at half rate), two load levels with their own vibrometer geometry, a
    raw u_dot in mm/s, a quantised encoder, a record without sidecar: the hidden causes exactly,
    parameters within 3 SE or 2 %."""
    doc, truth = _diagnose(tmp_path, name)
    assert sorted(c for c in doc["causes"] if c != "none") == sorted(truth["causes"])
    for cause, params in truth.items():
        if cause in ("causes", "nuisance", "rig", "records") or not isinstance(params, dict):
            continue
        for key, value in params.items():
            if key == "stage":
                continue
            p = doc["parameters"][key]
            assert abs(p["value"] - value) <= max(3 * p["stderr"], 0.02 * abs(value))


def _cut(frame_path, rows, out):
    lines = frame_path.read_text().splitlines()
    out.write_text("\n".join([lines[0]] + lines[1 + rows:]) + "\n")
    return out


def test_simulate_output_and_a_late_start_name_no_cause(tmp_path):
    """simulate's own timeseries.csv of the flagship with 0.5 % velocity noise and 0.2 % torque
    noise (the excitation column), whole and with its first 21 rows (16 ms) dropped: no cause."""
    import designcalc
    import pandas as pd

    case = "cases/krak2016-single.toml"
    frame = designcalc.run(designcalc.load_case(case)).to_dataframe()
    rng = np.random.default_rng(7)
    frame = frame[["t", "omega", "excitation"]].copy()
    frame["omega"] += rng.normal(0, 0.005 * frame.omega.abs().max(), len(frame))
    frame["excitation"] += rng.normal(0, 0.002 * 900.0, len(frame))
    whole = tmp_path / "run.csv"
    frame.to_csv(whole, index=False)
    late = _cut(whole, 21, tmp_path / "late.csv")
    for path in (whole, late):
        out = tmp_path / f"out-{path.stem}"
        assert main(["diagnose", case, "--measured", str(path), "--out", str(out), "--starts", "1"]) == 0
        doc = json.loads((out / "diagnosis.json").read_text())
        assert doc["causes"] == ["none"], (path.name, doc["ranking"][:2])
    assert pd.read_csv(late).shape[0] == len(frame) - 21
