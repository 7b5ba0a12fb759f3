"""``hysteresis_asymmetry``: the damper friction differs between its drive and coast sides, H(θ)
scaled by s_d [-] for θ > 0 and by s_c [-] for θ < 0, both relative to the case (nominal 1).

Convention (the side of a point is the sign of its angle, the clearance split at θ = 0): the
hysteresis breakpoints at θ < 0 are multiplied by s_c, those at θ > 0 by s_d, H stays linear
between breakpoints and held beyond its ends. A breakpoint at θ = 0 is inserted where the table
has none (H(0) interpolated, or the held end value), so that each side keeps its own factor up to
θ = 0; the single breakpoint at θ = 0 takes the mean factor (s_d + s_c)/2 (H continuous there, the
clearance's friction ramping from s_c H to s_d H across it); a jump of H at θ = 0 (two breakpoints
there) keeps its left point on the coast side (s_c) and its right point on the drive side (s_d).
Since H stays linear between breakpoints, the factor blends from s_c to s_d over the two H
segments adjacent to θ = 0 (to the nearest breakpoints on either side: the clearance ends for the
usual table, further when H has no breakpoint there, e.g. a table constant from the clearance
through stage I+); beyond them each side has its own factor exactly.
s_d = s_c = k is :mod:`.hysteresis_level` with factor k up to that one inserted breakpoint (the
same function H): the symmetric case, which the evidence rule prefers for its one parameter
fewer. A second-stage mechanism (:attr:`~.base.Mechanism.second_stage`): since it nests
``hysteresis_level`` it is fitted only when the first-stage vocabulary leaves the record not
explained, so that a record the symmetric model explains is never described by the richer one.

Only the damper's own friction is scaled: a chain clutch's ``coulomb_torque`` T_c (which the case
reader adds to its H, :attr:`Context.coulomb_torque`) and a fitted ``coulomb_friction`` addition
stay symmetric. The build adds (s(θ) − 1)·(H_case(θ) − T_c) to the model's H, so that it combines
exactly with ``coulomb_friction`` (a constant added to H) and ``stiffness_error`` (H untouched).

Case key: the whole hysteresis table, ``[damper] hysteresis`` (sdof-step) or the chain clutch's
``damper.hysteresis`` (a list value replaces the whole field): the case's breakpoints with the
point at 0, each torque s(θ_j)·(H_j − T_c)/k_case [N·m] with k_case the case's
``hysteresis_scale`` (which the reader multiplies in again). No per-side key exists in the case
format; a damper given as datasheet stages (``clearance``, ``[[damper.drive]]``, ...) has no
``hysteresis`` field, so its extended case cannot be written this way (the writer refuses it).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .base import Candidate, Context, Mechanism, ParameterSpec, damper_key, grid, register, set_damper


def with_zero_breakpoint(angles, torques) -> tuple[np.ndarray, np.ndarray]:
    """The hysteresis table (angles [rad], H [N·m]) with a breakpoint at θ = 0 (H(0) linear
    between its neighbours, or the held end value); unchanged when it has one already."""
    x = np.asarray(angles, dtype=float)
    y = np.asarray(torques, dtype=float)
    if np.any(x == 0.0):
        return x.copy(), y.copy()
    i = int(np.searchsorted(x, 0.0))  # x[i-1] < 0 < x[i]
    if i == 0:
        h0 = y[0]
    elif i == len(x):
        h0 = y[-1]
    else:
        h0 = y[i - 1] + (y[i] - y[i - 1]) * (0.0 - x[i - 1]) / (x[i] - x[i - 1])
    return np.insert(x, i, 0.0), np.insert(y, i, float(h0))


def side_factors(angles, drive: float, coast: float) -> np.ndarray:
    """The factor of each breakpoint: ``coast`` for θ < 0, ``drive`` for θ > 0; a single point at
    θ = 0 takes the mean, a jump at θ = 0 its left point ``coast`` and its right point ``drive``."""
    x = np.asarray(angles, dtype=float)
    s = np.where(x < 0.0, coast, drive).astype(float)
    at0 = np.nonzero(x == 0.0)[0]
    if len(at0) == 1:
        s[at0[0]] = 0.5 * (drive + coast)
    elif len(at0) == 2:
        s[at0[0]], s[at0[1]] = coast, drive
    return s


def asymmetric_table(angles, torques, drive: float, coast: float, base: float = 0.0):
    """(angles, torques) of the hysteresis table with its friction above ``base`` [N·m] (a
    symmetric Coulomb torque inside H) scaled by side: base + s(θ_j)·(H_j − base), with the
    breakpoint at θ = 0 (:func:`with_zero_breakpoint`, :func:`side_factors`)."""
    x, y = with_zero_breakpoint(angles, torques)
    return x, base + side_factors(x, drive, coast) * (y - base)


def candidates(model, ctx: Context) -> list[Candidate]:
    """One candidate, s_d and s_c [-] each from 0 to 5 (hysteresis_level's range), when the
    damper has a friction of its own (H above the clutch's Coulomb torque); none otherwise."""
    nominal = model.damper
    t_c = float(ctx.coulomb_torque)
    x0, y0 = with_zero_breakpoint(nominal.hysteresis_angles, nominal.hysteresis_torques)
    friction = np.maximum(y0 - t_c, 0.0)  # the damper's own friction (the case's table × its scale)
    if not np.any(friction > 0):
        return []
    base = ctx.hysteresis_scale  # > 0 here: H − T_c = k_case·H_table is not all zero
    start = grid(0.0, 3.0, 1.0, 5)
    specs = (ParameterSpec("hysteresis_drive_scale", "-", 0.0, 5.0, 1.0, start),
             ParameterSpec("hysteresis_coast_scale", "-", 0.0, 5.0, 1.0, start))
    key = damper_key(model, "hysteresis")

    def build(m, v):
        d = m.damper
        s = side_factors(x0, float(v[0]), float(v[1]))
        x, y = with_zero_breakpoint(d.hysteresis_angles, d.hysteresis_torques)
        if np.array_equal(x, x0):  # the case's breakpoints (possibly a constant added): add the change
            y = y + (s - 1.0) * friction
        else:  # another mechanism moved the breakpoints: scale the friction above T_c
            x, y = asymmetric_table(d.hysteresis_angles, d.hysteresis_torques, float(v[0]), float(v[1]), t_c)
        return set_damper(m, dataclasses.replace(d, hysteresis_angles=x, hysteresis_torques=np.maximum(y, 0.0)))

    def patch(v):
        s = side_factors(x0, float(v[0]), float(v[1]))
        return {key: [[float(a), float(h)] for a, h in zip(x0, s * friction / base)]}

    return [Candidate("hysteresis_asymmetry", specs, build, patch)]


MECHANISM = register(Mechanism(
    name="hysteresis_asymmetry",
    label="drive/coast hysteresis asymmetry",
    candidates=candidates,
    equation=r"T_{D} = T_{K}(\theta) + s(\theta)\,H(\theta)\,\Psi(\dot{\theta}),\quad "
             r"s = s_{d}\ (\theta > 0),\ s = s_{c}\ (\theta < 0)",
    description="the damper hysteresis scaled by the fitted factor s_d [-] on the drive side (theta > 0) and "
                "s_c [-] on the coast side (theta < 0), the breakpoint at theta = 0 by their mean",
    citation="DERIVED: an asymmetric friction of the damper's drive and coast sides (Krak 2016, Eq. 16 with "
             "a factor per side)",
    status="DERIVED",
    words="the damper's friction hysteresis differs between the drive and the coast side: one side rubs more "
          "(or less) than the case says, the other by another factor",
    validity="the case's hysteresis curve H(θ) scaled by s_d for θ > 0 and s_c for θ < 0, each from 0 to 5, the "
             "clearance split at θ = 0 (mean factor there, blended to the nearest H breakpoints), identifiable only when the motion visits both sides "
             "and a damper without hysteresis has no candidate",
    excludes=("hysteresis_level",),  # s_d = s_c is hysteresis_level: the two never combine
    second_stage=True,  # it nests hysteresis_level: tried only when the first stage does not explain
))
