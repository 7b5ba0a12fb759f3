"""Fitting candidate mechanisms to measured runs: noise, windows, residuals, bounded least squares.

Residuals are those of the *fit signal* (the velocity ω when the record has a measured velocity
column, the vibrometer's own quantity; else θ; else α), divided by the run's noise level σ, so
that the sum of squares is χ² with white noise. θ obtained by integrating a noisy velocity is
not used for fitting: its noise is a random walk, not white, and would make χ² meaningless.

The noise level of each run is estimated from the data, from second differences of the fit signal
in the final tenth of the record (:func:`designcalc.files.measured.difference_noise`: exact for white
noise; a slowly moving signal adds only (ω τ_s)² of its amplitude; if the record still moves fast
there, the estimate is too large and the diagnosis more conservative).

Windows: the *active* part of a run ends half a natural period after the last time the moving RMS
of ω (over a quarter period) exceeds three noise levels; the quiet rest after it carries no
information on the mechanisms and is left out of fits and errors. Held-out protocol: with several
runs the last run is held out (the fit sees the others); with one run the fit sees the first
``train_fraction`` of its active part and the rest is held out.

Each candidate is fitted by bounded least squares (:func:`scipy.optimize.least_squares`, trust
region reflective) on parameters normalised to [0, 1] over their bounds (over the logarithm of
the bounds for a parameter flagged ``log``, the spline stiffness), from several starts: the
best points of a coarse grid of start values. Standard errors come from the Jacobian at the
optimum, cov = (JᵀJ)⁻¹ · max(1, χ²/(n − k)) · n/n_eff: the first factor inflates them when the
model does not fit to the noise level, the second when the residual is correlated in time (n_eff
the effective sample size of the residual, Bayley & Hammersley 1946, with Geyer's initial
monotone sequence estimator, :func:`designcalc.diagnosis.residuals.effective_sample_fraction`):
a misfit leaves a smooth residual whose samples are not independent, and the plain Jacobian
errors would claim a precision the data do not carry.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from ..errors import SimulationError
from ..signals.measurement import difference_noise
from ..signals.noise import NoiseModel, fit_noise
from .mechanisms import Candidate
from .simulate import PreparedRun, Simulated, initial_twist, measured, natural_period, simulate_run

PENALTY = 1e3  # normalised residual used when a trial model cannot be simulated


@dataclass(frozen=True)
class Window:
    """Samples of run ``run`` with record time in (lo, hi] (lo inclusive for the first window)."""

    run: int
    lo: float
    hi: float


@dataclass(frozen=True)
class Problem:
    """Runs, fit signal, noise per run, training and held-out windows."""

    runs: tuple[PreparedRun, ...]
    signal: str
    noise: tuple[float, ...]
    train: tuple[Window, ...]
    holdout: tuple[Window, ...]
    active_end: tuple[float, ...]
    protocol: str
    noise_models: tuple[NoiseModel, ...] = ()  # per run; white (today's χ²) or AR (whitened residuals)

    def noise_model(self, run: int) -> NoiseModel:
        if self.noise_models:
            return self.noise_models[run]
        return NoiseModel((), self.noise[run], self.noise[run], "white")

    @property
    def all_windows(self) -> tuple[Window, ...]:
        return tuple(Window(i, r.t_start, self.active_end[i]) for i, r in enumerate(self.runs))


def choose_signal(runs, requested: str = "auto") -> str:
    """The fit signal: ``omega`` if every run measured it, else ``theta``, else ``alpha``."""
    if requested != "auto":
        return requested
    for name in ("omega", "theta", "alpha"):
        if all(name in r.measurement.measured for r in runs):
            return name
    return "omega"


def estimate_noise(y: np.ndarray) -> float:
    """Noise level of a fit signal from its final tenth (see the module docstring) [unit of y]."""
    tail = y[-max(len(y) // 10, 16):]
    sigma = difference_noise(tail)
    floor = 1e-9 * max(float(np.sqrt(np.mean(y ** 2))), 1e-300)
    return max(sigma, floor)


def noise_model(run: PreparedRun, signal: str, end: float | None = None) -> NoiseModel:
    """The noise model of a run's fit signal (:func:`designcalc.signals.noise.fit_noise`) from the
    samples that hold only noise: the final tenth of the record and, for a run released from rest,
    the pre-trigger samples before the release (the rest after the active part was tried: it still
    holds the rig's last slow swing below the noise, which an AR model takes for coloured noise). White (the level of :func:`estimate_noise`, as for an unfiltered channel) unless the
    portmanteau test rejects whiteness or the channel's acquisition chain says it is filtered;
    then AR(p), whose prediction-error filter whitens the residuals, or MA(q) for a channel behind
    an FIR filter alone, whitened exactly (:class:`designcalc.signals.noise.NoiseModel`)."""
    from .simulate import signal_chain

    m = run.measurement
    y = m.signal(signal)
    white = estimate_noise(y)
    segs = [y[-max(len(y) // 10, 16):]]  # the rest after the active part still moves (below the noise): not used
    pre = int(np.count_nonzero(m.t < min(run.t_start, 0.0) - 1e-12)) if run.at_rest else 0
    if pre >= 16:
        segs.append(y[:pre])
    chain = signal_chain(m, signal)
    rho = None
    if chain is not None and chain.filter != "none":
        from ..signals.acquisition import noise_autocorrelation

        rho = noise_autocorrelation(chain, m.sample_period)
    own = m.acquisition.channel(signal) if m.acquisition is not None and signal in m.acquisition.channels else None
    q = own.resolution if own is not None and own.resolution else quantisation_step(y)
    floor = q / math.sqrt(12.0) if q else 0.0
    model = fit_noise(segs, white_sd=white, autocorrelation=rho, floor_sd=floor)
    if model.innovation_sd < floor:  # a quantised channel at rest reads exactly constant: its noise is q²/12
        model = NoiseModel((), max(floor, model.marginal_sd), max(floor, model.marginal_sd),
                           f"white at the quantisation level q/sqrt(12), q = {q:.4g} (the noise samples read "
                           "constant: a quantised channel)", model.n_samples)
    return model


def quantisation_step(y: np.ndarray) -> float:
    """The step of a quantised signal (an angle encoder), or 0: the smallest non-zero difference of
    successive samples, when 99 % of the differences are integer multiples of it [unit of y]."""
    d = np.abs(np.diff(np.asarray(y, dtype=float)))
    d = d[d > 0]
    if len(d) < 16:
        return 0.0
    q = float(np.min(d))
    ratio = d / q
    if np.mean(np.abs(ratio - np.round(ratio)) < 1e-3) >= 0.99:
        return q
    return 0.0


def active_end(run: PreparedRun, sigma_omega: float, tau_n: float) -> float:
    """Record time at which the run's motion has ended (see the module docstring) [s]."""
    m = run.measurement
    t, w = m.t[run.index], m.omega[run.index]
    if run.velocity_offset is not None:
        w = w - run.velocity_offset[0]
    dt = m.sample_period
    n = max(int(round(0.25 * tau_n / dt)), 4)
    if len(w) <= n:
        return float(t[-1])
    kernel = np.ones(n) / n
    ms = np.convolve(w ** 2, kernel, mode="same")
    moving = np.nonzero(np.sqrt(ms) > 3.0 * sigma_omega)[0]
    end = float(t[moving[-1]]) + 0.5 * tau_n if len(moving) else float(t[-1])
    return float(min(max(end, float(t[0]) + 2.0 * tau_n), float(t[-1])))


#: samples of rest after the motion needed to estimate a velocity offset
MIN_REST_SAMPLES = 64


def velocity_offset(run: PreparedRun, end: float, tau_n: float) -> tuple[float, float] | None:
    """(offset, standard error) [rad/s] of a measured ω, from the rest after the motion, or None.

    The rest is where the nominal model of the run is exactly at rest (stick, θ̇ = 0 in the exact
    solution) for good: from half a natural period after its last motion, and after the active
    part of the measured run (:func:`active_end`). There the mean of the measured ω is the
    sensor's offset (a vibrometer's velocity bias), known to σ/√n
    (:func:`designcalc.signals.measurement.rest_offset`: counted only when that rest is white
    noise and the mean exceeds three standard errors). None when fewer than
    :data:`MIN_REST_SAMPLES` samples of rest remain (a record cut before the rig settled: the
    mean of a decaying motion below the noise is motion, not offset)."""
    from ..signals.measurement import rest_offset

    m = run.measurement
    try:
        sim = simulate_run(run, with_torque=False)
    except SimulationError:
        return None
    moving = np.nonzero(sim.omega != 0.0)[0]
    still = float(sim.t[moving[-1]]) + 0.5 * tau_n if len(moving) else float(sim.t[0])
    rest = m.omega[m.t > max(end, still)]
    if len(rest) < MIN_REST_SAMPLES:
        return None
    return rest_offset(rest, tail=1.0)


def make_problem(runs, signal: str = "auto", train_fraction: float = 0.6, protocol: str = "auto") -> Problem:
    """Build the fitting problem for prepared runs (see the module docstring)."""
    runs = tuple(runs)
    sig = choose_signal(runs, signal)
    ends = []
    taus = []
    for r in runs:
        tau = natural_period(r.model, initial_twist(r.model))
        taus.append(tau)
        ends.append(active_end(r, estimate_noise(r.measurement.omega), tau))
    runs = tuple(dataclasses.replace(r, velocity_offset=velocity_offset(r, end, tau))
                 if "omega" in r.measurement.measured else r for r, end, tau in zip(runs, ends, taus))
    models = tuple(noise_model(r, sig, end) for r, end in zip(runs, ends))
    noise = tuple(nm.marginal_sd for nm in models)
    if protocol == "auto":
        protocol = "runs" if len(runs) >= 2 else "window"
    if protocol == "runs" and len(runs) < 2:
        protocol = "window"
    if protocol == "runs":
        train = tuple(Window(i, r.t_start, ends[i]) for i, r in enumerate(runs[:-1]))
        last = len(runs) - 1
        holdout = (Window(last, runs[last].t_start, ends[last]),)
    else:
        train, holdout = [], []
        for i, r in enumerate(runs):
            split = r.t_start + train_fraction * (ends[i] - r.t_start)
            train.append(Window(i, r.t_start, split))
            holdout.append(Window(i, split, ends[i]))
        train, holdout = tuple(train), tuple(holdout)
    return Problem(runs=runs, signal=sig, noise=noise, train=train, holdout=holdout,
                   active_end=tuple(ends), protocol=protocol, noise_models=models)


def _mask(run: PreparedRun, sim_t: np.ndarray, w: Window) -> np.ndarray:
    lo_ok = sim_t >= w.lo if w.lo <= run.t_start else sim_t > w.lo
    return lo_ok & (sim_t <= w.hi + 1e-12)


def simulate_windows(problem: Problem, models, windows) -> dict[int, Simulated]:
    """Simulate each run that a window needs, up to its last window end."""
    need: dict[int, float] = {}
    for w in windows:
        need[w.run] = max(need.get(w.run, -math.inf), w.hi)
    return {i: simulate_run(problem.runs[i], models[i], until=hi, with_torque=False) for i, hi in need.items()}


def residual_series(problem: Problem, models, windows) -> list[np.ndarray]:
    """Normalised residuals of the fit signal, one array per window: (sim − meas)/σ for white
    noise, the residual whitened by the run's AR noise model and divided by its innovation level
    for coloured noise (:class:`designcalc.signals.noise.NoiseModel`; the first p samples of each
    window are dropped: the conditional likelihood).

    A measured angle has an unknown zero (the angle offset, a nuisance of the test): when θ is the
    fit signal and was measured, the offset is profiled out per run, the mean residual of the
    run's windows removed before the whitening (the least-squares value of a constant, the same
    for every model)."""
    sims = simulate_windows(problem, models, windows)
    raw = []
    for w in windows:
        run, sim = problem.runs[w.run], sims[w.run]
        sel = _mask(run, sim.t, w)
        meas = measured(run, sim, problem.signal)
        raw.append(sim.signal(problem.signal)[sel] - meas[sel])
    if problem.signal == "theta":
        for i in {w.run for w in windows}:
            if "theta" not in problem.runs[i].measurement.measured:
                continue
            idx = [k for k, w in enumerate(windows) if w.run == i and len(raw[k])]
            if idx:
                c = float(np.mean(np.concatenate([raw[k] for k in idx])))
                for k in idx:
                    raw[k] = raw[k] - c
    out = []
    for w, r in zip(windows, raw):
        nm = problem.noise_model(w.run)
        out.append(r / problem.noise[w.run] if nm.white else nm.whiten(r) / nm.innovation_sd)
    return out


def residuals(problem: Problem, models, windows) -> np.ndarray:
    """Normalised residuals (sim − meas)/σ of the fit signal over ``windows`` (concatenated)."""
    out = residual_series(problem, models, windows)
    return np.concatenate(out) if out else np.zeros(0)


def effective_fraction(residual: np.ndarray, lengths) -> float:
    """n_eff/n of the normalised residuals (``residual``: the windows' series concatenated, of
    ``lengths`` samples each; 1 for white residuals): a residual correlated in time (a model that
    does not fit to the noise) carries fewer independent samples than it has
    (:func:`designcalc.diagnosis.residuals.effective_sample_fraction`)."""
    from .residuals import autocorrelation, effective_sample_fraction

    cuts = np.cumsum(lengths)[:-1]
    series = [r for r in np.split(np.asarray(residual, dtype=float), cuts) if len(r) > 2]
    if not series:
        return 1.0
    rho, _ = autocorrelation(series)
    return effective_sample_fraction(rho, int(sum(len(r) for r in series)))[0]


def error_ratio(problem: Problem, sims: dict[int, Simulated], windows, signal: str,
                noise_corrected: bool = False) -> float:
    """RMS(sim − meas) / RMS(meas − mean of the record's final tenth) over ``windows`` [-].

    With ``noise_corrected`` (fit signal only) the mean square residual that white noise of the
    estimated level σ explains is removed first, sqrt(max(Σr² − n σ², 0)): an estimate of the
    model's own error, which the sensor noise does not inflate."""
    num = den = 0.0
    for w in windows:
        run, sim = problem.runs[w.run], sims[w.run]
        sel = _mask(run, sim.t, w)
        y = run.measurement.signal(signal)
        ref = float(np.mean(y[-max(len(y) // 10, 1):])) + (sim.theta_shift if signal == "theta" else 0.0)
        meas = measured(run, sim, signal)[sel]
        num += float(np.sum((sim.signal(signal)[sel] - meas) ** 2))
        if noise_corrected:
            num -= int(np.count_nonzero(sel)) * problem.noise[w.run] ** 2
        den += float(np.sum((meas - ref) ** 2))
    return math.sqrt(max(num, 0.0) / den) if den > 0 else float("nan")


@dataclass(frozen=True)
class FitResult:
    """A fitted candidate (or the baseline when ``candidate`` is None).

    ``values``/``stderr`` in SI; ``chi2`` on the training windows; ``bic`` = χ² + k ln n + 2 ln m
    (m variants of a discrete choice); held-out χ² and errors from the training-fit parameters.
    """

    candidate: Candidate | None
    values: np.ndarray
    stderr: np.ndarray
    chi2: float
    n: int
    bic: float
    chi2_holdout: float
    error_holdout: float
    error_theta_holdout: float
    n_holdout: int
    nfev: int
    starts: tuple = field(default=())
    error_excess_holdout: float = float("nan")

    @property
    def cause(self) -> str:
        return "none" if self.candidate is None or not self.candidate.causes else self.candidate.cause

    @property
    def label(self) -> str:
        return "none" if self.candidate is None else self.candidate.label

    @property
    def k(self) -> int:
        return 0 if self.candidate is None else len(self.candidate.parameters)


def models_for(problem: Problem, candidate: Candidate | None, values) -> list:
    if candidate is None:
        return [r.model for r in problem.runs]
    return [candidate.build_for(r.model, values, i) for i, r in enumerate(problem.runs)]


def _evaluate_holdout(problem: Problem, models) -> tuple[float, float, float, int]:
    sims = simulate_windows(problem, models, problem.holdout)
    r = residual_series(problem, models, problem.holdout)
    chi2 = float(sum(np.sum(x ** 2) for x in r))
    n = int(sum(len(x) for x in r))
    return (chi2, error_ratio(problem, sims, problem.holdout, problem.signal),
            error_ratio(problem, sims, problem.holdout, "theta"), n,
            error_ratio(problem, sims, problem.holdout, problem.signal, noise_corrected=True))


def fit_baseline(problem: Problem) -> FitResult:
    """The nominal model scored like a candidate with no parameters."""
    models = models_for(problem, None, None)
    r = residuals(problem, models, problem.train)
    chi2 = float(np.sum(r ** 2))
    ch, e, et, nh, ex = _evaluate_holdout(problem, models)
    return FitResult(None, np.zeros(0), np.zeros(0), chi2, len(r), chi2, ch, e, et, nh, 1, error_excess_holdout=ex)


def _least_squares(fun, u0, max_nfev):
    return least_squares(fun, u0, bounds=(0.0, 1.0), method="trf", diff_step=1e-4,
                         x_scale=1.0, max_nfev=max_nfev, xtol=1e-8, ftol=1e-10, gtol=1e-10)


def fit_candidate(problem: Problem, candidate: Candidate, n_starts: int = 2, max_nfev: int = 40,
                  windows=None, start: np.ndarray | None = None, prefix: np.ndarray | None = None) -> FitResult:
    """Fit one candidate on the training windows (or ``windows``) and score it.

    Parameters
    ----------
    n_starts : int
        Number of least-squares starts taken from the best points of the start grid.
    max_nfev : int
        Function evaluations per start (each is one simulation of every training run).
    start : ndarray, optional
        A single start (SI values) instead of the grid (used for the final refit).
    prefix : ndarray, optional
        Start values of the first parameters (the mechanisms already named, in a forward
        selection step): the start grid spans only the others.
    """
    specs = candidate.parameters
    log = np.array([p.log for p in specs], dtype=bool)
    lo = np.array([math.log(p.lower) if p.log else p.lower for p in specs])
    hi = np.array([math.log(p.upper) if p.log else p.upper for p in specs])
    span = np.where(hi > lo, hi - lo, 1.0)
    windows = problem.train if windows is None else windows
    nfev = 0

    def to_x(u):
        w = lo + np.clip(u, 0.0, 1.0) * span
        if log.any():  # exp only of the log-scaled ones (a linear bound above ~709 would overflow)
            w = w.copy()
            w[log] = np.exp(w[log])
        return w

    def to_u(x):
        x = np.asarray(x, dtype=float)
        w = np.where(log, np.log(np.maximum(x, 1e-300)), x)
        return np.clip((w - lo) / span, 0.0, 1.0)

    prior = np.array([p.prior_sd is not None for p in specs], dtype=bool)
    prior_mean = np.array([p.nominal for p in specs])[prior]
    prior_sd = np.array([p.prior_sd or 1.0 for p in specs])[prior]

    def fun(u):
        nonlocal nfev
        nfev += 1
        x = to_x(u)
        try:
            r = residuals(problem, models_for(problem, candidate, x), windows)
        except SimulationError:
            r = np.full(n_res, PENALTY)
        if prior.any():  # Gaussian priors of the nuisances known to a precision (torque levels, gain)
            r = np.concatenate([r, (x[prior] - prior_mean) / prior_sd])
        return r

    lengths = [len(r) for r in residual_series(problem, models_for(problem, None, None), windows)]
    n_res = int(sum(lengths))  # the windows' sample counts do not depend on the model
    if start is not None:
        starts = [to_u(start)]
    else:
        fixed = np.zeros(0) if prefix is None else np.asarray(prefix, dtype=float)
        free = specs[len(fixed):]
        grid = np.array(np.meshgrid(*[np.array(p.grid) for p in free], indexing="ij")).reshape(len(free), -1).T
        grid = np.hstack([np.tile(fixed, (len(grid), 1)), grid])
        costs = []
        for g in grid:
            r = fun(to_u(g))
            costs.append(float(np.sum(r ** 2)))
        order = np.argsort(costs)
        starts = [to_u(grid[i]) for i in order[:max(1, n_starts)]]
    best = None
    for u0 in starts:
        u0 = np.clip(u0, 1e-9, 1 - 1e-9)
        res = _least_squares(fun, u0, max_nfev)
        if best is None or res.cost < best.cost:
            best = res
    u = np.clip(best.x, 0.0, 1.0)
    x = to_x(u)
    r = best.fun
    chi2 = float(np.sum(r ** 2))  # the priors' terms included: the same nuisances in every model
    r = r[:n_res]
    n = len(r)
    k = len(specs)
    dxdu = np.where(log, x, 1.0) * span  # dx/du (x = exp(w) on a log scale)
    jac = np.asarray(best.jac)  # d r / d u (normalised: well conditioned, unlike d r / d x)
    models = models_for(problem, candidate, x)
    fraction = effective_fraction(r, lengths)  # the optimum's residual, not simulated again
    try:
        cov_u = np.linalg.pinv(jac.T @ jac) * max(1.0, chi2 / max(n - k, 1)) / fraction
        stderr = np.sqrt(np.clip(np.diag(cov_u), 0.0, None)) * dxdu
    except np.linalg.LinAlgError:  # pragma: no cover
        stderr = np.full(k, np.nan)
    bic = chi2 + k * math.log(max(n, 1)) + candidate.choice_penalty
    try:
        ch, e, et, nh, ex = _evaluate_holdout(problem, models)
    except SimulationError:  # cannot be scored on held-out data: it cannot be named
        ch, e, et, nh, ex = math.inf, float("nan"), float("nan"), 0, float("nan")
    return FitResult(candidate, x, stderr, chi2, n, bic, ch, e, et, nh, nfev,
                     tuple(float(s) for s in to_x(starts[0])), ex)
