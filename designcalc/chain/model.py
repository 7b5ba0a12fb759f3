"""A lumped torsional chain: N named inertias, couplings between them, loads on them.

The equations of motion of the free inertias q_f (ground and driven inertias q_p are known
functions of time) are, in one mode of every nonlinear element,

    M q̈_f = −Σ_e g_e F_e + Q(t),       F_e = k_e δ_e + c_e δ̇_e + f0_e + s_e (h_a + h_k δ_e),
    δ_e = g_eᵀ q,

with g_e the element's kinematic vector (+r_a at a, −r_b at b). This generalizes the 3DOF spline
rig (Saleh 2015, Eq. 1, [RECON] form of ``equations.md`` §3) and the 4DOF start-up powertrain
(Li 2015, Eqs. 1–4, [RECON] form of ``equations.md`` §4). A stuck clutch damper (slip s = 0) is a
rigid link: its relative velocity stays zero and its torque λ is the constraint torque found from

    [M  G_sᵀ] [q̈_f]   [r(q, q̇, t)]
    [G_s  0 ] [ λ ] = [−G_sp q̈_p ],

released when λ leaves the admissible band [T_K − H, T_K + H] (Krak 2016, Eq. 16; set-valued
friction). Between events the system is linear: ẏ = A y + B u(t) with y = (q_f, q̇_f) and
u = (q_p, q̇_p, q̈_p, Q_f, 1); A, B, the element forces and the constraint-torque maps of a mode
are built in one place, :func:`designcalc.chain.kernels.mode_system`, from the tables of this
model (``designcalc.chain.solver._tables``), for both integration paths.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import InputError
from ..sdof.model import static_equilibrium
from .elements import (AppliedTorque, ClearanceContact, ClutchDamperCoupling, DragTorque, Inertia, Spring,
                       ViscousDamper)


@dataclass(frozen=True)
class ChainModel:
    """A torsional chain (all SI).

    Parameters
    ----------
    inertias : tuple of Inertia
        Named inertias (free, ground or driven).
    couplings : tuple
        :class:`~designcalc.chain.elements.Spring`, ``ViscousDamper``, ``ClutchDamperCoupling``,
        ``ClearanceContact`` or ``GearMesh`` instances with unique names.
    loads : tuple
        :class:`~designcalc.chain.elements.AppliedTorque` and ``DragTorque`` instances.
    initial_angles, initial_velocities : tuple of float or None
        θ(0) [rad] and θ̇(0) [rad/s] of every inertia (in ``inertias`` order); None means static
        equilibrium under the loads at t = 0 (:meth:`static_state`).
    backlash_side : {'drive', 'coast', 'center'}
        Where an unloaded contact rests in the static initial state (Saleh 2015, Eq. 9: the
        upstream inertias are rotated through the backlash, so the contact starts closed).
    """

    inertias: tuple
    couplings: tuple
    loads: tuple = ()
    initial_angles: tuple | None = None
    initial_velocities: tuple | None = None
    backlash_side: str = "center"

    def __post_init__(self):
        object.__setattr__(self, "inertias", tuple(self.inertias))
        object.__setattr__(self, "couplings", tuple(self.couplings))
        object.__setattr__(self, "loads", tuple(self.loads))
        names = [i.name for i in self.inertias]
        for n, name in enumerate(names):
            if names.index(name) != n:
                raise InputError(f"inertias[{n}].name", name, "inertia names must be unique")
        if not any(i.kind == "free" for i in self.inertias):
            raise InputError("inertias", names, "at least one inertia must be free")
        cnames = [c.name for c in self.couplings] + [ld.name for ld in self.loads]
        for n, name in enumerate(cnames):
            if cnames.index(name) != n:
                where = f"couplings[{n}].name" if n < len(self.couplings) else f"loads[{n - len(self.couplings)}].name"
                raise InputError(where, name, "coupling and load names must be unique")
        for n, c in enumerate(self.couplings):
            for end in ("a", "b"):
                if getattr(c, end) not in names:
                    raise InputError(f"couplings[{n}].{end}", getattr(c, end),
                                     f"must name an inertia ({', '.join(names)})")
            if c.a == c.b:
                raise InputError(f"couplings[{n}].b", c.b, "must differ from a")
            if self.inertia(c.a).kind != "free" and self.inertia(c.b).kind != "free":
                raise InputError(f"couplings[{n}]", c.name, "must connect at least one free inertia")
        for n, ld in enumerate(self.loads):
            if ld.inertia not in names:
                raise InputError(f"loads[{n}].inertia", ld.inertia, f"must name an inertia ({', '.join(names)})")
            if self.inertia(ld.inertia).kind != "free":
                raise InputError(f"loads[{n}].inertia", ld.inertia, "must be a free inertia")
        # connectivity: one component
        parent = list(range(len(names)))

        def find(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for c in self.couplings:
            parent[find(names.index(c.a))] = find(names.index(c.b))
        roots = {find(i) for i in range(len(names))}
        if len(roots) > 1:
            main = find(0)
            for n in range(len(names)):
                if find(n) != main or len(self.inertias) == 1:
                    raise InputError(f"inertias[{n}].name", names[n],
                                     "is not connected to the rest of the chain by any coupling")
        if self.backlash_side not in ("drive", "coast", "center"):
            raise InputError("initial.backlash_side", self.backlash_side, "must be drive, coast or center")
        for attr in ("initial_angles", "initial_velocities"):
            v = getattr(self, attr)
            if v is not None:
                v = tuple(float(x) for x in v)
                if len(v) != len(names) or not all(math.isfinite(x) for x in v):
                    raise InputError(f"initial.{attr}", v, f"needs {len(names)} finite values")
                object.__setattr__(self, attr, v)

    # ------------------------------------------------------------------ structure
    def inertia(self, name: str) -> Inertia:
        for i in self.inertias:
            if i.name == name:
                return i
        raise KeyError(name)

    @cached_property
    def names(self) -> tuple[str, ...]:
        return tuple(i.name for i in self.inertias)

    @cached_property
    def free(self) -> np.ndarray:
        """Indices of the free inertias."""
        return np.array([n for n, i in enumerate(self.inertias) if i.kind == "free"], dtype=int)

    @cached_property
    def prescribed(self) -> np.ndarray:
        """Indices of ground and driven inertias."""
        return np.array([n for n, i in enumerate(self.inertias) if i.kind != "free"], dtype=int)

    @cached_property
    def mass_matrix(self) -> np.ndarray:
        """M of the free inertias [kg·m²] (diagonal)."""
        return np.diag([self.inertias[n].inertia for n in self.free])

    @cached_property
    def kinematics(self) -> np.ndarray:
        """G (n_couplings × n_inertias): δ_e = G[e] · θ (Li 2015, Eqs. 1–4: δ = R_a θ_a − R_b θ_b)."""
        G = np.zeros((len(self.couplings), len(self.inertias)))
        for e, c in enumerate(self.couplings):
            G[e, self.names.index(c.a)] += c.radius_a
            G[e, self.names.index(c.b)] -= c.radius_b
        return G

    @cached_property
    def knots(self) -> np.ndarray:
        """Times where an input has a kink or a jump [s]."""
        ks = [np.asarray(ld.knots, dtype=float) for ld in self.loads]
        ks += [i.motion.knots for i in self.inertias if i.kind == "driven"]
        return np.unique(np.concatenate(ks)) if ks else np.zeros(0)

    @property
    def polynomial_inputs(self) -> bool:
        """Whether every input is polynomial in time between knots (no driven inertia with a firing
        fluctuation): what the exact matrix-exponential path can propagate."""
        return not any(i.kind == "driven" and i.motion.order != 0 and np.any(i.motion.amplitudes != 0)
                       for i in self.inertias)

    @property
    def clutch_indices(self) -> list[int]:
        return [e for e, c in enumerate(self.couplings) if isinstance(c, ClutchDamperCoupling)]

    # ------------------------------------------------------------------ inputs
    @property
    def n_inputs(self) -> int:
        return 3 * len(self.prescribed) + len(self.free) + 1

    def inputs(self, t: float) -> np.ndarray:
        """u(t) = (q_p, q̇_p, q̈_p, Q_f, 1)."""
        npres = len(self.prescribed)
        u = np.empty(self.n_inputs)
        for m, n in enumerate(self.prescribed):
            u[m], u[npres + m], u[2 * npres + m] = self.inertias[n].state(t)
        Q = np.zeros(len(self.inertias))
        for ld in self.loads:
            Q[self.names.index(ld.inertia)] += ld(t)
        u[3 * npres:-1] = Q[self.free]
        u[-1] = 1.0
        return u

    def input_function(self, t0: float):
        """A fast u(t) valid from t0 up to the next input knot (loads linear there)."""
        from ..elements.excitation import forcing_at

        npres = len(self.prescribed)
        base = np.zeros(self.n_inputs)
        slope = np.zeros(self.n_inputs)
        pos = {int(n): k for k, n in enumerate(self.free)}
        for ld in self.loads:
            k = 3 * npres + pos[self.names.index(ld.inertia)]
            if isinstance(ld, AppliedTorque):
                T, dT, _ = forcing_at(t0, ld.table.times, ld.table.torques)
                base[k] += T
                slope[k] += dT
            else:
                base[k] -= ld.torque
        base[-1] = 1.0
        driven = [(m, self.inertias[n].motion) for m, n in enumerate(self.prescribed)
                  if self.inertias[n].kind == "driven"]
        if not driven and not np.any(slope):
            return lambda t: base
        if not driven:
            return lambda t: base + slope * (t - t0)

        def u(t):
            out = base + slope * (t - t0)
            for m, motion in driven:
                out[m], out[npres + m], out[2 * npres + m] = motion(t)
            return out

        return u

    def inputs_many(self, t: np.ndarray) -> np.ndarray:
        """u at many times: (n_inputs, len(t))."""
        t = np.asarray(t, dtype=float)
        npres = len(self.prescribed)
        U = np.zeros((self.n_inputs, len(t)))
        for m, n in enumerate(self.prescribed):
            inert = self.inertias[n]
            if inert.kind == "driven":
                for k, tt in enumerate(t):
                    U[m, k], U[npres + m, k], U[2 * npres + m, k] = inert.motion(float(tt))
        pos = {int(n): k for k, n in enumerate(self.free)}
        for ld in self.loads:
            k = pos[self.names.index(ld.inertia)]
            if isinstance(ld, AppliedTorque):
                U[3 * npres + k] += ld.table(t)
            else:
                U[3 * npres + k] += -ld.torque
        U[-1] = 1.0
        return U

    def prescribed_states(self, t: np.ndarray) -> np.ndarray:
        """(3, n_prescribed, len(t)) θ, ω, α of the prescribed inertias."""
        out = np.zeros((3, len(self.prescribed), len(t)))
        for m, n in enumerate(self.prescribed):
            for k, tt in enumerate(t):
                out[:, m, k] = self.inertias[n].state(float(tt))
        return out

    # ------------------------------------------------------------------ full coordinates
    def full_state(self, y: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(θ, θ̇) of all inertias from y = (q_f, q̇_f) and u."""
        nf, np_ = len(self.free), len(self.prescribed)
        q = np.empty(len(self.inertias))
        v = np.empty(len(self.inertias))
        q[self.free], v[self.free] = y[:nf], y[nf:2 * nf]
        q[self.prescribed], v[self.prescribed] = u[:np_], u[np_:2 * np_]
        return q, v

    # ------------------------------------------------------------------ energy
    def potential_energy(self, theta: np.ndarray) -> np.ndarray | float:
        """Elastic energy of all couplings [J] at angles θ (all inertias; (n,) or (n, samples))."""
        d = self.kinematics @ np.asarray(theta, dtype=float)
        total = 0.0
        for c, x in zip(self.couplings, d):
            total = total + c.potential(x, None)
        return total

    def kinetic_energy(self, omega: np.ndarray) -> float:
        """½ q̇_fᵀ M q̇_f [J] (prescribed inertias excluded: their motion is an input)."""
        w = omega[self.free]
        return float(0.5 * w @ self.mass_matrix @ w)

    # ------------------------------------------------------------------ initial state
    def initial_mode(self, theta: np.ndarray, omega: np.ndarray, t: float = 0.0) -> tuple:
        """The mode of every element at a state (slip from the relative velocity; a clutch at rest
        gets s = 0 and is decided by the solver)."""
        d = self.kinematics @ theta
        dd = self.kinematics @ omega
        mode = []
        for c, x, v in zip(self.couplings, d, dd):
            if isinstance(c, ClutchDamperCoupling):
                seg = c.damper.segments
                if v > 0:
                    mode.append((int(np.searchsorted(seg.edges, x, side="right")), 1))
                elif v < 0:
                    mode.append((int(np.searchsorted(seg.edges, x, side="left")), -1))
                else:
                    mode.append((int(np.searchsorted(seg.edges, x, side="right")), 0))
            elif isinstance(c, ClearanceContact):
                e = c.half_gap
                tol = 1e-12 * max(e, 1e-9)
                if x > e + tol:
                    mode.append(1)
                elif x < -e - tol:
                    mode.append(-1)
                elif x >= e - tol and v >= 0 and (v > 0 or e == 0 or self.backlash_side == "drive"):
                    mode.append(1)
                elif x <= -e + tol and v <= 0 and (v < 0 or e == 0 or self.backlash_side == "coast"):
                    mode.append(-1)
                else:
                    mode.append(0)
            else:
                mode.append(0)
        return tuple(mode)

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(θ(0), θ̇(0)) of all inertias."""
        if self.initial_angles is not None:
            theta = np.array(self.initial_angles)
        else:
            theta = self.static_state(0.0)
        if self.initial_velocities is not None:
            omega = np.array(self.initial_velocities)
        else:
            omega = np.zeros(len(self.inertias))
            for n in self.prescribed:
                omega[n] = self.inertias[n].state(0.0)[1]
        for n in self.prescribed:  # prescribed inertias follow their motion
            theta[n], omega[n] = self.inertias[n].state(0.0)[:2]
        return theta, omega

    def static_state(self, t: float = 0.0) -> np.ndarray:
        """Static equilibrium under the loads at time t, reached by quasi-static loading [rad].

        Requires a tree with exactly one ground or driven inertia (the root). Each coupling
        carries the load of the subtree behind it (peeled from the leaves); its relative
        displacement is the inverse of its loading curve: spring δ = T/k; contact δ = ±b/2 + T/K
        (an unloaded contact rests at ``backlash_side``, Saleh 2015, Eq. 9); clutch damper
        T_K(δ) + H(δ) = T for T ≥ 0 (loading from zero, ``designcalc.sdof.model.static_equilibrium``).
        """
        n = len(self.inertias)
        Q = np.zeros(n)
        for ld in self.loads:
            Q[self.names.index(ld.inertia)] += ld(t)
        roots = list(self.prescribed)
        carrying = [e for e, c in enumerate(self.couplings) if not isinstance(c, ViscousDamper)]
        if len(roots) != 1 or len(carrying) != n - 1:
            if not np.any(Q):
                theta = np.zeros(n)
                for r in roots:
                    theta[r] = self.inertias[r].state(t)[0]
                return theta
            raise InputError("initial.state", "static", "static equilibrium needs a tree with one ground or "
                             "driven inertia; give initial angles instead")
        root = int(roots[0])
        adj: dict[int, list[int]] = {i: [] for i in range(n)}
        for e in carrying:
            c = self.couplings[e]
            adj[self.names.index(c.a)].append(e)
            adj[self.names.index(c.b)].append(e)
        # order inertias by BFS from the root
        order, parent_edge, seen = [root], {root: None}, {root}
        k = 0
        while k < len(order):
            i = order[k]
            k += 1
            for e in adj[i]:
                c = self.couplings[e]
                j = self.names.index(c.b) if self.names.index(c.a) == i else self.names.index(c.a)
                if j not in seen:
                    seen.add(j)
                    parent_edge[j] = e
                    order.append(j)
        if len(order) != n:
            raise InputError("initial.state", "static", "static equilibrium needs the load-carrying couplings "
                             "(all but viscous dampers) to form a tree; give initial angles instead")
        G = self.kinematics
        load = Q.copy()  # external torque on each inertia, accumulating coupling reactions
        force = np.zeros(len(self.couplings))
        for i in reversed(order[1:]):
            e = parent_edge[i]
            # equilibrium of i: load_i − G[e, i] F_e = 0
            F = load[i] / G[e, i]
            force[e] = F
            c = self.couplings[e]
            other = self.names.index(c.b) if self.names.index(c.a) == i else self.names.index(c.a)
            load[other] -= G[e, other] * F
        theta = np.zeros(n)
        theta[root] = self.inertias[root].state(t)[0]
        for i in order[1:]:
            e = parent_edge[i]
            c = self.couplings[e]
            delta = self._inverse(e, c, force[e])
            other = self.names.index(c.b) if self.names.index(c.a) == i else self.names.index(c.a)
            theta[i] = (delta - G[e, other] * theta[other]) / G[e, i]
        return theta

    def _inverse(self, e: int, c, F: float) -> float:
        if isinstance(c, Spring):
            if c.stiffness == 0:
                if F == 0:
                    return 0.0
                raise InputError(f"couplings[{e}].stiffness", 0.0, "a zero-stiffness spring cannot carry the static load")
            return F / c.stiffness
        if isinstance(c, ViscousDamper):
            if F == 0:
                return 0.0
            raise InputError(f"couplings[{e}]", c.name, "a viscous damper cannot carry a static load (give initial angles)")
        if isinstance(c, ClearanceContact):
            side = np.sign(F) if F != 0 else {"drive": 1.0, "coast": -1.0, "center": 0.0}[self.backlash_side]
            return side * c.half_gap + F / c.stiffness
        if isinstance(c, ClutchDamperCoupling):
            return static_equilibrium(c.damper, F)
        raise TypeError(type(c))

    # ------------------------------------------------------------------ time scales
    def rate_bound(self) -> tuple[float, int, int | None]:
        """An upper estimate of the chain's fastest rate [rad/s] and where it comes from.

        With every coupling at its stiffest (a clutch damper at its stiffest stage, contacts
        closed), Gershgorin's theorem bounds the squared natural frequencies of the free inertias by
        ω_K² = max_i Σ_j |K_ij| / J_i and their viscous decay rates by ω_C = max_i Σ_j |C_ij| / J_i;
        the eigenvalues of the first-order system are then below ω_K + ω_C.

        Returns
        -------
        (rate, inertia, coupling) : (float, int, int or None)
            The bound [rad/s], the index of the inertia whose row attains it and the index of the
            coupling that contributes most to that row (None without couplings).
        """
        free = list(self.free)
        best = (0.0, int(free[0]), None)
        for i in free:
            row, stiff, damp = self._gershgorin_row(i)
            J = self.inertias[i].inertia
            rate = math.sqrt(float(row @ stiff) / J) + float(row @ damp) / J
            if rate > best[0]:
                contrib = row * (stiff + damp)
                best = (rate, int(i), int(np.argmax(contrib)) if len(contrib) and np.max(contrib) > 0 else None)
        return best

    def _gershgorin_row(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The weights of every coupling in the Gershgorin row of inertia ``i`` and every
        coupling's stiffest stiffness [N·m/rad] and damping [N·m·s/rad] (:meth:`rate_bound`)."""
        G = self.kinematics
        free = list(self.free)
        stiff = np.zeros(len(self.couplings))
        damp = np.zeros(len(self.couplings))
        for e, c in enumerate(self.couplings):
            if isinstance(c, ClutchDamperCoupling):
                seg = c.damper.segments
                k = np.abs(seg.tk_k) + np.abs(seg.h_k)
                stiff[e] = float(np.max(k))
                damp[e] = float(c.damper.stage_damping * np.max(np.abs(seg.tk_k)))
            else:
                stiff[e] = float(getattr(c, "stiffness", 0.0))
                damp[e] = float(getattr(c, "damping", 0.0))
        row = np.abs(G[:, i]) * np.abs(G[:, free]).sum(axis=1)
        return row, stiff, damp

    def smallest_inertia_for_rate(self, i: int, rate: float) -> float:
        """The inertia [kg·m²] at which the :meth:`rate_bound` of inertia ``i``'s row equals
        ``rate`` [rad/s] (its couplings as they are): √(S/J) + D/J = rate with S = Σ row·K and
        D = Σ row·C, solved for x = 1/√J (D x² + √S x − rate = 0)."""
        row, stiff, damp = self._gershgorin_row(i)
        s_sum, d_sum = float(row @ stiff), float(row @ damp)
        if d_sum > 0:
            x = (-math.sqrt(s_sum) + math.sqrt(s_sum + 4.0 * d_sum * rate)) / (2.0 * d_sum)
        elif s_sum > 0:
            x = rate / math.sqrt(s_sum)
        else:
            return 0.0
        return 1.0 / x ** 2

    # ------------------------------------------------------------------ variants
    def replace_coupling(self, name: str, new) -> "ChainModel":
        """A copy with the coupling ``name`` replaced by ``new``."""
        cs = tuple(new if c.name == name else c for c in self.couplings)
        return dataclasses.replace(self, couplings=cs)


