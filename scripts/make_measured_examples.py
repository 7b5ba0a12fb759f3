"""Write the SYNTHETIC "measured" example records of cases/: a step-response record and a
quasi-static loop, made by an independent generator (not designcalc's solver).

Neither is a measurement of a real rig: they stand in for one, so that ``designcalc diagnose`` and
``designcalc damper fit`` can be tried on files as a rig's data acquisition writes them (README,
"Trying it on measured data"). The generator imports nothing from designcalc: the physics and the
acquisition chain are those of the independent truth simulators of the test suite,
``tests/rig_truth.py`` (its own equations of motion, curves, static state and LSODA integrator) and
``tests/daq_truth.py`` (sensor noise, analog anti-alias filter, sampling, quantisation), and this
script reads the shipped cases with ``tomllib`` and its own unit table.

1. ``cases/krak2016-single-step.csv`` (+ its acquisition sidecar ``krak2016-single-step.meta.toml``):
   the step response of the rig of ``cases/krak2016-single.toml`` (J, zeta, the damper curves,
   T_o -> T_f over the ramp, read from that case) whose shaft bearings add a dry friction the case
   does not have, T_c = :data:`HIDDEN_COULOMB` (rig_truth's ``coulomb_friction``: F = H(theta) +
   T_c in Krak 2016, Eq. 15). Recorded as a DAQ records it (daq_truth, module docstring): the arm's
   angular velocity omega [rad/s] and the load cell's torque [N*m], each with white sensor noise
   before a 4th-order Butterworth anti-alias filter at f_c = fs/2.56 (500 Hz), sampled at
   fs = 1280 Hz (0.781 ms, Krak 2016, Section 4); recorded noise 0.6 % of max|omega| on omega,
   0.2 % of T_o before the filter on the torque; a 50-ms pre-trigger at rest under T_o; 2.5 s after
   the release. The sidecar tells the chain (filter, cutoff, noise), as a DAQ's export does.
2. ``cases/datasheet-damper-loop.csv``: a quasi-static loop of the damper of
   ``cases/datasheet-damper.toml`` (its datasheet stages converted to breakpoints here, Krak 2016,
   Eqs. 17-18: T_K continuous but for the preload, H constant per stage) on an angle-controlled rig:
   an actuator turns at 0.5 deg/s in one triangle cycle and drives the damper through a fixture of
   stiffness k_f = 1e5 N*m/rad; quasi-static with dry friction (:func:`quasi_static_angles`,
   Krak 2016, Eq. 16: T = T_K(theta) + H(theta) sgn(theta_dot) while the damper slips, the damper
   sticks at reversals and at the preload while the torque changes), the damper from 0 to +15 deg,
   to -6 deg and back to 0. Recorded at 100 Hz in test order: the torque by a load cell (white noise
   1 N*m) and the damper angle by an angle transducer (white noise 0.005 deg), each through a
   4th-order Butterworth anti-alias filter at fs/2.56 (39 Hz; the same filter on both channels, so
   they keep their timing).

Run from the repository root:  python scripts/make_measured_examples.py
The random numbers are seeded (numpy default_rng(:data:`SEED`)): the files are reproducible.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import tomllib
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import daq_truth as daq  # noqa: E402  (the independent generators of the test suite)
import rig_truth as rt  # noqa: E402

CASES = ROOT / "cases"
SEED = 20261224
DEG = math.pi / 180.0
#: the hidden dry friction of the step rig's bearings [N*m] (H of its main stage is 20 N*m)
HIDDEN_COULOMB = 10.0
PRETRIGGER = 64 * daq.RECORD_PERIOD  # [s] 50 ms at rest before the release, a whole number of samples
VELOCITY_NOISE = 0.006  # recorded noise on omega [-] of max|omega|
#: the quasi-static loop
LOOP_RATE = 0.5 * DEG  # [rad/s] the actuator's angle rate
LOOP_RANGE = (-6.0, 15.0)  # [deg] the damper angles at the actuator's turning points (one cycle 0 -> 15 -> -6 -> 0)
LOOP_FIXTURE_STIFFNESS = 1e5  # [N*m/rad] of the fixture between actuator and damper (1745 N*m/deg)
LOOP_PERIOD = 0.01  # [s] 100 Hz
LOOP_TORQUE_NOISE = 1.0  # [N*m] load cell, before the filter
LOOP_ANGLE_NOISE = 0.005 * DEG  # [rad] angle transducer (an RVDT), before the filter
#: SI factor of each unit the shipped cases use (bare numbers are SI)
UNITS = {"deg": DEG, "rad": 1.0, "N*m": 1.0, "kg*m^2": 1.0, "s": 1.0, "ms": 1e-3,
         "N*m/deg": 1.0 / DEG, "N*m/rad": 1.0}


def si(value) -> float:
    """A case value (a bare SI number or "number unit") in SI."""
    if isinstance(value, (int, float)):
        return float(value)
    number, unit = str(value).split(None, 1)
    return float(number) * UNITS[unit.strip()]


def stage_breakpoints(damper: dict) -> tuple[list, list]:
    """(elastic, hysteresis) breakpoints [(rad, N*m)] of a stage-form [damper] table (Krak 2016,
    Eqs. 17-18: each stage starts at the previous end with its preload, T_K linear with its
    stiffness; H constant on each stage and in the clearance)."""
    half = 0.5 if damper["hysteresis_convention"] == "loop-width" else 1.0
    lo, hi = (si(a) for a in damper["clearance"])
    h0 = half * si(damper.get("clearance_hysteresis", 0.0))
    sides = {}
    for side, sign, start in (("drive", 1.0, hi), ("coast", -1.0, lo)):
        angle, torque, el, hy = start, 0.0, [(start, 0.0)], [(start, h0)]
        for stage in damper[side]:
            torque += sign * si(stage.get("preload", 0.0))
            h = half * si(stage.get("hysteresis", 0.0))
            el.append((angle, torque))
            hy += [(angle, h)]
            end = si(stage["to"])
            torque += si(stage["stiffness"]) * (end - angle)
            angle = end
            el.append((angle, torque))
            hy.append((angle, h))
        sides[side] = (el, hy)
    (de, dh), (ce, ch) = sides["drive"], sides["coast"]
    dedupe = lambda pts: [p for i, p in enumerate(pts) if i == 0 or p != pts[i - 1]]  # noqa: E731
    return dedupe(ce[::-1] + de), dedupe(ch[::-1] + dh)


def step_rig() -> rt.Rig:
    """The rig of cases/krak2016-single.toml as rig_truth describes a rig (C = 2 zeta sqrt(J K) on
    the stage holding the initial angle, Krak 2016, Section 6)."""
    case = tomllib.loads((CASES / "krak2016-single.toml").read_text(encoding="utf-8"))
    elastic = tuple((si(a), si(t)) for a, t in case["damper"]["elastic"])
    hysteresis = tuple((si(a), si(t)) for a, t in case["damper"]["hysteresis"])
    J = si(case["inertia"]["J"])
    ex = case["excitation"]
    rig = rt.Rig("krak2016-single", J, 0.0, elastic, hysteresis, si(ex["initial_torque"]),
                 si(ex["final_torque"]), si(ex["ramp_time"]), PRETRIGGER, "cases/krak2016-single.toml")
    theta_o = rt.static_equilibrium(rig, rt.Truth(), rig.initial_torque)
    K = rt.stage_at(elastic, theta_o).slope
    return dataclasses.replace(rig, damping=2.0 * float(case["damping"]["zeta"]) * math.sqrt(J * K))


def _butterworth(period: float, noise: float) -> daq.Chain:
    """A 4th-order Butterworth anti-alias chain at f_c = fs/2.56 rounded to 3 digits, as a DAQ is set
    (500 Hz at 1280 Hz); the noise rounded to 3 digits (the sidecar states both)."""
    cutoff = float(f"{1.0 / (period * daq.CUTOFF_RATIO):.3g}")
    return daq.Chain(period=period, filter="butterworth", order=4, cutoff=cutoff, noise=float(f"{noise:.3g}"))


def write_csv(path: Path, columns: dict) -> Path:
    """A CSV with units in the header, each column rounded to the resolution it means
    (``{"t [s]": (values, decimals), ...}``), as a DAQ exports it."""
    names = list(columns)
    rows = zip(*(np.round(np.asarray(v, dtype=float), d) for v, d in columns.values()))
    fmt = [f"{{:.{d}f}}" for _, d in columns.values()]
    lines = [",".join(names)] + [",".join(f.format(x) for f, x in zip(fmt, row)) for row in rows]
    path.write_text("\n".join(lines) + "\n", encoding="ascii")
    return path


def write_step_record(rng: np.random.Generator) -> Path:
    rig = step_rig()
    truth = rt.Truth(coulomb_torque=HIDDEN_COULOMB)
    P = daq.RECORD_PERIOD
    duration = si(tomllib.loads((CASES / "krak2016-single.toml").read_text(encoding="utf-8"))
                  ["simulation"]["duration"])
    t = daq.record_times(rig, P, length=PRETRIGGER + duration)
    cache: dict = {}

    def motion(times):
        key = (float(times[0]), len(times))
        if key not in cache:
            cache[key] = rt.simulate(rig, truth, times)
        return cache[key]

    w_max = float(np.max(np.abs(motion(daq.fine_times(t)).omega)))
    probe = _butterworth(P, 1.0)
    sigma = VELOCITY_NOISE * w_max / math.sqrt(probe.noise_gain())  # before the filter: recorded 0.6 % of max|omega|
    omega_chain = dataclasses.replace(probe, noise=float(f"{sigma:.3g}"))
    torque_chain = _butterworth(P, daq.LOADCELL_NOISE * rig.initial_torque)
    channels = {"omega": (t, daq.acquire(omega_chain, t, lambda tt: motion(tt).omega, rng)),
                "torque": (t, daq.acquire(torque_chain, t, lambda tt: daq.ramp(rig, tt), rng))}
    rec = daq.Record("krak2016-single-step", "csv", channels, {"omega": omega_chain, "torque": torque_chain})
    # 1 us, 1e-5 rad/s and 0.01 N*m: far below the recorded noise (about 0.05 rad/s and 1 N*m)
    path = write_csv(CASES / "krak2016-single-step.csv", {"t [s]": (t, 6), "omega [rad/s]": (channels["omega"][1], 5),
                                                          "torque [N*m]": (channels["torque"][1], 2)})
    side = daq.sidecar_path(path)
    side.write_text(
        "# SYNTHETIC record, not a measurement: written by scripts/make_measured_examples.py, an independent\n"
        "# generator (tests/rig_truth.py physics, tests/daq_truth.py acquisition chain; not designcalc's solver):\n"
        "# the rig of cases/krak2016-single.toml with a hidden bearing friction of "
        f"{HIDDEN_COULOMB:g} N*m, sampled at 1280 Hz\n"
        "# after a 4th-order Butterworth anti-alias filter at 500 Hz, with sensor noise.\n"
        + daq.sidecar_text(rec), encoding="utf-8")
    return path


def quasi_static_angles(actuator, tk, h) -> np.ndarray:
    """The damper angle theta [rad] at each actuator angle phi [rad] (in test order) of an
    angle-controlled quasi-static test: the actuator drives the damper through the fixture of
    stiffness k_f (:data:`LOOP_FIXTURE_STIFFNESS`), no inertia (quasi-static), dry friction:

        T = k_f (phi - theta) = T_K(theta) + H(theta) s     while the damper slips (s = sgn theta_dot),
        T_K(theta) - H(theta) <= k_f (phi - theta) <= T_K(theta) + H(theta)   while it sticks.

    At a reversal the damper sticks while the friction turns from +H to -H, at a preload while the
    torque climbs the jump: the torque changes with the actuator, the damper angle does not."""
    k_f = LOOP_FIXTURE_STIFFNESS
    theta, out = 0.0, np.empty(len(actuator))
    for n, phi in enumerate(actuator):
        fixture = k_f * (phi - theta)
        for s in (1.0, -1.0):  # slip forward if the fixture beats T_K + H, backward if below T_K - H
            if s * (fixture - tk(theta) - s * h(theta)) > 0.0:
                g = lambda th, s=s: k_f * (phi - th) - tk(th) - s * h(th)  # noqa: E731 (decreasing in th)
                step = 1e-3
                while s * g(theta + s * step) > 0.0:
                    step *= 2.0
                a, b = sorted((theta, theta + s * step))
                theta = brentq(g, a, b, xtol=1e-14)
                break
        out[n] = theta
    return out


def write_loop(rng: np.random.Generator) -> Path:
    case = tomllib.loads((CASES / "datasheet-damper.toml").read_text(encoding="utf-8"))
    elastic, hysteresis = stage_breakpoints(case["damper"])
    tk = rt.Curve(elastic, extend=True)
    h = rt.Curve(hysteresis, extend=False)
    k_f = LOOP_FIXTURE_STIFFNESS
    # the actuator's triangle: its turning points put the damper at the angles of LOOP_PATH
    lo, hi = (a * DEG for a in LOOP_RANGE)
    path = [0.0, hi + (tk(hi) + h(hi)) / k_f, lo + (tk(lo) - h(lo)) / k_f, 0.0]
    ends = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(path)) / LOOP_RATE)])  # [s] corner times
    t = np.arange(0.0, ends[-1] + LOOP_PERIOD / 2, LOOP_PERIOD)
    fine = daq.fine_times(t)
    phi = np.interp(fine, ends, path)
    theta = quasi_static_angles(phi, tk, h)  # in test order, on the DAQ's fine grid
    torque = k_f * (phi - theta)

    def on_fine_grid(values):
        return lambda tt: np.interp(tt, fine, values)  # daq.acquire asks for exactly these times

    # both channels through the same anti-alias filter (matched channels: the same group delay, so
    # that the torque is recorded against the angle it was measured at)
    load_cell = _butterworth(LOOP_PERIOD, LOOP_TORQUE_NOISE)
    transducer = _butterworth(LOOP_PERIOD, LOOP_ANGLE_NOISE)
    measured_torque = daq.acquire(load_cell, t, on_fine_grid(torque), rng)
    measured_angle = daq.acquire(transducer, t, on_fine_grid(theta), rng)
    # angle to 1e-5 deg, torque to 0.01 N*m: far below the recorded noise (about 0.002 deg and 0.45 N*m)
    return write_csv(CASES / "datasheet-damper-loop.csv", {"time [s]": (t, 2), "angle [deg]": (measured_angle / DEG, 5),
                                                           "torque [N*m]": (measured_torque, 2)})


def main() -> None:
    rng = np.random.default_rng(SEED)
    for path in (write_step_record(rng), write_loop(rng)):
        print(f"wrote {path.relative_to(ROOT)} ({sum(1 for _ in path.open()) - 1} rows)")


if __name__ == "__main__":
    main()
