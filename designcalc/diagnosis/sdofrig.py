"""The rig protocol of the diagnosis and its single-inertia adapter.

The diagnosis works on two kinds of nominal model: the single-inertia
:class:`designcalc.sdof.model.SdofStepModel` (``sdof-step`` case, Krak 2016, Eq. 15) and the
multi-inertia :class:`.chainrig.ChainRig` (``chain`` case, e.g. Saleh 2015, Fig. 5a). The
mechanisms (:mod:`.mechanisms`), the run set-up and the simulation (:mod:`.simulate`) and the
signatures (:mod:`.discrepancy`) never ask which one they hold: they call the few methods of the
protocol below, which :class:`.chainrig.ChainRig` implements itself and :class:`SdofRig` adds to
an ``SdofStepModel`` (whose module the diagnosis does not own). :func:`as_rig` gives the
protocol view of either model.

Protocol (every method returns the plain model: an ``SdofStepModel`` or a ``ChainRig``)
---------------------------------------------------------------------------------------
``damper``, ``inertia`` [kg·m²], ``damping`` [N·m·s/rad], ``excitation``, ``coulomb_torque`` [N·m]
    the single-inertia view (a chain: the rigid reduction, :mod:`.chainrig`).
``contacts``
    compliant spline contacts with clearance (none for a single inertia).
``starts_at_static_rest``
    every run starts at rest in static equilibrium under the measured T(0): no initial-angle,
    start-angle or trigger-delay nuisance.
``heavy_simulation``
    a simulation costly enough to fit the candidates in worker processes by default.
``with_damper(damper)``, ``with_torques(torques)``, ``with_excitation(table)``
    the model with its clutch damper, its excitation's knot torques [N·m] or its excitation replaced.
``damper_key(key)``
    parameter path (:mod:`designcalc.files.paths`) of a damper key: ``damper.KEY`` or the chain
    clutch's ``couplings.CLUTCH.damper.KEY``.
``with_viscous_damping(c)``, ``viscous_damping_patch(c)``
    total viscous damping in parallel with the damper C [N·m·s/rad] and its case patch.
``coulomb_range(ctx)``, ``with_coulomb_torque(total, lower)``, ``coulomb_key``
    the case's Coulomb torque and the lowest fitted value [N·m] (a chain clutch's value is already
    inside its H: only an addition is fitted), the model with the total T_c [N·m], and its path.
``velocity_friction``, ``with_quadratic_drag(c_q)``, ``with_stribeck(kinetic, static, velocity)``
    whether the rig solves a velocity-dependent friction law (``False`` when the attribute is
    missing: :class:`.chainrig.ChainRig` does not), the model with quadratic drag c_q
    [N·m·s²/rad²] and with Stribeck friction (kinetic T_c, breakaway T_s [N·m], v_s [rad/s]).
``extra_torque``, ``with_extra_torque(terms)``
    whether the rig takes the extra torque terms of :mod:`designcalc.elements.extra_torque` (the
    diagnosis' discovered terms; ``False`` when the attribute is missing: a chain rig), and the model
    with ``terms`` added.
``implied_patch(extended)``
    keys the case patch of a candidate must also write (``extended()`` builds the extended model).
``initial_twist()``
    damper twist in the initial state [rad].
``visited_span(t, theta)``
    the part of a response's twist θ(t) [rad] whose stages count as visited.
``sample(through, tau, t_end, with_torque)``
    θ, θ̇, θ̈, slip state and damper torque at the run times ``tau`` [s], the kinematics read
    through the acquisition chains by ``through(simulate)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..elements.damper import ClutchDamper
from ..elements.excitation import TorqueTable
from ..sdof.model import SdofStepModel


@dataclass(frozen=True)
class SdofRig:
    """The rig protocol (module docstring) on a single-inertia ``SdofStepModel``: one inertia J
    on the damper, viscous damping C and a Coulomb torque T_c (Krak 2016, Eq. 15)."""

    model: SdofStepModel

    contacts = ()  # a rigid spline
    starts_at_static_rest = False  # may start in motion, or at a fitted release time
    heavy_simulation = False  # the exact event-driven solver: milliseconds per simulation

    def __getattr__(self, name):  # the single-inertia view: damper, inertia, damping, excitation, ...
        if name == "model":  # not yet set (copy, unpickling)
            raise AttributeError(name)
        return getattr(self.model, name)

    def with_damper(self, damper: ClutchDamper) -> SdofStepModel:
        return dataclasses.replace(self.model, damper=damper)

    def with_excitation(self, table: TorqueTable) -> SdofStepModel:
        return dataclasses.replace(self.model, excitation=table)

    def with_torques(self, torques) -> SdofStepModel:
        """The model with its excitation's knot torques replaced [N·m]."""
        return self.with_excitation(dataclasses.replace(self.model.excitation,
                                                        torques=np.asarray(torques, dtype=float)))

    @staticmethod
    def damper_key(key: str) -> str:
        return f"damper.{key}"

    def with_viscous_damping(self, c: float) -> SdofStepModel:
        """The model with viscous damping C [N·m·s/rad] (replacing the case's)."""
        return dataclasses.replace(self.model, damping=float(c))

    @staticmethod
    def viscous_damping_patch(c: float) -> dict:
        return {"damping.C": float(c)}

    def coulomb_range(self, ctx) -> tuple[float, float]:
        """(the case's T_c, the lowest fitted T_c) [N·m]: the fitted T_c replaces the case's."""
        return self.model.coulomb_torque, 0.0

    def with_coulomb_torque(self, total: float, lower: float) -> SdofStepModel:
        return dataclasses.replace(self.model, coulomb_torque=float(total))

    coulomb_key = "friction.coulomb_torque"

    velocity_friction = True  # the located slip segments of designcalc.sdof.exact (designcalc.sdof.located)

    extra_torque = True  # extra torque terms (designcalc.elements.extra_torque): discovered terms

    def with_extra_torque(self, terms) -> SdofStepModel:
        """The model with the extra torque terms added (:meth:`SdofStepModel.with_extra_torque`)."""
        return self.model.with_extra_torque(terms)

    def with_quadratic_drag(self, c_q: float) -> SdofStepModel:
        """The model with quadratic drag c_q θ̇|θ̇| [N·m·s²/rad²] (replacing the case's)."""
        return dataclasses.replace(self.model, quadratic_drag=float(c_q))

    def with_stribeck(self, kinetic: float, static: float, velocity: float) -> SdofStepModel:
        """The model with Stribeck friction: kinetic level T_c, breakaway T_s = max(static, T_c)
        [N·m] and Stribeck velocity v_s [rad/s] (the case's exponent δ kept)."""
        return dataclasses.replace(self.model, coulomb_torque=float(kinetic),
                                   static_friction_torque=max(float(static), float(kinetic)),
                                   stribeck_velocity=float(velocity))

    @staticmethod
    def implied_patch(extended: Callable) -> dict:
        return {}

    def initial_twist(self) -> float:
        return float(self.model.initial_state()[0])

    @staticmethod
    def visited_span(t: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """The whole response counts."""
        return theta

    def sample(self, through, tau: np.ndarray, t_end: float, with_torque: bool):
        """The exact event-driven solution (:func:`.simulate.solve`) through the chains; the
        damper torque [N·m] from the response (NaN unless ``with_torque``)."""
        from ..sdof.response import damper_torque
        from .simulate import solve

        model = self.model
        theta, omega, alpha, slip = through(lambda x: tuple(solve(model, x, max(t_end, 1e-12)).T))
        torque = damper_torque(model, tau, theta, omega, slip) if with_torque else np.full_like(theta, np.nan)
        return theta, omega, alpha, slip, torque


def as_rig(model):
    """The rig-protocol view of a nominal or extended model (module docstring).

    The one dispatch of the diagnosis on the kind of model: a model that implements the protocol
    itself (:class:`.chainrig.ChainRig`) is returned as it is, a single-inertia ``SdofStepModel``
    is wrapped in :class:`SdofRig`."""
    return model if hasattr(model, "with_damper") else SdofRig(model)
