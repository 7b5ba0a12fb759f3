"""An independent data-acquisition (DAQ) record generator: rig records as a DAQ system writes them.

``tests/rig_truth.py`` simulates the step-response rig (its own equations and integrator) and
samples it with white noise. A real record went through an acquisition chain first: a sensor with
white noise, an analog anti-alias filter, a sampler, possibly a digital decimation filter, a
delay, a quantiser, a calibration gain; the torque channel may be sampled at another rate than the
velocity, the vibrometer may be recorded raw, the file may be MDF or TDMS. This module adds that
chain to rig_truth's physics (:func:`rig_truth.simulate` of a :class:`rig_truth.Rig` and
:class:`rig_truth.Truth` at arbitrary times, its hidden mechanisms, :func:`rig_truth.case_text`)
and writes the records and their sidecar metadata (``RUN.meta.toml``). Like rig_truth it imports
nothing from designcalc: it is the independent reference for ``designcalc diagnose`` on filtered,
coloured, delayed, quantised and mis-calibrated records.

Acquisition chain of one channel
--------------------------------
A channel of sample period P [s] (record samples t_k, k = 0 … N − 1) is simulated on the fine grid
of step h = P/4 (:data:`OVERSAMPLE`), aligned so that fine sample 4k is at t_k. With x(t) the true
quantity (ω [rad/s], T [N·m], θ [rad] or the vibrometer's u̇ [m/s]) and, in this order:

1. delay d [s] and gain g [-] (the calibration, reading = g × true)::

       s_j = g · x(t_j − d),          t_j = t_0 + j h

2. sensor white noise before the filter, i.i.d. at the fine rate (``noise`` σ of the sidecar is
   the standard deviation of this sequence, in the channel's SI unit)::

       v_j = s_j + σ ε_j,             ε_j ~ N(0, 1)

3. the analog anti-alias filter (``butterworth``): H(s) = 1/B_n(s/ω_c), ω_c = 2π f_c, the
   Butterworth polynomial of order n (poles ω_c exp(iπ(2k + n − 1)/(2n)), k = 1 … n, from
   ``scipy.signal.butter(n, ω_c, analog=True)`` as a state space), applied to the piecewise-linear
   interpolant of v by ``scipy.signal.lsim(..., interp=True)`` (the exact response of the analog
   state space to a piecewise-linear input: the truth x is smooth on the scale of h, its
   interpolation error h² |x''|/8 is ~1e-5 of the signal). The filter starts in its steady state
   x_f = −A⁻¹ B s_0 under the first value (the rig is at rest in the pre-trigger), and the noise
   runs through it for a warm-up of :data:`WARMUP_PERIODS` cutoff periods before t_0, so the
   recorded noise is stationary from the first sample. Closed forms used by the tests::

       |H(i 2π f)|² = 1 / (1 + (f/f_c)^(2n))                                 (−3 dB at f_c)
       τ_g(0)      = Σ_{k=1..n} sin((2k − 1)π/(2n)) / ω_c     (DC group delay = the ramp lag)
       B_n         = ∫_0^∞ |H|² df = f_c (π/(2n)) / sin(π/(2n))   (one-sided noise bandwidth)

   The recorded noise is coloured: the interpolated white sequence has the two-sided PSD
   S(f) = σ² h sinc⁴(f h) (σ² h at low frequency; sinc⁴ is the spectrum of the interpolating
   triangle), so its variance after the filter is σ² h ∫ sinc⁴(f h) |H(f)|² df over all f
   (:func:`butterworth_noise_gain`), ≈ σ² h · 2 B_n (2.5 % less for a 4th-order filter at
   f_c = fs/2.56: 0.20 σ², a standard deviation of 0.45 σ);

4. sampling: r_k = v_f(t_k) (every 4th fine sample, k = 0 … N − 1);

5. the digital FIR decimation filter (``fir``, instead of the analog filter: a sigma-delta
   converter's linear-phase decimation filter, modelled as taps b_j *at the record rate* after
   sampling, as the diagnosis' metadata describes it; the noise is then white at the record rate
   with standard deviation σ)::

       y_k = Σ_{j=0}^{M−1} b_j r_{k−j},          r_{k<0} = s_0 + σ ε   (the DAQ ran before t_0)

   :func:`fir_lowpass`: a Hamming-windowed sinc, Σ b_j = 1, group delay (M − 1)/2 samples;

6. quantisation (an angle encoder, ``resolution`` q): y_k ← q · round((y_k + z)/q), z the
   encoder's unknown zero (the error is within ±q/2).

Records
-------
* Time base: record sample period P = 0.781 ms (Krak 2016, Section 4; 10 kHz channels: 0.1 ms),
  2-s records with a pre-trigger of 40–80 ms (seeded, a whole number of samples; t = 0, the start
  of the torque ramp, is a sample) at rest in static equilibrium under T_o; the ramp time is
  rounded to the torque's fine step, so the ramp's corners are fine samples and the
  piecewise-linear interpolation of the torque is exact.
* Velocity ω [rad/s] of the arm: noise such that the *recorded* noise standard deviation is
  0.4–1 % of max |ω| (seeded), the pre-filter σ = that / √(noise gain) in the sidecar.
* Load cell: torque T(t) [N·m] (the exact ramp), white noise σ_T = 0.2 % of the torque level T_o
  before the filter (2.4 N·m on 1200 N·m), the same kind of filter as the motion channel at its own
  rate (f_c = fs/2.56 of its rate), an optional gain error g (1.03: "reads 3 % high").
* Angle encoder: θ [rad] quantised to q = 2π/40000 rad (a 10,000-line encoder read in quadrature,
  0.009°; the damper swings ~10°, ~1000 steps), an unknown zero of 0.3–0.6°, no filter, no
  velocity column.
* Raw vibrometer u̇ [mm/s] (Krak 2016, Eqs. 11–12): the laser beam is a fixed straight line
  perpendicular to the arm's chord at rest, at the distance x_b = L_uo cos φ_o from the axis; the
  arm at angle φ crosses it at the beam coordinate u = x_b tan φ, so u(0) = u_o = L_uo sin φ_o.
  The arm angle φ = θ − θ_f + φ_f (φ_f the arm angle at the final rest angle θ_f; φ_o = φ at the
  release, so φ_o − φ_f = θ_o − θ_f). :func:`u_from_theta` (this rigid-arm geometry) inverts
  Krak's :func:`theta_from_u`::

      θ = θ_f + φ_o − φ_f − asin((u_o − u) cos φ_o / L_u),
      L_u = [L_uo² + (u_o − u)² − 2 L_uo (u_o − u) sin φ_o]^½                (Eqs. 11–12)

  and u̇ = x_b θ̇ / cos² φ. Per record: L_uo 0.35–0.55 m, φ_o 10–16° (seeded).
* Files: CSV with units in the header (``t [s]``, ``omega [rad/s]``, ``torque [N*m]``,
  ``u_dot [mm/s]``, ``theta [rad]``); MF4 (asammdf, one channel group per rate, each with its own
  master time channel); TDMS (npTDMS, group ``Rig``, per channel ``wf_start_offset``,
  ``wf_increment``, ``wf_xunit_string`` and ``unit_string``). The torque may be at half the
  velocity rate (MF4, TDMS). A sidecar ``RUN.meta.toml`` (next to ``RUN.csv``/``.mf4``/``.tdms``)
  tells the chain: the truth, nothing (no file), the truth without the noise levels, or the truth
  except a hidden torque gain error (``gain = 1.0``, ``gain_uncertainty = 0.05``).

The 3-inertia chain rig
-----------------------
Rig S (:func:`chain_rig`, after cases/saleh2015-a1-3dof.toml; Saleh 2015, Fig. 5a): the arm J_1
carrying the applied ramp and the vibrometer, the arm spring k_12, c_12, the shaft J_2, a spline
contact K_23, c_23 with total free play b, the hub J_3, the clutch damper to ground with the
bearing loss C_3 in parallel. Its own equations of motion (:func:`simulate_chain`, solve_ivp
LSODA, rig_truth's curves and regularisation for the damper), its own static state
(:func:`chain_static_state`), its nominal ``chain`` case (:func:`chain_case_text`), and the hidden
causes ``spline_compliance`` (a softer spline), ``stage_damping``, ``coulomb_friction``,
``viscous_damping``, ``hysteresis_level`` (:func:`chain_magnitudes`). Its records go through the
same DAQ chain as the single-inertia rigs (the arm's ω, the load cell).

References
----------
Krak, M. et al. (2016), step-response experiment of a clutch damper (Section 4; Eqs. 11–12, the
laser vibrometer geometry).
Saleh, A. et al. (2015), refined clutch-damper models (Fig. 5a, Eqs. 2–6, 11–12).
Butterworth, S. (1930), "On the theory of filter amplifiers", Wireless Engineer 7, 536–541.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import rig_truth as rt
from scipy import signal as sps
from scipy.integrate import quad, solve_ivp

RECORD_PERIOD = rt.SAMPLE_PERIOD  # [s] Krak 2016, Section 4
RECORD_LENGTH = 2.0  # [s] including the pre-trigger
OVERSAMPLE = 4  # fine samples per channel sample period
WARMUP_PERIODS = 20.0  # noise warm-up of the analog filter before t_0 [cutoff periods 1/f_c]
ENCODER_STEP = 2.0 * math.pi / 40000.0  # [rad] 10,000 lines, quadrature
LOADCELL_NOISE = 0.002  # [-] of the torque level T_o
PRETRIGGER = (0.04, 0.08)  # [s] seeded range
CUTOFF_RATIO = 2.56  # f_c = fs / 2.56 (the usual anti-alias setting)
DEG = math.pi / 180.0
UNITS = {"omega": "rad/s", "torque": "N*m", "theta": "rad", "u_dot": "m/s"}  # SI
FILE_UNITS = {"omega": "rad/s", "torque": "N*m", "theta": "rad", "u_dot": "mm/s"}
FILE_FACTOR = {"omega": 1.0, "torque": 1.0, "theta": 1.0, "u_dot": 1e-3}  # SI per file unit


# =============================================================================================
# filters
# =============================================================================================
def butterworth_state_space(order: int, cutoff: float):
    """(A, B, C, D) of the analog Butterworth low-pass of ``order`` and −3 dB frequency
    ``cutoff`` [Hz]: the poles and gain of ``scipy.signal.butter(..., analog=True)`` (ω_c = 2π f_c)
    as a state space (``scipy.signal.zpk2ss``)."""
    z, p, k = sps.butter(int(order), 2.0 * math.pi * float(cutoff), btype="low", analog=True, output="zpk")
    return sps.zpk2ss(z, p, k)


def butterworth_magnitude(f, order: int, cutoff: float):
    """|H(i 2π f)| = (1 + (f/f_c)^(2n))^(−½) [-]."""
    return 1.0 / np.sqrt(1.0 + (np.asarray(f, dtype=float) / cutoff) ** (2 * order))


def butterworth_group_delay(order: int, cutoff: float) -> float:
    """DC group delay Σ_{k=1..n} sin((2k − 1)π/(2n)) / ω_c [s]: the lag of a ramp's response."""
    n = int(order)
    return sum(math.sin((2 * k - 1) * math.pi / (2 * n)) for k in range(1, n + 1)) / (2.0 * math.pi * cutoff)


