"""Speed of one diagnosis of a 2-s record with all candidates (goal: under 60 s on the 2-core
machine; a few seconds once the exact solver is compiled).

    PYTHONPATH=. python benchmarks/bench_diagnosis.py [--repeat 3] [--model sdof|chain|both] [--json FILE]

Prints the median wall time of the diagnosis, the median time of one simulation of the record
through the diagnosis' solver entry point and their ratio (the number of simulation-equivalents);
with ``--model both`` also the ratio of the chain diagnosis time to the single-inertia one.
``--json FILE`` writes the medians (``sdof_seconds``, ``chain_seconds``, ``ratio_chain_to_sdof``,
``sdof_simulation_seconds``, ``chain_simulation_seconds``) to FILE.
``--model chain`` times the 3-inertia chain with a compliant spline (Saleh 2015, Fig. 5a; a 2-s
record with a hidden worn spline, all seven candidates, the fits in 2 worker processes, one start):
each chain simulation is the exact matrix-exponential path of ``designcalc.chain.solver``, compiled
(``designcalc.chain.kernels``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

import diagnosis_synth as synth  # noqa: E402

from designcalc.files.cases import parse_case  # noqa: E402
from designcalc.diagnosis import run_diagnosis  # noqa: E402
from designcalc.diagnosis.simulate import prepare_run, solve  # noqa: E402
from designcalc.files.measured import read_measured  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--starts", type=int, default=2)
    ap.add_argument("--model", choices=("sdof", "chain", "both"), default="both")
    ap.add_argument("--json", type=Path, default=None, help="write the medians to this file")
    args = ap.parse_args(argv)
    out = {}
    if args.model in ("sdof", "both"):
        out["sdof_seconds"], out["sdof_simulation_seconds"] = sdof(args)
    if args.model in ("chain", "both"):
        out["chain_seconds"], out["chain_simulation_seconds"] = chain(args)
    if args.model == "both":
        out["ratio_chain_to_sdof"] = out["chain_seconds"] / out["sdof_seconds"]
        print(f"chain diagnosis / single-inertia diagnosis = {out['ratio_chain_to_sdof']:.2f} (goal <= 3)")
    if args.json is not None:
        out.update(repeat=args.repeat, starts=args.starts, python=platform.python_version(),
                   machine=platform.machine(), cpus=os.cpu_count())
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


def timed(fn, repeat: int) -> tuple[list[float], object]:
    """Wall times of ``repeat`` calls of ``fn`` [s] and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return times, out


def bench(label: str, text: str, frame, nominal, simulate_run, repeat: int, starts: int) -> tuple[float, float]:
    """Time one simulation of the record and the whole diagnosis; print medians and the ratio.
    Returns the medians (diagnosis, one simulation) [s]."""
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "m.csv"
        frame.to_csv(csv, index=False)
        model = nominal(parse_case(text).model)
        meas = read_measured(csv)
        run = prepare_run(model, meas)
        sim_times, _ = timed(lambda: simulate_run(run.model, run.times, float(run.times[-1])), 5)
        times, r = timed(lambda: run_diagnosis(model, [meas], n_starts=starts), repeat)
    med, sim = statistics.median(times), statistics.median(sim_times)
    n_sim = sum(row["simulations"] for row in r.ranking())
    print(f"{label}: diagnosis of a 2-s record ({len(meas.t)} samples), all candidates, {starts} starts: "
          f"median {med:.2f} s over {repeat} (min {min(times):.2f}, max {max(times):.2f}); cause {r.cause}")
    print(f"  one 2-s simulation: median {sim * 1e3:.1f} ms; ratio diagnosis / simulation = {med / sim:.0f} "
          f"({n_sim} fit evaluations counted in the ranking)")
    print(f"  budget 60 s: {'met' if med < 60 else 'NOT met'}")
    return med, sim


def chain(args) -> tuple[float, float]:
    from designcalc.diagnosis.chainrig import ChainRig, simulate

    text, frame, _ = synth.chain_scenario(7, "spline_compliance", 0.01, 2.0)
    return bench("chain (3 inertias, spline contact, fits in worker processes)", text, frame, ChainRig.from_chain,
                 simulate, args.repeat, 1)


def sdof(args) -> tuple[float, float]:
    text, frame, _ = synth.scenario(7, "stage_damping", 0.01, 2.0)
    return bench("sdof-step", text, frame, lambda m: m, solve, args.repeat, args.starts)


if __name__ == "__main__":
    sys.exit(main())
