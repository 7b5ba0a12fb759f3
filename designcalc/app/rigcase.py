"""The step-response case of a designed rig (``designcalc size CASE --out DIR --write-case``).

:func:`step_case_document` turns a sizing case and its :class:`~designcalc.sizing.design.RigDesign`
into the ``sdof-step`` case of the rig that was designed: the inertia J = J_A + J_B (Krak 2016,
Section 3), the case's own ``[damper]`` table (scaled by the number of dampers when it is one
damper's curve), the nominal initial torque T_o and the final torque T_f = T_A of the design
(Krak 2016, Section 3: the cylinders hold T_o = T_A + T_e, their release leaves the arm's weight
torque) and the sizing case's ``[rig]`` table, so that one ``designcalc report`` of the written case
shows the rig sizing and the step response. :func:`step_case_text` writes it as TOML with a header
that says where each value comes from; the text is validated by loading it back before it is
returned. Every number is written by :func:`number`, rounded to :data:`SIGNIFICANT_DIGITS`
significant digits: the design's tolerances are percent (natural period 1 %), so the sixth digit
is far below what the numbers mean.
"""

from __future__ import annotations

import copy
import math

from ..errors import InputError
from ..files import toml

#: Krak 2016, Section 4: the records are sampled at 1280 Hz (0.781 ms), about 160 samples per
#: natural period of the 100-130 ms rigs; the written case keeps that resolution per period
SAMPLES_PER_PERIOD = 160
#: Krak 2016's records span about 20 natural periods (2.5 s at tau_n = 126 ms, Section 6)
PERIODS_PER_RECORD = 20
#: the ramp of the release (Krak 2016, Fig. 2c; 4 ms in the shipped step cases), at most tau_n/25
RAMP_TIME = 0.004
#: Krak 2016, Section 6: viscous damping ratio of the rig when the sizing case gives none
DAMPING_RATIO = 0.015


#: significant digits of every number written to the step case and its header
SIGNIFICANT_DIGITS = 6


def number(value: float) -> str:
    """``value`` rounded to :data:`SIGNIFICANT_DIGITS` significant digits (``2.5286000000000004``
    -> ``2.5286``): the one format of the numbers of the written case."""
    return f"{float(value):.{SIGNIFICANT_DIGITS}g}"


def quantity(value: float, unit: str) -> str:
    """``value`` [SI] as a case string with its unit, :func:`number` (``"2.5286 s"``)."""
    return f"{number(value)} {unit}"


def _deg(x: float) -> str:
    return quantity(math.degrees(x), "deg")


