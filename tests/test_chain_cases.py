"""The shipped chain cases: what their comments promise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from designcalc.files.cases import load_case
from designcalc.chain import reduce_rigid
from designcalc.chain.modal import modal_analysis


def test_li_sdof_case_is_the_eq7_reduction_of_the_4dof_case():
    four = load_case("cases/li2015-truck-4dof.toml").model
    sdof = load_case("cases/li2015-truck-sdof.toml").model
    red = reduce_rigid(four, ["input_shaft", "headset", "unloaded_pair"], keep="hub")
    assert sdof.inertia("hub").inertia == pytest.approx(red.inertia("hub").inertia, rel=1e-12)
    assert sum(ld.torque for ld in sdof.loads) == pytest.approx(sum(ld.torque for ld in red.loads), rel=1e-12)
    c4 = [c for c in four.couplings if c.name == "clutch"][0].damper
    c1 = [c for c in sdof.couplings if c.name == "clutch"][0].damper
    assert np.array_equal(c4.elastic_torques, c1.elastic_torques)
    f = modal_analysis(sdof)[0].frequencies_hz[0]
    K = c1.stiffness(0.0)
    assert f == pytest.approx(math.sqrt(K / 0.03575) / (2 * math.pi), rel=1e-12)


def test_saleh_cases_rigid_sdof_period_is_about_100_ms():
    """The A1 reconstruction is sized like Krak 2016's rig: τ_n = 2π√(ΣJ/K_main) ≈ 100 ms."""
    m = load_case("cases/saleh2015-a1-3dof.toml").model
    J = sum(i.inertia for i in m.inertias)
    K = [c for c in m.couplings if c.name == "clutch"][0].damper.stiffness(0.1)
    assert 2 * math.pi * math.sqrt(J / K) == pytest.approx(0.1, rel=0.05)
