"""Diagnosis from published metrics: what a model gets wrong about a measurement that is known only
by its metrics (a paper's table of P-P per period and regime times, μ ± σ), and which candidate
mechanism closes the gap.

``diagnose_metrics(model, targets, duration, sample_period) -> MetricDiagnosis``. The vocabulary
and the evidence rules are those of the record diagnosis (:mod:`.core`, :mod:`.mechanisms`):

1. every target is either *fitted* or *held out* (``held_out = true`` in the metrics file, e.g.
   fit P-P 1–4 and t̄(DS→SS), predict P-P 5–6 and t̄(SS→NI));
2. each candidate mechanism (and every pair of them, see 3) is fitted to the fitted
   targets by a seeded global search (:func:`designcalc.optimize.global_search`; the metrics jump
   where an impact appears or disappears, so a gradient fit stalls), χ² = Σ ((model − value)/σ)²
   with the σ as given;
3. scored by BIC = χ² + k ln n (+ 2 ln m for a choice among m stage variants) on the fitted
   targets and by χ² on the held-out ones; a mechanism is named when it beats the model without it
   by ΔBIC > :data:`.core.BIC_THRESHOLD` and held-out Δχ² > :data:`.core.HOLDOUT_THRESHOLD`.
   Every pair of two causes (each by its best stage variant) is fitted too, not only pairs grown
   from a passing single (a forward selection): with a handful of metrics the answer may need two
   mechanisms where neither passes alone (less viscous damping raises the P-P of the later periods
   but delays the end of the impacts; a dry friction ends them earlier). A pair is named when it
   passes the rules against the baseline *and* against each of its parts alone; the named model is
   the eligible single or pair with the lowest BIC;
4. the named mechanisms are refitted on every target for the reported parameters and standard
   errors; the gain 1 − error_extended/error_baseline (RMS of the held-out residuals in σ) uses the
   fitted-targets parameters.

Two rules of comparing normalised metrics (Krak 2016, Eq. 14), as the paper does: every model
keeps the baseline's initial angle θ_o (its initial torque is re-set to the loading branch at θ_o,
T_o = T_K(θ_o) + H(θ_o) + T_c), and every model's metrics are normalised with the baseline's τ_n and
θ_0+ (the measurement was normalised once, with the rig's nominal values).

The measurement chain: Krak 2016 computes θ̈ from the vibrometer's θ by forward differences at
τ_s (Section 4, Eqs. 11–13). With ``acceleration = "forward-difference"`` the simulated θ is
sampled at the case's τ_s and differenced twice forward, θ̈_n ≈ (θ_(n+2) − 2θ_(n+1) + θ_n)/τ_s², before
the P-P per period is taken, for every model (the baseline included), so that a model is compared
with the measurement through the same chain; ``"exact"`` uses the model's θ̈ at the samples.

With at most a dozen metrics, at most :data:`MAX_MECHANISMS` mechanisms are named.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import DesignCalcError
from ..optimize import covariance, from_unit, global_search, jacobian, to_unit
from ..sdof.metrics import contact_angles, normalization, step_metrics
from ..sdof.model import SdofStepModel
from ..sdof.response import run_step_response
from . import mechanisms as mech
from .core import BIC_THRESHOLD, HOLDOUT_THRESHOLD
from .residuals import EXPLAINED, PARTIALLY_EXPLAINED

MAX_MECHANISMS = 2
#: residual [σ] of a metric the model does not produce (regime never reached, too few periods)
MISSING = 1e3
ACCELERATIONS = ("exact", "forward-difference", "central-difference")


def differenced_acceleration(theta: np.ndarray, sample_period: float, scheme: str) -> np.ndarray:
    """θ̈ from θ sampled at τ_s [s] by finite differences, as a measurement computes it (Krak 2016,
    Section 4: forward differences of the vibrometer's θ): ``"forward-difference"``
    (θ_(n+2) − 2θ_(n+1) + θ_n)/τ_s², the last two samples repeated; ``"central-difference"``
    (θ_(n+1) − 2θ_n + θ_(n−1))/τ_s², the end samples repeated. [rad/s²]"""
    d2 = np.diff(theta, 2) / sample_period ** 2
    if len(d2) == 0:
        return np.zeros_like(theta)
    if scheme == "forward-difference":
        return np.concatenate([d2, [d2[-1], d2[-1]]])
    if scheme == "central-difference":
        return np.concatenate([[d2[0]], d2, [d2[-1]]])
    raise ValueError(f"unknown differencing scheme {scheme!r}")


@dataclass(frozen=True)
class Simulation:
    """How every model is simulated and measured: duration and τ_s [s], the baseline's θ_o [rad]
    and normalisation, the acceleration chain."""

    duration: float
    sample_period: float
    theta_initial: float
    norm: object
    acceleration: str = "exact"

    def hold_initial_angle(self, model: SdofStepModel) -> SdofStepModel:
        """``model`` starting at rest at θ_o, its initial torque re-set to the loading branch there."""
        d = model.damper
        torque0 = float(d.elastic_torque(self.theta_initial) + d.hysteresis(self.theta_initial)) + model.coulomb_torque
        ex = model.excitation
        torques = np.where(ex.times <= ex.times[0], torque0, ex.torques)
        return dataclasses.replace(model, excitation=dataclasses.replace(ex, torques=torques),
                                   initial_angle=self.theta_initial, initial_velocity=0.0)

    def metrics(self, model: SdofStepModel) -> dict:
        """The step metrics document of ``model`` (θ_o held, the baseline's normalisation, the
        acceleration chain)."""
        m = self.hold_initial_angle(model)
        r = run_step_response(m, self.duration, self.sample_period)
        alpha = r.alpha if self.acceleration == "exact" else differenced_acceleration(
            r.theta, self.sample_period, self.acceleration)
        return step_metrics(r.t, r.theta, alpha, r.damper_torque, self.norm,
                            contact_angles(m.damper, float(r.theta[-1]))).to_dict()


def simulation_of(model: SdofStepModel, duration: float, sample_period: float, acceleration: str) -> Simulation:
    """The :class:`Simulation` of a baseline model: its θ_o (its own initial state) and its
    normalisation (Krak 2016, Eq. 14)."""
    theta0 = model.initial_state()[0]
    return Simulation(duration, sample_period, theta0, normalization(model.damper, model.inertia, theta0),
                      acceleration)


def _value(doc: dict, metric: str, index) -> float | None:
    v = doc.get(metric)
    if index is not None:
        v = v[index - 1] if isinstance(v, list) and 1 <= index <= len(v) else None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v) if math.isfinite(v) else None


@dataclass(frozen=True)
class Evaluation:
    """Metrics of one model at the targets (None: not produced) and the error if it failed."""

    achieved: tuple
    error: str | None = None


class Problem:
    """The nominal model, the targets and the simulation (picklable)."""

    def __init__(self, model: SdofStepModel, targets, sim: Simulation):
        self.model = model
        self.targets = tuple(targets)
        self.sim = sim
        self.fit_idx = tuple(i for i, t in enumerate(self.targets) if not t.held_out)
        self.held_idx = tuple(i for i, t in enumerate(self.targets) if t.held_out)

    def evaluate(self, candidate: mech.Candidate | None, values) -> Evaluation:
        try:
            m = self.model if candidate is None else candidate.build(self.model, np.asarray(values, dtype=float))
            doc = self.sim.metrics(m)
        except (DesignCalcError, ValueError, FloatingPointError) as exc:
            return Evaluation(tuple(None for _ in self.targets), str(exc))
        return Evaluation(tuple(_value(doc, t.metric, t.index) for t in self.targets))

    def residuals(self, achieved, which) -> np.ndarray:
        return np.array([MISSING if achieved[i] is None else (achieved[i] - self.targets[i].value) / self.targets[i].sigma
                         for i in which])


@dataclass(frozen=True)
class _Residuals:
    """Residuals [σ] of the targets ``which`` for ``candidate`` at SI values (picklable); called on
    unit-cube coordinates through :meth:`objective`."""

    problem: Problem
    candidate: mech.Candidate
    which: tuple

    def __call__(self, values) -> np.ndarray:
        return self.problem.residuals(self.problem.evaluate(self.candidate, values).achieved, self.which)

    def values(self, u) -> np.ndarray:
        return np.array([from_unit(x, s.lower, s.upper, s.log) for s, x in zip(self.candidate.parameters, u)])

    def objective(self, u) -> float:
        return float(np.sum(self(self.values(u)) ** 2))


@dataclass(frozen=True)
class CandidateFit:
    """One candidate fitted to the fitted targets (or the baseline, ``candidate`` None)."""

    candidate: mech.Candidate | None
    values: np.ndarray
    achieved: tuple
    chi2_fit: float
    chi2_holdout: float
    bic: float
    evaluations: int

    @property
    def label(self) -> str:
        return mech.NONE if self.candidate is None else self.candidate.label

    @property
    def causes(self) -> tuple[str, ...]:
        return () if self.candidate is None else self.candidate.causes


def _score(problem: Problem, candidate, values, achieved, evaluations=1) -> CandidateFit:
    rf = problem.residuals(achieved, problem.fit_idx)
    rh = problem.residuals(achieved, problem.held_idx)
    k = 0 if candidate is None else len(candidate.parameters)
    n = max(len(problem.fit_idx), 1)
    penalty = 0.0 if candidate is None else candidate.choice_penalty
    chi2 = float(np.sum(rf ** 2))
    return CandidateFit(candidate, np.asarray(values, dtype=float), achieved, chi2, float(np.sum(rh ** 2)),
                        chi2 + k * math.log(n) + penalty, evaluations)


def fit_one(problem: Problem, candidate: mech.Candidate, seed: int, mapper=None, start=None,
            which: tuple | None = None, generations: int = 30) -> CandidateFit:
    """Fit ``candidate``'s parameters to the targets ``which`` (default: the fitted ones)."""
    mapper = mapper or (lambda f, xs: list(map(f, xs)))
    which = problem.fit_idx if which is None else which
    specs = candidate.parameters
    obj = _Residuals(problem, candidate, which)
    x0 = [to_unit(v, s.lower, s.upper, s.log)
          for s, v in zip(specs, start if start is not None else [s.nominal for s in specs])]
    res = global_search(obj.objective, len(specs), seed, mapper, population=10, generations=generations, x0=x0)
    values = obj.values(res.x)
    ev = problem.evaluate(candidate, values)
    return _score(problem, candidate, values, ev.achieved, res.n_evaluations)


@dataclass(frozen=True)
class MetricDiagnosis:
    """The result of :func:`diagnose_metrics` (see :meth:`document` for the JSON form)."""

    problem: Problem
    baseline: CandidateFit
    fits: tuple[CandidateFit, ...]
    steps: tuple[CandidateFit, ...]
    accepted: CandidateFit | None
    final: CandidateFit | None
    stderr: np.ndarray
    identifiable: np.ndarray
    chain_effect: dict
    absent: dict
    in_sample: tuple = ()

    @property
    def causes(self) -> tuple[str, ...]:
        return self.accepted.causes if self.accepted is not None else ()

    @property
    def gain(self) -> float:
        """1 − RMS(held-out residuals of the extension fitted on the fitted targets) / RMS(baseline's)."""
        if self.accepted is None or not self.problem.held_idx or self.baseline.chi2_holdout == 0:
            return 0.0
        return 1.0 - math.sqrt(self.accepted.chi2_holdout / self.baseline.chi2_holdout)

    def extended_model(self) -> SdofStepModel:
        if self.final is None:
            return self.problem.sim.hold_initial_angle(self.problem.model)
        return self.problem.sim.hold_initial_angle(self.final.candidate.build(self.problem.model, self.final.values))


def diagnose_metrics(model: SdofStepModel, targets, duration: float, sample_period: float,
                     acceleration: str = "exact", hysteresis_scale: float = 1.0, seed: int = 0,
                     mapper: Callable | None = None, causes: tuple[str, ...] | None = None,
                     progress: Callable[[int, int, str], None] | None = None) -> MetricDiagnosis:
    """Diagnose ``model`` against published metric ``targets`` (objects with ``metric``, ``index``,
    ``value``, ``sigma`` [the metric's SI unit] and ``held_out``; at least one fitted and one held
    out). ``duration``, ``sample_period`` [s]: the simulation (the case's); ``acceleration``: the
    measurement chain of θ̈ (:data:`ACCELERATIONS`); ``hysteresis_scale`` [-]: the case's own (the
    extended case multiplies it). Single-inertia models only. ``progress(done, total, label)`` is
    called after each fit (a progress bar; the total is known once the single causes are fitted)."""
    if acceleration not in ACCELERATIONS:
        raise ValueError(f"acceleration must be one of {ACCELERATIONS}")
    sim = simulation_of(model, duration, sample_period, acceleration)
    problem = Problem(model, targets, sim)
    base_ev = problem.evaluate(None, [])
    baseline = _score(problem, None, [], base_ev.achieved)
    exact = Simulation(duration, sample_period, sim.theta_initial, sim.norm, "exact")
    chain_effect = {}
    if acceleration != "exact":
        ex = Problem(model, targets, exact).evaluate(None, []).achieved
        chain_effect = {t.name: (None if a is None or b is None or b == 0 else a / b - 1.0)
                        for t, a, b in zip(targets, base_ev.achieved, ex) if t.metric.startswith("p2p_alpha")}
    k_o = sim.norm.reference_stiffness
    step = abs(model.excitation.initial_torque - model.excitation.final_torque)
    # the stages the baseline's motion visits (a stage edge or a contact is an event in it)
    visited = tuple(dict.fromkeys(e.stage for e in run_step_response(sim.hold_initial_angle(model), duration,
                                                                     sample_period).events))
    if not visited:  # a motion without an event stays in the stage holding θ_o
        visited = (model.damper.stage_at(sim.theta_initial).short,)
    ctx = mech.Context(k_o, math.sqrt(k_o / model.inertia), step, visited, hysteresis_scale)
    singles = mech.candidates(model, ctx, causes)
    done = 0
    planned = len(singles)

    def fitted(label: str, result: CandidateFit) -> CandidateFit:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, planned, label)
        return result

    fits = [fitted(c.label, fit_one(problem, c, seed, mapper)) for c in singles]
    # every pair of two causes (each cause by its best-scoring variant), started from the parts'
    # single fits: with a handful of metrics a pair may be needed where no single mechanism
    # passes both tests, which a forward selection from a passing single would never try
    best: dict[str, CandidateFit] = {}
    for f in fits:
        if f.candidate.cause not in best or f.bic < best[f.candidate.cause].bic:
            best[f.candidate.cause] = f
    pairs = []
    n_pairs = math.comb(len(best), 2) if MAX_MECHANISMS >= 2 else 0
    # the pairs, the in-sample refits (each cause and pair) and the final refit
    planned += n_pairs + len(best) + n_pairs + 1
    if MAX_MECHANISMS >= 2:
        for a, b in itertools.combinations(best.values(), 2):
            pair = mech.combine(a.candidate, b.candidate)
            pairs.append((fitted(pair.label, fit_one(problem, pair, seed, mapper,
                                                     start=np.concatenate([a.values, b.values]))), (a, b)))
    fits.extend(p for p, _ in pairs)

    def passes(f: CandidateFit, ref: CandidateFit) -> bool:
        return ref.bic - f.bic > BIC_THRESHOLD and ref.chi2_holdout - f.chi2_holdout > HOLDOUT_THRESHOLD

    eligible = [f for f in fits[:len(singles)] if passes(f, baseline)]
    # a pair is eligible when it beats the baseline and each of its parts alone (both are needed)
    eligible += [f for f, parts in pairs if passes(f, baseline) and all(passes(f, part) for part in parts)]
    accepted = min(eligible, key=lambda f: f.bic) if eligible else None
    steps = [accepted] if accepted is not None else []
    # descriptive: each cause (best variant) and each pair refitted on every metric, what closes
    # the gap in-sample (no held-out test; reported as such)
    every = tuple(range(len(problem.targets)))
    in_sample = [fitted(f.candidate.label, fit_one(problem, f.candidate, seed, mapper, start=f.values, which=every,
                                                   generations=20))
                 for f in list(best.values()) + [p for p, _ in pairs]]
    final, stderr, ident = None, np.zeros(0), np.zeros(0, dtype=bool)
    if accepted is not None:
        final = fitted("final refit", fit_one(problem, accepted.candidate, seed, mapper, start=accepted.values,
                                              which=every))
        specs = accepted.candidate.parameters
        lower = np.array([s.lower for s in specs])
        upper = np.array([s.upper for s in specs])
        steps_ = np.array([0.01 * abs(v) if v != 0 else 0.01 * (s.upper - s.lower) for s, v in zip(specs, final.values)])
        cov = covariance(jacobian(_Residuals(problem, accepted.candidate, every), final.values, steps_, lower, upper,
                                  mapper or map))
        stderr, ident = cov.stderr, cov.identifiable
    return MetricDiagnosis(problem, baseline, tuple(fits), tuple(steps), accepted, final, stderr, ident,
                           chain_effect, mech.absent(model), tuple(in_sample))