def butterworth_noise_bandwidth(order: int, cutoff: float) -> float:
    """One-sided noise bandwidth B_n = ∫_0^∞ |H|² df = f_c (π/(2n)) / sin(π/(2n)) [Hz]."""
    a = math.pi / (2 * int(order))
    return cutoff * a / math.sin(a)


def butterworth_noise_gain(order: int, cutoff: float, dt: float) -> float:
    """Variance ratio [-] of the filtered to the unfiltered i.i.d. sequence of step ``dt`` [s],
    linearly interpolated (PSD σ² dt sinc⁴(f dt)): dt ∫ sinc⁴(f dt) |H(f)|² df over all f."""
    def integrand(f):
        return float(np.sinc(f * dt) ** 4 * butterworth_magnitude(f, order, cutoff) ** 2)
    edges = [0.0, cutoff, 4 * cutoff, 1.0 / dt] + [k / dt for k in range(2, 41)]
    total = sum(quad(integrand, a, b, limit=200)[0] for a, b in itertools.pairwise(edges))
    return 2.0 * dt * total


def butterworth(y, dt: float, order: int, cutoff: float, initial: float | None = None) -> np.ndarray:
    """The analog Butterworth filter's output at the samples of ``y`` (step ``dt`` [s]): the exact
    response to the piecewise-linear interpolant (``scipy.signal.lsim``, ``interp=True``), from
    the steady state under ``initial`` (default ``y[0]``)."""
    y = np.asarray(y, dtype=float)
    A, B, C, D = butterworth_state_space(order, cutoff)
    y0 = float(y[0]) if initial is None else float(initial)
    x0 = -np.linalg.solve(A, B[:, 0] * y0)  # steady state: A x + B y0 = 0
    t = np.arange(len(y)) * float(dt)
    _, out, _ = sps.lsim((A, B, C, D), y, t, X0=x0, interp=True)
    return np.atleast_1d(np.asarray(out, dtype=float))


def fir_lowpass(n_taps: int = 16, cutoff_fraction: float = 0.25) -> tuple[float, ...]:
    """A Hamming-windowed sinc low-pass of ``n_taps`` coefficients, −6 dB at ``cutoff_fraction``
    of the sample rate [-], normalised to Σ b_j = 1 (linear phase, group delay (M − 1)/2
    samples)."""
    m = np.arange(n_taps) - 0.5 * (n_taps - 1)
    h = 2.0 * cutoff_fraction * np.sinc(2.0 * cutoff_fraction * m) * np.hamming(n_taps)
    return tuple(float(v) for v in h / np.sum(h))


def fir(x, taps, initial: float | None = None) -> np.ndarray:
    """Causal FIR y_k = Σ_j b_j x_{k−j} [unit of x], the samples before the first taken as
    ``initial`` (default ``x[0]``): ``scipy.signal.lfilter`` from the corresponding state."""
    x = np.asarray(x, dtype=float)
    b = np.asarray(taps, dtype=float)
    x0 = float(x[0]) if initial is None else float(initial)
    if len(b) == 1:
        return b[0] * x
    zi = sps.lfiltic(b, [1.0], [], x=np.full(len(b) - 1, x0))
    y, _ = sps.lfilter(b, [1.0], x, zi=zi)
    return y


def quantise(x, step: float, zero: float = 0.0) -> np.ndarray:
    """q · round((x + z)/q): an encoder of step q with its zero at −z [unit of x]."""
    return step * np.round((np.asarray(x, dtype=float) + zero) / step)


# =============================================================================================
# the laser vibrometer (Krak 2016, Eqs. 11–12)
# =============================================================================================
@dataclass(frozen=True)
class Geometry:
    """Vibrometer geometry of one record: laser radius L_uo [m], arm angles φ_o at the release and
    φ_f at rest after the response [rad], and the final damper angle θ_f [rad] (where φ = φ_f)."""

    laser_radius: float
    initial_arm_angle: float
    final_arm_angle: float
    final_angle: float

    @property
    def beam_distance(self) -> float:
        """x_b = L_uo cos φ_o [m]: the beam's distance from the axis."""
        return self.laser_radius * math.cos(self.initial_arm_angle)

    def arm_angle(self, theta):
        """φ = θ − θ_f + φ_f [rad]."""
        return np.asarray(theta, dtype=float) - self.final_angle + self.final_arm_angle


def theta_from_u(u, g: Geometry):
    """θ(u) [rad] from the beam coordinate u [m] (Krak 2016, Eqs. 11–12)."""
    L, po, pf = g.laser_radius, g.initial_arm_angle, g.final_arm_angle
    d = L * math.sin(po) - np.asarray(u, dtype=float)  # u_o − u
    Lu = np.sqrt(L * L + d * d - 2.0 * L * d * math.sin(po))
    return g.final_angle + po - pf - np.arcsin(d * math.cos(po) / Lu)


def u_from_theta(theta, g: Geometry):
    """u(θ) = x_b tan φ [m]: the beam coordinate of the arm at angle φ (the rigid-arm geometry,
    the inverse of :func:`theta_from_u`)."""
    return g.beam_distance * np.tan(g.arm_angle(theta))


