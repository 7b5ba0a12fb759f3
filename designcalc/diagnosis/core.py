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
   a forward selection then adds one mechanism at a time under the same rules (at most
   :data:`MAX_MECHANISMS`; never two that exclude each other, ``Mechanism.excludes``);
   the second stage: mechanisms marked ``Mechanism.second_stage`` (no closed form, about 10 times
   slower to simulate, or nesting a first-stage mechanism) are fitted only when the first-stage result leaves the record not
   ``explained`` (:func:`designcalc.diagnosis.residuals.verdict`), then as single mechanisms and in
   the forward selection as usual, their answer kept only when it beats the first stage's by the
   same evidence rules (all at once when ``causes`` names them);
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
from typing import Callable

import numpy as np

from ..errors import SimulationError
from ..sdof.model import SdofStepModel
from . import mechanisms as mech
from . import terms
from .mechanisms.base import excluded, second_stage
from .sdofrig import as_rig
from .discrepancy import Signature, findings, measured_signature, p2p_noise, simulated_signature
from .fit import FitResult, Problem, error_ratio, fit_baseline, fit_candidate, make_problem, simulate_windows
from .simulate import Simulated, measured, prepare_run, simulate_run

BIC_THRESHOLD = 10.0
MAX_MECHANISMS = 3  # forward selection: at most this many mechanisms are named at once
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
    first: FitResult | None = None  # the mechanism named in the first selection step
    steps: tuple[tuple[FitResult, ...], ...] = ()  # the fits of each forward-selection step
    residual_baseline: object = None  # designcalc.diagnosis.residuals.ResidualAnalysis
    residual_extended: object = None
    torque_gain_alternative: dict | None = None  # :func:`_torque_gain_alternative`

    @property
    def verdict(self) -> str:
        """``explained``, ``partially explained`` or ``not explained``: the extended model's
        residual against the noise, level and whiteness (:func:`designcalc.diagnosis.residuals.verdict`);
        ``extended`` when it is explained only with discovered terms in the model (:attr:`extension`:
        data-driven terms outside the physical vocabulary)."""
        from .residuals import verdict

        v = verdict(self.residual_extended, self.residual_baseline if self.final is not None else None)
        if v == "explained" and self.extension:
            return "extended"
        return v

    @property
    def extension(self) -> list[dict]:
        """The discovered terms of the extended model (``extension`` of diagnosis.json,
        :func:`designcalc.diagnosis.terms.extension`); [] when the named mechanisms suffice."""
        return terms.extension(self.final)

    @property
    def unexplained(self) -> list[dict]:
        """The structure left in the extended model's residual (oscillations, drift, a stage or a
        regime), each ``{"kind", "description", ...}`` (:func:`designcalc.diagnosis.residuals.analyse`);
        numbers may be numpy scalars (``designcalc.files.outputs.write_json`` writes plain JSON)."""
        return [dict(f) for f in self.residual_extended.findings]

    @property
    def causes(self) -> tuple[str, ...]:
        """The named mechanisms in the order the forward selection added them (the most important
        first), ``("none",)`` when nothing is named."""
        causes = self.accepted.candidate.causes if self.accepted is not None else ()
        return causes or (mech.NONE,)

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

    def nuisance(self) -> dict:
        """Parameters of the test, not of the rig, estimated with it and never named as a cause:
        ``velocity_offset`` [rad/s] of a measured ω (the mean over the rest after the motion,
        :func:`designcalc.diagnosis.fit.velocity_offset`) and ``angle_offset`` [rad] of a measured
        θ (the mean of measured minus simulated θ over the active record: the sensor's zero), and
        the nuisance parameters fitted jointly with the models: ``initial_angle_offset`` [rad] (a
        record without a torque plateau, :func:`.mechanisms.initial_angle_nuisance`) and
        ``trigger_delay`` [s] (a record without a torque column,
        :func:`.mechanisms.trigger_delay_nuisance`). Each is ``{value, stderr, unit}`` (the first
        run's) with ``per_run`` when there are several runs."""
        from ..signals.measurement import difference_noise

        out: dict = {}
        velocity, angle = [], []
        for i, r in enumerate(self.problem.runs):
            name = r.measurement.source
            if r.velocity_offset is not None:
                velocity.append({"run": name, "value": r.velocity_offset[0], "stderr": r.velocity_offset[1]})
            if "theta" in r.measurement.measured:
                # measured minus simulated angle over the active record (the zero of the angle sensor)
                sim = self.extended.sims[i]
                sel = (sim.t >= r.t_start) & (sim.t <= self.problem.active_end[i] + 1e-12)
                raw = r.measurement.theta[r.index[: len(sim.t)]][sel]
                th = r.measurement.theta
                n = max(int(np.count_nonzero(sel)), 1)
                angle.append({"run": name, "value": float(np.mean(raw - sim.theta[sel])),
                              "stderr": difference_noise(th[-max(len(th) // 10, 8):]) / math.sqrt(n)})
        for key, rows, unit in (("velocity_offset", velocity, "rad/s"), ("angle_offset", angle, "rad")):
            if rows:
                out[key] = {"value": float(rows[0]["value"]), "stderr": float(rows[0]["stderr"]), "unit": unit}
                if len(self.problem.runs) > 1:
                    out[key]["per_run"] = [dict(r, value=float(r["value"]), stderr=float(r["stderr"])) for r in rows]
        out.update(_nuisance_params(self.final if self.final is not None else self.baseline_fit,
                                    [r.measurement.source for r in self.problem.runs]))
        return out

    def ranking(self) -> list[dict]:
        """Every candidate cause (best variant of each) and the baseline, best score first."""
        best: dict[str, FitResult] = {}
        for f in self.fits:
            if f.cause not in best or f.bic < best[f.cause].bic:
                best[f.cause] = f
        if self.first is not None:  # the named variant represents its cause
            best[self.first.cause] = self.first
        rows = list(best.values()) + [self.baseline_fit]
        rows.sort(key=lambda f: f.bic)
        base = self.baseline_fit
        out = []
        for f in rows:
            out.append({
                "cause": f.cause,
                "parameters": _params(f, with_terms=True),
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
            "causes": list(self.causes),
            "verdict": self.verdict,
            "extension": self.extension,
            "unexplained": self.unexplained,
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
                "per_run": [dict({"run": name, "level": s}, **p.noise_model(i).to_dict())
                            for i, (name, s) in enumerate(zip(runs, p.noise))],
                "method": _noise_method(p),
            },
            "forcing": [{"run": name, "method": r.forcing_note or "the case's excitation (no torque column)"}
                        for name, r in zip(runs, p.runs)],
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
            "nuisance": self.nuisance(),
            "torque_gain_alternative": self.torque_gain_alternative,
            "absent": mech.absent(p.runs[0].model),
            "warnings": list(self.warnings),
        }


def _noise_method(p: Problem) -> str:
    """How the noise of the fit signal was modelled, one sentence (each record's model in
    ``noise.per_run``)."""
    coloured = [p.noise_model(i) for i in range(len(p.runs)) if not p.noise_model(i).white]
    base = "std of second differences / sqrt(6) over the final tenth of each record (white noise)"
    if not coloured:
        return base
    kinds = []
    for nm in coloured:
        if nm.moving_average:
            k = f"MA({nm.order}) from the acquisition chain's FIR filter, whitened exactly (Cholesky factor)"
        elif "acquisition chain" in nm.method:
            k = f"AR({nm.order}) from the acquisition chain's noise autocorrelation"
        else:
            k = f"AR({nm.order}) by Yule-Walker on the quiet tail and the pre-trigger rest"
        if k not in kinds:
            kinds.append(k)
    return (f"coloured noise in {len(coloured)} of {len(p.runs)} record(s): {'; '.join(kinds)}; the whitened "
            "residuals give chi2, BIC, standard errors and the residual tests; level = the noise's marginal "
            "standard deviation" + ("; elsewhere " + base if len(coloured) < len(p.runs) else ""))


def _residual_analysis(problem: Problem, view: ModelView):
    """The residual of one model (baseline or extended) over every run's active window, analysed
    (:func:`designcalc.diagnosis.residuals.analyse`) with the model's impact times, the damper stage
    and the impact regime of every sample, and the rig's natural frequency as a suspect."""
    from .residuals import ResidualRun, analyse

    runs = []
    f_n = None
    for i, (r, sim, sig) in enumerate(zip(problem.runs, view.sims, view.signatures)):
        sel = (sim.t >= r.t_start) & (sim.t <= problem.active_end[i] + 1e-12)
        if np.count_nonzero(sel) < 16:
            continue
        y = measured(r, sim, problem.signal)[sel]
        res = sim.signal(problem.signal)[sel] - y
        if problem.signal == "theta" and "theta" in r.measurement.measured:
            res = res - float(np.mean(res))  # the angle offset, profiled out as in the fit
        model = r.model
        shift = float(getattr(model, "angle_offset", 0.0))
        stage = np.array([model.damper.stage_at(float(x)).short for x in sim.theta[sel] - shift], dtype=object)
        tau_n = sig.metrics.natural_period
        t_norm = (sim.t[sel] - r.t_start) / tau_n if tau_n > 0 else np.zeros(np.count_nonzero(sel))
        regime = np.full(len(t_norm), None, dtype=object)
        for span in sig.metrics.regimes:
            regime[(t_norm >= span["t_start"]) & (t_norm <= span["t_end"])] = span["regime"]
        ref = float(np.mean(r.measurement.signal(problem.signal)[-max(len(r.measurement.t) // 10, 1):]))
        if problem.signal == "theta":
            ref += sim.theta_shift
        t_sel, sigma = sim.t[sel], problem.noise[i]
        nm = problem.noise_model(i)
        if not nm.white:  # coloured noise: the tests see the whitened residual (an AR's first p samples dropped)
            res, sigma = nm.whiten(res), nm.innovation_sd
            t_sel, stage, regime = t_sel[nm.dropped:], stage[nm.dropped:], regime[nm.dropped:]
        runs.append(ResidualRun(t=t_sel, residual=res, sigma=sigma, unit=UNITS[problem.signal],
                                impact_times=np.asarray(sig.metrics.impact_times, dtype=float) + r.t_start,
                                stage=stage, regime=regime, signal_rms=float(np.sqrt(np.mean((y - ref) ** 2))),
                                name=r.measurement.source if len(problem.runs) > 1 else ""))
        if f_n is None and tau_n > 0 and math.isfinite(tau_n):
            f_n = 1.0 / tau_n
    return analyse(runs, suspects={"natural_frequency_hz": f_n} if f_n else None)


def _params(f: FitResult, with_terms: bool = False) -> dict:
    """The fitted parameters of ``f``'s mechanisms (SI, standard errors); its discovered terms'
    coefficients too with ``with_terms`` (they are reported under ``extension``)."""
    if f.candidate is None:
        return {}
    out = {}
    i = 0
    for part in f.candidate.parts:
        for spec in part.parameters:
            entry = {"value": float(f.values[i]), "stderr": float(f.stderr[i]), "unit": spec.unit}
            if part.variant is not None:
                entry["stage"] = part.variant
            if part.cause not in mech.NUISANCES and (with_terms or part.term is None):
                out[spec.name] = entry
            i += 1
    return out


def _nuisance_params(f: FitResult | None, names: list[str] | None = None) -> dict:
    """The nuisance parameters of the test fitted with ``f``: ``{name: {value, stderr, unit}}``;
    a nuisance of each record (its torque plateau levels, its start angle) gets ``per_run`` (the
    record's name, value and standard error) when there are several records, its value and
    standard error those of the first."""
    if f is None or f.candidate is None:
        return {}
    rows: dict = {}
    i = 0
    for part in f.candidate.parts:
        for spec in part.parameters:
            if part.cause in mech.NUISANCES:
                rows.setdefault(spec.name, []).append((part.run, float(f.values[i]), float(f.stderr[i]), spec.unit))
            i += 1
    out = {}
    for name, entries in rows.items():
        run, value, stderr, unit = entries[0]
        out[name] = {"value": value, "stderr": stderr, "unit": unit}
        if names is not None and len(names) > 1 and run is not None:
            out[name]["per_run"] = [{"run": names[r], "value": v, "stderr": e} for r, v, e, _ in entries]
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
    speeds = [float(np.nanmax(np.abs(r.measurement.omega))) for r in problem.runs
              if r.measurement.omega is not None and len(r.measurement.omega)]
    speed = max(speeds, default=0.0)
    return mech.Context(reference_stiffness=k, reference_frequency=math.sqrt(k / model.inertia),
                        torque_step=float(max(steps)), visited_stages=visited,
                        hysteresis_scale=hysteresis_scale, coulomb_torque=coulomb_torque,
                        velocity_scale=speed if math.isfinite(speed) else 0.0)


def _nuisances(problem: Problem, model, ctx: mech.Context) -> mech.Candidate | None:
    """The nuisances of the test fitted jointly with every model, the baseline included:

    * a single record without a torque plateau before the release: the initial angle
      (:func:`.mechanisms.initial_angle_nuisance`); without a torque column: the trigger delay
      (:func:`.mechanisms.trigger_delay_nuisance`);
    * per record with a noisy measured torque: the levels of its initial and final plateaus with
      their standard errors as priors (:func:`.mechanisms.torque_level_nuisance`);
    * per record that starts in motion without a measured angle: the start angle
      (:func:`.mechanisms.start_angle_nuisance`);
    * when a torque channel gives a gain uncertainty: the torque gain, shared by the records
      (:func:`.mechanisms.torque_gain_nuisance`)."""
    parts = []
    chain = as_rig(model).starts_at_static_rest  # a chain rig: released from its static rest
    if len(problem.runs) == 1 and not chain:
        run0 = problem.runs[0]
        if run0.unsettled_torque > 0:
            parts.append(mech.initial_angle_nuisance(model, ctx, run0.unsettled_torque))
        elif run0.measurement.torque is None and run0.at_rest:
            parts.append(mech.trigger_delay_nuisance(run0.t_start, run0.measurement.sample_period))
    for i, r in enumerate(problem.runs):
        levels = mech.torque_level_nuisance(i, *r.torque_plateaus)
        if levels is not None:
            parts.append(levels)
        if r.start_angle_bound > 0 and not chain:
            parts.append(mech.start_angle_nuisance(i, r.start_angle_bound))
    gain = max((r.torque_gain_uncertainty for r in problem.runs), default=0.0)
    if gain > 0:
        parts.append(mech.torque_gain_nuisance(gain))
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else mech.combine(*parts)


def run_diagnosis(model: SdofStepModel, measurements, *, causes: tuple[str, ...] | None = None,
                  signal: str = "auto", holdout: str = "auto", train_fraction: float = 0.6,
                  n_starts: int = 2, max_nfev: int = 40, hysteresis_scale: float = 1.0,
                  coulomb_torque: float = 0.0, workers: int | None = None,
                  progress: Callable[[int, int, str], None] | None = None,
                  torque_gain_uncertainty: float | None = None) -> DiagnosisResult:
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
    progress : callable, optional
        ``progress(done, total, label)`` after each candidate fit (a progress bar); ``total``
        grows when the forward selection plans more fits.
    torque_gain_uncertainty : float, optional
        Fit the torque transducer's gain as a nuisance of every model with this relative
        uncertainty [-] at least (as a channel's ``gain_uncertainty``). Without it, and with no
        channel declaring one, the gain is tried after the selection when the named causes are
        ones it can pass for (:func:`_torque_gain_alternative`); when the gain explains the record
        better by the evidence rules, the diagnosis is run again with the gain as a nuisance
        (prior N(1, 0.1²)) and says so: the record demands it.
    """
    measurements = list(measurements)
    runs = [prepare_run(model, m) for m in measurements]
    if torque_gain_uncertainty is not None:
        runs = [dataclasses.replace(r, torque_gain_uncertainty=max(r.torque_gain_uncertainty,
                                                                   float(torque_gain_uncertainty))) for r in runs]
    problem = make_problem(runs, signal, train_fraction, holdout)
    warnings = [f"{m.source}: {w}" for m in measurements for w in m.warnings]

    measured = tuple(measured_signature(r) for r in problem.runs)
    ctx = _context(problem, measured, hysteresis_scale, coulomb_torque)
    nuis = _nuisances(problem, model, ctx)
    if nuis is None:
        baseline_fit = fit_baseline(problem)
        base_models = [r.model for r in problem.runs]
    else:
        baseline_fit = fit_candidate(problem, nuis, n_starts=1, max_nfev=max_nfev)
        base_models = [nuis.build_for(r.model, baseline_fit.values, i) for i, r in enumerate(problem.runs)]
    baseline = _view(problem, base_models)
    discrepancies = []
    for i, (r, sm, sb) in enumerate(zip(problem.runs, measured, baseline.signatures)):
        res = _residual_rms(problem, i, baseline.sims[i])
        name = r.measurement.source if len(problem.runs) > 1 else ""
        discrepancies += findings(sm, sb, res, problem.noise[i], problem.signal, name,
                                  p2p_noise=p2p_noise(r, sm))

    cands = mech.candidates(model, ctx, causes)
    counter = _Counter(progress)
    # the second stage: costly or nesting mechanisms are tried only when the first-stage
    # vocabulary leaves the record not explained (all at once when the causes are named explicitly)
    staged = causes is None
    first_cands = [c for c in cands if not (staged and second_stage(c.cause))]
    later = [c for c in cands if staged and second_stage(c.cause)]
    cache: dict = {}
    residual_baseline = _residual_analysis(problem, baseline)
    fits = tuple(_fit_all(problem, [mech.with_nuisance(c, nuis) for c in first_cands], n_starts, max_nfev, workers,
                          counter=counter))
    out = _select_and_extend(problem, model, first_cands, fits, baseline_fit, baseline, residual_baseline, measured,
                             nuis, n_starts, max_nfev, workers, counter, cache)
    if later and _verdict_of(out["residual_extended"], residual_baseline if out["final"] is not None else None) \
            != "explained":
        fits = fits + tuple(_fit_all(problem, [mech.with_nuisance(c, nuis) for c in later], n_starts, max_nfev,
                                     workers, counter=counter))
        second = _select_and_extend(problem, model, first_cands + later, fits, baseline_fit, baseline,
                                    residual_baseline, measured, nuis, n_starts, max_nfev, workers, counter, cache)
        # the second stage's answer replaces the first's only when it beats it by the same evidence
        # rules (a Stribeck law nests the Coulomb one: an equal fit with more parameters is not named)
        if second["accepted"] is not None and _select([second["accepted"]], out["accepted"] or baseline_fit):
            out = second
    # the third stage: discovered terms (data-driven, designcalc.diagnosis.terms) when the named
    # mechanisms still leave structure; kept only when they beat the named answer by the same rules
    term_cands = terms.candidates(model, ctx) if staged else []
    if term_cands and _verdict_of(out["residual_extended"], residual_baseline if out["final"] is not None else None) \
            != "explained":
        fits_t = fits
        if out["accepted"] is None:  # nothing named: each term alone first
            fits_t = fits + tuple(_fit_all(problem, [mech.with_nuisance(c, nuis) for c in term_cands], n_starts,
                                           max_nfev, workers, counter=counter))
        third = _select_and_extend(problem, model, first_cands + later + term_cands, fits_t, baseline_fit, baseline,
                                   residual_baseline, measured, nuis, n_starts, max_nfev, workers, counter, cache)
        if third["accepted"] is not None and third["accepted"].candidate.terms \
                and _select([third["accepted"]], out["accepted"] or baseline_fit):
            out = third
            fits = fits_t
    warnings += out["warnings"]
    gain_alt = _torque_gain_alternative(problem, nuis, out["accepted"], baseline_fit, max_nfev)
    if gain_alt is not None and gain_alt["better"]:
        # the record demands the gain: the diagnosis again with it as a nuisance of every model
        again = run_diagnosis(model, measurements, causes=causes, signal=signal, holdout=holdout,
                              train_fraction=train_fraction, n_starts=n_starts, max_nfev=max_nfev,
                              hysteresis_scale=hysteresis_scale, coulomb_torque=coulomb_torque, workers=workers,
                              progress=progress, torque_gain_uncertainty=UNDECLARED_GAIN_UNCERTAINTY)
        said = (f"the torque transducer's gain was fitted as a nuisance of every model (prior N(1, "
                f"{UNDECLARED_GAIN_UNCERTAINTY:g}²), no gain_uncertainty declared) because the record demands it: "
                + gain_alt["note"])
        return dataclasses.replace(again, warnings=(said,) + again.warnings, torque_gain_alternative=gain_alt)
    if gain_alt is not None:
        warnings.append(gain_alt["note"])
    discrepancies.insert(0, out["sentence"])
    final, residual_extended = out["final"], out["residual_extended"]
    from .residuals import verdict_sentence

    line = verdict_sentence(residual_extended, residual_baseline if final is not None else None)
    found = terms.extension(final)
    if found and line.startswith("explained"):
        line = ("extended: explained only with data-driven terms outside the physical vocabulary ("
                + ", ".join(e["term"] + (f"[{e['stage']}]" if "stage" in e else "") for e in found) + "), not a named "
                "cause; " + line)
    discrepancies.insert(1, "verdict: " + line)
    return DiagnosisResult(cause=out["cause"], accepted=out["accepted"], final=final, baseline_fit=baseline_fit,
                           fits=fits, problem=problem, baseline=baseline, extended=out["extended"], measured=measured,
                           discrepancies=tuple(discrepancies), remaining=tuple(out["remaining"]), gain=out["gain"],
                           warnings=tuple(warnings), first=out["first"], steps=tuple(out["steps"]),
                           residual_baseline=residual_baseline, residual_extended=residual_extended,
                           torque_gain_alternative=gain_alt)


def _verdict_of(extended, baseline) -> str:
    """The verdict of :func:`designcalc.diagnosis.residuals.verdict` (what the second stage asks)."""
    from .residuals import verdict

    return verdict(extended, baseline)


def _select_and_extend(problem: Problem, model, cands, fits, baseline_fit: FitResult, baseline: ModelView,
                       residual_baseline, measured, nuis, n_starts: int, max_nfev: int, workers, counter, cache: dict) -> dict:
    """The selection among the fitted single candidates ``fits``, the forward selection over
    ``cands`` (never two mechanisms that exclude each other, :func:`.mechanisms.base.excluded`),
    the backward elimination, the refit on all the data and the extended model's view and
    residual analysis; forward-step fits are kept in ``cache`` (a second stage refits none of
    the first's)."""
    warnings: list[str] = []
    accepted = final = first = None
    cause = mech.NONE
    steps: list[tuple[FitResult, ...]] = []
    if fits:
        accepted = first = _select(fits, baseline_fit)
        steps.append(fits)
        if accepted is not None:
            cause = accepted.candidate.causes[0] if accepted.candidate.causes else mech.NONE
            ordered = sorted(fits, key=lambda f: f.bic)
            for f in ordered:
                if f.bic < accepted.bic and f is not accepted:
                    warnings.append(f"{f.label} scored better ({f.bic:.1f} < {accepted.bic:.1f}) but fails the "
                                    "held-out test (it fits the training window only)")
            second = next((f for f in ordered if f.cause != accepted.cause and f.bic >= accepted.bic), None)
            if second is not None and second.bic - accepted.bic < BIC_THRESHOLD:
                warnings.append(f"{accepted.cause} and {second.cause} are not clearly separated "
                                f"(score difference {second.bic - accepted.bic:.1f} < {BIC_THRESHOLD:.0f})")
        # forward selection: add one more mechanism while one passes the same evidence rules
        while accepted is not None:
            named = {p.cause for p in accepted.candidate.parts if p.cause not in mech.NUISANCES}
            room_m = len(accepted.candidate.causes) < MAX_MECHANISMS
            room_t = len(accepted.candidate.terms) < terms.MAX_TERMS
            pieces = [(p, v) for p, v in accepted.candidate.split(accepted.values) if p.cause not in mech.NUISANCES]
            more = [mech.with_nuisance(mech.combine(*(p for p, _ in pieces), c), nuis)
                    for c in cands if c.cause not in named and not excluded(c.cause, named)
                    and (room_t if c.term is not None else room_m)]
            if not more:
                break
            prefix = np.concatenate([v for _, v in pieces])
            keys = [(c.label, prefix.tobytes()) for c in more]
            todo = [c for c, k in zip(more, keys) if k not in cache]
            for c, f in zip(todo, _fit_all(problem, todo, n_starts, max_nfev, workers, prefix=prefix,
                                           counter=counter)):
                cache[(c.label, prefix.tobytes())] = f
            step = tuple(cache[k] for k in keys)
            steps.append(step)
            better = _select(step, accepted)
            if better is None:
                break
            accepted = better
        if accepted is not None and len(accepted.candidate.causes) + len(accepted.candidate.terms) > 1:
            accepted = _eliminate(problem, accepted, max_nfev)
            cause = accepted.candidate.causes[0] if accepted.candidate.causes else mech.NONE
        if accepted is not None:
            final = fit_candidate(problem, accepted.candidate, windows=problem.all_windows, start=accepted.values,
                                  max_nfev=max_nfev)
            if not math.isfinite(final.chi2) or final.chi2 >= PENALTY_CHI2 * max(final.n, 1):
                final = accepted  # the refit hit unsimulable models: keep the training fit
    if final is not None:
        ext_models = [final.candidate.build_for(r.model, final.values, i) for i, r in enumerate(problem.runs)]
        try:
            extended = _view(problem, ext_models)
        except SimulationError:
            final = accepted
            ext_models = [final.candidate.build_for(r.model, final.values, i) for i, r in enumerate(problem.runs)]
            extended = _view(problem, ext_models)
        extended = ModelView(final.candidate.build(model, final.values), extended.sims, extended.signatures,
                             extended.error_full, extended.error_theta_full)
        gain = 1.0 - accepted.error_holdout / baseline_fit.error_holdout
        sentence = _verdict(accepted, baseline_fit, final)
    else:
        extended = ModelView(model, baseline.sims, baseline.signatures, baseline.error_full,
                             baseline.error_theta_full)
        gain = 0.0
        best_txt = ""
        if fits:
            from . import words

            b = min(fits, key=lambda f: f.bic)
            d = baseline_fit.bic - b.bic
            dh = baseline_fit.chi2_holdout - b.chi2_holdout
            best_txt = (f" (the best candidate, {b.label}, {'lowers' if d >= 0 else 'raises'} the score by "
                        f"{words.score(abs(d))}: {words.evidence(d)} evidence; on the held-out data its chi2 is "
                        f"{'lower' if dh >= 0 else 'higher'} by {words.score(abs(dh))}, the threshold is "
                        f"{HOLDOUT_THRESHOLD:.0f} lower)")
        sentence = ("no candidate mechanism explains the data better than the baseline beyond "
                    f"the noise: cause = none{best_txt}.")
    remaining = []
    if final is not None:
        for i, (r, sm, se) in enumerate(zip(problem.runs, measured, extended.signatures)):
            res = _residual_rms(problem, i, extended.sims[i])
            name = r.measurement.source if len(problem.runs) > 1 else ""
            remaining += findings(sm, se, res, problem.noise[i], problem.signal, name, what="predicted by the extended model",
                                  p2p_noise=p2p_noise(r, sm))
    residual_extended = _residual_analysis(problem, extended) if final is not None else residual_baseline
    return dict(accepted=accepted, final=final, first=first, cause=cause, steps=steps, warnings=warnings,
                extended=extended, gain=gain, sentence=sentence, remaining=remaining,
                residual_extended=residual_extended)


#: causes a torque transducer's calibration error can pass for: they move the static angles under
#: the measured plateaus (a gain g scales the applied torque step and both static torques by 1/g)
GAIN_MIMICS = ("stiffness_error", "hysteresis_level", "coulomb_friction")
#: relative standard uncertainty of the gain prior of the alternative [-]: a load cell whose
#: calibration nobody stated, within ±10 % (one standard deviation)
UNDECLARED_GAIN_UNCERTAINTY = 0.1


def _torque_gain_alternative(problem: Problem, nuis, accepted: FitResult | None, baseline_fit: FitResult,
                             max_nfev: int) -> dict | None:
    """Can a torque transducer gain stand for the named causes? (issue: a 3 % calibration error
    was named a stiffness error at its bound, or three mechanisms.)

    Only when no torque channel declared a ``gain_uncertainty`` (then the gain is a nuisance of
    every model already), every record has a measured torque and the named causes include one of
    :data:`GAIN_MIMICS`: the named causes it cannot pass for, the test's nuisances and the gain
    (prior N(1, 0.1²), :func:`.mechanisms.torque_gain_nuisance`) are fitted on the training
    windows and compared with the named causes by the same score. When the gain scores within :data:`BIC_THRESHOLD` of them
    or better (and beats the baseline by the evidence rules), the record cannot tell a calibration
    error from the named causes, or prefers it: ``{"value", "stderr", "score", "score_named",
    "chi2_holdout", "chi2_holdout_named", "better", "note"}`` (score = BIC on the training data,
    χ² on the held-out data; ``note`` the warning in words). None otherwise."""
    if accepted is None or not set(accepted.candidate.causes) & set(GAIN_MIMICS):
        return None
    if any(r.torque_gain_uncertainty > 0 or r.measurement.torque is None for r in problem.runs):
        return None
    gain = mech.torque_gain_nuisance(UNDECLARED_GAIN_UNCERTAINTY)
    # the named causes the gain cannot pass for stay; the test's nuisances and the gain are added
    kept = [p for p in accepted.candidate.parts if p.cause not in mech.NUISANCES and p.cause not in GAIN_MIMICS]
    alt = mech.combine(*kept, *(nuis.parts if nuis is not None else ()), gain)
    try:
        fit = fit_candidate(problem, alt, n_starts=1, max_nfev=max_nfev)
    except SimulationError:
        return None
    if _select((fit,), baseline_fit) is None:
        return None  # the gain explains nothing beyond the baseline
    if fit.bic - accepted.bic > BIC_THRESHOLD:
        return None  # the named causes are clearly better: the record tells them apart
    k = next(i for i, spec in enumerate(fit.candidate.parameters) if spec.name == "torque_gain")
    g, se = float(fit.values[k]), float(fit.stderr[k])
    better = _select((fit,), accepted) is not None
    named = " + ".join(accepted.candidate.causes)
    with_ = " + ".join(p.cause for p in kept)
    how = "explains the record better than" if better else "explains the record as well as"
    note = (f"a torque transducer gain of {g:.4g} ± {se:.2g} (reading = gain × true torque, "
            f"{'with ' + with_ if kept else 'no other cause'}) {how} "
            f"{named} (score {fit.bic:.1f} against {accepted.bic:.1f}; held-out chi2 {fit.chi2_holdout:.1f} against "
            f"{accepted.chi2_holdout:.1f}): {'the named causes may be a calibration error' if better else 'this record cannot tell a calibration error from the named causes'}; "
            "declare the load cell's gain_uncertainty in [measurement.torque] (then the gain is fitted with every "
            "model), or calibrate it")
    return {"value": g, "stderr": se, "score": float(fit.bic), "score_named": float(accepted.bic),
            "chi2_holdout": float(fit.chi2_holdout), "chi2_holdout_named": float(accepted.chi2_holdout),
            "better": better, "note": note}


def _select(fits, current: FitResult) -> FitResult | None:
    """The best-scoring fit that beats ``current`` (the baseline, or the mechanisms named so far)
    by ΔBIC > :data:`BIC_THRESHOLD` on the training data and by Δχ² > :data:`HOLDOUT_THRESHOLD`
    on the held-out data; None when no fit does."""
    for f in sorted(fits, key=lambda f: f.bic):
        if current.bic - f.bic > BIC_THRESHOLD and current.chi2_holdout - f.chi2_holdout > HOLDOUT_THRESHOLD:
            return f
    return None


def _without(fit: FitResult, drop: int) -> tuple[mech.Candidate, np.ndarray]:
    """The candidate of ``fit`` without its part ``drop`` and the fitted values of the others."""
    pieces = [pv for i, pv in enumerate(fit.candidate.split(fit.values)) if i != drop]
    cand = pieces[0][0] if len(pieces) == 1 else mech.combine(*(p for p, _ in pieces))
    return cand, np.concatenate([v for _, v in pieces])


def _eliminate(problem: Problem, fit: FitResult, max_nfev: int) -> FitResult:
    """Backward elimination after the forward selection, and the order of importance.

    A mechanism added early can become redundant once later ones are in (uniform viscous
    damping stands in for stage damping until the Coulomb friction is named). Each named
    mechanism must still pass the evidence rules against the model without it (ΔBIC >
    :data:`BIC_THRESHOLD`, held-out Δχ² > :data:`HOLDOUT_THRESHOLD`); the one that fails by the
    most is dropped and the rest refitted, until all pass. The survivors are then ordered by
    importance: the rise of the score when each is removed, largest first (a nuisance part of the
    test stays, last)."""
    def mechanisms(f):
        return [i for i, p in enumerate(f.candidate.parts) if p.cause not in mech.NUISANCES]

    while True:
        idx = mechanisms(fit)
        reduced = {}
        for i in idx:
            cand, start = _without(fit, i)
            reduced[i] = fit_candidate(problem, cand, start=start, max_nfev=max_nfev)
        worth = {i: (r.bic - fit.bic, r.chi2_holdout - fit.chi2_holdout) for i, r in reduced.items()}
        weak = [i for i, (db, dh) in worth.items() if not (db > BIC_THRESHOLD and dh > HOLDOUT_THRESHOLD)]
        if not weak:
            break
        fit = reduced[min(weak, key=lambda i: worth[i][0])]
        if len(mechanisms(fit)) == 1:
            return fit
    parts = fit.candidate.parts
    order = sorted(idx, key=lambda i: -worth[i][0]) + [i for i in range(len(parts)) if i not in idx]
    if order == list(range(len(order))):
        return fit
    pieces = fit.candidate.split(fit.values)
    cand = mech.combine(*(pieces[i][0] for i in order))
    values = np.concatenate([pieces[i][1] for i in order])
    at = np.cumsum([0] + [len(p.parameters) for p in parts])
    sel = np.concatenate([np.arange(at[i], at[i + 1]) for i in order])
    return dataclasses.replace(fit, candidate=cand, values=values, stderr=fit.stderr[sel],
                               starts=tuple(np.asarray(fit.starts)[sel]) if len(fit.starts) == len(sel) else fit.starts)


_JOBS: tuple = ()  # (problem, candidates, n_starts, max_nfev, prefix) for forked workers


def _fit_index(i: int) -> FitResult:
    problem, cands, n_starts, max_nfev, prefix = _JOBS
    f = fit_candidate(problem, cands[i], n_starts=n_starts, max_nfev=max_nfev, prefix=prefix)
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


class _Counter:
    """Candidate fits planned and done, reported to a ``progress(done, total, label)`` callable."""

    def __init__(self, progress=None):
        self.progress, self.done, self.total = progress, 0, 0

    def plan(self, n: int) -> None:
        self.total += n
        self.tick(None, 0)

    def tick(self, label: str | None, n: int = 1) -> None:
        self.done += n
        if self.progress is not None:
            self.progress(self.done, self.total, label)


def _fit_all(problem: Problem, cands, n_starts: int, max_nfev: int, workers: int | None = None,
             prefix: np.ndarray | None = None, counter: _Counter | None = None):
    """Fit every candidate, every variant of a cause included (stiffness_error: one per stage the
    motion visits; a grid screening that fitted only the best few variants missed the true stage
    when two stages gave similar grid costs).

    The fits are independent and deterministic: with ``workers`` > 1 (see :func:`_workers`) they
    run in forked processes, with identical results."""
    global _JOBS
    counter = counter or _Counter()
    counter.plan(len(cands))
    n = _workers(workers, len(cands), as_rig(problem.runs[0].model).heavy_simulation)
    if n <= 1:
        out = []
        for c in cands:
            out.append(fit_candidate(problem, c, n_starts=n_starts, max_nfev=max_nfev, prefix=prefix))
            counter.tick(c.label)
        return out
    from concurrent.futures import ProcessPoolExecutor, as_completed

    _JOBS = (problem, tuple(cands), n_starts, max_nfev, prefix)
    try:
        # the two-parameter fits first: the longest jobs start early
        order = sorted(range(len(cands)), key=lambda i: -len(cands[i].parameters))
        with ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("fork")) as ex:
            futures = {i: ex.submit(_fit_index, i) for i in order}
            index = {f: i for i, f in futures.items()}
            for fut in as_completed(futures.values()):
                counter.tick(cands[index[fut]].label)
            return [dataclasses.replace(futures[i].result(), candidate=cands[i]) for i in range(len(cands))]
    finally:
        _JOBS = ()


def _residual_rms(problem: Problem, i: int, sim: Simulated) -> float:
    run = problem.runs[i]
    sel = sim.t <= problem.active_end[i] + 1e-12
    meas = measured(run, sim, problem.signal)
    return float(np.sqrt(np.mean((sim.signal(problem.signal)[sel] - meas[sel]) ** 2)))


def _verdict(acc: FitResult, base: FitResult, final: FitResult) -> str:
    """The first finding: the named mechanisms, their parameters and the evidence, in words."""
    from . import words

    named, extra = [], []
    for part, values in final.candidate.split(final.values):
        if part.cause in mech.NUISANCES:
            continue
        k0 = list(final.candidate.parts).index(part)
        offset = sum(len(p.parameters) for p in final.candidate.parts[:k0])
        pars = ", ".join(f"{spec.name} = {words.quantity(v, final.stderr[offset + j], spec.unit)}"
                         for j, (spec, v) in enumerate(zip(part.parameters, values)))
        where = f" in stage {part.variant}" if part.variant else ""
        if part.term is not None:
            extra.append(f"{part.term.label}: {pars} × {part.term.expression}")
            continue
        named.append(f"{part.cause}{where} ({pars})")
    delta = base.bic - acc.bic
    gain = 1 - acc.error_holdout / base.error_holdout
    said = f"cause{'s' if len(named) > 1 else ''}: {' + '.join(named)}" if named else "no named cause"
    if extra:
        said += ("; with the data-driven extra torque " + " + ".join(extra)
                 + " (terms outside the physical vocabulary, not a named cause)")
    return (f"{said}. The evidence is {words.evidence(delta)} "
            f"(the score falls by {words.score(delta)}, the threshold is {BIC_THRESHOLD:.0f}); the held-out error "
            f"falls from {words.percent(base.error_holdout)} to {words.percent(acc.error_holdout)} of the signal "
            f"(gain {gain:.2f}{_excess_txt(acc, base)}).")


def _excess_txt(acc: FitResult, base: FitResult) -> str:
    if not base.error_excess_holdout > 0 or not math.isfinite(acc.error_excess_holdout):
        return ""
    return f"; {1 - acc.error_excess_holdout / base.error_excess_holdout:.2f} of the error beyond the noise"


__all__ = ["run_diagnosis", "DiagnosisResult", "simulate_windows"]
