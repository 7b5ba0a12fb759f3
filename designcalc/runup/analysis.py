"""Analyse a run-up case: simulation + formula, as one frozen result (used by the CLI and the
report data)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .averaged import AveragedEstimate, averaged_estimate
from .formula import FormulaResult, formula
from .model import RunupParams
from .simulate import RunupResult, run_runup


@dataclass(frozen=True)
class RunupAnalysis:
    """Numerical result and formula estimate of one case."""

    params: RunupParams
    result: RunupResult
    estimate: FormulaResult
    slowflow: AveragedEstimate

    @property
    def formula_error(self) -> float:
        """Relative error of the formula's Emax against the numerical Emax [-] (NaN when the
        numerical response has no envelope, Emax = 0)."""
        return _relative(self.estimate.Emax, self.result.Emax)

    @property
    def omega_p_error(self) -> float:
        """Relative error of the formula's Ωp [-]."""
        return _relative(self.estimate.Omega_p, self.result.Omega_p)

    @property
    def warnings(self) -> list[str]:
        out = list(self.result.peak.warnings) + list(self.estimate.warnings)
        if not self.result.Emax > 0:
            out.append("the response has no measurable oscillation about its mean (Emax = 0): the "
                       "alternating torque is too small for this record; the formula errors are undefined")
        return out

    def to_dict(self) -> dict:
        """The ``runup.json`` numbers (without case metadata)."""
        p, r, f = self.params, self.result, self.estimate
        return {
            "Emax": r.Emax, "Omega_p": r.Omega_p, "t_p": r.peak.time,
            "Emax_formula": f.Emax, "Omega_p_formula": f.Omega_p,
            "formula_error": self.formula_error, "Omega_p_formula_error": self.omega_p_error,
            "Emax_slowflow": self.slowflow.Emax, "Omega_p_slowflow": self.slowflow.Omega_p,
            "slowflow_error": _relative(self.slowflow.Emax, r.Emax),
            "warnings": self.warnings,
            "peak_in_edge_region": r.peak.in_edge,
            "method": r.method, "n_events": r.n_events, "n_samples": int(r.t.size),
            "duration": p.duration,
            "formula": f.to_dict(),
            "parameters": {"zeta": p.zeta, "stiffness_ratio": p.stiffness_ratio,
                           "transition": p.transition, "preload": p.preload,
                           "hysteresis": p.hysteresis, "mean_torque": p.mean_torque,
                           "alternating_torque": p.alternating_torque,
                           "sweep_rate": p.sweep_rate, "direction": p.direction,
                           "start_frequency": p.start_frequency,
                           "end_frequency": p.end_frequency},
        }


def _relative(estimate: float, reference: float) -> float:
    """estimate/reference − 1, NaN when the reference is not positive and finite."""
    return estimate / reference - 1.0 if reference > 0 and math.isfinite(reference) else math.nan


def analyse_runup(params: RunupParams, method: str = "fast", steps_per_period: int = 64,
                  decimation: int = 2) -> RunupAnalysis:
    """Integrate the case (:func:`.simulate.run_runup`), evaluate the closed-form
    :func:`.formula.formula` and the nonlinear slow flow :func:`.averaged.averaged_estimate`."""
    res = run_runup(params, method=method, steps_per_period=steps_per_period, decimation=decimation)
    return RunupAnalysis(params=params, result=res, estimate=formula(params),
                         slowflow=averaged_estimate(params))
