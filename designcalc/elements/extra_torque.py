"""Extra torque terms of the single-inertia rig: the library of the diagnosis' discovered terms.

A case may add resisting torques outside the physical vocabulary (``[[extra_torque]]`` tables of an
``sdof-step`` case, docs/case-format.md): the equation of motion (Krak 2016, Eq. 15) becomes

    J θ̈ + C θ̇ + T_D(θ, θ̇) + T_c sgn θ̇ + Σ_i c_i φ_i(θ, θ̇) = T(t)

with each term a coefficient c_i ≥ 0 [its unit] times a basis function φ_i built from θ, θ̇,
sgn θ̇, the elastic torque T_K(θ), the angle and the stage membership 1_S(θ) (products up to the
second order, an exponential velocity scale). Every term resists the motion (it dissipates:
φ_i θ̇ ≥ 0), so c_i ≥ 0 is required. These are data-driven terms, not named mechanisms: the
diagnosis fits them when its vocabulary leaves structure in a record (``extension`` in
diagnosis.json) and says so.

Two kinds, by how they enter the solvers:

* **friction terms** sgn θ̇·g(θ) with g ≥ 0 piecewise linear: ``load_friction`` (g = |T_K(θ)|, a
  friction proportional to the transmitted load), ``angle_friction`` (g = |θ|) and
  ``stage_friction`` (g = 1 on one stage). They act like the damper's hysteresis H(θ): at rest
  they widen the stick band as H does. They are folded exactly into the damper's H curve
  (:func:`fold_friction`: H'(θ) = H(θ) + c g(θ), breakpoints where T_K, H or g have one, or
  where T_K changes sign), so the closed-form solver still applies;
* **velocity terms**, which vanish at θ̇ = 0 and so leave every decision at rest unchanged:
  ``cubic_damping`` θ̇³, ``load_damping`` θ̇|T_K(θ)|, ``angle_damping`` θ̇|θ|,
  ``stage_viscous`` θ̇·1_S(θ) and ``friction_rise`` sgn θ̇·(1 − exp(−|θ̇|/v₀)) (a friction that
  builds up with speed over the velocity scale v₀). They are evaluated in the slip equation of the
  located segments (:mod:`designcalc.sdof.located`) from the array of :func:`velocity_array`.

Validity: c ≥ 0; a friction term is exact for |θ| ≤ π (the largest twist of a damper,
:data:`designcalc.elements.damper.MAX_ANGLE`; H' is held beyond).
Chain cases have no extra torque terms.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .damper import MAX_ANGLE

#: an added breakpoint of a folded H (a zero of T_K, θ = 0, ±π) within this distance [rad] of a
#: breakpoint of the damper is that breakpoint (the damper refuses closer ones unless equal)
MIN_SPACING = 1e-8

#: friction terms (folded into H) and velocity terms (located segments): name -> (expression,
#: unit of the coefficient, kind, words). The names are a contract (case files, diagnosis.json).
TERMS = {
    "load_friction": ("sgn(θ̇)·|T_K(θ)|", "-", "friction",
                      "a friction proportional to the torque the damper transmits"),
    "angle_friction": ("sgn(θ̇)·|θ|", "N·m/rad", "friction",
                       "a friction growing with the twist angle"),
    "stage_friction": ("sgn(θ̇)·1_S(θ)", "N·m", "friction",
                       "an extra constant friction in one stage"),
    "cubic_damping": ("θ̇³", "N·m·s³/rad³", "velocity",
                      "a loss growing with the cube of the speed"),
    "load_damping": ("θ̇·|T_K(θ)|", "s/rad", "velocity",
                     "a viscous loss proportional to the torque the damper transmits"),
    "angle_damping": ("θ̇·|θ|", "N·m·s/rad²", "velocity",
                      "a viscous loss growing with the twist angle"),
    "stage_viscous": ("θ̇·1_S(θ)", "N·m·s/rad", "velocity",
                      "an extra viscous loss in one stage"),
    "friction_rise": ("sgn(θ̇)·(1 − exp(−|θ̇|/v₀))", "N·m", "velocity",
                      "a friction that builds up with speed over the velocity scale v₀"),
}
#: terms that need a stage label / a velocity scale v₀ [rad/s]
STAGED = ("stage_friction", "stage_viscous")
WITH_VELOCITY = ("friction_rise",)
#: the code of each velocity term in :func:`velocity_array` (read by designcalc.sdof.located)
VELOCITY_CODES = {"cubic_damping": 1, "load_damping": 2, "angle_damping": 3, "stage_viscous": 4,
                  "friction_rise": 5}


@dataclass(frozen=True)
class ExtraTerm:
    """One extra torque term c·φ(θ, θ̇) (see the module docstring).

    Attributes
    ----------
    term : str
        A name of :data:`TERMS`.
    coefficient : float
        c ≥ 0 in the term's unit (``TERMS[term][1]``, SI).
    stage : str or None
        The stage label (Krak's short name, e.g. ``"II+"``) of a stage term; None otherwise.
    velocity : float or None
        v₀ [rad/s] > 0 of ``friction_rise``; None otherwise.
    """

    term: str
    coefficient: float
    stage: str | None = None
    velocity: float | None = None

    @property
    def kind(self) -> str:
        return TERMS[self.term][2]

    @property
    def unit(self) -> str:
        return TERMS[self.term][1]

    @property
    def expression(self) -> str:
        """The term written out, e.g. ``"0.031 · sgn(θ̇)·|T_K(θ)|"`` (coefficient in its unit)."""
        text = TERMS[self.term][0].replace("1_S", f"1_{self.stage}") if self.stage else TERMS[self.term][0]
        if self.velocity is not None:
            text = text.replace("v₀", f"{self.velocity:.4g} rad/s")
        return text

    @property
    def label(self) -> str:
        return f"{self.term}[{self.stage}]" if self.stage else self.term

    def row(self) -> dict:
        """The case file's ``[[extra_torque]]`` table of the term (SI numbers)."""
        out = {"term": self.term, "coefficient": float(self.coefficient)}
        if self.stage is not None:
            out["stage"] = self.stage
        if self.velocity is not None:
            out["velocity"] = float(self.velocity)
        return out


def check_term(term: ExtraTerm, field: str, damper=None) -> None:
    """Refuse a term with an unknown name, a negative or non-finite coefficient, a missing or
    unknown stage or a missing v₀: :class:`InputError` naming ``field`` (e.g. ``extra_torque[1]``)."""
    if term.term not in TERMS:
        raise InputError(f"{field}.term", term.term, f"must be one of {', '.join(TERMS)}")
    if not (math.isfinite(term.coefficient) and term.coefficient >= 0):
        unit = "" if term.unit == "-" else f" {term.unit}"
        raise InputError(f"{field}.coefficient", term.coefficient,
                         f"must be a finite coefficient >= 0{unit} (the term resists the motion)")
    if term.term in STAGED:
        if term.stage is None:
            raise InputError(f"{field}.stage", None, f"{term.term} needs the stage it acts in, e.g. 'II+'")
        if damper is not None:
            labels = [s.short for s in damper.stages if not s.preload]
            if term.stage not in labels:
                raise InputError(f"{field}.stage", term.stage, f"must be a stage of the damper: {', '.join(labels)}")
    elif term.stage is not None:
        raise InputError(f"{field}.stage", term.stage, f"{term.term} acts everywhere: give no stage")
    if term.term in WITH_VELOCITY:
        if term.velocity is None or not (math.isfinite(term.velocity) and term.velocity > 0):
            raise InputError(f"{field}.velocity", term.velocity, "must be a velocity scale v0 > 0 rad/s")
    elif term.velocity is not None:
        raise InputError(f"{field}.velocity", term.velocity, f"{term.term} has no velocity scale: give none")


def stage_interval(damper, label: str) -> tuple[float, float]:
    """[lower, upper) [rad] of the damper's stage ``label`` (Krak's short name)."""
    for s in damper.stages:
        if s.short == label and not s.preload:
            return float(s.lower), float(s.upper)
    raise InputError("extra_torque.stage", label, "must be a stage of the damper")


def _g(damper, term: ExtraTerm, theta: float, side: int) -> float:
    """g(θ∓) (side −1: left limit, +1: right limit) of a friction term sgn θ̇·g(θ)."""
    if term.term == "load_friction":
        tk_l, _, tk_r, _ = damper.limits_at(theta)
        return abs(tk_l if side < 0 else tk_r)
    if term.term == "angle_friction":
        return abs(theta)
    lo, hi = stage_interval(damper, term.stage)
    return 1.0 if (lo < theta < hi or (side > 0 and theta == lo) or (side < 0 and theta == hi)) else 0.0


def fold_friction(damper, terms) -> object:
    """The damper with the friction terms among ``terms`` folded into its hysteresis curve:
    H'(θ) = H(θ) + Σ c g(θ) exactly (breakpoints at every breakpoint of T_K and H, at the zeros of
    T_K inside a segment, at θ = 0, at the stage edges and at ±π (:data:`MAX_ANGLE`), beyond which
    H' is held; a jump where T_K, H or g jumps). The damper
    itself when there are none."""
    frictions = [t for t in terms if t.kind == "friction" and t.coefficient != 0.0]
    if not frictions:
        return damper
    seg = damper.segments
    edges = seg.edges
    extra = {0.0, min(-MAX_ANGLE, float(edges[0])), max(MAX_ANGLE, float(edges[-1]))}
    for j in range(len(seg.tk_a)):  # zeros of T_K inside segment j
        if seg.tk_k[j] != 0.0:
            z = -seg.tk_a[j] / seg.tk_k[j]
            lo = edges[j - 1] if j > 0 else -math.inf
            hi = edges[j] if j < len(edges) else math.inf
            if lo < z < hi:
                extra.add(float(z))
    for t in frictions:
        if t.term == "stage_friction":
            lo, hi = stage_interval(damper, t.stage)
            extra |= {a for a in (lo, hi) if math.isfinite(a)}
    # the damper's breakpoints always; another point only when it is not within rounding of one
    # (a zero of T_K at an edge): the damper refuses breakpoints closer than 1e-9 rad
    kept = sorted(set(float(a) for a in edges)
                  | {a for a in extra if np.min(np.abs(edges - a)) >= MIN_SPACING})
    angles, torques = [], []
    for a in kept:
        _, h_l, _, h_r = damper.limits_at(a)
        left = h_l + sum(t.coefficient * _g(damper, t, a, -1) for t in frictions)
        right = h_r + sum(t.coefficient * _g(damper, t, a, +1) for t in frictions)
        angles.append(a)
        torques.append(left)
        if right != left:
            angles.append(a)
            torques.append(right)
    return dataclasses.replace(damper, hysteresis_angles=np.array(angles), hysteresis_torques=np.array(torques))


def velocity_array(damper, terms) -> np.ndarray:
    """The velocity terms among ``terms`` as rows (code, c, p1, p2) for the located segments:
    the stage interval [p1, p2) [rad] of ``stage_viscous``, v₀ [rad/s] in p1 of ``friction_rise``;
    shape (0, 4) without any."""
    rows = []
    for t in terms:
        if t.kind != "velocity" or t.coefficient == 0.0:
            continue
        p1 = p2 = 0.0
        if t.term == "stage_viscous":
            p1, p2 = stage_interval(damper, t.stage)
        elif t.term == "friction_rise":
            p1 = float(t.velocity)
        rows.append((float(VELOCITY_CODES[t.term]), float(t.coefficient), p1, p2))
    return np.array(rows, dtype=float).reshape(-1, 4)
