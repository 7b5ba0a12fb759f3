"""End-to-end cost of a sweep point through the command line, against the bare solver.

    python benchmarks/bench_sweep_cli.py [--case CASE.toml] [--points 100 1000] [--jobs 1] [--json FILE]

Runs ``designcalc sweep CASE --vary damper.hysteresis_scale=0.5:2.0:N --out DIR`` as a separate
process for each N (start-up, case reading, the points, the CSV and xlsx outputs included), and the
bare exact solver (``designcalc.sdof.exact.run``, as ``benchmarks/bench_integrator.py``) in this
process, in one run so that the ratios are of one machine state. Prints per point: the total
over N, the marginal cost between the two N (the start-up and the fixed cost removed), and each
divided by the bare solver's time per run. ``--json`` writes ``seconds`` (per N),
``per_point_seconds`` (per N), ``marginal_per_point_seconds``, ``bare_solver_seconds``,
``ratio_per_point`` (per N) and ``ratio_marginal``. The machine is noisy: compare ratios, rerun.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def bare_solver_seconds(case_path: str, repeat: int = 30) -> float:
    from designcalc.app import load_case
    from designcalc.sdof import exact
    from designcalc.timegrid import sample_times

    case = load_case(case_path)
    sim = case.validated.simulation
    t = sample_times(sim.duration, sim.sample_period)
    exact.run(case.model, t, sim.duration)  # compile or load the cache
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        exact.run(case.model, t, sim.duration)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def sweep_seconds(case_path: str, n: int, jobs: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "designcalc", "sweep", case_path, "--vary",
               f"damper.hysteresis_scale=0.5:2.0:{n}", "--out", str(Path(tmp) / "out"), "--jobs", str(jobs)]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "krak2016-single.toml"))
    ap.add_argument("--points", type=int, nargs=2, default=[100, 1000], metavar=("N1", "N2"))
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--json", help="write the figures to this JSON file")
    args = ap.parse_args(argv)

    sweep_seconds(args.case, 2, args.jobs)  # warm the kernel cache of the child processes
    bare = bare_solver_seconds(args.case)
    seconds = {n: sweep_seconds(args.case, n, args.jobs) for n in args.points}
    n1, n2 = args.points
    marginal = (seconds[n2] - seconds[n1]) / (n2 - n1)
    figures = {
        "case": Path(args.case).stem,
        "jobs": args.jobs,
        "seconds": {str(n): s for n, s in seconds.items()},
        "per_point_seconds": {str(n): s / n for n, s in seconds.items()},
        "marginal_per_point_seconds": marginal,
        "bare_solver_seconds": bare,
        "ratio_per_point": {str(n): s / n / bare for n, s in seconds.items()},
        "ratio_marginal": marginal / bare,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
    }
    print(f"bare exact solver: {bare * 1e3:.3f} ms per run")
    for n, s in seconds.items():
        print(f"sweep of {n:6d} points: {s:7.2f} s, {s / n * 1e3:7.2f} ms per point, {s / n / bare:7.1f}x the solver")
    print(f"marginal: {marginal * 1e3:.2f} ms per point, {marginal / bare:.1f}x the solver")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