def _params_of(fit: CandidateFit | None, stderr: np.ndarray | None = None) -> dict:
    if fit is None or fit.candidate is None:
        return {}
    out, i = {}, 0
    for part in fit.candidate.parts:
        for spec in part.parameters:
            entry = {"value": float(fit.values[i]), "unit": spec.unit,
                     # within 1 % of the range from a bound: the linearised standard error says little
                     "at_bound": bool(min(fit.values[i] - spec.lower, spec.upper - fit.values[i])
                                      <= 0.01 * (spec.upper - spec.lower))}
            if stderr is not None:
                se = float(stderr[i]) if i < len(stderr) else math.nan
                entry["stderr"] = se if math.isfinite(se) else None
            if part.variant is not None:
                entry["stage"] = part.variant
            out[spec.name] = entry
            i += 1
    return out


def _rms(chi2: float, n: int) -> float | None:
    return math.sqrt(chi2 / n) if n else None


def metrics_verdict(named: bool, missed: bool) -> str:
    """The verdict of a diagnosis from published metrics: with a cause named (``named``),
    ``"explained"`` when the final model meets every metric within 2σ, else ``"partially
    explained"`` (the words of the record diagnosis, :data:`.residuals.PARTIALLY_EXPLAINED`);
    without one, ``"baseline"`` when the case already meets them, else ``"unexplained"``."""
    if not named:
        return "unexplained" if missed else "baseline"
    return PARTIALLY_EXPLAINED if missed else EXPLAINED


