"""Prescribed excitation torques T(t).

The step-like excitation of the rig is a ramp from the initial torque T_o to the final torque T_f
over t_e, starting at t = 0 (Krak 2016, Section 2, objective 4 and Fig. 2c). More generally an
excitation is a piecewise-linear table of (time, torque) knots, held constant before the first
and after the last knot; two knots at the same time are a step. A measured torque record is such a
table. The exact solvers integrate the linear pieces in closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit
from ..errors import InputError


@dataclass(frozen=True)
class TorqueTable:
    """Piecewise-linear excitation torque.

    Parameters
    ----------
    times : array_like
        Knot times [s], non-decreasing (a repeated time is a step).
    torques : array_like
        Torque at the knots [N·m]; constant before the first and after the last knot.
    """

    times: np.ndarray
    torques: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.times, dtype=float)
        T = np.asarray(self.torques, dtype=float)
        if t.ndim != 1 or t.shape != T.shape or len(t) == 0:
            raise InputError("excitation", (t, T), "times and torques must be equal-length 1-D lists")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(T))):
            raise InputError("excitation", (t, T), "times and torques must be finite")
        if np.any(np.diff(t) < 0):
            raise InputError("excitation.times", t.tolist(), "must be non-decreasing")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "torques", T)

    @classmethod
    def ramp(cls, initial_torque: float, final_torque: float, ramp_time: float) -> "TorqueTable":
        """Ramp from ``initial_torque`` [N·m] at t = 0 to ``final_torque`` [N·m] at t = ``ramp_time``
        [s] (Krak 2016, Fig. 2c); ``ramp_time = 0`` is an ideal step."""
        if not (np.isfinite(ramp_time) and ramp_time >= 0):
            raise InputError("excitation.ramp_time", ramp_time, "must be a time >= 0 s")
        if 0 < ramp_time < 1e-9:
            raise InputError("excitation.ramp_time", ramp_time, "is below 1 ns; give 0 for an ideal step")
        return cls(np.array([0.0, ramp_time]), np.array([initial_torque, final_torque]))

    @property
    def initial_torque(self) -> float:
        """Torque before the first knot [N·m] (the static preload T_o)."""
        return float(self.torques[0])

    @property
    def final_torque(self) -> float:
        """Torque after the last knot [N·m]."""
        return float(self.torques[-1])

    def value(self, t: float) -> float:
        """T(t) [N·m] at one time (right-continuous at steps)."""
        return float(forcing_at(t, self.times, self.torques)[0])

    def next_knot(self, t: float) -> float:
        """The first knot time after t [s] (inf after the last): T is linear up to it."""
        return float(forcing_at(t, self.times, self.torques)[2])

    def leave_time(self, t0: float, t_end: float, lower: float, upper: float) -> tuple[float, int]:
        """First time ≥ t0 at which T leaves the band [lower, upper] [N·m], and the side
        (:func:`leave_time`)."""
        tr, side = leave_time(t0, t_end, lower, upper, self.times, self.torques)
        return float(tr), int(side)

    def __call__(self, t):
        """T(t) [N·m]; right-continuous at steps."""
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 1)
        j = np.minimum(i + 1, len(self.times) - 1)
        dt = self.times[j] - self.times[i]
        with np.errstate(invalid="ignore", divide="ignore"):
            slope = np.where(dt > 0, (self.torques[j] - self.torques[i]) / np.where(dt > 0, dt, 1.0), 0.0)
        before = t < self.times[0]
        val = self.torques[i] + slope * (t - self.times[i])
        return np.where(before, self.torques[0], val)


@njit
def forcing_at(t, times, torques):
    """(T, dT/dt, time of the next knot) of the piecewise-linear forcing at t (right-continuous)."""
    n = times.shape[0]
    i = np.searchsorted(times, t, side="right") - 1
    if i < 0:
        return torques[0], 0.0, times[0]
    if i >= n - 1:
        return torques[n - 1], 0.0, math.inf
    slope = (torques[i + 1] - torques[i]) / (times[i + 1] - times[i])
    return torques[i] + slope * (t - times[i]), slope, times[i + 1]


@njit
def _past(tr, T0, slope, ta, limit, side):
    """Smallest step beyond tr (doubling from one ulp) at which T leaves the band strictly.

    Rounding can put T(tr) exactly on the band limit; a release must start with a net torque in
    the direction of the slip, so tr is nudged forward until side·(T(tr) − limit) > 0.
    """
    delta = max(abs(tr), 1e-300) * 2.220446049250313e-16
    while side * (T0 + slope * (tr - ta) - limit) <= 0.0:
        tr += delta
        delta *= 2.0
    return tr


@njit
def leave_time(t0, t_end, lower, upper, times, torques):
    """First time ≥ t0 at which the piecewise-linear T(t) leaves the band [lower, upper] [N·m]
    strictly, and the side it leaves by (+1 above, −1 below); (inf, 0) when it stays inside up to
    ``t_end`` [s]. Exact: T is linear between knots (a repeated knot time is a step)."""
    n = times.shape[0]
    for i in range(n - 1):
        ta = times[i]
        tb = times[i + 1]
        if tb <= t0 or ta > t_end:
            continue
        if tb == ta:  # a step at ta
            if ta > t0:
                if torques[i + 1] > upper:
                    return ta, 1
                if torques[i + 1] < lower:
                    return ta, -1
            continue
        slope = (torques[i + 1] - torques[i]) / (tb - ta)
        start = max(ta, t0)
        if slope > 0.0 and torques[i + 1] > upper:
            tr = ta + (upper - torques[i]) / slope
            return _past(max(tr, start), torques[i], slope, ta, upper, 1.0), 1
        if slope < 0.0 and torques[i + 1] < lower:
            tr = ta + (lower - torques[i]) / slope
            return _past(max(tr, start), torques[i], slope, ta, lower, -1.0), -1
    return math.inf, 0
