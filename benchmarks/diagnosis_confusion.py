"""Confusion matrix of the model-discrepancy diagnosis over hidden mechanisms × noise levels.

For every mechanism of the vocabulary (``none`` included) and every noise level, ``--seeds``
seeded scenarios (tests/diagnosis_synth.py: random rig, random magnitude, vibrometer-like noise,
θ from integrated noisy velocity) are diagnosed from the nominal case and the CSV only. Prints the
matrix (rows: hidden mechanism, columns: named cause) per noise level, the parameter recovery and
the gain, and writes ``benchmarks/results/diagnosis_confusion.csv`` (one row per scenario).

    PYTHONPATH=. python benchmarks/diagnosis_confusion.py [--seeds 1] [--duration 1.0] [--starts 1]
    PYTHONPATH=. python benchmarks/diagnosis_confusion.py --model chain [--seeds 1]

``--model chain`` diagnoses the 3-inertia chain with a compliant spline (Saleh 2015, Fig. 5a;
tests/diagnosis_synth.py ``chain_scenario``: seeded arm inertia, release torque and bearing loss,
the vocabulary plus ``spline_compliance``, 0.8-s records) and writes
``benchmarks/results/diagnosis_confusion_chain.csv``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

import diagnosis_synth as synth  # noqa: E402

from designcalc.files.cases import parse_case  # noqa: E402
from designcalc.diagnosis import run_diagnosis  # noqa: E402
from designcalc.diagnosis.chainrig import ChainRig  # noqa: E402
from designcalc.files.measured import read_measured  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=1, help="scenarios per cell")
    ap.add_argument("--model", choices=("sdof", "chain"), default="sdof", help="rig model")
    ap.add_argument("--duration", type=float, default=None, help="record length [s] (1.0 sdof, 0.8 chain)")
    ap.add_argument("--starts", type=int, default=1, help="least-squares starts per candidate")
    ap.add_argument("--out", type=Path, default=None, help="CSV of the scenarios")
    args = ap.parse_args(argv)
    chain = args.model == "chain"
    if args.duration is None:
        args.duration = synth.CHAIN_DURATION if chain else 1.0
    if args.out is None:
        args.out = ROOT / "benchmarks" / "results" / ("diagnosis_confusion_chain.csv" if chain else
                                                      "diagnosis_confusion.csv")
    mechanisms = synth.CHAIN_MECHANISMS if chain else synth.MECHANISMS
    make = synth.chain_scenario if chain else synth.scenario

    def nominal(text):
        model = parse_case(text).model
        return ChainRig.from_chain(model) if chain else model
    rows = []
    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for noise in synth.NOISE_LEVELS:
            for mi, mechanism in enumerate(mechanisms):
                for k in range(args.seeds):
                    seed = 1000 * (mi + 1) + 100 * synth.NOISE_LEVELS.index(noise) + k
                    text, frame, truth = make(seed, mechanism, noise, args.duration)
                    csv = Path(tmp) / f"{mechanism}-{seed}.csv"
                    frame.to_csv(csv, index=False)
                    t0 = time.perf_counter()
                    r = run_diagnosis(nominal(text), [read_measured(csv)], n_starts=args.starts)
                    dt = time.perf_counter() - t0
                    params = r.parameters()
                    rel = np.nan
                    z = np.nan
                    for name, value in truth.items():  # the worst parameter of the mechanism
                        if name != "stage" and name in params:
                            e = params[name]["value"] / value - 1.0
                            se = params[name]["stderr"]
                            if not np.isfinite(rel) or abs(e) > abs(rel):
                                rel = e
                                z = (params[name]["value"] - value) / se if se > 0 else np.nan
                    stage_ok = ("stage" not in truth or
                                params.get("stiffness_scale", {}).get("stage") == truth.get("stage"))
                    rows.append(dict(noise=noise, hidden=mechanism, seed=seed, named=r.cause,
                                     correct=r.cause == mechanism and stage_ok, rel_error=rel, z=z,
                                     gain=r.gain, gain_excess=r.gain_excess, seconds=dt))
                    print(f"noise {noise:<6} hidden {mechanism:<17} named {r.cause:<17} "
                          f"rel.err {rel:+.3f} z {z:+.1f} gain {r.gain:.2f} (noise-corrected {r.gain_excess:.2f}) "
                          f"({dt:.1f} s)", flush=True)
    df = pd.DataFrame(rows)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(args.out, index=False)
    names = list(mechanisms)
    for noise in synth.NOISE_LEVELS:
        sub = df[df.noise == noise]
        mat = pd.crosstab(pd.Categorical(sub.hidden, names), pd.Categorical(sub.named, names),
                          rownames=["hidden"], colnames=["named"], dropna=False)
        print(f"\nnoise level sigma_omega / max|omega| = {noise}")
        print(mat.to_string())
    print(f"\ncorrect: {df.correct.mean() * 100:.0f} % of {len(df)}; false discoveries (hidden none, named other): "
          f"{int(((df.hidden == 'none') & (df.named != 'none')).sum())}; missed (hidden other, named none): "
          f"{int(((df.hidden != 'none') & (df.named == 'none')).sum())}")
    found = df[(df.hidden != "none") & df.correct]
    if len(found):
        print(f"median |relative parameter error| {np.nanmedian(np.abs(found.rel_error)) * 100:.2f} %, "
              f"median |z| {np.nanmedian(np.abs(found.z)):.2f}, median gain {found.gain.median():.2f}, "
              f"min gain {found.gain.min():.2f}; noise-corrected gain median {found.gain_excess.median():.2f}, "
              f"min {found.gain_excess.min():.2f}")
    print(f"median time per diagnosis {df.seconds.median():.1f} s; total {time.perf_counter() - t_all:.0f} s "
          f"-> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
