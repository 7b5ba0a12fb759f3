"""Elements of a lumped torsional chain: inertias, prescribed motions, couplings and loads.

Every coupling connects inertia ``a`` to inertia ``b`` and acts on a generalized relative
displacement δ = r_a θ_a − r_b θ_b (``r = 1`` for torsional elements, the base radii for a gear
mesh, Li 2015, Eqs. 1–4). Its force law is piecewise affine,

    F = k δ + c δ̇ + f0 + s (h_a + h_k δ),        generalized torques  −r_a F on a,  +r_b F on b,

where the active piece (the element's *mode*: contact side, clutch segment, slip direction) is
explicit integrator state (:mod:`designcalc.chain.solver`), never an attribute changed while
integrating. :meth:`law` returns the piece of a mode; :meth:`stiffness_at` / :meth:`damping_at`
give the contributions for linearization (:mod:`designcalc.chain.modal`).

Sign convention: δ > 0 is the *drive* side (torque flows from a to b). For a clutch damper
between the flywheel (a) and the hub (b), δ = θ_f − θ_hub (Li 2015, Eq. 1); for a clutch damper
between the hub (a) and ground (b), δ = θ_hub (Saleh 2015; Krak 2016, Eq. 15).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..elements.damper import ClutchDamper
from ..errors import InputError
from ..elements.excitation import TorqueTable


def _check(field_name: str, value: float, ok: bool, allowed: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and ok):
        raise InputError(field_name, value, allowed)


# ---------------------------------------------------------------------------------------------
# inertias and prescribed motions
# ---------------------------------------------------------------------------------------------
#: a driven speed beyond 100,000 rpm [rad/s] is no vehicle driveline's (engines reach ~10,000 rpm);
#: the firing fluctuation of such a speed would also take minutes to integrate
MAX_SPEED = 1e5 * math.pi / 30


@dataclass(frozen=True)
class SpeedProfile:
    """Prescribed rotation θ(t) of a driven inertia (flywheel run-up, Li 2015, Fig. 4a).

    The mean speed ω_m(t) is piecewise linear through ``(times, speeds)`` (constant outside), so
    θ_m(t) = ∫₀ᵗ ω_m is piecewise quadratic (exact). An engine firing fluctuation of order n
    (n = 2 for a four-stroke 4-cylinder engine) and angular amplitude A(t) is superposed. A(t)
    is a C¹ monotone cubic through ``(amplitude_times, amplitudes)`` (PCHIP slopes, zero slope at
    the end knots, constant outside; a constant when one value), so that the prescribed speed is
    continuous (a speed jump would be an infinite torque):

        θ = θ_m + A sin ψ,  ψ = n θ_m,
        ω = ω_m + A' sin ψ + A n ω_m cos ψ,
        α = α_m + A'' sin ψ + 2 A' n ω_m cos ψ + A n α_m cos ψ − A n² ω_m² sin ψ.

    A decreasing A(t) ∝ 1/ω_m² keeps the flywheel's acceleration amplitude roughly constant, as an
    alternating gas torque of constant amplitude would.

    [RECON] Li 2015 applies a *measured* flywheel motion that is not published; this profile is a
    plausible substitute (a measured speed record is the special case A = 0 with its samples as
    the table).

    Parameters
    ----------
    times : array_like
        Knot times [s], strictly increasing, first knot ≥ 0.
    speeds : array_like
        Mean speed at the knots [rad/s].
    order : float
        Firing order n [-] (≥ 0).
    amplitude : float
        Constant angular amplitude A of the firing fluctuation [rad] (used when
        ``amplitude_times`` is empty); requires max A·n < 1.
    amplitude_times, amplitudes : array_like
        Optional piecewise-linear amplitude table: knot times [s] (strictly increasing) and
        amplitudes [rad] ≥ 0.
    initial_angle : float
        θ_m(0) [rad].
    """

    times: np.ndarray
    speeds: np.ndarray
    order: float = 0.0
    amplitude: float = 0.0
    initial_angle: float = 0.0
    amplitude_times: tuple = ()
    amplitudes: tuple = ()
    field_prefix: str = field(default="motion", compare=False, repr=False)

    def __post_init__(self):
        at = np.asarray(self.amplitude_times, dtype=float).ravel()
        av = np.asarray(self.amplitudes, dtype=float).ravel()
        if len(at) == 0:
            at, av = np.array([0.0]), np.array([float(self.amplitude)])
        pa = self.field_prefix
        if at.shape != av.shape or not np.all(np.isfinite(at)) or not np.all(np.isfinite(av)):
            raise InputError(f"{pa}.amplitude", list(zip(at.tolist(), av.tolist())), "a list of finite [time, angle] pairs")
        if np.any(np.diff(at) <= 0):
            i = int(np.nonzero(np.diff(at) <= 0)[0][0]) + 1
            raise InputError(f"{pa}.amplitude[{i}][0]", float(at[i]), "times must be strictly increasing")
        if np.any(av < 0) or float(np.max(av)) * self.order >= 1:
            raise InputError(f"{pa}.amplitude", av.tolist(), "must be angles >= 0 with amplitude·order < 1 rad")
        object.__setattr__(self, "amplitude_times", at)
        object.__setattr__(self, "amplitudes", av)
        if len(at) > 1:
            from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

            slopes = PchipInterpolator(at, av).derivative()(at)
            slopes[0] = slopes[-1] = 0.0
            object.__setattr__(self, "_amp_coef", CubicHermiteSpline(at, av, slopes).c.copy())
        t = np.asarray(self.times, dtype=float)
        w = np.asarray(self.speeds, dtype=float)
        p = self.field_prefix
        if t.ndim != 1 or t.shape != w.shape or len(t) < 1 or not np.all(np.isfinite(t)) \
                or not np.all(np.isfinite(w)):
            raise InputError(f"{p}.speed", list(zip(t.tolist(), w.tolist())), "a list of finite [time, speed] pairs")
        if np.any(np.diff(t) <= 0):
            i = int(np.nonzero(np.diff(t) <= 0)[0][0]) + 1
            raise InputError(f"{p}.speed[{i}][0]", float(t[i]), "times must be strictly increasing")
        if t[0] < 0:
            raise InputError(f"{p}.speed[0][0]", float(t[0]), "must be >= 0 s")
        if np.any(np.abs(w) > MAX_SPEED):
            i = int(np.argmax(np.abs(w) > MAX_SPEED))
            raise InputError(f"{p}.speed[{i}][1]", float(w[i]), f"is beyond ±{MAX_SPEED:.5g} rad/s "
                             f"({MAX_SPEED * 30 / math.pi:,.0f} rpm): no driveline turns that fast")
        _check(f"{p}.order", self.order, self.order >= 0, "must be a firing order >= 0")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "speeds", w)
        # cumulative mean angle at the knots (t = 0 is the origin)
        knots = np.concatenate([[0.0], t]) if t[0] > 0 else t.copy()
        sp = np.interp(knots, t, w)
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (sp[1:] + sp[:-1]) * np.diff(knots))])
        object.__setattr__(self, "_knots", knots)
        object.__setattr__(self, "_knot_speed", sp)
        object.__setattr__(self, "_knot_angle", cum + self.initial_angle)

    @property
    def knots(self) -> np.ndarray:
        """Times where the acceleration jumps [s] (integration segment boundaries)."""
        return np.unique(np.concatenate([self.times, self.amplitude_times]))

    def amplitude_at(self, t: float) -> tuple[float, float, float]:
        """(A, dA/dt, d²A/dt²) at time t [rad, rad/s, rad/s²]."""
        at, av = self.amplitude_times, self.amplitudes
        if len(at) == 1 or t <= at[0]:
            return float(av[0]), 0.0, 0.0
        i = int(np.searchsorted(at, t, side="right")) - 1
        if i >= len(at) - 1:
            return float(av[-1]), 0.0, 0.0
        c = self._amp_coef
        x = t - at[i]
        c0, c1, c2, c3 = c[0, i], c[1, i], c[2, i], c[3, i]
        return (((c0 * x + c1) * x + c2) * x + c3, (3.0 * c0 * x + 2.0 * c1) * x + c2, 6.0 * c0 * x + 2.0 * c1)

    def mean(self, t: float) -> tuple[float, float, float]:
        """(θ_m, ω_m, α_m) at time t [rad, rad/s, rad/s²] (right-continuous α_m)."""
        kn, sp, an = self._knots, self._knot_speed, self._knot_angle
        if t <= kn[0]:
            return an[0] + sp[0] * (t - kn[0]), sp[0], 0.0
        i = int(np.searchsorted(kn, t, side="right")) - 1
        if i >= len(kn) - 1:
            return an[-1] + sp[-1] * (t - kn[-1]), sp[-1], 0.0
        a = (sp[i + 1] - sp[i]) / (kn[i + 1] - kn[i])
        dt = t - kn[i]
        return an[i] + sp[i] * dt + 0.5 * a * dt * dt, sp[i] + a * dt, a

    def __call__(self, t: float) -> tuple[float, float, float]:
        """(θ, ω, α) at time t [rad, rad/s, rad/s²]."""
        th, w, a = self.mean(t)
        n = self.order
        A, dA, ddA = self.amplitude_at(t)
        if (A == 0.0 and dA == 0.0 and ddA == 0.0) or n == 0.0:
            return th, w, a
        sn, cn = math.sin(n * th), math.cos(n * th)
        return (th + A * sn, w + dA * sn + A * n * w * cn,
                a + ddA * sn + 2.0 * dA * n * w * cn + A * n * a * cn - A * n * n * w * w * sn)


@dataclass(frozen=True)
class Inertia:
    """A lumped inertia.

    Parameters
    ----------
    name : str
        Unique name (used in column names ``theta_<name>``).
    inertia : float
        J [kg·m²]; > 0 for a free inertia, ignored (0) for ground and driven ones.
    kind : {'free', 'ground', 'driven'}
        Free (a degree of freedom), ground (θ ≡ 0) or driven by ``motion``.
    motion : SpeedProfile or None
        Prescribed motion of a driven inertia.
    """

    name: str
    inertia: float = 0.0
    kind: str = "free"
    motion: SpeedProfile | None = None
    field_prefix: str = field(default="inertia", compare=False, repr=False)

    def __post_init__(self):
        p = self.field_prefix
        if self.kind not in ("free", "ground", "driven"):
            raise InputError(f"{p}.kind", self.kind, "must be free, ground or driven")
        if self.kind == "free":
            _check(f"{p}.J", self.inertia, self.inertia > 0, "must be > 0 kg·m² for a free inertia")
        if self.kind == "driven" and self.motion is None:
            raise InputError(f"{p}.motion", None, "a driven inertia needs a motion")

    def state(self, t: float) -> tuple[float, float, float]:
        """Prescribed (θ, ω, α) [rad, rad/s, rad/s²] of a ground or driven inertia."""
        if self.kind == "ground":
            return 0.0, 0.0, 0.0
        return self.motion(t)


# ---------------------------------------------------------------------------------------------
# couplings
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Law:
    """One affine piece F = k δ + c δ̇ + f0 + s (h_a + h_k δ) [N·m or N]."""

    k: float = 0.0
    c: float = 0.0
    f0: float = 0.0
    s: float = 0.0
    h_a: float = 0.0
    h_k: float = 0.0


@dataclass(frozen=True)
class Spring:
    """Linear torsional spring with optional parallel viscous damping T = k δ + c δ̇ [N·m];
    k [N·m/rad] ≥ 0, c [N·m·s/rad] ≥ 0 (e.g. the torsion arm K12, C12 of Saleh 2015, Fig. 5a)."""

    name: str
    a: str
    b: str
    stiffness: float
    damping: float = 0.0

    def __post_init__(self):
        _check(f"couplings.{self.name}.stiffness", self.stiffness, self.stiffness >= 0, "must be >= 0 N·m/rad")
        _check(f"couplings.{self.name}.damping", self.damping, self.damping >= 0, "must be >= 0 N·m·s/rad")

    radius_a = 1.0
    radius_b = 1.0

    def law(self, mode) -> Law:
        return Law(k=self.stiffness, c=self.damping)

    def potential(self, delta, mode):
        return 0.5 * self.stiffness * np.asarray(delta, dtype=float) ** 2


@dataclass(frozen=True)
class ViscousDamper:
    """Linear viscous damper T = c δ̇ [N·m], c [N·m·s/rad] ≥ 0 (e.g. bearing loss C3 to ground,
    Saleh 2015, Fig. 5)."""

    name: str
    a: str
    b: str
    damping: float

    def __post_init__(self):
        _check(f"couplings.{self.name}.damping", self.damping, self.damping >= 0, "must be >= 0 N·m·s/rad")

    radius_a = 1.0
    radius_b = 1.0

    def law(self, mode) -> Law:
        return Law(c=self.damping)

    def potential(self, delta, mode):
        return 0.0 * np.asarray(delta, dtype=float)


@dataclass(frozen=True)
class ClutchDamperCoupling:
    """Multi-stage clutch damper with preload and Coulomb hysteresis (the foundation element).

    T = T_K(δ) + H(δ) sgn(δ̇) + c_s K_D(δ) δ̇ (Krak 2016, Eq. 16; Saleh 2015, Eqs. 2 and 11–12 with
    c_s = β/ω₁, ``equations.md`` §3). Mode = (segment j of the damper's segment table, slip
    direction s ∈ {−1, 0, +1}); s = 0 is stick, where the element is a rigid link and its torque
    is the constraint torque, admissible inside [T_K−(δ) − H−(δ), T_K+(δ) + H+(δ)].
    """

    name: str
    a: str
    b: str
    damper: ClutchDamper

    radius_a = 1.0
    radius_b = 1.0

    def law(self, mode) -> Law:
        j, s = mode
        seg = self.damper.segments
        return Law(k=float(seg.tk_k[j]), c=self.damper.stage_damping * float(seg.tk_k[j]),
                   f0=float(seg.tk_a[j]), s=float(s), h_a=float(seg.h_a[j]), h_k=float(seg.h_k[j]))

    def band(self, delta: float, snap: float = 0.0) -> tuple[float, float]:
        """Admissible stuck torque [lower, upper] [N·m] at relative angle δ (left/right limits at a
        preload angle). Within ``snap`` [rad] of a preload angle the band is the preload's
        (from the left limit of T_K − H to the right limit of T_K + H): a rest that close to the
        jump is a rest on it."""
        delta = float(delta)
        if snap > 0.0:
            pre = self.preload_angles
            if len(pre):
                k = int(np.argmin(np.abs(pre - delta)))
                if abs(pre[k] - delta) <= snap:
                    delta = float(pre[k])
        tkl, hl, tkr, hr = self.damper.limits_at(delta)
        return tkl - hl, tkr + hr

    @property
    def preload_angles(self) -> np.ndarray:
        """Angles [rad] where the elastic torque jumps (preloads)."""
        x = self.damper.elastic_angles
        same = np.nonzero(np.diff(x) == 0)[0]
        return np.unique(x[same]) if len(same) else np.zeros(0)

    def potential(self, delta, mode):
        return self.damper.potential_energy(delta)


@dataclass(frozen=True)
class ClearanceContact:
    """Compliant contact with clearance (spline; Saleh 2015, Eq. 6, [RECON] form of ``equations.md``
    §3): T = K f(δ; b/2) + C δ̇ while in contact, 0 in the clearance, with
    f(δ; e) = δ − e (δ > e), 0 (|δ| ≤ e), δ + e (δ < −e).

    Parameters
    ----------
    stiffness : float
        Contact stiffness K [N·m/rad] > 0.
    damping : float
        Contact damping C [N·m·s/rad] ≥ 0, active only in contact.
    backlash : float
        *Total* angular free play b [rad] ≥ 0 (contact at δ = ±b/2). Saleh's f(δ; b) with
        |δ| ≤ b free is ``backlash = 2b``.

    Notes
    -----
    Mode −1 (coast contact), 0 (free), +1 (drive contact); the contact opens and closes at the
    geometric limits δ = ±b/2 (the damping may then pull briefly: the usual piecewise-linear
    contact model, Li 2015, Eqs. 1–4).
    """

    name: str
    a: str
    b: str
    stiffness: float
    damping: float
    backlash: float

    radius_a = 1.0
    radius_b = 1.0

    def __post_init__(self):
        _check(f"couplings.{self.name}.stiffness", self.stiffness, self.stiffness > 0, "must be > 0")
        _check(f"couplings.{self.name}.damping", self.damping, self.damping >= 0, "must be >= 0")
        _check(f"couplings.{self.name}.backlash", self.backlash, self.backlash >= 0, "must be >= 0 (total free play)")

    @property
    def half_gap(self) -> float:
        return 0.5 * self.backlash

    def law(self, mode) -> Law:
        if mode == 0:
            return Law()
        return Law(k=self.stiffness, c=self.damping, f0=-mode * self.stiffness * self.half_gap)

    def potential(self, delta, mode):
        e = self.half_gap
        delta = np.asarray(delta, dtype=float)
        d = np.where(delta > e, delta - e, np.where(delta < -e, delta + e, 0.0))
        return 0.5 * self.stiffness * d * d


@dataclass(frozen=True)
class GearMesh(ClearanceContact):
    """Gear mesh with backlash (Li 2015, Eqs. 1–4, [RECON] form of ``equations.md`` §4).

    Mesh displacement along the line of action δ = R_a θ_a − R_b θ_b [m]; force
    F = k f(δ; b/2) + c δ̇ [N] in contact (0 in the backlash); torques −R_a F on a and +R_b F on b.

    Parameters
    ----------
    radius_a, radius_b : float
        Base radii R_a, R_b [m] > 0.
    stiffness : float
        Mesh stiffness k [N/m] > 0 (time-invariant mean value).
    damping : float
        Mesh damping c [N·s/m] ≥ 0 (in contact only; ``equations.md`` writes it always active,
        which would transmit force through the backlash).
    backlash : float
        Total backlash b [m] ≥ 0 along the line of action (contact at δ = ±b/2, Li's f(δ; b/2)).
    """

    radius_a: float = 1.0
    radius_b: float = 1.0

    def __post_init__(self):
        super().__post_init__()
        _check(f"couplings.{self.name}.radius_a", self.radius_a, self.radius_a > 0, "must be > 0 m")
        _check(f"couplings.{self.name}.radius_b", self.radius_b, self.radius_b > 0, "must be > 0 m")


COUPLING_TYPES = (Spring, ViscousDamper, ClutchDamperCoupling, ClearanceContact, GearMesh)


# ---------------------------------------------------------------------------------------------
# loads on one inertia
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DragTorque:
    """Constant drag torque −T_d on an inertia [N·m] (lubricant and bearings, Li 2015, Eqs. 2–4).

    Valid while the inertia turns forward (start-up); it is not a friction law (it does not
    reverse with the speed)."""

    name: str
    inertia: str
    torque: float

    def __post_init__(self):
        _check(f"loads.{self.name}.torque", self.torque, True, "must be finite")

    def __call__(self, t: float) -> float:
        return -self.torque

    knots = np.zeros(0)


@dataclass(frozen=True)
class AppliedTorque:
    """Prescribed torque T(t) on an inertia [N·m] (piecewise linear, e.g. the step-like torque
    on the torsion arm, Saleh 2015, Fig. 2)."""

    name: str
    inertia: str
    table: TorqueTable

    def __call__(self, t: float) -> float:
        return self.table.value(t)

    @property
    def knots(self) -> np.ndarray:
        return self.table.times
