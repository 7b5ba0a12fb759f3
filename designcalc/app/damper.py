"""Clutch dampers as designers handle them: a measured quasi-static loop fitted to a ``[damper]``
table (:func:`fit_loop_file`, :func:`fit_document`, :func:`damper_toml`) and the dampers of any case
(:func:`case_dampers`); the curves and numbers a plot or a report shows of a damper
(:func:`damper_curves`, :func:`damper_report_data`), computed here so that the plots only draw.

The fit itself is :func:`designcalc.elements.loopfit.fit_loop` (Krak 2016, Eqs. 16–18); this module
reads the file (:mod:`designcalc.files.loop`) and turns the fit into the documents of
``designcalc damper fit``: ``damper_fit.json`` and ``damper.toml`` (the ``[damper]`` breakpoint form of
``docs/case-format.md``, ready to paste into a case). See ``docs/damper-fit.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pathlib import Path

from .._version import __version__
from ..elements.damper import ClutchDamper
from ..elements.loopfit import LoopFit, branch_directions, fit_loop
from ..errors import InputError
from ..files.loop import MeasuredLoop, read_loop
from ..files.toml import dumps

DEG = math.pi / 180.0
#: significant digits of the values written to damper.toml
DIGITS = 6


@dataclass(frozen=True)
class DamperFit:
    """A measured loop and the damper fitted to it."""

    loop: MeasuredLoop
    fit: LoopFit
    curves: "DamperCurves"  # of the fitted damper over the loop's angle range
    residual: np.ndarray  # [N·m] measured torque minus the fitted branch each sample lies on


def fit_loop_file(path: str | Path, stages: int | None = None) -> DamperFit:
    """Read a loop CSV file and fit its damper (``stages`` None: chosen by the BIC).

    Raises
    ------
    InputError
        A bad file or a loop that cannot be fitted, naming the file.
    """
    loop = read_loop(path)
    try:
        fit = fit_loop(loop.angle, loop.torque, stages)
    except InputError as exc:
        raise (exc if exc.source else exc.with_source(loop.source)) from None
    damper = fit.damper()
    direction, _ = branch_directions(loop.angle)
    residual = loop.torque - (damper.elastic_torque(loop.angle) + direction * damper.hysteresis(loop.angle))
    return DamperFit(loop, fit, damper_curves(damper, angle_range=fit.angle_range), residual)


def _round(x: float) -> float:
    return float(f"{x:.{DIGITS}g}") + 0.0  # + 0.0: no "-0.0"


def _q(value: float, unit: str) -> str:
    return f"{_round(value)!r} {unit}"


def damper_table(fit: LoopFit) -> dict:
    """The ``[damper]`` table of a fit: breakpoints as strings with units (deg, N*m)."""
    elastic = [[_q(a / DEG, "deg"), _q(t, "N*m")] for a, t in fit.elastic_breakpoints()]
    hysteresis = [[_q(a / DEG, "deg"), _q(h, "N*m")] for a, h in fit.hysteresis_breakpoints()]
    return {"elastic": elastic, "hysteresis": hysteresis}


def damper_toml(result: DamperFit) -> str:
    """``damper.toml``: a commented ``[damper]`` table ready to paste into a case file."""
    fit = result.fit
    lo, hi = fit.angle_range
    clear = fit.clearance
    header = "\n".join([
        f"Clutch damper fitted by designcalc {__version__} (designcalc damper fit) to the quasi-static loop",
        f"{result.loop.source}: {fit.n_samples} samples, {fit.n_reversals} reversals, measured from "
        f"{lo / DEG:.4g} to {hi / DEG:.4g} deg.",
        f"{fit.n_stages} stages ({'chosen by BIC' if fit.requested is None else 'as requested'}), residual RMS "
        f"{fit.residual_rms:.3g} N*m; clearance: "
        + ("none" if clear is None else f"{clear[0] / DEG:.4g} to {clear[1] / DEG:.4g} deg") + ".",
        "Elastic torque T_K (Krak 2016, Eq. 17) and hysteresis amplitude H (Eq. 18, constant per stage);",
        "beyond the measured range the end slopes are extended (case-file rule): check the stoppers.",
        "Standard errors and the evidence: damper_fit.json.",
    ])
    return dumps({"damper": damper_table(fit)}, header=header)


def _value(value: float, se: float | None, unit: str) -> dict:
    return {"value": value, "unit": unit} if se is None else {"value": value, "se": se, "unit": unit}


def fit_document(result: DamperFit) -> dict:
    """``damper_fit.json``: the stages with standard errors and units, the evidence, the residual."""
    fit = result.fit
    chosen = fit.n_stages
    cands = sorted(fit.candidates, key=lambda e: e.stages)
    best = next(e for e in cands if e.stages == chosen)
    stages = []
    for n, s in enumerate(fit.stages):
        stages.append({
            "index": n + 1,
            "angle_from": _value(s.lower.value / DEG, s.lower.se / DEG, "deg"),
            "angle_to": _value(s.upper.value / DEG, s.upper.se / DEG, "deg"),
            "stiffness": _value(s.stiffness.value * DEG, s.stiffness.se * DEG, "N*m/deg"),
            "preload": None if s.preload is None else _value(s.preload.value, s.preload.se, "N*m"),
            "hysteresis": _value(s.hysteresis.value, s.hysteresis.se, "N*m"),
            "zero_stiffness": s.zero_stiffness,
        })
    clear = fit.clearance
    lo, hi = fit.angle_range
    span = fit.torque_range[1] - fit.torque_range[0]
    return {
        "designcalc_version": __version__,
        "source": result.loop.source,
        "units_in_file": {"angle": result.loop.angle_unit, "torque": result.loop.torque_unit},
        "model": "T = T_K(theta) + H(theta) sgn(dtheta/dt) (Krak 2016, Eqs. 16-18): T_K continuous and "
                 "piecewise linear with preload jumps, H constant per stage; quasi-static (no rate effects)",
        "samples": fit.n_samples,
        "reversals": fit.n_reversals,
        "angle_range": {"from": lo / DEG, "to": hi / DEG, "unit": "deg"},
        "torque_range": {"from": fit.torque_range[0], "to": fit.torque_range[1], "unit": "N*m"},
        "stages_requested": "auto" if fit.requested is None else fit.requested,
        "stages_chosen": chosen,
        "evidence": {
            "criterion": "BIC = n ln(RSS/n) + p ln(n), p = linear parameters + knots (Schwarz 1978); smallest wins",
            "candidates": [{"stages": e.stages, "bic": e.bic, "delta_bic": e.bic - best.bic, "parameters": e.parameters,
                            "residual_rms": _value(e.residual_rms, None, "N*m")} for e in cands],
        },
        "residual_rms": _value(fit.residual_rms, None, "N*m"),
        "residual_rms_share_of_torque_range": fit.residual_rms / span if span > 0 else None,
        "clearance": None if clear is None else {"from": clear[0] / DEG, "to": clear[1] / DEG, "unit": "deg"},
        "elastic_torque_at_zero": (_value(float(fit.elastic_torque(0.0)), None, "N*m") if lo <= 0.0 <= hi else None),
        "stages": stages,
        "damper": damper_table(fit),
    }


def case_dampers(case) -> list[tuple[str, ClutchDamper]]:
    """(label, damper) of every clutch damper of a case: the ``[damper]`` of an ``sdof-step`` or a
    ``rig-sizing`` case, each ``clutch-damper`` coupling of a chain (labelled by its name).

    Raises
    ------
    InputError
        When the case has no clutch damper (``runup-sdof``, a chain without one).
    """
    model = case.model
    damper = getattr(model, "damper", None)
    if isinstance(damper, ClutchDamper):
        return [("damper", damper)]
    out = []
    for c in getattr(model, "couplings", ()) or ():
        d = getattr(c, "damper", None)
        if isinstance(d, ClutchDamper):
            out.append((f"couplings '{c.name}'", d))
    if not out:
        raise InputError("case.model", case.info.model, "the case has no clutch damper ('damper plot' needs an "
                         "sdof-step or rig-sizing case, or a chain with a clutch-damper coupling)", str(case.path or ""))
    return out


@dataclass(frozen=True)
class DamperCurves:
    """The quasi-static curves of a clutch damper over an angle range, as plots draw them
    (Krak 2016, Eqs. 16–18): angles [rad], torques [N·m].

    Attributes
    ----------
    angle_range : (float, float)
        The plotted range [rad].
    loading, unloading : (ndarray, ndarray)
        (θ, T_K + H) with θ increasing and (θ, T_K − H) with θ decreasing.
    elastic : (ndarray, ndarray)
        (θ, T_K) on 800 evenly spaced angles.
    elastic_steps : (ndarray, ndarray)
        (θ, T_K) with each angle twice, the left and the right limit, so that a preload jump is drawn
        vertical.
    breakpoints : ndarray
        The distinct breakpoint angles of T_K [rad].
    """

    angle_range: tuple[float, float]
    loading: tuple[np.ndarray, np.ndarray]
    unloading: tuple[np.ndarray, np.ndarray]
    elastic: tuple[np.ndarray, np.ndarray]
    elastic_steps: tuple[np.ndarray, np.ndarray]
    breakpoints: np.ndarray


def loop_range(damper: ClutchDamper, extra=()) -> tuple[float, float]:
    """Angle range [rad] of the quasi-static plot: the breakpoints (and ``extra`` angles) plus 8 %."""
    pts = np.concatenate([damper.elastic_angles, damper.hysteresis_angles, np.asarray(extra, float)])
    lo, hi = float(np.min(pts)), float(np.max(pts))
    pad = 0.08 * (hi - lo)
    return lo - pad, hi + pad


def damper_curves(damper: ClutchDamper, extra=(), angle_range: tuple[float, float] | None = None) -> DamperCurves:
    """The :class:`DamperCurves` of ``damper`` over ``angle_range`` (default: :func:`loop_range`
    of its breakpoints and the ``extra`` angles [rad])."""
    lo, hi = angle_range if angle_range is not None else loop_range(damper, extra)
    th_l, t_l, th_u, t_u = damper.quasi_static_loop(lo, hi, 600)
    grid = np.linspace(lo, hi, 800)
    steps = np.unique(np.concatenate([grid, th_l]))
    left, right = damper.elastic_limits(steps)
    return DamperCurves((lo, hi), (th_l, t_l), (th_u, t_u), (grid, damper.elastic_torque(grid)),
                        (np.repeat(steps, 2), np.column_stack([left, right]).ravel()),
                        np.unique(damper.elastic_angles))


@dataclass(frozen=True)
class DamperReport:
    """What the report's damper section shows of a case's clutch damper.

    Attributes
    ----------
    curves : DamperCurves
        Over the breakpoints and the operating points.
    operating : tuple of (float, float, str)
        (angle [rad], torque [N·m], label) of the step response's initial and final operating points
        (empty for other models).
    stage_rows : list of list
        Per stage: datasheet name, datasheet short name, Krak 2016 numeral, from and to [rad] (None when
        unbounded), stiffness [N·m/rad] (None for a preload) and the preload jump [N·m] (None otherwise).
    stage_damping : float
        c_s [s] (Saleh 2015, Eq. 11).
    clearance : (float, float) or None
        Coast and drive ends of the clearance [rad].
    loop_energy : float
        Hysteresis energy of one quasi-static cycle over the plotted range, 2∫H dθ [J].
    """

    curves: DamperCurves
    operating: tuple
    stage_rows: list
    stage_damping: float
    clearance: tuple[float, float] | None
    loop_energy: float


def _stage_rows(damper: ClutchDamper) -> list[list]:
    rows = []
    for st in damper.stages:
        rows.append([st.datasheet_label, st.datasheet_short, st.short,
                     None if not math.isfinite(st.lower) else st.lower,
                     None if not math.isfinite(st.upper) else st.upper,
                     None if st.preload else st.stiffness,
                     float(damper.elastic_torque(st.upper)) - float(damper.limits_at(st.upper)[0])
                     if st.preload else None])
    return rows


def damper_report_data(damper: ClutchDamper, operating=()) -> DamperReport:
    """The :class:`DamperReport` of ``damper`` with the operating points ``operating`` ((angle
    [rad], torque [N·m], label) triples) marked on its curves."""
    curves = damper_curves(damper, [a for a, _, _ in operating])
    lo, hi = curves.angle_range
    return DamperReport(curves, tuple(operating), _stage_rows(damper), damper.stage_damping, damper.clearance,
                        damper.loop_energy(lo, hi))
