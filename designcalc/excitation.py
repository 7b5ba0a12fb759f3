"""Prescribed excitation torques T(t).

The step-like excitation of the rig is a ramp from the initial torque T_o to the final torque T_f
over t_e, starting at t = 0 (Krak 2016, Section 2, objective 4 and Fig. 2c). More generally an
excitation is a piecewise-linear table of (time, torque) knots, held constant before the first
and after the last knot; two knots at the same time are a step. A measured torque record is such a
table. The exact solvers integrate the linear pieces in closed form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError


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
