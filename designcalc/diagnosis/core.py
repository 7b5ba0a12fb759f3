"""Model-discrepancy diagnosis: what the simulation gets wrong, its cause, the extended model.

``run_diagnosis(model, measurements) -> DiagnosisResult``:

1. each measured run is simulated with the case's model, the run's measured excitation and its
   measured initial state (:func:`.simulate.prepare_run`);
2. the discrepancies are described in engineering terms (:mod:`.discrepancy`);
3. every candidate mechanism (:mod:`.mechanisms`) is fitted on the training data
   (:mod:`.fit`) and scored by the Bayesian information criterion with the noise level estimated
   from the data, BIC = χ² + k ln n (+ 2 ln m for a choice among m variants), and by χ² on the
   held-out data;
4. the winner is the candidate with the lowest BIC among those that beat the baseline by
   ΔBIC > :data:`BIC_THRESHOLD` on the training data *and* by Δχ² > :data:`HOLDOUT_THRESHOLD` on
   the held-out data; when none does, the answer is ``none`` (the baseline explains the data
   within the noise);
5. the accepted mechanism is refitted on all the data (training and held out) for the reported
   parameters and standard errors; the gain 1 − error_extended/error_baseline is measured on the
   held-out data with the training-fit parameters.

Thresholds: ΔBIC > 10 is "very strong" evidence (Kass & Raftery 1995); for pure noise a one-
parameter candidate lowers χ² by a χ²₁ variable, which exceeds 10 + ln n only with probability
< 1e-3 for n ≥ 100. The held-out test (Δχ² > 4, a likelihood ratio of e² ≈ 7 on data the fit did
not see) guards against a candidate that only absorbs a feature of the training window.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing as mp
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import SimulationError
from ..sdof.model import SdofStepModel
from . import mechanisms as mech
from .chainrig import ChainRig
from .discrepancy import Signature, findings, measured_signature, p2p_noise, simulated_signature
from .fit import FitResult, Problem, error_ratio, fit_baseline, fit_candidate, make_problem, simulate_windows
from .simulate import Simulated, prepare_run, simulate_run

BIC_THRESHOLD = 10.0
PENALTY_CHI2 = 0.5e6  # per sample: residuals of unsimulable trial models (fit.PENALTY = 1e3)
HOLDOUT_THRESHOLD = 4.0
UNITS = {"omega": "rad/s", "theta": "rad", "alpha": "rad/s^2"}


@dataclass(frozen=True)
class ModelView:
    """One model (baseline or extended) on every run: full-record simulations and signatures."""

    model: SdofStepModel
    sims: tuple[Simulated, ...]
    signatures: tuple[Signature, ...]
    error_full: float
    error_theta_full: float


@dataclass(frozen=True)
class DiagnosisResult:
    """Everything the diagnosis found; :meth:`to_json` is the ``diagnosis.json`` document."""

    cause: str
    accepted: FitResult | None
    final: FitResult | None
    baseline_fit: FitResult
    fits: tuple[FitResult, ...]
    problem: Problem
    baseline: ModelView
    extended: ModelView
    measured: tuple[Signature, ...]
    discrepancies: tuple[str, ...]
    remaining: tuple[str, ...]
    gain: float
    warnings: tuple[str, ...] = field(default=())

    @property
    def gain_excess(self) -> float:
        """1 − error_excess(extended)/error_excess(baseline) on held-out data: the share of the
        model's own error (noise removed) that the extension removes (0 for ``none``)."""
        if self.accepted is None or not self.baseline_fit.error_excess_holdout > 0:
            return 0.0
        return 1.0 - self.accepted.error_excess_holdout / self.baseline_fit.error_excess_holdout

    @property
    def extended_model(self) -> SdofStepModel:
        return self.extended.model

    def parameters(self) -> dict:
        """Fitted parameters of the named mechanism (SI) with standard errors."""
        if self.final is None:
            return {}
        return _params(self.final)

    def case_patch(self) -> dict:
        """{parameter path: value} expressing the extended model in the case format
        (:func:`designcalc.diagnosis.mechanisms.case_patch`)."""
        if self.final is None:
            return {}
        return mech.case_patch(self.final.candidate, self.problem.runs[0].model, self.final.values)

    def ranking(self) -> list[dict]:
        """Every candidate cause (best variant of each) and the baseline, best score first."""
        best: dict[str, FitResult] = {}
        for f in self.fits:
            if f.cause not in best or f.bic < best[f.cause].bic:
                best[f.cause] = f
        if self.accepted is not None:  # the named variant represents its cause
            best[self.accepted.cause] = self.accepted
        rows = list(best.values()) + [self.baseline_fit]
        rows.sort(key=lambda f: f.bic)
        base = self.baseline_fit
        out = []
        for f in rows:
            out.append({
                "cause": f.cause,
                "parameters": _params(f),
                "score": f.bic,
                "delta_score": base.bic - f.bic,
                "error": f.error_holdout,
                "error_excess": f.error_excess_holdout,
                "error_theta": f.error_theta_holdout,
                "chi2_train": f.chi2,
                "chi2_holdout": f.chi2_holdout,
                "delta_chi2_holdout": base.chi2_holdout - f.chi2_holdout,
                "n_train": f.n,
                "n_holdout": f.n_holdout,
                "n_parameters": f.k,
                "simulations": f.nfev,
            })
        return out

    def to_json(self) -> dict:
        """The ``diagnosis.json`` document (see ``docs/diagnosis.md``)."""
        p = self.problem
        runs = [r.measurement.source for r in p.runs]

        def view(fit: FitResult, v: ModelView) -> dict:
            return {"error": fit.error_holdout, "error_excess": fit.error_excess_holdout,
                    "error_theta": fit.error_theta_holdout,
                    "error_full": v.error_full, "error_theta_full": v.error_theta_full,
                    "score": fit.bic, "chi2_train": fit.chi2, "chi2_holdout": fit.chi2_holdout,
                    "metrics": [dict(run=name, **s.metrics.to_dict()) for name, s in zip(runs, v.signatures)]}

        ext_fit = self.accepted if self.accepted is not None else self.baseline_fit
        return {
            "cause": self.cause,
            "parameters": self.parameters(),
            "ranking": self.ranking(),
            "baseline": view(self.baseline_fit, self.baseline),
            "extended": view(ext_fit, self.extended),
            "gain": self.gain,
            "gain_excess": self.gain_excess,
            "discrepancies": list(self.discrepancies),
            "remaining_discrepancies": list(self.remaining),
            "noise": {
                "signal": p.signal,
                "unit": UNITS[p.signal],
                "level": float(np.sqrt(np.mean(np.square(p.noise)))),
                "per_run": [{"run": name, "level": s} for name, s in zip(runs, p.noise)],
                "method": "std of second differences / sqrt(6) over the final tenth of each record",
            },
            "measured": {"runs": runs, "metrics": [dict(run=name, **s.metrics.to_dict())
                                                   for name, s in zip(runs, self.measured)]},
            "protocol": {
                "fit_signal": p.signal,
                "holdout": p.protocol,
                "train_windows": [{"run": runs[w.run], "t_start": w.lo, "t_end": w.hi} for w in p.train],
                "holdout_windows": [{"run": runs[w.run], "t_start": w.lo, "t_end": w.hi} for w in p.holdout],
                "criterion": "BIC = chi2 + k ln n + 2 ln m (noise level from the data)",
                "bic_threshold": BIC_THRESHOLD,
                "holdout_threshold": HOLDOUT_THRESHOLD,
                "error": "RMS(sim - meas) / RMS(meas - mean of the record's final tenth) of the fit signal "
                         "on the held-out windows; error_theta the same for theta; error_excess the same with "
                         "the mean square that the estimated white noise explains removed (the model's own "
                         "error); gain_excess = 1 - extended.error_excess / baseline.error_excess",
            },
            "absent": mech.absent(p.runs[0].model),
            "warnings": list(self.warnings),
        }


