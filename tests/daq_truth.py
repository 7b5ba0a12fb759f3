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

References
----------
Krak, M. et al. (2016), step-response experiment of a clutch damper (Section 4; Eqs. 11–12, the
laser vibrometer geometry).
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
from scipy.integrate import quad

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
    pre-trigger, chains (σ before and after the filter) and vibrometer geometry.
    """
    directory = Path(directory)
    rng = np.random.default_rng(scn.seed)
    P = scn.period
    PT = P * scn.torque_rate
    base = daq_rig(scn.rig, rng, P, PT / OVERSAMPLE)
    truth, params = rt._magnitudes(rt.Scenario(name=scn.name, group="single", rig=scn.rig,
                                               mechanisms=tuple(scn.mechanisms)), base, rng)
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
                sims[key] = rt.simulate(rg, truth, times)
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
    return {"files": files, "case_text": case_text(base, P), "truth": out}


def _seed(name: str) -> int:
    return zlib.crc32(("daq-truth:" + name).encode()) % (2 ** 31)


def scenarios(kind: str = "full") -> list[Scenario]:
    """The DAQ scenario catalogue; ``kind`` ``"full"`` (2 seeds per family, plus families only in
    the full set) or ``"quick"`` (one seed of the main families, 16 scenarios).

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
    (B none; full: C hysteresis_level).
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
    return out
