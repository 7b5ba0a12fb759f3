"""Throughput of the fast run-up integrator on a 1000-case (η, Th, ᾱ) sweep, and its accuracy.

    PYTHONPATH=$PWD /work/venv/bin/python benchmarks/bench_runup_sweep.py [--cases 1000] [--check 12]

Sweep: seeded random η ∈ [0.1, 1], Th ∈ [0, 0.1], ᾱ ∈ [1e-3, 3e-2] (log-uniform), ζ = 0.03,
γa = 0.2, γm = ηφ, φ = 1, run-up over Ω ∈ [0.2, 1.8].  A "case" is integration (fixed-grid RK4
with located events, 32 steps per shortest period, numba) + Hilbert envelope + Emax.  Prints
cases/s on 1 and 2 processes (median of 3 repetitions) and the median/max relative Emax error
of --check cases against the adaptive event-located DOP853 reference (rtol 1e-10).
Issue 3's target: ≥ 3000 cases/s on 2 cores with median Emax error ≤ 2e-5.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from designcalc.runup.model import RunupParams  # noqa: E402
from designcalc.runup.simulate import run_runup  # noqa: E402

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


def emax_fast(p):
    return run_runup(p, steps_per_period=STEPS, record_events=False).Emax


def _chunk(ps):
    return [emax_fast(p) for p in ps]


def run(cases, processes):
    if processes == 1:
        return [emax_fast(p) for p in cases]
    chunks = [cases[i::processes] for i in range(processes)]
    with ProcessPoolExecutor(processes) as ex:
        ex.submit(emax_fast, cases[0]).result()  # warm the workers (numba cache load)
        t0 = time.perf_counter()
        parts = list(ex.map(_chunk, chunks))
        run.elapsed = time.perf_counter() - t0
    return parts


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--check", type=int, default=12)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    cases = sweep(args.cases)
    emax_fast(cases[0])  # compile / load the numba cache
    for procs in (1, 2):
        rates = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            run(cases, procs)
            el = time.perf_counter() - t0 if procs == 1 else run.elapsed
            rates.append(len(cases) / el)
        print(f"{procs} process(es): {statistics.median(rates):8.1f} cases/s (median of {args.repeat})")
    idx = np.linspace(0, len(cases) - 1, args.check).astype(int)
    errs = []
    for i in idx:
        p = cases[i]
        ref = run_runup(p, method="reference", steps_per_period=STEPS, record_events=False).Emax
        errs.append(abs(emax_fast(p) / ref - 1.0))
    print(f"Emax vs adaptive reference ({args.check} cases): median {statistics.median(errs):.2e}, "
          f"max {max(errs):.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
