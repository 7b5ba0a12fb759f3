"""Speed of one diagnosis of a 2-s record with all candidates (issue 4: under 60 s on the 2-core
machine; a few seconds once the exact solver is compiled).

    PYTHONPATH=. python benchmarks/bench_diagnosis.py [--repeat 3]

Prints the median wall time of the diagnosis, the median time of one 2-s simulation through the
diagnosis' solver entry point and their ratio (the number of simulation-equivalents).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

import diagnosis_synth as synth  # noqa: E402

from designcalc.casefile import parse_case  # noqa: E402
from designcalc.diagnosis import run_diagnosis  # noqa: E402
from designcalc.diagnosis.simulate import prepare_run, solve  # noqa: E402
from designcalc.measured import read_measured  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--starts", type=int, default=2)
    args = ap.parse_args(argv)
    text, frame, truth = synth.scenario(7, "stage_damping", 0.01, 2.0)
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "m.csv"
        frame.to_csv(csv, index=False)
        model = parse_case(text).model
        meas = read_measured(csv)
        run = prepare_run(model, meas)
        sim_times = []
        for _ in range(5):
            t0 = time.perf_counter()
            solve(run.model, run.times, float(run.times[-1]))
            sim_times.append(time.perf_counter() - t0)
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            r = run_diagnosis(model, [meas], n_starts=args.starts)
            times.append(time.perf_counter() - t0)
    med, sim = statistics.median(times), statistics.median(sim_times)
    n_sim = sum(row["simulations"] for row in r.ranking())
    print(f"diagnosis of a 2-s record ({len(meas.t)} samples), all candidates, {args.starts} starts: "
          f"median {med:.2f} s over {args.repeat} (min {min(times):.2f}, max {max(times):.2f}); cause {r.cause}")
    print(f"one 2-s simulation: median {sim * 1e3:.1f} ms; ratio diagnosis / simulation = {med / sim:.0f} "
          f"({n_sim} fit evaluations counted in the ranking)")
    print(f"budget 60 s: {'met' if med < 60 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
