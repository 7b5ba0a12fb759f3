"""The regime map of an uncertainty study: the DS, SS and NI durations and the probabilities of
the limits on the regime transitions, binned over two tolerances.

From the samples table (``samples.parquet``, :func:`designcalc.uncertainty.load_samples`) and two
tolerance paths X and Y: each parameter's drawn values are cut at their quantiles into bins of
equal counts (the marginal bins of a Latin hypercube hold exactly N/B samples each); a cell is one
bin of X by one bin of Y. Per cell, over the successful runs in it:

* the durations of the regimes of Krak 2016 (Sec. 4): DS = t̄_DS→SS, SS = t̄_SS→NI − t̄_DS→SS,
  NI = t̄_end − t̄_SS→NI, t̄ = t/τ_n with t̄_end = record duration / τ_n of the run (and the same
  in seconds from the ``_s`` columns). A duration is averaged over the runs where its
  transitions are observed; the runs where they are not (the transition not reached within the
  record, a null metric) are counted, never given a value;
* per limit on ``t_ss_ni`` or ``t_ds_ss`` (or their ``_s`` twins): the share of the cell's runs
  whose metric has a value and meets the condition, and the share without a value (as the
  ``limits`` of ``summary.json``, per cell);
* the counts: runs in the cell, runs with each duration observed.

On a Saltelli design only the rows of the matrices A and B are used (independent draws, as the
statistics of ``summary.json``); the rows AB_j repeat coordinates of A and B.

Pure data: no files, no plots (the report section draws it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .summary import _OPS

#: metrics a regime-map limit may be on
TRANSITIONS = ("t_ss_ni", "t_ds_ss", "t_ss_ni_s", "t_ds_ss_s")
REGIMES = ("DS", "SS", "NI")


@dataclass(frozen=True)
class CellLimit:
    """One limit per cell: ``probability`` and ``p_null`` arrays of shape (bins of Y, bins of X)."""

    spec: str
    metric: str
    op: str
    value: float
    probability: np.ndarray
    p_null: np.ndarray


@dataclass(frozen=True)
class RegimeMap:
    """A regime map; arrays of cells have shape (bins of Y, bins of X), NaN where a cell has no
    run with the value.

    Attributes
    ----------
    x_path, y_path : str
        The two tolerance paths.
    x_unit, y_unit : str
        Their SI units (ASCII, ``-`` dimensionless).
    x_edges, y_edges : ndarray
        Bin edges [SI unit of the parameter]: the quantiles 0, 1/B, ..., 1 of the drawn values.
    count : ndarray of int
        Successful runs per cell [-].
    mean : dict
        ``DS``, ``SS``, ``NI``: mean duration per cell [t/tau_n] over the runs where it is observed.
    mean_s : dict
        The same in seconds [s].
    observed : dict
        ``DS``, ``SS``, ``NI``: runs per cell where the duration is observed [-] (the others:
        ``count - observed``).
    limits : tuple of CellLimit
        Per limit on a transition.
    n_runs : int
        Successful runs used [-].
    n_excluded : int
        Rows not used [-]: failed runs and the rows AB_j of a Saltelli design.
    n_failed : int
        Failed runs among them [-] (among the rows A and B on a Saltelli design).
    n_ab : int
        Rows AB_j of a Saltelli design among them [-] (0 on a plain design).
    """

    x_path: str
    y_path: str
    x_unit: str
    y_unit: str
    x_edges: np.ndarray
    y_edges: np.ndarray
    count: np.ndarray
    mean: dict
    mean_s: dict
    observed: dict
    limits: tuple = field(default_factory=tuple)
    n_runs: int = 0
    n_excluded: int = 0
    n_failed: int = 0
    n_ab: int = 0

    @property
    def shape(self) -> tuple[int, int]:
        return self.count.shape

    def unobserved(self, regime: str) -> np.ndarray:
        """Runs per cell where the duration of ``regime`` is not observed [-]."""
        return self.count - self.observed[regime]


def default_bins(n: int) -> int:
    """Bins per parameter for n runs: about 6 runs per cell on average, 2 to 10 bins."""
    return int(np.clip(int(np.sqrt(n / 6.0)), 2, 10))


def _columns(samples) -> dict:
    """Column name without its unit -> (header, unit)."""
    out = {}
    for head in samples.columns:
        name, _, rest = str(head).partition(" [")
        out[name] = (head, rest[:-1] if rest.endswith("]") else "")
    return out


def quantile_edges(values: np.ndarray, bins: int) -> np.ndarray:
    """Edges of ``bins`` bins of (about) equal counts: the quantiles of ``values``; repeated
    quantiles (a parameter with few distinct values) are merged."""
    edges = np.unique(np.quantile(values, np.linspace(0.0, 1.0, bins + 1)))
    return edges


def _bin_index(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Bin of each value: [e_k, e_k+1), the last bin closed."""
    return np.clip(np.searchsorted(edges, values, side="right") - 1, 0, edges.size - 2)


