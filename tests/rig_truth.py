"""An independent truth simulator of the step-response rig, for testing the diagnosis.

The records that ``designcalc diagnose`` is tested on must not come from the solver under test
(``tests/diagnosis_synth.py`` uses designcalc's own exact solver: that proves little about the
diagnosis on real data). This module imports nothing from designcalc. It has its own equations,
its own curves, its own stage names, its own static initial state and its own integrator
(scipy ``solve_ivp``, LSODA), its own sensors, and writes the *nominal* case file the diagnosis
receives.

Model (Krak 2016, Eq. 15, single inertia, regularised)::

    J θ̈ + C θ̇ + c_q θ̇|θ̇| + T_K(θ) + c_s K_D(θ) θ̇ + F(θ, θ̇) Ψ(θ̇) = T(t)
    F = k_h H(θ) + T_c + μ |T_K(θ)| + T_c,s + (T_st − T_c,s) exp(−(θ̇/v_st)²)
    Ψ(θ̇) = tanh(θ̇ / v_s)

* T_K(θ) [N·m] piecewise linear through the elastic breakpoints (drive and coast sides, a
  clearance of zero stiffness around 0), the end slopes extended beyond the table; a preload (two
  breakpoints at one angle) is a jump ΔT regularised by the smooth step
  ΔT · ½(1 + tanh((θ − θ_p)/w)), w = :data:`PRELOAD_WIDTH` = 1e-5 rad (the jump is spread over
  about ±2e-5 rad; halving w changes the record by < 1e-4 of the noise, tested).
* K_D(θ) [N·m/rad] is the slope of the piecewise-linear part of T_K (the preload step is not a
  stiffness; K_D = 0 in the clearance): the stage-proportional damping T_v = c_s K_D θ̇ of
  Saleh 2015, Eqs. 11–12 (``stage_damping``).
* H(θ) ≥ 0 [N·m] piecewise linear through the hysteresis breakpoints, held constant beyond its
  ends, jumps regularised like the preload; k_h = ``hysteresis_scale`` (``hysteresis_level``).
* T_c [N·m] a constant dry friction (``coulomb_friction``); C [N·m·s/rad] the viscous damping
  (``viscous_damping`` changes it).
* ``stiffness_error``: one stage's slope × f, breakpoint angles kept, the slope scaled about the
  stage end nearest θ = 0 and the curve beyond shifted to stay continuous (the convention of the
  diagnosis vocabulary, docs/diagnosis.md; reimplemented here on the breakpoint list,
  :func:`scale_stage`).
* ``quadratic_drag``: c_q θ̇|θ̇| (windage, oil churning); ``stribeck_friction``: T_c,s kinetic,
  T_st static, v_st the Stribeck velocity (bearings and seals at breakaway), the law
  sgn(θ̇)[T_c,s + (T_st − T_c,s) exp(−(θ̇/v_st)²)] (exponent 2) with the sign regularised.
* Out of the vocabulary: a load-dependent friction μ |T_K(θ)| (the coil springs rub on their windows with a force that
  grows with the spring torque: a hysteresis proportional to the transmitted torque, not to the
  case's H(θ)).
* Flexible torsion arm (two inertias): the damper's moving side J_h (hub, shaft, arm root) and the
  arm's flexible part J_a coupled by the arm spring k_a and a small damping c_a (the arm's
  flexural mode, Krak 2016, Eq. 6: above 100 Hz), the torque applied to the arm, the vibrometer
  looking at the arm::

      J_a θ̈_a + c_a (θ̇_a − θ̇_h) + k_a (θ_a − θ_h) = T(t)
      J_h θ̈_h − c_a (θ̇_a − θ̇_h) − k_a (θ_a − θ_h) + (rig torques above on θ_h) = 0

  k_a is tuned so that the higher mode of the linearised pair (the damper at its stiffness K_o at
  θ_o) has the requested frequency; c_a = 2 ζ_a √(k_a J_a J_h/(J_a + J_h)). The nominal case the
  diagnosis receives is the single-inertia model with J = J_h + J_a.

Initial state: at rest in static equilibrium under the initial torque T_o after quasi-static
loading from zero: the smallest θ ≥ 0 with T_K(θ) + F(θ, 0⁺) = T_o (the loading branch; with the
Stribeck effect its static level T_st), and for the arm the static twist T_o/k_a. The integration
starts at the first sample of the record, pre-trigger samples (t < 0) included. The regularised
friction is zero at θ̇ = 0, so the rig creeps forward at a velocity of a few v_s while the
friction builds up (about 8e-6 rad in 0.2 s of pre-trigger) and, at rest, creeps toward its
elastic equilibrium with the time constant F/(v_s K): both far below the noise (tested).

Excitation (the shipped cases' ``ramp``): T = T_o for t < 0, a linear ramp to T_f over t_e, T_f
after. The integration is split at the ramp's corners.

Sensors (Krak 2016, Section 4): sample period τ_s = 0.781 ms, 2-s records; the velocity ω of the
arm with white noise σ_ω (0.4–1 % of max|ω|, seeded) and an optional constant offset; θ either
integrated from that noisy velocity (the vibrometer's processing; sensors ``"vibrometer"``), or
absent (``"velocity"``), or measured by an angle sensor with white noise and an unknown zero
offset and no velocity column (``"angle"``); the applied torque from a load cell with white
noise (0.2 % of the step, or an absolute level). The truth is driven by the exact ramp; the
torque column is what the load cell saw.

References
----------
Krak, M. et al. (2016), step-response experiment of a clutch damper (Eqs. 6, 15–19, Section 4).
Saleh, A. et al. (2015), refined clutch-damper models (Eqs. 11–12).
"""

