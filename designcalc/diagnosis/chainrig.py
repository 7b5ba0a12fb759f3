"""A multi-inertia chain case as the diagnosis sees it: a step-response rig measured on one inertia.

The diagnosis was written for the single-inertia rig (Krak 2016, Eq. 15). A chain case (for
example the 3-inertia model with a compliant spline, Saleh 2015, Fig. 5a) is the same rig with
its compliances resolved: one applied torque (the step-like release on the torsion arm), one
clutch damper, and the vibrometer on one inertia (the arm). :class:`ChainRig` wraps the
:class:`~designcalc.chain.model.ChainModel` with those three names and offers the few quantities
of the single-inertia view that the descriptive metrics need:

* ``excitation``: the applied torque table (replaced by the measured torque of each run);
* ``damper``, ``inertia``, ``damping``: the clutch damper, the sum of the free inertias and the
  viscous damping in parallel with the damper (the rigid-spline reduction, used for the Krak 2016
  Eq. 14 normalisation, the natural period of the windows and the inverse-dynamics torque);
* ``initial_angle``: the damper twist δ₀ in the initial static state;
* ``angle_offset``: the measured inertia's angle minus the damper twist in the static state under
  the final torque (arm and spline twist and half the backlash); the metrics of a response are
  computed on θ − angle_offset, an approximation of the damper twist that ignores the dynamic
  series twist T_D/K_series (3 % of the damper twist in the Saleh case), the same for measurement
  and simulation.

The fits always simulate the full chain (:func:`simulate`), by its exact matrix-exponential fast
path (``designcalc.chain.solver``, ``method = "expm"``). A chain rig starts at rest in static
equilibrium under the measured torque at t = 0 (the rig is released from rest; the case's
``[initial]`` angles are recomputed for each run and each candidate, since the static twist
depends on the fitted parameters; a measured torque whose knots the channel's group delay moved
before t = 0 holds the rig at rest under its initial plateau, :attr:`ChainRig.rest_time`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..chain.elements import AppliedTorque, ClearanceContact, ClutchDamperCoupling, GearMesh, ViscousDamper
from ..chain.model import ChainModel
from ..elements.damper import ClutchDamper
from ..errors import InputError, SimulationError
from ..elements.excitation import TorqueTable

#: event budget of one chain simulation (the Saleh 3DOF has 183 events in 0.8 s, mostly spline
#: impacts); more means a degenerate parameter point (a penalty for the fit)
MAX_EVENTS = 5000


@dataclass(frozen=True)
class ChainRig:
    """A chain case with its excitation load, clutch damper and measured inertia named.

    Attributes
    ----------
    chain : ChainModel
        The chain (its initial angles are always the static state under the loads at t = 0).
    load : str
        Name of the applied-torque load that is the rig's excitation (the ``torque`` column).
    measured : str
        Name of the inertia whose θ, ω, α the measured files hold.
    clutch : str
        Name of the clutch-damper coupling.
    """

    chain: ChainModel
    load: str
    measured: str
    clutch: str

    @classmethod
    def from_chain(cls, chain: ChainModel, measured: str | None = None) -> "ChainRig":
        """Name the rig's parts: exactly one applied-torque load and one clutch damper; the
        measured inertia is ``measured`` or, by default, the inertia carrying the load (the
        vibrometer looks at the torsion arm, Krak 2016, Section 4)."""
        loads = [ld for ld in chain.loads if isinstance(ld, AppliedTorque)]
        if len(loads) != 1:
            raise InputError("loads", [ld.name for ld in chain.loads],
                             "diagnose needs exactly one applied torque load ('ramp' or 'table', the rig's "
                             "excitation) on a chain case")
        clutches = [c for c in chain.couplings if isinstance(c, ClutchDamperCoupling)]
        if len(clutches) != 1:
            raise InputError("couplings", [c.name for c in clutches],
                             "diagnose needs exactly one clutch-damper coupling on a chain case")
        if any(i.kind == "driven" for i in chain.inertias):
            raise InputError("inertias", [i.name for i in chain.inertias if i.kind == "driven"],
                             "diagnose supports step-response rigs (ground and free inertias), not driven motions")
        name = loads[0].inertia if measured is None else measured
        free = [i.name for i in chain.inertias if i.kind == "free"]
        if name not in free:
            raise InputError("--inertia", name, f"must name a free inertia of the chain ({', '.join(free)})")
        chain = dataclasses.replace(chain, initial_angles=None, initial_velocities=None)
        return cls(chain=chain, load=loads[0].name, measured=name, clutch=clutches[0].name)

    # ------------------------------------------------------------------ parts
    def coupling(self, name: str):
        return self.chain.couplings[[c.name for c in self.chain.couplings].index(name)]

    @property
    def clutch_coupling(self) -> ClutchDamperCoupling:
        return self.coupling(self.clutch)

    @property
    def parallel_viscous(self) -> list[ViscousDamper]:
        """Viscous couplings between the clutch damper's two inertias (bearing loss C3)."""
        ends = {self.clutch_coupling.a, self.clutch_coupling.b}
        return [c for c in self.chain.couplings if isinstance(c, ViscousDamper) and {c.a, c.b} == ends]

    @property
    def contacts(self) -> list[ClearanceContact]:
        """Compliant contacts with clearance (splines; gear meshes excluded)."""
        return [c for c in self.chain.couplings if isinstance(c, ClearanceContact) and not isinstance(c, GearMesh)]

    def _load_entry(self) -> AppliedTorque:
        return next(ld for ld in self.chain.loads if ld.name == self.load)

    # ------------------------------------------------------------------ single-inertia view
    @property
    def excitation(self) -> TorqueTable:
        """The applied torque T(t) [N·m]."""
        return self._load_entry().table

    @property
    def damper(self) -> ClutchDamper:
        return self.clutch_coupling.damper

    @property
    def inertia(self) -> float:
        """Sum of the free inertias [kg·m²] (rigid reduction)."""
        return float(sum(i.inertia for i in self.chain.inertias if i.kind == "free"))

    @property
    def damping(self) -> float:
        """Viscous damping in parallel with the clutch damper [N·m·s/rad]."""
        return float(sum(c.damping for c in self.parallel_viscous))

    coulomb_torque = 0.0  # a chain rig's dry friction is part of the damper's H (coupling key coulomb_torque)
    initial_velocity = 0.0

    @property
    def rest_time(self) -> float:
        """Time [s] at which the loads hold the rig at rest: min(0, first excitation knot). A
        measured torque whose knots were moved earlier by its channel's group delay starts its
        release before t = 0; the rig was at rest under the torque before the release (the
        forcing's initial plateau, as the single-inertia model's static state under
        ``excitation.initial_torque``), not under the already falling T(0)."""
        return min(0.0, float(self.excitation.times[0]))

    @cached_property
    def _static0(self) -> np.ndarray:
        return self.chain.static_state(self.rest_time)

    def _twist(self, theta: np.ndarray) -> float:
        e = [c.name for c in self.chain.couplings].index(self.clutch)
        return float(self.chain.kinematics[e] @ theta)

    @property
    def initial_angle(self) -> float:
        """Damper twist δ₀ in the initial static state [rad]."""
        return self._twist(self._static0)

    @property
    def measured_initial_angle(self) -> float:
        """Angle of the measured inertia in the initial static state [rad]."""
        return float(self._static0[self.chain.names.index(self.measured)])

    @cached_property
    def _static_final(self) -> np.ndarray:
        return self.chain.static_state(float(self.excitation.times[-1]) + 1.0)

    @property
    def angle_offset(self) -> float:
        """Measured inertia's angle minus the damper twist, static under the final torque [rad]."""
        return self.final_angle - self._twist(self._static_final)

    @property
    def final_angle(self) -> float:
        """Measured inertia's angle in the static state under the final torque [rad]."""
        return float(self._static_final[self.chain.names.index(self.measured)])

    def initial_state(self) -> tuple[float, float]:
        """(θ, θ̇) of the measured inertia at t = 0 (static rest) [rad], [rad/s]."""
        return self.measured_initial_angle, 0.0

    # ------------------------------------------------------------------ variants
    def with_excitation(self, table: TorqueTable) -> "ChainRig":
        ld = self._load_entry()
        loads = tuple(dataclasses.replace(x, table=table) if x.name == ld.name else x for x in self.chain.loads)
        return dataclasses.replace(self, chain=dataclasses.replace(self.chain, loads=loads))

    def with_coupling(self, new) -> "ChainRig":
        return dataclasses.replace(self, chain=self.chain.replace_coupling(new.name, new))

    def with_damper(self, damper: ClutchDamper) -> "ChainRig":
        return self.with_coupling(dataclasses.replace(self.clutch_coupling, damper=damper))

    # ------------------------------------------------------------------ rig protocol (.sdofrig)
    starts_at_static_rest = True  # released from rest: static state under the measured T(0)
    heavy_simulation = True  # a chain simulation: worth worker processes

    def with_torques(self, torques) -> "ChainRig":
        """The rig with its excitation's knot torques replaced [N·m]."""
        return self.with_excitation(dataclasses.replace(self.excitation, torques=np.asarray(torques, dtype=float)))

    def damper_key(self, key: str) -> str:
        """Parameter path of a clutch-damper key: ``couplings.CLUTCH.damper.KEY``."""
        return f"couplings.{self.clutch}.damper.{key}"

    def _viscous_target(self) -> tuple[str, float]:
        """(name of the viscous coupling in parallel with the clutch that carries a fitted C, the
        damping of the other parallel couplings [N·m·s/rad]): the first parallel coupling (bearing
        loss C3), or a new ``diagnosed_viscous`` one."""
        par = self.parallel_viscous
        return (par[0].name if par else "diagnosed_viscous"), sum(c.damping for c in par[1:])

    def with_viscous_damping(self, c: float) -> "ChainRig":
        """The rig with the total viscous damping C [N·m·s/rad] in parallel with the clutch."""
        name, rest = self._viscous_target()
        c = max(float(c) - rest, 0.0)
        if self.parallel_viscous:
            return self.with_coupling(dataclasses.replace(self.coupling(name), damping=c))
        cc = self.clutch_coupling
        new = ViscousDamper(name, cc.a, cc.b, c)
        return dataclasses.replace(self, chain=dataclasses.replace(self.chain, couplings=self.chain.couplings + (new,)))

    def viscous_damping_patch(self, c: float) -> dict:
        name, rest = self._viscous_target()
        c = max(float(c) - rest, 0.0)
        if self.parallel_viscous:
            return {f"couplings.{name}.damping": c}
        cc = self.clutch_coupling
        return {f"couplings.{name}": {"name": name, "type": "viscous", "a": cc.a, "b": cc.b, "damping": c}}

    @staticmethod
    def coulomb_range(ctx) -> tuple[float, float]:
        """(the case's clutch T_c, the lowest fitted T_c) [N·m]: the case's value is already inside
        the clutch damper's H, only an addition is fitted."""
        return ctx.coulomb_torque, ctx.coulomb_torque

    def with_coulomb_torque(self, total: float, lower: float) -> "ChainRig":
        """The rig with the clutch's total T_c [N·m]: ``total − lower`` added to its H."""
        return self.with_damper(self.damper.with_friction(max(float(total) - lower, 0.0)))

    @property
    def coulomb_key(self) -> str:
        return f"couplings.{self.clutch}.coulomb_torque"

    def implied_patch(self, extended) -> dict:
        """The clutch's c_s [s] of the extended rig ``extended()``, written explicitly when it is not
        zero (a case's ``beta`` is relative to ω₁ of the chain, which a fitted spline or stage
        stiffness would change on reading)."""
        c_s = extended().damper.stage_damping
        return {f"couplings.{self.clutch}.damper.stage_damping": float(c_s)} if c_s else {}

    def initial_twist(self) -> float:
        """Damper twist δ₀ in the initial static state [rad]."""
        return float(self.initial_angle)

    def visited_span(self, t: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """The twist after the excitation's last knot [rad] (θ − angle_offset approximates the
        damper twist at the final torque), or all of it when that leaves fewer than two samples."""
        after = t >= float(self.excitation.times[-1]) - 1e-12
        return theta[after] if np.count_nonzero(after) > 1 else theta

    def sample(self, through, tau: np.ndarray, t_end: float, with_torque: bool):
        """The chain's exact simulation (:func:`simulate`) through the acquisition chains; no slip
        state (NaN), the clutch torque [N·m] (NaN unless ``with_torque``)."""
        theta, omega, alpha, torque = through(lambda x: simulate(self, x, max(t_end, 1e-12)))
        if not with_torque:
            torque = np.full_like(theta, np.nan)
        return theta, omega, alpha, np.full_like(theta, np.nan), torque


def simulate(rig: ChainRig, samples: np.ndarray, t_end: float):
    """Exact simulation of the rig's chain at ``samples`` [s] (0 ≤ samples ≤ t_end).

    The chain starts at rest in static equilibrium under the torque before the release
    (:attr:`ChainRig.rest_time`; T(0) unless the excitation's first knot is before t = 0).
    Returns θ, θ̇, θ̈ of the measured inertia and the clutch damper torque [N·m], each (n,).
    Raises :class:`~designcalc.errors.SimulationError` when the event budget
    :data:`MAX_EVENTS` is exceeded or the trial parameters have no static initial state.
    """
    from ..chain.solver import integrate_at

    m = rig.chain
    try:
        if rig.rest_time < 0.0:  # the release began before t = 0: at rest under the torque before it
            m = dataclasses.replace(m, initial_angles=tuple(float(x) for x in rig._static0),
                                    initial_velocities=None)
        theta, omega, alpha, force, _, _, _ = integrate_at(m, samples, t_end, max_events=MAX_EVENTS)
    except InputError as exc:  # e.g. no static equilibrium for the trial parameters
        raise SimulationError(str(exc)) from None
    i = m.names.index(rig.measured)
    e = [c.name for c in m.couplings].index(rig.clutch)
    return theta[i], omega[i], alpha[i], force[e] * m.couplings[e].radius_b
