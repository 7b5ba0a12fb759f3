"""Start-up and first run: ``designcalc simulate`` of the flagship case, warm and with a cold
kernel cache, against importing numpy and scipy, as whole processes.

    python benchmarks/bench_startup.py [--case CASE.toml] [--repeat 5] [--json FILE]

Each figure is the median wall time of ``--repeat`` runs of a separate process:

* ``import_seconds``: ``python -c "import numpy, scipy.integrate, scipy.optimize"`` (the floor any
  scientific Python tool pays);
* ``warm_simulate_seconds``: ``designcalc simulate CASE --out DIR`` with numba's cache as the
  installation leaves it after one run;
* ``cold_simulate_seconds``: the same with an empty cache each time (``NUMBA_CACHE_DIR`` pointed at
  a new directory): the first run after an install or an update;
* ``cold_sweep_seconds`` and ``warm_sweep_seconds``: a 200-point ``designcalc sweep`` of the case
  (``--jobs 1``), where the kernels get hot and are compiled (cold) or loaded (warm).

Printed with the ratios ``warm_simulate / import`` and ``cold_simulate / warm_simulate`` (the goals
of issue 15: at most 3 each); ``--json`` writes every figure. The machine is noisy: compare ratios,
rerun.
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


def timed(cmd: list[str], env: dict | None = None) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env=None if env is None else {**os.environ, **env})
    return time.perf_counter() - t0


def median_of(repeat: int, make_cmd, cold: bool) -> float:
    times = []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            env = {"NUMBA_CACHE_DIR": str(Path(tmp) / "numba")} if cold else None
            times.append(timed(make_cmd(Path(tmp) / "out"), env))
    return statistics.median(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "krak2016-single.toml"))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--sweep-repeat", type=int, default=2)
    ap.add_argument("--json", help="write the figures to this JSON file")
    args = ap.parse_args(argv)

    py = sys.executable

    def simulate(out):
        return [py, "-m", "designcalc", "simulate", args.case, "--out", str(out)]

    def sweep(out):
        return [py, "-m", "designcalc", "sweep", args.case, "--vary", "damper.hysteresis_scale=0.5:2.0:200",
                "--out", str(out), "--jobs", "1"]

    with tempfile.TemporaryDirectory() as tmp:  # the installation's cache holds what a sweep compiles
        timed(sweep(Path(tmp) / "warm"))
    figures = {
        "case": Path(args.case).stem,
        "import_seconds": median_of(args.repeat, lambda out: [py, "-c", "import numpy, scipy.integrate, scipy.optimize"],
                                    False),
        "warm_simulate_seconds": median_of(args.repeat, simulate, False),
        "cold_simulate_seconds": median_of(args.repeat, simulate, True),
        "warm_sweep_seconds": median_of(args.sweep_repeat, sweep, False),
        "cold_sweep_seconds": median_of(args.sweep_repeat, sweep, True),
    }
    figures["ratio_warm_simulate_to_import"] = figures["warm_simulate_seconds"] / figures["import_seconds"]
    figures["ratio_cold_to_warm_simulate"] = figures["cold_simulate_seconds"] / figures["warm_simulate_seconds"]
    figures["ratio_cold_to_warm_sweep"] = figures["cold_sweep_seconds"] / figures["warm_sweep_seconds"]
    figures["machine"] = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    figures["load_average"] = os.getloadavg()[0]
    print(f"import numpy+scipy       {figures['import_seconds']:.2f} s")
    print(f"simulate, warm cache     {figures['warm_simulate_seconds']:.2f} s   "
          f"{figures['ratio_warm_simulate_to_import']:.2f}x the imports (goal <= 3)")
    print(f"simulate, cold cache     {figures['cold_simulate_seconds']:.2f} s   "
          f"{figures['ratio_cold_to_warm_simulate']:.2f}x warm (goal <= 3)")
    print(f"200-point sweep, warm    {figures['warm_sweep_seconds']:.2f} s")
    print(f"200-point sweep, cold    {figures['cold_sweep_seconds']:.2f} s   "
          f"{figures['ratio_cold_to_warm_sweep']:.2f}x warm (the kernels compile once)")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