def regime_map(samples, x_path: str, y_path: str, record_end_s: float, limits=(), bins: int | None = None,
               ) -> RegimeMap:
    """The regime map over the tolerances ``x_path`` and ``y_path`` (module docstring).

    Parameters
    ----------
    samples : pandas.DataFrame
        The samples table (headers with units, as :func:`designcalc.uncertainty.load_samples`
        reads it), with the columns ``status``, ``natural_period``, ``t_ds_ss``, ``t_ss_ni``,
        ``t_ds_ss_s``, ``t_ss_ni_s``.
    x_path, y_path : str
        Two different tolerance paths of the study.
    record_end_s : float
        The record's duration [s] (the case's ``simulation.duration``; a column
        ``simulation.duration`` of the table, when toleranced, is used instead).
    limits : iterable
        Limits with ``spec``/``limit``, ``metric``, ``op``, ``value`` (``summary.json``'s
        ``limits`` entries or :class:`designcalc.uncertainty.summary.Limit`); those on a metric
        other than :data:`TRANSITIONS` are left out.
    bins : int, optional
        Bins per parameter [-] (default :func:`default_bins` of the runs used).

    Raises
    ------
    InputError
        A path that is not a tolerance column, the same path twice, missing regime columns, fewer
        than 2 distinct values of a parameter, bins < 2.
    """
    cols = _columns(samples)
    for field_path in (x_path, y_path):
        if field_path not in cols or field_path in ("sample", "matrix", "status", "error"):
            raise InputError("--regime-map", field_path, "must be a tolerance path of the study")
    if x_path == y_path:
        raise InputError("--regime-map", f"{x_path},{y_path}", "must name two different tolerance paths")
    need = ("status", "natural_period", "t_ds_ss", "t_ss_ni", "t_ds_ss_s", "t_ss_ni_s")
    missing = [c for c in need if c not in cols]
    if missing:
        raise InputError("--regime-map", f"{x_path},{y_path}",
                         f"needs the regime metrics of a step response; the samples have no {', '.join(missing)}")

    def col(name):
        return np.asarray(samples[cols[name][0]].to_numpy(dtype=float, na_value=np.nan), dtype=float)

    ok = np.asarray(samples[cols["status"][0]].to_numpy() == "ok", dtype=bool)
    rows = np.isin(samples[cols["matrix"][0]].to_numpy(), ["A", "B"]) if "matrix" in cols else np.ones(ok.size, bool)
    use = ok & rows
    n_excluded, n_failed = int(use.size - use.sum()), int((rows & ~ok).sum())
    x, y = col(x_path)[use], col(y_path)[use]
    n = int(x.size)
    bins = default_bins(n) if bins is None else bins
    if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)) or bins < 2:
        raise InputError("--map-bins", bins, "must be an integer >= 2")
    x_edges, y_edges = quantile_edges(x, bins), quantile_edges(y, bins)
    for path, edges in ((x_path, x_edges), (y_path, y_edges)):
        if edges.size < 3:
            raise InputError("--regime-map", path, f"has fewer than 2 distinct values in the {n} runs: nothing to bin")
    ix, iy = _bin_index(x, x_edges), _bin_index(y, y_edges)
    shape = (y_edges.size - 1, x_edges.size - 1)
    flat = iy * shape[1] + ix
    cells = shape[0] * shape[1]
    count = np.bincount(flat, minlength=cells).reshape(shape)

    tau = col("natural_period")[use]
    end_s = col("simulation.duration")[use] if "simulation.duration" in cols else np.full(n, float(record_end_s))
    ds, ni_at = col("t_ds_ss")[use], col("t_ss_ni")[use]
    ds_s, ni_at_s = col("t_ds_ss_s")[use], col("t_ss_ni_s")[use]
    durations = {"DS": (ds, ds_s), "SS": (ni_at - ds, ni_at_s - ds_s), "NI": (end_s / tau - ni_at, end_s - ni_at_s)}

    def cell_mean(v):
        ok = np.isfinite(v)
        k = np.bincount(flat[ok], minlength=cells)
        total = np.bincount(flat[ok], weights=v[ok], minlength=cells)
        with np.errstate(invalid="ignore", divide="ignore"):
            return (total / k).reshape(shape), k.reshape(shape)

    mean, mean_s, observed = {}, {}, {}
    for regime, (v, v_s) in durations.items():
        mean[regime], observed[regime] = cell_mean(v)
        mean_s[regime], _ = cell_mean(v_s)

    out_limits = []
    for lim in limits:
        get = (lambda k: lim[k]) if isinstance(lim, dict) else (lambda k: getattr(lim, k))
        metric = get("metric")
        if metric not in TRANSITIONS:
            continue
        v = col(metric)[use]
        finite = np.isfinite(v)
        hit = np.zeros(n, bool)
        hit[finite] = _OPS[get("op")](v[finite], float(get("value")))
        with np.errstate(invalid="ignore", divide="ignore"):
            prob = np.bincount(flat, weights=hit.astype(float), minlength=cells).reshape(shape) / count
            p_null = np.bincount(flat, weights=(~finite).astype(float), minlength=cells).reshape(shape) / count
        spec = lim["limit"] if isinstance(lim, dict) else lim.spec
        out_limits.append(CellLimit(spec, metric, get("op"), float(get("value")), prob, p_null))
    return RegimeMap(x_path, y_path, cols[x_path][1] or "-", cols[y_path][1] or "-", x_edges, y_edges, count,
                     mean, mean_s, observed, tuple(out_limits), n, n_excluded, n_failed,
                     int((~rows).sum()))


def default_parameters(summary: dict, metric: str = "t_ss_ni") -> tuple[str, str] | None:
    """The two tolerances of ``summary.json`` to which ``metric`` is most sensitive: the largest
    total Sobol' index ST, or the largest \\|ρ\\| (the rank correlations, also the Saltelli design's
    ``rank_fallback``); the first two tolerances when the metric has no sensitivity; None with
    fewer than two tolerances."""
    from .sensitivity import ranked_tolerances

    paths = [t["path"] for t in summary["tolerances"]]
    if len(paths) < 2:
        return None
    ranked = [p for p, _ in ranked_tolerances(summary, metric)] or paths
    return ranked[0], ranked[1]
