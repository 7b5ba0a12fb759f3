"""Error map of this project's Emax/Ωp formula against numerical integration.

:func:`design_grid` is the design grid of the formula's error goal (η ∈ [0.1, 1], Th ∈ [0, 0.1] with γa = 0.2,
ᾱ ∈ [1e-4, 3e-2], ζ ∈ [0.01, 0.1], run-up and run-down; Fig. 7 setting γm = ηφ, φ = 1, Tp = 0);
:func:`evaluate_case` integrates one case (fast RK4 integrator, envelope, Emax, Ωp) and applies
:func:`designcalc.runup.formula.formula`; :func:`error_map` runs a grid (optionally on several
processes) and returns a DataFrame.  ``benchmarks/runup_error_map.py`` is the command-line front
end that writes the CSV and the failure regions.
"""

from __future__ import annotations

import itertools
import math
from concurrent.futures import ProcessPoolExecutor

import pandas as pd

from .averaged import averaged_estimate
from .formula import formula
from .model import RunupParams
from .simulate import run_runup

#: Frequency window of the map: wide enough that Emax is away from the record edges for
#: η = 0.1 (small-amplitude resonance 0.48) up to η = 1 at ᾱ = 0.03.
WINDOW = (0.1, 2.0)

DEFAULT_GRID = {
    "stiffness_ratio": (0.1, 0.4, 0.7, 1.0),
    "hysteresis": (0.0, 0.05, 0.1),
    "sweep_rate": (1e-4, 4e-4, 2e-3, 8e-3, 3e-2),
    "zeta": (0.01, 0.03, 0.1),
    "direction": ("up", "down"),
}


def design_grid(grid: dict | None = None) -> list[dict]:
    """The list of cases (dicts of RunupParams fields) of ``grid`` (default :data:`DEFAULT_GRID`,
    4 × 3 × 5 × 3 × 2 = 360 cases)."""
    g = DEFAULT_GRID if grid is None else grid
    keys = list(g)
    return [dict(zip(keys, vals)) for vals in itertools.product(*(g[k] for k in keys))]


def case_params(case: dict, transition: float = 1.0, alternating_torque: float = 0.2,
                window: tuple[float, float] = WINDOW) -> RunupParams:
    """RunupParams of a grid point (γm = ηφ, Tp = 0)."""
    lo, hi = window
    up = case["direction"] == "up"
    return RunupParams(zeta=case["zeta"], stiffness_ratio=case["stiffness_ratio"],
                       transition=transition, preload=0.0, hysteresis=case["hysteresis"],
                       mean_torque=case["stiffness_ratio"] * transition,
                       alternating_torque=alternating_torque, sweep_rate=case["sweep_rate"],
                       direction=case["direction"], start_frequency=lo if up else hi,
                       end_frequency=hi if up else lo)


def evaluate_case(case: dict, steps_per_period: int = 48) -> dict:
    """Numerical and formula Emax/Ωp of one grid point, with relative errors.

    ``steps_per_period`` = 48 gives Emax to ≈ 1e-5 (RK4 error h⁵/(144ζ), module
    :mod:`designcalc.runup.rk4`), far below the formula errors mapped.
    """
    p = case_params(case)
    r = run_runup(p, steps_per_period=steps_per_period, record_events=False)
    f = formula(p)
    a = averaged_estimate(p)
    row = dict(case)
    row.update({
        "Emax_num": r.Emax, "Omega_p_num": r.Omega_p, "edge_warning": bool(r.peak.in_edge),
        "Emax_formula": f.Emax, "Omega_p_formula": f.Omega_p, "omega_e": f.omega_e,
        "x": f.x, "friction_force": f.friction_force,
        "err_Emax": f.Emax / r.Emax - 1.0, "err_Omega_p": f.Omega_p / r.Omega_p - 1.0,
        "Emax_slowflow": a.Emax, "Omega_p_slowflow": a.Omega_p,
        "err_Emax_slowflow": a.Emax / r.Emax - 1.0, "err_Omega_p_slowflow": a.Omega_p / r.Omega_p - 1.0,
        "n_events": r.n_events,
    })
    return row


def error_map(cases: list[dict] | None = None, processes: int = 1) -> pd.DataFrame:
    """Evaluate the cases (default: the full design grid) on ``processes`` processes."""
    cases = design_grid() if cases is None else cases
    # longest cases first for a balanced pool
    order = sorted(range(len(cases)), key=lambda i: cases[i]["sweep_rate"])
    if processes > 1:
        with ProcessPoolExecutor(max_workers=processes) as ex:
            rows = list(ex.map(evaluate_case, [cases[i] for i in order], chunksize=4))
    else:
        rows = [evaluate_case(cases[i]) for i in order]
    out = [None] * len(cases)
    for i, row in zip(order, rows):
        out[i] = row
    return pd.DataFrame(out)


def summary(df: pd.DataFrame) -> dict:
    """Median and maximum |error| of Emax and Ωp of the closed-form formula and of the nonlinear
    slow flow (all cases and without edge warnings)."""
    ok = df[~df["edge_warning"]]

    def stats(d):
        out = {"n": int(len(d))}
        for tag, suffix in (("", ""), ("_slowflow", "_slowflow")):
            for q in ("Emax", "Omega_p"):
                col = d[f"err_{q}{suffix}"].abs()
                out[f"median_abs_err_{q}{tag}"] = float(col.median()) if len(d) else math.nan
                out[f"max_abs_err_{q}{tag}"] = float(col.max()) if len(d) else math.nan
        return out

    return {"all": stats(df), "no_edge_warning": stats(ok)}
