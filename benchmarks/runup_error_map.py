"""Regenerate the error map of this project's Emax/Ωp formula (designcalc.runup.formula).

    PYTHONPATH=$PWD /work/venv/bin/python benchmarks/runup_error_map.py [--processes 2] [--quick]

Grid (designcalc.runup.errormap.DEFAULT_GRID): η ∈ {0.1, 0.4, 0.7, 1}, Th ∈ {0, 0.05, 0.1}
(γa = 0.2, γm = ηφ, φ = 1, Tp = 0), ᾱ ∈ {1e-4, 4e-4, 2e-3, 8e-3, 3e-2}, ζ ∈ {0.01, 0.03, 0.1},
run-up and run-down, Ω ∈ [0.1, 2]: 360 cases, about 2 minutes on 2 cores.

Writes
* docs/runup-error-map.csv — one row per case (numerical and formula Emax, Ωp, errors);
* designcalc/runup/formula_regions.json (package data) — the grid cells where
  the goal (|err Emax| ≤ 10 %, |err Ωp| ≤ 2 %) is not met, merged along ᾱ; formula() warns
  inside them;
* docs/figures/runup_fig7.png (Emax vs ᾱ, Th = 0.05 and 0.1, run-up and run-down: Li 2015
  Fig. 7 setting) and docs/figures/runup_eta_th.png (Emax and its error over (η, Th)).
Prints the median and maximum errors of the closed-form formula (designcalc.runup.formula) and of
the nonlinear slow flow (designcalc.runup.averaged); the failure regions are those of the
closed-form formula (the contract's Emax_formula / Omega_p_formula).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from designcalc.files.outputs import atomic_write_text, write_csv  # noqa: E402
from designcalc.runup.errormap import DEFAULT_GRID, design_grid, error_map, summary  # noqa: E402

GOAL_EMAX_MAX = 0.10
GOAL_OMEGA = 0.02


def _bounds(values, v):
    """Cell bounds of grid value v: halfway (geometric for ᾱ) to its neighbours."""
    vals = sorted(values)
    i = vals.index(v)
    geo = all(x > 0 for x in vals) and vals[-1] / vals[0] > 20
    mid = (lambda a, b: math.sqrt(a * b)) if geo else (lambda a, b: 0.5 * (a + b))
    lo = vals[0] if i == 0 else mid(vals[i - 1], v)
    hi = vals[-1] if i == len(vals) - 1 else mid(v, vals[i + 1])
    return [lo, hi]


def failure_regions(df, grid=DEFAULT_GRID):
    """Failing cells, merged along ᾱ for equal (direction, η, Th, ζ)."""
    bad = df[(df.err_Emax.abs() > GOAL_EMAX_MAX) | (df.err_Omega_p.abs() > GOAL_OMEGA)]
    regions = []
    for (d, eta, th, z), g in bad.groupby(["direction", "stiffness_ratio", "hysteresis", "zeta"]):
        rates = sorted(g.sweep_rate)
        all_rates = sorted(grid["sweep_rate"])
        runs, cur = [], [rates[0]]
        for a in rates[1:]:
            if all_rates.index(a) == all_rates.index(cur[-1]) + 1:
                cur.append(a)
            else:
                runs.append(cur)
                cur = [a]
        runs.append(cur)
        for run in runs:
            sub = g[g.sweep_rate.isin(run)]
            emax_err = float(sub.err_Emax.abs().max())
            w_err = float(sub.err_Omega_p.abs().max())
            what = []
            if emax_err > GOAL_EMAX_MAX:
                what.append(f"Emax error up to {100 * emax_err:.0f} %")
            if w_err > GOAL_OMEGA:
                what.append(f"Omega_p error up to {100 * w_err:.1f} %")
            ranges = {"direction": d,
                      "stiffness_ratio": _bounds(grid["stiffness_ratio"], eta),
                      "hysteresis": _bounds(grid["hysteresis"], th),
                      "zeta": _bounds(grid["zeta"], z),
                      "sweep_rate": [_bounds(grid["sweep_rate"], run[0])[0],
                                     _bounds(grid["sweep_rate"], run[-1])[1]]}
            msg = (f"formula outside its error goal here (run-{d}, eta ~ {eta:g}, Th ~ {th:g}, "
                   f"zeta ~ {z:g}, alpha-bar {run[0]:g}..{run[-1]:g}): " + ", ".join(what)
                   + " in the error map; trust the numerical result")
            regions.append({"ranges": ranges, "max_abs_err_Emax": emax_err,
                            "max_abs_err_Omega_p": w_err, "message": msg})
    return regions


def write_regions(regions, info):
    doc = {"generated_by": "benchmarks/runup_error_map.py", "goal": info, "regions": regions}
    atomic_write_text(ROOT / "designcalc" / "runup" / "formula_regions.json", json.dumps(doc, indent=1) + "\n")


def figures(df, out_dir):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for col, th in enumerate((0.05, 0.1)):
        for row, d in enumerate(("up", "down")):
            ax = axes[row, col]
            sel = df[(df.stiffness_ratio == 1.0) & (df.hysteresis == th) & (df.direction == d)]
            for z, mk in zip((0.01, 0.03, 0.1), ("o", "s", "^")):
                s = sel[sel.zeta == z].sort_values("sweep_rate")
                line, = ax.plot(s.sweep_rate, s.Emax_formula, "-", label=f"formula, zeta={z}")
                ax.plot(s.sweep_rate, s.Emax_slowflow, ":", color=line.get_color(),
                        label=f"nonlinear slow flow, zeta={z}")
                ax.plot(s.sweep_rate, s.Emax_num, mk, color=line.get_color(), mfc="none",
                        label=f"numerical, zeta={z}")
            ax.set_xscale("log")
            ax.set_title(f"run-{d}, Th = {th} (eta = 1, Tp = 0, gamma_a = 0.2)")
            ax.set_ylabel("Emax [-]")
            ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("sweep rate alpha-bar [-]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Emax vs sweep rate: this project's formula vs numerical ([RECON] model, Li 2015 Fig. 7 setting)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out_dir / "runup_fig7.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    etas = sorted(df.stiffness_ratio.unique())
    ths = sorted(df.hysteresis.unique())
    for row, d in enumerate(("up", "down")):
        sel = df[(df.direction == d) & (df.zeta == 0.03) & (df.sweep_rate == 2e-3)]
        E = np.array([[float(sel[(sel.stiffness_ratio == e) & (sel.hysteresis == h)].Emax_num.iloc[0])
                       for e in etas] for h in ths])
        err = np.array([[float(sel[(sel.stiffness_ratio == e) & (sel.hysteresis == h)].err_Emax.iloc[0])
                         for e in etas] for h in ths])
        for col, (Z, title, cmap) in enumerate(((E, "numerical Emax", "viridis"),
                                                 (100 * err, "formula error [%]", "coolwarm"))):
            ax = axes[row, col]
            im = ax.imshow(Z, origin="lower", aspect="auto", cmap=cmap,
                           vmin=None if col == 0 else -30, vmax=None if col == 0 else 30)
            ax.set_xticks(range(len(etas)), [f"{e:g}" for e in etas])
            ax.set_yticks(range(len(ths)), [f"{h:g}" for h in ths])
            ax.set_xlabel("eta [-]")
            ax.set_ylabel("Th [-]")
            ax.set_title(f"run-{d}: {title} (zeta = 0.03, alpha-bar = 2e-3)", fontsize=9)
            for i in range(len(ths)):
                for j in range(len(etas)):
                    ax.text(j, i, f"{Z[i, j]:.2f}" if col == 0 else f"{Z[i, j]:+.0f}", ha="center",
                            va="center", fontsize=8)
            fig.colorbar(im, ax=ax)
    fig.tight_layout()
    fig.savefig(out_dir / "runup_eta_th.png", dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="eta = 1 only (72 cases), no files written")
    args = ap.parse_args(argv)
    cases = design_grid()
    if args.quick:
        cases = [c for c in cases if c["stiffness_ratio"] == 1.0]
    t0 = time.perf_counter()
    df = error_map(cases, processes=args.processes)
    elapsed = time.perf_counter() - t0
    s = summary(df)
    print(f"{len(df)} cases in {elapsed:.1f} s on {args.processes} process(es)")
    for tag, label in (("", "closed-form formula"), ("_slowflow", "nonlinear slow flow")):
        print(f" {label}:")
        for key, st in s.items():
            print(f"  {key:16s} n = {st['n']:3d}: Emax |err| median {100 * st['median_abs_err_Emax' + tag]:.2f} %, "
                  f"max {100 * st['max_abs_err_Emax' + tag]:.1f} %; Omega_p |err| median "
                  f"{100 * st['median_abs_err_Omega_p' + tag]:.2f} %, max {100 * st['max_abs_err_Omega_p' + tag]:.1f} %")
        for d in ("up", "down"):
            for eta in sorted(df.stiffness_ratio.unique()):
                g = df[(df.direction == d) & (df.stiffness_ratio == eta)]
                eE, eW = g["err_Emax" + tag].abs(), g["err_Omega_p" + tag].abs()
                print(f"  run-{d:4s} eta = {eta:g}: Emax |err| median {100 * eE.median():.2f} %, "
                      f"max {100 * eE.max():.1f} %; Omega_p median {100 * eW.median():.2f} %, "
                      f"max {100 * eW.max():.1f} %")
    regions = failure_regions(df)
    inside = np.zeros(len(df), dtype=bool)
    print(f"  {len(regions)} failure regions (|err Emax| > {100 * GOAL_EMAX_MAX:.0f} % or |err Omega_p| > "
          f"{100 * GOAL_OMEGA:.0f} %)")
    if args.quick:
        return 0
    write_csv(ROOT / "docs" / "runup-error-map.csv", df)
    info = {"emax_median": 0.03, "emax_max": GOAL_EMAX_MAX, "omega_p_max": GOAL_OMEGA,
            "summary": s, "n_cases": int(len(df))}
    write_regions(regions, info)
    figures(df, ROOT / "docs" / "figures")
    del inside
    print("wrote docs/runup-error-map.csv, designcalc/runup/formula_regions.json, "
          "docs/figures/runup_fig7.png, docs/figures/runup_eta_th.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
