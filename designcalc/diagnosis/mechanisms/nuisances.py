"""Nuisances of the test: parts of a candidate fitted jointly with every model (the baseline
included) that are never named as a cause (:data:`.base.NUISANCES`): the release time of a record
without a torque, the initial angle, the torque plateaus' levels, the transducer's gain and the
start angle of a record cut after the release."""

from __future__ import annotations

import dataclasses

import numpy as np

from .base import (INITIAL_ANGLE, NUISANCES, START_ANGLE, TORQUE_GAIN, TORQUE_LEVELS, TRIGGER_DELAY, Candidate,
                   Context, ParameterSpec, combine)
from ..sdofrig import as_rig

#: latest release after the record's t = 0 searched for a record without a measured torque [s]
MAX_TRIGGER_DELAY = 0.05


def trigger_delay_nuisance(earliest: float, sample_period: float) -> Candidate:
    """The release time of a record without a measured torque as a nuisance of the joint fit.

    The case's excitation starts at the record's t = 0, but the data acquisition's trigger and the
    release of the load differ by an unknown delay δ [s] ∈ [``earliest``, :data:`MAX_TRIGGER_DELAY`]
    (``earliest`` ≤ 0: the record's first sample, relative to t = 0, less two sample periods
    [s]: a release that began just before the first sample starts from the static state under
    the torque reached by then). Every model, the baseline
    included, is fitted with it (start grid every 5 ms and 0); estimating δ on the nominal model
    alone absorbs the missing mechanism (+4.6 ms on a stage-damping record of the independent rig
    simulator, and the wrong cause named). The model is at rest in static equilibrium under T_o
    until the release. Single-inertia models only."""
    lo, hi = float(min(earliest, 0.0)) - 2.0 * sample_period, MAX_TRIGGER_DELAY
    grid = tuple(sorted({0.0, *np.round(np.arange(lo, hi + 1e-12, 0.005), 6).tolist()}))
    spec = ParameterSpec("trigger_delay", "s", lo, hi, 0.0, grid)

    def build(m, v):
        ex = m.excitation
        return dataclasses.replace(m, excitation=dataclasses.replace(ex, times=ex.times + float(v[0])))

    return Candidate(TRIGGER_DELAY, (spec,), build, lambda v: {})


def initial_angle_nuisance(model, ctx: Context, torque_uncertainty: float) -> Candidate:
    """The initial angle as a nuisance of the joint fit: the static equilibrium under T(0)
    (:func:`designcalc.sdof.model.static_equilibrium`) plus an offset δ [rad], bounded by five
    times the torque uncertainty over the reference stiffness, 5 σ_T / K_o.

    Used when the record has no torque plateau before the release (it starts at the release): T(0)
    then rests on the first few torque samples, and the rest angle it implies is off by about
    σ_T / K_o; without the nuisance a slightly softer stage absorbs that offset (a false
    ``stiffness_error`` of 0.2–1.4 % on records of an independent rig simulator). Applied last,
    after the mechanisms have changed the damper and the friction. Single-inertia models only."""
    from ...sdof.model import static_equilibrium

    bound = max(5.0 * torque_uncertainty / ctx.reference_stiffness, 1e-9)
    spec = ParameterSpec("initial_angle_offset", "rad", -bound, bound, 0.0, (0.0,))

    def build(m, v):
        theta0 = static_equilibrium(m.damper, m.excitation.initial_torque, m.coulomb_torque)
        return dataclasses.replace(m, initial_angle=theta0 + float(v[0]), initial_velocity=0.0)

    return Candidate(INITIAL_ANGLE, (spec,), build, lambda v: {})


def _with_torques(m, torques):
    """``m`` with its excitation's knot torques replaced [N·m] (a single-inertia model or a chain rig)."""
    return as_rig(m).with_torques(torques)


