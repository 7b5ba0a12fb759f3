"""Variants of a clutch damper's elastic curve: a stage's stiffness scaled by a factor.

A stage's stiffness differs from the nominal curve by a factor f [-] (a stiffness error, a
supplier's tolerance, a design variant). The breakpoint *angles* are kept. The stage's slope is
multiplied by f about its pivot, the end of the stage nearest to θ = 0 (its lower end on the
drive side, its upper end on the coast side, θ = 0 itself for a stage that holds θ = 0 without a
clearance), so the curve between θ = 0 and the stage is unchanged. The part of the curve beyond the
stage (further from θ = 0) is shifted by the torque change at the stage's outer end, so T_K stays
continuous, every other stage keeps its stiffness and every preload keeps its jump height. The
hysteresis H(θ) is not changed.

A stage is named by its short label (``"III+"``, ``"I-"``: one side, :attr:`Stage.short`) or by
its number (``1``: stage I on both sides, e.g. the pre-damper K_I = ε K_I,ref of Li 2015, Fig. 5).

The stage beyond the last (or before the first) breakpoint is the extension of the end interval
(Krak 2016, Fig. 1; :class:`designcalc.elements.damper.ClutchDamper` extends the end slopes), so
scaling the end interval scales its extension as well; the extension itself cannot be named on its
own.

Used by the ``stiffness_error`` mechanism of the model-discrepancy diagnosis, the
``[damper] stage_stiffness_scale`` case key and the pre-damper sweep of a chain.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .damper import ClutchDamper
from ..errors import InputError


def scalable_stages(damper: ClutchDamper) -> list[str]:
    """Short labels (``"III+"``) of the stages whose stiffness can be scaled: finite positive
    stiffness, not a preload jump and bounded by two breakpoints."""
    return [s.short for s in damper.stages
            if not s.preload and s.stiffness > 0 and math.isfinite(s.lower) and math.isfinite(s.upper)]


def scale_stage_stiffness(damper: ClutchDamper, stage: str | int, factor: float,
                          field: str = "damper.stage_stiffness_scale") -> ClutchDamper:
    """A copy of ``damper`` whose stage ``stage`` has stiffness ``factor`` × nominal.

    Parameters
    ----------
    damper : ClutchDamper
        Nominal damper.
    stage : str or int
        Short stage label as in :attr:`designcalc.elements.damper.Stage.short` (``"III+"``,
        ``"I-"``: one stage), or a stage number (``1``: stage I on the drive and the coast side,
        every scalable stage of that number).
    factor : float
        Stiffness factor f ≥ 0 [-].
    field : str
        Field name used in error messages.

    Returns
    -------
    ClutchDamper
        The damper with the scaled stage(s) (see the module docstring for how the breakpoints
        move).
    """
    if not (math.isfinite(factor) and factor >= 0):
        raise InputError(f"{field}[1]", factor, "the stiffness factor must be finite and >= 0")
    allowed = scalable_stages(damper)
    if isinstance(stage, (int, np.integer)) and not isinstance(stage, bool):
        labels = [s.short for s in damper.stages if s.number == int(stage) and s.short in allowed]
        if not labels:
            raise InputError(f"{field}[0]", stage, f"must be the number of a stage with finite positive stiffness "
                                                   f"between two breakpoints, one of {allowed}")
        for label in labels:
            damper = _scale_one(damper, label, factor)
        return damper
    if stage not in allowed:
        raise InputError(f"{field}[0]", stage, f"must name a stage with finite positive stiffness "
                                               f"between two breakpoints, one of {allowed}")
    return _scale_one(damper, stage, factor)


def _scale_one(damper: ClutchDamper, stage: str, factor: float) -> ClutchDamper:
    """:func:`scale_stage_stiffness` of one stage named by its short label (checked)."""
    st = next(s for s in damper.stages if s.short == stage and not s.preload)
    x = damper.elastic_angles
    y = damper.elastic_torques.copy()
    # the interval [x[i], x[i+1]] = [lower, upper]; after a preload jump at `lower` take its upper point
    i = int(np.nonzero(x == st.lower)[0][-1])
    if x[i + 1] != st.upper:  # pragma: no cover - the stage table is built from these points
        raise AssertionError("stage does not match the breakpoints")
    if st.side == "+":
        pivot = st.lower
    elif st.side == "-":
        pivot = st.upper
    else:
        pivot = 0.0
    t_pivot = y[i] + (y[i + 1] - y[i]) * (pivot - x[i]) / (x[i + 1] - x[i])
    new_lo = t_pivot + factor * (y[i] - t_pivot)
    new_hi = t_pivot + factor * (y[i + 1] - t_pivot)
    shift_lo = new_lo - y[i]
    shift_hi = new_hi - y[i + 1]
    y[: i + 1] += shift_lo
    y[i + 1:] += shift_hi
    return dataclasses.replace(damper, elastic_torques=y)
