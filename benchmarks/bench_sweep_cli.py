"""End-to-end cost of a sweep point through the command line, against the bare solver.

    python benchmarks/bench_sweep_cli.py [--case CASE.toml] [--vary PATH=START:STOP] [--points 200 2000]
                                         [--jobs 1] [--json FILE]

Runs ``designcalc sweep CASE --vary PATH=START:STOP:N --out DIR`` as a separate process for each N
(start-up, case reading, the points, the CSV and xlsx outputs included), and the bare solver in
this process, in one run so that the ratios are of one machine state:

* a step case (``sdof-step``, default ``cases/krak2016-single.toml`` varying
  ``damper.hysteresis_scale``): the exact solver ``designcalc.sdof.exact.run`` per run (as
  ``benchmarks/bench_integrator.py``);
* a run-up case (``runup-sdof``, e.g. ``cases/li2015-fig7-th005.toml`` varying
  ``runup.hysteresis``): the batch kernel ``designcalc.runup.batch.sweep_emax`` per case, on the
  N2 cases of the sweep at the analysis' grid (64 steps per period, decimation 2), as
  ``benchmarks/bench_runup_sweep.py`` measures it.

Prints per point: the total over N, the marginal cost between the two N (the start-up and the
fixed cost removed), and each divided by the bare solver's time per run. ``--json`` writes
``seconds`` (per N), ``per_point_seconds`` (per N), ``marginal_per_point_seconds``,
``bare_solver_seconds``, ``ratio_per_point`` (per N) and ``ratio_marginal``. The machine is noisy:
compare ratios, rerun.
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


def bare_solver_seconds(case_path: str, vary: str, n: int, repeat: int = 30) -> float:
    os.environ["DESIGNCALC_JIT"] = "eager"  # the bare solver compiled, as the sweep's points are
    from designcalc.app import load_case

    case = load_case(case_path)
    if case.info.model == "runup-sdof":
        return runup_kernel_seconds(case, vary, n)
    from designcalc.sdof import exact
    from designcalc.timegrid import sample_times

    sim = case.validated.simulation
    t = sample_times(sim.duration, sim.sample_period)
    exact.run(case.model, t, sim.duration)  # compile or load the cache
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        exact.run(case.model, t, sim.duration)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def runup_kernel_seconds(case, vary: str, n: int, repeat: int = 3) -> float:
    """Per case: the batch kernel on the sweep's n cases (one core), median of ``repeat``."""
    from designcalc.app import case_from_document
    from designcalc.files.paths import resolve, set_value, si_document
    from designcalc.runup.batch import sweep_emax
    from designcalc.runup.analysis import DECIMATION, STEPS_PER_PERIOD
    path, _, rng = vary.partition("=")
    a, b = (float(x) for x in rng.split(":"))
    target = resolve(case, path, "--vary")
    doc = si_document(case)
    params = [case_from_document(set_value(doc, target, a + (b - a) * k / max(n - 1, 1))).model for k in range(n)]
    import numba

    numba.set_num_threads(1)
    sweep_emax(params[:2], STEPS_PER_PERIOD, DECIMATION)  # compile or load the cache
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        sweep_emax(params, STEPS_PER_PERIOD, DECIMATION)
        times.append((time.perf_counter() - t0) / n)
    return statistics.median(times)


def sweep_seconds(case_path: str, vary: str, n: int, jobs: int, env: dict | None = None) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "designcalc", "sweep", case_path, "--vary",
               f"{vary}:{n}", "--out", str(Path(tmp) / "out"), "--jobs", str(jobs)]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       env=None if env is None else {**os.environ, **env})
        return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "krak2016-single.toml"))
    ap.add_argument("--vary", default=None, help="PATH=START:STOP (default: damper.hysteresis_scale=0.5:2.0 "
                                                  "for a step case, runup.hysteresis=0.02:0.08 for a run-up case)")
    ap.add_argument("--points", type=int, nargs=2, default=[200, 2000], metavar=("N1", "N2"))
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--json", help="write the figures to this JSON file")
    args = ap.parse_args(argv)

    runup = "runup-sdof" in Path(args.case).read_text()
    vary = args.vary or ("runup.hysteresis=0.02:0.08" if runup else "damper.hysteresis_scale=0.5:2.0")
    # fill the kernel cache (compiled at the first call): the measured sweeps load it, as a user's do
    sweep_seconds(args.case, vary, 20, 1, env={"DESIGNCALC_JIT": "eager"})
    bare = bare_solver_seconds(args.case, vary, args.points[1])
    seconds = {n: sweep_seconds(args.case, vary, n, args.jobs) for n in args.points}
    n1, n2 = args.points
    marginal = (seconds[n2] - seconds[n1]) / (n2 - n1)
    figures = {
        "case": Path(args.case).stem,
        "vary": vary,
        "jobs": args.jobs,
        "seconds": {str(n): s for n, s in seconds.items()},
        "per_point_seconds": {str(n): s / n for n, s in seconds.items()},
        "marginal_per_point_seconds": marginal,
        "bare_solver_seconds": bare,
        "ratio_per_point": {str(n): s / n / bare for n, s in seconds.items()},
        "ratio_marginal": marginal / bare,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
    }
    print(f"bare {'run-up kernel' if runup else 'exact solver'}: {bare * 1e3:.3f} ms per run")
    for n, s in seconds.items():
        print(f"sweep of {n:6d} points: {s:7.2f} s, {s / n * 1e3:7.2f} ms per point, {s / n / bare:7.1f}x the solver")
    print(f"marginal: {marginal * 1e3:.2f} ms per point, {marginal / bare:.1f}x the solver")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
