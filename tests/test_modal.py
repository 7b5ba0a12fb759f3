"""Modal analysis: matrix properties, closed forms, openTorsion agreement, the modal.json contract."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from designcalc.files.cases import load_case, parse_case
from designcalc.chain import (ChainModel, ClearanceContact, ClutchDamperCoupling, GearMesh, Inertia, Spring,
                              ViscousDamper)
from designcalc.app.report_data import modal_report_data
from designcalc.chain.modal import closed_form_frequencies, closed_form_latex, modal_analysis, modes, stage_choices
from designcalc.cli import main
from designcalc.elements.damper import ClutchDamper

CASES = ["cases/saleh2015-a1-3dof.toml", "cases/saleh2015-a1-3dof-refined.toml", "cases/li2015-truck-4dof.toml",
         "cases/li2015-truck-sdof.toml"]


@pytest.mark.parametrize("path", CASES)
def test_mass_spd_stiffness_psd_symmetric(path):
    """M symmetric positive definite, K and C symmetric positive semi-definite in every state."""
    for s in modal_analysis(load_case(path).model):
        for A in (s.M, s.K, s.C):
            assert np.allclose(A, A.T, rtol=0, atol=1e-12 * np.max(np.abs(A)))
        assert np.min(np.linalg.eigvalsh(s.M)) > 0
        for A in (s.K, s.C):
            ev = np.linalg.eigvalsh(A)
            assert np.min(ev) >= -1e-10 * max(np.max(np.abs(ev)), 1e-300)
        # mass normalization φᵀMφ = I, φᵀKφ = diag(ω²)
        phi = s.mode_shapes.T
        assert np.allclose(phi.T @ s.M @ phi, np.eye(len(phi)), atol=1e-10)
        w = 2 * math.pi * s.frequencies_hz
        assert np.allclose(phi.T @ s.K @ phi, np.diag(w ** 2), atol=1e-8 * np.max(w ** 2))
        assert np.allclose(s.energy_shares.sum(axis=1), 1.0)


def test_li_stage_one_clutch_mode_is_12_hz_and_labels():
    states = modal_analysis(load_case("cases/li2015-truck-4dof.toml").model)
    labels = [s.label for s in states]
    assert labels == ["stage I drive", "stage I coast", "stage II drive", "stage II coast",
                      "stage III drive", "stage III coast"]
    first = states[0]
    assert first.frequencies_hz[0] == pytest.approx(12.0, abs=1e-3)  # Li 2015: 12 Hz
    assert first.dominant_elements[0] == "clutch"
    assert [s.side for s in states] == ["drive", "coast"] * 3


def test_stage_choices_skip_preload_clearance_and_extension():
    from test_chain import saleh_like_damper

    ch = stage_choices(saleh_like_damper())
    assert [c.label for c in ch] == ["stage I drive", "stage I coast", "stage III drive", "stage III coast",
                                     "stage IV drive", "stage IV coast"]
    assert ch[2].stiffness == pytest.approx((1805.3 - 60) / (10 * math.pi / 180))


def test_closed_forms_equal_numeric_eigenproblem():
    """sympy closed forms (1 and 2 DOF) equal scipy's generalized eigenproblem to 1e-12."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        J = rng.uniform(0.01, 3.0, 2)
        k1, k2, k3 = rng.uniform(10, 1e5, 3)
        M = np.diag(J)
        K = np.array([[k1 + k2, -k2], [-k2, k2 + k3]])
        assert np.allclose(closed_form_frequencies(M, K), modes(M, K, 0 * K)[0], rtol=1e-12)
        M1, K1 = M[:1, :1], K[:1, :1]
        assert np.allclose(closed_form_frequencies(M1, K1), modes(M1, K1, 0 * K1)[0], rtol=1e-12)
    assert "sqrt" in closed_form_latex(2) and r"\omega" in closed_form_latex(1)


def test_proportional_damping_ratio_is_exact():
    """With C = b K, ζ_i = b ω_i / 2 exactly (classical damping)."""
    M = np.diag([2.0, 0.5, 0.1])
    K = np.array([[300.0, -300, 0], [-300, 800, -500], [0, -500, 900]])
    f, z, _, _ = modes(M, K, 1e-3 * K)
    assert np.allclose(z, 1e-3 * 2 * math.pi * f / 2, rtol=1e-12)


