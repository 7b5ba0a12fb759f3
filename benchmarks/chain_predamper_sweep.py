"""Li 2015, Fig. 5: clutch transient metric and gear rattle versus the pre-damper stiffness factor.

Runs the 4DOF start-up case with the stage-I (pre-damper) stiffness scaled by ε ∈ [0, 2] and
prints, per factor, the clutch transient metric Δω_pp [rad/s] (peak-to-peak clutch relative
velocity), δ_rattle [%] of both gear pairs (share of time with contact lost) over the run-up
window, and the wall time of each simulation (median and ratio to the base design). Definitions:
``designcalc.chain.metrics``. Heavy: about 20-40 s per point on one core.

    PYTHONPATH=. python benchmarks/chain_predamper_sweep.py [--factors 0 0.5 1 1.5 2] [--duration 1.2]
"""

from __future__ import annotations

import argparse
import statistics
import time

from designcalc.files.cases import load_case
from designcalc.chain.predamper import predamper_sweep


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="cases/li2015-truck-4dof.toml")
    ap.add_argument("--factors", type=float, nargs="+", default=[0.0, 0.5, 1.0, 1.5, 2.0])
    ap.add_argument("--duration", type=float, default=1.2)
    ap.add_argument("--window", type=float, nargs=2, default=[0.2, 1.0])
    args = ap.parse_args()
    model = load_case(args.case).model
    rows, times = [], []
    for f in args.factors:
        t0 = time.perf_counter()
        (pt,) = predamper_sweep(model, [f], duration=args.duration, sample_period=2e-4,
                                start=args.window[0], end=args.window[1])
        times.append(time.perf_counter() - t0)
        rows.append(pt)
        print(f"factor {f:4.2f}: clutch d_omega_pp = {pt.clutch_metric:8.3f} rad/s, "
              + ", ".join(f"delta_rattle[{k}] = {v:6.2f} %" for k, v in pt.rattle_percent.items())
              + f"  ({times[-1]:.1f} s)", flush=True)
    base = times[args.factors.index(1.0)] if 1.0 in args.factors else times[0]
    print(f"median wall time per point {statistics.median(times):.2f} s; "
          f"ratios to base {[round(t / base, 2) for t in times]}")


if __name__ == "__main__":
    main()
