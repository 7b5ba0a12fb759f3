"""What the report shows of a single-inertia step response beyond its :class:`~.results.Result`:
the method that produced the curves, the initial state (as the simulation started from it), the model's
equations with their citations (:mod:`designcalc.sdof.equations`), the operating points against the
stage bounds of Krak 2016, Eqs. 1–2, and the peak damper torque (:func:`step_report_data`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..sdof.equations import model_equations
from ..sdof.model import SdofStepModel
from ..sdof.response import solved_by
from ..sizing.stages import stage_points


@dataclass(frozen=True)
class StepReport:
    """Derived numbers of a step response for its report.

    Attributes
    ----------
    solver : str
        The method that produced the curves: ``exact``, ``located`` (an exact case whose friction
        depends on velocity), ``reference`` or ``regularized``.
    initial_angle, initial_velocity : float
        θ_o [rad] (static equilibrium under T_o unless given, as the simulation solved it) and ω_o [rad/s].
    equations : tuple of dict
        The model's equations as the case uses it (:func:`designcalc.sdof.equations.model_equations`).
    operating_checks : tuple of (str, float, float, float, str)
        (requirement, value, lower bound, upper bound, quantity kind) of Krak 2016, Eqs. 1a–b and
        2a–b; empty when the damper has no stage the relations can be read from.
    peak_damper_torque : float or None
        max |T_D| over the record [N·m] (None for an empty record).
    """

    solver: str
    initial_angle: float
    initial_velocity: float
    equations: tuple
    operating_checks: tuple
    peak_damper_torque: float | None


def operating_checks(model: SdofStepModel, theta_o: float, theta_final: float) -> tuple:
    """Krak 2016, Eqs. 1a–b and 2a–b on the case: the initial and final operating points lie on
    different stages so that the response is nonlinear (θ_o, T_o in the operating stage; θ_f, T_f
    below it), as (requirement, value, lower, upper, kind) rows."""
    try:
        st = stage_points(model.damper, 1, "total", operating_angle=theta_o)
    except InputError:
        return ()
    T_o, T_f = model.excitation.initial_torque, model.excitation.final_torque
    stage = f"operating stage {st.operating_stage} ({st.operating_stage_krak})"
    return ((f"initial angle θ_o in the {stage} (Krak 2016, Eq. 1a)", theta_o, st.Theta_II, st.Theta_III, "angle"),
            ("final angle θ_f below it (Krak 2016, Eq. 1b)", theta_final, st.Theta_0, st.Theta_II, "angle"),
            ("initial torque T_o (Krak 2016, Eq. 2a)", T_o, st.T_KII, st.T_KIII, "torque"),
            ("final torque T_f (Krak 2016, Eq. 2b)", T_f, 0.0, st.T_KII, "torque"))


def step_report_data(case, result, initial_state: tuple[float, float]) -> StepReport:
    """The :class:`StepReport` of an ``sdof-step`` case from its simulation ``result`` (the
    :class:`~designcalc.sdof.results.StepResult`) and its ``initial_state`` (θ_o, ω_o)."""
    model: SdofStepModel = case.model
    sim = case.validated.simulation
    solver = solved_by(model) if sim.solver == "exact" else sim.solver
    equations = model_equations(model, damping_ratio_given=case.validated.damping.zeta is not None,
                                regularized=sim.solver == "regularized")
    theta_o, omega_o = initial_state
    peak = float(np.max(np.abs(result.damper_torque))) if len(result.damper_torque) else None
    return StepReport(solver, theta_o, omega_o, tuple(equations),
                      operating_checks(model, theta_o, result.metrics.theta_final), peak)