def _params(f: FitResult) -> dict:
    if f.candidate is None:
        return {}
    out = {}
    for spec, v, s in zip(f.candidate.parameters, f.values, f.stderr):
        entry = {"value": float(v), "stderr": float(s), "unit": spec.unit}
        if f.candidate.variant is not None:
            entry["stage"] = f.candidate.variant
        out[spec.name] = entry
    return out


def _view(problem: Problem, models) -> ModelView:
    sims = tuple(simulate_run(r, m) for r, m in zip(problem.runs, models))
    sigs = tuple(simulated_signature(r, s) for r, s in zip(problem.runs, sims))
    simd = dict(enumerate(sims))
    windows = problem.all_windows
    return ModelView(model=models[0], sims=sims, signatures=sigs,
                     error_full=error_ratio(problem, simd, windows, problem.signal),
                     error_theta_full=error_ratio(problem, simd, windows, "theta"))


def _context(problem: Problem, measured: tuple[Signature, ...], hysteresis_scale: float,
             coulomb_torque: float = 0.0) -> mech.Context:
    m0 = measured[0].metrics
    k = m0.reference_stiffness
    model = problem.runs[0].model
    if not (math.isfinite(k) and k > 0):  # the rig starts in a stage without stiffness (a clearance):
        # the stage it settles in, else the stiffest one, sets the scales of the candidates' bounds
        k = float(model.damper.stiffness(m0.theta_final))
        if not (math.isfinite(k) and k > 0):
            k = float(np.max(model.damper.segments.tk_k))
    steps = [abs(r.model.excitation.initial_torque - r.model.excitation.final_torque) for r in problem.runs]
    visited = tuple(dict.fromkeys(s for sig in measured for s in sig.visited))
    return mech.Context(reference_stiffness=k, reference_frequency=math.sqrt(k / model.inertia),
                        torque_step=float(max(steps)), visited_stages=visited,
                        hysteresis_scale=hysteresis_scale, coulomb_torque=coulomb_torque)


