"""The diagnosis on records of an independent truth simulator: the rig scenario suite.

Every scenario of ``tests/rig_truth.py`` (its own equations and LSODA integrator, nothing imported
from designcalc: two rigs, every mechanism of the vocabulary (the second-stage quadratic_drag and
stribeck_friction included: expected named, their parameters scored like the others'), pairs, the
out-of-vocabulary load-dependent friction, a flexible torsion arm, sensor nuisances, velocity-only and angle-only records) is written as a CSV
and its nominal case as TOML to a temporary directory and diagnosed exactly as a user does::

    designcalc diagnose case.toml --measured run.csv --out DIR      (then DIR/diagnosis.json)

Collected per scenario: the named ``cause``, ``causes`` (``doc.get("causes", [doc["cause"]])``),
``verdict``, ``unexplained`` and ``nuisance`` (keys being added; None when absent), the fitted
parameters with their standard errors, the held-out gain and the wall time. Reported: the
confusion matrix (hidden → named cause), false discoveries (nothing of the vocabulary hidden but a
cause named; separately for ``none``/sensor nuisances, out-of-vocabulary effects and the arm
alone), pairs fully named, out-of-vocabulary records called ``explained`` (must be 0), the arm
mode reported (an ``unexplained`` entry with ``frequency_hz`` within 10 % of the truth), the
parameter coverage (a correctly named parameter within 3 stderr or 2 % of the truth) and the
median time per diagnosis. Writes ``benchmarks/results/diagnosis_rig_suite.csv`` (one row per
scenario).

    python benchmarks/diagnosis_rig_suite.py [--quick] [--only REGEX] [--workers N] [--json]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import re
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

import rig_truth as rt  # noqa: E402

COVERAGE_SE = 3.0  # a parameter is covered within 3 standard errors ...
COVERAGE_REL = 0.02  # ... or within 2 % of the truth
ARM_TOLERANCE = 0.10  # the arm mode is reported within 10 % of its frequency


def hidden_label(scn: rt.Scenario) -> str:
    """Row of the confusion matrix: the hidden mechanisms (or ``none``) and any effect."""
    parts = list(scn.mechanisms)
    if scn.effect:
        parts.insert(0, scn.effect)
    if not parts:
        return "none" if scn.group != "sensor" else f"none ({scn.name.split('/')[1]})"
    return "+".join(parts)


def frequencies(obj) -> list[float]:
    """Every number stored under a key ``frequency_hz`` anywhere in a JSON value."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            if k == "frequency_hz" and isinstance(v, (int, float)):
                out.append(float(v))
            else:
                out += frequencies(v)
    elif isinstance(obj, list):
        for v in obj:
            out += frequencies(v)
    return out


def run_one(scn: rt.Scenario) -> dict:
    """Build, write and diagnose one scenario through the command line; one result row."""
    from designcalc.cli import main

    text, frame, truth = scn.build(detectability=True)
    row = dict(name=scn.name, group=scn.group, rig=scn.rig, hidden=hidden_label(scn),
               mechanisms="+".join(scn.mechanisms), effect=scn.effect or "", sensors=scn.sensors,
               seed=scn.seed, pretrigger=truth["pretrigger"], detectability=truth["detectability"],
               detectability_peak=truth["detectability_peak"],
               sigma_omega=truth["noise"].get("sigma_omega"), truth=json.dumps(truth, default=float))
    with tempfile.TemporaryDirectory() as tmp:
        case, csv, out = Path(tmp) / "case.toml", Path(tmp) / "run.csv", Path(tmp) / "out"
        case.write_text(text)
        frame.to_csv(csv, index=False)
        so, se = io.StringIO(), io.StringIO()
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
            code = main(["diagnose", str(case), "--measured", str(csv), "--out", str(out)])
        row["seconds"] = time.perf_counter() - t0
        row["exit_code"] = code
        row["error"] = se.getvalue().strip().splitlines()[-1] if code != 0 and se.getvalue().strip() else ""
        doc = json.loads((out / "diagnosis.json").read_text()) if code == 0 else None
    if doc is None:
        row.update(cause="(failed)", causes="", verdict=None, unexplained=None, nuisance=None, gain=np.nan,
                   gain_excess=np.nan, parameters="{}")
        return row
    causes = doc.get("causes", [doc["cause"]])
    causes = [c if isinstance(c, str) else c.get("cause", str(c)) for c in causes]
    row.update(cause=doc["cause"], causes="+".join(causes), verdict=doc.get("verdict"),
               unexplained=json.dumps(doc.get("unexplained")) if "unexplained" in doc else None,
               nuisance=json.dumps(doc.get("nuisance")) if "nuisance" in doc else None,
               gain=doc.get("gain", np.nan), gain_excess=doc.get("gain_excess", np.nan),
               parameters=json.dumps(doc.get("parameters", {})))
    return row


