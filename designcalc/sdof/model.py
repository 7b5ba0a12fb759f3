"""Single-inertia step-response rig model (Krak 2016, Section 6, Eq. 15).

    J θ̈ + C θ̇ + T_D(θ, θ̇) + T_c sgn(θ̇) = T(t),   T_D = T_K(θ) + H(θ) sgn(θ̇) + c_s K_D(θ) θ̇

J is the torsion arm plus shaft inertia, C a viscous damping to ground, T_D the clutch-damper torque
(Krak 2016, Eq. 16; the stage-proportional term c_s K_D θ̇ is Saleh 2015, Eq. 11), T_c an optional
constant dry-friction torque of bearings and seals (0 in Krak's model) and T(t) the step-like
excitation (a ramp from T_o to T_f over t_e).

Optional velocity-dependent terms (absent by default; a model without them is the equation above,
solved exactly by :mod:`designcalc.sdof.exact`):

* Stribeck friction with stiction: the bearing/seal friction T_c sgn θ̇ becomes
  F(θ̇) = sgn(θ̇)·[T_c + (T_s − T_c)·exp(−(|θ̇|/v_s)^δ)] in slip, with the breakaway torque T_s ≥ T_c
  at rest (the stick band is [T_K − H − T_s, T_K + H + T_s]): ``static_friction_torque`` T_s,
  ``stribeck_velocity`` v_s, ``stribeck_exponent`` δ (2 by default);
* quadratic drag c_q θ̇|θ̇| to ground: ``quadratic_drag`` c_q;
* extra velocity terms Σ c_i φ_i(θ, θ̇), each vanishing at θ̇ = 0 (``extra_torque``: the velocity
  terms of :mod:`designcalc.elements.extra_torque`; its friction terms are folded into the damper's
  H curve by :meth:`SdofStepModel.with_extra_torque`).

With them, J θ̈ = T − C θ̇ − T_K − s(H + T_c) − c_s K_D θ̇ − s(T_s − T_c)exp(−(|θ̇|/v_s)^δ) − c_q θ̇|θ̇|
in slip (s = sgn θ̇), which has no closed form: :func:`designcalc.sdof.exact.run` integrates the slip
segments of such a model numerically (:mod:`designcalc.sdof.located`) in its own event loop, whose
decisions at rest take the breakaway level (:mod:`designcalc.sdof.events`).

Initial state: unless given, the rig rests in static equilibrium under T_o reached by quasi-static
loading away from θ = 0: for T_o ≥ 0 the smallest θ ≥ 0 with T_K(θ) + H(θ) + T_c ≥ T_o (loading from
below, as the rig is preloaded by the pneumatic cylinders), for T_o < 0 the largest θ ≤ 0 with
T_K(θ) − H(θ) − T_c ≤ T_o (T_s in place of T_c with a Stribeck term: quasi-static loading
slips at vanishing speed, where the friction is the breakaway level); a preload jump holds the rig at its angle when T_o falls inside the jump.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..elements.damper import ClutchDamper
from ..elements.extra_torque import ExtraTerm, check_term, fold_friction, velocity_array
from ..errors import InputError
from ..elements.excitation import TorqueTable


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
    static_friction_torque : float or None
        Breakaway torque T_s [N·m] ≥ T_c of the Stribeck friction; None = no Stribeck term.
    stribeck_velocity : float or None
        v_s [rad/s] > 0, required with ``static_friction_torque`` (and only with it).
    stribeck_exponent : float
        δ in exp(−(|θ̇|/v_s)^δ), 0.5 ≤ δ ≤ 10 (default 2).
    quadratic_drag : float
        c_q [N·m·s²/rad²] ≥ 0 of the drag torque c_q θ̇|θ̇|.
    extra_torque : tuple of ExtraTerm
        Extra velocity terms (:mod:`designcalc.elements.extra_torque`, kind ``"velocity"``); add
        terms with :meth:`with_extra_torque`, which folds the friction terms into the damper.
    """

    inertia: float
    damping: float
    damper: ClutchDamper
    excitation: TorqueTable
    coulomb_torque: float = 0.0
    initial_angle: float | None = None
    initial_velocity: float = 0.0
    static_friction_torque: float | None = None
    stribeck_velocity: float | None = None
    stribeck_exponent: float = 2.0
    quadratic_drag: float = 0.0
    extra_torque: tuple[ExtraTerm, ...] = ()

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
        check_velocity_terms(self.inertia, self.coulomb_torque, self.static_friction_torque,
                             self.stribeck_velocity, self.stribeck_exponent, self.quadratic_drag)
        for n, term in enumerate(self.extra_torque):
            check_term(term, f"extra_torque[{n}]", self.damper)
            if term.kind != "velocity":
                raise InputError(f"extra_torque[{n}].term", term.term,
                                 "a friction term is folded into the damper (SdofStepModel.with_extra_torque)")
        check_time_scales(self.inertia, self.damper, self.damping, self.initial_angle,
                          self.excitation.initial_torque, self.breakaway_torque)
        check_twist(self.damper, self.excitation, self.breakaway_torque, self.initial_angle)

    @property
    def breakaway_torque(self) -> float:
        """The bearing/seal friction at rest [N·m]: T_s with a Stribeck term, else T_c."""
        return float(self.coulomb_torque if self.static_friction_torque is None else self.static_friction_torque)

    @property
    def velocity_dependent(self) -> bool:
        """True when the model has a Stribeck term, quadratic drag or extra velocity terms (no
        closed-form solution)."""
        return self.static_friction_torque is not None or self.quadratic_drag != 0.0 or bool(self.extra_torque)

    @property
    def velocity_terms(self):
        """The extra velocity terms as the located segments read them
        (:func:`designcalc.elements.extra_torque.velocity_array`, shape (n, 4))."""
        return velocity_array(self.damper, self.extra_torque)

    def with_extra_torque(self, terms) -> "SdofStepModel":
        """The model with the extra torque ``terms`` (:class:`~designcalc.elements.extra_torque.ExtraTerm`)
        added: friction terms folded into the damper's H curve, velocity terms appended to
        :attr:`extra_torque`; terms with coefficient 0 change nothing."""
        import dataclasses

        terms = tuple(terms)
        for n, term in enumerate(terms):
            check_term(term, f"extra_torque[{n}]", self.damper)
        velocity = tuple(t for t in terms if t.kind == "velocity" and t.coefficient != 0.0)
        damper = fold_friction(self.damper, terms)
        if damper is self.damper and not velocity:
            return self
        return dataclasses.replace(self, damper=damper, extra_torque=self.extra_torque + velocity)

    @property
    def velocity_friction(self) -> tuple[float, float, float, float]:
        """(T_s − T_c [N·m], v_s [rad/s], δ, c_q [N·m·s²/rad²]) for the event core
        (:func:`designcalc.sdof.events.velocity_torque`); (0, 1, 2, 0) without the terms."""
        if self.static_friction_torque is None:
            return 0.0, 1.0, float(self.stribeck_exponent), float(self.quadratic_drag)
        return (float(self.static_friction_torque - self.coulomb_torque), float(self.stribeck_velocity),
                float(self.stribeck_exponent), float(self.quadratic_drag))

    def initial_state(self) -> tuple[float, float]:
        """(θ(0) [rad], θ̇(0) [rad/s])."""
        if self.initial_angle is not None:
            return float(self.initial_angle), float(self.initial_velocity)
        return static_equilibrium(self.damper, self.excitation.initial_torque, self.breakaway_torque), \
            float(self.initial_velocity)