def run_diagnosis(model: SdofStepModel, measurements, *, causes: tuple[str, ...] | None = None,
                  signal: str = "auto", holdout: str = "auto", train_fraction: float = 0.6,
                  n_starts: int = 2, max_nfev: int = 40, hysteresis_scale: float = 1.0,
                  coulomb_torque: float = 0.0, workers: int | None = None) -> DiagnosisResult:
    """Diagnose what ``model`` gets wrong about ``measurements`` (see the module docstring).

    Parameters
    ----------
    model : SdofStepModel or ChainRig
        The case's nominal model (its excitation and initial state are replaced per run); a chain
        case is wrapped by :meth:`designcalc.diagnosis.chainrig.ChainRig.from_chain`.
    measurements : sequence of designcalc.signals.measurement.Measurement
        One or more runs of the same rig.
    causes : tuple of str, optional
        Restrict the candidates (default: all registered mechanisms).
    signal : str
        Fit signal, ``auto`` | ``omega`` | ``theta`` | ``alpha``.
    holdout : str
        ``auto`` (runs when there are several, else window) | ``runs`` | ``window``.
    train_fraction : float
        Share of the active record used for fitting with the window protocol [-].
    n_starts, max_nfev : int
        Least-squares starts per candidate and evaluations per start.
    hysteresis_scale : float
        The case's ``[damper] hysteresis_scale`` (the extended case multiplies it).
    coulomb_torque : float
        A chain case's clutch ``coulomb_torque`` [N·m] (already in its H; the fit adds to it).
    workers : int, optional
        Processes fitting candidates in parallel (default: ``DESIGNCALC_WORKERS``, else the CPU
        count for a chain rig and 1 for the single-inertia model; the results do not depend on it).
    """
    measurements = list(measurements)
    runs = [prepare_run(model, m) for m in measurements]
    problem = make_problem(runs, signal, train_fraction, holdout)
    warnings = [f"{m.source}: {w}" for m in measurements for w in m.warnings]

    measured = tuple(measured_signature(r) for r in problem.runs)
    baseline_fit = fit_baseline(problem)
    base_models = [r.model for r in problem.runs]
    baseline = _view(problem, base_models)
    discrepancies = []
    for i, (r, sm, sb) in enumerate(zip(problem.runs, measured, baseline.signatures)):
        res = _residual_rms(problem, i, baseline.sims[i])
        name = r.measurement.source if len(problem.runs) > 1 else ""
        discrepancies += findings(sm, sb, res, problem.noise[i], problem.signal, name,
                                  p2p_noise=p2p_noise(r, sm))

    ctx = _context(problem, measured, hysteresis_scale, coulomb_torque)
    cands = mech.candidates(model, ctx, causes)
    fits = tuple(_fit_all(problem, cands, n_starts, max_nfev, workers))

    accepted = final = None
    cause = mech.NONE
    if fits:
        # the best score among the candidates that also pass the held-out test
        best = min(fits, key=lambda f: f.bic)
        for f in sorted(fits, key=lambda f: f.bic):
            if (baseline_fit.bic - f.bic > BIC_THRESHOLD
                    and baseline_fit.chi2_holdout - f.chi2_holdout > HOLDOUT_THRESHOLD):
                best = accepted = f
                cause = f.cause
                break
        if accepted is not None:
            final = fit_candidate(problem, best.candidate, windows=problem.all_windows, start=best.values,
                                  max_nfev=max_nfev)
            if not math.isfinite(final.chi2) or final.chi2 >= PENALTY_CHI2 * max(final.n, 1):
                final = accepted  # the refit hit unsimulable models: keep the training fit
        if accepted is not None:
            ordered = sorted(fits, key=lambda f: f.bic)
            for f in ordered:
                if f.bic < accepted.bic and f is not accepted:
                    warnings.append(f"{f.label} scored better ({f.bic:.1f} < {accepted.bic:.1f}) but fails the "
                                    "held-out test (it fits the training window only)")
            second = next((f for f in ordered if f.cause != accepted.cause and f.bic >= accepted.bic), None)
            if second is not None and second.bic - accepted.bic < BIC_THRESHOLD:
                warnings.append(f"{accepted.cause} and {second.cause} are not clearly separated "
                                f"(score difference {second.bic - accepted.bic:.1f} < {BIC_THRESHOLD:.0f})")
    if final is not None:
        ext_models = [final.candidate.build(r.model, final.values) for r in problem.runs]
        try:
            extended = _view(problem, ext_models)
        except SimulationError:
            final = accepted
            ext_models = [final.candidate.build(r.model, final.values) for r in problem.runs]
            extended = _view(problem, ext_models)
        extended = ModelView(final.candidate.build(model, final.values), extended.sims, extended.signatures,
                             extended.error_full, extended.error_theta_full)
        gain = 1.0 - accepted.error_holdout / baseline_fit.error_holdout
        discrepancies.insert(0, _verdict(accepted, baseline_fit, final))
    else:
        extended = ModelView(model, baseline.sims, baseline.signatures, baseline.error_full,
                             baseline.error_theta_full)
        gain = 0.0
        best_txt = ""
        if fits:
            b = min(fits, key=lambda f: f.bic)
            best_txt = (f" (best candidate {b.label}: score difference {baseline_fit.bic - b.bic:.1f}, "
                        f"held-out chi2 difference {baseline_fit.chi2_holdout - b.chi2_holdout:.1f})")
        discrepancies.insert(0, "no candidate mechanism explains the data better than the baseline beyond "
                                f"the noise: cause = none{best_txt}.")
    remaining = []
    if final is not None:
        for i, (r, sm, se) in enumerate(zip(problem.runs, measured, extended.signatures)):
            res = _residual_rms(problem, i, extended.sims[i])
            name = r.measurement.source if len(problem.runs) > 1 else ""
            remaining += findings(sm, se, res, problem.noise[i], problem.signal, name, what="predicted by the extended model",
                                  p2p_noise=p2p_noise(r, sm))
    return DiagnosisResult(cause=cause, accepted=accepted, final=final, baseline_fit=baseline_fit, fits=fits,
                           problem=problem, baseline=baseline, extended=extended, measured=measured,
                           discrepancies=tuple(discrepancies), remaining=tuple(remaining), gain=gain,
                           warnings=tuple(warnings))