def reduce_rigid(model: ChainModel, rigid: list[str], keep: str | None = None) -> ChainModel:
    """Lump inertias joined by the couplings named in ``rigid`` into one inertia.

    A rigid torsional coupling imposes θ_b = θ_a; a rigid gear mesh with zero backlash imposes
    R_a θ_a = R_b θ_b. Each group is represented by one inertia (``keep`` if it is in the group,
    else its first member) with θ_i = n_i θ_rep, and by virtual work

        J_eq = Σ J_i n_i²,        T_eq = Σ n_i T_i

    (the rigid-spline SDOF of Saleh 2015, Fig. 5b; the lumped SDOF of Li 2015, Eq. 7, [RECON]).
    Couplings from a group to the outside must attach to members with n_i = 1.

    Parameters
    ----------
    model : ChainModel
        The chain.
    rigid : list of str
        Names of the couplings to make rigid (their elements disappear).
    keep : str, optional
        Inertia that represents its group (angle ratio 1).

    Returns
    -------
    ChainModel
        The reduced chain (static initial state; explicit initial angles are not carried over).

    Raises
    ------
    InputError
        Unknown coupling names, a group containing a ground or driven inertia, or an outside
        coupling attached to a geared member.
    """
    names = list(model.names)
    ratio = {n: None for n in names}
    group = {n: n for n in names}
    rig = {c.name: c for c in model.couplings if c.name in rigid}
    missing = set(rigid) - set(rig)
    if missing:
        raise InputError("rigid", sorted(missing), "must name couplings of the chain")
    # union by BFS over rigid couplings
    reps = []
    for start in names:
        if ratio[start] is not None:
            continue
        ratio[start] = 1.0
        comp = [start]
        k = 0
        while k < len(comp):
            i = comp[k]
            k += 1
            for c in rig.values():
                if i in (c.a, c.b):
                    j = c.b if c.a == i else c.a
                    r = c.radius_a / c.radius_b if c.a == i else c.radius_b / c.radius_a
                    if ratio[j] is None:
                        ratio[j] = ratio[i] * r
                        comp.append(j)
        rep = keep if keep in comp else comp[0]
        scale = ratio[rep]
        for i in comp:
            ratio[i] /= scale
            group[i] = rep
        reps.append((rep, comp))
    new_inertias = []
    for rep, comp in reps:
        kinds = {model.inertia(i).kind for i in comp}
        if kinds != {"free"}:
            if len(comp) > 1:
                raise InputError("rigid", [c for c in comp], "cannot lump a ground or driven inertia")
            new_inertias.append(model.inertia(rep))
            continue
        J = sum(model.inertia(i).inertia * ratio[i] ** 2 for i in comp)
        new_inertias.append(dataclasses.replace(model.inertia(rep), inertia=J))
    new_couplings = []
    for c in model.couplings:
        if c.name in rig:
            continue
        for end in ("a", "b"):
            if abs(ratio[getattr(c, end)] - 1.0) > 1e-12:
                raise InputError("rigid", c.name, "a coupling attaches to a geared member of a lumped group")
        new_couplings.append(dataclasses.replace(c, a=group[c.a], b=group[c.b]))
    new_loads = []
    for ld in model.loads:
        r = ratio[ld.inertia]
        if isinstance(ld, DragTorque):
            new_loads.append(dataclasses.replace(ld, inertia=group[ld.inertia], torque=ld.torque * r))
        elif isinstance(ld, AppliedTorque):
            tab = dataclasses.replace(ld.table, torques=ld.table.torques * r)
            new_loads.append(dataclasses.replace(ld, inertia=group[ld.inertia], table=tab))
    return ChainModel(inertias=tuple(new_inertias), couplings=tuple(new_couplings), loads=tuple(new_loads),
                      backlash_side=model.backlash_side)


__all__ = ["ChainModel", "reduce_rigid"]