from __future__ import annotations

import bisect
import math
import zlib
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

SAMPLE_PERIOD = 0.781e-3  # [s] Krak 2016, Section 4
RECORD_LENGTH = 2.0  # [s] the whole record, pre-trigger samples included
#: velocity scale v_s of Ψ = tanh(θ̇/v_s) [rad/s]; chosen by the convergence study of
#: tests/test_rig_truth.py: halving it changes ω by at most 0.02–0.04 σ_ω (σ_ω = 0.4 % of max|ω|)
#: with 0.1 s at rest before the release; at 1e-4 rad/s the creep at rest made that 0.26–0.47 σ_ω
#: (the cost of LSODA does not grow when v_s shrinks: it integrates the stuck phases as stiff)
VELOCITY_SCALE = 1e-5
#: width w of the smooth step of a preload or hysteresis jump [rad]
PRELOAD_WIDTH = 1e-5
#: integrator tolerances (LSODA); halving them changes ω by < 1e-3 σ_ω (tested)
RTOL = 1e-8
ATOL = (1e-10, 1e-8)  # (θ [rad], ω [rad/s]); for the arm the same per inertia

DEG = math.pi / 180.0
VOCABULARY = ("stage_damping", "viscous_damping", "coulomb_friction", "hysteresis_level", "stiffness_error",
              "quadratic_drag", "stribeck_friction")
OUT_OF_VOCABULARY = ("load_friction",)
ROMAN = ["0", "I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX", "X"]


# =============================================================================================
# piecewise-linear curves with regularised jumps
# =============================================================================================
class Curve:
    """A piecewise-linear curve through breakpoints (angle [rad], value) with jumps.

    Two breakpoints at one angle are a jump, evaluated as the smooth step
    Δ · ½(1 + tanh((θ − θ_j)/w)). Beyond the end breakpoints the end slopes are extended
    (``extend=True``, the elastic curve and its stopper stages) or the end values held
    (``extend=False``, the hysteresis amplitude).
    """

    def __init__(self, points, extend: bool, width: float = PRELOAD_WIDTH):
        pts = [(float(a), float(v)) for a, v in points]
        if any(b[0] < a[0] for a, b in zip(pts, pts[1:])):
            raise ValueError("breakpoint angles must be non-decreasing")
        self.points = tuple(pts)
        self.width = float(width)
        xs, ys, jumps, offset = [], [], [], 0.0
        for i, (a, v) in enumerate(pts):
            if i > 0 and a == pts[i - 1][0]:
                jumps.append((a, v - pts[i - 1][1]))
                offset += v - pts[i - 1][1]
                continue
            xs.append(a)
            ys.append(v - offset)  # the continuous part: every jump below removed
        self.xs, self.ys, self.jumps = xs, ys, tuple(jumps)
        n = len(xs)
        # segment k holds [xs[k-1], xs[k]) with xs[-1] = -inf, xs[n] = +inf: value = a_k + b_k θ
        slopes = [(ys[k] - ys[k - 1]) / (xs[k] - xs[k - 1]) for k in range(1, n)]
        first = slopes[0] if (extend and slopes) else 0.0
        last = slopes[-1] if (extend and slopes) else 0.0
        b = [first] + slopes + [last]
        a = [ys[0] - b[0] * xs[0]] + [ys[k - 1] - b[k] * xs[k - 1] for k in range(1, n)] + [ys[-1] - b[n] * xs[-1]]
        self.intercepts, self.slopes = a, b

    def __call__(self, theta: float) -> float:
        """Value at θ [rad] (scalar, fast: used in the right-hand side)."""
        k = bisect.bisect_right(self.xs, theta)
        y = self.intercepts[k] + self.slopes[k] * theta
        for a, h in self.jumps:
            y += 0.5 * h * (1.0 + math.tanh((theta - a) / self.width))
        return y

    def slope(self, theta: float) -> float:
        """Slope of the piecewise-linear part at θ (the jumps excluded) [value/rad]."""
        return self.slopes[bisect.bisect_right(self.xs, theta)]

    def values(self, theta) -> np.ndarray:
        """Vectorised value at an array of angles."""
        th = np.asarray(theta, dtype=float)
        k = np.searchsorted(self.xs, th, side="right")
        y = np.asarray(self.intercepts)[k] + np.asarray(self.slopes)[k] * th
        for a, h in self.jumps:
            y = y + 0.5 * h * (1.0 + np.tanh((th - a) / self.width))
        return y


# =============================================================================================
# stages (Krak 2016, Fig. 1) and the stiffness error of one stage
# =============================================================================================
@dataclass(frozen=True)
class StageInfo:
    """One stage of an elastic breakpoint list: [lower, upper] [rad], slope [N·m/rad] (inf for a
    preload), its label (``"III+"``, ``"I-"``, ``"0"`` for the clearance) and the breakpoint index
    of its lower end (None for the coast-side extension)."""

    lower: float
    upper: float
    slope: float
    preload: bool
    label: str
    index: int | None


