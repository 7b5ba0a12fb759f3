"""Benchmark of the sizing solver: cached lambdified roots vs calling sympy.solve every time.

Run: PYTHONPATH=. python benchmarks/bench_sizing.py
Prints medians (of 7 repeats) per evaluation and their ratio, and the time of one full design.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import sympy as sp

from designcalc.files.cases import load_case
from designcalc.sizing.design import design_rig
from designcalc.sizing.equations import RELATIONS, SYMBOLS
from designcalc.sizing.solve import solve_for, solver

VALUES = dict(p_max=690e3, T_KIII=2000.0, T_A=60.0, L_A=0.68)


def median_time(fun, n: int, repeats: int = 7) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fun()
        times.append((time.perf_counter() - t0) / n)
    return statistics.median(times)


def uncached():
    rel = RELATIONS["eq10"]
    roots = sp.solve(sp.Eq(rel.lhs, rel.rhs), SYMBOLS["d"].symbol)
    subs = {SYMBOLS[k].symbol: v for k, v in VALUES.items()}
    return [float(r.subs(subs)) for r in roots]


def main() -> None:
    solver("eq10", "d")  # warm the cache
    cached = median_time(lambda: solve_for("eq10", "d", **VALUES), 2000)
    fresh = median_time(uncached, 5, repeats=3)
    print(f"eq10 for d: cached {cached * 1e6:.1f} us, sympy.solve each call {fresh * 1e3:.1f} ms, "
          f"ratio {fresh / cached:.0f}x")
    case = load_case(Path(__file__).resolve().parents[1] / "cases" / "krak2016-rig.toml")
    design_rig(case.model)
    full = median_time(lambda: design_rig(case.model), 3, repeats=3)
    print(f"design_rig(krak2016-rig): {full * 1e3:.1f} ms (warm cache)")


if __name__ == "__main__":
    main()