def torque_level_nuisance(run: int, initial: tuple[int, float] | None, final: tuple[int, float] | None) -> Candidate:
    """The levels of a measured torque's plateaus as nuisances of run ``run`` (Gaussian priors).

    The forcing's initial plateau (the pre-trigger: T(0) of the static equilibrium) and its final
    plateau are constants estimated from the load cell (:func:`designcalc.signals.forcing.level_plateaus`)
    with standard errors se = σ_LR/√n (σ_LR the torque noise's long-run standard deviation, n the
    plateau's samples). Each becomes a parameter δ [N·m] added to the plateau's knots, with the
    prior N(0, se²) and bounds ±6 se, fitted jointly with every model (the baseline included), so
    that the rest angle T_K⁻¹(T_o + δ) absorbs the load cell's uncertainty instead of a candidate
    and the parameters' standard errors include it. ``initial``/``final`` are (number of leading
    or trailing knots on the plateau, se) or None."""
    specs, parts = [], []
    for name, entry in (("torque_initial_level", initial), ("torque_final_level", final)):
        if entry is None or not entry[1] > 0:
            continue
        se = float(entry[1])
        specs.append(ParameterSpec(name, "N*m", -6.0 * se, 6.0 * se, 0.0, (0.0,), prior_sd=se))
        parts.append((name, int(entry[0])))
    if not specs:
        return None

    def build(m, v):
        ex = m.excitation
        torques = np.array(ex.torques, dtype=float)
        for (name, k), d in zip(parts, v):
            if name == "torque_initial_level":
                torques[:k] += float(d)
            else:
                torques[len(torques) - k:] += float(d)
        return _with_torques(m, torques)

    return Candidate(TORQUE_LEVELS, tuple(specs), build, lambda v: {}, run=run)


def torque_gain_nuisance(uncertainty: float) -> Candidate:
    """The torque transducer's gain g [-] as a nuisance of the test: the applied torque is the
    reading divided by g (g = 1.03: the transducer reads 3 % high), with the prior N(1, u²) from
    the calibration's relative standard uncertainty u and bounds 1 ± 6u (within 0.5 … 2), shared
    by every run and fitted jointly with every model. A gain error scales the torque step and both
    static angles; a stage stiffness error changes the stage's frequency as well: the record tells
    them apart through the period (the diagnosis says so when it cannot: the two remain within the
    evidence threshold)."""
    u = float(uncertainty)
    spec = ParameterSpec("torque_gain", "-", max(0.5, 1.0 - 6.0 * u), min(2.0, 1.0 + 6.0 * u), 1.0, (1.0,),
                         prior_sd=u)

    def build(m, v):
        return _with_torques(m, np.asarray(m.excitation.torques, dtype=float) / float(v[0]))

    return Candidate(TORQUE_GAIN, (spec,), build, lambda v: {})


def start_angle_nuisance(run: int, bound: float) -> Candidate:
    """The angle at the first sample of run ``run`` as a nuisance [rad], for a record that starts
    in motion without a measured angle (a record cut after the release: the angle integrated from
    the velocity has an unknown constant). The model starts at the integrated angle + δ, δ within
    ±``bound`` (start grid 0 and ±bound/2, ±bound)."""
    b = max(float(bound), 1e-9)
    spec = ParameterSpec("start_angle_offset", "rad", -b, b, 0.0, (-b, -0.5 * b, 0.0, 0.5 * b, b))

    def build(m, v):
        if getattr(m, "initial_angle", None) is None:  # a model at rest (the case's own): nothing to shift
            return m
        return dataclasses.replace(m, initial_angle=float(m.initial_angle) + float(v[0]))

    return Candidate(START_ANGLE, (spec,), build, lambda v: {}, run=run)


def with_nuisance(candidate: Candidate, nuisance: Candidate | None) -> Candidate:
    """``candidate`` with the nuisance part (last), or unchanged when there is none."""
    if nuisance is None:
        return candidate
    return combine(*(p for p in candidate.parts if p.cause not in NUISANCES), nuisance)