def warm_up() -> None:
    """One untimed diagnosis, so that compiling the numba kernels (tens of seconds after a change
    of designcalc's sources) is not counted as the time of a diagnosis."""
    scn = rt.Scenario(name="warm-up", group="none", rig="B", seed=1)
    run_one(scn)


def score(row: dict) -> dict:
    """Correctness, parameter coverage and the arm check of one result row."""
    truth = json.loads(row["truth"])
    hidden = set(m for m in row["mechanisms"].split("+") if m)
    named = set(c for c in (row["causes"] or "").split("+") if c and c != "none")
    params = json.loads(row["parameters"]) if isinstance(row["parameters"], str) else {}
    stage_ok = True
    if "stiffness_error" in hidden and "stiffness_error" in named:
        stage_ok = params.get("stiffness_scale", {}).get("stage") == truth["stiffness_error"]["stage"]
    ran = row["exit_code"] == 0  # a refused or crashed run is none of these; counted as failed
    out = dict(correct=ran and (named == hidden) and stage_ok, all_named=ran and hidden <= named and stage_ok,
               false_discovery=ran and (not hidden) and bool(named), missed=ran and bool(hidden) and not named)
    checks, worst = [], np.nan
    for m in hidden & named:
        for p, value in truth[m].items():
            if p == "stage":
                continue
            est = params.get(p, {})
            if "value" not in est:
                checks.append(False)
                continue
            se = est.get("stderr") or 0.0
            se = se if (isinstance(se, (int, float)) and math.isfinite(se)) else 0.0
            err = abs(est["value"] - value)
            checks.append(err <= COVERAGE_SE * se or err <= COVERAGE_REL * abs(value))
            rel = err / abs(value) if value else np.nan
            worst = rel if not np.isfinite(worst) else max(worst, rel)
    out.update(n_parameters=len(checks), n_covered=int(sum(checks)), worst_rel_error=worst)
    arm_f = truth.get("arm_frequency_hz")
    if arm_f is not None:
        found = frequencies(json.loads(row["unexplained"])) if row.get("unexplained") else []
        out["arm_reported"] = any(abs(f / arm_f - 1) <= ARM_TOLERANCE for f in found)
    else:
        out["arm_reported"] = None
    return out


def summarise(df: pd.DataFrame) -> dict:
    """The suite's figures (JSON-ready)."""
    ok = df[df.exit_code == 0]
    nothing = df[df.mechanisms == ""]

    def count(mask):
        return int(mask.sum())

    s = dict(
        scenarios=len(df), failed_runs=count(df.exit_code != 0),
        correct=count(df.correct), correct_share=float(df.correct.mean()) if len(df) else float("nan"),
        single_correct=count((df.group == "single") & df.correct), single_total=count(df.group == "single"),
        false_discoveries_none=count(nothing.group.isin(["none", "sensor"]) & nothing.false_discovery),
        none_total=count(nothing.group.isin(["none", "sensor"])),
        false_discoveries_oov=count((nothing.group == "oov") & nothing.false_discovery),
        oov_total=count(df.group == "oov"),
        false_discoveries_arm_only=count((nothing.group == "arm") & nothing.false_discovery),
        arm_only_total=count(nothing.group == "arm"),
        missed=count(df.missed),
        pairs_fully_named=count((df.group == "pair") & df.all_named), pairs_total=count(df.group == "pair"),
        oov_called_explained=count((df.group == "oov") & (df.verdict == "explained")),
        oov_without_verdict=count((df.group == "oov") & df.verdict.isna()),
        arm_mode_reported=count(df.arm_reported == True),  # noqa: E712 (None for non-arm rows)
        arm_total=count(df.effect == "flexible_arm"),
        parameters_covered=int(df.n_covered.sum()), parameters_checked=int(df.n_parameters.sum()),
        median_seconds=float(ok.seconds.median()) if len(ok) else float("nan"),
        total_seconds=float(df.seconds.sum()),
    )
    s["parameter_coverage"] = (s["parameters_covered"] / s["parameters_checked"]
                               if s["parameters_checked"] else float("nan"))
    labels = sorted(set(df.hidden))
    named = sorted(set(df.cause))
    s["confusion"] = {h: {c: count((df.hidden == h) & (df.cause == c)) for c in named
                          if count((df.hidden == h) & (df.cause == c))} for h in labels}
    return s


