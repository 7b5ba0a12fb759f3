"""Bounded global least-squares search for objectives with discontinuities, and the covariance of
its optimum.

The metrics of a step response are discontinuous in the parameters: a regime time jumps by about
half a period when an impact appears or disappears, and a peak-to-peak value per period changes
slope when the top of a swing crosses a stage edge. Gradient-based least squares stalls on them,
so :func:`global_search` runs differential evolution (Storn & Price 1997; scipy's
``differential_evolution``, seeded, so that a seed gives the same answer on any executor) over the
unit cube of the free parameters and then polishes its best member with a bounded Nelder–Mead
simplex. The objective is evaluated through a ``mapper`` (``map``-like), so that a population is
evaluated in worker processes or on a dask cluster; results do not depend on the mapper.

:func:`covariance` turns a Jacobian of residuals in units of σ into standard errors and
correlations (linearised: cov = (JᵀJ)⁻¹); a direction the residuals do not see is reported as not
identifiable instead of a huge standard error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np


def from_unit(u: float, lower: float, upper: float, log: bool = False) -> float:
    """The value at unit-cube coordinate ``u`` ∈ [0, 1] (clipped) of the bounds [lower, upper],
    linear or logarithmic (then 0 < lower)."""
    u = min(max(float(u), 0.0), 1.0)
    if log:
        return math.exp(math.log(lower) + u * (math.log(upper) - math.log(lower)))
    return lower + u * (upper - lower)


def to_unit(value: float, lower: float, upper: float, log: bool = False) -> float:
    """The unit-cube coordinate of ``value`` (clipped into the bounds); the inverse of
    :func:`from_unit`."""
    v = min(max(float(value), lower), upper)
    if upper <= lower:
        return 0.0
    if log:
        return (math.log(v) - math.log(lower)) / (math.log(upper) - math.log(lower))
    return (v - lower) / (upper - lower)


@dataclass(frozen=True)
class Parameter:
    """One bounded parameter, the type shared by the diagnosis (a candidate mechanism's fitted
    parameters and the test's nuisances: :mod:`designcalc.diagnosis.mechanisms`), the fit (a
    ``[[free]]`` table of a target file: :mod:`designcalc.files.targets`) and the diagnosis from
    published metrics.

    Attributes
    ----------
    name : str
        JSON key (a mechanism's parameter) or the parameter path's text (a fit's free parameter).
    unit : str
        SI unit of the value (``"N·m"``, ``"-"``).
    lower, upper : float
        Bounds in SI, ``lower <= upper`` (``0 < lower`` with ``log``).
    value : float or None
        The nominal value [SI]: the one that reproduces the baseline (a mechanism) or the case's
        own value (a fit; None when the case leaves it at its default).
    grid : tuple of float
        Start values of a local search (the diagnosis' multi-start grid); () when none.
    log : bool
        The search works on log(value).
    prior_sd : float or None
        A Gaussian prior N(value, prior_sd²) [SI] (a nuisance known to a precision).
    ties : tuple
        Other places moved by the same change (a fit's ``also`` paths, :class:`designcalc.files.paths.ParameterPath`).
    path : ParameterPath or None
        Where the value lives in the case (a fit's free parameter); None for a mechanism's own.
    """

    name: str
    unit: str
    lower: float
    upper: float
    value: float | None
    grid: tuple[float, ...] = ()
    log: bool = False
    prior_sd: float | None = None
    ties: tuple = ()
    path: object = None

    @classmethod
    def of_path(cls, path, lower: float, upper: float, log: bool = False, ties=()) -> "Parameter":
        """The free parameter at a case's parameter path (its text, unit and the case's value)."""
        return cls(path.text, path.unit, float(lower), float(upper), path.value, log=bool(log),
                   ties=tuple(ties), path=path)

    @property
    def nominal(self) -> float:
        """The nominal value [SI] (the diagnosis' name for :attr:`value`)."""
        return self.value

    @property
    def text(self) -> str:
        """The parameter path's text (a fit's free parameter), else the name."""
        return self.path.text if self.path is not None else self.name

    @property
    def also(self) -> tuple:
        """The tied paths (the target file's ``also``): :attr:`ties`."""
        return self.ties

    def at(self, u: float) -> float:
        """The SI value at unit-cube coordinate ``u`` ∈ [0, 1] (:func:`from_unit`)."""
        return from_unit(u, self.lower, self.upper, self.log)

    def coordinate(self, value: float) -> float:
        """The unit-cube coordinate of an SI value, clipped into the bounds (:func:`to_unit`)."""
        return to_unit(value, self.lower, self.upper, self.log)


@dataclass(frozen=True)
class SearchResult:
    """The optimum of :func:`global_search`.

    Attributes
    ----------
    x : ndarray
        Unit-cube coordinates of the best point.
    fun : float
        Its objective.
    history : tuple of float
        Best objective after each generation of the global stage, then after the polish.
    n_evaluations : int
        Objective evaluations.
    converged : bool
        The global stage met its tolerance before the generation limit.
    message : str
        What stopped it.
    """

    x: np.ndarray
    fun: float
    history: tuple[float, ...]
    n_evaluations: int
    converged: bool
    message: str


def global_search(objective: Callable[[np.ndarray], float], n: int, seed: int, mapper: Callable = map,
                  population: int = 10, generations: int = 60, x0: Iterable[float] | None = None,
                  polish_evaluations: int | None = None,
                  progress: Callable[[int, float], None] | None = None) -> SearchResult:
    """Minimise ``objective(u)`` over u ∈ [0, 1]ⁿ.

    Parameters
    ----------
    objective : callable
        ``objective(u) -> float`` (picklable when ``mapper`` runs it in other processes); a
        non-finite value counts as 1e30.
    n : int
        Number of free parameters.
    seed : int
        Seed of the search (deterministic).
    mapper : callable
        ``mapper(f, points) -> values`` in order (``map``, a process pool's ``map``, a dask map).
    population : int
        Members per free parameter (scipy's ``popsize``).
    generations : int
        Maximum generations of the global stage.
    x0 : array, optional
        A start point placed in the initial population (e.g. the case's own values).
    polish_evaluations : int, optional
        Budget of the Nelder–Mead polish (default 60 n + 100; 0: no polish).
    progress : callable, optional
        ``progress(generation, best objective)`` after each generation (a progress bar).
    """
    from scipy.optimize import differential_evolution, minimize

    history: list[float] = []

    safe = _Finite(objective)

    def callback(intermediate_result):
        history.append(float(intermediate_result.fun))
        if progress is not None:
            progress(len(history), history[-1])

    start = None if x0 is None else np.clip(np.asarray(list(x0), dtype=float), 0.0, 1.0)
    res = differential_evolution(safe, [(0.0, 1.0)] * n, seed=seed, popsize=population, maxiter=generations,
                                 tol=1e-8, atol=1e-10, polish=False, updating="deferred", workers=mapper,
                                 x0=start, init="latinhypercube", callback=callback)
    x, fun, nfev = np.asarray(res.x, dtype=float), float(res.fun), int(res.nfev)
    budget = 60 * n + 100 if polish_evaluations is None else int(polish_evaluations)
    if budget > 0:
        step = 0.02
        simplex = [x] + [np.clip(x + step * np.eye(n)[k] * (1 if x[k] < 0.5 else -1), 0, 1) for k in range(n)]
        local = minimize(safe, x, method="Nelder-Mead", bounds=[(0.0, 1.0)] * n,
                         options=dict(maxfev=budget, xatol=1e-5, fatol=1e-9, initial_simplex=np.array(simplex)))
        nfev += int(local.nfev)
        if float(local.fun) < fun:
            x, fun = np.clip(np.asarray(local.x, dtype=float), 0, 1), float(local.fun)
        history.append(fun)
    converged = bool(res.success)
    return SearchResult(x, fun, tuple(history), nfev, converged, str(res.message))


@dataclass(frozen=True)
class _Finite:
    """The objective at u clipped to the unit cube, 1e30 where it is not finite (picklable)."""

    objective: Callable

    def __call__(self, u) -> float:
        value = float(self.objective(np.clip(u, 0.0, 1.0)))
        return value if np.isfinite(value) else 1e30


def jacobian(residuals: Callable[[np.ndarray], np.ndarray], x: np.ndarray, steps: np.ndarray,
             lower: np.ndarray, upper: np.ndarray, mapper: Callable = map) -> np.ndarray:
    """Central-difference Jacobian of ``residuals`` at ``x`` (one-sided at a bound), steps per
    coordinate; the 2n evaluations go through ``mapper``."""
    x = np.asarray(x, dtype=float)
    points, spans = [], []
    for k in range(len(x)):
        h = float(steps[k])
        a, b = max(x[k] - h, lower[k]), min(x[k] + h, upper[k])
        lo, hi = x.copy(), x.copy()
        lo[k], hi[k] = a, b
        points += [lo, hi]
        spans.append(b - a)
    values = [np.asarray(r, dtype=float) for r in mapper(residuals, points)]
    cols = [(values[2 * k + 1] - values[2 * k]) / spans[k] if spans[k] > 0 else np.zeros_like(values[0])
            for k in range(len(x))]
    return np.column_stack(cols) if cols else np.zeros((0, 0))


@dataclass(frozen=True)
class Covariance:
    """Linearised covariance of fitted parameters (residuals in units of σ): cov = (JᵀJ)⁻¹.

    Attributes
    ----------
    stderr : ndarray
        Standard errors (NaN where not identifiable).
    correlation : ndarray
        Correlation matrix (NaN rows and columns where not identifiable).
    identifiable : ndarray of bool
        False for a parameter the residuals do not determine (a singular direction of JᵀJ
        carries it, relative singular value below 1e-8, or its column of J is zero).
    """

    stderr: np.ndarray
    correlation: np.ndarray
    identifiable: np.ndarray


def covariance(jac: np.ndarray) -> Covariance:
    """:class:`Covariance` from a Jacobian of σ-normalised residuals (rows: residuals, columns:
    parameters)."""
    jac = np.atleast_2d(np.asarray(jac, dtype=float))
    n = jac.shape[1]
    if jac.size == 0 or not np.all(np.isfinite(jac)):
        bad = np.full(n, np.nan)
        return Covariance(bad, np.full((n, n), np.nan), np.zeros(n, dtype=bool))
    u, s, vt = np.linalg.svd(jac, full_matrices=False)
    cutoff = 1e-8 * (s[0] if len(s) and s[0] > 0 else 1.0)
    keep = s > cutoff
    null = vt[~keep] if np.any(~keep) else np.zeros((0, n))
    identifiable = np.ones(n, dtype=bool)
    if len(s) < n:
        null = np.vstack([null, _null_complement(vt, n)])
    if null.size:
        identifiable &= ~np.any(np.abs(null) > 1e-6, axis=0)
    identifiable &= np.any(jac != 0, axis=0)
    inv = (vt[keep].T / s[keep] ** 2) @ vt[keep]
    stderr = np.sqrt(np.clip(np.diag(inv), 0, None))
    stderr[~identifiable] = np.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = inv / np.outer(stderr, stderr)
    corr[~identifiable, :] = np.nan
    corr[:, ~identifiable] = np.nan
    np.fill_diagonal(corr, np.where(identifiable, 1.0, np.nan))
    return Covariance(stderr, corr, identifiable)


def _null_complement(vt: np.ndarray, n: int) -> np.ndarray:
    """Orthonormal rows spanning the complement of the row space of ``vt`` (fewer residuals
    than parameters)."""
    q, _ = np.linalg.qr(np.vstack([vt, np.eye(n)]).T)
    return q[:, vt.shape[0]:n].T