#: natural periods [s] outside [MIN_PERIOD, MAX_PERIOD] are refused: below, a record of seconds
#: would need more than ~1e7 events per second; above, the rig does not move in any record
MIN_PERIOD = 1e-7
MAX_PERIOD = 1e4
#: an inertia [kg·m²] below SMALL_INERTIA (smaller than any rig, hub or gear) is taken as the
#: cause of a too-short period, one above LARGE_INERTIA as the cause of a too-long one; otherwise
#: the damper's stiffness is
SMALL_INERTIA = 1e-6
LARGE_INERTIA = 1e6


def check_velocity_terms(inertia: float, coulomb_torque: float, static_friction_torque: float | None,
                         stribeck_velocity: float | None, stribeck_exponent: float = 2.0,
                         quadratic_drag: float = 0.0) -> None:
    """Refuse bad Stribeck or drag parameters (:class:`SdofStepModel`), naming the case field:
    c_q ≥ 0; 0.5 ≤ δ ≤ 10; T_s ≥ T_c; v_s > 0 given with T_s and only with it; the Stribeck time
    scale J v_s/(T_s − T_c) not below :data:`MIN_PERIOD`."""
    Ts, vs, delta, cq = static_friction_torque, stribeck_velocity, stribeck_exponent, quadratic_drag
    if not (math.isfinite(cq) and cq >= 0):
        raise InputError("friction.quadratic_drag", cq, "must be finite and >= 0 N·m·s²/rad²")
    if not (math.isfinite(delta) and 0.5 <= delta <= 10):
        raise InputError("friction.stribeck_exponent", delta, "must lie within [0.5, 10]")
    if Ts is None:
        if vs is not None:
            raise InputError("friction.stribeck_velocity", vs,
                             "needs friction.static_friction_torque (the breakaway torque T_s)")
        return
    if not (math.isfinite(Ts) and Ts >= coulomb_torque):
        raise InputError("friction.static_friction_torque", Ts, "must be finite and >= friction.coulomb_torque "
                         f"= {coulomb_torque:g} N·m (the breakaway level is at least the kinetic one)")
    if vs is None:
        raise InputError("friction.stribeck_velocity", None,
                         "is required with friction.static_friction_torque: a Stribeck velocity v_s > 0 rad/s")
    if not (math.isfinite(vs) and vs > 0):
        raise InputError("friction.stribeck_velocity", vs, "must be finite and > 0 rad/s")
    excess = Ts - coulomb_torque
    if excess > 0 and inertia * vs / excess < MIN_PERIOD:
        raise InputError("friction.stribeck_velocity", vs,
                         f"the Stribeck time scale J v_s/(T_s − T_c) = {inertia * vs / excess:.3g} s is "
                         f"below {MIN_PERIOD:g} s (J = {inertia:.3g} kg·m²)")


