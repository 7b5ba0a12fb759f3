"""Synthetic measurements with one hidden mechanism, for the diagnosis tests and benchmarks.

A *rig* is the example damper of the tests (tests/conftest.py: clearance ±0.5°, stage I+ to 8°,
a 250 N·m preload at 8°, stage III+ to 16°, coast stages I−, II−) with seeded random inertia,
stiffness scale, preload torque, final torque and ramp time. The *truth* is the rig's nominal
model plus one hidden mechanism of the diagnosis vocabulary with a seeded random magnitude. The
*measurement* imitates the laser vibrometer (Krak 2016, Section 4): the velocity ω sampled at
τ_s = 0.781 ms with white noise of standard deviation ``noise`` × max|ω|, θ obtained by
integrating the noisy velocity from the initial angle (so θ drifts as a random walk), and the
applied torque. ``diagnose`` receives only the nominal case text and the CSV.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd

from designcalc.files.cases import parse_case
from designcalc.elements.excitation import TorqueTable
from designcalc.signals.measurement import cumulative_trapezoid
from designcalc.diagnosis import mechanisms as mech
from designcalc.diagnosis.simulate import solve
from designcalc.elements.variants import scale_stage_stiffness

SAMPLE_PERIOD = 0.781e-3  # [s] Krak 2016, Section 4
#: the first-stage vocabulary a single-inertia rig expresses (the registry's, in fitting order, with
#: ``none``; the second-stage mechanisms, absent on chains, have their own tests:
#: tests/test_velocity_mechanisms.py)
MECHANISMS = tuple(m for m in mech.vocabulary() if m not in mech.ABSENT)
NOISE_LEVELS = (0.002, 0.01, 0.03)  # σ_ω / max|ω| [-]

ELASTIC_DEG = [(-10, -1500), (-6, -300), (-0.5, 0), (0.5, 0), (8, 150), (8, 400), (16, 2000)]
HYSTERESIS_DEG = [(-10, 10), (-0.5, 10), (0.5, 5), (8, 5), (8, 40), (16, 40)]


def rig_parameters(rng: np.random.Generator | None = None) -> dict:
    """Rig parameters; ``rng=None`` gives the example rig (J = 2.9 kg·m², C = 5.5 N·m·s/rad)."""
    if rng is None:
        return dict(J=2.9, C=5.5, elastic_scale=1.0, T_o=1200.0, T_f=100.0, ramp=0.004)
    return dict(J=float(rng.uniform(2.5, 3.3)), C=float(rng.uniform(4.0, 7.0)),
                elastic_scale=float(rng.uniform(0.9, 1.1)), T_o=float(rng.uniform(1000, 1400)),
                T_f=float(rng.uniform(60, 140)), ramp=float(rng.uniform(0.003, 0.005)))


def case_text(p: dict, duration: float = 2.0, case_id: str = "synthetic-rig") -> str:
    """The nominal case file (TOML) of a rig."""
    el = ", ".join(f'["{a} deg", "{b} N*m"]' for a, b in ELASTIC_DEG)
    hy = ", ".join(f'["{a} deg", "{b} N*m"]' for a, b in HYSTERESIS_DEG)
    return f'''[case]
id = "{case_id}"
title = "Synthetic step-response rig (example damper)"
model = "sdof-step"
source = "tests/diagnosis_synth.py"

[inertia]
J = "{p['J']!r} kg*m^2"

[damping]
C = "{p['C']!r} N*m*s/rad"

[damper]
elastic = [{el}]
hysteresis = [{hy}]
elastic_scale = {p['elastic_scale']!r}

[excitation]
type = "ramp"
initial_torque = "{p['T_o']!r} N*m"
final_torque = "{p['T_f']!r} N*m"
ramp_time = "{p['ramp']!r} s"

[simulation]
duration = "{duration!r} s"
sample_period = "{SAMPLE_PERIOD!r} s"
'''


def nominal_model(p: dict):
    return parse_case(case_text(p)).model


def reference(model) -> tuple[float, float]:
    """(K_o [N·m/rad], ω_o [rad/s]) of the stage holding the initial angle."""
    k = float(model.damper.stiffness(model.initial_state()[0]))
    return k, math.sqrt(k / model.inertia)


def hide(model, mechanism: str, rng: np.random.Generator):
    """(truth model, true parameters) with ``mechanism`` hidden at a random magnitude.

    Magnitudes: stage damping β = c_s ω_o ∈ [0.02, 0.06] (Saleh 2015 used β = 0.02 on t̄ = ω₁t);
    extra viscous damping ζ_o ∈ [0.01, 0.03]; bearing friction 5–20 N·m (H is 5–40 N·m);
    hysteresis factor 0.4–0.7 or 1.5–2.2; stage stiffness factor 0.85–0.93 or 1.07–1.15 on one of
    the stages the motion visits (III+, I+, I−).
    """
    k, w = reference(model)
    if mechanism == "none":
        return model, {}
    if mechanism == "stage_damping":
        c_s = float(rng.uniform(0.02, 0.06)) / w
        return dataclasses.replace(model, damper=dataclasses.replace(model.damper, stage_damping=c_s)), \
            {"stage_damping": c_s}
    if mechanism == "viscous_damping":
        C = model.damping + float(rng.uniform(0.01, 0.03)) * 2 * math.sqrt(model.inertia * k)
        return dataclasses.replace(model, damping=C), {"damping": C}
    if mechanism == "coulomb_friction":
        Tc = float(rng.uniform(5.0, 20.0))
        return dataclasses.replace(model, coulomb_torque=Tc), {"coulomb_torque": Tc}
    if mechanism == "hysteresis_level":
        kh = float(rng.uniform(0.4, 0.7)) if rng.random() < 0.5 else float(rng.uniform(1.5, 2.2))
        return dataclasses.replace(model, damper=model.damper.scaled(hysteresis_scale=kh)), {"hysteresis_scale": kh}
    if mechanism == "stiffness_error":
        stage = str(rng.choice(["III+", "I+", "I-"]))
        f = float(rng.uniform(0.85, 0.93)) if rng.random() < 0.5 else float(rng.uniform(1.07, 1.15))
        return dataclasses.replace(model, damper=scale_stage_stiffness(model.damper, stage, f)), \
            {"stiffness_scale": f, "stage": stage}
    raise KeyError(mechanism)


def measure(truth, rng: np.random.Generator, noise: float, duration: float = 2.0,
            offset: float = 0.0) -> pd.DataFrame:
    """A vibrometer-like record of ``truth``: t, theta (integrated noisy ω), omega, torque.

    The truth is simulated with the piecewise-linear interpolation of the sampled torque (the
    torque column is what the rig applied). ``offset`` adds a constant velocity bias [rad/s].
    """
    t = np.arange(int(round(duration / SAMPLE_PERIOD)) + 1) * SAMPLE_PERIOD
    torque = truth.excitation(t)
    truth = dataclasses.replace(truth, excitation=TorqueTable(t, torque))
    out = solve(truth, t, float(t[-1]))
    theta, omega = out[:, 0], out[:, 1]
    sigma = noise * float(np.max(np.abs(omega)))
    w = omega + rng.normal(0.0, sigma, len(t)) + offset
    th = theta[0] + cumulative_trapezoid(w, t)
    return pd.DataFrame({"t": t, "theta": th, "omega": w, "torque": torque})


def scenario(seed: int, mechanism: str, noise: float, duration: float = 2.0):
    """(case text, measurement frame, true parameters) of a seeded scenario."""
    rng = np.random.default_rng(seed)
    p = rig_parameters(rng)
    nominal = nominal_model(p)
    truth, params = hide(nominal, mechanism, rng)
    return case_text(p, duration), measure(truth, rng, noise, duration), params


# ---------------------------------------------------------------------------------------------
# chain rigs: the 3-inertia model with a compliant spline (Saleh 2015, Fig. 5a)
# ---------------------------------------------------------------------------------------------
CHAIN_CASE = Path(__file__).resolve().parent.parent / "cases" / "saleh2015-a1-3dof.toml"
#: the chain's vocabulary: the mechanisms only a chain expresses first, then the single-inertia ones
CHAIN_MECHANISMS = tuple(mech.absent(nominal_model(rig_parameters()))) + MECHANISMS
CHAIN_DURATION = 0.8  # [s] the case's duration; the motion has died out by then


def chain_case_text(rng: np.random.Generator | None = None) -> str:
    """The nominal chain case (cases/saleh2015-a1-3dof.toml) with seeded random arm inertia
    (2.3–2.9 kg·m²), release torque T_o (1500–1750 N·m) and bearing loss (3.5–6 N·m·s/rad);
    ``rng=None`` gives the shipped case unchanged."""
    import tomllib

    from designcalc.files.toml import dumps

    if rng is None:
        return CHAIN_CASE.read_text()
    doc = tomllib.loads(CHAIN_CASE.read_text())
    doc["case"]["id"] = "synthetic-chain-rig"
    doc["inertias"][0]["J"] = float(rng.uniform(2.3, 2.9))
    doc["loads"][0]["initial_torque"] = float(rng.uniform(1500.0, 1750.0))
    next(c for c in doc["couplings"] if c["name"] == "bearing")["damping"] = float(rng.uniform(3.5, 6.0))
    doc["simulation"]["sample_period"] = SAMPLE_PERIOD
    return dumps(doc)


def chain_rig(text: str):
    from designcalc.diagnosis.chainrig import ChainRig

    return ChainRig.from_chain(parse_case(text).model)


def hide_chain(rig, mechanism: str, rng: np.random.Generator):
    """(truth rig, true parameters) with ``mechanism`` hidden at a random magnitude.

    Magnitudes as :func:`hide` (reference stiffness and frequency of the rigid reduction), and for
    ``spline_compliance`` a worn spline: contact stiffness 0.2–0.5 of the nominal and total free
    play 0.8–1.6° (nominal 0.4°).
    """
    k = float(rig.damper.stiffness(rig.initial_angle))
    w = math.sqrt(k / rig.inertia)
    if mechanism == "none":
        return rig, {}
    if mechanism == "spline_compliance":
        sp = rig.coupling("spline")
        K = float(rng.uniform(0.2, 0.5)) * sp.stiffness
        b = math.radians(float(rng.uniform(0.8, 1.6)))
        return rig.with_coupling(dataclasses.replace(sp, stiffness=K, backlash=b)), \
            {"spline_stiffness": K, "spline_backlash": b}
    if mechanism == "stage_damping":
        c_s = float(rng.uniform(0.02, 0.06)) / w
        return rig.with_damper(dataclasses.replace(rig.damper, stage_damping=c_s)), {"stage_damping": c_s}
    if mechanism == "viscous_damping":
        bearing = rig.coupling("bearing")
        C = bearing.damping + float(rng.uniform(0.01, 0.03)) * 2 * math.sqrt(rig.inertia * k)
        return rig.with_coupling(dataclasses.replace(bearing, damping=C)), {"damping": C}
    if mechanism == "coulomb_friction":
        Tc = float(rng.uniform(5.0, 20.0))
        return rig.with_damper(rig.damper.with_friction(Tc)), {"coulomb_torque": Tc}
    if mechanism == "hysteresis_level":
        kh = float(rng.uniform(0.4, 0.7)) if rng.random() < 0.5 else float(rng.uniform(1.5, 2.2))
        return rig.with_damper(rig.damper.scaled(hysteresis_scale=kh)), {"hysteresis_scale": kh}
    if mechanism == "stiffness_error":
        stage = str(rng.choice(["III+", "III-"]))
        f = float(rng.uniform(0.85, 0.93)) if rng.random() < 0.5 else float(rng.uniform(1.07, 1.15))
        return rig.with_damper(scale_stage_stiffness(rig.damper, stage, f)), {"stiffness_scale": f, "stage": stage}
    raise KeyError(mechanism)


def measure_chain(truth, rng: np.random.Generator, noise: float, duration: float = CHAIN_DURATION) -> pd.DataFrame:
    """A vibrometer-like record of the measured inertia (the torsion arm) of a chain rig, as
    :func:`measure`: t, theta (integrated noisy ω), omega, torque."""
    from designcalc.diagnosis.chainrig import simulate

    t = np.arange(int(round(duration / SAMPLE_PERIOD)) + 1) * SAMPLE_PERIOD
    torque = truth.excitation(t)
    truth = truth.with_excitation(TorqueTable(t, torque))
    theta, omega, _, _ = simulate(truth, t, float(t[-1]))
    sigma = noise * float(np.max(np.abs(omega)))
    w = omega + rng.normal(0.0, sigma, len(t))
    th = theta[0] + cumulative_trapezoid(w, t)
    return pd.DataFrame({"t": t, "theta": th, "omega": w, "torque": torque})


def chain_scenario(seed: int, mechanism: str, noise: float, duration: float = CHAIN_DURATION):
    """(case text, measurement frame, true parameters) of a seeded chain scenario."""
    rng = np.random.default_rng(seed)
    text = chain_case_text(rng)
    truth, params = hide_chain(chain_rig(text), mechanism, rng)
    return text, measure_chain(truth, rng, noise, duration), params


def check_recovered(result, mechanism: str, truth: dict) -> None:
    """Assert the hidden mechanism is named, its parameters recovered within 5 SE + 2 % (the
    tolerance justified in tests/test_diagnosis.py) and the held-out gain is ≥ 0.5."""
    assert result.cause == mechanism, result.discrepancies
    params = result.parameters()
    for name, value in truth.items():
        if name == "stage":
            assert params["stiffness_scale"]["stage"] == value
            continue
        est, se = params[name]["value"], params[name]["stderr"]
        assert abs(est - value) <= 5 * se + 0.02 * abs(value), (name, est, se, value)
    assert result.gain >= 0.5


def cli_diagnose(tmp_path: Path, text: str, frame: pd.DataFrame, *extra: str):
    """Write the case and the CSV under ``tmp_path``, run ``designcalc diagnose`` (one start) and
    return (diagnosis.json as a dict, the output directory); asserts exit code 0."""
    import json

    from designcalc.cli import main

    case = tmp_path / "case.toml"
    case.write_text(text)
    csv = tmp_path / "m.csv"
    frame.to_csv(csv, index=False)
    out = tmp_path / "out"
    assert main(["diagnose", str(case), "--measured", str(csv), "--out", str(out), "--starts", "1", *extra]) == 0
    return json.loads((out / "diagnosis.json").read_text()), out
