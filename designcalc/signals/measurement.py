"""A measured run and the signal arithmetic of measured records (no file access).

* :class:`Measurement`: one run on a uniform time base, all SI, with the record of what was
  measured, what was derived and what was repaired (the files layer reads and checks CSV files
  into it: :func:`designcalc.files.measured.read_measured`);
* :class:`VibrometerGeometry`, :func:`vibrometer_angle`, :func:`vibrometer_to_motion`: the laser
  vibrometer's geometry (Krak 2016, Fig. 4 and Eqs. 11–12);
* :func:`cumulative_trapezoid`, :func:`difference_noise`: integration and the white-noise level of
  a sampled signal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class VibrometerGeometry:
    """Rig geometry of the laser-vibrometer measurement (Krak 2016, Fig. 4 and Eqs. 11–12).

    Parameters
    ----------
    laser_radius : float
        L_uo, distance from the shaft axis to the laser point before the excitation [m], > 0.
    initial_arm_angle : float
        φ_o, arm angle to the x-axis before the excitation (digital level) [rad].
    final_arm_angle : float
        φ_f, arm angle after the response has settled [rad].
    final_angle : float
        θ_f, damper angle at the end, from the static balance of T_f [rad].
    """

    laser_radius: float
    initial_arm_angle: float
    final_arm_angle: float
    final_angle: float

    def __post_init__(self):
        if not (math.isfinite(self.laser_radius) and self.laser_radius > 0):
            raise InputError("vibrometer.laser_radius", self.laser_radius, "must be a length > 0 m")
        for name in ("initial_arm_angle", "final_arm_angle", "final_angle"):
            if not math.isfinite(getattr(self, name)):
                raise InputError(f"vibrometer.{name}", getattr(self, name), "must be a finite angle")


def vibrometer_angle(u: np.ndarray, geometry: VibrometerGeometry) -> np.ndarray:
    """Damper angle θ(t) [rad] from the vibrometer displacement u(t) [m] (Krak 2016, Eqs. 11–12).

        L_u = [L_uo² + (u_o − u)² − 2 L_uo (u_o − u) sin φ_o]^½          (Eq. 11)
        θ = θ_f + φ_o − φ_f − asin((u_o − u) cos φ_o / L_u)                (Eq. 12)

    with u_o = L_uo sin φ_o. ``u`` is the position of the laser point along the beam with
    u(0) = u_o (the integration constant that makes θ(0) = θ_f + φ_o − φ_f, the rotation measured
    by the digital level; checked against the rigid-arm geometry in the tests). Valid while the
    laser point stays on the block, |θ − θ(0)| well below π/2.
    """
    L, phi_o = geometry.laser_radius, geometry.initial_arm_angle
    u_o = L * math.sin(phi_o)
    s = u_o - np.asarray(u, dtype=float)
    L_u = np.sqrt(L ** 2 + s ** 2 - 2.0 * L * s * math.sin(phi_o))  # Eq. (11), Krak 2016
    return (geometry.final_angle + phi_o - geometry.final_arm_angle
            - np.arcsin(s * math.cos(phi_o) / L_u))  # Eq. (12), Krak 2016


def vibrometer_to_motion(t: np.ndarray, u_dot: np.ndarray, geometry: VibrometerGeometry):
    """(θ [rad], θ̇ [rad/s]) from the raw vibrometer velocity u̇ [m/s] (Krak 2016, Eqs. 11–12).

    u = u_o + ∫u̇ dt (trapezoidal); θ from :func:`vibrometer_angle`; θ̇ = (dθ/du) u̇ with dθ/du by a
    central difference of the exact geometry (so θ̇ keeps the vibrometer's white noise and does not
    inherit the integration drift).
    """
    u_o = geometry.laser_radius * math.sin(geometry.initial_arm_angle)
    u = u_o + cumulative_trapezoid(u_dot, t)
    theta = vibrometer_angle(u, geometry)
    du = 1e-7 * geometry.laser_radius
    dtheta_du = (vibrometer_angle(u + du, geometry) - vibrometer_angle(u - du, geometry)) / (2 * du)
    return theta, dtheta_du * u_dot


def cumulative_trapezoid(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """∫_{t0}^{t} y dt by the trapezoidal rule, starting at 0."""
    out = np.zeros_like(np.asarray(y, dtype=float))
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))
    return out


def difference_noise(y: np.ndarray) -> float:
    """White-noise standard deviation from second differences, std(Δ²y)/√6 [unit of y].

    Exact for white noise; a smooth signal contributes only its second difference, (ω_s τ_s)²
    times its amplitude (2e-4 of it for a 3-Hz stage sampled at 0.781 ms), so the estimate may be
    taken over a record that still moves slowly."""
    y = np.asarray(y, dtype=float)
    if len(y) < 4:
        return 0.0
    return float(np.std(np.diff(y, 2)) / math.sqrt(6.0))


def rest_offset(y: np.ndarray, tail: float = 0.1) -> tuple[float, float] | None:
    """(offset, standard error) of a signal whose final ``tail`` share is at rest, else None
    [unit of y].

    The end of a step-response record is at rest when its spread is white noise (standard
    deviation below 1.5 times the second-difference noise level, :func:`difference_noise`); its
    mean is then the sensor's offset (a vibrometer velocity bias; Krak 2016, Section 4: "the
    latter 2 s provides corrections for numerical integration"), known to σ/√n. An offset below
    three standard errors is not significant and counts as 0."""
    y = np.asarray(y, dtype=float)
    tail = y[-max(int(len(y) * tail), 8):]
    noise = difference_noise(tail)
    if not noise > 0 or float(np.std(tail)) >= 1.5 * noise:
        return None
    mean = float(np.mean(tail))
    stderr = noise / math.sqrt(len(tail))
    return (mean if abs(mean) > 3.0 * stderr else 0.0), stderr


@dataclass(frozen=True)
class Measurement:
    """One measured run on a uniform time base (all SI).

    Attributes
    ----------
    t : ndarray
        Time [s] (t = 0 is the start of the excitation).
    theta, omega, alpha : ndarray
        θ [rad], θ̇ [rad/s], θ̈ [rad/s²]; see :attr:`derived` for which were computed.
    torque : ndarray or None
        Applied torque T(t) [N·m] when measured.
    measured : tuple of str
        Signals present in the file (``u_dot`` counts as ``theta`` and ``omega``).
    derived : tuple of str
        Signals computed from the others.
    source : str
        File name.
    warnings : tuple of str
        Repairs made while reading, one sentence each.
    torque_time : ndarray or None
        The torque channel's own time base [s] when it differs from ``t`` (a torque group at
        another rate: never interpolated onto the motion's samples); None when ``torque`` is on
        ``t``. Use :attr:`torque_t`.
    acquisition : designcalc.signals.acquisition.Acquisition or None
        The record's acquisition chain (filters, delays, noise, gains, vibrometer geometry) as
        given in the case's ``[measurement]`` table and the record's sidecar; None: unknown
        (no filter, no delay, white noise, gain 1).
    """

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    torque: np.ndarray | None
    measured: tuple[str, ...]
    derived: tuple[str, ...]
    source: str
    warnings: tuple[str, ...] = ()
    torque_time: np.ndarray | None = None
    acquisition: object = None

    @property
    def torque_t(self) -> np.ndarray | None:
        """Time base of :attr:`torque` [s] (its own, or :attr:`t`); None without a torque."""
        if self.torque is None:
            return None
        return self.t if self.torque_time is None else self.torque_time

    @property
    def sample_period(self) -> float:
        """Uniform sample period τ_s [s]."""
        return float(self.t[1] - self.t[0])

    @property
    def duration(self) -> float:
        """Record length [s]."""
        return float(self.t[-1] - self.t[0])

    def signal(self, name: str) -> np.ndarray:
        """θ, ω or α by name (``"theta"``, ``"omega"``, ``"alpha"``)."""
        return getattr(self, name)