def u_dot_from_motion(theta, omega, g: Geometry):
    """u̇ = x_b θ̇ / cos² φ [m/s]."""
    return g.beam_distance * np.asarray(omega, dtype=float) / np.cos(g.arm_angle(theta)) ** 2


# =============================================================================================
# one channel's chain
# =============================================================================================
@dataclass(frozen=True)
class Chain:
    """The true acquisition chain of one channel (SI; module docstring, steps 1–6).

    ``filter`` ``"none"``, ``"butterworth"`` (``order``, ``cutoff`` [Hz]) or ``"fir"`` (``taps`` at
    the channel's rate); ``delay`` [s]; ``noise`` σ of the fine-rate white sequence [channel SI
    unit]; ``resolution`` q [channel unit] or None; ``zero`` the encoder's zero z; ``gain`` g [-];
    ``period`` the channel's sample period [s].
    """

    period: float
    filter: str = "none"
    order: int = 4
    cutoff: float = math.nan
    taps: tuple = ()
    delay: float = 0.0
    noise: float = 0.0
    resolution: float | None = None
    zero: float = 0.0
    gain: float = 1.0

    @property
    def step(self) -> float:
        """Fine step h = P/4 [s]."""
        return self.period / OVERSAMPLE

    def noise_gain(self) -> float:
        """Recorded noise variance / σ² [-] (Butterworth: :func:`butterworth_noise_gain`; FIR:
        Σ b_j²; none: 1)."""
        if self.filter == "butterworth":
            return butterworth_noise_gain(self.order, self.cutoff, self.step)
        if self.filter == "fir":
            return float(np.sum(np.square(self.taps)))
        return 1.0

    def recorded_noise(self) -> float:
        """Standard deviation of the recorded noise [channel SI unit] (quantisation excluded)."""
        return self.noise * math.sqrt(self.noise_gain())


def fine_times(times: np.ndarray) -> np.ndarray:
    """The fine grid of a channel's record times (uniform): 4 steps per sample, fine sample 4k
    exactly at t_k."""
    times = np.asarray(times, dtype=float)
    h = (times[1] - times[0]) / OVERSAMPLE
    inner = (times[:-1, None] + np.arange(OVERSAMPLE)[None, :] * h).ravel()
    return np.append(inner, times[-1])


def acquire(chain: Chain, times: np.ndarray, truth, rng: np.random.Generator) -> np.ndarray:
    """The channel's samples at its record ``times`` [s] (module docstring, steps 1–6).

    ``truth(t)`` returns the true quantity at an array of times (vectorised; constant before the
    first record time minus the delay: the rig at rest).
    """
    times = np.asarray(times, dtype=float)
    tf = fine_times(times)
    s = chain.gain * np.asarray(truth(tf - chain.delay), dtype=float)
    s0 = float(s[0])
    if chain.filter == "butterworth":
        n_warm = math.ceil(WARMUP_PERIODS / (chain.cutoff * chain.step))
        v = np.concatenate([np.full(n_warm, s0), s]) + chain.noise * rng.standard_normal(n_warm + len(s))
        r = butterworth(v, chain.step, chain.order, chain.cutoff, initial=s0)[n_warm:][::OVERSAMPLE]
    else:
        v = s + chain.noise * rng.standard_normal(len(s)) if chain.noise else s
        r = v[::OVERSAMPLE]
    if chain.filter == "fir":
        m = len(chain.taps) - 1
        pre = s0 + chain.noise * rng.standard_normal(m)
        r = fir(np.concatenate([pre, r]), chain.taps, initial=s0)[m:]
    if chain.resolution:
        r = quantise(r, chain.resolution, chain.zero)
    return r


# =============================================================================================
# the rigs
# =============================================================================================
#: rig C (this module's own damper, not one of rig_truth's): clearance −2…0.8°, I+ to 7°, a 190
#: N·m preload at 7°, III+ to 16°, a stiffer IV+ to 19°, coast I− and II−; T_o 1100–1250 N·m (θ_o
#: ≈ 13°, in III+), τ_n = 2π√(J/K_III) ≈ 0.12 s
C_ELASTIC = ((-10, -1100), (-7, -150), (-2, 0), (0.8, 0), (7, 260), (7, 450), (16, 1500), (19, 2400))
C_HYSTERESIS = ((-10, 35), (-2, 35), (-2, 5.0), (7, 5.0), (7, 22), (19, 22))


def daq_rig(name: str, rng: np.random.Generator, period: float, torque_step: float) -> rt.Rig:
    """Rig ``"A"`` or ``"B"`` (:func:`rig_truth.rig` with this generator's seeds) or ``"C"``
    (J 2.2–2.8 kg·m², ζ 0.015–0.025 on III+, elastic × 0.95–1.05, T_o 1100–1250 N·m, T_f 50–80 N·m
    in I+, t_e 3–5 ms), with a pre-trigger of 40–80 ms (a whole number of ``period``) and the ramp
    time rounded to ``torque_step`` [s] (the torque's fine step)."""
    if name in ("A", "B"):
        rg = rt.rig(name, rng)
    elif name == "C":
        J, zeta, scale = (float(rng.uniform(2.2, 2.8)), float(rng.uniform(0.015, 0.025)),
                          float(rng.uniform(0.95, 1.05)))
        To, Tf, te = float(rng.uniform(1100.0, 1250.0)), float(rng.uniform(50.0, 80.0)), float(rng.uniform(0.003, 0.005))
        elastic = tuple((a * DEG, v * scale) for a, v in C_ELASTIC)
        hyst = tuple((a * DEG, float(v)) for a, v in C_HYSTERESIS)
        K = next(s.slope for s in rt.stages(elastic) if s.label == "III+")
        rg = rt.Rig("C", J, 2.0 * zeta * math.sqrt(J * K), elastic, hyst, To, Tf, te, 0.0,
                    "tests/daq_truth.py rig C, seeded variation")
    else:
        raise KeyError(name)
    pre = round(float(rng.uniform(*PRETRIGGER)) / period) * period
    te = max(1, round(rg.ramp_time / torque_step)) * torque_step
    return dataclasses.replace(rg, pretrigger=pre, ramp_time=te)


def record_times(rig: rt.Rig, period: float, length: float = RECORD_LENGTH) -> np.ndarray:
    """(k − n_pre) P, k = 0 … N − 1: t = 0 is a sample, ``length`` [s] long."""
    n_pre = round(rig.pretrigger / period)
    return (np.arange(round(length / period) + 1) - n_pre) * period


def ramp(rig: rt.Rig, t) -> np.ndarray:
    """T(t) [N·m] (vectorised :func:`rig_truth.ramp_torque`)."""
    t = np.asarray(t, dtype=float)
    frac = np.clip(t / rig.ramp_time, 0.0, 1.0)
    return rig.initial_torque + (rig.final_torque - rig.initial_torque) * frac


def case_text(rig: rt.Rig, period: float = RECORD_PERIOD) -> str:
    """:func:`rig_truth.case_text` with this generator's id and the record's sample period."""
    text = rt.case_text(rig, RECORD_LENGTH)
    text = text.replace('id = "rig-truth-', 'id = "daq-truth-').replace("Independent truth rig", "DAQ truth rig")
    return text.replace(f'sample_period = "{rt.SAMPLE_PERIOD!r} s"', f'sample_period = "{period!r} s"')


# =============================================================================================
# the 3-inertia chain rig (Saleh 2015, Fig. 5a): arm - arm spring - shaft - spline - hub - damper
# =============================================================================================
#: rig S (after cases/saleh2015-a1-3dof.toml): pre-damper ±2° (20 N·m over 4°), a 50 N·m preload at
#: ±2°, main spring 10,000 N·m/rad to ±12°, stopper beyond; hysteresis 40 N·m in the main stage only
S_ELASTIC = ((-14, -3550.3), (-12, -1805.3), (-2, -60), (-2, -10), (2, 10), (2, 60), (12, 1805.3), (14, 3550.3))
S_HYSTERESIS = ((-12, 0), (-12, 40), (-2, 40), (-2, 0), (2, 0), (2, 40), (12, 40), (12, 0))
CHAIN_RIGS = ("S",)
#: the chain rig's names of the case: inertias, couplings, load
CHAIN_NAMES = dict(arm="arm", shaft="shaft", hub="hub", arm_spring="arm_shaft", spline="spline",
                   clutch="clutch", bearing="bearing", load="excitation")


