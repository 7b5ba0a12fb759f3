"""Fit a case's free parameters to metric targets: the search, the uncertainty of the optimum, the
conflicts of limits that cannot all be met, and the ``fit.json`` document.

Objective: Σ r_i² over the targets, r_i = (achieved − value)/σ for a value target and the violation
over σ for a limit, weighted by :data:`~.problem.LIMIT_WEIGHT` (a limit acts as a constraint). The
search is :func:`designcalc.optimize.global_search` (seeded differential evolution over the unit
cube of the bounds, linear or logarithmic, then a Nelder–Mead polish) with the case's own values in
the first generation.

After the search:

* **uncertainty**: the Jacobian of the value targets' residuals (and of the violated limits') by
  central differences at 1 % of each value (1 % of the range for a value at 0), standard errors and
  correlations from (JᵀJ)⁻¹ (:func:`designcalc.optimize.covariance`); σ are taken as given, so the
  standard errors are those of a measurement with these σ. A parameter the targets do not
  determine is reported as not identifiable. Linearised: where a metric jumps (an impact appears),
  the standard error describes the continuous neighbourhood only.
* **robustness**: each parameter at ±5 % of its value (within the bounds), the others at the fit.
  A target is *fragile* in a parameter when its metric appears or disappears within ±5 %, or when
  its two changes are lopsided (|Δ₋ + Δ₊| > ½(|Δ₋| + |Δ₊|) and > σ: a jump on one side, e.g. a regime
  time losing half a period when an impact disappears), i.e. the fitted point sits next to a
  discontinuity.
* **conflicts** (limits not met at the optimum): each violated limit is searched alone (is it
  reachable within the bounds at all?) and, if it is, together with each other limit (which pair
  cannot be met together, and by how much), like ``designcalc size`` reports conflicting
  requirements.

``status``: ``"met"`` (every target met), ``"not_met"`` (every limit met, some value target outside
its tolerance) or ``"infeasible"`` (a limit is not met: never reported as success).

Targets marked ``held_out = true`` are not fitted: they take no part in the objective, the
uncertainty, the conflicts or the status; the fitted case predicts them and ``fit.json`` reports
each (``held_out``, ``achieved``, ``residual``, ``met``) and their χ² (``chi2_held_out``): a check of
the fit on metrics it did not see, as the diagnosis from metrics uses them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..app.results import header
from ..files.paths import si_document
from ..files.targets import TargetFile
from ..optimize import SearchResult, covariance, global_search, jacobian
from .problem import Achieved, Evaluator, Objective, Outcome, Residuals, start_values

#: relative change of each parameter in the robustness check
ROBUSTNESS_STEP = 0.05
#: relative finite-difference step of the Jacobian
JACOBIAN_STEP = 0.01

#: each ``status`` in words (the fit section of the report and the command line's headline)
STATUS_TEXT = {"met": "every target is met",
               "not_met": "every limit is met, but some value targets are outside their tolerance",
               "infeasible": "some limits are NOT met: the limits cannot all be met within the bounds of the free "
                             "parameters"}


def goal_text(target: dict, number, spread=None) -> str:
    """A target's goal in words from its ``fit.json`` entry: ``value ± sigma``, ``min to max``,
    ``≤ max`` or ``≥ min``; ``number`` formats a value (with its unit or not, as the reader
    wants), ``spread`` the standard deviation (default: ``number``)."""
    spread = number if spread is None else spread
    if target.get("value") is not None:
        return f"{number(target['value'])} ± {spread(target['sigma'])}"
    lo, hi = target.get("min"), target.get("max")
    if lo is not None and hi is not None:
        return f"{number(lo)} to {number(hi)}"
    return f"≤ {number(hi)}" if hi is not None else f"≥ {number(lo)}"


@dataclass(frozen=True)
class Conflict:
    """Limits that cannot all be met within the bounds of the free parameters.

    ``targets`` names the limits (one: unreachable alone; two: not together); ``gap`` is the
    smallest violation found [the metric's unit] and ``relative_gap`` the same relative to the
    limit."""

    targets: tuple[str, ...]
    message: str
    gap: float
    gap_unit: str
    relative_gap: float

    def to_dict(self) -> dict:
        return dict(targets=list(self.targets), message=self.message, gap=_num(self.gap), gap_unit=self.gap_unit,
                    relative_gap=_num(self.relative_gap))


@dataclass(frozen=True)
class FitResult:
    """The result of :func:`fit_case`.

    Attributes
    ----------
    values : ndarray
        Fitted values [SI], in the order of ``spec.free``.
    start : ndarray
        The case's own values [SI].
    outcome, start_outcome : Outcome
        Achieved metrics at the fit and at the start.
    stderr, correlation, identifiable : ndarray
        See :func:`designcalc.optimize.covariance`.
    search : SearchResult
        The search (history, evaluations).
    robustness : dict
        ``{path: {"minus": {...}, "plus": {...}, "fragile": [target names]}}``.
    conflicts : tuple of Conflict
    """

    spec: TargetFile
    values: np.ndarray
    start: np.ndarray
    outcome: Outcome
    start_outcome: Outcome
    stderr: np.ndarray
    correlation: np.ndarray
    identifiable: np.ndarray
    search: SearchResult
    robustness: dict
    conflicts: tuple[Conflict, ...]
    seed: int
    executor: str

    @property
    def met(self) -> list[bool]:
        return [t.met(a) for t, a in zip(self.spec.targets, self.outcome.achieved)]

    @property
    def status(self) -> str:
        """Of the fitted targets (the held-out ones are a check, :meth:`document`)."""
        met = [(t, m) for t, m in zip(self.spec.targets, self.met) if not t.held_out]
        if any(not m for t, m in met if t.is_limit):
            return "infeasible"
        return "met" if all(m for _, m in met) else "not_met"

    def document(self, case, targets_file: str = "", targets_sha256: str = "") -> dict:
        """The ``fit.json`` document."""
        spec = self.spec
        params = {}
        for k, f in enumerate(spec.free):
            at_bound = (self.values[k] <= f.lower + 1e-9 * max(abs(f.lower), 1e-300)
                        or self.values[k] >= f.upper - 1e-9 * max(abs(f.upper), 1e-300))
            params[f.text] = {"value": float(self.values[k]), "stderr": _num(self.stderr[k]), "unit": f.unit,
                              "start": float(self.start[k]), "lower": f.lower, "upper": f.upper,
                              "scale": "log" if f.log else "linear", "identifiable": bool(self.identifiable[k]),
                              "also": [a.text for a in f.also],
                              "at_bound": bool(at_bound)}
        targets = {}
        for i, t in enumerate(spec.targets):
            a, a0 = self.outcome.achieved[i], self.start_outcome.achieved[i]
            goal = ({"value": t.value, "sigma": t.sigma, "tolerance": t.met_within} if not t.is_limit
                    else {"min": t.minimum, "max": t.maximum, "sigma": t.sigma})
            r = t.residual(a)
            targets[t.name] = {"metric": t.metric, "index": t.index, "analysis": t.analysis, "unit": t.unit,
                               **goal, "achieved": a, "start": a0, "residual": _num(r), "met": t.met(a),
                               "relative_error": (None if a is None or t.is_limit or t.value == 0
                                                  else (a - t.value) / abs(t.value)),
                               "held_out": t.held_out}

        def chi2_of(held_out: bool) -> float:
            return float(sum(r * r for r in (t.residual(a) for t, a in zip(spec.targets, self.outcome.achieved)
                                              if t.held_out == held_out) if r is not None))

        chi2 = chi2_of(False)
        chi2_held_out = chi2_of(True) if any(t.held_out for t in spec.targets) else None
        names = [f.text for f in spec.free]
        return {**header(case), "targets_file": targets_file, "targets_sha256": targets_sha256,
                "status": self.status, "converged": self.search.converged, "message": self.search.message,
                "seed": self.seed, "executor": self.executor,
                "parameters": params,
                "correlations": {"parameters": names,
                                 "matrix": [[_num(x) for x in row] for row in self.correlation]},
                "targets": targets, "chi2": chi2, "chi2_held_out": chi2_held_out,
                "n_missing": sum(a is None for a in self.outcome.achieved),
                "error": self.outcome.error,
                "conflicts": [c.to_dict() for c in self.conflicts],
                "robustness": self.robustness,
                "convergence": {"history": list(self.search.history), "evaluations": self.search.n_evaluations,
                                "population": spec.population, "generations": spec.generations},
                "fitted_case": "fitted_case.toml"}


def _num(x) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else float(x)


def fit_case(case, spec: TargetFile, seed: int = 0, mapper=None, executor: str = "serial",
             progress=None) -> FitResult:
    """Fit ``case``'s free parameters of ``spec`` (checked by
    :func:`designcalc.files.targets.check_metrics`) to its targets; see the module docstring.

    ``mapper``: ``map``-like evaluation of a generation (:func:`.executors.point_mapper`);
    ``progress(generation, best objective)`` is called after each generation of the search.
    """
    mapper = mapper or (lambda f, xs: list(map(f, xs)))
    ev = Evaluator(si_document(case), spec.free, spec.targets)  # units parsed once per fit
    fitted = tuple(i for i, t in enumerate(spec.targets) if not t.held_out)  # held-out: a check only
    start = start_values(spec.free)
    x0 = [f.coordinate(v) for f, v in zip(spec.free, start)]
    search = global_search(Objective(ev, None if len(fitted) == len(spec.targets) else fitted), len(spec.free),
                           seed, mapper, spec.population, spec.generations, x0, progress=progress)
    values = ev.values(search.x)
    outcome, start_outcome = mapper(Achieved(ev), [values, start])
    # uncertainty from the fitted value targets and the violated limits
    rows = tuple(i for i, (t, a) in enumerate(zip(spec.targets, outcome.achieved))
                 if i in fitted and a is not None and (not t.is_limit or not t.met(a)))
    lower = np.array([f.lower for f in spec.free])
    upper = np.array([f.upper for f in spec.free])
    steps = np.array([JACOBIAN_STEP * (abs(v) if v != 0 else (f.upper - f.lower)) for f, v in zip(spec.free, values)])
    if rows:
        cov = covariance(jacobian(Residuals(ev, rows), values, steps, lower, upper, mapper))
        stderr, corr, ident = cov.stderr, cov.correlation, cov.identifiable
    else:
        n = len(spec.free)
        stderr, corr, ident = np.full(n, np.nan), np.full((n, n), np.nan), np.zeros(n, dtype=bool)
    robustness = _robustness(ev, values, outcome, mapper)
    conflicts = _conflicts(ev, outcome, seed, mapper)
    return FitResult(spec, values, start, outcome, start_outcome, stderr, corr, ident, search, robustness,
                     conflicts, seed, executor)


def _robustness(ev: Evaluator, values: np.ndarray, outcome: Outcome, mapper) -> dict:
    points, where = [], []
    for k, f in enumerate(ev.frees):
        for sign in (-1, 1):
            p = values.copy()
            p[k] = min(max(values[k] * (1 + sign * ROBUSTNESS_STEP) if values[k] != 0
                           else values[k] + sign * ROBUSTNESS_STEP * (f.upper - f.lower), f.lower), f.upper)
            points.append(p)
            where.append((f.text, "minus" if sign < 0 else "plus", float(p[k])))
    results = list(mapper(Achieved(ev), points))
    out: dict = {}
    for k, f in enumerate(ev.frees):
        (_, _, v_minus), (_, _, v_plus) = where[2 * k], where[2 * k + 1]
        minus, plus = results[2 * k].achieved, results[2 * k + 1].achieved
        fragile = []
        for i, t in enumerate(ev.targets):
            a0, am, ap = outcome.achieved[i], minus[i], plus[i]
            if a0 is None or am is None or ap is None:
                if not (a0 is None and am is None and ap is None):
                    fragile.append(t.name)  # the metric appears or disappears within ±5 %
                continue
            dm, dp = am - a0, ap - a0
            # smooth: the two changes are about opposite (dm + dp = f'' h², small); a jump on
            # one side makes them lopsided
            if abs(dm + dp) > 0.5 * (abs(dm) + abs(dp)) and abs(dm + dp) > t.sigma:
                fragile.append(t.name)
        out[f.text] = {"minus": {"value": v_minus, "achieved": {t.name: a for t, a in zip(ev.targets, minus)}},
                       "plus": {"value": v_plus, "achieved": {t.name: a for t, a in zip(ev.targets, plus)}},
                       "fragile": fragile}
    return out


def _conflicts(ev: Evaluator, outcome: Outcome, seed: int, mapper) -> tuple[Conflict, ...]:
    targets = ev.targets
    limits = [i for i, t in enumerate(targets) if t.is_limit and not t.held_out]
    unmet = [i for i in limits if not targets[i].met(outcome.achieved[i])]
    out: list[Conflict] = []
    n = len(ev.frees)

    def best(which: tuple[int, ...]) -> Outcome:
        s = global_search(Objective(ev, which), n, seed, mapper, population=8, generations=30,
                          polish_evaluations=30 * n + 50)
        return ev.outcome(ev.values(s.x))

    for i in unmet:
        t = targets[i]
        alone = best((i,))
        a = alone.achieved[i]
        if not t.met(a):
            gap, rel = _gap(t, a)
            reached = "the metric is not produced anywhere in the bounds" if a is None else f"the best reachable is {a:.4g}"
            out.append(Conflict((t.name,), f"{t.name} {t.describe()} cannot be met within the bounds of the free "
                                           f"parameters: {reached}" + ("" if a is None else f" ({rel:+.3g} % of the limit)"),
                                gap, t.unit, rel))
            continue
        paired = False
        for j in limits:
            if j == i:
                continue
            both = best((i, j))
            if not (t.met(both.achieved[i]) and targets[j].met(both.achieved[j])):
                worst = i if not t.met(both.achieved[i]) else j
                gap, rel = _gap(targets[worst], both.achieved[worst])
                out.append(Conflict((t.name, targets[j].name),
                                    f"{t.name} {t.describe()} and {targets[j].name} {targets[j].describe()} cannot "
                                    f"both be met: with the first met, {targets[worst].name} misses by {gap:.4g} "
                                    f"{targets[worst].unit} ({rel:+.3g} %)", gap, targets[worst].unit, rel))
                paired = True
        if not paired:
            gap, rel = _gap(t, outcome.achieved[i])
            out.append(Conflict((t.name,), f"{t.name} {t.describe()} can be met alone and with each other limit, but "
                                           "not together with all the targets: a trade-off against the value targets "
                                           "(give the limit a smaller sigma to weigh it more)", gap, t.unit, rel))
    return tuple(out)


def _gap(t, achieved) -> tuple[float, float]:
    """(violation [unit], violation relative to the limit [%]) of a limit target."""
    if achieved is None:
        return math.inf, math.inf
    limit = t.maximum if (t.maximum is not None and achieved > t.maximum) else t.minimum
    if limit is None:
        return 0.0, 0.0
    gap = abs(achieved - limit)
    return gap, (100.0 * gap / abs(limit) if limit != 0 else math.inf)
