"""The diagnosis on records as a data-acquisition system writes them: the DAQ confusion suite.

Every scenario of ``tests/daq_truth.py`` (rig_truth's independent physics through an acquisition
chain: anti-alias Butterworth or FIR decimation filters with the noise added before them, a
delay, a load cell with 0.2 % noise and an optional calibration error, a 40–80 ms pre-trigger,
an angle encoder, a raw vibrometer u̇ in mm/s, 10 kHz channels, MF4/TDMS files with the torque at
half rate, two load levels; with a truthful sidecar ``RUN.meta.toml``, none, or one that states a
gain uncertainty but hides the gain error; and the 3-inertia chain rig S of
``daq_truth.simulate_chain``, arm — spring — shaft — spline with clearance — hub — clutch damper,
diagnosed on its nominal ``chain`` case: null, a softer spline ``spline_compliance``,
``stage_damping``, ``coulomb_friction``; ``--only chain`` runs those) is generated into a directory
and diagnosed as a user does::

    designcalc diagnose case.toml --measured RUN1.csv [RUN2.csv] --out DIR   (then DIR/diagnosis.json)

(the sidecars are found by the diagnosis next to each record). Scored per scenario: the hidden
causes named exactly (the set of ``causes`` equal to the truth's, the stage of a stiffness error
too); no cause on a null record; ``verdict == "explained"`` (every hidden effect here is inside
the vocabulary or a nuisance); each named parameter within 3 standard errors or 2 % of the truth
(a spline's ``spline_stiffness`` and ``spline_backlash``, the free play the nominal one);
a hidden torque gain recovered as ``nuisance.torque_gain`` within 3 standard errors. A run that
exits non-zero (or raises) is an error row with its message, never a crash of the suite. Prints
per-scenario lines, the confusion table and the summary counts; writes
``benchmarks/results/diagnosis_daq_suite.csv``.

    python benchmarks/diagnosis_daq_suite.py [--quick] [--only REGEX] [--json FILE] [--workers N]
        [--out DIR] [--csv FILE]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import re
import shutil
import sys
import tempfile
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

import daq_truth as dq

COVERAGE_SE = 3.0  # a parameter is covered within 3 standard errors ...
COVERAGE_REL = 0.02  # ... or within 2 % of the truth
GAIN_SE = 3.0  # the torque gain within 3 standard errors
CSV_DEFAULT = ROOT / "benchmarks" / "results" / "diagnosis_daq_suite.csv"


def hidden_label(scn: dq.Scenario) -> str:
    """Row of the confusion table: the hidden mechanisms (or ``none``) and a hidden torque gain."""
    parts = list(scn.mechanisms) or ["none"]
    if scn.torque_gain != 1.0:
        parts.append("torque_gain")
    return "+".join(parts)


def _last_line(text: str) -> str:
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return lines[-1].strip() if lines else ""


def run_one(scn: dq.Scenario, keep: str | None = None) -> dict:
    """Generate, write and diagnose one scenario through the command line; one result row.

    ``keep``: a directory to keep the records and the diagnosis output in (``keep/<name>``);
    default a temporary directory, removed.
    """
    row = {"name": scn.name, "group": scn.group, "rig": scn.rig, "hidden": hidden_label(scn),
           "mechanisms": "+".join(scn.mechanisms), "torque_gain_truth": scn.torque_gain, "sensor": scn.sensor,
           "filter": scn.filter, "fmt": scn.fmt, "sidecar": scn.sidecar, "loads": scn.loads, "period": scn.period,
           "torque_rate": scn.torque_rate, "seed": scn.seed, "exit_code": None, "error": "", "seconds": np.nan,
           "cause": "(failed)", "causes": "", "verdict": None, "unexplained": None, "nuisance": None, "gain": np.nan,
           "gain_excess": np.nan, "parameters": "{}", "truth": "{}", "warnings": ""}
    tmp = None
    if keep:
        work = Path(keep) / scn.name.replace("/", "_")
        if work.exists():
            shutil.rmtree(work)
    else:
        tmp = tempfile.mkdtemp(prefix="daq-suite-")
        work = Path(tmp)
    try:
        try:
            built = scn.build(work / "records")
        except Exception as exc:  # noqa: BLE001 (a generator failure is a row too)
            row.update(exit_code=-2, error=f"generator: {type(exc).__name__}: {exc}")
            return row
        row["truth"] = json.dumps(built["truth"], default=float)
        case = work / "case.toml"
        case.write_text(built["case_text"])
        out = work / "out"
        argv = ["diagnose", str(case), "--measured", *[str(p) for p in built["files"]], "--out", str(out)]
        from designcalc.cli import main

        so, se = io.StringIO(), io.StringIO()
        t0 = time.perf_counter()
        try:
            with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
                code = main(argv)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        except Exception as exc:  # noqa: BLE001 (a crash of the diagnosis is an error row)
            code = -1
            se.write(f"{traceback.format_exc(limit=3)}\n{type(exc).__name__}: {exc}")
        row["seconds"] = time.perf_counter() - t0
        row["exit_code"] = code
        if code != 0:
            row["error"] = _last_line(se.getvalue()) or _last_line(so.getvalue()) or f"exit code {code}"
            return row
        path = out / "diagnosis.json"
        if not path.exists():
            row.update(exit_code=-3, error="no diagnosis.json written")
            return row
        doc = json.loads(path.read_text())
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    causes = doc.get("causes", [doc.get("cause", "none")])
    causes = [c if isinstance(c, str) else c.get("cause", str(c)) for c in causes]
    row.update(cause=doc.get("cause", causes[0] if causes else "none"), causes="+".join(causes),
               verdict=doc.get("verdict"),
               unexplained=json.dumps(doc.get("unexplained")) if "unexplained" in doc else None,
               nuisance=json.dumps(doc.get("nuisance")) if "nuisance" in doc else None,
               gain=doc.get("gain", np.nan), gain_excess=doc.get("gain_excess", np.nan),
               parameters=json.dumps(doc.get("parameters", {})),
               warnings=" | ".join(str(w) for w in doc.get("warnings", [])))
    return row


def warm_up() -> None:
    """One untimed diagnosis (numba compilation after a change of designcalc's sources)."""
    with contextlib.suppress(Exception):
        run_one(dq.Scenario(name="warm-up", group="none", rig="B", seed=1))


def _stderr_ok(se) -> float:
    return float(se) if isinstance(se, (int, float)) and math.isfinite(se) and se > 0 else 0.0


def score(row: dict) -> dict:
    """Correctness, verdict, parameter coverage and the torque-gain check of one result row."""
    truth = json.loads(row["truth"]) if isinstance(row["truth"], str) else {}
    hidden = {m for m in row["mechanisms"].split("+") if m}
    named = {c for c in (row["causes"] or "").split("+") if c and c != "none"}
    params = json.loads(row["parameters"]) if isinstance(row["parameters"], str) else {}
    ran = row["exit_code"] == 0
    stage_ok = True
    if "stiffness_error" in hidden and "stiffness_error" in named:
        stage_ok = params.get("stiffness_scale", {}).get("stage") == truth.get("stiffness_error", {}).get("stage")
    out = {"ran": ran, "correct": ran and named == hidden and stage_ok,
           "null": not hidden, "false_discovery": ran and not hidden and bool(named),
           "missed": ran and bool(hidden) and not named, "explained": ran and row["verdict"] == "explained"}
    checks, worst = [], np.nan
    for m in hidden & named:
        for p, value in truth.get(m, {}).items():
            if p == "stage":
                continue
            est = params.get(p, {})
            if not isinstance(est, dict) or "value" not in est:
                checks.append(False)
                continue
            err = abs(est["value"] - value)
            checks.append(err <= COVERAGE_SE * _stderr_ok(est.get("stderr")) or err <= COVERAGE_REL * abs(value))
            rel = err / abs(value) if value else np.nan
            worst = rel if not np.isfinite(worst) else max(worst, rel)
    out.update(n_parameters=len(checks), n_covered=int(sum(checks)), worst_rel_error=worst)
    g_true = row["torque_gain_truth"]
    nuis = json.loads(row["nuisance"]) if ran and isinstance(row.get("nuisance"), str) else None
    est = (nuis or {}).get("torque_gain") if isinstance(nuis, dict) else None
    out["torque_gain_value"] = est.get("value", np.nan) if isinstance(est, dict) else np.nan
    out["torque_gain_stderr"] = est.get("stderr", np.nan) if isinstance(est, dict) else np.nan
    if g_true != 1.0:
        v, se = out["torque_gain_value"], _stderr_ok(out["torque_gain_stderr"])
        out["torque_gain_ok"] = bool(ran and np.isfinite(v) and abs(v - g_true) <= GAIN_SE * se)
    else:
        out["torque_gain_ok"] = None
    return out


def summarise(df: pd.DataFrame) -> dict:
    """The suite's figures (JSON-ready)."""
    def count(mask):
        return int(np.asarray(mask, dtype=bool).sum())

    null = df[df.null]
    gain = df[df.torque_gain_truth != 1.0]
    s = {
        "scenarios": len(df), "error_rows": count(df.exit_code != 0),
        "correct": count(df.correct), "null_total": len(null), "null_clean": count(null.ran & ~null.false_discovery),
        "false_discoveries": count(df.false_discovery), "missed": count(df.missed),
        "single_correct": count((df.group == "single") & df.correct), "single_total": count(df.group == "single"),
        "mechanism_total": count(~df.null), "mechanism_correct": count(~df.null & df.correct),
        "explained": count(df.explained),
        "parameters_covered": int(df.n_covered.sum()), "parameters_checked": int(df.n_parameters.sum()),
        "torque_gain_total": len(gain), "torque_gain_recovered": count(gain.torque_gain_ok.eq(True)),
        "median_seconds": float(df.loc[df.exit_code == 0, "seconds"].median()) if count(df.exit_code == 0) else None,
        "total_seconds": float(np.nansum(df.seconds)),
    }
    s["by_family"] = {}
    for fam, sub in df.groupby(df.name.str.rsplit("/", n=1).str[0], sort=False):
        s["by_family"][fam] = {"n": len(sub), "correct": count(sub.correct), "explained": count(sub.explained),
                               "errors": count(sub.exit_code != 0)}
    s["confusion"] = {h: {c: count((df.hidden == h) & (df.named == c)) for c in sorted(set(df.named))
                          if count((df.hidden == h) & (df.named == c))} for h in sorted(set(df.hidden))}
    return s


def report(df: pd.DataFrame, s: dict, out=sys.stdout) -> None:
    def p(*a):
        print(*a, file=out)

    p("per scenario:")
    for r in df.itertuples():
        flag = "ok " if r.correct else "ERR" if r.exit_code != 0 else "-- "
        tg = "" if r.torque_gain_truth == 1.0 else (
            f" gain {r.torque_gain_value:.4f}±{r.torque_gain_stderr:.4f} (truth {r.torque_gain_truth})"
            if np.isfinite(r.torque_gain_value) else f" torque_gain not reported (truth {r.torque_gain_truth})")
        err = f" ERROR {r.error[:160]}" if r.exit_code != 0 else ""
        p(f"  {flag} {r.name:<34} hidden {r.hidden:<32} named {r.named:<30} verdict {r.verdict!s:<20}"
          f" {r.seconds:5.1f} s{tg}{err}")
    mat = pd.crosstab(df.hidden, df.named, rownames=["hidden"], colnames=["named causes"])
    p("\nconfusion table (hidden -> named causes; (error) = the run failed):")
    p(mat.to_string())
    p("\nby family (correct / explained / errors of n):")
    for fam, d in s["by_family"].items():
        p(f"  {fam:<32} {d['correct']}/{d['explained']}/{d['errors']} of {d['n']}")
    pc = s["parameters_covered"], s["parameters_checked"]
    p(f"\nhidden causes named exactly: {s['correct']} of {s['scenarios']}")
    p(f"  with a hidden mechanism: {s['mechanism_correct']} of {s['mechanism_total']} "
      f"(single mechanisms {s['single_correct']} of {s['single_total']}); missed (none named) {s['missed']}")
    p(f"null records (no mechanism hidden) without a cause: {s['null_clean']} of {s['null_total']} "
      f"(false discoveries {s['false_discoveries']})")
    p(f"verdict 'explained': {s['explained']} of {s['scenarios']}")
    p(f"parameter coverage (|est - truth| <= {COVERAGE_SE:g} SE or {COVERAGE_REL:.0%}): {pc[0]} of {pc[1]}")
    p(f"torque_gain recovered within {GAIN_SE:g} SE: {s['torque_gain_recovered']} of {s['torque_gain_total']}")
    p(f"error rows (exit code != 0): {s['error_rows']} of {s['scenarios']}")
    med = s["median_seconds"]
    p(f"median time per diagnosis {med:.2f} s; total {s['total_seconds']:.0f} s" if med is not None
      else f"no successful diagnosis; total {s['total_seconds']:.0f} s")


def _run(args):
    return run_one(*args)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one seed of the main families (18 scenarios)")
    ap.add_argument("--only", default=None, metavar="REGEX", help="scenarios whose name matches")
    ap.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    ap.add_argument("--json", type=Path, default=None, metavar="FILE", help="write the summary as JSON")
    ap.add_argument("--out", type=Path, default=None, metavar="DIR",
                    help="keep every scenario's records and diagnosis output in DIR/<name> (default: temporary)")
    ap.add_argument("--csv", type=Path, default=CSV_DEFAULT, metavar="FILE", help="per-scenario CSV")
    args = ap.parse_args(argv)
    todo = dq.scenarios("quick" if args.quick else "full")
    if args.only:
        todo = [s for s in todo if re.search(args.only, s.name)]
    if not todo:
        print("no scenario matches", file=sys.stderr)
        return 2
    os.environ.setdefault("DESIGNCALC_WORKERS", "1")  # the scenarios are the parallel unit
    keep = str(args.out) if args.out else None
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = []

    def log(row):
        named = row["causes"] or row["cause"]
        print(f"{row['name']:<36} -> {named}"
              f"{' ERROR ' + row['error'][:120] if row['exit_code'] != 0 else ''} ({row['seconds']:.1f} s)", flush=True)

    if args.workers > 1:
        with ProcessPoolExecutor(max_workers=args.workers, initializer=warm_up) as pool:
            for row in pool.map(_run, [(s, keep) for s in todo]):
                rows.append(row)
                log(row)
    else:
        warm_up()
        for scn in todo:
            row = run_one(scn, keep)
            rows.append(row)
            log(row)
    for row in rows:
        row.update(score(row))
        row["named"] = (row["causes"] or "none") if row["exit_code"] == 0 else "(error)"
    df = pd.DataFrame(rows)
    args.csv.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(args.csv, index=False)
    s = summarise(df)
    s["wall_seconds"] = time.perf_counter() - t0
    report(df, s)
    print(f"wall {s['wall_seconds']:.0f} s -> {args.csv}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(s, indent=2, default=lambda x: None if x is None else float(x)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
