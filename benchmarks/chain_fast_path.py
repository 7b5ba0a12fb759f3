"""Fast path (exact matrix-exponential segments) versus the DOP853 reference on the Saleh 2015 A1
3DOF case: prints the median wall time of each (repeats), the speed-up ratio, and the largest
differences of the angles and event times between the two.

    PYTHONPATH=. python benchmarks/chain_fast_path.py [--repeats 3] [--duration 0.8]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from designcalc.files.cases import load_case
from designcalc.chain import simulate_chain


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="cases/saleh2015-a1-3dof.toml")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--duration", type=float, default=0.8)
    args = ap.parse_args()
    model = load_case(args.case).model
    res, med = {}, {}
    for method in ("DOP853", "expm"):
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            res[method] = simulate_chain(model, args.duration, 2e-4, method=method)
            times.append(time.perf_counter() - t0)
        med[method] = statistics.median(times)
        print(f"{method:7s}: median {med[method]:.3f} s over {args.repeats} runs, {len(res[method].events)} events")
    a, b = res["DOP853"], res["expm"]
    same = [(e.kind, e.element) for e in a.events] == [(e.kind, e.element) for e in b.events]
    print(f"speed-up DOP853/expm = {med['DOP853'] / med['expm']:.2f}")
    print(f"max |theta difference| = {np.max(np.abs(a.theta - b.theta)):.3g} rad; same event sequence: {same}")
    if same:
        dt = max(abs(x.time - y.time) for x, y in zip(a.events, b.events))
        print(f"max event time difference = {dt:.3g} s")


if __name__ == "__main__":
    main()