def stages(elastic) -> list[StageInfo]:
    """The stages of an elastic breakpoint list, coast to drive.

    The piece holding θ = 0 is the clearance (stage 0) when its slope is zero, else stage I on
    both sides (label ``"I±"``); stages count outward (I, II, III, ...) on the drive (+) and coast
    (−) sides; a preload jump is a stage of zero width; the extensions beyond the end breakpoints
    are stages of their own with the end slope.
    """
    x = [float(a) for a, _ in elastic]
    y = [float(v) for _, v in elastic]
    pieces = [(-math.inf, x[0], (y[1] - y[0]) / (x[1] - x[0]), False, None)]
    for i in range(len(x) - 1):
        if x[i + 1] == x[i]:
            pieces.append((x[i], x[i], math.inf, True, i))
        else:
            pieces.append((x[i], x[i + 1], (y[i + 1] - y[i]) / (x[i + 1] - x[i]), False, i))
    pieces.append((x[-1], math.inf, (y[-1] - y[-2]) / (x[-1] - x[-2]), False, len(x) - 1))
    home = next(n for n, (lo, hi, k, jump, _) in enumerate(pieces)
                if (jump and lo == 0.0) or (not jump and lo <= 0.0 < hi))
    clearance = not pieces[home][3] and pieces[home][2] == 0.0
    out = []
    for n, (lo, hi, k, jump, i) in enumerate(pieces):
        if n == home:
            label = "0" if clearance else "I±"
        else:
            number = abs(n - home) + (0 if clearance else 1)
            label = f"{ROMAN[number]}{'+' if n > home else '-'}"
        out.append(StageInfo(lo, hi, k, jump, label, i))
    return out


def stage_at(elastic, theta: float) -> StageInfo:
    """The (non-preload) stage holding θ [rad]."""
    for st in stages(elastic):
        if not st.preload and st.lower <= theta < st.upper:
            return st
    raise AssertionError("the stages cover the real line")


def scale_stage(elastic, label: str, factor: float) -> list[tuple[float, float]]:
    """The elastic breakpoints with stage ``label``'s slope × ``factor`` [-].

    Breakpoint angles are kept; the stage's slope is scaled about its end nearest θ = 0 (the
    lower end on the drive side, the upper end on the coast side, θ = 0 for a stage holding it);
    the curve beyond the stage is shifted by the torque change at the stage's outer end, so it
    stays continuous and every other stage keeps its slope and every preload its height. Only a
    stage of finite positive slope between two breakpoints can be scaled.
    """
    st = next((s for s in stages(elastic) if s.label == label and not s.preload), None)
    if st is None or not (math.isfinite(st.lower) and math.isfinite(st.upper)) or not st.slope > 0:
        raise ValueError(f"stage {label!r} cannot be scaled")
    x = [float(a) for a, _ in elastic]
    y = [float(v) for _, v in elastic]
    i = st.index  # the stage is [x[i], x[i+1]] (after a preload, its upper point)
    pivot = st.lower if label.endswith("+") else st.upper if label.endswith("-") else 0.0
    t_pivot = y[i] + (y[i + 1] - y[i]) * (pivot - x[i]) / (x[i + 1] - x[i])
    shift_lo = t_pivot + factor * (y[i] - t_pivot) - y[i]
    shift_hi = t_pivot + factor * (y[i + 1] - t_pivot) - y[i + 1]
    return [(x[j], y[j] + (shift_lo if j <= i else shift_hi)) for j in range(len(x))]


# =============================================================================================
# the rig and the hidden truth
# =============================================================================================
@dataclass(frozen=True)
class Rig:
    """A single-inertia step-response rig as its nominal case describes it (SI).

    ``elastic`` and ``hysteresis`` are breakpoint lists [(θ [rad], T [N·m])]; the excitation is a
    ramp from ``initial_torque`` to ``final_torque`` over ``ramp_time`` starting at t = 0; the
    record starts ``pretrigger`` [s] before it.
    """

    name: str
    inertia: float
    damping: float
    elastic: tuple
    hysteresis: tuple
    initial_torque: float
    final_torque: float
    ramp_time: float
    pretrigger: float = 0.0
    source: str = ""


@dataclass(frozen=True)
class Truth:
    """What the rig really does beyond its nominal case (defaults: nothing).

    Parameters (SI): ``stage_damping`` c_s [s]; ``extra_damping`` ΔC [N·m·s/rad] added to C;
    ``coulomb_torque`` T_c [N·m]; ``hysteresis_scale`` k_h [-]; ``stiffness`` (stage label,
    factor) or None; ``quadratic_drag`` c_q [N·m·s²/rad²]; ``stribeck`` (T_c,s [N·m], T_st [N·m],
    v_st [rad/s]) or None; ``load_friction`` μ [-]; ``arm`` (J_a/J [-], f_arm [Hz], ζ_a [-]) or
    None.
    """

    stage_damping: float = 0.0
    extra_damping: float = 0.0
    coulomb_torque: float = 0.0
    hysteresis_scale: float = 1.0
    stiffness: tuple | None = None
    quadratic_drag: float = 0.0
    stribeck: tuple | None = None
    load_friction: float = 0.0
    arm: tuple | None = None


def ramp_torque(rig: Rig, t: float) -> float:
    """T(t) [N·m]: T_o before t = 0, a linear ramp to T_f over t_e, T_f after."""
    if t < 0.0:
        return rig.initial_torque
    if t >= rig.ramp_time:
        return rig.final_torque
    return rig.initial_torque + (rig.final_torque - rig.initial_torque) * t / rig.ramp_time


def truth_elastic(rig: Rig, truth: Truth):
    """The truth's elastic breakpoints (the stiffness error applied)."""
    if truth.stiffness is None:
        return list(rig.elastic)
    return scale_stage(rig.elastic, *truth.stiffness)


