"""Adapters from the capabilities' report data (sizing, modal, run-up) to report sections.

The capability modules are not on this branch; the dicts below follow their documented shapes
(``sizing_report_data``, ``modal_report_data``, ``runup_report_data``). The adapters must render
what is there and nothing else.
"""

from __future__ import annotations

import pandas as pd
import pytest

from designcalc.report import adapters
from designcalc.report.blocks import Checklist, Equation, Figure, Section, Table
from designcalc.report.registry import OPTIONAL_PROVIDERS, ReportContext
from designcalc.report.render import environment


def _render(section: Section) -> str:
    tpl = environment().from_string(
        '{% import "blocks.html.j2" as b %}{% for blk in s.blocks %}{{ b.render(blk) }}{% endfor %}')
    return tpl.render(s=section)


def test_friendly_units_and_tags():
    assert adapters.friendly(690e3, "Pa") == "690.0 kPa"
    assert adapters.friendly(0.8, "m") == "800.0 mm"
    assert adapters.friendly(0.1, "s") == "100.0 ms"
    assert adapters.friendly(2.5, "kg*m^2") == "2.500 kg·m²"
    assert adapters.friendly(None, "m") == "—"
    assert adapters.status_of("[RECON]") == ("RECON", "")
    assert adapters.status_of("FIX") == ("FIX", "")
    assert adapters.status_of("[SEED + DERIVED]") == ("DERIVED", "[SEED + DERIVED]")
    assert adapters.status_of("this project (not Li 2015 Eq. 15)") == ("DERIVED", "this project (not Li 2015 Eq. 15)")
    assert adapters.reference_key("Krak, M. D., Dreyer, J. T., Singh, R. (2016). Step-response ...") == "krak2016"


def test_sizing_section_design_card():
    grid = pd.DataFrame({"L_A [m]": [0.5, 0.8, 1.1], "d [m]": [0.05, 0.05, 0.05], "feasible": [False, True, False]})
    data = {
        "title": "Step-response rig sizing",
        "references": ["Krak, M. D., Dreyer, J. T., Singh, R. (2016). Step-response of a torsional device."],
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
    section = adapters.sizing_section(data)
    kinds = [type(b) for b in section.blocks]
    assert Checklist in kinds and Table in kinds and Figure in kinds and Equation in kinds
    html = _render(section)
    assert "≤ 690.0 kPa" in html and "600.0 kPa" in html and "PASS" in html and "FAIL" in html
    assert "does NOT meet every requirement" in html and "[FIX]" in html and "(Krak 2016, Eq. 4)" in html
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
    html = _render(adapters.modal_section(data))
    assert "12.04" in html and "Frequency [Hz]" in html and "[RECON]" in html and "[DERIVED]" in html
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
            "references": [{"key": "Li2015", "text": "L. Li, R. Singh, Start-up transient ..., 2015."}]}
    section = adapters.runup_section(data)
    assert sum(isinstance(b, Figure) for b in section.blocks) == 2
    html = _render(section)
    assert "2.450" in html and "Warning: peak near the record end" in html and "[RECON]" in html
    assert section.references == ["li2015"]


def test_providers_apply_only_to_their_model_kinds(monkeypatch):
    import sys
    import types

    calls = []
    mod = types.ModuleType("designcalc_fake_sizing")
    mod.sizing_report_data = lambda case: calls.append(case) or {"title": "T", "checks": []}
    monkeypatch.setitem(sys.modules, "designcalc_fake_sizing", mod)
    sizing = next(p for p in OPTIONAL_PROVIDERS if p.key == "sizing")
    import dataclasses

    fake = dataclasses.replace(sizing, modules=("designcalc_fake_sizing",))
    case = types.SimpleNamespace(info=types.SimpleNamespace(model="sdof-step"))
    assert fake.build(ReportContext(case)) is None and calls == []
    case.info.model = "rig-sizing"
    section = fake.build(ReportContext(case))
    assert isinstance(section, Section) and section.title == "T" and calls == [case]


@pytest.mark.parametrize("provider", OPTIONAL_PROVIDERS, ids=[p.key for p in OPTIONAL_PROVIDERS])
def test_absent_capabilities_give_no_section(provider):
    """On this branch none of the capability modules exists: every optional section is absent."""
    case = type("C", (), {"info": type("I", (), {"model": (provider.models or ("any",))[0]})()})()
    if provider.resolve() is not None:
        pytest.skip(f"{provider.key} is installed in this tree")
    assert provider.build(ReportContext(case)) is None
