"""Peak memory of a sweep does not grow with the number of points.

Runs the same sweep of the test-fixture rig with N and 4N points, each in a fresh Python process
(serial execution, ``jobs=1``, so that all the work happens in the measured process), and prints
the peak resident set size (``resource.getrusage(RUSAGE_SELF).ru_maxrss``) of each and their
ratio. Each point simulates ~4 periods of the step response and is written to the JSONL file as it
finishes; the spreadsheets are streamed from that file. A ratio near 1 means memory is independent
of the grid size.

Usage::

    PYTHONPATH=$PWD python benchmarks/bench_sweep_memory.py [N]      # default N = 25
"""

from __future__ import annotations

import io
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "tests" / "fixtures" / "rig-single.toml"


def child(n_points: int) -> None:
    from designcalc import sweep as sw
    from designcalc.files.cases import parse_case

    text = FIXTURE.read_text(encoding="utf-8").replace('duration = "1.5 s"', 'duration = "0.4 s"')
    case = parse_case(text, str(FIXTURE))
    varies = [sw.parse_vary(f"damper.hysteresis_scale=0.5:1.5:{n_points}")]
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        summary = sw.run_sweep(case, varies, out, jobs=1, progress=False, stream=io.StringIO())
        elapsed = time.perf_counter() - t0
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    print(json.dumps({"n": n_points, "peak_rss_mib": peak_kib / 1024, "seconds": elapsed,
                      "failed": summary.n_failed}))


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 25
    results = []
    for points in (n, 4 * n):
        proc = subprocess.run([sys.executable, __file__, "--child", str(points)], capture_output=True,
                              text=True, check=True, cwd=ROOT)
        results.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    for r in results:
        print(f"{r['n']:6d} points: peak RSS {r['peak_rss_mib']:7.1f} MiB, {r['seconds']:6.1f} s "
              f"({r['seconds'] / r['n'] * 1e3:.0f} ms/point), {r['failed']} failed")
    print(f"peak RSS ratio (4N / N): {results[1]['peak_rss_mib'] / results[0]['peak_rss_mib']:.3f}")


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        child(int(sys.argv[2]))
    else:
        main()