def static_friction(rig: Rig, truth: Truth, hyst: Curve, elastic: Curve, theta: float) -> float:
    """The friction level F(θ, 0⁺) at the onset of forward slip [N·m] (the loading branch)."""
    f = truth.hysteresis_scale * hyst(theta) + truth.coulomb_torque + truth.load_friction * abs(elastic(theta))
    if truth.stribeck is not None:
        f += truth.stribeck[1]
    return f


def static_equilibrium(rig: Rig, truth: Truth, torque: float, width: float = PRELOAD_WIDTH) -> float:
    """Rest angle under ``torque`` [N·m] ≥ 0 after quasi-static loading from θ = 0 [rad].

    The smallest θ ≥ 0 with T_K(θ) + F(θ, 0⁺) ≥ T_o on the regularised curves (bracketed on a grid
    that resolves every breakpoint and smooth step, then solved by Brent's method).
    """
    if torque < 0:
        raise ValueError("the rigs are loaded on the drive side (T_o >= 0)")
    elastic = Curve(truth_elastic(rig, truth), extend=True, width=width)
    hyst = Curve(rig.hysteresis, extend=False, width=width)

    def g(th):
        return elastic(th) + static_friction(rig, truth, hyst, elastic, th) - torque

    if g(0.0) >= 0:
        return 0.0
    knots = sorted({a for a, _ in elastic.points + hyst.points if a > 0})
    grid = [0.0]
    for a in knots:
        grid += [a + s * width for s in (-40, -10, -3, -1, 0, 1, 3, 10, 40) if a + s * width > 0]
    hi = max(knots + [0.0]) + 1.0
    while g(hi) < 0:
        hi *= 2.0
    grid = sorted(set(grid + list(np.linspace(0.0, hi, 2001)[1:])))
    prev = 0.0
    for th in grid:
        if g(th) >= 0:
            return brentq(g, prev, th, xtol=1e-15, rtol=1e-15)
        prev = th
    raise AssertionError("unreachable")


def arm_parameters(rig: Rig, truth: Truth, theta_o: float) -> dict:
    """(J_h, J_a, k_a, c_a) of the flexible arm: k_a tuned so that the higher mode of the linear
    pair (damper stiffness K_o at θ_o) is at f_arm; c_a = 2 ζ_a √(k_a J_a J_h/(J_a + J_h))."""
    share, f_arm, zeta = truth.arm
    J_a = share * rig.inertia
    J_h = rig.inertia - J_a
    K_o = Curve(truth_elastic(rig, truth), extend=True).slope(theta_o)

    def f_high(k_a):
        M = np.diag([J_h, J_a])
        K = np.array([[K_o + k_a, -k_a], [-k_a, k_a]])
        w2 = np.linalg.eigvals(np.linalg.solve(M, K)).real
        return math.sqrt(max(w2)) / (2 * math.pi) - f_arm

    k_a = brentq(f_high, 1.0, 1e12, xtol=1e-6, rtol=1e-14)
    c_a = 2.0 * zeta * math.sqrt(k_a * J_a * J_h / (J_a + J_h))
    return dict(J_h=J_h, J_a=J_a, k_a=k_a, c_a=c_a)


@dataclass
class Simulation:
    """Noise-free truth at the sample times: the sensor's θ and ω (the arm when there is one),
    the hub's θ_h, ω_h, the applied torque T, and integrator statistics."""

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    theta_hub: np.ndarray
    omega_hub: np.ndarray
    torque: np.ndarray
    nfev: int
    theta_o: float
    arm: dict | None = None


