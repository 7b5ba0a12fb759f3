"""Krak 2016, Tables 2-3: which per-assembly parameter explains the spread between assemblies?

Joint fit of the three assemblies ASM1-3 of the dual-clutch-damper rig (theta_bar_o ~ 26) with
SHARED damper parameters and, per hypothesis, one or two PER-ASSEMBLY parameters:

  H0  no per-assembly parameter (one model for all three assemblies)
  H1  friction.coulomb_torque per assembly (shaft-alignment friction)
  H2  excitation.ramp_time per assembly (actuation: release duration)
  H3  both

Objective: sum over assemblies and metrics of ((model - measured) / sigma_floor)^2 with
sigma_floor = max(sigma, 3 % of the value) for P-P and max(sigma, 3 % of the value, 0.1) for the
transition times (a sigma of 4 sets is not a reliable model-error scale). The hypotheses are
compared by chi^2 and BIC = chi^2 + k ln n (n = 24 targets).

The base case is cases/krak2016-dual.toml, a reconstruction (the paper prints no parameters):
every conclusion is conditional on it. theta_o is held at 13 deg (theta_bar_o = 26) in every
variant: T_o is re-set to T_K(13 deg) + H(13 deg) + T_c.

Usage:  python scripts/krak2016_assemblies.py [--quick] [--out PATH]
Deterministic (fixed seeds); single process (one CPU core).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from designcalc.app import case_from_document, load_case, run
from designcalc.files.paths import resolve, set_value
from designcalc.app.targets import metric_value
from designcalc.optimize import covariance, global_search, jacobian

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "krak2016-dual.toml"
OUT = ROOT / "benchmarks" / "results" / "krak2016_assemblies.json"
DEG = math.pi / 180.0
THETA_O = 13.0 * DEG  # theta_bar_o = 26 clearance angles of 0.5 deg
SEED = 20160526

ASSEMBLIES = ("ASM1", "ASM2", "ASM3")
# Krak 2016, Table 2: P-P of normalized acceleration per period 1..6 (mu, sigma of 4 sets)
PP_MU = np.array([[2230, 991, 812, 875, 690, 464],
                  [2040, 986, 741, 678, 578, 490],
                  [2070, 943, 867, 656, 514, 428]], float)
PP_SD = np.array([[91, 9, 59, 9, 43, 19],
                  [113, 27, 48, 37, 20, 28],
                  [39, 35, 11, 14, 21, 13]], float)
# Krak 2016, Table 3: t_bar(DS->SS), t_bar(SS->NI); theta_bar_o - theta_bar_f (tolerance +-0.4)
T_MU = np.array([[1.61, 13.8], [0.76, 11.1], [0.78, 10.3]])
T_SD = np.array([[0.98, 0.06], [0.01, 0.18], [0.01, 0.43]])
DTHETA_MU = np.array([11.9, 11.8, 11.7])
PP_FLOOR = np.maximum(PP_SD, 0.03 * PP_MU)
T_FLOOR = np.maximum(np.maximum(T_SD, 0.03 * T_MU), 0.1)
N_TARGETS = 3 * (6 + 2)
MISSING = 100.0  # residual [sigma] of a metric the model does not produce (fewer than 6 periods)

# Shared parameters: name -> (paths written with the same value, lower, upper, unit for display).
# Values per damper (the case doubles torques and hysteresis with elastic/hysteresis_scale = 2).
SHARED = {
    "h_main": (["damper.hysteresis[4].torque", "damper.hysteresis[5].torque"], 2.0, 250.0, "N*m"),
    "h_coast": (["damper.hysteresis[0].torque", "damper.hysteresis[1].torque"], 2.0, 200.0, "N*m"),
    "zeta": (["damping.zeta"], 0.003, 0.08, "-"),
    "T_f": (["excitation.final_torque"], 20.0, 900.0, "N*m"),
    "coast_edge": (["damper.elastic[2].angle", "damper.hysteresis[1].angle", "damper.hysteresis[2].angle"],
                   -6.0 * DEG, -1.0 * DEG, "rad"),
    "coast_T": (["damper.elastic[0].torque"], -3000.0, -300.0, "N*m"),
    "preload": (["damper.elastic[5].torque"], 300.0, 1400.0, "N*m"),
}
SHARED_DOC = {
    "h_main": "main-spring hysteresis H on stage III (per damper)",
    "h_coast": "coast-stage hysteresis H (per damper)",
    "zeta": "viscous damping ratio",
    "T_f": "final (arm) torque T_f",
    "coast_edge": "coast-side clearance edge theta_0- (coast contact angle)",
    "coast_T": "elastic torque at the coast stopper point (-9.7 deg, per damper): coast stiffness",
    "preload": "stage-II preload top torque at 8 deg (per damper; jump from 300 N*m)",
}
PER = {
    "T_c": (["friction.coulomb_torque"], 0.0, 60.0, "N*m"),
    "t_e": (["excitation.ramp_time"], 0.0, 0.040, "s"),
}
PER_DOC = {"T_c": "extra constant dry friction (alignment friction)", "t_e": "release ramp duration (actuation)"}
HYPOTHESES = {"H0": [], "H1": ["T_c"], "H2": ["t_e"], "H3": ["T_c", "t_e"]}
HYP_DOC = {"H0": "no per-assembly parameter", "H1": "friction.coulomb_torque per assembly",
           "H2": "excitation.ramp_time per assembly", "H3": "coulomb_torque and ramp_time per assembly"}

BASE = load_case(CASE)
PATHS = {p: resolve(BASE, p) for spec in list(SHARED.values()) + list(PER.values()) for p in spec[0]}
PATHS["excitation.initial_torque"] = resolve(BASE, "excitation.initial_torque")
DEFAULTS = {n: float(PATHS[spec[0][0]].value) for n, spec in {**SHARED, **PER}.items()}


# ---------------------------------------------------------------------------------------------
# model evaluation
def build(values: dict) -> dict:
    """Case document with the given parameter values [SI] and T_o re-set for theta_o = 13 deg."""
    doc = BASE.document
    for name, val in values.items():
        spec = SHARED.get(name) or PER[name]
        for p in spec[0]:
            doc = set_value(doc, PATHS[p], float(val))
    damper = case_from_document(doc).model.damper
    t_c = float(values.get("T_c", DEFAULTS["T_c"]))
    t_o = float(damper.elastic_torque(THETA_O) + damper.hysteresis(THETA_O)) + t_c  # loading branch
    return set_value(doc, PATHS["excitation.initial_torque"], t_o)


def metrics(values: dict) -> dict | None:
    try:
        return run(case_from_document(build(values))).metrics
    except Exception:  # an invalid point (e.g. a non-monotone curve): counted as missing
        return None


def regime_times(m: dict) -> tuple[float, float]:
    """(t_DS->SS, t_SS->NI) from the regime spans: 0 when a regime is absent, the record end when
    it lasts to the end (censored)."""
    reg = {r["regime"]: r for r in m["regimes"]}
    ds = reg["DS"]["t_end"] if "DS" in reg else 0.0
    ss = reg["SS"]["t_end"] if "SS" in reg else ds
    return float(ds), float(ss)


def summary(m: dict | None) -> dict:
    if m is None:
        return {"valid": False}
    pp = [metric_value(m, "p2p_alpha_norm", k) for k in range(1, 7)]
    ds, ss = regime_times(m)
    return {"valid": True, "p2p": pp, "t_ds_ss": ds, "t_ss_ni": ss,
            "theta_bar_o": float(m["theta_bar_initial"]),
            "dtheta_bar": float(m["theta_bar_initial"] - m["theta_bar_final"]),
            "impact_sides": list(m["impact_sides"])}


def residuals_of(s: dict, a: int) -> np.ndarray:
    if not s["valid"]:
        return np.full(8, MISSING)
    r = [MISSING if v is None else (v - PP_MU[a, k]) / PP_FLOOR[a, k] for k, v in enumerate(s["p2p"])]
    r += [(s["t_ds_ss"] - T_MU[a, 0]) / T_FLOOR[a, 0], (s["t_ss_ni"] - T_MU[a, 1]) / T_FLOOR[a, 1]]
    return np.array(r)


class Problem:
    """Unit-cube parametrisation of one hypothesis: shared values, then per-assembly blocks."""

    def __init__(self, per: list[str]):
        self.per = per
        self.names = list(SHARED) + [f"{p}[{asm}]" for asm in ASSEMBLIES for p in per]
        specs = [SHARED[n] for n in SHARED] + [PER[p] for _ in ASSEMBLIES for p in per]
        self.lo = np.array([s[1] for s in specs])
        self.hi = np.array([s[2] for s in specs])
        self.n = len(self.names)
        self.evaluations = 0

    def physical(self, u):
        return self.lo + np.clip(u, 0, 1) * (self.hi - self.lo)

    def unit(self, x):
        return (np.asarray(x, float) - self.lo) / (self.hi - self.lo)

    def assembly_values(self, x, a: int) -> dict:
        x = np.asarray(x, float)
        vals = dict(zip(SHARED, x[:len(SHARED)]))
        k = len(self.per)
        for j, p in enumerate(self.per):
            vals[p] = x[len(SHARED) + a * k + j]
        return vals

    def summaries(self, x) -> list[dict]:
        if not self.per:  # one model for all assemblies
            s = summary(metrics(self.assembly_values(x, 0)))
            self.evaluations += 1
            return [s, s, s]
        self.evaluations += 3
        return [summary(metrics(self.assembly_values(x, a))) for a in range(3)]

    def residuals_x(self, x) -> np.ndarray:
        return np.concatenate([residuals_of(s, a) for a, s in enumerate(self.summaries(x))])

    def objective(self, u) -> float:
        return float(np.sum(self.residuals_x(self.physical(u)) ** 2))


# ---------------------------------------------------------------------------------------------
def profile_seed(per: list[str], shared0, a: int, quick: bool) -> list[float]:
    """Start values of assembly a's per-assembly parameters: the best point of a grid over them
    with the shared values held at shared0 (the per-assembly chi^2 separates when the shared
    values are fixed). Gives the search a start on the far side of a regime edge."""
    if not per:
        return []
    m = (13 if quick else 25) if len(per) == 1 else (5 if quick else 9)
    grids = [np.unique(np.append(np.linspace(PER[p][1], PER[p][2], m), DEFAULTS[p])) for p in per]
    best, best_chi2 = [DEFAULTS[p] for p in per], np.inf
    base_vals = dict(zip(SHARED, shared0))
    for point in np.array(np.meshgrid(*grids, indexing="ij")).reshape(len(per), -1).T:
        vals = {**base_vals, **dict(zip(per, point))}
        c = float(np.sum(residuals_of(summary(metrics(vals)), a) ** 2))
        if c < best_chi2:
            best, best_chi2 = [float(v) for v in point], c
    return best


def fit(hyp: str, quick: bool, x0_shared=None, x0_per=None, log=print) -> dict:
    """Joint fit of one hypothesis. The start point (placed in the initial population) is
    x0_shared with x0_per (per-assembly blocks) or, without x0_per, the profile seed: a nested
    hypothesis started from the optimum of the one it contains cannot end worse than it."""
    prob = Problem(HYPOTHESES[hyp])
    shared0 = np.asarray(x0_shared if x0_shared is not None else [DEFAULTS[n] for n in SHARED], float)
    if x0_per is None:
        x0_per = [profile_seed(prob.per, shared0, a, quick) for a in range(3)]
    x0 = np.concatenate([shared0] + [list(b) for b in x0_per])
    pop, gens = (4, 8) if quick else (8, 40)
    polish = (20 * prob.n + 40) if quick else (50 * prob.n + 100)
    t0 = time.time()
    res = global_search(prob.objective, prob.n, seed=SEED + int(hyp[1]), population=pop, generations=gens,
                        x0=np.clip(prob.unit(x0), 0, 1), polish_evaluations=polish)
    x = prob.physical(res.x)
    chi2 = float(res.fun)
    k = prob.n
    sums = prob.summaries(x)
    # linearised standard errors: central differences, step 1 % of each range
    steps = 0.01 * (prob.hi - prob.lo)
    jac = jacobian(prob.residuals_x, x, steps, prob.lo, prob.hi)
    cov = covariance(jac)
    out = {
        "hypothesis": hyp, "description": HYP_DOC[hyp], "per_assembly": prob.per,
        "chi2": chi2, "k": k, "n": N_TARGETS, "bic": chi2 + k * math.log(N_TARGETS),
        "chi2_per_assembly": [float(np.sum(residuals_of(s, a) ** 2)) for a, s in enumerate(sums)],
        "parameters": {nm: {"value": float(v), "stderr": (None if not np.isfinite(se) else float(se)),
                            "identifiable": bool(idf), "lower": float(l), "upper": float(h),
                            "at_bound": bool(min(v - l, h - v) < 0.005 * (h - l))}
                       for nm, v, se, idf, l, h in zip(prob.names, x, cov.stderr, cov.identifiable, prob.lo, prob.hi)},
        "correlation": np.where(np.isfinite(cov.correlation), cov.correlation, 0.0).round(3).tolist(),
        "model": {asm: sums[a] for a, asm in enumerate(ASSEMBLIES)},
        "residuals": {asm: residuals_of(sums[a], a).round(3).tolist() for a, asm in enumerate(ASSEMBLIES)},
        "search": {"population": pop, "generations": gens, "n_evaluations": int(res.n_evaluations),
                   "converged": bool(res.converged), "history": [float(h) for h in res.history],
                   "seconds": time.time() - t0},
        "x": x.tolist(),
    }
    out["spread"] = spread(sums)
    log(f"{hyp}: chi2 = {chi2:8.2f}  k = {k:2d}  BIC = {out['bic']:8.2f}  "
        f"({res.n_evaluations} evaluations, {time.time() - t0:.0f} s)")
    return out


def spread(sums: list[dict]) -> dict:
    """How much of the between-assembly spread of each transition time the model reproduces:
    range, and R^2 of the assembly deviations from the three-assembly mean."""
    out = {}
    for j, key in enumerate(("t_ds_ss", "t_ss_ni")):
        y = T_MU[:, j]
        m = np.array([s[key] if s["valid"] else np.nan for s in sums])
        dy, dm = y - y.mean(), m - m.mean()
        ss = float(np.sum(dy ** 2))
        out[key] = {"measured": y.tolist(), "model": m.tolist(), "measured_range": float(np.ptp(y)),
                    "model_range": float(np.ptp(m)),
                    "r2_deviations": float(1 - np.sum((dm - dy) ** 2) / ss) if ss > 0 else None}
    return out


def edge_check(prob: Problem, x, a: int, quick: bool) -> dict:
    """Perturb each parameter of assembly a by +-5 % (of its value; of 5 % of the range at 0) and
    record the regime times: does a fitted point sit next to a discontinuity (an impact appearing
    or disappearing)? Also scan each per-assembly parameter over its range."""
    vals = prob.assembly_values(x, a)
    s0 = summary(metrics(vals))
    rows = []
    for name, v in vals.items():
        spec = SHARED.get(name) or PER[name]
        for sign in (-1, 1):
            dv = 0.05 * abs(v) if v != 0 else 0.05 * (spec[2] - spec[1])
            w = dict(vals)
            w[name] = float(np.clip(v + sign * dv, spec[1], spec[2])) if name in PER else v + sign * dv
            s = summary(metrics(w))
            if not s["valid"]:
                rows.append({"parameter": name, "change": sign * 0.05, "valid": False})
                continue
            rows.append({"parameter": name, "change": sign * 0.05, "value": w[name], "t_ds_ss": s["t_ds_ss"],
                         "t_ss_ni": s["t_ss_ni"], "n_coast_impacts": s["impact_sides"].count("coast"),
                         "chi2_assembly": float(np.sum(residuals_of(s, a) ** 2))})
    scans = {}
    for name in PER:
        lo, hi = PER[name][1], PER[name][2]
        grid = np.linspace(lo, hi, 9 if quick else 25)
        scan = []
        for g in grid:
            w = dict(vals)
            w[name] = float(g)
            s = summary(metrics(w))
            if s["valid"]:
                scan.append({"value": float(g), "t_ds_ss": s["t_ds_ss"], "t_ss_ni": s["t_ss_ni"],
                             "n_coast_impacts": s["impact_sides"].count("coast"), "p2p_1": s["p2p"][0]})
        scans[name] = scan
    jumps = [r for r in rows if r.get("valid", True) and abs(r["t_ds_ss"] - s0["t_ds_ss"]) > 0.25]
    return {"assembly": ASSEMBLIES[a], "t_ds_ss": s0["t_ds_ss"], "t_ss_ni": s0["t_ss_ni"],
            "n_coast_impacts": s0["impact_sides"].count("coast"), "perturbations": rows,
            "ds_ss_jumps_within_5pct": [f"{r['parameter']} {r['change']:+.0%}: {r['t_ds_ss']:.2f}" for r in jumps],
            "scans": scans}


# ---------------------------------------------------------------------------------------------
def fmt_row(label, vals, fmt="{:7.0f}"):
    return f"{label:<14}" + "".join(fmt.format(v) if v is not None else "      -" for v in vals)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small search budget (<= ~3 min)")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    t_start = time.time()
    print(f"Krak 2016 Tables 2-3, joint fit of ASM1-3 ({'quick' if args.quick else 'full'} budget)")

    # 0. the shipped case vs the tables
    shipped = summary(run(BASE).metrics)
    print("\nShipped case cases/krak2016-dual.toml vs measured (P-P periods 1-6, t DS->SS, t SS->NI):")
    print(fmt_row("shipped", shipped["p2p"]) + f"  {shipped['t_ds_ss']:6.2f} {shipped['t_ss_ni']:6.2f}"
          f"   theta_o={shipped['theta_bar_o']:.1f} dtheta={shipped['dtheta_bar']:.1f}")
    for a, asm in enumerate(ASSEMBLIES):
        print(fmt_row(asm, PP_MU[a]) + f"  {T_MU[a, 0]:6.2f} {T_MU[a, 1]:6.2f}   dtheta={DTHETA_MU[a]:.1f}")
    chi2_shipped = float(sum(np.sum(residuals_of(shipped, a) ** 2) for a in range(3)))
    print(f"chi2 of the shipped case: {chi2_shipped:.1f} (n = {N_TARGETS})")

    # 1. fits
    print("\nFits (chi2 = sum of squared sigma_floor-normalised residuals; BIC = chi2 + k ln n):")
    results = {}
    results["H0"] = fit("H0", args.quick)
    shared0 = results["H0"]["x"][:len(SHARED)]
    for hyp in ("H1", "H2"):
        results[hyp] = fit(hyp, args.quick, x0_shared=shared0)
    # H3 contains H1 and H2: start it from the better of the two (the other parameter at its
    # H0 value), so that its chi^2 cannot exceed theirs
    nested = min(("H1", "H2"), key=lambda h: results[h]["chi2"])
    xn = results[nested]["x"]
    per3 = []
    for a in range(3):
        block = {"T_c": DEFAULTS["T_c"], "t_e": DEFAULTS["t_e"]}
        block[HYPOTHESES[nested][0]] = xn[len(SHARED) + a]
        per3.append([block[p] for p in HYPOTHESES["H3"]])
    results["H3"] = fit("H3", args.quick, x0_shared=xn[:len(SHARED)], x0_per=per3)
    results["H3"]["started_from"] = nested

    # 2. the preferred hypothesis, its values, and the edge check on ASM1
    best = min(results, key=lambda h: results[h]["bic"])
    bic0 = min(r["bic"] for r in results.values())
    for h, r in results.items():
        r["delta_bic"] = r["bic"] - bic0
    print("\n" + f"{'hyp':<4}{'chi2':>9}{'k':>4}{'BIC':>9}{'dBIC':>8}   chi2 per ASM           "
          "model t(DS->SS)          model t(SS->NI)")
    for h, r in results.items():
        cpa = " ".join(f"{c:6.1f}" for c in r["chi2_per_assembly"])
        ds = " ".join(f"{r['model'][asm]['t_ds_ss']:5.2f}" for asm in ASSEMBLIES)
        ss = " ".join(f"{r['model'][asm]['t_ss_ni']:5.2f}" for asm in ASSEMBLIES)
        print(f"{h:<4}{r['chi2']:9.1f}{r['k']:4d}{r['bic']:9.1f}{r['delta_bic']:8.1f}   {cpa}   {ds}   {ss}")
    print(f"measured{'':49}{' '.join(f'{v:5.2f}' for v in T_MU[:, 0])}   {' '.join(f'{v:5.2f}' for v in T_MU[:, 1])}")
    print(f"\nPreferred by BIC: {best} ({HYP_DOC[best]})")

    for h in results:
        r = results[h]
        print(f"\n{h} parameters (value +- linearised stderr):")
        for nm, p in r["parameters"].items():
            unit = (SHARED.get(nm) or PER[nm.split("[")[0]])[3]
            scale, u = (1 / DEG, "deg") if unit == "rad" else ((1e3, "ms") if unit == "s" else (1.0, unit))
            se = "n/a" if p["stderr"] is None else f"{p['stderr'] * scale:.3g}"
            flag = "  (at bound)" if p["at_bound"] else ""
            print(f"  {nm:<14} {p['value'] * scale:10.4g} +- {se:<9} {u}{flag}")
        print("  model vs measured:")
        for a, asm in enumerate(ASSEMBLIES):
            s = r["model"][asm]
            print("  " + fmt_row(asm + " model", s["p2p"]) + f"  {s['t_ds_ss']:6.2f} {s['t_ss_ni']:6.2f}"
                  f"  dtheta={s['dtheta_bar']:.1f}")
        sp = r["spread"]
        print(f"  spread: t(DS->SS) model range {sp['t_ds_ss']['model_range']:.2f} vs measured "
              f"{sp['t_ds_ss']['measured_range']:.2f} (R2 of deviations {sp['t_ds_ss']['r2_deviations']:.2f}); "
              f"t(SS->NI) model range {sp['t_ss_ni']['model_range']:.2f} vs measured "
              f"{sp['t_ss_ni']['measured_range']:.2f} (R2 {sp['t_ss_ni']['r2_deviations']:.2f})")

    edge_hyp = best if best != "H0" else "H3"
    prob = Problem(HYPOTHESES[edge_hyp])
    edge = edge_check(prob, np.array(results[edge_hyp]["x"]), 0, args.quick)
    edge["hypothesis"] = edge_hyp
    print(f"\nEdge check, ASM1 under {edge_hyp}: t(DS->SS) = {edge['t_ds_ss']:.2f} "
          f"({edge['n_coast_impacts']} coast impacts); t(DS->SS) jumps > 0.25 within +-5 %: "
          f"{edge['ds_ss_jumps_within_5pct'] or 'none'}")
    for name, scan in edge["scans"].items():
        print(f"  scan {name} (ASM1 values otherwise): " + ", ".join(
            f"{s['value'] * (1e3 if name == 't_e' else 1):.3g}->{s['t_ds_ss']:.2f}" for s in scan))

    doc = {
        "description": "Krak 2016 Tables 2-3: joint fit of ASM1-3, shared damper parameters, per-assembly "
                       "hypotheses (scripts/krak2016_assemblies.py)",
        "case": str(CASE.relative_to(ROOT)), "budget": "quick" if args.quick else "full", "seed": SEED,
        "sigma_floor": "P-P: max(sigma, 3 % of value); times: max(sigma, 3 % of value, 0.1)",
        "targets": {"p2p_mu": PP_MU.tolist(), "p2p_sigma": PP_SD.tolist(), "p2p_floor": PP_FLOOR.tolist(),
                    "t_mu": T_MU.tolist(), "t_sigma": T_SD.tolist(), "t_floor": T_FLOOR.tolist(),
                    "dtheta_bar_mu (not fitted)": DTHETA_MU.tolist()},
        "shared_parameters": {n: {"paths": s[0], "lower": s[1], "upper": s[2], "unit": s[3], "meaning": SHARED_DOC[n],
                                  "shipped": DEFAULTS[n]} for n, s in SHARED.items()},
        "per_assembly_parameters": {n: {"paths": s[0], "lower": s[1], "upper": s[2], "unit": s[3],
                                        "meaning": PER_DOC[n], "shipped": DEFAULTS[n]} for n, s in PER.items()},
        "shipped_case": {"summary": shipped, "chi2": chi2_shipped},
        "hypotheses": results, "preferred": best, "edge_check": edge,
        "run_seconds": time.time() - t_start,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=1, default=float))
    tmp.replace(args.out)
    print(f"\nwrote {args.out} ({time.time() - t_start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