def check_time_scales(inertia: float, damper: ClutchDamper, damping: float = 0.0,
                      initial_angle: float | None = None, initial_torque: float = 0.0,
                      extra_friction: float = 0.0) -> None:
    """Refuse a rig whose time scales are absurd, naming the field that makes them so.

    Parameters
    ----------
    inertia : float
        J [kg·m²].
    damper : ClutchDamper
        The damper (its field prefix names the damper's fields).
    damping : float
        C [N·m·s/rad].
    initial_angle, initial_torque, extra_friction : float
        θ_o [rad] (None: the static equilibrium under T_o [N·m] with the extra friction T_c [N·m]),
        for the reference stage.

    Raises
    ------
    InputError
        When the natural period of the stiffest stage, 2π√(J/K_max) (Krak 2016, Section 2,
        objective 2), is below :data:`MIN_PERIOD`; when that of the stage holding θ_o is above
        :data:`MAX_PERIOD`; when the viscous or the stage-proportional time constant, J/C or
        J/(c_s K_max), is below :data:`MIN_PERIOD`.
    """
    seg = damper.segments
    pre = damper.field_prefix
    k_max = float(np.max(np.abs(seg.tk_k) + np.abs(seg.h_k)))
    if k_max > 0:
        period = 2.0 * math.pi * math.sqrt(inertia / k_max)
        if period < MIN_PERIOD:
            field, value = ("inertia.J", inertia) if inertia < SMALL_INERTIA else _stiffest_point(damper)
            raise InputError(field, value, f"with J = {inertia:.3g} kg·m² and the stiffest damper stage "
                             f"K = {k_max:.3g} N·m/rad the natural period 2π√(J/K) is {period:.3g} s, "
                             f"below {MIN_PERIOD:g} s: inertia and stiffness are out of proportion")
        if damping > 0 and inertia / damping < MIN_PERIOD:
            raise InputError("damping.C", damping, f"the viscous time constant J/C = {inertia / damping:.3g} s "
                             f"is below {MIN_PERIOD:g} s (J = {inertia:.3g} kg·m²)")
        if damper.stage_damping * k_max > 0 and inertia / (damper.stage_damping * k_max) < MIN_PERIOD:
            raise InputError(f"{pre}.stage_damping", damper.stage_damping,
                             f"the stage-damping time constant J/(c_s K) = {inertia / (damper.stage_damping * k_max):.3g} s "
                             f"is below {MIN_PERIOD:g} s")
    theta0 = initial_angle
    if theta0 is None:
        try:
            theta0 = static_equilibrium(damper, initial_torque, extra_friction)
        except InputError:
            return  # refused with its own message where the initial state is computed
    k0 = float(damper.stiffness(theta0))
    if k0 > 0:
        period = 2.0 * math.pi * math.sqrt(inertia / k0)
        if period > MAX_PERIOD:
            field, value = ("inertia.J", inertia) if inertia > LARGE_INERTIA else (f"{pre}.elastic", k0)
            raise InputError(field, value, f"the natural period 2π√(J/K_o) of the stage holding the initial "
                             f"angle is {period:.3g} s (J = {inertia:.3g} kg·m², K_o = {k0:.3g} N·m/rad), "
                             f"above {MAX_PERIOD:g} s: the rig would not move in any record")


