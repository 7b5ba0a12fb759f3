"""Throughput of the batched run-up sweep on 1000 (η, Th, ᾱ) cases, its speed-up against a scipy
baseline and its Emax accuracy against the adaptive reference — all in one run.

    PYTHONPATH=$PWD /work/venv/bin/python benchmarks/bench_runup_sweep.py \
        [--cases 1000] [--check 12] [--baseline 4] [--repeat 3] [--json FILE]

Sweep: seeded random η ∈ [0.1, 1], Th ∈ [0, 0.1], ᾱ ∈ [1e-3, 3e-2] (log-uniform), ζ = 0.03,
γa = 0.2, γm = η, φ = 1, run-up over Ω ∈ [0.2, 1.8].  A "case" is: build the case arrays
(start state, grid) + fixed-grid RK4 with located events (32 steps per shortest period) +
Hilbert envelope (extrema mean, AR padding, FFT) + Emax/Ωp, all cases in one numba call
(:func:`designcalc.runup.batch.sweep_emax`, ``prange`` over cases).

Printed (medians of --repeat runs; the machine is shared and noisy):

* cases/s with 1 and 2 numba threads on the whole sweep;
* the speed-up per core against the baseline a user would write — scipy ``solve_ivp`` RK45 on
  the tanh-regularized model (friction sgn θ' → tanh(1e5 θ'), Krak Eq. 19 style; rtol 1e-6,
  sampled on the same grid) + the same :func:`designcalc.signals.envelope.hilbert_envelope` —
  measured on --baseline cases of the sweep against the 1-thread fast batch of the same cases;
* the median / max relative Emax error of --check cases against the adaptive event-located
  DOP853 reference (rtol 1e-10, :mod:`designcalc.runup.integrate`) with the same envelope.

Issue 3's targets: ≥ 300× per core, ≥ 3000 cases/s on 2 cores, median Emax error ≤ 2e-5.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from designcalc.runup.model import RunupParams  # noqa: E402
from designcalc.runup.simulate import run_runup, time_grid  # noqa: E402
from designcalc.runup.batch import NUMBA, sweep_emax  # noqa: E402
from designcalc.signals.envelope import envelope_peak, hilbert_envelope  # noqa: E402

STEPS = 32


def sweep(n, seed=20261213):
    rng = np.random.default_rng(seed)
    eta = rng.uniform(0.1, 1.0, n)
    th = rng.uniform(0.0, 0.1, n)
    ab = 10 ** rng.uniform(-3, np.log10(3e-2), n)
    return [RunupParams(zeta=0.03, stiffness_ratio=float(e), transition=1.0, preload=0.0,
                        hysteresis=float(h), mean_torque=float(e), alternating_torque=0.2,
                        sweep_rate=float(a), direction="up", start_frequency=0.2, end_frequency=1.8)
            for e, h, a in zip(eta, th, ab)]


def baseline_emax(p: RunupParams, reg: float = 1e5, rtol: float = 1e-6) -> float:
    """The baseline: RK45 on the tanh-regularized equation, same grid, same envelope."""
    from scipy.integrate import solve_ivp

    n, dt = time_grid(p, STEPS)
    t = np.arange(n + 1) * dt
    t[-1] = min(t[-1], p.duration)
    phi, th, c = p.transition, p.hysteresis, p.damping

    def rhs(tt, y):
        x, v = y
        fr = th * np.tanh(reg * v) if abs(x) > phi else 0.0
        return [v, float(p.forcing(tt)) - c * v - float(p.restoring(x)) - fr]

    x0, v0 = p.initial_state()
    sol = solve_ivp(rhs, (0.0, p.duration), [x0, v0], method="RK45", rtol=rtol, t_eval=t)
    omega = p.frequency(t)
    env = hilbert_envelope(t, sol.y[0], mean="extrema", reference_frequency=omega)
    return envelope_peak(env, excitation_frequency=omega).value


def rate(cases, threads, repeat):
    if NUMBA:
        import numba

        numba.set_num_threads(threads)
    els = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        sweep_emax(cases, STEPS)
        els.append(time.perf_counter() - t0)
    return len(cases) / statistics.median(els)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--check", type=int, default=12)
    ap.add_argument("--baseline", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    cases = sweep(args.cases)
    load_before = os.getloadavg()[0]
    sweep_emax(cases[:2], STEPS)  # compile / load the numba cache
    rates = {}
    for th in (1, 2):
        if th == 2 and NUMBA:
            import numba

            if numba.config.NUMBA_NUM_THREADS < 2:
                print("2 threads unavailable")
                continue
        rates[th] = rate(cases, th, args.repeat)
        print(f"{th} thread(s): {rates[th]:8.1f} cases/s (median of {args.repeat}, "
              f"{len(cases)} cases)")

    # baseline on a subset, against the 1-thread fast batch of the same cases
    idx_b = np.linspace(0, len(cases) - 1, args.baseline).astype(int)
    sub = [cases[i] for i in idx_b]
    tb = []
    for p in sub:
        t0 = time.perf_counter()
        baseline_emax(p)
        tb.append(time.perf_counter() - t0)
    fast_sub = len(sub) / rate(sub, 1, max(args.repeat, 5))
    base_case = statistics.median(tb)
    fast_case = fast_sub / len(sub)
    speedup = sum(tb) / fast_sub
    print(f"baseline (RK45 tanh-regularized + same envelope) on {len(sub)} cases: median "
          f"{base_case * 1e3:.1f} ms/case; fast 1 thread on the same cases {fast_case * 1e3:.3f} "
          f"ms/case; speed-up per core {speedup:.0f}x (total time ratio)")

    # accuracy against the adaptive reference
    idx = np.linspace(0, len(cases) - 1, args.check).astype(int)
    chk = [cases[i] for i in idx]
    fast = sweep_emax(chk, STEPS)[:, 0]
    errs = []
    for p, e in zip(chk, fast):
        ref = run_runup(p, method="reference", steps_per_period=STEPS, record_events=False).Emax
        errs.append(abs(e / ref - 1.0))
    med, mx = statistics.median(errs), max(errs)
    print(f"Emax vs adaptive reference ({len(chk)} cases): median {med:.2e}, max {mx:.2e}")
    load_after = os.getloadavg()[0]
    print(f"1-min load average before/after: {load_before:.2f}/{load_after:.2f} "
          f"({os.cpu_count()} CPUs; a load above 0 means the cores were shared)")
    if args.json:
        data = {"cases": len(cases), "steps_per_period": STEPS,
                "cases_per_second_1_core": rates.get(1), "cases_per_second_2_cores": rates.get(2),
                "baseline_cases": len(sub), "baseline_seconds_per_case": base_case,
                "fast_seconds_per_case_same_cases": fast_case, "speedup_per_core": speedup,
                "check_cases": len(chk), "median_emax_error": med, "max_emax_error": mx,
                "numba": NUMBA, "cpu_count": os.cpu_count(),
                "load_average_before": load_before, "load_average_after": load_after}
        args.json.write_text(json.dumps(data, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
