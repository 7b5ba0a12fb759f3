"""Integrator benchmark: the fast exact solver against the baseline a user would write.

Runs, in one process and one run, the shipped step-response case ``cases/krak2016-single.toml``

* with the fast solver: compiled closed-form event-driven solution (``method="exact"``);
* with the baseline: scipy ``solve_ivp`` RK45 on the tanh-regularized model (Krak 2016, Eq. 19,
  regularizing factors 1e5, rtol 1e-6), sampled at the same instants;
* with the reference: DOP853 at rtol 1e-12 with every event located (``method="reference"``);

and prints median wall times, the speed-up of the fast solver over the baseline, and the maximum
errors of the fast solver and of the baseline against the reference.

Usage::

    python benchmarks/bench_integrator.py [--case CASE.toml] [--repeat N] [--json FILE]

``--json`` writes ``speedup_vs_rk45_tanh``, ``max_error_rad`` (fast vs reference),
``fast_seconds``, ``baseline_seconds`` and more. The machine is noisy: medians of several runs are
quoted, and ratios are what to compare between machines.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _timing import timed  # noqa: E402
from designcalc.files.cases import load_case  # noqa: E402
from designcalc import _jit  # noqa: E402
from designcalc.sdof import reference, exact as sdof_exact
from designcalc.timegrid import sample_times  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "krak2016-single.toml"))
    ap.add_argument("--repeat", type=int, default=20, help="runs of the fast solver (median)")
    ap.add_argument("--baseline-repeat", type=int, default=3, help="runs of the baseline (median)")
    ap.add_argument("--json", help="write the figures to this JSON file")
    args = ap.parse_args(argv)

    case = load_case(args.case)
    model = case.model
    sim = case.validated.simulation
    duration = sim.duration
    t = sample_times(duration, sim.sample_period)

    # warm-up (numba compiles on first use, or loads its on-disk cache)
    t0 = time.perf_counter()
    sdof_exact.run(model, t, duration)
    first_call = time.perf_counter() - t0

    fast_s, (fast_out, fast_events) = timed(lambda: sdof_exact.run(model, t, duration), args.repeat)
    ref_s, ref = timed(lambda: reference.run_event_located(model, t, duration), 1)
    base_s, base = timed(lambda: reference.run_regularized(model, t, duration, 1e5, 1e5, method="RK45",
                                                          rtol=1e-6, atol=1e-9), args.baseline_repeat)
    theta_fast, theta_ref, theta_base = fast_out[:, 0], ref[0], base[0]
    err_fast = float(np.max(np.abs(theta_fast - theta_ref)))
    err_base = float(np.max(np.abs(theta_base - theta_ref)))
    figures = {
        "case": case.id,
        "duration_s": duration,
        "samples": int(len(t)),
        "events": int(len(fast_events)),
        "compiled": bool(_jit.COMPILED),
        "first_call_seconds": first_call,
        "fast_seconds": fast_s,
        "baseline_seconds": base_s,
        "reference_seconds": ref_s,
        "speedup_vs_rk45_tanh": base_s / fast_s,
        "speedup_vs_reference": ref_s / fast_s,
        "max_error_rad": err_fast,
        "baseline_max_error_rad": err_base,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
    }
    print(f"case {case.id}: {len(t)} samples over {duration} s, {len(fast_events)} events "
          f"(numba {'on' if _jit.COMPILED else 'off'}; first call {first_call:.2f} s)")
    print(f"  fast exact       median {fast_s * 1e6:10.1f} us   max |error| vs reference {err_fast:.2e} rad")
    print(f"  RK45 tanh 1e5    median {base_s * 1e3:10.1f} ms   max |error| vs reference {err_base:.2e} rad")
    print(f"  reference DOP853        {ref_s * 1e3:10.1f} ms")
    print(f"  speed-up fast / baseline: {base_s / fast_s:,.0f}x   fast / reference: {ref_s / fast_s:,.0f}x")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
