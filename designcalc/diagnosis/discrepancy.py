"""What the simulation gets wrong, in engineering terms, for one measured run.

The same functions measure the measurement and the simulation (:func:`designcalc.sdof.metrics.step_metrics`
works on sampled series): per-period P-P normalised acceleration, regime transition times
t̄(DS→SS), t̄(SS→NI), the impact interval λ (Krak 2016, Tables 2–4; Saleh 2015), the envelope
decay law per stage (:mod:`.envelope`) and the period per stage (frequency shift). The measured
transmitted torque needed for the P-P torque metric is obtained by inverse dynamics,
T_D = T(t) − J θ̈ − C θ̇ (Krak 2016, Eq. 15), so it is as noisy as the measured θ̈.

:func:`findings` turns the comparison into sentences; differences below :data:`RELEVANT` are
not reported as discrepancies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sdof.metrics import StepMetrics, contact_angles, normalization, step_metrics
from .sdofrig import as_rig
from .envelope import DecayFit, peak_amplitudes, stage_decay
from .simulate import PreparedRun, Simulated, initial_twist

RELEVANT = 0.05  # relative differences below 5 % are not called discrepancies


@dataclass(frozen=True)
class StageDecay:
    """Envelope decay and mean period of the cycles whose maximum lies in one stage."""

    stage: str
    decay: DecayFit
    mean_period: float  # [s]
    n_periods: int


@dataclass(frozen=True)
class Signature:
    """Metrics and envelope of one response (measured or simulated)."""

    metrics: StepMetrics
    peak_times: np.ndarray
    amplitudes: np.ndarray
    stages: tuple[StageDecay, ...]
    visited: tuple[str, ...]


def signature(run: PreparedRun, t, theta, alpha, torque) -> Signature:
    """Metrics (:func:`designcalc.sdof.metrics.step_metrics`) and per-stage envelope of a response.

    For a chain rig θ is the measured inertia's angle; the metrics are computed on
    θ − ``angle_offset`` (:class:`.chainrig.ChainRig`), and the visited stages only after the
    excitation has ended (before, the arm is twisted ahead of the damper by T(t)/K_series)."""
    model = run.model
    theta0 = initial_twist(model)
    shift = float(getattr(model, "angle_offset", 0.0))
    theta = np.asarray(theta, dtype=float) - shift
    norm = normalization(model.damper, model.inertia, theta0)
    theta_final = float(np.mean(theta[-max(len(theta) // 10, 1):]))
    contacts = contact_angles(model.damper, theta_final)
    tt = np.asarray(t) - run.t_start
    m = step_metrics(tt, theta, alpha, torque, norm, contacts)
    pt, amp = peak_amplitudes(tt, theta, m.period_bounds, theta_final)
    peak_theta = amp + theta_final
    labels = [model.damper.stage_at(float(x)).short for x in peak_theta]
    stages = []
    for label in dict.fromkeys(labels):
        idx = [i for i, s in enumerate(labels) if s == label]
        # consecutive maxima in this stage
        runs_, cur = [], [idx[0]]
        for i in idx[1:]:
            if i == cur[-1] + 1:
                cur.append(i)
            else:
                runs_.append(cur)
                cur = [i]
        runs_.append(cur)
        longest = max(runs_, key=len)
        periods = [pt[i + 1] - pt[i] for i in idx if i + 1 < len(pt)]
        stages.append(StageDecay(label, stage_decay(amp[longest]),
                                 float(np.mean(periods)) if periods else float("nan"), len(periods)))
    span = as_rig(model).visited_span(tt, theta)
    visited = tuple(dict.fromkeys(model.damper.stage_at(float(x)).short
                                  for x in np.linspace(np.min(span), np.max(span), 400)))
    return Signature(metrics=m, peak_times=pt, amplitudes=amp, stages=tuple(stages), visited=visited)


def measured_signature(run: PreparedRun) -> Signature:
    m = run.measurement
    i = run.index
    model = run.model
    T = model.excitation(m.t[i] - run.t_start)
    torque = T - model.inertia * m.alpha[i] - model.damping * m.omega[i]  # Eq. (15), Krak 2016
    return signature(run, m.t[i], m.theta[i] + run.theta_shift(model), m.alpha[i], torque)


def simulated_signature(run: PreparedRun, sim: Simulated) -> Signature:
    return signature(run, sim.t, sim.theta, sim.alpha, sim.damper_torque)


def as_measured_signature(run: PreparedRun, sim: Simulated) -> Signature:
    """The signature of a simulation seen through the measurement's own chain: where the record's
    θ̈ (or θ̇ and θ̈) was derived by differentiating (:func:`designcalc.files.measured`:
    ``numpy.gradient`` on the record's samples), the model's is derived the same way from its θ̇
    (or θ) on the same samples, so that a P-P of θ̈ compares like with like (the model's exact θ̈
    has none of the differentiation's smoothing of the peaks; the measured one adds the noise's
    P-P, :func:`p2p_noise`)."""
    derived = run.measurement.derived
    alpha = sim.alpha
    if "alpha" in derived and len(sim.t) > 2:
        omega = np.gradient(sim.theta, sim.t) if "omega" in derived else sim.omega
        alpha = np.gradient(omega, sim.t)
    return signature(run, sim.t, sim.theta, alpha, sim.damper_torque)


def p2p_noise(run: PreparedRun, sig: Signature) -> float:
    """P-P of the measured normalised acceleration that noise alone gives: 6 σ(θ̈) τ_n²/θ_0+ [-]."""
    from ..signals.measurement import difference_noise

    a = run.measurement.alpha[run.index]
    sigma = difference_noise(a[-max(len(a) // 10, 16):])  # exact for central differences of white ω too
    return 6.0 * sigma * sig.metrics.natural_period ** 2 / sig.metrics.angle_scale


def _rel(a, b):
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return None
    return a / b - 1.0


def _pct(x: float) -> str:
    return f"{abs(x) * 100:.0f} %"


def findings(meas: Signature, sim: Signature, residual_rms: float, noise: float, signal: str,
             run_name: str = "", what: str = "predicted", p2p_noise: float = 0.0) -> list[str]:
    """Sentences describing the discrepancies between a measurement and a simulation.

    ``p2p_noise`` is the P-P spread [-] that the noise of the measured normalised acceleration
    alone produces (about 6 standard deviations); P-P differences below it are not reported."""
    out: list[str] = []
    pre = f"{run_name}: " if run_name else ""
    unit = {"omega": "rad/s", "theta": "rad", "alpha": "rad/s^2"}[signal]
    ratio = residual_rms / noise if noise > 0 else float("inf")
    if ratio > 1.5:
        out.append(f"{pre}the {signal} residual (RMS {residual_rms:.3g} {unit}) is {ratio:.1f} times the "
                   f"measurement noise ({noise:.3g} {unit}): the model misses part of the motion.")
    else:
        out.append(f"{pre}the {signal} residual (RMS {residual_rms:.3g} {unit}) is at the noise level "
                   f"({noise:.3g} {unit}, ratio {ratio:.2f}).")
    # decay per period (amplitude of successive maxima)
    am, asim = meas.amplitudes, sim.amplitudes
    n = min(len(am), len(asim)) - 1
    if n >= 2:
        dm = 1.0 - am[1:n + 1] / am[:n]
        ds = 1.0 - asim[1:n + 1] / asim[:n]
        rel = [(_rel(a, b), k) for k, (a, b) in enumerate(zip(dm, ds), start=1) if b > 0.01]
        rel = [(r, k) for r, k in rel if r is not None]
        if rel:
            first = next(((r, k) for r, k in rel if abs(r) > RELEVANT), None)
            mean = float(np.mean([r for r, _ in rel]))
            if first is not None:
                later = [r for r, k in rel if k >= first[1]]
                avg = float(np.mean(later))
                span = (f"in period {first[1]}" if first[1] == rel[-1][1]
                        else f"mean over periods {first[1]} to {rel[-1][1]}")
                out.append(f"{pre}the decay {'in' if first[1] == rel[-1][1] else 'from'} period {first[1]} "
                           f"{'is' if first[1] == rel[-1][1] else 'on is'} {_pct(avg)} "
                           f"{'faster' if avg > 0 else 'slower'} than {what} (amplitude decrement per "
                           f"period, {span}).")
            else:
                out.append(f"{pre}the decay per period agrees with the prediction within {_pct(RELEVANT)} "
                           f"(mean difference {mean * 100:+.0f} %).")
    # regime transitions and lambda
    mm, ms = meas.metrics, sim.metrics
    for key, name in (("t_ds_ss", "DS->SS"), ("t_ss_ni", "SS->NI")):
        a, b = getattr(mm, key), getattr(ms, key)
        if a is None and b is None:
            continue
        if a is None or b is None:
            out.append(f"{pre}{name} is {'not observed' if a is None else f'observed at t = {a:.2f} tau_n'} in "
                       f"the measurement but {'not' if b is None else f'at t = {b:.2f} tau_n'} in the prediction.")
            continue
        r = _rel(a, b)
        if r is not None and abs(r) > RELEVANT:
            out.append(f"{pre}{name} occurs {_pct(r)} {'earlier' if r < 0 else 'later'} than {what} "
                       f"(t = {a:.2f} vs {b:.2f} tau_n).")
    a, b = mm.impact_interval_norm, ms.impact_interval_norm
    r = _rel(a, b)
    if r is not None and abs(r) > RELEVANT:
        out.append(f"{pre}the time between the first two impacts (lambda) is {_pct(r)} "
                   f"{'shorter' if r < 0 else 'longer'} than {what} ({a:.3f} vs {b:.3f} tau_n).")
    # P-P acceleration per period
    pm, psim = mm.p2p_alpha_norm, ms.p2p_alpha_norm
    k = min(len(pm), len(psim), 6)
    if k:
        rels = [_rel(pm[i], psim[i]) for i in range(k)]
        big = [(i + 1, r) for i, r in enumerate(rels)
               if r is not None and abs(r) > 2 * RELEVANT and abs(pm[i] - psim[i]) > p2p_noise]
        if big:
            txt = ", ".join(f"period {i}: {pm[i - 1]:.0f} vs {psim[i - 1]:.0f} ({r * 100:+.0f} %)" for i, r in big)
            out.append(f"{pre}the P-P normalised acceleration differs from the prediction by more than "
                       f"{_pct(2 * RELEVANT)} and more than its noise spread ({p2p_noise:.3g}, normalised as "
                       f"Krak 2016, Eq. 14) in {txt}.")
    # per-stage decay law and frequency shift
    sim_stages = {s.stage: s for s in sim.stages}
    for s in meas.stages:
        o = sim_stages.get(s.stage)
        if o is None:
            continue
        if s.decay.law != "undetermined" and o.decay.law != "undetermined":
            dz = _rel(s.decay.damping_ratio, o.decay.damping_ratio) if o.decay.damping_ratio > 1e-4 else None
            msg = (f"{pre}in stage {s.stage} the measured envelope decays {s.decay.law}ly "
                   f"(equivalent zeta = {s.decay.damping_ratio:.3f}, H/K = {s.decay.friction_over_stiffness:.2e} rad), "
                   f"the prediction {o.decay.law}ly (zeta = {o.decay.damping_ratio:.3f}, "
                   f"H/K = {o.decay.friction_over_stiffness:.2e} rad)")
            if dz is not None and abs(dz) > RELEVANT:
                msg += f"; the exponential part is {_pct(dz)} {'stronger' if dz > 0 else 'weaker'}"
            out.append(msg + ".")
        elif (math.isfinite(s.decay.mean_decrement) and math.isfinite(o.decay.mean_decrement)
              and o.decay.mean_decrement > 0):
            r = s.decay.mean_decrement / o.decay.mean_decrement - 1.0
            if abs(r) > RELEVANT:
                out.append(f"{pre}in stage {s.stage} the amplitude drops {_pct(r)} "
                           f"{'more' if r > 0 else 'less'} per period than {what}.")
        r = _rel(s.mean_period, o.mean_period)
        if r is not None and abs(r) > 0.02 and s.n_periods and o.n_periods:
            out.append(f"{pre}periods starting in stage {s.stage} last {_pct(r)} "
                       f"{'longer' if r > 0 else 'shorter'} than {what} (frequency {_pct(1 / (1 + r) - 1)} "
                       f"{'lower' if r > 0 else 'higher'}).")
    return out
