"""Report sections from the report data of the capabilities (sizing, modal, run-up).

The dicts below follow the documented shapes of ``sizing_report_data``, ``modal_report_data`` and
``runup_report_data``; the sections must render what is there and nothing else. The registry
lists every section explicitly, and each applies only to its model kinds.
"""

from __future__ import annotations

import pandas as pd
import pytest

from designcalc.report.blocks import Checklist, Equation, Figure, Section, Table
from designcalc.report.equations import status_of
from designcalc.report.registry import SECTIONS, ReportContext
from designcalc.report.render import environment, friendly
from designcalc.report.sections import modal, runup, sizing


def _render(section: Section) -> str:
    tpl = environment().from_string(
        '{% import "blocks.html.j2" as b %}{% for blk in s.blocks %}{{ b.render(blk) }}{% endfor %}')
    return tpl.render(s=section).replace("\xa0", " ")  # the non-breaking space between a number and its unit


def test_friendly_units_and_tags():
    from designcalc.report.render import NBSP

    assert friendly(690e3, "Pa") == f"690.0{NBSP}kPa"
    assert friendly(0.8, "m") == f"800.0{NBSP}mm"
    assert friendly(0.1, "s") == f"100.0{NBSP}ms"
    assert friendly(2.5, "kg*m^2") == f"2.500{NBSP}kg·m²"
    assert friendly(None, "m") == "—"
    assert status_of("[RECON]") == ("RECON", "")
    assert status_of("FIX") == ("FIX", "")
    assert status_of("[SEED + DERIVED]") == ("DERIVED", "[SEED + DERIVED]")
    assert status_of("this project (not Li 2015 Eq. 15)") == ("DERIVED", "this project (not Li 2015 Eq. 15)")


def test_sizing_section_design_card():
    grid = pd.DataFrame({"L_A [m]": [0.5, 0.8, 1.1], "d [m]": [0.05, 0.05, 0.05], "feasible": [False, True, False]})
    data = {
        "title": "Step-response rig sizing",
        "references": ["krak2016"],
        "inputs": [{"name": "tau_n", "description": "target period", "value": 0.1, "unit": "s", "source": "[rig]"}],
        "equations": [{"key": "eq4", "citation": "Krak 2016, Eq. 4", "tag": "FIX", "mark": "[FIX]",
                       "latex": r"J_A = K_{III} (\tau_n/2\pi)^2 - J_B", "note": "printed form garbled"}],
        "results": {"arm": {"effective_length": 0.8, "length_x": 0.85}, "J": 2.9, "natural_period": 0.1,
                    "cylinder": {"diameter": 0.05, "p_max": 600e3}},
        "checks": [{"name": "max_pressure", "value": 600e3, "limit": 690e3, "unit": "Pa", "passed": True,
                    "margin": 0.13, "kind": "max", "source": "Krak 2016, Eq. 10", "description": "shop air"},
                   {"name": "flexural", "value": 90.0, "limit": 100.0, "unit": "Hz", "passed": False,
                    "margin": -0.1, "kind": "min", "source": "Krak 2016, Section 3", "description": "first mode"}],
        "feasible": False, "infeasibility": "first flexural mode below 100 Hz", "grid": grid,
    }
    section = sizing.sizing_section(data)
    kinds = [type(b) for b in section.blocks]
    assert Checklist in kinds and Table in kinds and Figure in kinds and Equation in kinds
    html = _render(section)
    assert "≤ 690.0 kPa" in html and "600.0 kPa" in html and "PASS" in html and "FAIL" in html
    assert "does NOT meet every requirement" in html and "corrected" in html and "(Krak 2016, Eq. 4)" in html
    assert "800.0 mm" in html  # effective length, from the results document
    assert "krak2016" in section.references


def test_modal_section_table_and_equations():
    data = {"table": [{"state": "stage I drive", "side": "+", "stage": "I", "mode": 1, "frequency_hz": 12.04,
                       "damping_ratio": 0.031, "dominant_element": "clutch", "dominant_share": 0.93}],
            "equations": [{"name": "eigenproblem", "latex": r"K\phi = \omega^2 M\phi",
                           "citation": "standard modal analysis", "status": "[DERIVED]"},
                          {"name": "equations of motion", "latex": r"M\ddot q + Kq = 0",
                           "citation": "Li 2015, Eqs. 1-4", "status": "[RECON]"}],
            "closed_form": {"n_dof": 1, "latex": r"\omega = \sqrt{k/J}", "citation": "sympy"},
            "dof_names": ["hub", "input"], "notes": ["Linearized with every clearance closed."]}
    html = _render(modal.modal_section(data))
    assert "12.04" in html and "Frequency [Hz]" in html and "reconstructed" in html and "derived" in html
    assert "Linearized with every clearance closed." in html and "hub, input" in html


def test_runup_section_charts():
    data = {"title": "Run-up transient", "labels": {"model": "[RECON] reconstruction of Li 2015"},
            "numbers": {"Emax": 2.45, "Omega_p": 1.038, "warnings": ["peak near the record end"]},
            "parameters": {"zeta": 0.03},
            "envelope_chart": {"Omega": [0.2, 1.0, 1.8], "theta": [0.1, 2.0, 0.2], "envelope": [0.2, 2.45, 0.3],
                               "Emax": 2.45, "Omega_p": 1.038, "Emax_formula": 2.40, "Omega_p_formula": 1.04},
            "design_chart": {"sweep_rate": [1e-4, 1e-3], "Emax_numerical": [2.6, 2.45],
                             "Emax_formula": [2.6, 2.40], "x_scale": "log"},
            "equations": [{"name": "start-up model", "tag": "[RECON]", "citation": "Li 2015, Eqs. 8-14",
                           "latex": r"\theta'' + 2\zeta\theta' = \gamma_a\cos\psi"}],
            "references": ["li2015"]}
    section = runup.runup_section(data)
    assert sum(isinstance(b, Figure) for b in section.blocks) == 2
    html = _render(section)
    assert "2.450" in html and "Warning: peak near the record end" in html and "reconstructed" in html
    assert section.references == ["li2015"]


@pytest.mark.parametrize("key, build", SECTIONS, ids=[k for k, _ in SECTIONS])
def test_sections_apply_only_to_their_model_kinds(key, build):
    """A model kind no section knows gets none of them (the title block and the inputs remain)."""
    import types

    case = types.SimpleNamespace(info=types.SimpleNamespace(model="toy-kind"), model=object())
    assert build(ReportContext(case)) is None


def test_every_section_is_listed_once():
    keys = [k for k, _ in SECTIONS]
    assert len(keys) == len(set(keys))
    assert keys == ["damper", "model", "results", "sizing", "modal", "runup", "startup", "fit", "uncertainty",
                    "diagnosis", "metrics_diagnosis"]