@dataclass(frozen=True)
class ChainRig:
    """A 3-inertia step-response rig as its nominal ``chain`` case describes it (SI).

    Arm J_1 [kg·m²] (carries the applied ramp torque and the vibrometer), shaft J_2, hub J_3; the
    arm spring k_12 [N·m/rad] with damping c_12 [N·m·s/rad]; the spline contact K_23 [N·m/rad],
    c_23 [N·m·s/rad] (in contact only), total free play b [rad]; the clutch damper between the hub
    and ground (``elastic``, ``hysteresis`` breakpoint lists [(θ [rad], T [N·m])]) with the bearing
    loss C_3 [N·m·s/rad] in parallel; the ramp from ``initial_torque`` to ``final_torque`` [N·m]
    over ``ramp_time`` [s] from t = 0, the record starting ``pretrigger`` [s] before it.
    """

    name: str
    arm_inertia: float
    shaft_inertia: float
    hub_inertia: float
    arm_stiffness: float
    arm_damping: float
    spline_stiffness: float
    spline_damping: float
    backlash: float
    bearing_damping: float
    elastic: tuple
    hysteresis: tuple
    initial_torque: float
    final_torque: float
    ramp_time: float
    pretrigger: float = 0.0
    source: str = ""

    @property
    def inertia(self) -> float:
        """J_1 + J_2 + J_3 [kg·m²] (the rigid reduction)."""
        return self.arm_inertia + self.shaft_inertia + self.hub_inertia

    def damper_rig(self) -> rt.Rig:
        """The clutch damper as a :class:`rig_truth.Rig` (J = ΣJ_i, C = C_3): for rig_truth's stage
        tables, static equilibrium and stiffness error on the damper's own curves."""
        return rt.Rig(self.name, self.inertia, self.bearing_damping, self.elastic, self.hysteresis,
                      self.initial_torque, self.final_torque, self.ramp_time, self.pretrigger, self.source)


@dataclass(frozen=True)
class ChainTruth:
    """What the chain rig really does beyond its nominal case: the damper's hidden mechanisms
    (:class:`rig_truth.Truth`: stage damping, extra C_3, Coulomb friction, hysteresis scale,
    stiffness error) and the true spline stiffness K_23 [N·m/rad] and free play b [rad] (None: the
    nominal)."""

    damper: rt.Truth = rt.Truth()
    spline_stiffness: float | None = None
    backlash: float | None = None


@dataclass
class ChainSimulation:
    """Noise-free truth of the chain rig at the times ``t`` [s]: the arm's θ, ω (what the vibrometer
    sees), every state (n, 6) = (θ_1, ω_1, θ_2, ω_2, θ_3, ω_3), the applied torque, the static
    initial angles (θ_1, θ_2, θ_3) [rad] and the integrator's function evaluations."""

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    states: np.ndarray
    torque: np.ndarray
    nfev: int
    initial_angles: tuple

    @property
    def theta_o(self) -> float:
        """The arm's angle at rest before the release [rad]."""
        return float(self.initial_angles[0])


def chain_rig(name: str, rng: np.random.Generator | None, period: float = RECORD_PERIOD,
              torque_step: float = RECORD_PERIOD / OVERSAMPLE) -> ChainRig:
    """Rig ``"S"`` (after cases/saleh2015-a1-3dof.toml) with seeded variation (``rng=None``: the
    nominal values, no pre-trigger).

    J_1 2.3–2.9 kg·m² (2.6), J_2 0.04–0.06 (0.05), J_3 0.015–0.025 (0.02); k_12 5e4–7e4 N·m/rad
    (6e4; the arm mode ≈ 150 Hz) with c_12 = 2 ζ_12 √(k_12 J_1 J_23/(J_1 + J_23)), ζ_12 0.015–0.025
    (0.02), J_23 = J_2 + J_3; K_23 4e5–6e5 N·m/rad (5e5; the spline mode ≈ 950 Hz) with
    c_23 = 2 ζ_23 √(K_23 J_2 J_3/(J_2 + J_3)), ζ_23 0.04–0.06 (0.05); free play b 0.3–0.5° (0.4°);
    elastic torques × 0.95–1.05; C_3 = 2 ζ √(ΣJ K_III), ζ 0.01–0.02 (0.015) on the main stage;
    T_o 1500–1750 N·m (1700; θ_3 ≈ 11.5°, in III+), T_f 15–30 N·m (20: the rest on the preload
    at 2°), t_e 2–3 ms (2 ms) rounded to ``torque_step`` [s]; pre-trigger 40–80 ms, a whole number
    of ``period`` [s].
    """
    if name != "S":
        raise KeyError(name)
    u = (lambda lo, hi, nominal: nominal) if rng is None else (lambda lo, hi, nominal: float(rng.uniform(lo, hi)))
    J1, J2, J3 = u(2.3, 2.9, 2.6), u(0.04, 0.06, 0.05), u(0.015, 0.025, 0.02)
    k12, z12 = u(5e4, 7e4, 6e4), u(0.015, 0.025, 0.02)
    K23, z23 = u(4e5, 6e5, 5e5), u(0.04, 0.06, 0.05)
    b = u(0.3, 0.5, 0.4) * DEG
    scale, zeta = u(0.95, 1.05, 1.0), u(0.01, 0.02, 0.015)
    To, Tf, te = u(1500.0, 1750.0, 1700.0), u(15.0, 30.0, 20.0), u(0.002, 0.003, 0.002)
    elastic = tuple((a * DEG, v * scale) for a, v in S_ELASTIC)
    hyst = tuple((a * DEG, float(v)) for a, v in S_HYSTERESIS)
    J23 = J2 + J3
    c12 = 2.0 * z12 * math.sqrt(k12 * J1 * J23 / (J1 + J23))
    c23 = 2.0 * z23 * math.sqrt(K23 * J2 * J3 / J23)
    K = next(s.slope for s in rt.stages(elastic) if s.label == "III+")
    C3 = 2.0 * zeta * math.sqrt((J1 + J23) * K)
    pre = 0.0 if rng is None else round(float(rng.uniform(*PRETRIGGER)) / period) * period
    te = max(1, round(te / torque_step)) * torque_step
    return ChainRig("S", J1, J2, J3, k12, c12, K23, c23, b, C3, elastic, hyst, To, Tf, te, pre,
                    "tests/daq_truth.py rig S (after cases/saleh2015-a1-3dof.toml), seeded variation")


def spline_force(delta: float, ddelta: float, stiffness: float, damping: float, backlash: float,
                 width: float = rt.PRELOAD_WIDTH) -> float:
    """Spline contact torque T_s [N·m] at the twist δ = θ_2 − θ_3 [rad] and its rate δ̇ [rad/s]::

        T_s = K_23 f(δ; e) + c_23 χ(δ) δ̇,   e = b/2,
        f(δ; e) = δ − e (δ > e), 0 (|δ| ≤ e), δ + e (δ < −e)       (Saleh 2015, Eq. 6)
        χ(δ) = ½ (1 + tanh((|δ| − e)/w))                            (in contact: the damping acts)

    f is continuous (kinks at ±e); the jump of the contact damping is regularised like a preload
    (w = :data:`rig_truth.PRELOAD_WIDTH`)."""
    e = 0.5 * backlash
    if delta > e:
        f = delta - e
    elif delta < -e:
        f = delta + e
    else:
        f = 0.0
    chi = 0.5 * (1.0 + math.tanh((abs(delta) - e) / width))
    return stiffness * f + damping * chi * ddelta


def chain_static_state(rig: ChainRig, truth: ChainTruth, torque: float) -> tuple[float, float, float]:
    """(θ_1, θ_2, θ_3) [rad] at rest under ``torque`` T [N·m] ≥ 0 after quasi-static loading from
    zero: the damper on its loading branch T_K(θ_3) + F(θ_3, 0⁺) = T (:func:`rig_truth.static_equilibrium`),
    the spline closed on the drive side δ = e + T/K_23, the arm spring twisted by T/k_12."""
    theta3 = rt.static_equilibrium(rig.damper_rig(), truth.damper, torque)
    K23 = truth.spline_stiffness or rig.spline_stiffness
    b = rig.backlash if truth.backlash is None else truth.backlash
    theta2 = theta3 + 0.5 * b + torque / K23
    return theta2 + torque / rig.arm_stiffness, theta2, theta3