def report(df: pd.DataFrame, s: dict, out=sys.stdout) -> None:
    p = lambda *a: print(*a, file=out)  # noqa: E731
    p("per scenario:")
    for r in df.itertuples():
        flag = "ok " if r.correct else "-- " if r.exit_code != 0 else "   "
        arm = "" if r.arm_reported is None or (isinstance(r.arm_reported, float) and np.isnan(r.arm_reported)) \
            else f" arm-mode {'reported' if r.arm_reported else 'not reported'}"
        err = f" ERROR {r.error}" if r.exit_code != 0 else ""
        p(f"  {flag}{r.name:<45} hidden {r.hidden:<36} named {r.causes or r.cause:<30} verdict {r.verdict!s:<10} "
          f"gain {r.gain:5.2f} det {r.detectability:5.1f} {r.seconds:5.1f} s{arm}{err}")
    mat = pd.crosstab(df.hidden, df.cause, rownames=["hidden"], colnames=["named cause"])
    p("\nconfusion matrix (hidden -> named cause):")
    p(mat.to_string())
    p(f"\ncorrect (named causes = hidden mechanisms): {s['correct']} of {s['scenarios']} "
      f"(single mechanisms {s['single_correct']} of {s['single_total']}); failed runs (exit code != 0, "
      f"counted as not correct) {s['failed_runs']}")
    p(f"false discoveries: none/sensor nuisance named a cause {s['false_discoveries_none']} of {s['none_total']}; "
      f"out-of-vocabulary named a cause {s['false_discoveries_oov']} of {s['oov_total']}; "
      f"arm alone named a cause {s['false_discoveries_arm_only']} of {s['arm_only_total']}; "
      f"missed (hidden, none named) {s['missed']}")
    p(f"pairs fully named: {s['pairs_fully_named']} of {s['pairs_total']}")
    p(f"out-of-vocabulary called 'explained': {s['oov_called_explained']} of {s['oov_total']} "
      f"(no verdict key: {s['oov_without_verdict']})")
    p(f"arm mode reported (unexplained frequency_hz within {ARM_TOLERANCE:.0%}): "
      f"{s['arm_mode_reported']} of {s['arm_total']}")
    p(f"parameter coverage (|est - truth| <= {COVERAGE_SE:g} stderr or {COVERAGE_REL:.0%}): "
      f"{s['parameters_covered']} of {s['parameters_checked']} ({s['parameter_coverage']:.0%})")
    p(f"median time per diagnosis {s['median_seconds']:.2f} s; total {s['total_seconds']:.0f} s")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one seed of every scenario family")
    ap.add_argument("--only", default=None, metavar="REGEX", help="scenarios whose name matches")
    ap.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    ap.add_argument("--json", action="store_true", help="print a JSON summary to stdout (report to stderr)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "diagnosis_rig_suite.csv")
    args = ap.parse_args(argv)
    todo = rt.scenarios("quick" if args.quick else "full")
    if args.only:
        todo = [s for s in todo if re.search(args.only, s.name)]
    if not todo:
        print("no scenario matches", file=sys.stderr)
        return 2
    os.environ.setdefault("DESIGNCALC_WORKERS", "1")  # the scenarios are the parallel unit
    log = sys.stderr if args.json else sys.stdout
    t0 = time.perf_counter()
    rows = []  # the wall time includes the warm-up
    if args.workers > 1:
        with ProcessPoolExecutor(max_workers=args.workers, initializer=warm_up) as pool:
            for row in pool.map(run_one, todo):
                rows.append(row)
                print(f"{row['name']:<45} -> {row['causes'] or row['cause']} ({row['seconds']:.1f} s)", file=log, flush=True)
    else:
        warm_up()
        for scn in todo:
            row = run_one(scn)
            rows.append(row)
            print(f"{row['name']:<45} -> {row['causes'] or row['cause']} ({row['seconds']:.1f} s)", file=log, flush=True)
    for row in rows:
        row.update(score(row))
    df = pd.DataFrame(rows)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    df.drop(columns=["truth"]).assign(truth=[r["truth"] for r in rows]).to_csv(args.out, index=False)
    s = summarise(df)
    s["wall_seconds"] = time.perf_counter() - t0
    report(df, s, log)
    print(f"wall {s['wall_seconds']:.0f} s -> {args.out}", file=log)
    if args.json:
        print(json.dumps(s, indent=2, default=lambda x: None if x is None else float(x)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
