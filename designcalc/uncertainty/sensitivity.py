"""Sensitivity of a metric to each tolerance: Sobol' indices or rank correlations.

Plain numerical functions on arrays (no files, no cases): the uncertainty study calls them per
metric, the validation test on the Ishigami function through the same calls.

References
----------
Sobol', I. M. (1993). Sensitivity estimates for nonlinear mathematical models. Mathematical
Modelling and Computational Experiments 1, 407-414.

Saltelli, A., Annoni, P., Azzini, I., Campolongo, F., Ratto, M., Tarantola, S. (2010). Variance
based sensitivity analysis of model output. Design and estimator for the total sensitivity index.
Computer Physics Communications 181, 259-270.

Jansen, M. J. W. (1999). Analysis of variance designs for model output. Computer Physics
Communications 117, 35-43.

Herman, J., Usher, W. (2017). SALib: An open-source Python library for sensitivity analysis.
Journal of Open Source Software 2(9), 97.

Fieller, E. C., Hartley, H. O., Pearson, E. S. (1957). Tests for rank correlation coefficients. I.
Biometrika 44, 470-481.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

#: bootstrap resamples of the Sobol' confidence intervals: at most this many, and at most
#: BOOTSTRAP_CELLS / N (SALib holds an N x resamples index array)
BOOTSTRAP_RESAMPLES = 1000
BOOTSTRAP_CELLS = 10_000_000


def sobol_indices(y: np.ndarray, names: list[str], conf_level: float = 0.95, seed: int = 0) -> dict:
    """First-order and total Sobol' indices of one output with bootstrap confidence intervals.

    Parameters
    ----------
    y : array of shape (N·(D + 2),)
        The output at the rows of the Saltelli design in its order
        (:func:`designcalc.uncertainty.design.unit_design` with ``sensitivity="sobol"``), any
        unit; every value finite.
    names : list of str
        The D inputs, in the order of the design's columns.
    conf_level : float
        Confidence level of the intervals [-], in (0, 1).
    seed : int
        Seed of the bootstrap resampling [-].

    Returns
    -------
    dict
        ``{name: {"S1", "S1_conf", "ST", "ST_conf"}}`` [-]; ``*_conf`` is the half-width of the
        ``conf_level`` interval (``index ± conf``).

    Notes
    -----
    ``SALib.analyze.sobol.analyze`` (Herman & Usher 2017) without second-order terms. With the
    matrices A, B and AB_j (A with column j from B) and V the variance of the outputs of A and B:

    S1_j = mean(f(B) (f(AB_j) − f(A))) / V      (Saltelli et al. 2010, Table 2, (b))
    ST_j = mean((f(A) − f(AB_j))²) / (2 V)      (Jansen 1999; Saltelli et al. 2010, Table 2, (f))

    The intervals are ±z σ_boot with σ_boot the standard deviation of the estimate over bootstrap
    resamples of the N base points (at most :data:`BOOTSTRAP_RESAMPLES`) and z the normal
    quantile of ``conf_level``. Valid for square-integrable outputs of independent inputs; the
    estimators converge as N^-1/2 (faster on the scrambled Sobol' design for smooth outputs).
    """
    from SALib.analyze import sobol as analyze

    d = len(names)
    y = np.asarray(y, dtype=float)
    n = y.size // (d + 2)
    if y.size != n * (d + 2) or n < 2:
        raise ValueError(f"{y.size} outputs are not N*(D+2) rows of a Saltelli design with D = {d}")
    resamples = int(max(100, min(BOOTSTRAP_RESAMPLES, BOOTSTRAP_CELLS // n)))
    problem = {"num_vars": d, "names": list(names), "bounds": [[0.0, 1.0]] * d}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SALib's notes on N not being a power of 2 (refused upstream)
        res = analyze.analyze(problem, y, calc_second_order=False, num_resamples=resamples,
                              conf_level=conf_level, print_to_console=False, seed=seed)
    return {name: {"S1": float(res["S1"][j]), "S1_conf": float(res["S1_conf"][j]),
                   "ST": float(res["ST"][j]), "ST_conf": float(res["ST_conf"][j])}
            for j, name in enumerate(names)}


def rank_correlations(x: np.ndarray, y: np.ndarray, names: list[str], conf_level: float = 0.95) -> dict:
    """Spearman rank correlation of the output with each input, with a confidence interval.

    Parameters
    ----------
    x : array of shape (n, D)
        The inputs of the n samples (any units; only ranks count).
    y : array of shape (n,)
        The output of the n samples (finite values).
    names : list of str
        The D inputs.
    conf_level : float
        Confidence level of the interval [-].

    Returns
    -------
    dict
        ``{name: {"rho", "rho_low", "rho_high", "p_value"}}`` [-].

    Notes
    -----
    ρ is Pearson's correlation of the ranks (``scipy.stats.spearmanr``). Its interval is that of
    the Fisher transform z = atanh ρ with the standard error √(1.06 / (n − 3)) (Fieller, Hartley &
    Pearson 1957), valid for n > 10 and |ρ| < 0.9 roughly; it is printed for n ≥ 4. ρ measures a
    monotone dependence, not a share of variance: a tolerance with a non-monotone effect can have
    ρ ≈ 0 and still matter (use the Sobol' design to see it).
    """
    from scipy import stats

    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = y.size
    z = stats.norm.ppf(0.5 + conf_level / 2.0)
    out = {}
    for j, name in enumerate(names):
        if n < 4 or np.ptp(x[:, j]) == 0 or np.ptp(y) == 0:
            out[name] = {"rho": None, "rho_low": None, "rho_high": None, "p_value": None}
            continue
        rho, p = stats.spearmanr(x[:, j], y)
        rho = float(rho)
        half = z * math.sqrt(1.06 / (n - 3))
        r = min(max(rho, -1.0 + 1e-15), 1.0 - 1e-15)
        out[name] = {"rho": rho, "rho_low": min(rho, math.tanh(math.atanh(r) - half)),
                     "rho_high": max(rho, math.tanh(math.atanh(r) + half)), "p_value": float(p)}
    return out


def strength(entry: dict | None) -> float:
    """How strongly a metric depends on one tolerance, from its ``summary.json`` sensitivity entry:
    the total Sobol' index ST, else \|ρ\| of the rank correlation; -1 when there is none."""
    e = entry or {}
    if "ST" in e:
        return e["ST"] if e["ST"] is not None else -1.0
    return abs(e["rho"]) if e.get("rho") is not None else -1.0


def ranked_tolerances(summary: dict, metric: str) -> list[tuple[str, dict]]:
    """(path, sensitivity entry) of the tolerances of ``summary.json``, the one ``metric`` is most
    sensitive to first (:func:`strength`; the Saltelli design's ``rank_fallback`` when it has no
    Sobol' indices for the metric); [] when the metric has no sensitivity."""
    sens = summary.get("sensitivity", {})
    ind = sens.get("indices", {}).get(metric) or sens.get("rank_fallback", {}).get(metric)
    if not ind:
        return []
    paths = [t["path"] for t in summary["tolerances"]]
    return sorted(((p, ind.get(p) or {}) for p in paths), key=lambda pe: -strength(pe[1]))
