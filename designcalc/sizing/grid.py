"""Sizing grid: the rig's key quantities over effective arm length L_A and cylinder diameter d.

Each row is one (L_A, d) pair. For every L_A the arm is completed as in the design procedure
(L_y from the height ratio or the given value, L_x = L_A + tail or given, L_z from Eq. 3 with J_A
from Eq. 4 so that τ_n meets its target, unless L_z is given), then Eqs. 5, 6, 7 and 10 give T_A,
f_1, l_min and the pressure range. Column names carry their SI unit in brackets, so the frame can be
exported to CSV or a spreadsheet as is. ``ok_*`` columns say whether each requirement holds.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .design import RigDesign, _arm_state, design_rig
from .problem import RigProblem
from .solve import evaluate
from .stages import static_angle


def sizing_grid(problem: RigProblem, arm_lengths=None, diameters=None,
                design: RigDesign | None = None) -> pd.DataFrame:
    """Tabulate the sizing relations over L_A [m] × d [m].

    Parameters
    ----------
    problem : RigProblem
    arm_lengths : array_like, optional
        Effective lengths L_A [m]; default 21 values from 0.5 to 1.5 times the designed L_A.
    diameters : array_like, optional
        Cylinder diameters d [m]; default the available bores, else 11 values from 0.6 to 1.6 times
        the designed d.
    design : RigDesign, optional
        The design used for the defaults (computed when omitted and needed).

    Returns
    -------
    pandas.DataFrame
        Columns ``L_A [m]``, ``d [m]``, ``L_x [m]``, ``L_y [m]``, ``L_z [m]``, ``J_A [kg*m^2]``,
        ``tau_n [s]``, ``T_A [N*m]``, ``f_1 [Hz]``, ``l_min [m]``, ``p_max [Pa]``, ``p_min [Pa]``,
        ``theta_f [rad]``, ``ok_natural_period``, ``ok_flexural_frequency``, ``ok_max_pressure``,
        ``ok_final_torque``, ``ok_final_angle``, ``ok_height_ratio``, ``ok_arm_length``, ``ok_arm_width``,
        ``feasible``. The throw is not gridded (Eq. 7 fixes l_min per L_A).
    """
    if arm_lengths is None or diameters is None:
        design = design or design_rig(problem)
    if arm_lengths is None:
        arm_lengths = design.effective_length * np.linspace(0.5, 1.5, 21)
    if diameters is None:
        diameters = (np.array(problem.cylinder.bores) if problem.cylinder.bores
                     else design.diameter * np.linspace(0.6, 1.6, 11))
    L_A = np.asarray(arm_lengths, dtype=float)
    d = np.asarray(diameters, dtype=float)
    st, req = problem.stages, problem.requirements
    J_A_target = max(float(evaluate("eq4", K_III=st.K_III, tau_n=req.natural_period, J_B=problem.shaft_inertia)),
                     0.0)
    s = _arm_state(problem, L_A, J_A_target)
    tau_n = evaluate("natural_period", J=s["J_A"] + problem.shaft_inertia, K_III=st.K_III)
    theta_f = np.array([static_angle(problem.damper, float(t), st.torque_factor) for t in s["T_A"]])
    l_min = evaluate("eq7", L_A=L_A, Theta_III=st.Theta_III)
    LA2, D2 = np.meshgrid(L_A, d, indexing="ij")
    rep = lambda a: np.repeat(np.asarray(a, dtype=float) * np.ones_like(L_A), len(d))  # noqa: E731
    both = dict(T_KII=st.T_KII, T_KIII=st.T_KIII, T_A=rep(s["T_A"]), d=D2.ravel(), L_A=LA2.ravel())
    frame = pd.DataFrame({
        "L_A [m]": LA2.ravel(), "d [m]": D2.ravel(),
        "L_x [m]": rep(s["L_x"]), "L_y [m]": rep(s["L_y"]), "L_z [m]": rep(s["L_z"]),
        "J_A [kg*m^2]": rep(s["J_A"]), "tau_n [s]": rep(tau_n), "T_A [N*m]": rep(s["T_A"]),
        "f_1 [Hz]": rep(s["f_1"]), "l_min [m]": rep(l_min),
        "p_max [Pa]": evaluate("eq10", **both), "p_min [Pa]": evaluate("eq10_min", **both),
        "theta_f [rad]": rep(theta_f),
    })
    frame["ok_natural_period"] = (np.abs(frame["tau_n [s]"] / req.natural_period - 1.0)
                                  <= req.natural_period_tolerance)
    frame["ok_flexural_frequency"] = frame["f_1 [Hz]"] > req.min_flexural_frequency
    frame["ok_max_pressure"] = (frame["p_max [Pa]"] <= req.max_pressure) & (frame["p_max [Pa]"] > 0)
    frame["ok_final_torque"] = (frame["T_A [N*m]"] <= st.T_KII) & (frame["T_A [N*m]"] >= 0)
    frame["ok_final_angle"] = (frame["theta_f [rad]"] <= st.Theta_II) & (frame["theta_f [rad]"] >= st.Theta_0)
    frame["ok_height_ratio"] = frame["L_y [m]"] / frame["L_A [m]"] <= req.max_height_ratio
    frame["ok_arm_length"] = (frame["L_A [m]"] <= req.max_arm_length if req.max_arm_length is not None
                              else True)
    frame["ok_arm_width"] = frame["L_z [m]"] > 0
    ok_cols = [c for c in frame.columns if c.startswith("ok_")]
    frame["feasible"] = frame[ok_cols].all(axis=1)
    return frame