def chain_matrices(rig: ChainRig, truth: ChainTruth, theta_hub: float):
    """(M, K, C) [kg·m²], [N·m/rad], [N·m·s/rad] of the chain linearised with the spline in contact
    and the damper in the stage holding θ_3 = ``theta_hub`` (slope K_D, friction off)::

        M = diag(J_1, J_2, J_3)
        K = [[k_12, −k_12, 0], [−k_12, k_12 + K_23, −K_23], [0, −K_23, K_23 + K_D]]
        C = [[c_12, −c_12, 0], [−c_12, c_12 + c_23, −c_23], [0, −c_23, c_23 + C_3 + ΔC + c_s K_D]]

    so that M θ̈ + C θ̇ + K θ = (forcing) about the operating point; the free response's angular
    frequencies of the undamped chain are √eig(M⁻¹K) [rad/s]."""
    d = truth.damper
    K_D = rt.Curve(rt.truth_elastic(rig.damper_rig(), d), extend=True).slope(theta_hub)
    K23 = truth.spline_stiffness or rig.spline_stiffness
    k12, c12, c23 = rig.arm_stiffness, rig.arm_damping, rig.spline_damping
    M = np.diag([rig.arm_inertia, rig.shaft_inertia, rig.hub_inertia])
    K = np.array([[k12, -k12, 0.0], [-k12, k12 + K23, -K23], [0.0, -K23, K23 + K_D]])
    c3 = rig.bearing_damping + d.extra_damping + d.stage_damping * K_D
    C = np.array([[c12, -c12, 0.0], [-c12, c12 + c23, -c23], [0.0, -c23, c23 + c3]])
    return M, K, C


def simulate_chain(rig: ChainRig, truth: ChainTruth, t: np.ndarray, velocity_scale: float = rt.VELOCITY_SCALE,
                   rtol: float = rt.RTOL, atol=rt.ATOL, width: float = rt.PRELOAD_WIDTH) -> ChainSimulation:
    """Integrate the chain rig's truth at the times ``t`` [s] (sorted; the first is the start, at
    rest in :func:`chain_static_state` under T_o) by ``solve_ivp`` (LSODA), split at the ramp's
    corners. Equations of motion (SI; θ_i [rad], T [N·m], J_i [kg·m²])::

        J_1 θ̈_1 = T(t) − T_12
        J_2 θ̈_2 = T_12 − T_s
        J_3 θ̈_3 = T_s − T_D(θ_3, θ̇_3)
        T_12 = k_12 (θ_1 − θ_2) + c_12 (θ̇_1 − θ̇_2)                   (arm spring K12, C12)
        T_s  = :func:`spline_force` (θ_2 − θ_3, θ̇_2 − θ̇_3)             (spline, Saleh 2015 Eq. 6)
        T_D  = T_K(θ_3) + (C_3 + ΔC + c_s K_D(θ_3)) θ̇_3 + F(θ_3) tanh(θ̇_3/v_s)
        F    = k_h H(θ_3) + T_c                                       (Krak 2016, Eq. 15; Saleh 2015,
                                                                       Eqs. 2–5, 11–12)

    with rig_truth's curves and regularisation: T_K piecewise linear with the preload jumps as
    smooth steps of width w, K_D its slope (0 in a preload step), H held beyond its ends, the
    dry friction Ψ = tanh(θ̇/v_s), v_s = :data:`rig_truth.VELOCITY_SCALE`. The hidden mechanisms
    of ``truth.damper`` act on T_D as in :func:`rig_truth.simulate`; the spline's K_23 and b are
    ``truth``'s when given."""
    t = np.asarray(t, dtype=float)
    d = truth.damper
    drig = rig.damper_rig()
    elastic = rt.Curve(rt.truth_elastic(drig, d), extend=True, width=width)
    hyst = rt.Curve(rig.hysteresis, extend=False, width=width)
    J1, J2, J3 = rig.arm_inertia, rig.shaft_inertia, rig.hub_inertia
    k12, c12 = rig.arm_stiffness, rig.arm_damping
    K23 = truth.spline_stiffness or rig.spline_stiffness
    c23 = rig.spline_damping
    b = rig.backlash if truth.backlash is None else truth.backlash
    C3 = rig.bearing_damping + d.extra_damping
    c_s, k_h, T_c = d.stage_damping, d.hysteresis_scale, d.coulomb_torque
    v_s = float(velocity_scale)
    tanh = math.tanh
    drg = rt.Rig(rig.name, rig.inertia, 0.0, (), (), rig.initial_torque, rig.final_torque, rig.ramp_time)

    def rhs(tt, y):
        th1, om1, th2, om2, th3, om3 = y
        t12 = k12 * (th1 - th2) + c12 * (om1 - om2)
        ts = spline_force(th2 - th3, om2 - om3, K23, c23, b, width)
        td = (elastic(th3) + (C3 + c_s * elastic.slope(th3)) * om3
              + (k_h * hyst(th3) + T_c) * tanh(om3 / v_s))
        return (om1, (rt.ramp_torque(drg, tt) - t12) / J1, om2, (t12 - ts) / J2, om3, (ts - td) / J3)

    static = chain_static_state(rig, truth, rig.initial_torque)
    y = np.array([static[0], 0.0, static[1], 0.0, static[2], 0.0])
    atol_v = list(atol) * 3
    corners = sorted({c for c in (0.0, rig.ramp_time) if t[0] < c < t[-1]})
    bounds = [float(t[0])] + corners + [float(t[-1])]
    out = np.empty((len(t), 6))
    nfev = 0
    for a, bb in zip(bounds[:-1], bounds[1:]):
        sel = np.nonzero((t >= a) & ((t < bb) | (bb == bounds[-1])))[0]
        at_end = len(sel) > 0 and t[sel[-1]] == bb
        t_eval = t[sel] if at_end else np.append(t[sel], bb)
        sol = solve_ivp(rhs, (a, bb), y, method="LSODA", t_eval=t_eval, rtol=rtol, atol=atol_v, first_step=1e-7)
        if sol.status != 0:
            raise RuntimeError(f"LSODA failed: {sol.message}")
        out[sel] = sol.y.T[: len(sel)]
        nfev += sol.nfev
        y = sol.y[:, -1]
    torque = np.array([rt.ramp_torque(drg, tt) for tt in t])
    return ChainSimulation(t, out[:, 0], out[:, 1], out, torque, nfev, static)


def chain_energy(rig: ChainRig, truth: ChainTruth, states: np.ndarray, width: float = rt.PRELOAD_WIDTH) -> np.ndarray:
    """Mechanical energy E [J] of the chain at each state (n, 6): ½ Σ J_i θ̇_i² + ½ k_12 (θ_1 − θ_2)²
    + ½ K_23 f(θ_2 − θ_3; e)² + V_D(θ_3), V_D = ∫_0^θ_3 T_K dθ the damper's elastic potential (the
    smooth preload step ½ΔT(1 + tanh((θ − θ_p)/w)) integrates to ½ΔT (θ − θ_p + w ln cosh((θ − θ_p)/w)),
    the linear pieces exactly). For the undamped, frictionless chain dE/dt = T(t) θ̇_1."""
    s = np.asarray(states, dtype=float)
    elastic = rt.Curve(rt.truth_elastic(rig.damper_rig(), truth.damper), extend=True, width=width)
    K23 = truth.spline_stiffness or rig.spline_stiffness
    e = 0.5 * (rig.backlash if truth.backlash is None else truth.backlash)
    kin = 0.5 * (rig.arm_inertia * s[:, 1] ** 2 + rig.shaft_inertia * s[:, 3] ** 2 + rig.hub_inertia * s[:, 5] ** 2)
    dl = s[:, 2] - s[:, 4]
    f = np.where(dl > e, dl - e, np.where(dl < -e, dl + e, 0.0))
    return kin + 0.5 * rig.arm_stiffness * (s[:, 0] - s[:, 2]) ** 2 + 0.5 * K23 * f ** 2 + _curve_potential(elastic, s[:, 4])