def simulate(rig: Rig, truth: Truth, t: np.ndarray, velocity_scale: float = VELOCITY_SCALE,
             rtol: float = RTOL, atol=ATOL, width: float = PRELOAD_WIDTH) -> Simulation:
    """Integrate the truth (module docstring) at the sample times ``t`` [s] (sorted, the first
    sample is the start: the rig at rest in static equilibrium under T_o)."""
    t = np.asarray(t, dtype=float)
    elastic = Curve(truth_elastic(rig, truth), extend=True, width=width)
    hyst = Curve(rig.hysteresis, extend=False, width=width)
    J, C = rig.inertia, rig.damping + truth.extra_damping
    c_s, k_h, T_c, c_q, mu = (truth.stage_damping, truth.hysteresis_scale, truth.coulomb_torque,
                              truth.quadratic_drag, truth.load_friction)
    st = truth.stribeck
    v_s = float(velocity_scale)
    theta_o = static_equilibrium(rig, truth, rig.initial_torque, width)
    tanh, exp = math.tanh, math.exp

    def damper_torque(th, om):
        """Everything the damper side opposes the motion with, except inertia [N·m]."""
        tk = elastic(th)
        f = k_h * hyst(th) + T_c
        if mu:
            f += mu * abs(tk)
        if st is not None:
            f += st[0] + (st[1] - st[0]) * exp(-(om / st[2]) ** 2)
        return (tk + (C + c_s * elastic.slope(th)) * om + c_q * om * abs(om)
                + f * tanh(om / v_s))  # Eq. (15), Krak 2016, regularised (Eq. 19b)

    arm = None
    if truth.arm is None:
        def rhs(tt, y):
            return (y[1], (ramp_torque(rig, tt) - damper_torque(y[0], y[1])) / J)
        y0 = [theta_o, 0.0]
        atol_v = list(atol)
    else:
        arm = arm_parameters(rig, truth, theta_o)
        J_h, J_a, k_a, c_a = arm["J_h"], arm["J_a"], arm["k_a"], arm["c_a"]

        def rhs(tt, y):
            th, om, tha, oma = y
            spring = k_a * (tha - th) + c_a * (oma - om)
            return (om, (spring - damper_torque(th, om)) / J_h,
                    oma, (ramp_torque(rig, tt) - spring) / J_a)
        y0 = [theta_o, 0.0, theta_o + rig.initial_torque / k_a, 0.0]
        atol_v = list(atol) * 2
    # integrate piece by piece between the corners of the excitation (a step would be stepped over)
    corners = sorted({c for c in (0.0, rig.ramp_time) if t[0] < c < t[-1]})
    bounds = [float(t[0])] + corners + [float(t[-1])]
    out = np.empty((len(t), len(y0)))
    y = np.array(y0, dtype=float)
    nfev = 0
    for a, b in zip(bounds[:-1], bounds[1:]):
        sel = np.nonzero((t >= a) & ((t < b) | (b == bounds[-1])))[0]
        at_end = len(sel) > 0 and t[sel[-1]] == b
        t_eval = t[sel] if at_end else np.append(t[sel], b)  # the state at b starts the next piece
        sol = solve_ivp(rhs, (a, b), y, method="LSODA", t_eval=t_eval, rtol=rtol, atol=atol_v,
                        first_step=1e-7)
        if sol.status != 0:
            raise RuntimeError(f"LSODA failed: {sol.message}")
        out[sel] = sol.y.T[: len(sel)]
        nfev += sol.nfev
        y = sol.y[:, -1]
    torque = np.array([ramp_torque(rig, tt) for tt in t])
    if truth.arm is None:
        return Simulation(t, out[:, 0], out[:, 1], out[:, 0], out[:, 1], torque, nfev, theta_o)
    return Simulation(t, out[:, 2], out[:, 3], out[:, 0], out[:, 1], torque, nfev, theta_o, arm)


def sample_times(rig: Rig, length: float = RECORD_LENGTH) -> np.ndarray:
    """The record's time base [s]: τ_s steps from −pretrigger (t = 0, the start of the ramp, is a
    sample), ``length`` long."""
    n_pre = int(round(rig.pretrigger / SAMPLE_PERIOD))
    n = int(round(length / SAMPLE_PERIOD)) + 1
    return (np.arange(n) - n_pre) * SAMPLE_PERIOD


# =============================================================================================
# sensors
# =============================================================================================
@dataclass(frozen=True)
class Sensors:
    """The rig's sensors.

    ``kind``: ``"vibrometer"`` (ω and θ integrated from it), ``"velocity"`` (ω only, no θ
    column), ``"angle"`` (θ with noise and an offset, no ω column). ``velocity_noise`` σ_ω as a
    fraction of max|ω| [-]; ``velocity_offset`` [rad/s]; ``angle_noise`` σ_θ as a fraction of the
    angle swing max θ − min θ [-]; ``angle_offset`` [rad] (the sensor's unknown zero);
    ``torque_noise`` σ_T as a fraction of the step |T_o − T_f| [-], or ``torque_noise_abs`` [N·m]
    when given.
    """

    kind: str = "vibrometer"
    velocity_noise: float = 0.006
    velocity_offset: float = 0.0
    angle_noise: float = 0.002
    angle_offset: float = 0.0
    torque_noise: float = 0.002
    torque_noise_abs: float | None = None


def measure(rig: Rig, sim: Simulation, sensors: Sensors, rng: np.random.Generator) -> tuple[pd.DataFrame, dict]:
    """(record, noise levels): the CSV columns ``t``, ``omega`` and/or ``theta``, ``torque``."""
    n = len(sim.t)
    sigma_w = sensors.velocity_noise * float(np.max(np.abs(sim.omega)))
    step = abs(rig.initial_torque - rig.final_torque)
    sigma_T = sensors.torque_noise_abs if sensors.torque_noise_abs is not None else sensors.torque_noise * step
    omega = sim.omega + rng.normal(0.0, sigma_w, n) + sensors.velocity_offset
    torque = sim.torque + rng.normal(0.0, sigma_T, n)
    cols = {"t": sim.t}
    levels = {"sigma_omega": sigma_w, "sigma_torque": sigma_T}
    if sensors.kind == "vibrometer":
        dt = np.diff(sim.t)
        theta = sim.theta[0] + np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * dt)])
        cols.update(theta=theta, omega=omega)
    elif sensors.kind == "velocity":
        cols.update(omega=omega)
    elif sensors.kind == "angle":
        sigma_th = sensors.angle_noise * float(np.ptp(sim.theta))
        cols.update(theta=sim.theta + sensors.angle_offset + rng.normal(0.0, sigma_th, n))
        levels = {"sigma_theta": sigma_th, "angle_offset": sensors.angle_offset, "sigma_torque": sigma_T}
    else:
        raise ValueError(f"unknown sensors {sensors.kind!r}")
    cols["torque"] = torque
    return pd.DataFrame(cols), levels