def check_twist(damper: ClutchDamper, excitation: TorqueTable, extra_friction: float = 0.0,
                initial_angle: float | None = None) -> None:
    """Refuse a torque that would twist the damper by more than half a turn at rest.

    The static angles under the initial and the final torque (:func:`static_equilibrium`; the end
    slopes of the curve are extended) and a given initial angle must lie within
    ±:data:`designcalc.elements.damper.MAX_ANGLE`: a clutch damper never twists that far, and
    the numbers of such a record would be meaningless.
    """
    from ..elements.damper import MAX_ANGLE

    if initial_angle is not None and abs(initial_angle) > MAX_ANGLE:
        raise InputError("initial.theta", initial_angle, f"must lie within ±{MAX_ANGLE:.4g} rad (±180°)")
    for name, torque in (("excitation.initial_torque", excitation.initial_torque),
                         ("excitation.final_torque", excitation.final_torque)):
        try:
            angle = static_equilibrium(damper, torque, extra_friction)
        except InputError:
            continue  # refused with its own message where the state is needed
        if abs(angle) > MAX_ANGLE:
            raise InputError(name, torque, f"would twist the damper to {angle:.3g} rad at rest, beyond ±{MAX_ANGLE:.4g} rad "
                             "(half a turn): the torque is out of proportion with the damper curve")


def _stiffest_point(damper: ClutchDamper) -> tuple[str, float]:
    """(field, value) of the torque breakpoint that makes the damper's stiffest interval of T_K:
    of its two ends, the one with the larger torque."""
    x, y = damper.elastic_angles, damper.elastic_torques
    dx = np.diff(x)
    slopes = np.where(dx > 0, np.diff(y) / np.where(dx > 0, dx, 1.0), 0.0)
    i = int(np.argmax(np.abs(slopes)))
    i = i if abs(y[i]) > abs(y[i + 1]) else i + 1
    return f"{damper.field_prefix}.elastic[{i}][1]", float(y[i])


def equation_of_motion(theta, theta_dot, torque, segment, slip, inertia, damping, stage_damping, table):
    """Angular acceleration θ̈ [rad/s²] of the single-inertia rig on one segment of its damper.

    Parameters
    ----------
    theta, theta_dot : float or ndarray
        Angle θ [rad] and velocity θ̇ [rad/s].
    torque : float or ndarray
        Excitation T(t) [N·m].
    segment : int
        Segment j of the damper's segment table that holds θ.
    slip : int
        Slip direction s ∈ {−1, +1} (the sign of θ̇ that the friction opposes).
    inertia, damping, stage_damping : float
        J [kg·m²], C [N·m·s/rad], c_s [s].
    table : tuple of ndarray
        (edges, tk_a, tk_k, h_a, h_k) of :class:`designcalc.elements.damper.SegmentTable`, ``h_a``
        including any extra constant friction T_c.

    Notes
    -----
    Krak 2016, Eq. 15 with the damper torque of Eq. 16 (Ψ = sgn) and the stage-proportional
    damping of Saleh 2015, Eq. 11, on segment j where T_K = a_j + K_j θ and H + T_c = h_a,j + h_k,j θ::

        J θ̈ = T(t) − C θ̇ − T_K(θ) − s (H(θ) + T_c) − c_s K_D(θ) θ̇,   K_D = K_j

    Valid while slipping (s ≠ 0) inside segment j; at rest the friction is set-valued and the rest
    decision of :mod:`designcalc.sdof.events` applies instead.
    """
    _, tk_a, tk_k, h_a, h_k = table
    j = segment
    return (torque - (damping + stage_damping * tk_k[j]) * theta_dot - (tk_a[j] + tk_k[j] * theta)
            - slip * (h_a[j] + h_k[j] * theta)) / inertia  # Eq. (15), Krak 2016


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