_JOBS: tuple = ()  # (problem, candidates, n_starts, max_nfev) for forked workers


def _fit_index(i: int) -> FitResult:
    problem, cands, n_starts, max_nfev = _JOBS
    f = fit_candidate(problem, cands[i], n_starts=n_starts, max_nfev=max_nfev)
    return dataclasses.replace(f, candidate=None)  # closures do not pickle; the parent re-attaches


def _workers(requested: int | None, n: int, heavy: bool) -> int:
    """Worker processes: ``requested``, else ``DESIGNCALC_WORKERS``, else the CPU count for heavy
    fits (chain rigs, ~0.2 s per simulation) and 1 for the compiled single-inertia solver (a whole
    diagnosis takes less time than starting the processes)."""
    if requested is None:
        env = os.environ.get("DESIGNCALC_WORKERS")
        requested = int(env) if env and env.isdigit() else ((os.cpu_count() or 1) if heavy else 1)
    if "fork" not in mp.get_all_start_methods():
        return 1
    return max(1, min(int(requested), n))


def _fit_all(problem: Problem, cands, n_starts: int, max_nfev: int, workers: int | None = None):
    """Fit every candidate, every variant of a cause included (stiffness_error: one per stage the
    motion visits; a grid screening that fitted only the best few variants missed the true stage
    when two stages gave similar grid costs).

    The fits are independent and deterministic: with ``workers`` > 1 (see :func:`_workers`) they
    run in forked processes, with identical results."""
    global _JOBS
    n = _workers(workers, len(cands), isinstance(problem.runs[0].model, ChainRig))
    if n <= 1:
        return [fit_candidate(problem, c, n_starts=n_starts, max_nfev=max_nfev) for c in cands]
    from concurrent.futures import ProcessPoolExecutor

    _JOBS = (problem, tuple(cands), n_starts, max_nfev)
    try:
        # the two-parameter fits first: the longest jobs start early
        order = sorted(range(len(cands)), key=lambda i: -len(cands[i].parameters))
        with ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("fork")) as ex:
            futures = {i: ex.submit(_fit_index, i) for i in order}
            return [dataclasses.replace(futures[i].result(), candidate=cands[i]) for i in range(len(cands))]
    finally:
        _JOBS = ()