# =============================================================================================
# the nominal case file
# =============================================================================================
def case_text(rig: Rig, length: float = RECORD_LENGTH) -> str:
    """The nominal case (TOML, ``sdof-step``) the diagnosis receives: J, C, the curves (SI, exact
    reprs), the ramp; no ``[initial]`` table (designcalc computes the rest state from T_o)."""
    el = ", ".join(f"[{a!r}, {v!r}]" for a, v in rig.elastic)
    hy = ", ".join(f"[{a!r}, {v!r}]" for a, v in rig.hysteresis)
    return f'''[case]
id = "rig-truth-{rig.name.lower()}"
title = "Independent truth rig {rig.name}"
model = "sdof-step"
source = "tests/rig_truth.py ({rig.source})"

[inertia]
J = "{rig.inertia!r} kg*m^2"

[damping]
C = "{rig.damping!r} N*m*s/rad"

[damper]
elastic = [{el}]
hysteresis = [{hy}]

[excitation]
type = "ramp"
initial_torque = "{rig.initial_torque!r} N*m"
final_torque = "{rig.final_torque!r} N*m"
ramp_time = "{rig.ramp_time!r} s"

[simulation]
duration = "{length - rig.pretrigger!r} s"
sample_period = "{SAMPLE_PERIOD!r} s"
'''


# =============================================================================================
# the rigs
# =============================================================================================
def _deg(points):
    return tuple((a * DEG, float(v)) for a, v in points)


#: cases/krak2016-single.toml (representative Krak 2016 rig): clearance −3.7…0.5°, pre-damper
#: stage I+ to 8°, a 200 N·m preload at 8°, main springs III+ to 16°, stiff coast stages
KRAK_ELASTIC = ((-9.7, -960), (-6.7, -110), (-3.7, 0), (0.5, 0), (8, 300), (8, 500), (16, 1500))
KRAK_HYSTERESIS = ((-9.7, 40), (-3.7, 40), (-3.7, 6.0), (8, 6.0), (8, 20), (16, 20))
#: a second, lighter rig with other breakpoints: symmetric clearance ±1°, stage I+ to 6°, a 140 N·m
#: preload, III+ to 13°, a stiffer IV+ (stopper) to 16°, coast I− and II−; τ_n ≈ 0.1 s on III+
B_ELASTIC = ((-9, -520), (-5, -100), (-1, 0), (1, 0), (6, 90), (6, 230), (13, 960), (16, 1500))
B_HYSTERESIS = ((-9, 15), (-1, 15), (-1, 2.5), (6, 2.5), (6, 12), (16, 12))


def rig(name: str, rng: np.random.Generator | None = None) -> Rig:
    """Rig ``"A"`` (cases/krak2016-single.toml) or ``"B"`` (another damper), with seeded random
    variation (``rng=None``: the nominal values).

    A: J = 2.9 kg·m² (2.6–3.2), ζ = 0.015 (0.01–0.02) on III+ → C, elastic torques × (0.95–1.05),
    T_o = 957.5 N·m (900–1020; θ_o ≈ 11.5°, in III+), T_f = 58 N·m (45–75, inside I+),
    t_e = 4 ms (3–5 ms); τ_n = 2π√(J/K_III) ≈ 126 ms.
    B: J = 1.5 kg·m² (1.2–1.9), ζ = 0.02 (0.015–0.025) on III+, elastic × (0.95–1.05),
    T_o = 650 N·m (600–720, θ_o ≈ 10°), T_f = 40 N·m (30–55, inside I+), t_e = 3 ms (2–4 ms);
    τ_n ≈ 0.094 s.
    Pre-trigger: 0, 50 or 100 ms (seeded).
    """
    r = rng
    u = (lambda lo, hi, nominal: nominal) if r is None else (lambda lo, hi, nominal: float(r.uniform(lo, hi)))
    if name == "A":
        J, zeta, scale = u(2.6, 3.2, 2.9), u(0.015, 0.025, 0.02), u(0.95, 1.05, 1.0)
        To, Tf, te = u(900.0, 1020.0, 957.5), u(45.0, 75.0, 58.0), u(0.003, 0.005, 0.004)
        el, hy, src = KRAK_ELASTIC, KRAK_HYSTERESIS, "cases/krak2016-single.toml, seeded variation"
    elif name == "B":
        J, zeta, scale = u(1.2, 1.9, 1.5), u(0.02, 0.03, 0.025), u(0.95, 1.05, 1.0)
        To, Tf, te = u(600.0, 720.0, 650.0), u(30.0, 55.0, 40.0), u(0.002, 0.004, 0.003)
        el, hy, src = B_ELASTIC, B_HYSTERESIS, "second damper, seeded variation"
    else:
        raise KeyError(name)
    elastic = tuple((a, v * scale) for a, v in _deg(el))
    pre = 0.0 if r is None else float(r.choice([0.0, 0.05, 0.1]))
    K = _stage_slope(elastic, "III+")
    C = 2.0 * zeta * math.sqrt(J * K)  # Krak 2016, Section 6: C = 2ζ√(J K_III+)
    return Rig(name, J, C, elastic, _deg(hy), To, Tf, te, pre, src)


def _stage_slope(elastic, label):
    return next(s.slope for s in stages(elastic) if s.label == label)


def reference(rig: Rig) -> tuple[float, float]:
    """(K_o [N·m/rad], ω_o [rad/s]) of the nominal stage holding the initial angle."""
    theta_o = static_equilibrium(rig, Truth(), rig.initial_torque)
    K = stage_at(rig.elastic, theta_o).slope
    return K, math.sqrt(K / rig.inertia)


