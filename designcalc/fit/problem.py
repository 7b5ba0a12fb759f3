"""The fit problem: a case, its free parameters and its metric targets, evaluated point by point.

A point is a vector of free-parameter values [SI]. It is written into the base case's TOML
document by parameter path (:func:`designcalc.files.paths.set_value`), validated like a case file
(:func:`designcalc.app.case_from_document`) and run by the application layer
(:func:`designcalc.app.run`, once per analysis the targets use); each target reads its metric from
the analysis' metrics document (:func:`metric_value`). This is the same path as a sweep point, so a
fitted case reproduces its achieved metrics exactly when run by ``simulate``.

:class:`Evaluator` is picklable (it holds the base document, not the case), so that a population is
evaluated in worker processes or on a dask cluster.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..app import case_from_document, run
from ..app.targets import metric_value
from ..errors import DesignCalcError
from ..files.paths import REPLACES, set_value
from ..files.targets import Free

#: residual [σ] of a target whose metric the point does not produce (an invalid case, a regime
#: never reached, fewer periods than the index): worse than any miss a produced metric gives
MISSING = 1e6
#: weight of a limit's violation against a value target's miss in the objective (a limit counts
#: as a constraint: 1 σ of violation costs like 10 σ of miss)
LIMIT_WEIGHT = 10.0



@dataclass(frozen=True)
class Outcome:
    """What one point gives: the achieved value of each target (None: not produced) and the
    error message when the point is not a valid case or its analysis failed."""

    achieved: tuple
    error: str | None = None


class Evaluator:
    """Evaluate points of a fit problem (picklable).

    Parameters
    ----------
    document : dict
        The base case's TOML document.
    frees : sequence of Free
        The free parameters.
    targets : sequence of Target
        The targets (checked: analysis and unit filled).
    """

    def __init__(self, document: dict, frees, targets):
        self.document = document
        self.frees = tuple(frees)
        self.targets = tuple(targets)

    def document_at(self, values) -> dict:
        """The case document with the free parameters at ``values`` [SI]."""
        doc = self.document
        for f, v in zip(self.frees, values):
            doc = set_value(doc, f.path, float(v), drop=REPLACES.get(f.path.location[-1], ()))
            if f.also:  # ties: moved by the same change from the case's values
                change = float(v) - (f.path.value if f.path.value is not None else float(v))
                for a in f.also:
                    doc = set_value(doc, a, a.value + change)
        return doc

    def outcome(self, values) -> Outcome:
        """Run the case at ``values`` [SI]."""
        try:
            case = case_from_document(self.document_at(values))
            docs = {name: run(case, name, summary=True).metrics for name in {t.analysis for t in self.targets}}
        except DesignCalcError as exc:
            return Outcome(tuple(None for _ in self.targets), str(exc))
        return Outcome(tuple(metric_value(docs[t.analysis], t.metric, t.index) for t in self.targets))

    def values(self, u) -> np.ndarray:
        """SI values of unit-cube coordinates ``u``."""
        return np.array([f.at(x) for f, x in zip(self.frees, u)])

    def residuals(self, values, which: tuple[int, ...] | None = None) -> np.ndarray:
        """Residuals [σ] of the targets (or of the targets ``which``) at ``values`` [SI];
        :data:`MISSING` where the metric is not produced."""
        achieved = self.outcome(values).achieved
        idx = range(len(self.targets)) if which is None else which
        out = []
        for i in idx:
            r = self.targets[i].residual(achieved[i])
            out.append(MISSING if r is None else r)
        return np.asarray(out, dtype=float)

    def objective_of(self, residuals: np.ndarray, which: tuple[int, ...] | None = None) -> float:
        idx = range(len(self.targets)) if which is None else which
        w = np.array([LIMIT_WEIGHT if self.targets[i].is_limit else 1.0 for i in idx])
        return float(np.sum((w * residuals) ** 2))


@dataclass(frozen=True)
class Objective:
    """``objective(u)``: the weighted sum of squared residuals of the targets ``which`` (all when
    None) at unit-cube coordinates ``u`` (picklable)."""

    evaluator: Evaluator
    which: tuple[int, ...] | None = None

    def __call__(self, u) -> float:
        r = self.evaluator.residuals(self.evaluator.values(u), self.which)
        return self.evaluator.objective_of(r, self.which)


@dataclass(frozen=True)
class Residuals:
    """``residuals(values)`` [σ] of the targets ``which`` at SI values (picklable; for the
    Jacobian)."""

    evaluator: Evaluator
    which: tuple[int, ...]

    def __call__(self, values) -> np.ndarray:
        return self.evaluator.residuals(values, self.which)


@dataclass(frozen=True)
class Achieved:
    """``achieved(values)``: the :class:`Outcome` at SI values (picklable; for the robustness
    check)."""

    evaluator: Evaluator

    def __call__(self, values) -> Outcome:
        return self.evaluator.outcome(values)


def start_values(frees: tuple[Free, ...]) -> np.ndarray:
    """The case's own values of the free parameters [SI] (the middle of the bounds for a value the
    case leaves unset)."""
    return np.array([f.path.value if f.path.value is not None else f.at(0.5) for f in frees])


__all__ = ["Evaluator", "Objective", "Residuals", "Achieved", "Outcome", "start_values", "MISSING", "LIMIT_WEIGHT"]