def _residual_rms(problem: Problem, i: int, sim: Simulated) -> float:
    run = problem.runs[i]
    sel = sim.t <= problem.active_end[i] + 1e-12
    meas = run.measurement.signal(problem.signal)[run.index[: len(sim.t)]]
    return float(np.sqrt(np.mean((sim.signal(problem.signal)[sel] - meas[sel]) ** 2)))


def _verdict(acc: FitResult, base: FitResult, final: FitResult) -> str:
    parts = ", ".join(f"{spec.name} = {v:.4g} ± {s:.2g} {spec.unit}"
                      for spec, v, s in zip(final.candidate.parameters, final.values, final.stderr))
    where = f" in stage {final.candidate.variant}" if final.candidate.variant else ""
    return (f"cause: {acc.cause}{where} ({parts}); it lowers the score by {base.bic - acc.bic:.0f} and the "
            f"held-out error from {base.error_holdout:.3f} to {acc.error_holdout:.3f} "
            f"(gain {1 - acc.error_holdout / base.error_holdout:.2f}{_excess_txt(acc, base)}).")


def _excess_txt(acc: FitResult, base: FitResult) -> str:
    if not base.error_excess_holdout > 0 or not math.isfinite(acc.error_excess_holdout):
        return ""
    return f"; {1 - acc.error_excess_holdout / base.error_excess_holdout:.2f} of the error beyond the noise"


__all__ = ["run_diagnosis", "DiagnosisResult", "simulate_windows"]