def test_open_torsion_agreement():
    """A linear shaft chain with a gear pair: natural frequencies equal openTorsion's to 1e-6."""
    ot = pytest.importorskip("opentorsion", reason="openTorsion is the peer tool for this cross-check")
    from opentorsion.elements.disk_element import Disk
    from opentorsion.elements.shaft_element import Shaft

    J = [0.5, 0.02, 0.3, 0.08]
    k = [2e4, 5e4, 8e3]
    k_ground = 1.2e3
    chain = ChainModel(
        inertias=tuple(Inertia(f"n{i}", J[i]) for i in range(4)) + (Inertia("ground", kind="ground"),),
        couplings=(Spring("s0", "n0", "n1", k[0], 0.0), Spring("s1", "n1", "n2", k[1], 0.0),
                   ClearanceContact("s2", "n2", "n3", k[2], 0.0, 0.0),
                   ClutchDamperCoupling("to_ground", "n0", "ground",
                                        ClutchDamper.from_breakpoints([(-1, -k_ground), (1, k_ground)], [(0, 0)]))))
    ours = modal_analysis(chain)[0].frequencies_hz
    shafts = [Shaft(i, i + 1, k=k[i], I=0.0) for i in range(3)]
    disks = [Disk(0, J[0], k=k_ground)] + [Disk(i, J[i]) for i in range(1, 4)]
    asm = ot.Assembly(shafts, disk_elements=disks)
    lam, _ = asm.undamped_modal_analysis()
    theirs = np.sort(np.sqrt(np.abs(lam.real))) / (2 * math.pi)
    assert np.allclose(ours, theirs, rtol=1e-6)


def test_gear_mesh_linearization_is_reflected_stiffness():
    """A gear mesh adds k [R_a², −R_a R_b; −R_a R_b, R_b²] (Li 2015, Eqs. 1–4)."""
    chain = ChainModel(inertias=(Inertia("a", 0.01), Inertia("b", 0.04)),
                       couplings=(GearMesh("m", "a", "b", 1e8, 0.0, 1e-4, radius_a=0.03, radius_b=0.06),))
    K = modal_analysis(chain)[0].K
    assert np.allclose(K, 1e8 * np.array([[0.03 ** 2, -0.03 * 0.06], [-0.03 * 0.06, 0.06 ** 2]]))
    f = modal_analysis(chain)[0].frequencies_hz
    assert f[0] == 0.0  # rigid rotation of the gear pair
    Jeq = 0.01 * 0.04 / (0.01 * 0.06 ** 2 + 0.04 * 0.03 ** 2)
    assert f[1] == pytest.approx(math.sqrt(1e8 * 0.03 ** 2 * 0.06 ** 2 * (0.01 / 0.03 ** 2 + 0.04 / 0.06 ** 2)
                                           / (0.01 * 0.04)) / (2 * math.pi), rel=1e-12)
    del Jeq


def test_modal_cli_writes_the_contract(tmp_path):
    out = tmp_path / "out"
    assert main(["modal", "cases/saleh2015-a1-3dof.toml", "--out", str(out)]) == 0
    doc = json.loads((out / "modal.json").read_text())
    assert set(doc) >= {"states"}
    for s in doc["states"]:
        assert {"label", "side", "stage", "M", "K", "C", "frequencies_hz", "damping_ratios", "mode_shapes"} <= set(s)
        assert s["side"] in ("drive", "coast")
        assert s["label"].startswith("stage ") and s["label"].endswith(s["side"])
        n = len(s["M"])
        assert len(s["frequencies_hz"]) == n and len(s["mode_shapes"]) == n and len(s["mode_shapes"][0]) == n
    assert doc["states"][0]["label"] == "stage I drive"


SDOF_CASE = """
[case]
id = "sdof-modal"
title = "single inertia"
model = "sdof-step"
[inertia]
J = "2.67 kg*m^2"
[damping]
C = "4.9 N*m*s/rad"
[damper]
elastic = [["-12 deg", "-1805.3 N*m"], ["-2 deg", "-60 N*m"], ["-2 deg", "-10 N*m"], ["2 deg", "10 N*m"],
           ["2 deg", "60 N*m"], ["12 deg", "1805.3 N*m"], ["14 deg", "3550.3 N*m"]]
hysteresis = [["0 deg", "40 N*m"]]
[excitation]
type = "ramp"
initial_torque = "1700 N*m"
final_torque = "20 N*m"
ramp_time = "2 ms"
[simulation]
duration = "0.5 s"
sample_period = "1 ms"
"""


def test_modal_of_sdof_step_case(tmp_path):
    """sdof-step cases have one DOF: f = √(K_j/J)/2π and ζ = C/(2√(K_j J)) per stage."""
    p = tmp_path / "sdof.toml"
    p.write_text(SDOF_CASE)
    assert main(["modal", str(p), "--out", str(tmp_path / "o")]) == 0
    doc = json.loads((tmp_path / "o" / "modal.json").read_text())
    main_stage = [s for s in doc["states"] if s["label"] == "stage III drive"][0]
    K = (1805.3 - 60) / (10 * math.pi / 180)
    assert main_stage["frequencies_hz"][0] == pytest.approx(math.sqrt(K / 2.67) / (2 * math.pi), rel=1e-12)
    assert main_stage["damping_ratios"][0] == pytest.approx(4.9 / (2 * math.sqrt(K * 2.67)), rel=1e-12)
    data = modal_report_data(parse_case(SDOF_CASE).model)
    assert data["closed_form"]["n_dof"] == 1
    assert all("citation" in e and "latex" in e for e in data["equations"])