def _curve_potential(curve: rt.Curve, theta) -> np.ndarray:
    """∫_0^θ of a :class:`rig_truth.Curve` [value·rad], exact for its linear pieces and smooth steps."""
    th = np.atleast_1d(np.asarray(theta, dtype=float))

    def lin(x):  # ∫_0^x of the continuous piecewise-linear part
        xs = [-math.inf] + list(curve.xs) + [math.inf]
        total = 0.0
        lo, hi, sign = (0.0, x, 1.0) if x >= 0 else (x, 0.0, -1.0)
        for k, (a, b) in enumerate(zip(xs[:-1], xs[1:])):
            u, v = max(a, lo), min(b, hi)
            if v > u:
                total += curve.intercepts[k] * (v - u) + 0.5 * curve.slopes[k] * (v * v - u * u)
        return sign * total

    def logcosh(z):
        z = abs(z)
        return z + math.log1p(math.exp(-2.0 * z)) - math.log(2.0)

    out = np.empty(len(th))
    w = curve.width
    for i, x in enumerate(th):
        v = lin(float(x))
        for a, h in curve.jumps:
            v += 0.5 * h * ((x - a) + w * logcosh((x - a) / w) - (0.0 - a) - w * logcosh((0.0 - a) / w))
        out[i] = v
    return out


def chain_case_text(rig: ChainRig, period: float = RECORD_PERIOD, length: float = RECORD_LENGTH) -> str:
    """The nominal ``chain`` case (TOML; the layout of cases/saleh2015-a1-3dof.toml): the three
    free inertias and ground, the arm spring, the spline contact, the clutch damper (SI curves,
    exact reprs) and the bearing loss in parallel, the ramp on the arm; at rest under T_o with the
    spline closed on the drive side; the record's sample period."""
    n = CHAIN_NAMES
    el = ", ".join(f"[{a!r}, {v!r}]" for a, v in rig.elastic)
    hy = ", ".join(f"[{a!r}, {v!r}]" for a, v in rig.hysteresis)
    return f'''[case]
id = "daq-truth-chain-{rig.name.lower()}"
title = "DAQ truth 3-inertia chain rig {rig.name}"
model = "chain"
source = "{rig.source}"

[[inertias]]
name = "{n['arm']}"
J = "{rig.arm_inertia!r} kg*m^2"

[[inertias]]
name = "{n['shaft']}"
J = "{rig.shaft_inertia!r} kg*m^2"

[[inertias]]
name = "{n['hub']}"
J = "{rig.hub_inertia!r} kg*m^2"

[[inertias]]
name = "ground"
kind = "ground"

[[couplings]]
name = "{n['arm_spring']}"
type = "spring"
a = "{n['arm']}"
b = "{n['shaft']}"
stiffness = "{rig.arm_stiffness!r} N*m/rad"
damping = "{rig.arm_damping!r} N*m*s/rad"

[[couplings]]
name = "{n['spline']}"
type = "contact"
a = "{n['shaft']}"
b = "{n['hub']}"
stiffness = "{rig.spline_stiffness!r} N*m/rad"
damping = "{rig.spline_damping!r} N*m*s/rad"
backlash = "{rig.backlash!r} rad"

[[couplings]]
name = "{n['clutch']}"
type = "clutch-damper"
a = "{n['hub']}"
b = "ground"
[couplings.damper]
elastic = [{el}]
hysteresis = [{hy}]

[[couplings]]
name = "{n['bearing']}"
type = "viscous"
a = "{n['hub']}"
b = "ground"
damping = "{rig.bearing_damping!r} N*m*s/rad"

[[loads]]
name = "{n['load']}"
type = "ramp"
inertia = "{n['arm']}"
initial_torque = "{rig.initial_torque!r} N*m"
final_torque = "{rig.final_torque!r} N*m"
ramp_time = "{rig.ramp_time!r} s"

[initial]
state = "static"
backlash_side = "drive"

[simulation]
duration = "{length - rig.pretrigger!r} s"
sample_period = "{period!r} s"
'''


def chain_reference(rig: ChainRig) -> tuple[float, float]:
    """(K_o [N·m/rad], ω_o [rad/s]) of the rigid reduction: the nominal damper stage holding θ_3 at
    rest under T_o, ω_o = √(K_o/ΣJ) (the diagnosis' reference stage)."""
    drig = rig.damper_rig()
    theta3 = rt.static_equilibrium(drig, rt.Truth(), rig.initial_torque)
    K = rt.stage_at(rig.elastic, theta3).slope
    return K, math.sqrt(K / rig.inertia)


CHAIN_VOCABULARY = ("spline_compliance", "stage_damping", "coulomb_friction", "viscous_damping",
                    "hysteresis_level")


def chain_magnitudes(mechanisms, rig: ChainRig, rng: np.random.Generator) -> tuple[ChainTruth, dict]:
    """The hidden truth of a chain scenario and its parameters (JSON names of docs/diagnosis.md).

    * ``spline_compliance``: a softer spline, K_23 × 0.2–0.5 (a worn spline), the free play kept
      (``spline_stiffness`` [N·m/rad], ``spline_backlash`` [rad] = the nominal b);
    * ``stage_damping``: β = c_s ω_o ∈ [0.03, 0.06] (ω_o of :func:`chain_reference`);
    * ``coulomb_friction``: T_c ∈ [5, 15] N·m (H of the main stage is 40 N·m);
    * ``viscous_damping``: ΔC_3 = Δζ · 2√(ΣJ K_o), Δζ ∈ [0.01, 0.02]; ``damping`` the total C_3;
    * ``hysteresis_level``: k_h ∈ [0.4, 0.6] or [1.5, 2.0].
    """
    K, w = chain_reference(rig)
    kw, params, spline = {}, {}, {}
    for m in mechanisms:
        if m == "spline_compliance":
            k = float(rng.uniform(0.2, 0.5)) * rig.spline_stiffness
            spline["spline_stiffness"] = k
            params[m] = {"spline_stiffness": k, "spline_backlash": rig.backlash}
        elif m == "stage_damping":
            c_s = float(rng.uniform(0.03, 0.06)) / w
            kw["stage_damping"] = c_s
            params[m] = {"stage_damping": c_s}
        elif m == "coulomb_friction":
            Tc = float(rng.uniform(5.0, 15.0))
            kw["coulomb_torque"] = Tc
            params[m] = {"coulomb_torque": Tc}
        elif m == "viscous_damping":
            dC = float(rng.uniform(0.01, 0.02)) * 2.0 * math.sqrt(rig.inertia * K)
            kw["extra_damping"] = dC
            params[m] = {"damping": rig.bearing_damping + dC}
        elif m == "hysteresis_level":
            kh = float(rng.uniform(0.4, 0.6)) if rng.random() < 0.5 else float(rng.uniform(1.5, 2.0))
            kw["hysteresis_scale"] = kh
            params[m] = {"hysteresis_scale": kh}
        else:
            raise KeyError(m)
    return ChainTruth(damper=rt.Truth(**kw), **spline), params


# =============================================================================================
# records and sidecars
# =============================================================================================
@dataclass
class Record:
    """One record as written: ``channels`` {name: (times [s], SI values)}, their chains, the
    vibrometer geometry (for ``u_dot``), the file format and the sidecar mode."""

    stem: str
    fmt: str
    channels: dict
    chains: dict
    geometry: Geometry | None = None
    sidecar: str = "truth"
    info: dict = field(default_factory=dict)


def _q(value: float, unit: str) -> str:
    return f'"{float(value)!r} {unit}"'