# =============================================================================================
# scenarios
# =============================================================================================
@dataclass(frozen=True)
class Scenario:
    """A named scenario: rig, hidden mechanisms (vocabulary), an out-of-vocabulary ``effect``
    (``load_friction``, ``flexible_arm``) and sensors.

    ``group``: ``single``, ``none``, ``pair``, ``oov``, ``arm``, ``sensor``. ``seed`` makes the rig
    variation, the magnitudes and the noise.
    """

    name: str
    group: str
    rig: str
    mechanisms: tuple = ()
    effect: str | None = None
    sensors: str = "vibrometer"
    torque_noise_abs: float | None = None
    velocity_offset: float = 0.0  # [-] a constant velocity bias, as a fraction of σ_ω
    seed: int = 0
    replicate: int = 0

    def build(self, detectability: bool = False):
        """(case text, record DataFrame, truth dict); see :func:`make`."""
        return make(self, detectability)


def _magnitudes(scn: Scenario, rg: Rig, rng: np.random.Generator) -> tuple[Truth, dict]:
    """The hidden truth and its parameters (JSON names of docs/diagnosis.md).

    Magnitudes (chosen detectable: the hidden effect changes ω by ≥ 5–10 σ_ω RMS over the active
    record, checked by ``detectability``; and plausible):

    * ``stage_damping``: β = c_s ω_o ∈ [0.03, 0.06] (Saleh 2015 found β = 0.02 on t̄ = ω₁ t);
    * ``viscous_damping``: ΔC = Δζ · 2√(J K_o), Δζ ∈ [0.015, 0.03]; ``damping`` is the total C;
    * ``coulomb_friction``: T_c ∈ [8, 18] N·m (A), [5, 12] N·m (B) (H of stage III is 20 / 12 N·m);
    * ``hysteresis_level``: k_h ∈ [0.4, 0.6] or [1.5, 2.0];
    * ``stiffness_error``: f ∈ [0.85, 0.92] or [1.08, 1.15] on III+ or I+ (both visited);
    * ``quadratic_drag``: c_q = r C/ω_ref, r ∈ [1.5, 2.5], ω_ref = max|ω| of the nominal response
      (at the peak velocity the drag is 1.5–2.5 × the nominal viscous torque);
    * ``stribeck_friction``: kinetic T_c,s ∈ [3, 6] N·m, static T_st = (2.5–3.5) T_c,s, Stribeck
      velocity v_st ∈ [0.05, 0.2] rad/s;
    * ``load_friction``: μ ∈ [0.012, 0.02] (12–20 N·m at 1000 N·m of spring torque);
    * ``flexible_arm``: J_a/J ∈ [0.5, 0.7], arm mode f ∈ [100, 130] Hz, ζ_a ∈ [0.01, 0.03].
    """
    K, w = reference(rg)
    kw, params = {}, {}
    for m in scn.mechanisms:
        if m == "stage_damping":
            c_s = float(rng.uniform(0.03, 0.06)) / w
            kw["stage_damping"] = c_s
            params[m] = {"stage_damping": c_s}
        elif m == "viscous_damping":
            dC = float(rng.uniform(0.015, 0.03)) * 2.0 * math.sqrt(rg.inertia * K)
            kw["extra_damping"] = dC
            params[m] = {"damping": rg.damping + dC}
        elif m == "coulomb_friction":
            Tc = float(rng.uniform(8.0, 18.0) if rg.name == "A" else rng.uniform(5.0, 12.0))
            kw["coulomb_torque"] = Tc
            params[m] = {"coulomb_torque": Tc}
        elif m == "hysteresis_level":
            kh = float(rng.uniform(0.4, 0.6)) if rng.random() < 0.5 else float(rng.uniform(1.5, 2.0))
            kw["hysteresis_scale"] = kh
            params[m] = {"hysteresis_scale": kh}
        elif m == "stiffness_error":
            label = str(rng.choice(["III+", "I+"]))
            f = float(rng.uniform(0.85, 0.92)) if rng.random() < 0.5 else float(rng.uniform(1.08, 1.15))
            kw["stiffness"] = (label, f)
            params[m] = {"stiffness_scale": f, "stage": label}
        elif m == "quadratic_drag":
            ref = simulate(rg, Truth(), sample_times(rg))
            w_ref = float(np.max(np.abs(ref.omega)))
            c_q = float(rng.uniform(1.5, 2.5)) * rg.damping / w_ref
            kw["quadratic_drag"] = c_q
            params[m] = {"quadratic_drag": c_q}
            params["omega_ref"] = w_ref
        elif m == "stribeck_friction":
            Tcs = float(rng.uniform(3.0, 6.0))
            Tst = Tcs * float(rng.uniform(2.5, 3.5))
            vst = float(rng.uniform(0.05, 0.2))
            kw["stribeck"] = (Tcs, Tst, vst)
            params[m] = {"kinetic_friction_torque": Tcs, "static_friction_torque": Tst, "stribeck_velocity": vst}
        else:
            raise KeyError(m)
    e = scn.effect
    if e == "load_friction":
        mu = float(rng.uniform(0.012, 0.02))
        kw["load_friction"] = mu
        params.update(effect=e, load_friction=mu)
    elif e == "flexible_arm":
        share, f, z = float(rng.uniform(0.5, 0.7)), float(rng.uniform(100.0, 130.0)), float(rng.uniform(0.01, 0.03))
        kw["arm"] = (share, f, z)
        params.update(effect=e, arm_frequency_hz=f, arm_damping_ratio=z, arm_inertia_share=share)
    elif e is not None:
        raise KeyError(e)
    return Truth(**kw), params


