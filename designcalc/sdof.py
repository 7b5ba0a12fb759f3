"""Single-inertia step-response rig model (Krak 2016, Section 6, Eq. 15).

    J θ̈ + C θ̇ + T_D(θ, θ̇) + T_c sgn(θ̇) = T(t),   T_D = T_K(θ) + H(θ) sgn(θ̇) + c_s K_D(θ) θ̇

J is the torsion arm plus shaft inertia, C a viscous damping to ground, T_D the clutch-damper torque
(Krak 2016, Eq. 16; the stage-proportional term c_s K_D θ̇ is Saleh 2015, Eq. 11), T_c an optional
constant dry-friction torque of bearings and seals (0 in Krak's model) and T(t) the step-like
excitation (a ramp from T_o to T_f over t_e).

Initial state: unless given, the rig rests in static equilibrium under T_o reached by quasi-static
loading away from θ = 0: for T_o ≥ 0 the smallest θ ≥ 0 with T_K(θ) + H(θ) + T_c ≥ T_o (loading from
below, as the rig is preloaded by the pneumatic cylinders), for T_o < 0 the largest θ ≤ 0 with
T_K(θ) − H(θ) − T_c ≤ T_o; a preload jump holds the rig at its angle when T_o falls inside the jump.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .damper import ClutchDamper
from .errors import InputError
from .excitation import TorqueTable


@dataclass(frozen=True)
class SdofStepModel:
    """Parameters of the single-inertia rig (all SI).

    Parameters
    ----------
    inertia : float
        J [kg·m²], > 0.
    damping : float
        C [N·m·s/rad], ≥ 0 (Krak 2016 uses C = 2ζ√(J K_III+), ζ = 0.015).
    damper : ClutchDamper
        The clutch damper between the inertia and ground.
    excitation : TorqueTable
        T(t) [N·m].
    coulomb_torque : float
        Extra constant dry-friction torque T_c [N·m] ≥ 0, independent of the stage.
    initial_angle : float or None
        θ(0) [rad]; None = static equilibrium under T(0⁻) (see module docstring).
    initial_velocity : float
        θ̇(0) [rad/s].
    """

    inertia: float
    damping: float
    damper: ClutchDamper
    excitation: TorqueTable
    coulomb_torque: float = 0.0
    initial_angle: float | None = None
    initial_velocity: float = 0.0

    def __post_init__(self):
        for name, value, ok, allowed in (
            ("inertia.J", self.inertia, self.inertia > 0, "must be > 0 kg·m²"),
            ("damping.C", self.damping, self.damping >= 0, "must be >= 0 N·m·s/rad"),
            ("friction.coulomb_torque", self.coulomb_torque, self.coulomb_torque >= 0, "must be >= 0 N·m"),
            ("initial.omega", self.initial_velocity, True, "must be finite"),
        ):
            if not (math.isfinite(value) and ok):
                raise InputError(name, value, allowed)
        if self.initial_angle is not None and not math.isfinite(self.initial_angle):
            raise InputError("initial.theta", self.initial_angle, "must be finite")

    def initial_state(self) -> tuple[float, float]:
        """(θ(0) [rad], θ̇(0) [rad/s])."""
        if self.initial_angle is not None:
            return float(self.initial_angle), float(self.initial_velocity)
        return static_equilibrium(self.damper, self.excitation.initial_torque, self.coulomb_torque), \
            float(self.initial_velocity)


def static_equilibrium(damper: ClutchDamper, torque: float, extra_friction: float = 0.0) -> float:
    """Rest angle under ``torque`` [N·m] after quasi-static loading away from θ = 0 [rad].

    Solves T_K(θ_o) + H(θ_o) + T_c = T_o for T_o ≥ 0 (loading from below) or T_K − H − T_c = T_o for
    T_o < 0, exactly on the piecewise-linear curves (Krak 2016, Section 2, objective 4: the rig
    starts at the operating point (θ_o, T_o)). A preload jump holds the rig at its angle.

    Raises
    ------
    InputError
        When the curve never reaches the torque (zero stiffness at the end of the curve).
    """
    s = damper.segments
    sign = 1.0 if torque >= 0 else -1.0
    edges = s.edges
    # walk segments away from zero in the loading direction
    # g(θ) = T_K + sign·(H + T_c) on a segment = a + k θ
    if sign > 0:
        j = int(np.searchsorted(edges, 0.0, side="right"))
        x = 0.0
        while True:
            a = s.tk_a[j] + s.h_a[j] + extra_friction
            k = s.tk_k[j] + s.h_k[j]
            g = a + k * x
            if g >= torque:
                return x
            hi = edges[j] if j < len(edges) else math.inf
            if k > 0:
                xs = (torque - a) / k
                if xs < hi:
                    return float(xs)
            if j >= len(edges):
                raise InputError("excitation.initial_torque", torque,
                                 "the elastic curve never reaches this torque (zero end stiffness)")
            x = hi
            j += 1
    else:
        j = int(np.searchsorted(edges, 0.0, side="left"))
        x = 0.0
        while True:
            a = s.tk_a[j] - s.h_a[j] - extra_friction
            k = s.tk_k[j] - s.h_k[j]
            g = a + k * x
            if g <= torque:
                return x
            lo = edges[j - 1] if j > 0 else -math.inf
            if k > 0:
                xs = (torque - a) / k
                if xs > lo:
                    return float(xs)
            if j == 0:
                raise InputError("excitation.initial_torque", torque,
                                 "the elastic curve never reaches this torque (zero end stiffness)")
            x = lo
            j -= 1
