"""Datasheet stages of a clutch damper, converted to the breakpoint curves of :class:`ClutchDamper`.

A datasheet describes a clutch damper by its stages rather than by breakpoints (Krak 2016, Fig. 1):
a clearance (free play) from θ_c− ≤ 0 to θ_c+ ≥ 0 [rad], then on each side the stages in order
outward, each with a stiffness K_j [N·m/rad], the angle θ_j where it ends [rad], a Coulomb
hysteresis amplitude H_j [N·m] and an optional preload P_j [N·m], a torque jump at the start of the
stage. This module turns such a list into the two piecewise-linear curves of
:class:`~designcalc.elements.damper.ClutchDamper`:

* the elastic torque T_K(θ) (Krak 2016, Eq. 17): zero inside the clearance and at its ends,
  continuous except at the preload jumps; on a drive stage that starts at θ_(j−1) with torque
  T_(j−1) (after its preload) T_K = T_(j−1) + K_j (θ − θ_(j−1)), on a coast stage the same with
  θ < θ_(j−1) and the preload counted negative. The last stage's slope extends beyond its end
  (the stopper, as for the breakpoint form);
* the hysteresis amplitude H(θ) (Krak 2016, Eq. 18, corrected), constant on each stage: a
  piecewise-constant curve, a step (two breakpoints at one angle, as a preload of T_K) at every
  boundary where the amplitude changes, held constant beyond the outermost ends.

A preload of zero adds no breakpoint, so Krak's stage numbering (a preload counts as a stage of
zero width) sees a stage II only where the datasheet has a jump.

Torques at the stage ends are rounded to 15 significant digits: the unit conversions (deg → rad
of the stiffness and of the angles) leave a residue of about 1e-16 relative, and a stage of
40 N·m/deg over 7.5° would otherwise end at 299.99999999999994 N·m instead of the 300 N·m a
designer writes in the breakpoint form. The rounding changes a torque by at most 5e-16 relative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from ..errors import InputError
from .damper import MAX_ANGLE

#: breakpoints closer than this [rad] are refused (as by ClutchDamper: give equal angles for a jump)
MIN_WIDTH = 1e-9


@dataclass(frozen=True)
class DamperStage:
    """One stage of a datasheet, counted outward from the clearance.

    Parameters
    ----------
    stiffness : float
        Stage stiffness K_j = dT_K/dθ [N·m/rad], finite and > 0.
    end : float
        Angle θ_j where the stage ends [rad] (the case file's ``to``): beyond the previous stage's
        end, positive on the drive side, negative on the coast side.
    hysteresis : float
        Coulomb hysteresis amplitude H_j [N·m] ≥ 0 on the stage (T = T_K ± H).
    preload : float
        Torque jump P_j [N·m] ≥ 0 at the start of the stage (upward on the drive side, downward on
        the coast side).
    """

    stiffness: float
    end: float
    hysteresis: float = 0.0
    preload: float = 0.0


@dataclass(frozen=True)
class StageCurves:
    """The breakpoint curves of a stage description and where each breakpoint comes from.

    Attributes
    ----------
    elastic : list of (float, float)
        Breakpoints (θ [rad], T_K [N·m]) of the elastic torque, coast to drive.
    hysteresis : list of (float, float)
        Breakpoints (θ [rad], H [N·m]) of the hysteresis amplitude, coast to drive.
    elastic_fields : list of (str, str)
        For each elastic breakpoint the fields that set its angle and its torque
        (``("damper.drive[1].to", "damper.drive[1].stiffness")``).
    segment_fields : list of str
        For each interval between two elastic breakpoints of distinct angles the field that sets
        its slope (a stage's ``stiffness``; a clearance end for the clearance).
    """

    elastic: list
    hysteresis: list
    elastic_fields: list
    segment_fields: list


def _decimal(torque: float) -> float:
    """The torque rounded to 15 significant digits (see the module docstring)."""
    return float(f"{torque:.15g}")


def _check(value: float, field: str, allowed: str, ok) -> None:
    if not (math.isfinite(value) and ok(value)):
        raise InputError(field, value, allowed)


def _side(stages: Sequence[DamperStage], start: float, sign: int, name: str):
    """Points (θ, T_K, angle field, torque field) of one side, outward from the clearance end
    ``start``, and the (lower, upper, H) of its stages."""
    word = "drive" if sign > 0 else "coast"
    if not stages:
        raise InputError(name, [], f"needs at least one stage on the {word} side ([[{name}]] tables)")
    points = []
    pieces = []
    theta, torque = start, 0.0
    for k, st in enumerate(stages):
        here = f"{name}[{k}]"
        _check(st.stiffness, f"{here}.stiffness", "the stage stiffness must be finite and > 0 "
               "(a per-angle unit: N*m/deg, N*m/rad)", lambda v: v > 0)
        _check(st.hysteresis, f"{here}.hysteresis", "the hysteresis must be a finite torque >= 0",
               lambda v: v >= 0)
        _check(st.preload, f"{here}.preload", "the preload must be a finite torque >= 0 (its sign follows "
               "the side: upward on drive, downward on coast)", lambda v: v >= 0)
        previous = "the clearance's drive end" if k == 0 and sign > 0 else (
            "the clearance's coast end" if k == 0 else "the previous stage's end")
        if not math.isfinite(st.end) or sign * (st.end - theta) < MIN_WIDTH:
            rel = "above" if sign > 0 else "below"
            raise InputError(f"{here}.to", st.end, f"must be beyond {previous} ({math.degrees(theta):.6g} deg) on "
                             f"the {word} side: {rel} it by more than {MIN_WIDTH:g} rad"
                             + ("; coast angles are negative and decrease outward" if sign < 0 else ""))
        if abs(st.end) > MAX_ANGLE:
            raise InputError(f"{here}.to", st.end, f"a stage end must lie within ±{MAX_ANGLE:.4g} rad (±180°): a "
                             "clutch damper never twists by half a turn")
        if st.preload > 0:  # Krak 2016, Fig. 1: a preload is a jump of T_K at the stage's start
            torque = _decimal(torque + sign * st.preload)
            angle_field = points[-1][2] if points else None
            points.append((theta, torque, angle_field, f"{here}.preload"))
        torque = _decimal(torque + st.stiffness * (st.end - theta))  # Eq. 17: linear on the stage
        points.append((st.end, torque, f"{here}.to", f"{here}.stiffness"))
        lo, hi = sorted((theta, st.end))
        pieces.append((lo, hi, st.hysteresis))
        theta = st.end
    return points, pieces


def stage_curves(clearance: tuple[float, float], drive: Sequence[DamperStage], coast: Sequence[DamperStage],
                 clearance_hysteresis: float = 0.0, prefix: str = "damper") -> StageCurves:
    """Breakpoint curves T_K(θ) and H(θ) of a damper given by its datasheet stages.

    Parameters
    ----------
    clearance : (float, float)
        Coast and drive ends (θ_c−, θ_c+) of the clearance [rad], θ_c− ≤ 0 ≤ θ_c+; equal ends: no
        clearance. T_K = 0 between them.
    drive, coast : sequence of DamperStage
        The stages of each side, outward from the clearance (at least one per side).
    clearance_hysteresis : float
        Hysteresis amplitude H_0 [N·m] ≥ 0 inside the clearance (only with a clearance).
    prefix : str
        Name of the damper's table in error messages (``"damper"``, ``"couplings[2].damper"``).

    Returns
    -------
    StageCurves
        The breakpoints (for :meth:`ClutchDamper.from_breakpoints`) and the field of each.

    Raises
    ------
    InputError
        Naming the field (``damper.drive[1].to``) of a value that breaks a rule: a stage end not
        beyond the previous one, a stiffness ≤ 0, a negative hysteresis or preload, a clearance
        that does not hold θ = 0.

    Notes
    -----
    T_K is the elastic torque of Krak 2016, Eq. 17, H the hysteresis amplitude of Eq. 18
    (corrected), both piecewise linear in θ; here T_K has the slope K_j on stage j and H the
    constant H_j (see the module docstring). The transmitted torque is T_K + H sgn(θ̇) (Eq. 16).

    References
    ----------
    Krak, M. D., Dreyer, J. T., and Singh, R., "Step-response of a torsional device with multiple
    discontinuous non-linearities: Formulation of a vibratory experiment," 2016.
    """
    lo, hi = (float(c) for c in clearance)
    _check(lo, f"{prefix}.clearance[0]", "the clearance's coast end must be a finite angle <= 0", lambda v: v <= 0)
    _check(hi, f"{prefix}.clearance[1]", "the clearance's drive end must be a finite angle >= 0", lambda v: v >= 0)
    if 0 < hi - lo < MIN_WIDTH:
        raise InputError(f"{prefix}.clearance[1]", hi, f"the clearance ends are closer than {MIN_WIDTH:g} rad: "
                         "give equal ends for no clearance")
    for i, end in enumerate((lo, hi)):
        if abs(end) > MAX_ANGLE:
            raise InputError(f"{prefix}.clearance[{i}]", end, f"must lie within ±{MAX_ANGLE:.4g} rad (±180°)")
    _check(clearance_hysteresis, f"{prefix}.clearance_hysteresis", "must be a finite torque >= 0",
           lambda v: v >= 0)
    if hi == lo and clearance_hysteresis != 0:
        raise InputError(f"{prefix}.clearance_hysteresis", clearance_hysteresis,
                         "there is no clearance (its two ends are equal), so a clearance hysteresis acts "
                         "nowhere: leave it out or give the clearance a width")
    d_points, d_pieces = _side(drive, hi, +1, f"{prefix}.drive")
    c_points, c_pieces = _side(coast, lo, -1, f"{prefix}.coast")
    ends = [(lo, 0.0, f"{prefix}.clearance[0]", f"{prefix}.clearance[0]")]
    if hi > lo:
        ends.append((hi, 0.0, f"{prefix}.clearance[1]", f"{prefix}.clearance[1]"))
    points = c_points[::-1] + ends + d_points
    # a preload's inner point takes its angle from the clearance end or the previous stage's end
    points = [(x, y, fa or (f"{prefix}.clearance[0]" if x == lo else f"{prefix}.clearance[1]"), ft)
              for x, y, fa, ft in points]
    if hi == lo:  # no clearance: the point T_K(θ_c) = 0 is kept only where the curve needs it
        same = [n for n, p in enumerate(points) if p[0] == lo]
        if len(same) == 3:  # a preload on both sides: T_K jumps from the coast to the drive preload
            del points[same[1]]
        elif len(same) == 1 and coast[0].stiffness == drive[0].stiffness:  # one stage through θ_c
            del points[same[0]]
    elastic = [(x, y) for x, y, _, _ in points]
    fields = [(fa, ft) for _, _, fa, ft in points]
    # the slope of an interval is set by its end farther from the clearance
    segment_fields = [fields[i + 1][1] if elastic[i + 1][0] > 0 else fields[i][1]
                      for i in range(len(elastic) - 1) if elastic[i + 1][0] > elastic[i][0]]
    pieces = c_pieces[::-1] + ([(lo, hi, float(clearance_hysteresis))] if hi > lo else []) + d_pieces
    merged: list = []  # equal amplitudes on neighbouring stages: no step between them
    for a, b, h in pieces:
        if merged and merged[-1][2] == h:
            merged[-1][1] = b
        else:
            merged.append([a, b, h])
    hysteresis = []
    for a, b, h in merged:  # Eq. 18 with H constant on each stage: a step at each boundary
        hysteresis += [(a, h), (b, h)]
    return StageCurves(elastic=elastic, hysteresis=hysteresis, elastic_fields=fields,
                       segment_fields=segment_fields)