def make(scn: Scenario, detectability: bool = False):
    """(case text, record, truth) of a scenario.

    The truth dict maps each hidden vocabulary mechanism to its parameters
    (``{"stage_damping": {"stage_damping": c_s}}``), plus ``effect`` and its parameters for an
    out-of-vocabulary or arm scenario, and ``noise`` (σ levels), ``rig`` and ``pretrigger``. With
    ``detectability`` also ``detectability`` = RMS over the active record of ω_truth − ω_nominal
    divided by σ_ω and ``detectability_peak`` its maximum (one more simulation).
    """
    rng = np.random.default_rng(scn.seed)
    rg = rig(scn.rig, rng)
    truth, params = _magnitudes(scn, rg, rng)
    t = sample_times(rg)
    sim = simulate(rg, truth, t)
    sigma_fraction = float(rng.uniform(0.004, 0.01))
    sigma = sigma_fraction * float(np.max(np.abs(sim.omega)))
    sens = Sensors(kind=scn.sensors, velocity_noise=sigma_fraction,
                   velocity_offset=scn.velocity_offset * sigma,
                   angle_offset=float(rng.choice([-1, 1]) * rng.uniform(0.3, 0.6)) * DEG,
                   torque_noise_abs=scn.torque_noise_abs)
    frame, levels = measure(rg, sim, sens, rng)
    params = dict(params, noise=levels, rig=rg.name, pretrigger=rg.pretrigger, sensors=scn.sensors,
                  theta_o=sim.theta_o)
    if sens.velocity_offset:
        params["velocity_offset"] = sens.velocity_offset
    if sim.arm is not None:
        params["arm"] = sim.arm
    if detectability:
        params["detectability"], params["detectability_peak"] = detectability_ratio(rg, sim, Truth(), sigma)
    return case_text(rg), frame, params


def detectability_ratio(rg: Rig, sim: Simulation, other: Truth, sigma: float) -> tuple[float, float]:
    """(RMS, max) of |ω − ω_other| over the active record (up to the last sample where either |ω|
    exceeds 1 % of its maximum) divided by the velocity noise σ [rad/s]: how far the hidden effect
    moves the record, in noise units."""
    ref = simulate(rg, other, sim.t)
    moving = (np.abs(sim.omega) > 0.01 * np.max(np.abs(sim.omega))) | \
             (np.abs(ref.omega) > 0.01 * np.max(np.abs(ref.omega)))
    end = int(np.nonzero(moving)[0][-1]) + 1
    d = (sim.omega - ref.omega)[:end]
    return float(np.sqrt(np.mean(d ** 2)) / sigma), float(np.max(np.abs(d)) / sigma)


def _seed(name: str) -> int:
    return zlib.crc32(name.encode()) % (2 ** 31)


def scenarios(kind: str = "full") -> list[Scenario]:
    """The scenario catalogue; ``kind`` ``"full"`` or ``"quick"`` (one seed of each family).

    Families (each on rigs A and B unless said): every single mechanism of the vocabulary (2
    seeds); ``none`` (4 seeds); the pairs stage_damping + coulomb_friction and hysteresis_level +
    viscous_damping (2 seeds); the out-of-vocabulary effect (load-dependent friction); the flexible arm alone (2 seeds) and with a mechanism (A:
    stage_damping, B: coulomb_friction); on the nominal model a load cell with 0.5 N·m of noise and
    a vibrometer with a constant velocity offset of 0.3 σ_ω; velocity-only records (A:
    stage_damping, A and B: none) and angle-only records (A: stage_damping, B: none and
    hysteresis_level).
    """
    if kind not in ("full", "quick"):
        raise ValueError("kind must be 'full' or 'quick'")
    out = []

    def add(family, group, rig_name, n_full, **kw):
        n = 1 if kind == "quick" else n_full
        for k in range(n):
            name = f"{rig_name}/{family}/{k}"
            out.append(Scenario(name=name, group=group, rig=rig_name, seed=_seed(name), replicate=k, **kw))

    for r in ("A", "B"):
        for m in VOCABULARY:
            add(m, "single", r, 2, mechanisms=(m,))
        add("none", "none", r, 4)
        add("stage_damping+coulomb_friction", "pair", r, 2, mechanisms=("stage_damping", "coulomb_friction"))
        add("hysteresis_level+viscous_damping", "pair", r, 2, mechanisms=("hysteresis_level", "viscous_damping"))
        for e in OUT_OF_VOCABULARY:
            add(e, "oov", r, 1, effect=e)
        add("flexible_arm", "arm", r, 2, effect="flexible_arm")
        add("torque_noise", "sensor", r, 1, torque_noise_abs=0.5)
        add("velocity_offset", "sensor", r, 1, velocity_offset=0.3)
    add("flexible_arm+stage_damping", "arm", "A", 1, effect="flexible_arm", mechanisms=("stage_damping",))
    add("flexible_arm+coulomb_friction", "arm", "B", 1, effect="flexible_arm", mechanisms=("coulomb_friction",))
    add("velocity_only/stage_damping", "single", "A", 1, mechanisms=("stage_damping",), sensors="velocity")
    add("velocity_only/none", "none", "A", 1, sensors="velocity")
    add("velocity_only/none", "none", "B", 1, sensors="velocity")
    add("angle_only/stage_damping", "single", "A", 1, mechanisms=("stage_damping",), sensors="angle")
    add("angle_only/none", "none", "B", 1, sensors="angle")
    add("angle_only/hysteresis_level", "single", "B", 1, mechanisms=("hysteresis_level",), sensors="angle")
    return out