def sidecar_text(rec: Record) -> str | None:
    """The ``RUN.meta.toml`` of a record (None for ``sidecar = "none"``).

    Modes: ``truth`` (every chain as it was), ``no_noise`` (the same without the ``noise`` keys),
    ``gain_uncertainty`` (the truth, except the torque's ``gain = 1.0`` and
    ``gain_uncertainty = 0.05``: a hidden calibration error within a stated uncertainty).
    """
    if rec.sidecar == "none":
        return None
    lines = [f"# acquisition chain of {rec.stem}.{rec.fmt} (tests/daq_truth.py, sidecar mode {rec.sidecar})"]
    for name, ch in rec.chains.items():
        lines += ["", f"[measurement.{name}]", f'filter = "{ch.filter}"']
        if ch.filter == "butterworth":
            lines += [f"order = {int(ch.order)}", f"cutoff = {_q(ch.cutoff, 'Hz')}"]
        elif ch.filter == "fir":
            lines.append("taps = [" + ", ".join(repr(float(b)) for b in ch.taps) + "]")
        lines.append(f"delay = {_q(ch.delay * 1e3, 'ms')}")
        if ch.noise and rec.sidecar != "no_noise":
            lines.append(f"noise = {_q(ch.noise, UNITS[name])}")
        if ch.resolution:
            lines.append(f"resolution = {_q(ch.resolution, UNITS[name])}")
        if name == "torque":
            if rec.sidecar == "gain_uncertainty":
                lines += ["gain = 1.0", "gain_uncertainty = 0.05"]
            else:
                lines += [f"gain = {float(ch.gain)!r}", "gain_uncertainty = 0.0"]
    if rec.geometry is not None:
        g = rec.geometry
        lines += ["", "[measurement.vibrometer]", f"laser_radius = {_q(g.laser_radius, 'm')}",
                  f"initial_arm_angle = {_q(g.initial_arm_angle / DEG, 'deg')}",
                  f"final_arm_angle = {_q(g.final_arm_angle / DEG, 'deg')}"]
    return "\n".join(lines) + "\n"


def sidecar_path(path: Path) -> Path:
    """RUN.meta.toml next to RUN.csv / RUN.mf4 / RUN.tdms."""
    path = Path(path)
    return path.with_name(path.stem + ".meta.toml")