def document(d: MetricDiagnosis) -> dict:
    """The ``diagnosis.json`` document of a metric diagnosis (keys of the record diagnosis where they
    mean the same: ``cause``, ``causes``, ``parameters``, ``gain``, ``verdict``, ``unexplained``,
    ``ranking``, ``baseline``, ``extended``, ``protocol``, ``absent``)."""
    p = d.problem
    nf, nh = len(p.fit_idx), len(p.held_idx)
    ext = d.final or d.baseline
    rows, unexplained = [], []
    for i, t in enumerate(p.targets):
        b, e = d.baseline.achieved[i], ext.achieved[i]
        a = (d.accepted or d.baseline).achieved[i]
        rb = None if b is None else (b - t.value) / t.sigma
        re_ = None if e is None else (e - t.value) / t.sigma
        rows.append({"name": t.name, "metric": t.metric, "index": t.index, "held_out": t.held_out, "unit": t.unit,
                     "measured": t.value, "sigma": t.sigma, "baseline": b, "baseline_residual": rb,
                     "extended": e, "extended_residual": re_, "predicted": a,
                     "predicted_residual": None if a is None else (a - t.value) / t.sigma})
        if re_ is None or abs(re_) > 2.0:
            unexplained.append({"target": t.name, "residual": re_,
                                "finding": (f"{t.name}: the {'extended' if d.final else 'baseline'} model is "
                                            + ("not produced" if re_ is None else
                                               f"{abs(re_):.1f} sigma {'above' if re_ > 0 else 'below'} the measurement "
                                               f"({e:.4g} vs {t.value:.4g} ± {t.sigma:.2g})"))})
    verdict = metrics_verdict(d.accepted is not None, bool(unexplained))
    best: dict[str, CandidateFit] = {}
    for f in d.fits:
        if f.label not in best or f.bic < best[f.label].bic:
            best[f.label] = f
    ranking = []
    for f in sorted(list(best.values()) + [d.baseline], key=lambda f: f.bic):
        ranking.append({"cause": f.label, "causes": list(f.causes), "parameters": _params_of(f), "score": f.bic,
                        "delta_score": d.baseline.bic - f.bic, "chi2_train": f.chi2_fit, "chi2_holdout": f.chi2_holdout,
                        "delta_chi2_holdout": d.baseline.chi2_holdout - f.chi2_holdout,
                        "error": _rms(f.chi2_holdout, nh),
                        "n_parameters": 0 if f.candidate is None else len(f.candidate.parameters),
                        "simulations": f.evaluations})

    def view(f: CandidateFit) -> dict:
        return {"score": f.bic, "chi2_train": f.chi2_fit, "chi2_holdout": f.chi2_holdout,
                "error": _rms(f.chi2_holdout, nh), "error_train": _rms(f.chi2_fit, nf),
                "metrics": {t.name: a for t, a in zip(p.targets, f.achieved)}}

    n_all = len(p.targets)
    closing = []
    for f in sorted(d.in_sample, key=lambda f: f.chi2_fit + f.chi2_holdout):
        chi2 = f.chi2_fit + f.chi2_holdout
        k = len(f.candidate.parameters)
        closing.append({"cause": f.label, "causes": list(f.causes), "parameters": _params_of(f), "chi2": chi2,
                        "score": chi2 + k * math.log(n_all) + f.candidate.choice_penalty,
                        "error": _rms(chi2, n_all),
                        "residuals": {t.name: (None if a is None else (a - t.value) / t.sigma)
                                      for t, a in zip(p.targets, f.achieved)}})
    base_all = d.baseline.chi2_fit + d.baseline.chi2_holdout
    causes = list(d.causes)
    return {
        "in_sample": {"note": "each cause and pair refitted on every metric: what closes the gap in-sample, "
                              "without a held-out test (the score is BIC on all metrics)",
                      "baseline_chi2": base_all, "baseline_error": _rms(base_all, n_all), "fits": closing},
        "cause": causes[0] if causes else mech.NONE,
        "causes": causes,
        "verdict": verdict,
        "unexplained": unexplained,
        "parameters": _params_of(d.final, d.stderr),
        "gain": d.gain,
        "ranking": ranking,
        "baseline": view(d.baseline),
        "extended": view(d.accepted or d.baseline),
        "extended_all_targets": view(ext),
        "targets": rows,
        "steps": [s.label for s in d.steps],
        "measurement": {"acceleration": p.sim.acceleration, "sample_period": p.sim.sample_period,
                        "chain_effect_on_baseline": d.chain_effect},
        "normalization": {"natural_period": p.sim.norm.natural_period, "clearance_angle": p.sim.norm.clearance_angle,
                          "angle_scale": p.sim.norm.angle_scale,
                          "theta_initial": p.sim.theta_initial,
                          "rule": "every model keeps the baseline's initial angle (its initial torque re-set to the "
                                  "loading branch there) and is normalised with the baseline's tau_n and theta_0+"},
        "protocol": {"kind": "published metrics", "fit": [p.targets[i].name for i in p.fit_idx],
                     "held_out": [p.targets[i].name for i in p.held_idx],
                     "criterion": "BIC = chi2 + k ln n + 2 ln m on the fitted targets, chi2 from the given sigma",
                     "bic_threshold": BIC_THRESHOLD, "holdout_threshold": HOLDOUT_THRESHOLD,
                     "max_mechanisms": MAX_MECHANISMS,
                     "error": "RMS of the held-out residuals in sigma; gain = 1 - extended.error / baseline.error "
                              "(extended: fitted on the fitted targets only)"},
        "absent": d.absent,
    }
