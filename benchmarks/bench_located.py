"""Located-segment benchmark: a velocity-dependent step response on the compiled located path.

Runs, in one process, ``cases/krak2016-single.toml`` with T_c = 2, T_s = 5 N·m, v_s = 0.15 rad/s,
δ = 1 and quadratic drag c_q = 0.5 N·m·s²/rad² (Stribeck stick-slip and drag, 43 events):

* the located path: ``designcalc.sdof.exact.run`` (the exact solver's event loop, slip segments by
  the compiled Dormand–Prince segment of ``designcalc.sdof.located``, step tolerance 1e-10);
* the DOP853 reference: ``designcalc.sdof.reference.run_event_located`` (scipy, rtol 1e-12), which
  the located path replaced in ``exact.run``;
* the closed-form solver on the same case without the velocity terms (T_c = 2 N·m), the speed of
  light of this solver family;

and prints median wall times, the ratios and the located path's error against the reference.
Every kernel is compiled before it is timed (``DESIGNCALC_JIT=eager``); the tier that ran is
printed (``compiled`` or ``python``).

Usage::

    python benchmarks/bench_located.py [--repeat N] [--json FILE]

``--json`` keys: ``located_seconds``, ``reference_seconds``, ``closed_form_seconds``,
``speedup_vs_reference``, ``ratio_vs_closed_form``, ``max_error_rad``, ``events``, ``tier``.
"""

from __future__ import annotations

import os

os.environ.setdefault("DESIGNCALC_JIT", "eager")  # compile before timing

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _timing import timed  # noqa: E402
from designcalc.files.cases import load_case  # noqa: E402
from designcalc.sdof import exact, reference  # noqa: E402
from designcalc.timegrid import sample_times  # noqa: E402

TERMS = dict(coulomb_torque=2.0, static_friction_torque=5.0, stribeck_velocity=0.15, stribeck_exponent=1.0,
             quadratic_drag=0.5)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=30, help="runs of the compiled paths (median)")
    ap.add_argument("--reference-repeat", type=int, default=3, help="runs of the DOP853 reference (median)")
    ap.add_argument("--json", help="write the figures to this JSON file")
    args = ap.parse_args(argv)

    case = load_case(ROOT / "cases" / "krak2016-single.toml")
    sim = case.validated.simulation
    t_end = sim.duration
    t = sample_times(t_end, sim.sample_period)
    model = dataclasses.replace(case.model, **TERMS)
    plain = dataclasses.replace(case.model, coulomb_torque=2.0)

    t0 = time.perf_counter()
    exact.run(model, t, t_end)
    exact.run(plain, t, t_end)
    first = time.perf_counter() - t0
    tier = "compiled" if getattr(exact.solve, "compiled", False) else "python"

    loc_s, (out, ev) = timed(lambda: exact.run(model, t, t_end), args.repeat)
    cf_s, _ = timed(lambda: exact.run(plain, t, t_end), args.repeat)
    ref_s, ref = timed(lambda: reference.run_event_located(model, t, t_end), args.reference_repeat)
    err = float(np.max(np.abs(out[:, 0] - ref[0])))
    figures = {
        "case": "krak2016-single + Stribeck (T_c 2, T_s 5 N*m, v_s 0.15 rad/s, delta 1) + drag 0.5 N*m*s^2/rad^2",
        "tier": tier,
        "first_call_seconds": first,
        "located_seconds": loc_s,
        "reference_seconds": ref_s,
        "closed_form_seconds": cf_s,
        "speedup_vs_reference": ref_s / loc_s,
        "ratio_vs_closed_form": loc_s / cf_s,
        "max_error_rad": err,
        "events": int(len(ev)),
        "samples": int(len(t)),
        "repeat": args.repeat,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}",
    }
    print(f"tier: {tier} (first calls incl. compile or cache load {first:.1f} s); {figures['case']}, "
          f"{len(t)} samples, {len(ev)} events")
    print(f"located path (median of {args.repeat}): {1e3 * loc_s:.3f} ms")
    print(f"DOP853 reference (median of {args.reference_repeat}): {1e3 * ref_s:.1f} ms  "
          f"-> located is {ref_s / loc_s:,.0f}x faster; max angle difference {err:.2e} rad")
    print(f"closed-form solver, same rig without the velocity terms: {1e3 * cf_s:.3f} ms  "
          f"-> located costs {loc_s / cf_s:.1f}x the closed form")
    print(f"machine: {figures['machine']}")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