def write_record(rec: Record, directory: Path) -> Path:
    """Write the record (CSV, MF4 or TDMS, units in the header/metadata; ``u_dot`` in mm/s) and its
    sidecar; the record's path."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{rec.stem}.{rec.fmt}"
    chans = {n: (np.asarray(t, dtype=float), np.asarray(v, dtype=float) / FILE_FACTOR[n])
             for n, (t, v) in rec.channels.items()}
    if rec.fmt == "csv":
        bases = {len(t) for t, _ in chans.values()}
        first = next(iter(chans.values()))[0]
        if len(bases) != 1 or any(not np.array_equal(t, first) for t, _ in chans.values()):
            raise ValueError("a CSV record needs every channel on one time base")
        cols = {"t [s]": first}
        cols.update({f"{n} [{FILE_UNITS[n]}]": v for n, (_, v) in chans.items()})
        pd.DataFrame(cols).to_csv(path, index=False)
    elif rec.fmt == "mf4":
        import asammdf

        mdf = asammdf.MDF(version="4.10")
        groups: list = []  # one channel group per time base: [(times, [signals])]
        for n, (t, v) in chans.items():
            grp = next((g for g in groups if len(g[0]) == len(t) and np.array_equal(g[0], t)), None)
            if grp is None:
                grp = (t, [])
                groups.append(grp)
            grp[1].append(asammdf.Signal(samples=v, timestamps=t, unit=FILE_UNITS[n], name=n))
        for _, sigs in groups:
            mdf.append(sigs)
        mdf.save(path, overwrite=True)
        mdf.close()
    elif rec.fmt == "tdms":
        import nptdms

        objs = [nptdms.RootObject(properties={"name": rec.stem}), nptdms.GroupObject("Rig")]
        for n, (t, v) in chans.items():
            props = {"unit_string": FILE_UNITS[n], "wf_start_offset": float(t[0]),
                     "wf_increment": float(t[1] - t[0]), "wf_xunit_string": "s", "wf_samples": len(v)}
            objs.append(nptdms.ChannelObject("Rig", n, v, properties=props))
        with nptdms.TdmsWriter(path) as writer:
            writer.write_segment(objs)
    else:
        raise ValueError(f"unknown format {rec.fmt!r}")
    text = sidecar_text(rec)
    side = sidecar_path(path)
    if text is not None:
        side.write_text(text)
    elif side.exists():
        side.unlink()
    return path


# =============================================================================================
# scenarios
# =============================================================================================
@dataclass(frozen=True)
class Scenario:
    """A DAQ scenario: rig, hidden mechanisms (rig_truth's vocabulary), a hidden torque gain, the
    motion sensor and its chain, the file format, the sidecar mode and the number of load levels.

    ``sensor`` ``"omega"`` (processed vibrometer velocity), ``"u_dot"`` (raw vibrometer, mm/s) or
    ``"encoder"`` (quantised θ only); ``filter`` of the motion and torque channels
    (``"butterworth"`` at ``cutoff`` [Hz], default fs/2.56 of each channel's rate, or ``"fir"``);
    ``period`` the motion channel's sample period [s]; ``torque_rate`` the torque's period as a
    multiple of it (2: half rate; MF4 and TDMS only); ``delay`` of the motion channel [s];
    ``sidecar`` ``truth``, ``none``, ``no_noise`` or ``gain_uncertainty``; ``loads`` 1 or 2 (two
    records at two load levels, diagnosed together). ``group``: ``none``, ``single``, ``gain``,
    ``sensor``, ``format``, ``multi``.
    """

    name: str
    group: str
    rig: str
    mechanisms: tuple = ()
    torque_gain: float = 1.0
    sensor: str = "omega"
    filter: str = "butterworth"
    cutoff: float | None = None
    order: int = 4
    period: float = RECORD_PERIOD
    torque_rate: int = 1
    delay: float = 0.0
    fmt: str = "csv"
    sidecar: str = "truth"
    loads: int = 1
    seed: int = 0
    replicate: int = 0

    def build(self, directory: Path) -> dict:
        """Write the records into ``directory``; ``{"files", "case_text", "truth"}``
        (:func:`make`)."""
        return make(self, directory)


def _chain(scn: Scenario, period: float, noise: float, gain: float = 1.0, delay: float = 0.0) -> Chain:
    if scn.filter == "butterworth":
        fc = scn.cutoff if scn.cutoff is not None else 1.0 / (period * CUTOFF_RATIO)
        return Chain(period=period, filter="butterworth", order=scn.order, cutoff=fc, noise=noise,
                     gain=gain, delay=delay)
    if scn.filter == "fir":
        return Chain(period=period, filter="fir", taps=fir_lowpass(), noise=noise, gain=gain, delay=delay)
    return Chain(period=period, noise=noise, gain=gain, delay=delay)


def make(scn: Scenario, directory: Path) -> dict:
    """Build and write a scenario's records.

    Returns ``files`` (record paths, in diagnosis order: the last is held out by the diagnosis),
    ``case_text`` (the nominal case of the first load level) and ``truth``: per hidden mechanism
    its parameters by the JSON keys of docs/diagnosis.md (``{"stage_damping": {"stage_damping":
    c_s}}``, ``{"stiffness_error": {"stiffness_scale": f, "stage": "III+"}}``), ``causes`` (sorted
    names), ``nuisance`` (``{"torque_gain": g}`` when g ≠ 1), ``rig``, and per record its
    pre-trigger, chains (σ before and after the filter) and vibrometer geometry. A chain rig
    (:data:`CHAIN_RIGS`) is simulated by :func:`simulate_chain` and gets :func:`chain_case_text`.
    """
    directory = Path(directory)
    rng = np.random.default_rng(scn.seed)
    P = scn.period
    PT = P * scn.torque_rate
    if scn.rig in CHAIN_RIGS:  # the 3-inertia chain rig: its own equations (simulate_chain)
        base = chain_rig(scn.rig, rng, P, PT / OVERSAMPLE)
        truth, params = chain_magnitudes(scn.mechanisms, base, rng)
        simulate, text = simulate_chain, chain_case_text(base, P)
    else:
        base = daq_rig(scn.rig, rng, P, PT / OVERSAMPLE)
        truth, params = rt._magnitudes(rt.Scenario(name=scn.name, group="single", rig=scn.rig,
                                                   mechanisms=tuple(scn.mechanisms)), base, rng)
        simulate, text = rt.simulate, case_text(base, P)
    rigs = [base]
    if scn.loads == 2:
        rigs.append(dataclasses.replace(base, initial_torque=base.initial_torque * float(rng.uniform(0.78, 0.88)),
                                        final_torque=base.final_torque * float(rng.uniform(0.8, 1.2))))
    files, records = [], []
    for i, rg in enumerate(rigs):
        t = record_times(rg, P)
        sims: dict = {}

        def sim_at(times, rg=rg, sims=sims):
            key = (float(times[0]), float(times[1] - times[0]), len(times))
            if key not in sims:
                sims[key] = simulate(rg, truth, times)
            return sims[key]

        ref = sim_at(fine_times(t))
        w_max = float(np.max(np.abs(ref.omega)))
        frac = float(rng.uniform(0.004, 0.01))
        chains, channels, geometry = {}, {}, None
        if scn.sensor == "omega":
            probe = _chain(scn, P, 1.0, delay=scn.delay)
            ch = dataclasses.replace(probe, noise=frac * w_max / math.sqrt(probe.noise_gain()))
            chains["omega"] = ch
            channels["omega"] = (t, acquire(ch, t, lambda tt: sim_at(tt).omega, rng))
        elif scn.sensor == "u_dot":
            g = Geometry(float(rng.uniform(0.35, 0.55)), float(rng.uniform(10.0, 16.0)) * DEG, 0.0,
                         float(ref.theta[-1]))
            g = dataclasses.replace(g, final_arm_angle=g.initial_arm_angle - (ref.theta_o - g.final_angle))
            geometry = g

            def udot(tt, g=g):
                s = sim_at(tt)
                return u_dot_from_motion(s.theta, s.omega, g)

            u_max = float(np.max(np.abs(u_dot_from_motion(ref.theta, ref.omega, g))))
            probe = _chain(scn, P, 1.0, delay=scn.delay)
            ch = dataclasses.replace(probe, noise=frac * u_max / math.sqrt(probe.noise_gain()))
            chains["u_dot"] = ch
            channels["u_dot"] = (t, acquire(ch, t, udot, rng))
        elif scn.sensor == "encoder":
            zero = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 0.6)) * DEG
            ch = Chain(period=P, resolution=ENCODER_STEP, zero=zero)
            chains["theta"] = ch
            channels["theta"] = (t, acquire(ch, t, lambda tt: sim_at(tt).theta, rng))
        else:
            raise ValueError(f"unknown sensor {scn.sensor!r}")
        tT = t[:: scn.torque_rate]
        tch = _chain(scn, PT, LOADCELL_NOISE * rg.initial_torque, gain=scn.torque_gain)
        chains["torque"] = tch
        channels["torque"] = (tT, acquire(tch, tT, lambda tt, rg=rg: ramp(rg, tt), rng))
        stem = "run" if scn.loads == 1 else f"load{i + 1}"
        rec = Record(stem, scn.fmt, channels, chains, geometry, scn.sidecar)
        files.append(write_record(rec, directory))
        records.append({
            "file": files[-1].name, "pretrigger": rg.pretrigger, "initial_torque": rg.initial_torque,
            "final_torque": rg.final_torque, "ramp_time": rg.ramp_time, "theta_o": ref.theta_o,
            "noise_fraction": frac, "sidecar": scn.sidecar,
            "chains": {n: {"filter": c.filter, "order": c.order if c.filter == "butterworth" else None,
                           "cutoff": c.cutoff if c.filter == "butterworth" else None, "taps": list(c.taps),
                           "delay": c.delay, "period": c.period, "noise": c.noise, "noise_recorded": c.recorded_noise(),
                           "resolution": c.resolution, "zero": c.zero, "gain": c.gain} for n, c in chains.items()},
            "geometry": dataclasses.asdict(geometry) if geometry else None})
    out = dict(params)
    out.update(causes=sorted(scn.mechanisms), rig=base.name, records=records,
               nuisance={"torque_gain": scn.torque_gain} if scn.torque_gain != 1.0 else {})
    return {"files": files, "case_text": text, "truth": out}


def _seed(name: str) -> int:
    return zlib.crc32(("daq-truth:" + name).encode()) % (2 ** 31)


def scenarios(kind: str = "full") -> list[Scenario]:
    """The DAQ scenario catalogue; ``kind`` ``"full"`` (2 seeds per family, plus families only in
    the full set) or ``"quick"`` (one seed of the main families, 18 scenarios).

    Families: null records through the chain (Butterworth-filtered ω and torque with 0.2 % load-cell
    noise) with a truthful sidecar and without one (and, full only, a sidecar without noise
    levels); each single mechanism of the vocabulary through the chain (stage_damping on C,
    viscous_damping on B, coulomb_friction on A, hysteresis_level on C, stiffness_error on B;
    full only: coulomb_friction on C without a sidecar); the torque gain nuisance (g = 1.03, and
    0.97 for the second seed; the sidecar tells ``gain_uncertainty = 0.05`` but not the error)
    alone (A) and with stage_damping (B); a 10 kHz record low-passed at 1 kHz (B none; full: A
    stage_damping); an FIR-decimated record (C none; full: A hysteresis_level); raw vibrometer
    u̇ in mm/s (A none; full: C stiffness_error); MF4 with the torque at half rate (B
    stage_damping); TDMS with the torque at half rate and a 0.5-ms velocity delay (A none); two
    load levels of rig C with stage_damping, raw u̇ with a geometry per record; an angle encoder
    (B none; full: C hysteresis_level); the 3-inertia chain rig S (:func:`simulate_chain`, a
    ``chain`` case, ω of the arm and the torque through the Butterworth chain with a truthful
    sidecar): none, spline_compliance (quick: one of each; full: two), stage_damping (full, two)
    and coulomb_friction (full, one).
    """
    if kind not in ("full", "quick"):
        raise ValueError("kind must be 'full' or 'quick'")
    out: list[Scenario] = []

    def add(family, group, rig_name, n_full=2, quick=True, gains=None, **kw):
        if kind == "quick" and not quick:
            return
        n = 1 if kind == "quick" else n_full
        for k in range(n):
            name = f"{rig_name}/{family}/{k}"
            extra = dict(kw)
            if gains is not None:
                extra["torque_gain"] = gains[k % len(gains)]
            out.append(Scenario(name=name, group=group, rig=rig_name, seed=_seed(name), replicate=k, **extra))

    add("none/sidecar", "none", "C")
    add("none/no_sidecar", "none", "B", sidecar="none")
    add("none/no_noise_keys", "none", "A", 1, quick=False, sidecar="no_noise")
    for m, r in (("stage_damping", "C"), ("viscous_damping", "B"), ("coulomb_friction", "A"),
                 ("hysteresis_level", "C"), ("stiffness_error", "B")):
        add(m, "single", r, mechanisms=(m,))
    add("coulomb_friction/no_sidecar", "single", "C", 1, quick=False, mechanisms=("coulomb_friction",),
        sidecar="none")
    add("torque_gain", "gain", "A", gains=(1.03, 0.97), sidecar="gain_uncertainty")
    add("stage_damping+torque_gain", "gain", "B", gains=(1.03, 0.97), sidecar="gain_uncertainty",
        mechanisms=("stage_damping",))
    add("10kHz/none", "sensor", "B", period=1e-4, cutoff=1000.0)
    add("10kHz/stage_damping", "single", "A", 1, quick=False, period=1e-4, cutoff=1000.0,
        mechanisms=("stage_damping",))
    add("fir/none", "sensor", "C", filter="fir")
    add("fir/hysteresis_level", "single", "A", 1, quick=False, filter="fir", mechanisms=("hysteresis_level",))
    add("u_dot/none", "sensor", "A", sensor="u_dot")
    add("u_dot/stiffness_error", "single", "C", 1, quick=False, sensor="u_dot", mechanisms=("stiffness_error",))
    add("mf4/stage_damping", "format", "B", fmt="mf4", torque_rate=2, mechanisms=("stage_damping",))
    add("tdms/none", "format", "A", fmt="tdms", torque_rate=2, delay=0.5e-3)
    add("two_loads/stage_damping", "multi", "C", loads=2, sensor="u_dot", mechanisms=("stage_damping",))
    add("encoder/none", "sensor", "B", sensor="encoder")
    add("encoder/hysteresis_level", "single", "C", 1, quick=False, sensor="encoder",
        mechanisms=("hysteresis_level",))
    # the 3-inertia chain rig S (arm - spring - shaft - spline - hub - clutch damper, simulate_chain)
    add("chain/none", "none", "S")
    add("chain/spline_compliance", "single", "S", mechanisms=("spline_compliance",))
    add("chain/stage_damping", "single", "S", quick=False, mechanisms=("stage_damping",))
    add("chain/coulomb_friction", "single", "S", 1, quick=False, mechanisms=("coulomb_friction",))
    return out