def step_case_document(case, design) -> tuple[dict, str]:
    """The ``sdof-step`` document of the designed rig and its header comment.

    Parameters
    ----------
    case : designcalc.files.cases.Case
        The sizing case: ``rig-sizing``, or ``sdof-step`` with a ``[rig]`` table (its damping,
        simulation, friction, initial velocity and ramp time are kept).
    design : RigDesign
        Its design (:func:`designcalc.sizing.design.design_rig`).

    Returns
    -------
    (dict, str)
        The TOML document (SI values as strings with units, :func:`quantity`) and the header text.
        Its ``[rig]`` is the sizing case's, with ``damper_curve = "total"``: ``[damper]`` is the
        curve acting on J (one damper's curve scaled by the number of dampers).
    """
    st = design.problem.stages
    tau_n = design.natural_period
    raw = case.document
    step = case.info.model == "sdof-step"
    damper = copy.deepcopy(raw["damper"])
    n = st.torque_factor
    if n != 1.0:  # one damper's curve: the rig's n dampers act on J
        table = case.validated.damper
        damper["elastic_scale"] = float(number(float(table.elastic_scale) * n))
        damper["hysteresis_scale"] = float(number(float(table.hysteresis_scale) * n))
    ramp = min(RAMP_TIME, tau_n / 25.0)
    doc = {
        "case": {
            "id": f"{case.id}-step",
            "title": f"Step response of the rig designed from case '{case.id}'",
            "model": "sdof-step",
            "source": f"designcalc size {case.path.name if case.path else case.id} --write-case "
                      "(Krak 2016, Section 3: J = J_A + J_B, T_o = T_A + T_e, T_f = T_A)",
            "notes": (f"Designed rig: tau_n = {quantity(tau_n * 1e3, 'ms')} on the operating stage, "
                      f"{st.operating_stage_name}; nominal operating point theta_o = {_deg(design.theta_o)}, "
                      f"T_o = {quantity(design.T_o, 'N*m')}."),
        },
        "inertia": {"J": quantity(design.J, "kg*m^2")},
        "damping": copy.deepcopy(raw["damping"]) if step else {"zeta": DAMPING_RATIO},
        "damper": damper,
        "excitation": {"type": "ramp", "initial_torque": quantity(design.T_o, "N*m"),
                       "final_torque": quantity(design.T_A, "N*m"),
                       "ramp_time": copy.deepcopy(raw["excitation"]["ramp_time"]) if step else quantity(ramp, "s")},
        "simulation": copy.deepcopy(raw["simulation"]) if step else {
            "duration": quantity(PERIODS_PER_RECORD * tau_n, "s"),
            "sample_period": quantity(tau_n / SAMPLES_PER_PERIOD, "s")},
    }
    if step and "friction" in raw:
        doc["friction"] = copy.deepcopy(raw["friction"])
    if step and "omega" in raw.get("initial", {}):
        doc["initial"] = {"omega": copy.deepcopy(raw["initial"]["omega"])}
    rig = copy.deepcopy(raw["rig"])
    rig["damper_curve"] = "total"  # [damper] above is the curve acting on J (an sdof-step case's [rig] needs it)
    doc["rig"] = rig
    scale = (f"[damper] is the sizing case's table{f', scaled by {n:g} (damper_curve = per-damper)' if n != 1 else ''}"
             ", i.e. the damper curve acting on J.")
    header = "\n".join([
        f"Step-response case of the rig designed by 'designcalc size --write-case' from case '{case.id}'.",
        "After a change of the sizing case, run 'designcalc size --write-case' again.",
        "",
        f"inertia.J = J_A + J_B = {number(design.J_A)} + {quantity(design.J_B, 'kg*m^2')} "
        "(Krak 2016, Section 3, Eqs. 3-4).",
        scale,
        f"The natural period on the operating stage, {st.operating_stage_name}, "
        f"K_III+ = {quantity(st.K_III, 'N*m/rad')}:",
        f"tau_n = 2 pi sqrt(J/K_III+) = {quantity(tau_n * 1e3, 'ms')} (Krak 2016, Section 2, objective 2).",
        "excitation.initial_torque: the design's nominal operating point, the middle of the operating stage",
        f"theta_o = (Theta_II+ + Theta_III+)/2 = {_deg(design.theta_o)} on the loading branch, "
        f"T_o = T_K + H = {quantity(design.T_o, 'N*m')}",
        f"(Eq. 2a range [{number(st.T_KII)}, {quantity(st.T_KIII, 'N*m')}]); the rig starts at rest there.",
        f"excitation.final_torque: T_f = T_A = {quantity(design.T_A, 'N*m')}, the arm's weight torque (Eq. 5)",
        "left when the cylinders release (Krak 2016, Section 3).",
        "[rig]: the sizing case's (damper_curve = total: [damper] is the curve acting on J), so that",
        "'designcalc report' of this file shows the rig sizing and the step response in one report.",
        ("[damping], [simulation], [friction] and the ramp time are those of the sizing case." if step else
         f"[damping]: zeta = {DAMPING_RATIO} (Krak 2016, Section 6); [simulation]: {PERIODS_PER_RECORD} natural periods\n"
         f"sampled {SAMPLES_PER_PERIOD} times per period (Krak 2016, Sections 4 and 6); "
         f"ramp {quantity(ramp * 1e3, 'ms')} (Krak 2016, Fig. 2c)."),
        f"Values are SI, written with their units and rounded to {SIGNIFICANT_DIGITS} significant digits.",
    ])
    return doc, header


def step_case_text(case, design) -> str:
    """The TOML text of :func:`step_case_document`, validated by loading it back.

    Raises
    ------
    InputError
        When the designed rig does not make a valid step case (e.g. a time scale out of proportion);
        the message names the field of the written case.
    """
    from ..files.cases import parse_case

    doc, header = step_case_document(case, design)
    text = toml.dumps(doc, header=header)
    try:
        parse_case(text, "step_case.toml")
    except InputError as exc:
        raise InputError(exc.field, exc.value, f"{exc.allowed} (in the step case of the designed rig; "
                         "--write-case cannot write it)") from None
    return text
