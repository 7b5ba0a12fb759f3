"""runup_report_data: plain, JSON-serialisable data with labelled equations."""

import json
from pathlib import Path

from designcalc.files.cases import load_case
from designcalc.files.outputs import jsonable
from designcalc.app.report_data import runup_report_data

ROOT = Path(__file__).resolve().parents[1]


def test_report_data_is_plain_and_labelled():
    case = load_case(ROOT / "cases" / "li2015-fig7-th010.toml")
    data = runup_report_data(case.model, max_points=500, chart_sweep_rates=(1e-3, 1e-2))
    json.dumps(jsonable(data), allow_nan=False)
    n = data["numbers"]
    assert n["Emax"] > 0 and "Emax_formula" in n and "Emax_slowflow" in n
    chart = data["envelope_chart"]
    assert len(chart["t"]) <= 500 and len(chart["t"]) == len(chart["envelope"])
    assert abs(chart["Emax"] - n["Emax"]) < 1e-12
    assert data["design_chart"]["sweep_rate"] == [1e-3, 1e-2]
    tags = {e["tag"] for e in data["equations"]}
    assert "[RECON]" in tags and any("this project" in t for t in tags)
    assert all(e["latex"] and e["citation"] for e in data["equations"])
    assert "NOT the paper's Eq. 15, which is lost" in data["labels"]["formula"]
    assert data["references"] and all(isinstance(r, str) for r in data["references"])