def test_modal_report_data_for_a_chain():
    data = modal_report_data(load_case("cases/li2015-truck-4dof.toml").model)
    assert data["closed_form"] is None  # 4 DOF: numeric only
    rows = [r for r in data["table"] if r["state"] == "stage I drive"]
    assert rows[0]["frequency_hz"] == pytest.approx(12.0, abs=1e-3)
    assert rows[0]["dominant_element"] == "clutch"
    assert any(e["status"] == "[RECON]" for e in data["equations"])


def test_refined_beta_sets_stage_damping_from_first_frequency():
    """Saleh 2015, Eqs. 11–12: c_s = β/ω₁ with ω₁ of the main-stage linearization, so the main
    stage's first-mode damping ratio rises by (β/2)·(clutch strain-energy share of that mode):
    Δζ = c_s φᵀK_clutchφ/(2ω₁) = (β/2) s_clutch."""
    case = load_case("cases/saleh2015-a1-3dof-refined.toml")
    el = [c for c in case.model.couplings if c.name == "clutch"][0]
    st = [s for s in modal_analysis(case.model) if s.label == "stage III drive"][0]
    w1 = 2 * math.pi * st.frequencies_hz[0]
    assert el.damper.stage_damping == pytest.approx(0.02 / w1, rel=1e-12)
    base = load_case("cases/saleh2015-a1-3dof.toml")
    st0 = [s for s in modal_analysis(base.model) if s.label == "stage III drive"][0]
    share = st.energy_shares[0][list(st.element_names).index("clutch")]
    assert 0.5 < share < 1.0
    assert st.damping_ratios[0] - st0.damping_ratios[0] == pytest.approx(0.01 * share, rel=1e-10)


def test_viscous_only_element_has_no_stiffness_share():
    chain = ChainModel(inertias=(Inertia("a", 1.0), Inertia("g", kind="ground")),
                       couplings=(Spring("k", "a", "g", 100.0, 0.0), ViscousDamper("c", "a", "g", 1.0)))
    s = modal_analysis(chain)[0]
    assert s.label == "linear" and s.dominant_elements == ["k"]
    assert s.damping_ratios[0] == pytest.approx(1.0 / (2 * math.sqrt(100.0)))


def test_random_chains_match_open_torsion_property():
    """Property (hypothesis): random serial chains of 2–6 inertias, grounded or free-free —
    M SPD, K PSD, and frequencies equal to openTorsion's (1e-6 relative; a rigid-body mode is 0
    here and the square root of rounding noise, < 1e-3 Hz, there)."""
    ot = pytest.importorskip("opentorsion", reason="openTorsion is the peer tool for this cross-check")
    from hypothesis import given, settings, strategies as st
    from opentorsion.elements.disk_element import Disk
    from opentorsion.elements.shaft_element import Shaft

    @settings(max_examples=25, deadline=None, derandomize=True)  # reproducible in CI
    @given(st.integers(2, 6), st.booleans(), st.integers(0, 2 ** 31 - 1))
    def check(n, grounded, seed):
        rng = np.random.default_rng(seed)
        J = rng.uniform(0.005, 3.0, n)
        k = 10 ** rng.uniform(2, 6, n - 1)
        kg = 10 ** rng.uniform(2, 5)
        inertias = tuple(Inertia(f"n{i}", J[i]) for i in range(n))
        couplings = tuple(Spring(f"s{i}", f"n{i}", f"n{i + 1}", k[i], 0.0) for i in range(n - 1))
        if grounded:
            inertias += (Inertia("ground", kind="ground"),)
            couplings += (Spring("g", "n0", "ground", kg, 0.0),)
        s = modal_analysis(ChainModel(inertias=inertias, couplings=couplings))[0]
        assert np.min(np.linalg.eigvalsh(s.M)) > 0
        assert np.min(np.linalg.eigvalsh(s.K)) >= -1e-9 * np.max(k)
        shafts = [Shaft(i, i + 1, k=k[i], I=0.0) for i in range(n - 1)]
        disks = [Disk(0, J[0], k=kg if grounded else 0.0)] + [Disk(i, J[i]) for i in range(1, n)]
        lam, _ = ot.Assembly(shafts, disk_elements=disks).undamped_modal_analysis()
        theirs = np.sort(np.sqrt(np.abs(lam.real))) / (2 * math.pi)
        rigid = s.frequencies_hz == 0.0  # free-free: one rigid-body mode (theirs is sqrt(rounding noise))
        assert np.count_nonzero(rigid) == (0 if grounded else 1)
        assert np.allclose(s.frequencies_hz[~rigid], theirs[~rigid], rtol=1e-6, atol=0)
        assert np.all(theirs[rigid] < 1e-3)

    check()
