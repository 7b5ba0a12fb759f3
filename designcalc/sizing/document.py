"""The sizing results as a document, and the sizing relations as report entries.

:func:`sizing_document` builds the ``sizing.json`` contract (SI throughout);
:func:`equation_entries` gives the relations as LaTeX with citations and [FIX] marks and
:func:`derivation_checks` the derived-vs-transcribed checks. The data of the report's rig-sizing
section is made from these in the application layer
(:func:`designcalc.app.report_data.sizing_report_data`). Nothing here formats units or writes files.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from .derive import (arm_inertia, cantilever_characteristic, cantilever_roots, flexural_period,
                     weight_moment, x_)
from .design import RigDesign
from .dimensions import check_relation
from .equations import PRINTED, RELATIONS, latex
from .problem import RigProblem

_CONTRACT_NOTE = ("SI units throughout (m, kg, s, N·m, rad, Pa, Hz). K_III is the stiffness of the operating stage "
                  "(Krak's stage III; see operating_stage) acting on J, i.e. the total of the parallel dampers; see "
                  "damper_curve.")


def _nan_to_none(x):
    return None if x is None or x != x or x in (float("inf"), float("-inf")) else x


#: relation key -> what the relation is, in words (the report's caption; keys stay internal)
RELATION_TITLES = {
    "stiffness_III": "Secant stiffness of the operating stage",
    "natural_period": "Natural period of the linear system on the operating stage",
    "total_inertia": "Total inertia of the shaft and the torsion arm",
    "eq3": "Inertia of the torsion arm about the shaft axis",
    "eq4": "Arm inertia for the target natural period",
    "eq5": "Weight torque of the arm",
    "eq5_tail": "Weight torque of an arm with a tail behind the shaft axis",
    "eq6": "Period of flexural mode r of the arm (cantilever)",
    "flexural_frequency": "Frequency of flexural mode r",
    "eq7": "Minimum throw of the cylinders",
    "eq8": "External torque of the two pneumatic cylinders",
    "eq9_lower": "External torque range, lower end",
    "eq9_upper": "External torque range, upper end",
    "eq10": "Maximum cylinder pressure",
    "eq10_min": "Minimum cylinder pressure",
    "initial_torque": "Initial torque of the step",
    "final_torque": "Final torque of the step",
}


def equation_entries(keys) -> list[dict]:
    """Relations as report entries: key, name (in words), citation, tag, mark, LaTeX, note, printed
    LaTeX for fixes."""
    out = []
    for key in keys:
        rel = RELATIONS[key]
        entry = dict(key=key, name=RELATION_TITLES.get(key, rel.note), citation=rel.citation, tag=rel.tag,
                     mark=f"[{rel.tag}]", latex=rel.latex, note=rel.note)
        if key in PRINTED:
            entry["printed_latex"] = PRINTED[key].latex
            entry["printed_dimension_check"] = check_relation(PRINTED[key]).reason
        out.append(entry)
    return out


@lru_cache(maxsize=None)
def derivation_checks() -> tuple[dict, ...]:
    """Derived vs transcribed relations (symbolic difference simplifies to 0)."""
    _, det = cantilever_characteristic()
    checks = [
        ("eq3", "J_A = ∫ρ(s² + y²) dV over the bar", arm_inertia(), RELATIONS["eq3"].rhs),
        ("eq5", "T_A = ∫ρ g s dV, no tail", weight_moment(False), RELATIONS["eq5"].rhs),
        ("eq5_tail", "T_A = ∫ρ g s dV with a tail", weight_moment(True), RELATIONS["eq5_tail"].rhs),
        ("eq6", "Euler-Bernoulli cantilever, bending in the plane of rotation", flexural_period(),
         RELATIONS["eq6"].rhs),
    ]
    out = [dict(key=k, derivation=text, derived_latex=latex(a), equal=bool(sp.simplify(a - b) == 0))
           for k, text, a, b in checks]
    out.append(dict(key="eq6_characteristic", derivation="det of the clamped-free boundary conditions",
                    derived_latex=latex(det),
                    equal=bool(sp.simplify(det - 2 * (1 + sp.cos(x_) * sp.cosh(x_))) == 0)))
    return tuple(out)


def sizing_document(design: RigDesign) -> dict:
    """The numbers of the ``sizing.json`` document (SI; the application layer adds the case
    header, :mod:`designcalc.app`)."""
    p: RigProblem = design.problem
    st = p.stages
    doc: dict = {}
    doc.update({
        "feasible": design.feasible,
        "arm": {
            "length_x": design.length_x, "length_y": design.length_y, "length_z": design.length_z,
            "effective_length": design.effective_length, "density": p.material.density,
            "youngs_modulus": p.material.youngs_modulus, "material": p.material.name,
            "tail_length": design.length_x - design.effective_length, "mass": design.arm_mass,
            "height_ratio": design.length_y / design.effective_length,
        },
        "J_A": design.J_A, "J_B": design.J_B, "J": design.J, "T_A": design.T_A,
        "K_III": design.K_III, "K_III_per_damper": st.K_III_per_damper,
        "parallel_dampers": st.parallel_dampers, "damper_curve": st.damper_curve,
        "natural_period": design.natural_period,
        "flexural_frequency": design.flexural_frequency,
        "flexural_frequencies": list(design.flexural_frequencies),
        "cantilever_roots": list(cantilever_roots(len(design.flexural_frequencies))),
        "cylinder": {"count": 2, "diameter": design.diameter, "throw": design.throw,
                     "throw_min": design.throw_min, "p_max": design.p_max, "p_min": design.p_min},
        "external_torque": {"min": design.T_e_min, "max": design.T_e_max},
        "operating_points": {
            "theta_o_range": [st.Theta_II, st.Theta_III], "T_o_range": [st.T_KII, st.T_KIII],
            "theta_f": design.theta_f, "T_f": design.T_A,
            "theta_f_range": [st.Theta_0, st.Theta_II], "T_f_range": [0.0, st.T_KII],
            "theta_o": design.theta_o, "T_o": design.T_o,
        },
        "stages": st.to_dict(),
        "operating_stage": st.operating_stage_dict(),
        "checks": [c.to_dict() for c in design.checks],
        "infeasibility": design.infeasibility,
        "choices": design.choices,
        "arm_length_bounds": [dict(requirement=b.requirement, field=b.field, lower=_nan_to_none(b.lower),
                                   upper=_nan_to_none(b.upper), description=b.description)
                              for b in design.bounds],
        "equations": [dict(key=e["key"], citation=e["citation"], tag=e["tag"], latex=e["latex"])
                      for e in equation_entries(design.equations_used)],
        "units_note": _CONTRACT_NOTE,  # the "units" key is the {path: unit} object (files.output_units)
    })
    return doc
